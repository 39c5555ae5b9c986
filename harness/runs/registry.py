"""How each system is run: one `Runner` per system, keyed by the system's name."""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Callable, Mapping
from typing import Any

from harness.core.case import ScaledCase
from harness.runs import oscillator, pendulum
from harness.runs.base import Prepared, Run
from harness.solvers.msm.oscillator import MsmOrder
from harness.solvers.msm.pendulum import Variant
from harness.systems.base import System
from harness.systems.registry import OSCILLATOR, PENDULUM


@dataclasses.dataclass(frozen=True)
class Runner:
    """One system's run: its options, `prepare` and `execute`.

    Attributes
    ----------
    system : System
    choices : mapping of str to enum member
        The system's own run options beyond the shared ones (periods, MuJoCo), each an enum:
        its default member (the choice's type is the member's).
    make_options : callable
        (periods, MujocoOptions, msm=bool, **choices) -> the system's options dataclass; every
        choice is given.
    prepare : callable
        (ScaledCase, options) -> prepared run; raises `harness.core.errors.HarnessInputError`.
    execute : callable
        Prepared run -> `Run` (imports MuJoCo).
    prepared_type : type
        The type ``prepare`` returns.
    """

    system: System
    choices: Mapping[str, enum.Enum]
    make_options: Callable[..., Any]
    prepare: Callable[[ScaledCase, Any], Prepared]
    execute: Callable[[Any], Run]
    prepared_type: type


RUNNERS: Mapping[str, Runner] = {
    OSCILLATOR.name: Runner(
        system=OSCILLATOR,
        choices={"msm_order": MsmOrder.SECOND},
        make_options=lambda periods, mujoco, *, msm, msm_order: oscillator.OscillatorOptions(
            periods=periods, msm_order=msm_order, mujoco=mujoco, msm=msm
        ),
        prepare=oscillator.prepare,
        execute=oscillator.execute,
        prepared_type=oscillator.PreparedOscillator,
    ),
    PENDULUM.name: Runner(
        system=PENDULUM,
        choices={"variant": Variant.PRINTED},
        make_options=lambda periods, mujoco, *, msm, variant: pendulum.PendulumOptions(
            periods=periods, variant=variant, mujoco=mujoco, msm=msm
        ),
        prepare=pendulum.prepare,
        execute=pendulum.execute,
        prepared_type=pendulum.PreparedPendulum,
    ),
}


def runner_of(prepared: Prepared) -> Runner:
    """The runner whose `prepare` made ``prepared``."""
    for runner in RUNNERS.values():
        if isinstance(prepared, runner.prepared_type):
            return runner
    raise TypeError(f"prepared must come from a runner's prepare, got {type(prepared).__name__}")
