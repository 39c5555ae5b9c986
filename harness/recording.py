"""Writing and reading `.rrd` recordings that compare the sources of one run.

A recording holds, on the duration timeline ``tau`` (tau treated as seconds):

* ``/signals/<signal>/base/reference`` and ``/signals/<signal>/overlay/<source>``: each source's
  signal, one scalar series per entity;
* ``/errors/<signal>/overlay/<source>``: source - reference;
* ``/scene/...``: the animated geometry of the system (one ``log_scene_*`` per system);
* ``/summary``: a Markdown document;

plus an embedded blueprint whose views name exactly these entity paths.

The viewer draws the series of a plot in entity-path order (depth first, children sorted by
name), not in logging order. The reference is therefore put under ``base/`` and every other
source under ``overlay/``: the wide reference line lies underneath and the thin lines of the
other sources stay visible on top of it even when they agree to 1e-6.

This is the only module that imports rerun; importing it costs about half a second.
"""

from __future__ import annotations

import dataclasses
import os
import secrets
import tempfile
import time
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Union

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader
from rerun.error_utils import RerunWarning

from harness.errors import RecordingError
from harness.trajectory import Trajectory

APPLICATION_ID = "harness"
TIMELINE = "tau"
REFERENCE = "reference"
SIGNALS = ("z1", "z2", "x")
SUMMARY_PATH = "/summary"
SCENE_PATH = "/scene"
MAX_SCENE_FRAMES = 2000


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
class OscillatorScene:
    """Geometry of the 1-DoF oscillator for the 3D view, lengths in units of L.

    The wall is at x = 0, the junction at ``l10 + z1`` and the body at ``l10 + l20 + z1 + z2``,
    all on the x axis.

    Attributes
    ----------
    rest_lengths : tuple of float
        (l10, l20), the rest lengths of the springs.
    coils : int
        Zig-zag periods drawn per spring.
    """

    rest_lengths: tuple[float, float]
    coils: int = 8


@dataclasses.dataclass(frozen=True)
class PendulumScene:
    """Geometry of the spring pendulum for the 3D view, lengths in units of L_s.

    The pivot is at the origin and the pendulum swings in the x-z plane, angle phi from the
    downward vertical: the junction is at radius ``l10 + z1r + z1`` and the bob at
    ``1 + z1 + z2`` (= l10 + l20 + z1r + z2r + z1 + z2) along the rod.

    Attributes
    ----------
    rest_lengths : tuple of float
        (l10, l20), the natural lengths of the springs.
    static_elongations : tuple of float
        (z1r, z2r).
    coils : int
        Zig-zag periods drawn per spring.
    """

    rest_lengths: tuple[float, float]
    static_elongations: tuple[float, float]
    coils: int = 8


Scene = Union[OscillatorScene, PendulumScene]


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
    """

    series: Mapping[str, tuple[np.ndarray, np.ndarray]]
    markdown: str
    entity_paths: tuple[str, ...]
    timelines: frozenset[str]
    view_origins: tuple[str, ...]
    view_contents: tuple[str, ...]
    blueprint_timeline: str | None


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
    signals: Sequence[str] = SIGNALS,
) -> Path:
    """Write a complete recording (series, errors, 3D scene, summary, blueprint) to ``path``.

    The file appears only once it is complete, footer included: it is written to a temporary
    file in the same directory and renamed into place.

    Parameters
    ----------
    path : path-like
        Destination ``.rrd`` file; replaced if it exists.
    title : str
        Recording name shown by the viewer.
    trajectories : mapping of str to Trajectory
        Source name -> trajectory, all on one common time grid.
    errors : mapping of str to Trajectory
        Source name -> (source - reference) on the same grid.
    scene : Scene
        Geometry of the 3D view; animated with the reference trajectory if present, otherwise
        with the first one.
    summary_markdown : str
        Markdown text of the summary panel.
    signals : sequence of str
        Signals plotted, one panel each (and one error panel each).

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    _check_common_grid([*trajectories.values(), *errors.values()], signals)
    scene_source = REFERENCE if REFERENCE in trajectories else next(iter(trajectories))

    # Created like any new file (mode 0666 less the umask; mkstemp's would be 0600), exclusively.
    tmp = path.parent / f".{path.name}.{secrets.token_hex(8)}.partial"
    os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
    rec = rr.RecordingStream(APPLICATION_ID)
    try:
        # rr.log would otherwise index data by wall-clock log_time, and the viewer could open
        # on that timeline instead of tau.
        rec.set_log_time_enabled(False)
        rec.set_log_tick_enabled(False)
        rec.save(tmp)
        rec.send_recording_name(title)
        series_paths = log_series(rec, trajectories, signals)
        error_paths = log_errors(rec, errors, signals)
        scene_paths = log_scene(rec, scene, trajectories[scene_source])
        summary_path = log_summary(rec, summary_markdown)
        # make_active: a blueprint cached by the viewer for this application id must not win.
        rec.send_blueprint(
            build_blueprint(series_paths, error_paths, scene_paths, summary_path),
            make_active=True,
            make_default=True,
        )
        # Writes the footer; without it the file is a footerless "legacy" rrd.
        rec.disconnect()
        os.replace(tmp, path)
    except BaseException:
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        raise
    return path


