"""Comparison of every source against the reference on one common time grid.

The grid is the MuJoCo sample times; every other source is evaluated there from its dense
output or its formula. Errors are max |source - reference| per signal, over the whole run
and over the first exact period.

Sampled data (a file given with ``--compare-with``, `harness.runs.data`) has no dense form: it
is compared on its own times, where the reference's dense solution is evaluated, without
resampling. What it cannot have (a signal it lacks; the energy drift, without velocities) is
NaN in its metrics, "n/a" in the summaries.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from harness.compare.metrics import HARMONIC_ORDER, MeasuredPeriod, difference, max_abs_difference, mode_period, sampled_periods
from harness.core.trajectory import Solution, Trajectory


@dataclasses.dataclass(frozen=True)
class SourceMetrics:
    """What is measured on one source.

    Attributes
    ----------
    errors : dict
        max |source - reference| per compared signal over the run.
    first_period_errors : dict
        The same over the first exact period.
    period : float
        The period of ``position`` from the frequency estimator on the dense form
        (`harness.compare.metrics.mode_period`; for sampled data on its samples,
        `harness.compare.metrics.sampled_periods`).
    period_uncertainty : float
        The estimator's uncertainty of ``period``.
    period_crossings : float
        Mean interval between upward zero crossings: the cross-check.
    amplitude : float
        max |x| over the run.
    energy_drift : float
        max |E(t) - E(0)| over the run.

    NaN stands for what a source cannot have: a signal a data file lacks, the energy drift of
    data without velocities, a period with fewer than two crossings.
    """

    errors: dict[str, float]
    first_period_errors: dict[str, float]
    period: float
    period_uncertainty: float
    period_crossings: float
    amplitude: float
    energy_drift: float


def _period_fields(measured: MeasuredPeriod) -> dict[str, float]:
    return {"period": measured.value, "period_uncertainty": measured.uncertainty, "period_crossings": measured.crossings}


@dataclasses.dataclass(frozen=True)
class Comparison:
    """Trajectories and errors on the common grid, and the metrics of every source.

    Attributes
    ----------
    grid : ndarray
        The common times.
    trajectories : mapping of str to Trajectory
        Every computed source on ``grid``.
    errors : mapping of str to Trajectory
        source - reference per compared signal, on ``grid``; for sampled data, on its own
        times and only for the signals it has.
    metrics : mapping of str to SourceMetrics
        Every source's, the sampled data's included.
    samples : mapping of str to Trajectory
        Sampled data on its own times (not on ``grid``), by source name.
    signals : tuple of str
        The compared signals (the oscillator's z1 ... zN and x depend on its springs).
    """

    grid: np.ndarray
    trajectories: Mapping[str, Trajectory]
    errors: Mapping[str, Trajectory]
    metrics: Mapping[str, SourceMetrics]
    samples: Mapping[str, Trajectory] = dataclasses.field(default_factory=dict)
    signals: tuple[str, ...] = ()


def compare_samples(
    reference: Solution, samples: Trajectory, *, first_period: float, signals: Sequence[str], position: str
) -> tuple[Trajectory, SourceMetrics]:
    """(samples - reference on the samples' own times, the samples' metrics).

    The reference is evaluated at the samples' times from its dense form; the samples are not
    resampled. Signals the samples lack, and the energy drift (no velocities), are NaN; the
    period is measured on the samples (`harness.compare.metrics.sampled_periods`).
    """
    present = [name for name in signals if name in samples.signals]
    reference_at = reference.evaluate(samples.t)
    error = Trajectory(samples.source, samples.t, {name: samples[name] - reference_at[name] for name in present})
    nan = float("nan")

    def largest(mask: np.ndarray) -> dict[str, float]:
        return {
            name: float(np.max(np.abs(error[name][mask]))) if name in present and mask.any() else nan for name in signals
        }

    everywhere = np.ones(samples.t.shape, bool)
    metrics = SourceMetrics(
        errors=largest(everywhere),
        first_period_errors=largest(samples.t <= first_period),
        **_period_fields(sampled_periods(samples, {position: first_period}, order=HARMONIC_ORDER)[position]),
        amplitude=float(np.max(np.abs(samples[position]))) if position in samples.signals else nan,
        energy_drift=nan,
    )
    return error, metrics


def compare(
    reference: Solution,
    sources: Sequence[Solution],
    *,
    grid: np.ndarray,
    first_period: float,
    signals: Sequence[str],
    energy: Callable[[Trajectory], np.ndarray],
    position: str = "x",
    data: Sequence[Trajectory] = (),
) -> Comparison:
    """Evaluate every solution on ``grid`` and measure it against ``reference``.

    Parameters
    ----------
    reference, sources : Solution
        The reference and the sources to compare with it.
    grid : ndarray
        The common times.
    first_period : float
        Length of the window of the first-period errors, and the expected period of
        ``position`` (where the estimator looks for it, `harness.compare.metrics.mode_period`).
    signals : sequence of str
        The signals compared (oscillator: z1, z2, x).
    energy : callable
        The energy of a trajectory on the grid, used where it has no "energy" signal.
    position : str
        The signal whose fundamental and extremes give period and amplitude.
    data : sequence of Trajectory
        Sampled sources (data files) on their own times, each named by its ``source``, with any
        of ``signals``: compared on their own times (`compare_samples`).
    """
    trajectories = {s.source: s.evaluate(grid) for s in (reference, *sources)}
    reference_on_grid = trajectories[reference.source]
    errors: dict[str, Trajectory] = {}
    metrics: dict[str, SourceMetrics] = {}
    for solution in (reference, *sources):
        on_grid = trajectories[solution.source]
        if solution is not reference:
            errors[solution.source] = difference(on_grid, reference_on_grid, signals)
        e = on_grid["energy"] if "energy" in on_grid.signals else energy(on_grid)
        metrics[solution.source] = SourceMetrics(
            errors=max_abs_difference(on_grid, reference_on_grid, signals),
            first_period_errors=max_abs_difference(on_grid, reference_on_grid, signals, t_max=first_period),
            **_period_fields(mode_period(solution, position, period=first_period)),
            amplitude=float(np.max(np.abs(on_grid[position]))),
            energy_drift=float(np.max(np.abs(e - e[0]))),
        )
    for samples in data:
        errors[samples.source], metrics[samples.source] = compare_samples(
            reference, samples, first_period=first_period, signals=signals, position=position
        )
    return Comparison(
        grid=np.asarray(grid),
        trajectories=trajectories,
        errors=errors,
        metrics=metrics,
        samples={samples.source: samples for samples in data},
        signals=tuple(signals),
    )
