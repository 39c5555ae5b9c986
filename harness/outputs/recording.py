"""Writing and reading `.rrd` recordings that compare the sources of one run.

A recording holds, on the duration timeline ``tau`` (tau treated as seconds):

* ``/signals/<signal>/base/reference`` and ``/signals/<signal>/overlay/<source>``: each source's
  signal, one scalar series per entity;
* ``/errors/<signal>/overlay/<source>``: log10 of the largest |source - reference| in each
  bin of the display grid (`harness.compare.metrics.binned_log_error`);
* ``/scene/...``: the animated geometry of the system (one ``log_scene_*`` per system);
* ``/summary``: a Markdown document;

plus an embedded blueprint whose views name exactly these entity paths.

The viewer draws the series of a plot in entity-path order (depth first, children sorted by
name), not in logging order. The reference is therefore put under ``base/`` and every other
source under ``overlay/``: the wide reference line lies underneath and the thin lines of the
other sources stay visible on top of it even when they agree to 1e-6.

Only this module and `harness.outputs.scenes` import rerun; importing it costs about half a second.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import sys
import warnings
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader
from rerun.error_utils import RerunWarning

from harness.core.errors import RecordingError
from harness.core.trajectory import Trajectory
from harness.outputs.files import write_atomically
from harness.outputs.scenes import TIMELINE, Scene, log_scene, tau_column

APPLICATION_ID = "harness"
#: Title of an error panel: what it draws (see `harness.compare.metrics.binned_log_error`).
ERROR_TITLE = "log10 |{signal} - ref|, max per bin"
#: Where a recording names the case it holds (`write_recording`'s ``case_hash``).
CASE_PATH = "/case"
REFERENCE = "reference"
SUMMARY_PATH = "/summary"


@dataclasses.dataclass(frozen=True)
class SeriesStyle:
    """How one source is drawn in every time-series panel.

    Attributes
    ----------
    color : tuple of int
        RGB, 0-255.
    width : float
        Line width in UI points.
    """

    color: tuple[int, int, int]
    width: float


# The reference is the widest so that a thinner line on top of it leaves its edges visible.
SOURCE_STYLES: Mapping[str, SeriesStyle] = {
    REFERENCE: SeriesStyle(color=(40, 40, 40), width=5.0),
    "msm": SeriesStyle(color=(255, 127, 14), width=2.0),
    "mujoco": SeriesStyle(color=(31, 119, 180), width=1.5),
}


@dataclasses.dataclass(frozen=True)
class RecordingContents:
    """What `read_recording` finds in an `.rrd` file.

    Attributes
    ----------
    series : mapping of str to (ndarray, ndarray)
        Entity path -> (tau, values) of every scalar series, sorted by tau.
    markdown : str
        Text of the summary document.
    entity_paths : tuple of str
        Every entity path of the recording (excluding rerun's ``/__properties``), sorted.
    timelines : frozenset of str
        Every timeline any chunk of the recording is indexed by.
    view_origins : tuple of str
        Origins of the views of the embedded blueprint.
    view_contents : tuple of str
        Entity-path expressions in the contents of those views.
    blueprint_timeline : str or None
        Timeline the blueprint's time panel opens on.
    view_names : tuple of str
        Titles of the views of the embedded blueprint.
    case_hash : str or None
        The hash of the case the recording holds, if it was written with one.
    """

    series: Mapping[str, tuple[np.ndarray, np.ndarray]]
    markdown: str
    entity_paths: tuple[str, ...]
    timelines: frozenset[str]
    view_origins: tuple[str, ...]
    view_contents: tuple[str, ...]
    blueprint_timeline: str | None
    view_names: tuple[str, ...] = ()
    case_hash: str | None = None


def series_path(root: str, signal: str, source: str) -> str:
    """Entity path of one source's series; the layer fixes the draw order (see module doc)."""
    layer = "base" if source == REFERENCE else "overlay"
    return f"/{root}/{signal}/{layer}/{source}"


def write_recording(
    path: str | os.PathLike[str],
    *,
    title: str,
    trajectories: Mapping[str, Trajectory],
    errors: Mapping[str, Trajectory],
    scene: Scene,
    summary_markdown: str,
    signals: Sequence[str],
    case_hash: str | None = None,
    sampled: Sequence[str] = (),
) -> Path:
    """Write a complete recording (series, errors, 3D scene, summary, blueprint) to ``path``.

    The recording is built in memory and written from Python (`write_atomically`): rerun's own
    file sink writes from native code and only logs a full disk, so a failed write would pass
    unnoticed and leave a truncated file. The file appears only once it is complete.

    Parameters
    ----------
    path : path-like
        Destination ``.rrd`` file; replaced if it exists.
    title : str
        Recording name shown by the viewer.
    trajectories : mapping of str to Trajectory
        Source name -> trajectory, all on one common time grid.
    errors : mapping of str to Trajectory
        Source name -> what its error panels draw, on the same grid (the runs log
        log10 |source - reference|, `harness.compare.metrics.binned_log_error`).
    scene : Scene
        Geometry of the 3D view; animated with the reference trajectory if present, otherwise
        with the first one.
    summary_markdown : str
        Markdown text of the summary panel.
    signals : sequence of str
        Signals plotted, one panel each (and one error panel each).
    case_hash : str or None
        The hash of the case and options the recording holds (`CASE_PATH`), so that an output
        name already used by another case can be told apart.
    sampled : sequence of str
        Sources drawn on their own samples (a data file): each on its own times (its errors on
        the same), with only the signals it has; a panel shows it where it has the signal.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OSError
        The file could not be written (nothing is left behind).
    """
    path = Path(path)
    _check_common_grid(
        [*(t for s, t in trajectories.items() if s not in sampled), *(e for s, e in errors.items() if s not in sampled)],
        signals,
    )
    for source in sampled:
        _check_own_grid(trajectories[source], errors.get(source), signals)
    scene_source = REFERENCE if REFERENCE in trajectories else next(iter(trajectories))
    def log(rec: rr.RecordingStream) -> rrb.Blueprint:
        series_paths = log_series(rec, trajectories, signals)
        error_paths = log_errors(rec, errors, signals)
        scene_paths = log_scene(rec, scene, trajectories[scene_source])
        summary_path = log_summary(rec, summary_markdown)
        if case_hash is not None:
            rec.log(CASE_PATH, rr.AnyValues(case_hash=case_hash), static=True)
        t = trajectories[scene_source].t
        return build_blueprint(series_paths, error_paths, scene_paths, summary_path, t_range=(float(t[0]), float(t[-1])))

    write_atomically(path, recording_bytes(title, log))
    return path


def recording_bytes(title: str, log: Callable[[rr.RecordingStream], rrb.Blueprint]) -> bytes:
    """The bytes of a recording named ``title``: ``log`` logs into the stream and returns its
    blueprint, which is sent as the active one (a blueprint the viewer cached for this
    application id must not win)."""
    rec = rr.RecordingStream(APPLICATION_ID)
    stream = rec.binary_stream()
    try:
        # rr.log would otherwise index data by wall-clock log_time, and the viewer could open
        # on that timeline instead of tau.
        rec.set_log_time_enabled(False)
        rec.set_log_tick_enabled(False)
        rec.send_recording_name(title)
        rec.send_blueprint(log(rec), make_active=True, make_default=True)
    finally:
        # Writes the footer; without it the bytes are a footerless "legacy" rrd.
        rec.disconnect()
    return stream.read(flush=True) or b""


def whole_run(start: float, end: float) -> rr.VisibleTimeRange:
    """The visible range of a time-series view that opens on the whole run."""
    return rr.VisibleTimeRange(
        TIMELINE, start=rr.TimeRangeBoundary.absolute(seconds=start), end=rr.TimeRangeBoundary.absolute(seconds=end)
    )


def _check_common_grid(trajectories: Sequence[Trajectory], signals: Sequence[str]) -> None:
    t = trajectories[0].t
    for trajectory in trajectories:
        if trajectory.t.shape != t.shape or not np.array_equal(trajectory.t, t):
            raise ValueError(f"trajectory {trajectory.source} is not on the common time grid")
        missing = [s for s in signals if s not in trajectory.signals]
        if missing:
            raise ValueError(f"trajectory {trajectory.source} lacks signals {missing}")


def _check_own_grid(trajectory: Trajectory, error: Trajectory | None, signals: Sequence[str]) -> None:
    if not any(s in trajectory.signals for s in signals):
        raise ValueError(f"trajectory {trajectory.source} has none of the signals {list(signals)}")
    if error is not None and (error.t.shape != trajectory.t.shape or not np.array_equal(error.t, trajectory.t)):
        raise ValueError(f"errors of {trajectory.source} are not on its own times")


#: Colours for sources without a style of their own (matplotlib's tab10 after the three above).
_EXTRA_COLOURS = ((44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75), (227, 119, 194), (23, 190, 207))


def source_style(source: str, others: Sequence[str] = ()) -> SeriesStyle:
    """The style of ``source``; a source without one takes the next free colour, in the order
    of ``others`` (the run's sources without a style), at the thinnest width."""
    if source in SOURCE_STYLES:
        return SOURCE_STYLES[source]
    unstyled = [s for s in others if s not in SOURCE_STYLES]
    index = unstyled.index(source) if source in unstyled else len(unstyled)
    return SeriesStyle(color=_EXTRA_COLOURS[index % len(_EXTRA_COLOURS)], width=1.5)


def _log_scalar_series(
    rec: rr.RecordingStream,
    root: str,
    trajectories: Mapping[str, Trajectory],
    signals: Sequence[str],
) -> dict[str, tuple[str, ...]]:
    # Reference first so that logging order agrees with the draw order fixed by the paths.
    sources = sorted(trajectories, key=lambda source: source != REFERENCE)
    paths: dict[str, tuple[str, ...]] = {}
    for signal in signals:
        # A sampled source (a data file) lacking the signal has no series in its panel.
        having = [source for source in sources if signal in trajectories[source].signals]
        paths[signal] = tuple(series_path(root, signal, source) for source in having)
        for source, entity in zip(having, paths[signal]):
            style = source_style(source, sources)
            line = rr.SeriesLines(colors=[style.color], widths=[style.width], names=[source])
            rec.log(entity, line, static=True)
            trajectory = trajectories[source]
            rec.send_columns(
                entity,
                indexes=[tau_column(trajectory.t)],
                columns=rr.Scalars.columns(scalars=trajectory[signal]),
            )
    return paths


def log_series(
    rec: rr.RecordingStream, trajectories: Mapping[str, Trajectory], signals: Sequence[str]
) -> dict[str, tuple[str, ...]]:
    """Log each source's signals under ``/signals``; return signal -> entity paths (draw order)."""
    return _log_scalar_series(rec, "signals", trajectories, signals)


def log_errors(
    rec: rr.RecordingStream, errors: Mapping[str, Trajectory], signals: Sequence[str]
) -> dict[str, tuple[str, ...]]:
    """Log each source's error against the reference under ``/errors``; return signal -> paths."""
    return _log_scalar_series(rec, "errors", errors, signals)


def log_summary(rec: rr.RecordingStream, markdown: str) -> str:
    """Log the Markdown summary; return its entity path."""
    rec.log(SUMMARY_PATH, rr.TextDocument(markdown, media_type=rr.MediaType.MARKDOWN), static=True)
    return SUMMARY_PATH


def _signal_root(path: str) -> str:
    # /root/signal/layer/source -> /root/signal
    return path.rsplit("/", 2)[0]


def build_blueprint(
    series_paths: Mapping[str, Sequence[str]],
    error_paths: Mapping[str, Sequence[str]],
    scene_paths: Sequence[str],
    summary_path: str,
    *,
    t_range: tuple[float, float],
) -> rrb.Blueprint:
    """The layout: signals | errors | (3D scene over summary), opening on timeline tau.

    Every view lists its entities explicitly, so it shows exactly what was logged, and shows
    the whole run ``t_range`` when opened (not a window around the time cursor). The titles say
    how tau is drawn: on a duration timeline, as seconds.
    """
    visible = whole_run(*t_range)

    def plots(paths: Mapping[str, Sequence[str]], title: str) -> list[rrb.TimeSeriesView]:
        return [
            rrb.TimeSeriesView(
                origin=_signal_root(entities[0]),
                contents=list(entities),
                name=title.format(signal=signal),
                time_ranges=visible,
            )
            for signal, entities in paths.items()
            if entities
        ]

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(*plots(series_paths, "{signal} (tau shown as s)")),
            rrb.Vertical(*plots(error_paths, ERROR_TITLE)),
            rrb.Vertical(
                rrb.Spatial3DView(origin=scene_paths[0], contents=list(scene_paths), name="scene"),
                rrb.TextDocumentView(origin=summary_path, contents=[summary_path], name="summary"),
            ),
        ),
        rrb.TimePanel(timeline=TIMELINE),
    )


