"""The animated 3D scene of each system in a recording: one dataclass and one ``log_scene_*``
per system, chosen by the scene's type."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Union

import numpy as np
import rerun as rr

from harness.core.trajectory import Trajectory

SCENE_PATH = "/scene"
MAX_SCENE_FRAMES = 2000


def tau_column(t: np.ndarray) -> rr.TimeColumn:
    """The ``tau`` timeline of the times ``t``.

    Duration timelines are int64 nanoseconds; rounding (rerun truncates) keeps |error| <= 0.5 ns.
    """
    return rr.TimeColumn(TIMELINE, duration=np.rint(t * 1e9).astype("timedelta64[ns]"))


TIMELINE = "tau"


@dataclasses.dataclass(frozen=True)
class OscillatorScene:
    """Geometry of the 1-DoF oscillator of N springs for the 3D view, lengths in units of L.

    The wall is at x = 0, junction k at ``l10 + z1 + ... + lk0 + zk`` and the body at the sum
    over all N springs, all on the x axis (the paper's two springs: the junction at
    ``l10 + z1``, the body at ``l10 + l20 + z1 + z2``).

    Attributes
    ----------
    rest_lengths : tuple of float
        (l10, ..., lN0), the rest lengths of the springs, wall side first; the trajectory
        logged must have z1 ... zN.
    coils : int
        Zig-zag periods drawn per spring.
    """

    rest_lengths: tuple[float, ...]
    coils: int = 8

    def __post_init__(self) -> None:
        object.__setattr__(self, "rest_lengths", tuple(float(length) for length in self.rest_lengths))
        if not self.rest_lengths:
            raise ValueError("an oscillator scene needs at least one spring's rest length")

    @property
    def junction_names(self) -> tuple[str, ...]:
        """``junction`` for one junction, ``junction1`` ... for several (entity names)."""
        count = len(self.rest_lengths) - 1
        return ("junction",) if count == 1 else tuple(f"junction{k}" for k in range(1, count + 1))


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


def decimate(n: int, max_frames: int) -> np.ndarray:
    return np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))


def zigzag(start: np.ndarray, end: np.ndarray, coils: int, amplitude: float) -> np.ndarray:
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


def on_x_axis(x: np.ndarray) -> np.ndarray:
    return np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])


def log_scene_oscillator(
    rec: rr.RecordingStream, scene: OscillatorScene, trajectory: Trajectory
) -> tuple[str, ...]:
    """Log the wall, the N springs, the junctions and the body, animated by ``trajectory``.

    At most `MAX_SCENE_FRAMES` frames are logged: the 3D view needs no more, and the springs
    cost a strip per frame.

    Returns
    -------
    tuple of str
        The entity paths logged, ``/scene`` included.
    """
    frames = decimate(len(trajectory.t), MAX_SCENE_FRAMES)
    tau = tau_column(trajectory.t[frames])
    n = len(scene.rest_lengths)
    zero = np.zeros(len(frames))
    # The body-side end of each spring: its rest length and elongation added to the last end.
    ends, end = [], zero
    for i, rest in enumerate(scene.rest_lengths, start=1):
        end = end + (rest + trajectory[f"z{i}"][frames])
        ends.append(end)
    junctions = scene.junction_names
    half = 0.05
    springs = tuple(f"spring{i}" for i in range(1, n + 1))
    parts = ("wall", *springs, *junctions, "body")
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
    points = {name: on_x_axis(y) for name, y in zip(("wall", *junctions, "body"), (zero, *ends))}
    _log_springs(rec, paths, points, tau, scene.coils, 0.4 * half, ("wall", *junctions, "body"))
    for name in junctions:
        _log_junction(rec, paths[name], 0.4 * half)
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
    _log_moving(rec, paths, points, tau, (*junctions, "body"))
    return (SCENE_PATH, *paths.values())


def _log_springs(rec, paths, points, tau, coils: int, amplitude: float, chain: tuple[str, ...]) -> None:
    """Spring i from point ``chain[i - 1]`` to ``chain[i]``: the anchor ("wall" or "pivot"), the
    junctions, the body."""
    for i, (start, end) in enumerate(zip(chain[:-1], chain[1:]), start=1):
        name, start, end = f"spring{i}", points[start], points[end]
        rec.log(paths[name], rr.LineStrips3D.from_fields(radii=[0.004], colors=[(200, 160, 40)]), static=True)
        # Each (points, 3) strip of the (frames, points, 3) array becomes one row.
        strips = zigzag(start, end, coils, amplitude)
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
    frames = decimate(len(trajectory.t), MAX_SCENE_FRAMES)
    tau = tau_column(trajectory.t[frames])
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
    _log_springs(rec, paths, points, tau, scene.coils, radius, ("pivot", "junction", "body"))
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
