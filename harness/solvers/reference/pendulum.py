"""Reference integrator of the spring pendulum (paper Section 3, eqs. (34)-(38)), unit L_s.

The junction balance (36) makes the chain force F a coordinate, as for the oscillator; the ODE
in (F, v, phi, omega), in which (36) holds by construction, and its energy are those of
`harness.systems.pendulum.equations` (for cubic springs, its compiled twin in
`harness.solvers.reference.pendulum_rhs`, the same bits). It is integrated by scipy's DOP853
with a step cap
(`harness.solvers.reference.driver`). `solve_paper_length_unit_reading` integrates the same
equations with the radius misread in the unit L = L10 + L20 (ERRATA item 5); it exists to
measure that misreading.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from harness.core.springs import SeriesChain
from harness.core.trajectory import Trajectory
from harness.solvers.reference.driver import MIN_STEPS_PER_PERIOD, REFERENCE_RTOL, integrate_dop853
from harness.systems.pendulum.equations import energy, linear_periods, reduced_rhs
from harness.systems.pendulum.params import PendulumParams, PendulumState, natural_length_unit


@dataclasses.dataclass(frozen=True)
class PendulumReferenceSolution:
    """The pendulum on [0, t_end]; satisfies `harness.core.trajectory.Solution`.

    Attributes
    ----------
    chain : SeriesChain
        The springs, in units of k_e and of the length unit.
    w : float
        Swing frequency of the equations integrated.
    rest_radius : float
        Radius at the static point (1 for the paper's equations in L_s).
    t_end : float
    nfev : int
        Right-hand-side evaluations used.
    source : str
        "reference" for (34)-(36); another name for a misreading.
    """

    chain: SeriesChain
    w: float
    rest_radius: float
    t_end: float
    nfev: int
    _dense: Callable[[np.ndarray], np.ndarray] = dataclasses.field(repr=False)
    source: str = "reference"

    @property
    def static_elongations(self) -> tuple[float, float]:
        """(z1r, z2r): the chain at the weight w^2."""
        return self.chain.elongations(self.w**2)

    def evaluate(self, t) -> Trajectory:
        """Signals z1, z2 (deviations from static), z = z1 + z2, phi, v = r', omega = phi', r, energy."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        force, v, phi, omega = self._dense(t)
        total = self.chain.elongations(force)
        deviations = [zt - zr for zt, zr in zip(total, self.static_elongations)]
        radius = self.rest_radius + sum(deviations)
        signals = {f"z{i + 1}": d for i, d in enumerate(deviations)}
        signals.update(
            z=sum(deviations),
            phi=phi,
            v=v,
            omega=omega,
            r=radius,
            energy=energy(self.chain, total, radius, v, omega, phi, self.w**2),
        )
        return Trajectory(self.source, t, signals)

    def junction_residual(self, t) -> np.ndarray:
        """Balance (36), `SeriesChain.residual` of the total elongations, in units of k_e L_s."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return self.chain.residual(self.chain.elongations(self._dense(t)[0]))


def solve_chain_pendulum(
    chain: SeriesChain,
    w: float,
    rest_radius: float,
    state: PendulumState,
    *,
    t_end: float,
    rtol: float = REFERENCE_RTOL,
    source: str = "reference",
) -> PendulumReferenceSolution:
    """Integrate (34)-(36) for any chain, swing frequency and rest radius (see `reduced_rhs`).

    ``state`` is the deviation from the static point of ``chain`` under the weight w^2.
    """
    if not t_end > 0.0:
        raise ValueError(f"t_end must be > 0, got {t_end!r}")
    if not 0.0 < rtol < 1.0:
        raise ValueError(f"rtol must be in (0, 1), got {rtol!r}")
    static_force = w * w
    static_sum = chain.displacement(static_force)
    if not rest_radius + state.z0 > 0.0:
        raise ValueError(f"the initial radius must be > 0, got {rest_radius + state.z0!r} (z0 = {state.z0!r})")
    force0 = float(chain.force_at(static_sum + state.z0))
    y0 = [force0, state.v0, state.phi0, state.omega0]
    # One absolute scale for all four components: the chain force never drops far below the
    # weight w^2 in a swinging motion, and the others are measured by their initial sizes.
    scale = max(abs(force0), static_force, abs(state.v0), abs(state.phi0), abs(state.omega0))
    # The step cap counts steps per the shorter linearised period.
    max_step = min(linear_periods(chain, w)) / MIN_STEPS_PER_PERIOD
    # Imported here: numba is a heavy import, and a bad input is refused before any (test_bad_input).
    from harness.solvers.reference.pendulum_rhs import compiled_rhs

    rhs = compiled_rhs(chain, w, rest_radius) or reduced_rhs(chain, w, rest_radius)
    dense = integrate_dop853(rhs, y0, t_end, rtol=rtol, atol=rtol * scale, max_step=max_step)
    return PendulumReferenceSolution(
        chain=chain, w=w, rest_radius=rest_radius, t_end=t_end, nfev=dense.nfev, _dense=dense, source=source
    )


def solve_pendulum_reference(
    params: PendulumParams, state: PendulumState, *, t_end: float, rtol: float = REFERENCE_RTOL
) -> PendulumReferenceSolution:
    """Integrate (34)-(36), unit L_s, from the state (37) to ``t_end``.

    Parameters
    ----------
    params : PendulumParams
        Dimensionless parameters, unit L_s.
    state : PendulumState
        z0 = z1 + z2 and v0 its rate (deviations from static), phi0, omega0 at tau = 0; the
        split of z0 into z1, z2 follows from (36).
    t_end : float
        End time, tau > 0.
    rtol : float
        Relative tolerance of DOP853; the absolute one is rtol times the state scale.

    Returns
    -------
    PendulumReferenceSolution
    """
    return solve_chain_pendulum(params.chain, params.w, 1.0, state, t_end=t_end, rtol=rtol)


def solve_paper_length_unit_reading(
    params: PendulumParams, state: PendulumState, *, t_end: float, rtol: float = REFERENCE_RTOL
) -> PendulumReferenceSolution:
    """(34)-(36) read in the unit L = L10 + L20 (ERRATA item 5): radius 1 + z1 + z2.

    The parameters are those of ``params`` converted to L (`natural_length_unit`), and ``state``
    is in units of L. The true radius in L is 1 + z1r + z2r + z1 + z2, so this is a different
    pendulum, shorter by the factor 1 / (1 + z1r + z2r); it is not a model of the system.
    """
    unit = natural_length_unit(params)
    chain = SeriesChain.cubic(params.stiffnesses, (unit.alpha1, unit.alpha2))
    return solve_chain_pendulum(chain, unit.w, 1.0, state, t_end=t_end, rtol=rtol, source="paper-length-unit")
