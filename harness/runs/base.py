"""The one result type of every run, and the contract a system's runner meets.

A run is `prepare` (validate, without importing MuJoCo, so that a refusal is fast) followed by
`execute` (solve every source and compare). Its result, `Run`, is the seam every later layer
reads: each source's `Solution` and its `Trajectory` on the common grid, the metrics, the
flags, and the system's own figures in ``details``. It is picklable, so that a process pool or
a Dask worker can return one, and `Run.export` gives what a golden baseline stores.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar, cast

import numpy as np

from harness.compare.comparison import Comparison
from harness.compare.flags import Flag
from harness.compare.metrics import binned_log_error, difference
from harness.core.case import ScaledCase
from harness.core.errors import OptionError
from harness.core.trajectory import Solution, Trajectory
from harness.core.validation import require_run_length
from harness.core.version import library_versions
from harness.solvers.mujoco.options import MujocoOptions, Timestep

if TYPE_CHECKING:
    from harness.runs.data import ExternalData
    from harness.solvers.mujoco.engine import MujocoSolution


@dataclasses.dataclass(frozen=True)
class RunOptions:
    """What every system's run options hold; each system's options add their own choices.

    Attributes
    ----------
    periods : float
        Length of the run in the system's periods, in [1, 10000].
    mujoco : MujocoOptions
        Junction mass, integrator, timestep and step limit of the MuJoCo run.
    msm : bool
        Whether the MSM is among the sources (a scenario's ``run.sources`` may leave it out).
    """

    periods: float = 10.0
    mujoco: MujocoOptions = MujocoOptions()
    msm: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "periods", require_run_length(self.periods))


class Prepared(Protocol):
    """A validated case: what `execute` needs and every output may read."""

    @property
    def scaled(self) -> ScaledCase: ...

    @property
    def options(self) -> RunOptions: ...

    @property
    def timestep(self) -> Timestep: ...

    @property
    def t_end(self) -> float: ...

    @property
    def shortest_period(self) -> float:
        """The shortest period of the motion's linear modes: the unit of the display grid."""
        ...

    @property
    def signals(self) -> tuple[str, ...]:
        """The signals the run compares between sources, known before it runs (what a data
        file may hold and what `Run.signals` will be)."""
        ...

    @property
    def data(self) -> ExternalData | None:
        """A data file to compare as a source (``compare_with``), read and checked; or None."""
        ...


#: Display-grid points per shortest period: a sinusoid sampled so keeps every extremum, its
#: peak drawn within 1 - cos(pi/200) = 1.2e-4 of its height, and the 9th harmonic still gets 22
#: points per period.
POINTS_PER_PERIOD = 200
#: The display grid never exceeds this many points (about 500 periods at full density), so a
#: recording stays of ordinary size however long or finely stepped the run.
MAX_DISPLAY_POINTS = 100_001


def display_grid(t_end: float, shortest_period: float) -> np.ndarray:
    """The uniform grid of recordings and exports: `POINTS_PER_PERIOD` per shortest period,
    at most `MAX_DISPLAY_POINTS`, from 0 to ``t_end``."""
    points = min(int(np.ceil(t_end / shortest_period * POINTS_PER_PERIOD)) + 1, MAX_DISPLAY_POINTS)
    return np.linspace(0.0, t_end, max(points, 2))


def evaluate_within(solution: Solution, t: np.ndarray) -> Trajectory:
    """``solution`` at the times ``t``, NaN past its own end: a diverged MuJoCo run is cut
    there, and its Hermite splines must not be extrapolated into made-up motion."""
    inside = t <= solution.t_end
    if inside.all():
        return solution.evaluate(t)
    valid = solution.evaluate(t[inside])
    signals = {}
    for name, values in valid.signals.items():
        column = np.full(t.shape, np.nan)
        column[inside] = values
        signals[name] = column
    return Trajectory(valid.source, t, signals)


def resampled(samples: Trajectory, grid: np.ndarray) -> Trajectory:
    """``samples`` at the points of ``grid`` within their span, linear between samples: how a
    data file denser than the display grid is drawn."""
    t = grid[(grid >= samples.t[0]) & (grid <= samples.t[-1])]
    return Trajectory(samples.source, t, {name: np.interp(t, samples.t, values) for name, values in samples.signals.items()})


@dataclasses.dataclass(frozen=True)
class Display:
    """A run on its display grid: what recordings and exports hold.

    Attributes
    ----------
    grid : ndarray
        `display_grid` of the run.
    trajectories : mapping of str to Trajectory
        Every source evaluated on the grid from its dense form.
    errors : mapping of str to Trajectory
        source - reference on the grid, per compared signal (not for the reference).
    log_errors : mapping of str to Trajectory
        log10 of the largest |error| in each grid bin, taken over the full-resolution
        comparison grid (`harness.compare.metrics.binned_log_error`).
    sampled : tuple of str
        Sources with only some signals, off ``grid`` (data files): each holds only the signals it
        has, on its own times, or, where it has more samples than ``grid``, on the points of
        ``grid`` within its span (`resampled`).
    """

    grid: np.ndarray
    trajectories: Mapping[str, Trajectory]
    errors: Mapping[str, Trajectory]
    log_errors: Mapping[str, Trajectory]
    sampled: tuple[str, ...] = ()


PreparedT = TypeVar("PreparedT", bound=Prepared)
DetailsT = TypeVar("DetailsT")


@dataclasses.dataclass(frozen=True)
class RunExport:
    """A run's numbers as plain arrays and floats, as a golden baseline stores them.

    Attributes
    ----------
    t : ndarray
        The grid of the signals.
    signals : mapping of str to ndarray
        ``"<source>/<signal>"`` -> values on ``t``, for every source and compared signal.
    metrics : mapping of str to float
        ``"<source>/<metric>[/<signal>]"`` -> value (NaN where a source cannot have it).
    versions : mapping of str to str
        Versions of the harness and the libraries whose numbers it depends on.
    """

    t: np.ndarray
    signals: Mapping[str, np.ndarray]
    metrics: Mapping[str, float]
    versions: Mapping[str, str]


@dataclasses.dataclass(frozen=True)
class Run(Generic[PreparedT, DetailsT]):
    """Everything a run produced; the outputs (summary, recording, exports) only read this.

    Attributes
    ----------
    system : str
        The system's name (`harness.systems.registry.SYSTEMS`).
    prepared : Prepared
        The validated case and options.
    solutions : mapping of str to Solution
        Every source's dense solution, by source name; "reference" and "mujoco" always, "msm"
        where the MSM applies. Later computed sources join the same mapping; a data file,
        which has no dense form, is in ``comparison.samples`` instead.
    comparison : Comparison
        Trajectories and errors on the common grid, and each source's metrics.
    flags : tuple of Flag
    details : system-specific
        The system's own figures (predicted errors, measured periods, ...).
    wall_seconds : float
    """

    system: str
    prepared: PreparedT
    solutions: Mapping[str, Solution]
    comparison: Comparison
    flags: tuple[Flag, ...]
    details: DetailsT
    wall_seconds: float

    @property
    def sources(self) -> tuple[str, ...]:
        """The computed sources, then the sampled ones (a data file)."""
        return tuple(self.solutions) + tuple(s for s in self.comparison.samples if s not in self.solutions)

    @property
    def signals(self) -> tuple[str, ...]:
        """The compared signals of this run (`Comparison.signals`)."""
        return self.comparison.signals

    @property
    def trajectories(self) -> Mapping[str, Trajectory]:
        return self.comparison.trajectories

    @property
    def mujoco(self) -> MujocoSolution:
        return cast("MujocoSolution", self.solutions["mujoco"])

    def display(self, signals: Sequence[str]) -> Display:
        """The run on its `display_grid`; the metrics stay those of the full-resolution comparison.

        A data file with no more samples than the grid is drawn on its own samples, not
        interpolated: its error is the one its metrics measure, sample by sample, and its log
        error is that error's, unbinned. A denser file is drawn on the grid (`resampled`), so
        that a recording stays of the grid's size however many rows the file has; its log error
        is still the largest over every sample in each bin.
        """
        signals = self._checked_signals(signals)
        grid = display_grid(self.prepared.t_end, self.prepared.shortest_period)
        trajectories = {source: evaluate_within(solution, grid) for source, solution in self.solutions.items()}
        reference = trajectories["reference"]
        errors = {s: difference(trajectories[s], reference, signals) for s in trajectories if s != "reference"}
        log_errors = {
            source: binned_log_error(self.comparison.errors[source], grid, errors[source], signals) for source in errors
        }
        for source, samples in self.comparison.samples.items():
            error = self.comparison.errors[source]
            present = list(error.signals)
            if samples.t.size > grid.size:
                drawn = trajectories[source] = resampled(samples, grid)
                errors[source] = difference(drawn, self.solutions["reference"].evaluate(drawn.t), present)
                log_errors[source] = binned_log_error(error, drawn.t, errors[source], present)
            else:
                trajectories[source], errors[source] = samples, error
                # Each sample is its own bin: the log of its own |error|, floored.
                log_errors[source] = binned_log_error(error, samples.t, error, present)
        return Display(
            grid=grid,
            trajectories=trajectories,
            errors=errors,
            log_errors=log_errors,
            sampled=tuple(self.comparison.samples),
        )

    def _checked_signals(self, signals: Sequence[str]) -> list[str]:
        """``signals`` as a list of this run's signals, or `OptionError` naming them (a lone
        string is refused, not read as its letters)."""
        valid = ", ".join(self.signals)
        if isinstance(signals, str) or not isinstance(signals, Sequence) or not all(isinstance(n, str) for n in signals):
            raise OptionError(f"signals must be a list of signal names among {valid}, got {signals!r}", field="signals")
        unknown = [name for name in signals if name not in self.signals]
        if unknown:
            raise OptionError(f"signals must be among {valid} (this run's), got {unknown[0]!r}", field="signals")
        return list(signals)

    def export(self, signals: Sequence[str], grid: np.ndarray | None = None) -> RunExport:
        """The signals of every computed source on ``grid`` (default: the comparison grid), the
        metrics of every source (a data file's included, NaN where it has none) and the
        versions. A data file's samples stay on their own times: ``comparison.samples``.

        Raises `harness.core.errors.OptionError` for a signal this run does not compare
        (`Run.signals`) or a lone string instead of a list.
        """
        signals = self._checked_signals(signals)
        if grid is None:
            trajectories = self.comparison.trajectories
            t = self.comparison.grid
        else:
            t = np.asarray(grid, dtype=float)
            trajectories = {source: evaluate_within(solution, t) for source, solution in self.solutions.items()}
        values = {f"{source}/{name}": trajectory[name] for source, trajectory in trajectories.items() for name in signals}
        return RunExport(t=t, signals=values, metrics=self.flat_metrics(), versions=library_versions())

    def flat_metrics(self) -> dict[str, float]:
        """Every source's metrics as ``"<source>/<metric>[/<signal>]"`` -> float (NaN where none)."""
        metrics: dict[str, float] = {}
        for source, measured in self.comparison.metrics.items():
            for field in dataclasses.fields(measured):
                value: Any = getattr(measured, field.name)
                if isinstance(value, Mapping):
                    metrics.update({f"{source}/{field.name}/{k}": float(v) for k, v in value.items()})
                else:
                    metrics[f"{source}/{field.name}"] = float(value)
        return metrics
