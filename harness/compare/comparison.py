"""Comparison of every source against the reference on one common time grid.

The grid is the MuJoCo sample times; every other source is evaluated there from its dense
output or its formula. Errors are max |source - reference| per signal, over the whole run
and over the first exact period.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from harness.compare.metrics import difference, max_abs_difference, measured_period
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
        Mean interval between upward zero crossings of x on the dense form.
    amplitude : float
        max |x| over the run.
    energy_drift : float
        max |E(t) - E(0)| over the run.
    """

    errors: dict[str, float]
    first_period_errors: dict[str, float]
    period: float
    amplitude: float
    energy_drift: float


@dataclasses.dataclass(frozen=True)
class Comparison:
    """Trajectories and errors on the common grid, and the metrics of every source."""

    grid: np.ndarray
    trajectories: Mapping[str, Trajectory]
    errors: Mapping[str, Trajectory]
    metrics: Mapping[str, SourceMetrics]


def compare(
    reference: Solution,
    sources: Sequence[Solution],
    *,
    grid: np.ndarray,
    first_period: float,
    signals: Sequence[str],
    energy: Callable[[Trajectory], np.ndarray],
    position: str = "x",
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
        ``position`` (it sets the crossing scan, `harness.compare.metrics.upward_crossings`).
    signals : sequence of str
        The signals compared (oscillator: z1, z2, x).
    energy : callable
        The energy of a trajectory on the grid, used where it has no "energy" signal.
    position : str
        The signal whose zero crossings and extremes give period and amplitude.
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
            period=measured_period(solution, position, period=first_period),
            amplitude=float(np.max(np.abs(on_grid[position]))),
            energy_drift=float(np.max(np.abs(e - e[0]))),
        )
    return Comparison(grid=np.asarray(grid), trajectories=trajectories, errors=errors, metrics=metrics)