def _check_common_grid(trajectories: Sequence[Trajectory], signals: Sequence[str]) -> None:
    t = trajectories[0].t
    for trajectory in trajectories:
        if trajectory.t.shape != t.shape or not np.array_equal(trajectory.t, t):
            raise ValueError(f"trajectory {trajectory.source} is not on the common time grid")
        missing = [s for s in signals if s not in trajectory.signals]
        if missing:
            raise ValueError(f"trajectory {trajectory.source} lacks signals {missing}")


def _tau_column(t: np.ndarray) -> rr.TimeColumn:
    # Duration timelines are int64 nanoseconds; rounding (rerun truncates) keeps |error| <= 0.5 ns.
    return rr.TimeColumn(TIMELINE, duration=np.rint(t * 1e9).astype("timedelta64[ns]"))


def _style(source: str) -> SeriesStyle:
    try:
        return SOURCE_STYLES[source]
    except KeyError:
        known = sorted(SOURCE_STYLES)
        raise ValueError(f"no series style for source {source!r}; known: {known}") from None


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
        paths[signal] = tuple(series_path(root, signal, source) for source in sources)
        for source, entity in zip(sources, paths[signal]):
            style = _style(source)
            line = rr.SeriesLines(colors=[style.color], widths=[style.width], names=[source])
            rec.log(entity, line, static=True)
            trajectory = trajectories[source]
            rec.send_columns(
                entity,
                indexes=[_tau_column(trajectory.t)],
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


def _decimate(n: int, max_frames: int) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))


def _zigzag(start: np.ndarray, end: np.ndarray, coils: int, amplitude: float) -> np.ndarray:
    """Zig-zag strips from ``start`` to ``end`` (frames, 3), shape (frames, points, 3).

    The zig-zag swings along y; an end before its start (a spring of negative length) draws
    mirrored.
    """
    lead = 0.1
    n = 2 * coils
    corners = lead + (1.0 - 2.0 * lead) * (np.arange(n) + 0.5) / n
    s = np.concatenate([[0.0, lead], corners, [1.0 - lead, 1.0]])
    y = np.concatenate([[0.0, 0.0], amplitude * (-1.0) ** np.arange(n), [0.0, 0.0]])
    strips = start[:, None, :] + (end - start)[:, None, :] * s[None, :, None]
    strips[:, :, 1] += y
    return strips


def _on_x_axis(x: np.ndarray) -> np.ndarray:
    return np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])


