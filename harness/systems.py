"""The systems ``harness run`` knows, each behind one small adapter.

An adapter turns parsed arguments into a prepared (validated) run without heavy imports, runs
it, and hands the outputs what they read. Adding a system is adding its modules and one entry
in `SYSTEMS`.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any


@dataclasses.dataclass(frozen=True)
class System:
    """How the CLI drives one system.

    Attributes
    ----------
    name : str
    help : str
    add_arguments : callable
        Adds the system's own options (presets, ``--set`` names, MSM choices) to its parser.
    prepare : callable
        (parsed arguments, `MujocoOptions`) -> a prepared run; raises `harness.errors.HarnessInputError`.
    execute : callable
        Prepared run -> run (imports MuJoCo).
    outputs : callable
        (run, recording path) -> (summary, write_recording), with write_recording(path) writing the .rrd.
    run_name : callable
        Prepared run -> the name of its outputs.
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    prepare: Callable[[argparse.Namespace, Any], Any]
    execute: Callable[[Any], Any]
    outputs: Callable[[Any, Path], tuple[Any, Callable[[Path], Path]]]
    run_name: Callable[[Any], str]


def _oscillator_arguments(parser: argparse.ArgumentParser) -> None:
    from harness.msm import MsmOrder
    from harness.params import PRESETS

    parser.add_argument("--preset", choices=sorted(PRESETS), help="paper case (default fig2b)")
    parser.add_argument(
        "--set",
        dest="assignments",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="lam, alpha1, alpha2, l1_fraction, b0, psi0, z0, v0; or physical m, k1, k2, Lambda1, "
        "Lambda2, L10, L20, Z0, V0 (SI)",
    )
    parser.add_argument("--msm-order", choices=[o.value for o in MsmOrder], default=MsmOrder.SECOND.value)


def _oscillator_prepare(args: argparse.Namespace, mujoco_options):
    from harness.msm import MsmOrder
    from harness.oscillator import RunOptions, prepare
    from harness.scenario import build_case, parse_assignments

    scaled = build_case(args.preset, parse_assignments(args.assignments))
    options = RunOptions(periods=args.periods, msm_order=MsmOrder(args.msm_order), mujoco=mujoco_options)
    return prepare(scaled, options)


def _oscillator_execute(prepared):
    from harness.oscillator import execute

    return execute(prepared)


def _oscillator_outputs(run, path: Path):
    from harness.oscillator import SIGNALS
    from harness.recording import OscillatorScene, write_recording
    from harness.summary import markdown, oscillator_summary

    summary = oscillator_summary(run, recording=str(path))

    def record(target: Path) -> Path:
        return write_recording(
            target,
            title=run.prepared.scaled.case.name,
            trajectories=run.comparison.trajectories,
            errors=run.comparison.errors,
            scene=OscillatorScene(rest_lengths=run.prepared.scaled.case.params.rest_lengths),
            summary_markdown=markdown(summary),
            signals=SIGNALS,
        )

    return summary, record


SYSTEMS: dict[str, System] = {
    "oscillator": System(
        name="oscillator",
        help="1-DoF oscillator, paper Section 2",
        add_arguments=_oscillator_arguments,
        prepare=_oscillator_prepare,
        execute=_oscillator_execute,
        outputs=_oscillator_outputs,
        run_name=lambda prepared: prepared.scaled.case.name,
    ),
}
