"""What a section of the validation report is, and what it is given.

Each section of ``harness validate`` is one module of `harness.report` with a function
``build(context: Context) -> Section``: it runs its study (`harness.studies`), draws its
figures into ``context.out`` (`save_figure`), and returns its Markdown body, the numbers it
quotes (they go to ``report.json`` unchanged) and its goals. A section never types a number
into its Markdown by hand: it formats the numbers it returns.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import enum
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any


@dataclasses.dataclass(frozen=True)
class Context:
    """What every section is given.

    Attributes
    ----------
    out : Path
        The report's folder (exists); figures and recordings go straight into it.
    quick : bool
        Lower resolution everywhere (`harness validate --quick`, under 60 s in all).
    executor : Executor or None
        Where sweeps of independent points run (`harness.studies.sweep.sweep`): a process
        pool, a Dask client's executor, or None for in-process.
    threads : int
        Threads for MuJoCo batches (`mujoco.rollout`), the ``--jobs`` count.
    """

    out: Path
    quick: bool
    executor: concurrent.futures.Executor | None
    threads: int = 1


@dataclasses.dataclass(frozen=True)
class Figure:
    """A PNG in the report folder: its file name (relative to ``out``) and caption."""

    file: str
    caption: str


@dataclasses.dataclass(frozen=True)
class Table:
    """A Markdown table; cells are already formatted strings."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]

    def markdown(self) -> str:
        def line(cells: Sequence[str]) -> str:
            return "| " + " | ".join(str(cell).replace("|", "\\|") for cell in cells) + " |"

        return "\n".join([line(self.header), line(["---"] * len(self.header)), *(line(row) for row in self.rows)])


class GoalSource(enum.Enum):
    """Where a goal's target comes from."""

    PAPER = "the paper"
    PHYSICS = "the physics"
    USER = "a user's need"


@dataclasses.dataclass(frozen=True)
class Goal:
    """A target a number should meet; a missed goal is reported, never an exit code.

    Attributes
    ----------
    name : str
        What is measured, e.g. "Richardson-corrected MuJoCo x error / amplitude, fig2a".
    value : float
    target : float
        The goal is met when ``value <= target``.
    source : GoalSource
        Where the target comes from.
    why : str
        The target's derivation or origin, in words (shown beside it in the report).
    by_construction : bool
        The number is made to meet the target (an advised run aims at it): a check of the
        construction, listed as a check, not as a goal.
    """

    name: str
    value: float
    target: float
    source: GoalSource
    why: str
    by_construction: bool = False

    @property
    def met(self) -> bool:
        return bool(self.value <= self.target)


@dataclasses.dataclass(frozen=True)
class Section:
    """One section of the report.

    Attributes
    ----------
    key : str
        Its key in ``report.json`` (``"time_histories"``, ``"fig3"``, ...).
    title : str
    body : str
        Markdown: paragraphs and tables (`Table.markdown`), figures excluded.
    figures : tuple of Figure
        Written into ``context.out``; the report embeds them after the body.
    numbers : mapping
        Every number the body quotes, JSON-serialisable (floats, ints, str, lists, dicts; NaN
        allowed and written as null).
    goals : tuple of Goal
        Its goals and its checks (`Goal.by_construction`).
    recordings : tuple of str
        ``.rrd`` files written into ``context.out`` (file names).
    wall_seconds : float
        Filled in by the report runner.
    """

    key: str
    title: str
    body: str
    figures: tuple[Figure, ...] = ()
    numbers: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    goals: tuple[Goal, ...] = ()
    recordings: tuple[str, ...] = ()
    wall_seconds: float = 0.0