def log_scene_oscillator(
    rec: rr.RecordingStream, scene: OscillatorScene, trajectory: Trajectory
) -> tuple[str, ...]:
    """Log the wall, the two springs, the junction and the body, animated by ``trajectory``.

    At most `MAX_SCENE_FRAMES` frames are logged: the 3D view needs no more, and the springs
    cost a strip per frame.

    Returns
    -------
    tuple of str
        The entity paths logged, ``/scene`` included.
    """
    frames = _decimate(len(trajectory.t), MAX_SCENE_FRAMES)
    tau = _tau_column(trajectory.t[frames])
    l10, l20 = scene.rest_lengths
    zero = np.zeros(len(frames))
    junction = l10 + trajectory["z1"][frames]
    body = l10 + l20 + trajectory["z1"][frames] + trajectory["z2"][frames]
    half = 0.05
    parts = ("wall", "spring1", "spring2", "junction", "body")
    paths = {name: f"{SCENE_PATH}/{name}" for name in parts}

    rec.log(SCENE_PATH, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(
        paths["wall"],
        rr.Boxes3D(
            centers=[[-half / 2, 0, 0]],
            half_sizes=[[half / 2, 4 * half, 4 * half]],
            colors=[(120, 120, 120)],
        ),
        static=True,
    )
    points = {"wall": _on_x_axis(zero), "junction": _on_x_axis(junction), "body": _on_x_axis(body)}
    _log_springs(rec, paths, points, tau, scene.coils, 0.4 * half)
    _log_junction(rec, paths["junction"], 0.4 * half)
    # The body's attachment point is its left face, so the box extends to +x from there.
    rec.log(
        paths["body"],
        rr.Boxes3D(
            centers=[[half, 0, 0]],
            half_sizes=[[half, half, half]],
            colors=[(31, 119, 180)],
            fill_mode="solid",
        ),
        static=True,
    )
    _log_moving(rec, paths, points, tau, ("junction", "body"))
    return (SCENE_PATH, *paths.values())


def _log_springs(rec, paths, points, tau, coils: int, amplitude: float) -> None:
    """Spring 1 from the anchor ("wall" or "pivot") to the junction, spring 2 on to the body."""
    anchor = points.get("wall", points.get("pivot"))
    for name, start, end in (("spring1", anchor, points["junction"]), ("spring2", points["junction"], points["body"])):
        rec.log(paths[name], rr.LineStrips3D.from_fields(radii=[0.004], colors=[(200, 160, 40)]), static=True)
        # Each (points, 3) strip of the (frames, points, 3) array becomes one row.
        strips = _zigzag(start, end, coils, amplitude)
        rec.send_columns(paths[name], indexes=[tau], columns=rr.LineStrips3D.columns(strips=strips))


def _log_junction(rec, path: str, radius: float) -> None:
    rec.log(path, rr.Ellipsoids3D(radii=[radius], colors=[(220, 60, 60)], fill_mode="solid"), static=True)


def _log_moving(rec, paths, points, tau, names) -> None:
    for name in names:
        rec.send_columns(paths[name], indexes=[tau], columns=rr.Transform3D.columns(translation=points[name]))


def log_scene_pendulum(rec: rr.RecordingStream, scene: PendulumScene, trajectory: Trajectory) -> tuple[str, ...]:
    """Log the pivot, the two springs along the rod, the junction and the bob, swinging.

    Returns
    -------
    tuple of str
        The entity paths logged, ``/scene`` included.
    """
    frames = _decimate(len(trajectory.t), MAX_SCENE_FRAMES)
    tau = _tau_column(trajectory.t[frames])
    l10, z1r = scene.rest_lengths[0], scene.static_elongations[0]
    z1, z2, phi = (trajectory[name][frames] for name in ("z1", "z2", "phi"))
    rod = np.column_stack([np.sin(phi), np.zeros_like(phi), -np.cos(phi)])
    points = {
        "pivot": np.zeros_like(rod),
        "junction": (l10 + z1r + z1)[:, None] * rod,
        "body": (1.0 + z1 + z2)[:, None] * rod,
    }
    paths = {name: f"{SCENE_PATH}/{name}" for name in ("pivot", "spring1", "spring2", "junction", "body")}
    radius = 0.03
    rec.log(SCENE_PATH, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log(
        paths["pivot"],
        rr.Boxes3D(centers=[[0, 0, radius]], half_sizes=[[4 * radius, 4 * radius, radius]], colors=[(120, 120, 120)]),
        static=True,
    )
    _log_springs(rec, paths, points, tau, scene.coils, radius)
    _log_junction(rec, paths["junction"], 0.5 * radius)
    rec.log(paths["body"], rr.Ellipsoids3D(radii=[2 * radius], colors=[(31, 119, 180)], fill_mode="solid"), static=True)
    _log_moving(rec, paths, points, tau, ("junction", "body"))
    return (SCENE_PATH, *paths.values())


SceneLogger = Callable[[rr.RecordingStream, Scene, Trajectory], tuple[str, ...]]
_SCENE_LOGGERS: Mapping[type, SceneLogger] = {
    OscillatorScene: log_scene_oscillator,
    PendulumScene: log_scene_pendulum,
}


def log_scene(rec: rr.RecordingStream, scene: Scene, trajectory: Trajectory) -> tuple[str, ...]:
    """Log the 3D scene with the logger of its system; return the entity paths logged."""
    return _SCENE_LOGGERS[type(scene)](rec, scene, trajectory)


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
) -> rrb.Blueprint:
    """The layout: signals | errors | (3D scene over summary), opening on timeline tau.

    Every view lists its entities explicitly, so it shows exactly what was logged.
    """

    def plots(paths: Mapping[str, Sequence[str]], label: str) -> list[rrb.TimeSeriesView]:
        return [
            rrb.TimeSeriesView(
                origin=_signal_root(entities[0]), contents=list(entities), name=f"{label}{signal}"
            )
            for signal, entities in paths.items()
        ]

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(*plots(series_paths, "")),
            rrb.Vertical(*plots(error_paths, "error ")),
            rrb.Vertical(
                rrb.Spatial3DView(origin=scene_paths[0], contents=list(scene_paths), name="scene"),
                rrb.TextDocumentView(origin=summary_path, contents=[summary_path], name="summary"),
            ),
        ),
        rrb.TimePanel(timeline=TIMELINE),
    )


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
        with warnings.catch_warnings():
            # A footerless file warns here, then fails in store() with a clearer message.
            warnings.simplefilter("ignore", RerunWarning)
            reader = RrdReader(path)
        chunks = reader.store().stream().to_chunks()
        blueprint_chunks = [
            chunk for store in reader.blueprints() for chunk in reader.store(store=store).stream()
        ]
    except (RuntimeError, ValueError, OSError) as error:
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise RecordingError(f"cannot read recording {path}: {message}") from None

    times: dict[str, list[np.ndarray]] = {}
    values: dict[str, list[np.ndarray]] = {}
    markdown = None
    for chunk in chunks:
        batch = chunk.to_record_batch()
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
    )


