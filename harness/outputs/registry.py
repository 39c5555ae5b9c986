"""What each system's outputs are: its summary and its 3D scene, keyed by the system's name.

The summary and scene modules are imported when used: rerun costs about half a second.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from harness.outputs.summaries.common import Summary
from harness.runs.base import Run

if TYPE_CHECKING:
    from harness.outputs.export import ExportFormat
    from harness.outputs.scenes import OscillatorScene, PendulumScene, Scene


@dataclasses.dataclass(frozen=True)
class SystemOutputs:
    """How one system's run is summarised and drawn.

    Attributes
    ----------
    summarize : callable
        (run, recording path or None) -> `Summary`.
    scene : callable
        Run -> the scene dataclass of `harness.outputs.scenes`.
    """

    summarize: Callable[[Run, str | None], Summary]
    scene: Callable[[Run], Scene]


def _oscillator_summary(run: Run, recording: str | None) -> Summary:
    from harness.outputs.summaries.oscillator import oscillator_summary

    return oscillator_summary(run, recording=recording)


def _oscillator_scene(run: Run) -> OscillatorScene:
    from harness.outputs.scenes import OscillatorScene

    return OscillatorScene(rest_lengths=run.prepared.scaled.case.params.rest_lengths)


def _pendulum_summary(run: Run, recording: str | None) -> Summary:
    from harness.outputs.summaries.pendulum import pendulum_summary

    return pendulum_summary(run, recording=recording)


def _pendulum_scene(run: Run) -> PendulumScene:
    from harness.outputs.scenes import PendulumScene

    params = run.prepared.scaled.case.params
    return PendulumScene(rest_lengths=params.rest_lengths, static_elongations=params.static_elongations)


OUTPUTS: Mapping[str, SystemOutputs] = {
    "oscillator": SystemOutputs(summarize=_oscillator_summary, scene=_oscillator_scene),
    "pendulum": SystemOutputs(summarize=_pendulum_summary, scene=_pendulum_scene),
}


def summarize(run: Run, *, recording: str | None = None) -> Summary:
    """The run's `Summary`, by its system's summariser."""
    return OUTPUTS[run.system].summarize(run, recording)


def write_outputs(
    run: Run,
    path: Path,
    *,
    title: str,
    case_hash: str | None = None,
    exports: Sequence[ExportFormat] = (),
) -> Summary:
    """Write the run's recording to ``path`` (and its exports beside it, named after the
    recording); return its `Summary` (which names the files).

    The recording and the exports hold the run on its display grid (`Run.display`); the
    summary's metrics are those of the full-resolution comparison.
    """
    from harness.outputs.export import write_exports
    from harness.outputs.recording import write_recording
    from harness.outputs.summaries.common import markdown

    signals = run.signals
    display = run.display(signals)
    summary = summarize(run, recording=str(path))
    written: list[Path] = []
    try:
        # The exports first, the recording last: a failure in between removes what was written,
        # so a run leaves all of its outputs or none.
        for fmt in exports:
            written += write_exports(
                path.parent, path.stem, trajectories=display.trajectories, errors=display.errors, signals=signals, fmt=fmt
            )
        write_recording(
            path,
            title=title,
            trajectories=display.trajectories,
            errors=display.log_errors,
            scene=OUTPUTS[run.system].scene(run),
            summary_markdown=markdown(summary),
            signals=signals,
            case_hash=case_hash,
            sampled=display.sampled,
        )
    except BaseException:
        for written_path in written:
            written_path.unlink(missing_ok=True)
        raise
    return summary
