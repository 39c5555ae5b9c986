"""Measurements on solutions: periods, amplitudes, drifts, errors.

A period measured on a trajectory comes from the frequency estimator
(`harness.compare.frequency`): the trajectory on a uniform grid, its fundamental located by
refined Fourier analysis near the expected frequency and fitted with its combination lines,
with an uncertainty (`MeasuredPeriod`). The mean interval between upward crossings is kept
beside it as a cross-check only (``crossings``): at Fig. 6 it is off by 3.3e-3 in T_z, where
the 2 Omega_phi ripple moves the crossings of z (measured against a 320-swing fit).

Every measurement of a computed source works on a `harness.core.trajectory.Solution`, i.e. on
its dense form, never on linear interpolation of samples. A data file (`harness.runs.data`)
has no dense form: its periods are measured on its own samples (`sampled_periods`),
resampled linearly onto a uniform grid where they are not uniform.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy import integrate

from harness.compare.frequency import (
    COMBINATION_ORDER,
    RESOLVED_BINS,
    closest_resonance,
    estimate_fundamentals,
    naff_lines,
)
from harness.core.trajectory import Solution, Trajectory

#: Bracketing grid density for crossings; each bracket is then refined by Brent's method.
SCAN_POINTS_PER_UNIT_TIME = 32
#: Density of the grid on which a run mean is taken (trapezoid rule); the motions have periods
#: of order 2 pi, so this resolves every harmonic that matters to the crossing level.
MEAN_POINTS_PER_UNIT_TIME = 64


#: Bracketing points per expected period at least, when the motion is faster than tau ~ 1.
SCAN_POINTS_PER_PERIOD = 64
#: Illinois steps at most (`upward_crossings`); it converges in ~10 from a bracket of 1/32.
MAX_REFINEMENTS = 60

#: The estimator's grid: points per unit of tau, and per expected period where that is denser.
#: 8 per unit keeps lines up to 25 rad per unit of tau below Nyquist (the pendulum's order-5
#: combinations reach ~ 6); 64 per period keeps 32 harmonics of a fast oscillator.
ESTIMATOR_POINTS_PER_UNIT_TIME = 8
ESTIMATOR_POINTS_PER_PERIOD = 64
#: At most this many points: a long run's estimate is then on a coarser grid (still 64 per period
#: for runs up to 3000 periods).
ESTIMATOR_MAX_POINTS = 200_001
#: Order of the pendulum's combination lines (`harness.compare.frequency.COMBINATION_ORDER`).
PENDULUM_ORDER = COMBINATION_ORDER
#: Harmonics fitted for a single mode: 9 left 3e-10 of the period at lam = 8, b0 = 0.3
#: (tests/test_reference.py), 15 leaves round-off.
HARMONIC_ORDER = 15
#: A signal that moves less than this (max |y - mean y|) has no period to measure (phi of a
#: purely radial motion is 0 to round-off).
STILL = 1e-12
#: The fewest expected periods a window must span for its fundamental to be measured. The
#: estimator tells lines apart by their spacing in units of the window's resolution 2 pi / T_run:
#: over one period the fundamental sits one bin from the mean (its line at 0) and the fit slides
#: onto neither (measured: a run of one period of fig2b gave 9.19 against the exact 5.65, with an
#: uncertainty of 3e-8); over two it is two bins away, and over 1.5 periods a pure sinusoid is
#: already found to 2e-14. Shorter windows report no period (NaN, "n/a").
MIN_CYCLES = 2.0


@dataclasses.dataclass(frozen=True)
class MeasuredPeriod:
    """A period measured on a trajectory (module docstring).

    Attributes
    ----------
    value : float
        From the frequency estimator; NaN where it cannot be measured.
    uncertainty : float
        The estimator's (`harness.compare.frequency.FundamentalsEstimate.uncertainties`).
    crossings : float
        Mean interval between upward crossings of the signal's level (its run mean for z of the
        pendulum, 0 otherwise): the cross-check; NaN with fewer than two crossings.
    resolved : bool
        Whether the lowest internal resonance leaves the lines 3 bins apart (for one mode, always).
    """

    value: float
    uncertainty: float
    crossings: float
    resolved: bool = True


def upward_crossings(
    solution: Solution, signal: str, *, level: float = 0.0, t_start: float = 0.0, period: float | None = None
) -> np.ndarray:
    """Times in [t_start, t_end] at which ``signal`` crosses ``level`` upwards.

    Sign changes are bracketed on a grid of `SCAN_POINTS_PER_UNIT_TIME` points per unit of
    tau (the motions have periods of order 2 pi), or `SCAN_POINTS_PER_PERIOD` per ``period``
    where that is denser (a large-amplitude hardening oscillator can be 500 times faster), and
    located to machine precision by the Illinois method on the solution's dense form, all
    brackets at once (one dense evaluation of every bracket per step: a scalar root finder per
    crossing was measured to cost more than the pendulum's reference solve itself).
    """
    t_end = solution.t_end
    density = SCAN_POINTS_PER_UNIT_TIME if period is None else max(SCAN_POINTS_PER_UNIT_TIME, SCAN_POINTS_PER_PERIOD / period)
    grid = np.linspace(t_start, t_end, max(3, int(np.ceil((t_end - t_start) * density)) + 1))
    values = solution.evaluate(grid)[signal] - level
    indices = np.flatnonzero((values[:-1] < 0.0) & (values[1:] >= 0.0))
    low, high = grid[indices], grid[indices + 1]
    f_low, f_high = values[indices], values[indices + 1]
    # Illinois (regula falsi halving the weight of a retained end): superlinear, and the bracket
    # (below, then at or above) is kept, so every crossing stays the one the scan found.
    side = np.zeros(low.size, dtype=int)
    for _ in range(MAX_REFINEMENTS):
        active = (high - low) > 4.0 * np.finfo(float).eps * np.maximum(np.abs(high), 1.0)
        if not active.any():
            break
        guess = np.clip(high - f_high * (high - low) / (f_high - f_low), low, high)
        value = np.zeros_like(guess)
        value[active] = solution.evaluate(guess[active])[signal] - level
        below = active & (value < 0.0)
        above = active & ~below
        low, f_low = np.where(below, guess, low), np.where(below, value, f_low)
        high, f_high = np.where(above, guess, high), np.where(above, value, f_high)
        f_high = np.where(below & (side == -1), 0.5 * f_high, f_high)
        f_low = np.where(above & (side == 1), 0.5 * f_low, f_low)
        side = np.where(below, -1, np.where(above, 1, side))
        # An exact hit ends its bracket: the crossing is that point.
        hit = above & (value == 0.0)
        low = np.where(hit, high, low)
    return high


def _mean_interval(crossings: np.ndarray) -> float:
    if crossings.size < 2:
        return float("nan")
    return float((crossings[-1] - crossings[0]) / (crossings.size - 1))


def crossing_period(solution: Solution, signal: str = "x", *, level: float = 0.0, period: float | None = None) -> float:
    """Mean interval between upward crossings of ``level``; NaN if fewer than two (the cross-check).

    ``period``, the expected period, sets the bracketing density (`upward_crossings`).
    """
    return _mean_interval(upward_crossings(solution, signal, level=level, period=period))


def run_mean(solution: Solution, signal: str) -> float:
    """The mean of ``signal`` over [0, t_end] (trapezoid rule on the dense form)."""
    grid = np.linspace(0.0, solution.t_end, int(math.ceil(solution.t_end * MEAN_POINTS_PER_UNIT_TIME)) + 1)
    return float(integrate.trapezoid(solution.evaluate(grid)[signal], grid) / solution.t_end)


def estimator_grid(t_start: float, t_end: float, period: float) -> np.ndarray:
    """The uniform grid the estimator reads a dense solution on (`ESTIMATOR_POINTS_PER_UNIT_TIME`)."""
    span = t_end - t_start
    density = max(ESTIMATOR_POINTS_PER_UNIT_TIME, ESTIMATOR_POINTS_PER_PERIOD / period)
    return np.linspace(t_start, t_end, min(max(int(math.ceil(span * density)) + 1, 64), ESTIMATOR_MAX_POINTS))


def estimated_periods(
    t: np.ndarray, signals: Sequence[np.ndarray], expected: Sequence[float], *, order: int
) -> list[tuple[float, float, bool]]:
    """(period, uncertainty, resolved) of each fundamental, fundamental i located on signal i near
    the expected period ``expected[i]`` and all fitted together (`estimate_fundamentals`).

    A fundamental whose signal does not move (`STILL`) or is not finite, or whose expected period
    the window spans fewer than `MIN_CYCLES` times, is NaN and left out of the fit.
    """
    nan = (float("nan"), float("nan"), False)
    # A window a hair short of MIN_CYCLES periods by the rounding of its end still measures.
    span = (t[-1] - t[0]) * (1.0 + 1e-9)
    moving = [
        i
        for i, y in enumerate(signals)
        if np.all(np.isfinite(y))
        and float(np.max(np.abs(y - np.mean(y)))) > STILL
        and math.isfinite(expected[i])
        and span >= MIN_CYCLES * expected[i]
    ]
    if not moving:
        return [nan] * len(signals)
    guesses = []
    for i in moving:
        lines = np.array(naff_lines(t, signals[i], minimum=math.pi / expected[i]))
        guesses.append(float(lines[np.argmin(np.abs(lines - 2.0 * math.pi / expected[i]))]))
    estimate = estimate_fundamentals(t, [signals[i] for i in moving], guesses, order=order)
    # Resolved where the lowest resonance keeps its lines 3 bins apart at the fitted and at the
    # expected frequencies both: near 4 w^2 = 1 the fit itself can slide onto the wrong line.
    expected_resonance = closest_resonance([2.0 * math.pi / expected[i] for i in moving])
    resolved = bool(estimate.resolved and expected_resonance >= RESOLVED_BINS * estimate.resolution)
    results = [nan] * len(signals)
    for k, i in enumerate(moving):
        results[i] = (estimate.periods[k], estimate.period_uncertainties[k], resolved)
    return results


def mode_period(solution: Solution, signal: str = "x", *, period: float) -> MeasuredPeriod:
    """The period of a one-mode motion's ``signal`` near the expected ``period``: the estimator's
    fundamental with its harmonics (`HARMONIC_ORDER`), and the crossings of 0 beside it."""
    t = estimator_grid(0.0, solution.t_end, period)
    ((value, uncertainty, resolved),) = estimated_periods(t, [solution.evaluate(t)[signal]], [period], order=HARMONIC_ORDER)
    return _checked(value, uncertainty, crossing_period(solution, signal, period=period), resolved)


def longitudinal_and_swing_periods(solution: Solution, expected: tuple[float, float]) -> dict[str, MeasuredPeriod]:
    """{"z": T_z, "phi": T_phi} of a pendulum solution (signals z = z1 + z2 and phi).

    Both fundamentals are fitted to z and phi together (`estimated_periods`), located near the
    ``expected`` (longitudinal, swing) periods (e.g. the linear ones). The crossings are of z
    at its run mean and of phi at 0; the 2 Omega_phi ripple of z biases them (module docstring).
    """
    t = estimator_grid(0.0, solution.t_end, min(expected))
    values = solution.evaluate(t)
    z, phi = estimated_periods(t, [values["z"], values["phi"]], expected, order=PENDULUM_ORDER)
    crossings = {
        "z": crossing_period(solution, "z", level=run_mean(solution, "z")),
        "phi": crossing_period(solution, "phi"),
    }
    return {name: _checked(v, u, crossings[name], r) for name, (v, u, r) in (("z", z), ("phi", phi))}


def _checked(value: float, uncertainty: float, crossings: float, resolved: bool) -> MeasuredPeriod:
    """A `MeasuredPeriod`; where the lines are not resolved, its uncertainty also covers the
    crossings' period: there the fit can lock onto a wrong line (measured at w = 0.46, Fig. 8's
    amplitudes: 16.2 against crossings 11.6 and a fit uncertainty of 1.2), and the crossings,
    biased but independent, bound how far."""
    if not resolved and math.isfinite(crossings):
        uncertainty = max(uncertainty, abs(value - crossings))
    return MeasuredPeriod(value, uncertainty, crossings, resolved)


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


def _uniform(samples: Trajectory, names: Sequence[str], period: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """The samples' ``names`` on a uniform grid (the estimator's Fourier step needs one): as they
    are if uniform, else linearly interpolated onto as many points; samples denser than
    `ESTIMATOR_MAX_POINTS` go onto the grid dense solutions are read on (`estimator_grid`), so a
    data file of millions of rows costs the estimator no more than a long run does."""
    t = samples.t
    if t.size > ESTIMATOR_MAX_POINTS:
        grid = estimator_grid(t[0], t[-1], period)
        return grid, [np.interp(grid, t, samples[name]) for name in names]
    steps = np.diff(t)
    if steps.size and np.ptp(steps) <= 1e-9 * steps.mean():
        return t, [samples[name] for name in names]
    grid = np.linspace(t[0], t[-1], t.size)
    return grid, [np.interp(grid, t, samples[name]) for name in names]


def sampled_periods(samples: Trajectory, expected: Mapping[str, float], *, order: int) -> dict[str, MeasuredPeriod]:
    """The periods of a data file's samples, one per signal of ``expected`` (signal -> expected
    period), fitted together (`estimated_periods`); NaN for a signal the samples lack, or if
    they are too few (16) for the estimator. The crossings, by linear interpolation of the
    samples (`sampled_upward_crossings`), are at the samples' mean of z and at 0 otherwise."""
    nan = MeasuredPeriod(float("nan"), float("nan"), float("nan"), False)
    present = [name for name in expected if name in samples.signals]
    result = dict.fromkeys(expected, nan)
    if not present or samples.t.size < 16:
        return result
    t, values = _uniform(samples, present, min(expected[name] for name in present))
    estimates = estimated_periods(t, values, [expected[name] for name in present], order=order)
    for name, (value, uncertainty, resolved) in zip(present, estimates):
        level = sampled_mean(samples, name) if name == "z" else 0.0
        crossings = _mean_interval(sampled_upward_crossings(samples, name, level=level))
        result[name] = _checked(value, uncertainty, crossings, resolved)
    return result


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
