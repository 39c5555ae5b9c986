"""Round trip of `.rrd` recordings: what is logged is read back, and only complete files exist."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rerun as rr

from helpers import (
    RECORDING_SIGNALS as SIGNALS,
    RECORDING_SOURCES as SOURCES,
    errors_against_reference,
    synthetic_trajectories,
    write_synthetic_recording,
)

from harness.core.errors import RecordingError
from harness.core.trajectory import Trajectory
from harness.outputs import recording, scenes


@pytest.fixture(scope="module")
def written(synthetic_recording) -> tuple[Path, recording.RecordingContents]:
    return synthetic_recording, recording.read_recording(synthetic_recording)


def test_values_read_back_equal_values_logged(written):
    _, contents = written
    trajectories = synthetic_trajectories()
    errors = errors_against_reference(trajectories)
    expected = {
        **{recording.series_path("signals", s, k): trajectories[k] for k in SOURCES for s in SIGNALS},
        **{recording.series_path("errors", s, k): errors[k] for k in errors for s in SIGNALS},
    }
    assert set(contents.series) == set(expected)
    for entity, trajectory in expected.items():
        tau, values = contents.series[entity]
        signal = entity.split("/")[2]
        # Scalars are stored as float64: bit-exact.
        assert values.dtype == np.float64
        assert np.array_equal(values, trajectory[signal]), entity
        # tau lives on a duration timeline of int64 nanoseconds: rounded to 0.5 ns.
        assert np.max(np.abs(tau - trajectory.t)) <= 0.5e-9 + 1e-15 * trajectory.t.max(), entity


def test_markdown_read_back(written):
    _, contents = written
    assert contents.markdown.startswith("# Summary\n\n| a | b |")


def test_file_is_complete_when_write_returns(tmp_path, monkeypatch):
    # A garbage-collected stream writes its footer late; keep every stream alive so that only
    # an explicit close inside write_recording can have written it.
    alive = []

    class KeptAlive(rr.RecordingStream):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            alive.append(self)

    monkeypatch.setattr(rr, "RecordingStream", KeptAlive)
    path = write_synthetic_recording(tmp_path / "run.rrd")
    assert alive
    # read_recording opens the file through its footer manifest (RrdReader.store()).
    assert recording.read_recording(path).series


def test_file_without_footer_is_rejected(tmp_path):
    rec = rr.RecordingStream("harness")
    rec.save(tmp_path / "open.rrd", write_footer=False)
    rec.send_columns(
        "/a",
        indexes=[rr.TimeColumn("tau", duration=[0.0, 1.0])],
        columns=rr.Scalars.columns(scalars=[1.0, 2.0]),
    )
    rec.disconnect()
    with pytest.raises(RecordingError, match="footer"):
        recording.read_recording(tmp_path / "open.rrd")


def test_blueprint_shows_exactly_the_logged_entities(written):
    _, contents = written
    assert contents.view_contents, "no blueprint embedded"
    assert set(contents.view_contents) == set(contents.entity_paths)
    for origin in contents.view_origins:
        assert any(p == origin or p.startswith(origin + "/") for p in contents.entity_paths), origin
    assert contents.blueprint_timeline == "tau"


def test_only_the_tau_timeline_is_recorded(written):
    _, contents = written
    assert contents.timelines == {"tau"}
    assert "log_time" not in contents.timelines


def test_reference_is_drawn_first_and_widest(written):
    # The viewer draws series in sorted entity-path order: the first one lies underneath.
    _, contents = written
    for signal in SIGNALS:
        drawn = sorted(p for p in contents.series if p.startswith(f"/signals/{signal}/"))
        assert drawn[0].endswith("/reference")
        assert len(drawn) == len(SOURCES)
    widths = {s: recording.SOURCE_STYLES[s].width for s in SOURCES}
    assert widths["reference"] > max(widths["msm"], widths["mujoco"])
    assert len({recording.SOURCE_STYLES[s].color for s in SOURCES}) == len(SOURCES)


@pytest.mark.parametrize(
    "damage",
    [
        pytest.param(lambda data: data[: len(data) // 2], id="truncated"),
        pytest.param(lambda data: data[:8] + bytes(len(data) - 8), id="zeroed"),
        pytest.param(lambda data: b"not an rrd file at all", id="junk"),
        pytest.param(lambda data: b"", id="empty"),
    ],
)
def test_damaged_file_raises_recording_error(written, tmp_path, damage):
    path, _ = written
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(damage(path.read_bytes()))
    with pytest.raises(RecordingError, match=r"^cannot read recording .*bad\.rrd: ") as info:
        recording.read_recording(bad)
    assert "\n" not in str(info.value)


def test_missing_file_raises_recording_error(tmp_path):
    with pytest.raises(RecordingError, match="cannot read recording"):
        recording.read_recording(tmp_path / "missing.rrd")


def test_failure_while_writing_leaves_no_file(tmp_path, monkeypatch):
    path = tmp_path / "run.rrd"

    def fail(*args, **kwargs):
        raise RuntimeError("disk full")

    # Fails after the series and scene are already in the temporary file.
    monkeypatch.setattr(recording, "log_summary", fail)
    with pytest.raises(RuntimeError, match="disk full"):
        write_synthetic_recording(path)
    assert list(tmp_path.iterdir()) == []


def test_failure_while_writing_keeps_previous_file(tmp_path, monkeypatch):
    path = write_synthetic_recording(tmp_path / "run.rrd")
    before = path.read_bytes()
    monkeypatch.setattr(recording, "log_summary", lambda *a, **k: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        write_synthetic_recording(path)
    assert path.read_bytes() == before
    assert list(tmp_path.iterdir()) == [path]


def test_sources_off_the_common_grid_are_rejected(tmp_path):
    trajectories = synthetic_trajectories()
    shifted = trajectories["msm"]
    trajectories["msm"] = Trajectory("msm", shifted.t + 1e-3, shifted.signals)
    with pytest.raises(ValueError, match="common time grid"):
        write_synthetic_recording(tmp_path / "run.rrd", trajectories)
    assert list(tmp_path.iterdir()) == []


def test_spring_with_negative_length_still_draws():
    x0 = np.array([0.0, 0.5])
    x1 = np.array([0.3, 0.2])  # second spring is compressed past zero length
    strips = scenes.zigzag(scenes.on_x_axis(x0), scenes.on_x_axis(x1), coils=4, amplitude=0.01)
    assert strips.shape[0] == 2 and strips.shape[2] == 3
    assert np.allclose(strips[:, 0, 0], x0) and np.allclose(strips[:, -1, 0], x1)
    assert np.all(np.isfinite(strips))
    assert np.ptp(strips[1, :, 1]) == pytest.approx(0.02)


def test_scene_is_decimated():
    frames = scenes.decimate(10 * scenes.MAX_SCENE_FRAMES, scenes.MAX_SCENE_FRAMES)
    assert len(frames) == scenes.MAX_SCENE_FRAMES
    assert frames[0] == 0 and frames[-1] == 10 * scenes.MAX_SCENE_FRAMES - 1
    assert np.array_equal(scenes.decimate(5, scenes.MAX_SCENE_FRAMES), np.arange(5))


def test_recording_gets_the_mode_of_a_new_file(tmp_path):
    import os

    path = write_synthetic_recording(tmp_path / "mode.rrd")
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask
