"""Measurements on solutions: periods from zero crossings, amplitudes, drifts, errors.

Every measurement works on a `harness.trajectory.Solution`, i.e. on its dense form, never on
linear interpolation of samples (that was measured here at only ~5e-8 in the period).
"""

from __future__ import annotations

import numpy as np
from scipy import optimize

from harness.trajectory import Solution, Trajectory

#: Bracketing grid density for crossings; each bracket is then refined by Brent's method.
SCAN_POINTS_PER_UNIT_TIME = 32


def upward_crossings(solution: Solution, signal: str, *, level: float = 0.0, t_start: float = 0.0) -> np.ndarray:
    """Times in [t_start, t_end] at which ``signal`` crosses ``level`` upwards.

    Sign changes are bracketed on a grid of `SCAN_POINTS_PER_UNIT_TIME` points per unit of
    tau (the motion has periods of order 2 pi) and located to machine precision by Brent's
    method on the solution's dense form.
    """
    t_end = solution.t_end
    grid = np.linspace(t_start, t_end, max(3, int(np.ceil((t_end - t_start) * SCAN_POINTS_PER_UNIT_TIME)) + 1))
    values = solution.evaluate(grid)[signal] - level
    indices = np.flatnonzero((values[:-1] < 0.0) & (values[1:] >= 0.0))

    def shifted(t: float) -> float:
        return float(solution.evaluate(np.array([t]))[signal][0] - level)

    return np.array(
        [optimize.brentq(shifted, grid[i], grid[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps) for i in indices]
    )


def measured_period(solution: Solution, signal: str = "x", *, level: float = 0.0) -> float:
    """Mean interval between upward crossings of ``level``; NaN if fewer than two."""
    crossings = upward_crossings(solution, signal, level=level)
    if crossings.size < 2:
        return float("nan")
    return float((crossings[-1] - crossings[0]) / (crossings.size - 1))


def max_abs_difference(a: Trajectory, b: Trajectory, signals, *, t_max: float | None = None) -> dict[str, float]:
    """max |a - b| per signal on their common grid, optionally only for t <= t_max."""
    if a.t.shape != b.t.shape or not np.array_equal(a.t, b.t):
        raise ValueError("trajectories must share one time grid")
    mask = np.ones(a.t.shape, bool) if t_max is None else a.t <= t_max
    return {name: float(np.max(np.abs(a[name][mask] - b[name][mask]))) for name in signals}


def difference(a: Trajectory, b: Trajectory, signals) -> Trajectory:
    """a - b per signal on the common grid, named after ``a``'s source."""
    if not np.array_equal(a.t, b.t):
        raise ValueError("trajectories must share one time grid")
    return Trajectory(a.source, a.t, {name: a[name] - b[name] for name in signals})
