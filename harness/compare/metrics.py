"""Measurements on solutions: periods from zero crossings, amplitudes, drifts, errors.

Every measurement of a computed source works on a `harness.core.trajectory.Solution`, i.e. on
its dense form, never on linear interpolation of samples (that was measured here at only ~5e-8
in the period). A data file (`harness.runs.data`) has no dense form: its period is measured on
its own samples, by linear interpolation of their crossings (`sampled_period`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import integrate, optimize

from harness.core.trajectory import Solution, Trajectory

#: Bracketing grid density for crossings; each bracket is then refined by Brent's method.
SCAN_POINTS_PER_UNIT_TIME = 32
#: Density of the grid on which a run mean is taken (trapezoid rule); the motions have periods
#: of order 2 pi, so this resolves every harmonic that matters to the crossing level.
MEAN_POINTS_PER_UNIT_TIME = 64


#: Bracketing points per expected period at least, when the motion is faster than tau ~ 1.
SCAN_POINTS_PER_PERIOD = 64


def upward_crossings(
    solution: Solution, signal: str, *, level: float = 0.0, t_start: float = 0.0, period: float | None = None
) -> np.ndarray:
    """Times in [t_start, t_end] at which ``signal`` crosses ``level`` upwards.

    Sign changes are bracketed on a grid of `SCAN_POINTS_PER_UNIT_TIME` points per unit of
    tau (the motions have periods of order 2 pi), or `SCAN_POINTS_PER_PERIOD` per ``period``
    where that is denser (a large-amplitude hardening oscillator can be 500 times faster), and
    located to machine precision by Brent's method on the solution's dense form.
    """
    t_end = solution.t_end
    density = SCAN_POINTS_PER_UNIT_TIME if period is None else max(SCAN_POINTS_PER_UNIT_TIME, SCAN_POINTS_PER_PERIOD / period)
    grid = np.linspace(t_start, t_end, max(3, int(np.ceil((t_end - t_start) * density)) + 1))
    values = solution.evaluate(grid)[signal] - level
    indices = np.flatnonzero((values[:-1] < 0.0) & (values[1:] >= 0.0))

    def shifted(t: float) -> float:
        return float(solution.evaluate(np.array([t]))[signal][0] - level)

    return np.array(
        [optimize.brentq(shifted, grid[i], grid[i + 1], xtol=1e-15, rtol=4 * np.finfo(float).eps) for i in indices]
    )


def measured_period(solution: Solution, signal: str = "x", *, level: float = 0.0, period: float | None = None) -> float:
    """Mean interval between upward crossings of ``level``; NaN if fewer than two.

    ``period``, the expected period, sets the bracketing density (`upward_crossings`).
    """
    crossings = upward_crossings(solution, signal, level=level, period=period)
    if crossings.size < 2:
        return float("nan")
    return float((crossings[-1] - crossings[0]) / (crossings.size - 1))


def run_mean(solution: Solution, signal: str) -> float:
    """The mean of ``signal`` over [0, t_end] (trapezoid rule on the dense form)."""
    grid = np.linspace(0.0, solution.t_end, int(math.ceil(solution.t_end * MEAN_POINTS_PER_UNIT_TIME)) + 1)
    return float(integrate.trapezoid(solution.evaluate(grid)[signal], grid) / solution.t_end)


def longitudinal_and_swing_periods(solution: Solution) -> dict[str, float]:
    """{"z": T_z, "phi": T_phi} of a pendulum solution (signals z = z1 + z2 and phi); NaN where
    a signal crosses its level fewer than twice.

    z has an offset and a 2 Omega_phi ripple, so T_z is measured at the run mean of z. It is a
    coarse measure where the ripple is large: at Fig. 6 the single intervals scatter by +-10 %
    and T_z over 10, 10.5 and 40 swings was 6.169, 6.208 and 6.176. T_phi is steady (8.85295
    over 10 and 10.5 swings).
    """
    return {
        "z": measured_period(solution, "z", level=run_mean(solution, "z")),
        "phi": measured_period(solution, "phi"),
    }


def sampled_upward_crossings(samples: Trajectory, signal: str, *, level: float = 0.0) -> np.ndarray:
    """Times at which ``signal`` of ``samples`` crosses ``level`` upwards, each located by linear
    interpolation between the two samples that bracket it (the rule of `upward_crossings`:
    below the level, then at or above it)."""
    t, values = samples.t, samples[signal] - level
    i = np.flatnonzero((values[:-1] < 0.0) & (values[1:] >= 0.0))
    return t[i] + (t[i + 1] - t[i]) * (-values[i]) / (values[i + 1] - values[i])


def sampled_mean(samples: Trajectory, signal: str) -> float:
    """The mean of ``signal`` over the samples' own span (trapezoid rule); NaN for one sample."""
    span = samples.t[-1] - samples.t[0]
    if not span > 0.0:
        return float("nan")
    return float(integrate.trapezoid(samples[signal], samples.t) / span)


def sampled_period(samples: Trajectory, signal: str, *, level: float = 0.0) -> float:
    """Mean interval between upward crossings of ``level`` in the samples
    (`sampled_upward_crossings`); NaN if fewer than two, or if the samples lack ``signal``."""
    if signal not in samples.signals or not math.isfinite(level):
        return float("nan")
    crossings = sampled_upward_crossings(samples, signal, level=level)
    if crossings.size < 2:
        return float("nan")
    return float((crossings[-1] - crossings[0]) / (crossings.size - 1))


def sampled_longitudinal_and_swing_periods(samples: Trajectory) -> dict[str, float]:
    """`longitudinal_and_swing_periods` of a pendulum's samples (a data file): T_z at the samples'
    mean of z, T_phi at 0, each NaN where the samples lack the signal or cross fewer than twice."""
    level = sampled_mean(samples, "z") if "z" in samples.signals else float("nan")
    return {"z": sampled_period(samples, "z", level=level), "phi": sampled_period(samples, "phi")}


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


#: Floor of the drawn log10 |error|: below double-precision round-off of order-one signals.
LOG_ERROR_FLOOR = 1e-16


def binned_log_error(
    full: Trajectory, grid: np.ndarray, at_grid: Trajectory, signals, *, floor: float = LOG_ERROR_FLOOR
) -> Trajectory:
    """log10 of the largest |error| in each bin of ``grid``, floored at ``floor``.

    Bin k holds the times closer to grid[k] than to its neighbours. Its value is the maximum of
    |``full``| over the full-resolution samples in the bin and of |``at_grid``| at grid[k], so a
    sign change inside a bin never dives to -inf and no peak between grid points is lost.

    Parameters
    ----------
    full : Trajectory
        The error at full resolution (e.g. every MuJoCo step).
    grid : ndarray
        The increasing display grid.
    at_grid : Trajectory
        The same error evaluated on ``grid``.
    signals : sequence of str
    floor : float
    """
    grid = np.asarray(grid, dtype=float)
    edges = 0.5 * (grid[1:] + grid[:-1])
    starts = np.searchsorted(full.t, np.concatenate([[-np.inf], edges]), side="left")
    counts = np.diff(np.append(starts, full.t.size))
    signals_out = {}
    for name in signals:
        magnitude = np.abs(full[name])
        binned = np.zeros(grid.size)
        occupied = counts > 0
        if magnitude.size:
            binned[occupied] = np.maximum.reduceat(magnitude, starts[occupied])
        largest = np.maximum(binned, np.abs(at_grid[name]))
        signals_out[name] = np.log10(np.maximum(largest, floor))
    return Trajectory(at_grid.source, grid, signals_out)
