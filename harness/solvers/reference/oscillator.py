"""Reference integrator of the massless-junction DAE (5)-(6), exact in the junction.

The algebraic balance (6) says every spring carries the chain force F, so the elongations
are explicit functions z_i(F) (closed-form inverse of each law) and x = X(F) = sum_i z_i(F).
Taking F itself as the coordinate turns the index-1 DAE into the ODE

    dF/dtau = v / X'(F),       dv/dtau = -F,

whose every state satisfies (6) by construction: the junction residual is round-off, and no
tiny mass or Newton iteration enters the right-hand side. It is integrated by DOP853 at
rtol = 1e-12 with a step cap (an uncapped step was seen to jump across the region where
the cubic terms switch on and fool the error estimate, with energy jumps of ~1e-9 per period).

Chains of hard cubic (and linear) springs take the native fast path, `harness.solvers.reference.dop853` (a numba
port of scipy's DOP853 that reproduces its steps; ~70x faster); other laws (soft cubic, polynomial, user laws: their
inverse law by `harness.core.laws.monotone_inverse`), and ``native=False``, take scipy, for any N.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from harness.core.laws import LinearSpring
from harness.core.springs import CubicSpring, SeriesChain, TurningPoint
from harness.core.trajectory import Trajectory
from harness.solvers.reference.driver import (
    MIN_STEPS_PER_PERIOD,
    REFERENCE_RTOL,
    integrate_dop853,
)
from harness.systems.oscillator.equations import energy, reduced_rhs
from harness.systems.oscillator.exact import period, turning_point


@dataclasses.dataclass(frozen=True)
class ReferenceSolution:
    """The reference solution on [0, t_end]; satisfies `harness.core.trajectory.Solution`.

    Attributes
    ----------
    chain : SeriesChain
        The springs, in units of k_e.
    turning : TurningPoint
        Energy and turning point of the motion.
    exact_period : float
        The period by quadrature (`harness.systems.oscillator.exact.period`).
    t_end : float
    nfev : int
        Right-hand-side evaluations used.
    """

    chain: SeriesChain
    turning: TurningPoint
    exact_period: float
    t_end: float
    nfev: int
    _dense: Callable[[np.ndarray], np.ndarray] = dataclasses.field(repr=False)
    source: str = "reference"

    def evaluate(self, t) -> Trajectory:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        force, v = self._dense(t)
        z = self.chain.elongations(force)
        signals = {f"z{i + 1}": zi for i, zi in enumerate(z)}
        signals["x"] = np.sum(z, axis=0)
        signals["v"] = v
        signals["energy"] = energy(self.chain, z, v)
        return Trajectory(self.source, t, signals)

    def junction_residual(self, t) -> np.ndarray:
        """Balance (6), `SeriesChain.residual`, in units of k_e L, at the times ``t``."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        force, _ = self._dense(t)
        return self.chain.residual(self.chain.elongations(force))


def _native_alphas(chain: SeriesChain) -> tuple[float, ...] | None:
    """The alphas of a chain the native DOP853 integrates (hard cubic and linear springs), else None.

    A linear spring is the cubic law at alpha = 0 operation by operation, so it rides along.
    """
    alphas = []
    for spring in chain.springs:
        if isinstance(spring, CubicSpring) and spring.alpha >= 0.0:
            alphas.append(spring.alpha)
        elif isinstance(spring, LinearSpring):
            alphas.append(0.0)
        else:
            return None
    return tuple(alphas)


def solve_reference(
    chain: SeriesChain,
    *,
    x0: float,
    v0: float,
    t_end: float,
    rtol: float = REFERENCE_RTOL,
    native: bool = True,
) -> ReferenceSolution:
    """Integrate the massless-junction motion from the body state (x0, v0) to ``t_end``.

    Parameters
    ----------
    chain : SeriesChain
        The springs.
    x0, v0 : float
        Initial body displacement and velocity (dimensionless).
    t_end : float
        End time, tau > 0.
    rtol : float
        Relative tolerance of DOP853; the absolute one is rtol times the amplitude scale.
    native : bool
        Use the numba DOP853 (`harness.solvers.reference.dop853`) when every spring is hard cubic or linear;
        False forces scipy.

    Raises
    ------
    ParameterError
        A motion that leaves a spring's monotone range (`harness.systems.oscillator.exact.turning_point`).
    """
    if not t_end > 0.0:
        raise ValueError(f"t_end must be > 0, got {t_end!r}")
    turning = turning_point(chain, x0=x0, v0=v0)
    exact_period = period(chain, turning)
    force0 = chain.force_at(x0)

    lower = () if turning.lower is None else (-turning.lower.force,)
    scale = max(turning.force, *lower, abs(v0), 1e-300)
    max_step = exact_period / MIN_STEPS_PER_PERIOD
    alphas = _native_alphas(chain) if native else None
    if alphas is not None:
        from harness.solvers.reference import dop853

        dense = dop853.solve_cubic_chain(
            np.array(chain.stiffnesses), np.array(alphas), (force0, v0), t_end, rtol=rtol, atol=rtol * scale, max_step=max_step
        )
    else:
        dense = integrate_dop853(reduced_rhs(chain), [force0, v0], t_end, rtol=rtol, atol=rtol * scale, max_step=max_step)
    return ReferenceSolution(
        chain=chain,
        turning=turning,
        exact_period=exact_period,
        t_end=t_end,
        nfev=dense.nfev,
        _dense=dense,
    )
