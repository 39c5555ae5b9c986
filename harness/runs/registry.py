"""How each system is run: one `Runner` per system, keyed by the system's name, from its
registration in the runs layer (an entry point of group ``harness.runners``, or a
``HARNESS_PLUGINS`` object's ``runner``: `harness.core.plugins`)."""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Callable, Mapping
from typing import Generic, Protocol, TypeVar

from harness.core.case import ScaledCase
from harness.core.plugins import Registry
from harness.runs.base import Prepared, Run, RunOptions
from harness.solvers.mujoco.options import MujocoOptions
from harness.systems.base import System

OptionsT = TypeVar("OptionsT", bound=RunOptions)
OptionsT_co = TypeVar("OptionsT_co", bound=RunOptions, covariant=True)
PreparedT = TypeVar("PreparedT", bound=Prepared)


class MakeOptions(Protocol[OptionsT_co]):
    """(periods, MujocoOptions, msm=bool, **choices) -> the system's options; every choice of
    `Runner.choices` is given, as a member of its enum."""

    def __call__(self, periods: float, mujoco: MujocoOptions, *, msm: bool, **choices: enum.Enum) -> OptionsT_co: ...


@dataclasses.dataclass(frozen=True)
class Runner(Generic[OptionsT, PreparedT]):
    """One system's run: its options, `prepare` and `execute`.

    Attributes
    ----------
    system : System
    choices : mapping of str to enum member
        The system's own run options beyond the shared ones (periods, MuJoCo), each an enum:
        its default member (the choice's type is the member's).
    make_options : MakeOptions
        (periods, MujocoOptions, msm=bool, **choices) -> the system's options dataclass.
    prepare : callable
        (ScaledCase, options) -> prepared run; raises `harness.core.errors.HarnessInputError`.
    execute : callable
        Prepared run -> `Run` (imports MuJoCo).
    prepared_type : type
        The type ``prepare`` returns.
    """

    system: System
    choices: Mapping[str, enum.Enum]
    make_options: MakeOptions[OptionsT]
    prepare: Callable[[ScaledCase, OptionsT], PreparedT]
    execute: Callable[[PreparedT], Run]
    prepared_type: type[PreparedT]


RUNNERS: Mapping[str, Runner] = Registry("harness.runners", "runner", Runner, lambda runner: runner.system.name)


def runner_of(prepared: Prepared) -> Runner:
    """The runner whose `prepare` made ``prepared``."""
    for runner in RUNNERS.values():
        if isinstance(prepared, runner.prepared_type):
            return runner
    raise TypeError(f"prepared must come from a runner's prepare, got {type(prepared).__name__}")
