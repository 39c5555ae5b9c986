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
from harness.core.case import ScaledCase
from harness.core.trajectory import Solution, Trajectory
from harness.core.version import library_versions
from harness.solvers.mujoco.options import MujocoOptions, Timestep

if TYPE_CHECKING:
    from harness.solvers.mujoco.engine import MujocoSolution


class RunOptions(Protocol):
    """What every system's run options hold."""

    @property
    def periods(self) -> float: ...

    @property
    def mujoco(self) -> MujocoOptions: ...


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
        where the MSM applies. Later sources join the same mapping.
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
        return tuple(self.solutions)

    @property
    def trajectories(self) -> Mapping[str, Trajectory]:
        return self.comparison.trajectories

    @property
    def mujoco(self) -> MujocoSolution:
        return cast("MujocoSolution", self.solutions["mujoco"])

    def export(self, signals: Sequence[str], grid: np.ndarray | None = None) -> RunExport:
        """The signals of every source on ``grid`` (default: the comparison grid), the metrics
        and the versions."""
        if grid is None:
            trajectories = self.comparison.trajectories
            t = self.comparison.grid
        else:
            t = np.asarray(grid, dtype=float)
            trajectories = {source: solution.evaluate(t) for source, solution in self.solutions.items()}
        values = {f"{source}/{name}": trajectory[name] for source, trajectory in trajectories.items() for name in signals}
        metrics: dict[str, float] = {}
        for source, measured in self.comparison.metrics.items():
            for field in dataclasses.fields(measured):
                value: Any = getattr(measured, field.name)
                if isinstance(value, Mapping):
                    metrics.update({f"{source}/{field.name}/{k}": float(v) for k, v in value.items()})
                else:
                    metrics[f"{source}/{field.name}"] = float(value)
        return RunExport(t=t, signals=values, metrics=metrics, versions=library_versions())
