"""Helpers shared by several test modules (tests/ is on sys.path: ``from helpers import ...``).

One place for: the synthetic three-source recording, the CLI runs and refusals, and MuJoCo runs
of either system with the difference between two of them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from harness.cli import main
from harness.core.case import Scales
from harness.core.trajectory import Trajectory
from harness.solvers.mujoco.options import MujocoOptions
from harness.solvers.mujoco.oscillator import oscillator_job
from harness.solvers.mujoco.pendulum import pendulum_job
from harness.systems.pendulum.params import PendulumParams

# --- the synthetic recording: three sources of the oscillator's signals ----------------------

RECORDING_SIGNALS = ("z1", "z2", "x")
RECORDING_SOURCES = ("reference", "msm", "mujoco")


def synthetic_trajectories(n: int = 2000) -> dict[str, Trajectory]:
    """Three sources on one grid, each offset by k 1e-6 from the reference (k = 0, 1, 2)."""
    # Irrational grid spacing, so the tau round trip of a recording is not exact by luck.
    t = np.linspace(0.0, 20.0 * np.pi, n)
    out = {}
    for k, source in enumerate(RECORDING_SOURCES):
        z1 = 0.1 * np.sin(t) + k * 1e-6
        z2 = 0.05 * np.cos(1.3 * t) - k * 1e-6
        out[source] = Trajectory(source, t, {"z1": z1, "z2": z2, "x": z1 + z2})
    return out


def errors_against_reference(trajectories: dict[str, Trajectory]) -> dict[str, Trajectory]:
    """source - reference for every other source, signal by signal."""
    reference = trajectories["reference"]
    return {
        source: Trajectory(source, reference.t, {s: trajectory[s] - reference[s] for s in RECORDING_SIGNALS})
        for source, trajectory in trajectories.items()
        if source != "reference"
    }


def write_synthetic_recording(path: Path, trajectories: dict[str, Trajectory] | None = None) -> Path:
    """`harness.outputs.recording.write_recording` of `synthetic_trajectories` (or ``trajectories``)."""
    from harness.outputs import recording
    from harness.outputs.scenes import OscillatorScene

    trajectories = trajectories or synthetic_trajectories()
    return recording.write_recording(
        path,
        title="test",
        trajectories=trajectories,
        errors=errors_against_reference(trajectories),
        scene=OscillatorScene(rest_lengths=(0.4, 0.6)),
        summary_markdown="# Summary\n\n| a | b |\n|---|---|\n| 1 | 2 |\n",
        signals=RECORDING_SIGNALS,
    )


# --- the command line ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class CliRun:
    """One ``harness run SYSTEM --preset PRESET --json``: its directory, JSON summary and stderr."""

    out: Path
    summary: dict
    stderr: str
    recording: Path


def run_preset(system: str, preset: str, out: Path, *, periods: float = 2) -> CliRun:
    """``harness run SYSTEM --preset PRESET --periods PERIODS --out OUT --json``, which must succeed."""
    stdout, stderr = io.StringIO(), io.StringIO()
    argv = ["run", system, "--preset", preset, "--periods", str(periods), "--out", str(out), "--json"]
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        status = main(argv)
    assert status == 0, stderr.getvalue()
    # stdout holds only the JSON; the table goes to stderr.
    summary = json.loads(stdout.getvalue())
    # Not the preset's defaults (--periods), so the name carries the case hash.
    return CliRun(out, summary, stderr.getvalue(), Path(summary["recording"]))


def assert_refused_in_one_line(system: str, arguments: Sequence[str], field: str, range_token: str, out: Path, capsys):
    """``harness run SYSTEM ARGUMENTS`` exits 2 with one stderr line naming ``field`` and
    ``range_token``, prints nothing on stdout and creates no ``out``."""
    assert main(["run", system, *arguments, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("harness: error: ")
    assert field in lines[0] and range_token in lines[0], lines[0]
    assert captured.out == ""
    assert not out.exists()


# --- MuJoCo runs ----------------------------------------------------------------------------------


def run_mujoco(params, initial, *, t_end: float, scales: Scales = Scales(), skip_checks: bool = False, **options):
    """MuJoCo run of the oscillator (``initial`` = x0, v0 = 0) or of the pendulum (``initial`` a
    `PendulumState`), in the physical units of ``scales``, with ``MujocoOptions(**options)``."""
    physical = params.to_physical(scales)
    mujoco_options = MujocoOptions(**options)
    if isinstance(params, PendulumParams):
        return pendulum_job(physical, state=initial, t_end=t_end, options=mujoco_options, skip_checks=skip_checks).run()
    return oscillator_job(physical, x0=initial, v0=0.0, t_end=t_end, options=mujoco_options, skip_checks=skip_checks).run()


def max_difference(a, b, names: Sequence[str]) -> float:
    """Largest |a - b| over the signals ``names`` of two runs sampled on the same grid."""
    assert a.samples.t.shape == b.samples.t.shape
    return max(float(np.max(np.abs(a.samples[name] - b.samples[name]))) for name in names)
