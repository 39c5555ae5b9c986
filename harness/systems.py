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
    summarize : callable
        (run, recording path) -> `harness.summary.Summary`.
    scene : callable
        Run -> the 3D scene of its recording.
    signals : tuple of str
        The compared signals.
    run_name : callable
        Prepared run -> the name of its outputs.
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    prepare: Callable[[argparse.Namespace, Any], Any]
    execute: Callable[[Any], Any]
    summarize: Callable[[Any, str], Any]
    scene: Callable[[Any], Any]
    signals: tuple[str, ...]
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


def _pendulum_arguments(parser: argparse.ArgumentParser) -> None:
    from harness.pendulum_msm import Variant
    from harness.pendulum_params import PRESETS

    parser.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        help="paper case (default fig6, with w = 0.7: the paper does not state w)",
    )
    parser.add_argument(
        "--set",
        dest="assignments",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="lam, alpha1, alpha2, w, l1_fraction, a10, a20, psi10, psi20, z0, v0, phi0, omega0 "
        "(unit L_s); or physical m, k1, k2, Lambda1, Lambda2, L10, L20, g (SI)",
    )
    parser.add_argument(
        "--variant",
        choices=[v.value for v in Variant],
        default=Variant.PRINTED.value,
        help="(41)-(43) as printed, or corrected (ERRATA items 8-9)",
    )


def _pendulum_prepare(args: argparse.Namespace, mujoco_options):
    from harness.pendulum import CASE_SCHEMA, PendulumRunOptions, prepare
    from harness.pendulum_msm import Variant
    from harness.scenario import build_case, parse_assignments

    scaled = build_case(args.preset, parse_assignments(args.assignments, CASE_SCHEMA), CASE_SCHEMA)
    options = PendulumRunOptions(periods=args.periods, variant=Variant(args.variant), mujoco=mujoco_options)
    return prepare(scaled, options)


def _pendulum_execute(prepared):
    from harness.pendulum import execute

    return execute(prepared)


def _oscillator_summary(run, recording: str):
    from harness.summary import oscillator_summary

    return oscillator_summary(run, recording=recording)


def _oscillator_scene(run):
    from harness.recording import OscillatorScene

    return OscillatorScene(rest_lengths=run.prepared.scaled.case.params.rest_lengths)


def _pendulum_summary(run, recording: str):
    from harness.pendulum_summary import pendulum_summary

    return pendulum_summary(run, recording=recording)


def _pendulum_scene(run):
    from harness.recording import PendulumScene

    params = run.prepared.params
    return PendulumScene(rest_lengths=params.rest_lengths, static_elongations=params.static_elongations)


def write_outputs(system: System, run, path: Path):
    """Write the run's recording to ``path``; return its `harness.summary.Summary`."""
    from harness.recording import write_recording
    from harness.summary import markdown

    summary = system.summarize(run, str(path))
    write_recording(
        path,
        title=system.run_name(run.prepared),
        trajectories=run.comparison.trajectories,
        errors=run.comparison.errors,
        scene=system.scene(run),
        summary_markdown=markdown(summary),
        signals=system.signals,
    )
    return summary


SYSTEMS: dict[str, System] = {
    "oscillator": System(
        name="oscillator",
        help="1-DoF oscillator, paper Section 2",
        add_arguments=_oscillator_arguments,
        prepare=_oscillator_prepare,
        execute=_oscillator_execute,
        summarize=_oscillator_summary,
        scene=_oscillator_scene,
        signals=("z1", "z2", "x"),
        run_name=lambda prepared: prepared.scaled.case.name,
    ),
    "pendulum": System(
        name="pendulum",
        help="spring pendulum, paper Section 3; --periods counts swing periods 2 pi/w",
        add_arguments=_pendulum_arguments,
        prepare=_pendulum_prepare,
        execute=_pendulum_execute,
        summarize=_pendulum_summary,
        scene=_pendulum_scene,
        signals=("z1", "z2", "phi"),
        run_name=lambda prepared: prepared.scaled.case.name,
    ),
}