def write_tube_recording(
    path: str | os.PathLike[str],
    *,
    title: str,
    tau: np.ndarray,
    series: Mapping[str, Mapping[str, np.ndarray]],
    summary_markdown: str,
) -> Path:
    """A recording of a failed regression check: for each signal key, its baseline, the new
    values and the tube's bounds (``series[key][role]``), one panel each, written atomically."""
    path = Path(path)
    roles = sorted({role for values in series.values() for role in values})
    trajectories = {role: Trajectory(role, tau, {key: values[role] for key, values in series.items()}) for role in roles}
    def log(rec: rr.RecordingStream) -> rrb.Blueprint:
        paths = log_series(rec, trajectories, list(series))
        summary_path = log_summary(rec, summary_markdown)
        views = [
            rrb.TimeSeriesView(
                origin=_signal_root(entities[0]),
                contents=list(entities),
                name=f"{key} (tau shown as s)",
                time_ranges=whole_run(float(tau[0]), float(tau[-1])),
            )
            for key, entities in paths.items()
        ]
        document = rrb.TextDocumentView(origin=summary_path, contents=[summary_path], name="check")
        return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*views), document), rrb.TimePanel(timeline=TIMELINE))

    write_atomically(path, recording_bytes(title, log))
    return path


def read_recording(path: str | os.PathLike[str]) -> RecordingContents:
    """Read back the scalar series, summary and blueprint of a recording.

    Parameters
    ----------
    path : path-like
        An ``.rrd`` file written by `write_recording`.

    Returns
    -------
    RecordingContents

    Raises
    ------
    RecordingError
        If the file is missing, not an rrd, truncated, has no footer (it was not closed) or has
        no summary.
    """
    try:
        with warnings.catch_warnings(), _native_log_silenced():
            # A footerless file warns here, then fails in store(): we say why in our words.
            warnings.simplefilter("ignore", RerunWarning)
            reader = RrdReader(path)
            chunks = reader.store().stream().to_chunks()
            blueprint_chunks = [
                chunk for store in reader.blueprints() for chunk in reader.store(store=store).stream()
            ]
    except (RuntimeError, ValueError, OSError) as error:
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        if "no footer" in message:
            message = "it is truncated or its writer did not close it (no footer)"
        raise RecordingError(f"cannot read recording {path}: {message}") from None

    times: dict[str, list[np.ndarray]] = {}
    values: dict[str, list[np.ndarray]] = {}
    markdown = None
    case_hash = None
    for chunk in chunks:
        batch = chunk.to_record_batch()
        if chunk.entity_path == CASE_PATH and "case_hash" in batch.schema.names:
            case_hash = batch.column("case_hash").to_pylist()[-1][0]
        if "Scalars:scalars" in batch.schema.names and TIMELINE in batch.schema.names:
            tau = batch.column(TIMELINE).cast(pa.int64()).to_numpy() / 1e9
            times.setdefault(chunk.entity_path, []).append(tau)
            scalars = batch.column("Scalars:scalars").flatten()
            if len(scalars) != len(tau):
                raise RecordingError(
                    f"cannot read recording {path}: {chunk.entity_path} has several scalars per time"
                )
            values.setdefault(chunk.entity_path, []).append(scalars.to_numpy(zero_copy_only=False))
        if chunk.entity_path == SUMMARY_PATH and "TextDocument:text" in batch.schema.names:
            markdown = batch.column("TextDocument:text").to_pylist()[-1][0]
    if markdown is None:
        raise RecordingError(
            f"cannot read recording {path}: no summary at {SUMMARY_PATH}, not a harness recording"
        )

    series = {}
    for entity, tau_parts in times.items():
        tau = np.concatenate(tau_parts)
        order = np.argsort(tau, kind="stable")
        series[entity] = (tau[order], np.concatenate(values[entity])[order])
    return RecordingContents(
        series=series,
        markdown=markdown,
        entity_paths=tuple(sorted({c.entity_path for c in chunks} - {"/__properties"})),
        timelines=frozenset(name for chunk in chunks for name in chunk.timeline_names),
        view_origins=tuple(_blueprint_strings(blueprint_chunks, "ViewBlueprint:space_origin")),
        view_contents=tuple(_blueprint_strings(blueprint_chunks, "ViewContents:query")),
        blueprint_timeline=next(
            iter(_blueprint_strings(blueprint_chunks, "TimePanelBlueprint:timeline")), None
        ),
        view_names=tuple(_blueprint_strings(blueprint_chunks, "ViewBlueprint:display_name")),
        case_hash=case_hash,
    )


@contextlib.contextmanager
def _native_log_silenced() -> Iterator[None]:
    """Native stderr (file descriptor 2) sent to nothing while rerun reads a file: its Rust
    logger writes ANSI-coloured warnings there ("Ignoring the incomplete last message of a
    truncated RRD"), around what `read_recording` raises, and it reads ``RUST_LOG`` only once,
    at import. Python's own ``sys.stderr`` is flushed first so that nothing of ours is lost."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "wb") as devnull:
            os.dup2(devnull.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def _blueprint_strings(chunks: Iterable, component: str) -> list[str]:
    found = []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        if component in batch.schema.names:
            found.extend(s for row in batch.column(component).to_pylist() if row for s in row)
    return found
