"""Reference integrator of the spring pendulum (paper Section 3, eqs. (34)-(38)), unit L_s.

As for the oscillator (`harness.reference`), the junction balance (36) makes every spring carry
the one chain force F, c_i f_i(z_ir + z_i) = F, so the total elongations are explicit
functions of F and the chain's total elongation is X(F) = sum_i (z_ir + z_i). With s = z1r + z2r
the radius is r = 1 + z1 + z2 = 1 + X(F) - s, and (34)-(35) (whose radial force
(1 + lam)[f2(z2r + z2) - f2(z2r)] - w^2 (cos phi - 1) is F - w^2 cos phi by (38)) become the ODE

    dF/dtau = v / X'(F),                 dv/dtau = r omega^2 + w^2 cos phi - F,
    dphi/dtau = omega,                   domega/dtau = -(2 v omega + w^2 sin phi) / r,

in which (36) holds by construction. Its invariant is the energy (units k_e L_s^2)

    E = (v^2 + r^2 omega^2) / 2 + sum_i c_i P_i(z_ir + z_i) - w^2 r cos phi.

It is integrated by scipy's DOP853 with a step cap, as the oscillator is.
`solve_paper_length_unit_reading` integrates the same equations with the radius misread in the
unit L = L10 + L20 (ERRATA item 5); it exists to measure that misreading.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from scipy import integrate

from harness.metrics import upward_crossings
from harness.pendulum_params import PendulumParams, PendulumState, natural_length_unit
from harness.reference import integrate_dop853
from harness.springs import SeriesChain
from harness.trajectory import Solution, Trajectory

#: Default relative tolerance, as for the oscillator (`harness.reference.REFERENCE_RTOL`).
PENDULUM_RTOL = 1e-12
#: Steps per linearised period at least (the step cap); the oscillator's value, where 64 left
#: energy errors of 1e-10 and 128 gave 8e-12 (tests/test_reference.py).
MIN_STEPS_PER_PERIOD = 128
#: Density of the grid on which the run mean of z is taken (trapezoid rule); the motion has
#: periods of order 2 pi, so this resolves every harmonic that matters to the crossing level.
MEAN_POINTS_PER_UNIT_TIME = 64

Rhs = Callable[[float, np.ndarray], list[float]]


def pendulum_rhs(chain: SeriesChain, w: float, rest_radius: float) -> Rhs:
    """The right-hand side of (34)-(36) in the state (F, v, phi, omega).

    Parameters
    ----------
    chain : SeriesChain
        The springs; their elongations are total ones, in the length unit of the equations.
    w : float
        Swing frequency: w^2 is the weight in units of k_e times the length unit.
    rest_radius : float
        The radius at the static point: 1 in the unit L_s (the paper's equations); in the unit L
        the true one is 1 + z1r + z2r, and 1 is the paper's misreading (ERRATA item 5).

    Returns
    -------
    callable
        ``rhs(tau, y)`` for `scipy.integrate.solve_ivp`.
    """
    w2 = w * w
    static_sum = chain.displacement(w2)

    def rhs(_tau: float, y: np.ndarray) -> list[float]:
        force, v, phi, omega = (float(value) for value in y)
        elongations = chain.elongations(force)
        radius = rest_radius + sum(elongations) - static_sum
        return [
            v / chain.compliance(elongations),
            radius * omega * omega + w2 * math.cos(phi) - force,
            omega,
            -(2.0 * v * omega + w2 * math.sin(phi)) / radius,
        ]

    return rhs


@dataclasses.dataclass(frozen=True)
class PendulumReferenceSolution:
    """The pendulum on [0, t_end]; satisfies `harness.trajectory.Solution`.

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
        energy = 0.5 * (v * v + (radius * omega) ** 2) + self.chain.potential(total) - self.w**2 * radius * np.cos(phi)
        signals = {f"z{i + 1}": d for i, d in enumerate(deviations)}
        signals.update(z=sum(deviations), phi=phi, v=v, omega=omega, r=radius, energy=energy)
        return Trajectory(self.source, t, signals)

    def junction_residual(self, t) -> np.ndarray:
        """|c1 f1 - c2 f2| of the total elongations, balance (36) in units of k_e L_s."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        force = self._dense(t)[0]
        total = self.chain.elongations(force)
        forces = [c * s.force(z) for c, s, z in zip(self.chain.stiffnesses, self.chain.springs, total)]
        return np.abs(forces[0] - forces[1])


def _solve(
    chain: SeriesChain, w: float, rest_radius: float, state: PendulumState, t_end: float, rtol: float, source: str
) -> PendulumReferenceSolution:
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
    # The step cap counts steps per the shorter linearised period, longitudinal 2 pi sqrt(X'(w^2))
    # (at most 2 pi, hardening springs) or swing 2 pi / w.
    longitudinal = 2.0 * math.pi * math.sqrt(chain.compliance(chain.elongations(static_force)))
    max_step = min(longitudinal, 2.0 * math.pi / w) / MIN_STEPS_PER_PERIOD
    dense, nfev = integrate_dop853(
        pendulum_rhs(chain, w, rest_radius), y0, t_end, rtol=rtol, atol=rtol * scale, max_step=max_step
    )
    return PendulumReferenceSolution(
        chain=chain, w=w, rest_radius=rest_radius, t_end=t_end, nfev=nfev, _dense=dense, source=source
    )


def solve_pendulum_reference(
    params: PendulumParams, state: PendulumState, *, t_end: float, rtol: float = PENDULUM_RTOL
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
    return _solve(params.chain, params.w, 1.0, state, t_end, rtol, "reference")


def solve_paper_length_unit_reading(
    params: PendulumParams, state: PendulumState, *, t_end: float, rtol: float = PENDULUM_RTOL
) -> PendulumReferenceSolution:
    """(34)-(36) read in the unit L = L10 + L20 (ERRATA item 5): radius 1 + z1 + z2.

    The parameters are those of ``params`` converted to L (`natural_length_unit`), and ``state``
    is in units of L. The true radius in L is 1 + z1r + z2r + z1 + z2, so this is a different
    pendulum, shorter by the factor 1 / (1 + z1r + z2r); it is not a model of the system.
    """
    unit = natural_length_unit(params)
    chain = SeriesChain.cubic(params.stiffnesses, (unit.alpha1, unit.alpha2))
    return _solve(chain, unit.w, 1.0, state, t_end, rtol, "paper-length-unit")


def _mean_crossing_interval(crossings: np.ndarray, signal: str) -> float:
    if crossings.size < 2:
        raise ValueError(f"{signal} crosses its level fewer than twice; integrate longer")
    return float((crossings[-1] - crossings[0]) / (crossings.size - 1))


def swing_and_longitudinal_periods(solution: Solution) -> tuple[float, float]:
    """Measured periods (T_z, T_phi) of the longitudinal and the swing motion.

    Works on any pendulum `Solution` with the signals z (= z1 + z2) and phi.

    z = z1 + z2 has an offset and a 2 Omega_phi ripple, so its period is the mean interval
    between upward crossings of its run mean (trapezoid rule on the dense form); phi's is the
    mean interval between upward zero crossings.

    T_z is a coarse measure where the ripple is large: at Fig. 6 (z0 = 0.2, phi0 = 0.27) the
    single intervals scatter by +-10 % and T_z over 10, 10.5 and 40 swings was 6.169, 6.208 and
    6.176. T_phi is steady (8.85295 over 10 and 10.5 swings).

    Raises
    ------
    ValueError
        If either signal crosses its level fewer than twice.
    """
    grid = np.linspace(0.0, solution.t_end, int(math.ceil(solution.t_end * MEAN_POINTS_PER_UNIT_TIME)) + 1)
    z_mean = float(integrate.trapezoid(solution.evaluate(grid)["z"], grid) / solution.t_end)
    t_z = _mean_crossing_interval(upward_crossings(solution, "z", level=z_mean), "z")
    t_phi = _mean_crossing_interval(upward_crossings(solution, "phi", level=0.0), "phi")
    return t_z, t_phi
