"""What each system's outputs are: its summary and its 3D scene, keyed by the system's name,
from its registration in the outputs layer (an entry point of group ``harness.outputs``, or a
``HARNESS_PLUGINS`` object's ``outputs``: `harness.core.plugins`).

A registration imports its scene module when it draws: rerun costs about half a second.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from harness.core.plugins import Registry
from harness.outputs.summaries.common import Summary
from harness.runs.base import Run

if TYPE_CHECKING:
    from harness.outputs.export import ExportFormat
    from harness.outputs.scenes import Scene


@dataclasses.dataclass(frozen=True)
class SystemOutputs:
    """How one system's run is summarised and drawn.

    Attributes
    ----------
    name : str
        The system's name.
    summarize : callable
        (run, recording path or None) -> `Summary`.
    scene : callable
        Run -> the scene dataclass of `harness.outputs.scenes`.
    """

    name: str
    summarize: Callable[[Run, str | None], Summary]
    scene: Callable[[Run], Scene]


OUTPUTS: Mapping[str, SystemOutputs] = Registry("harness.outputs", "outputs", SystemOutputs, lambda outputs: outputs.name)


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