def _blueprint_strings(chunks: Iterable, component: str) -> list[str]:
    found = []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        if component in batch.schema.names:
            found.extend(s for row in batch.column(component).to_pylist() if row for s in row)
    return found


def recording_throughput(samples: int) -> float:
    """Time samples per second when writing a full recording of three sources.

    A time sample is one tau with every source's z1, z2, x and each error (15 scalars), plus
    the scene frames (decimated to at most `MAX_SCENE_FRAMES`).

    Parameters
    ----------
    samples : int
        Length of the synthetic time grid.

    Returns
    -------
    float
        ``samples`` divided by the wall time of `write_recording` (time.perf_counter).
    """
    t = np.linspace(0.0, 20.0 * np.pi, samples)
    sum_ = np.sin(t) + np.cos(t)
    trajectories = {
        source: Trajectory(source, t, {"z1": a * np.sin(t), "z2": a * np.cos(t), "x": a * sum_})
        for source, a in ((REFERENCE, 0.1), ("msm", 0.1 + 1e-6), ("mujoco", 0.1 - 1e-6))
    }
    reference = trajectories[REFERENCE]
    errors = {
        source: Trajectory(source, t, {s: trajectory[s] - reference[s] for s in SIGNALS})
        for source, trajectory in trajectories.items()
        if source != REFERENCE
    }
    with tempfile.TemporaryDirectory() as directory:
        start = time.perf_counter()
        write_recording(
            Path(directory) / "throughput.rrd",
            title="throughput",
            trajectories=trajectories,
            errors=errors,
            scene=OscillatorScene(rest_lengths=(0.5, 0.5)),
            summary_markdown="# throughput",
        )
        elapsed = time.perf_counter() - start
    return samples / elapsed


