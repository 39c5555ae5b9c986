"""Playback you can trust: a real recording, served as ``harness view --web`` serves it, drawn by
the real rerun web viewer in headless Chromium, and checked from the screenshot's pixels.

The browser test is marked ``e2e`` and runs by default. Without Chromium (a laptop without
the Debian package) it is skipped with the reason; under ``CI=true`` it fails instead. Its
screenshot is kept in ``tests/artifacts/`` (git-ignored); the path is printed.

The unit tests of the pixel check read saved screenshots in ``tests/data/`` and need no
browser: ``playback-good.png`` (this test's screenshot), ``playback-missing-entities.png`` (every
signal view and the 3D view point at entities that do not exist) and
``playback-wrong-timeline.png`` (the blueprint's time panel names log_time). Regenerate them with
``HARNESS_REGENERATE_FIXTURES=1 pytest tests/test_e2e_playback.py -k regenerate``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from harness.outputs import snapshot
from harness.outputs.snapshot import BrowserUnavailable, SnapshotError, capture, check_playback, read_png

DATA = Path(__file__).parent / "data"
ARTIFACTS = Path(__file__).parent / "artifacts"
GOOD = DATA / "playback-good.png"
MISSING_ENTITIES = DATA / "playback-missing-entities.png"
WRONG_TIMELINE = DATA / "playback-wrong-timeline.png"
SIGNALS = ("z1", "z2", "x")
SOURCES = ("reference", "msm", "mujoco")


def _require_browser() -> None:
    try:
        snapshot.find_chromium()
        snapshot._playwright()
    except BrowserUnavailable as error:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"CI=true and {error}")
        pytest.skip(f"skipped: {error}")


@pytest.fixture
def browser() -> None:
    """Skip (fail under CI=true) before any work when Chromium or Playwright is missing."""
    _require_browser()


def _run_fig2b(out: Path) -> Path:
    from harness.cli import main

    assert main(["run", "oscillator", "--preset", "fig2b", "--periods", "2", "--out", str(out)]) == 0
    return out / "fig2b.rrd"


@pytest.fixture(scope="module")
def fig2b_recording(tmp_path_factory) -> Path:
    return _run_fig2b(tmp_path_factory.mktemp("e2e"))


# --- in the browser ------------------------------------------------------------------------


@pytest.mark.e2e
def test_recording_plays_back_in_the_web_viewer(browser, fig2b_recording, capsys):
    png = ARTIFACTS / "playback-fig2b.png"
    shot = capture(fig2b_recording, png)  # raises SnapshotError on the crash page or a page error
    check = check_playback(shot.path)
    with capsys.disabled():
        print(f"\nscreenshot: {shot.path} ({shot.seconds:.1f} s in the browser)")
        for signal, counts in check.counts.items():
            print(f"  {signal}: " + ", ".join(f"{s} {c.pixels} px/{c.columns} cols" for s, c in counts.items()))
        print(f"  scene: {check.scene_pixels} px")
    assert shot.active_timeline == "tau", f"the viewer opened on {shot.active_timeline!r}, not tau"
    assert check.ok, "\n".join(check.problems) + f"\nscreenshot: {shot.path}"
    # Only blocked outside hosts (fonts, analytics, update check) may fail; nothing local.
    local = [url for url in shot.failed_requests if "://127.0.0.1" in url or "://localhost" in url]
    assert not local, f"local requests failed: {local}"


@pytest.mark.skipif(not os.environ.get("HARNESS_REGENERATE_FIXTURES"), reason="set HARNESS_REGENERATE_FIXTURES=1")
def test_regenerate_fixtures(browser, tmp_path, monkeypatch):
    """Rewrite tests/data/playback-*.png from a good and two deliberately broken recordings."""
    import rerun.blueprint as rrb

    from harness.outputs import recording

    good = _run_fig2b(tmp_path / "good")
    original = recording.build_blueprint

    def missing_entities(series, errors, scene, summary):
        series = {s: [p.replace("/signals/", "/nowhere/") for p in paths] for s, paths in series.items()}
        return original(series, errors, [p.replace("/scene", "/noscene") for p in scene], summary)

    monkeypatch.setattr(recording, "build_blueprint", missing_entities)
    missing = _run_fig2b(tmp_path / "missing")

    def wrong_timeline(series, errors, scene, summary):
        return rrb.Blueprint(original(series, errors, scene, summary).root_container, rrb.TimePanel(timeline="log_time"))

    def summary_on_log_time(rec, markdown):  # gives the recording a log_time timeline
        import rerun as rr

        rec.set_log_time_enabled(True)
        rec.log(recording.SUMMARY_PATH, rr.TextDocument(markdown, media_type=rr.MediaType.MARKDOWN))
        return recording.SUMMARY_PATH

    monkeypatch.setattr(recording, "build_blueprint", wrong_timeline)
    monkeypatch.setattr(recording, "log_summary", summary_on_log_time)
    wrong = _run_fig2b(tmp_path / "wrong")

    for rrd, png in ((good, GOOD), (missing, MISSING_ENTITIES), (wrong, WRONG_TIMELINE)):
        shot = capture(rrd, tmp_path / png.name)
        from PIL import Image

        with Image.open(shot.path) as image:
            image.convert("RGB").save(png, optimize=True)
        assert png.stat().st_size < 200_000


# --- the pixel check on saved screenshots (no browser) ---------------------------------------


def test_fixtures_are_small():
    for png in (GOOD, MISSING_ENTITIES, WRONG_TIMELINE):
        assert png.stat().st_size < 200_000, png


def test_good_screenshot_passes_with_every_line_in_every_panel():
    check = check_playback(GOOD)
    assert check.ok, check.problems
    assert set(check.counts) == set(SIGNALS)
    for signal in SIGNALS:
        assert set(check.counts[signal]) == set(SOURCES)
        for count in check.counts[signal].values():
            # Far above the thresholds, so the thresholds are not tuned to the edge.
            assert count.pixels >= 2 * snapshot.MIN_PIXELS and count.columns >= snapshot.MIN_COLUMNS + 50
    assert check.scene_pixels >= 2 * snapshot.MIN_SCENE_PIXELS


def test_views_pointing_at_missing_entities_fail_the_check():
    check = check_playback(MISSING_ENTITIES)
    assert not check.ok
    for signal in SIGNALS:
        for source in SOURCES:
            assert any(p.startswith(f"panel {signal}: {source} line missing") for p in check.problems)
    assert any("3D panel is empty" in p for p in check.problems)


def test_wrong_timeline_leaves_the_signal_panels_empty():
    check = check_playback(WRONG_TIMELINE)
    assert not check.ok
    for signal in SIGNALS:
        for source in SOURCES:
            assert any(p.startswith(f"panel {signal}: {source} line missing") for p in check.problems)


def test_a_line_hidden_under_another_fails_the_check():
    # Paint msm's colour out of the good screenshot's z2 panel: as if msm were drawn underneath.
    image = read_png(GOOD).copy()
    box = snapshot.panel_boxes(image.shape[1], image.shape[0])["z2"]
    region = box.crop(image)
    near = np.abs(region.astype(int) - (255, 127, 14)).max(axis=2) <= 60
    region[near] = (40, 40, 40)
    check = check_playback(image)
    assert [p.split(" (")[0] for p in check.problems] == ["panel z2: msm line missing"]


def test_a_legend_swatch_alone_is_not_a_line():
    image = np.full((640, 1024, 3), 255, dtype=np.uint8)
    box = snapshot.panel_boxes(1024, 640)["z1"]
    image[box.y0 + 100 : box.y0 + 108, box.x0 + 20 : box.x0 + 28] = (255, 127, 14)  # 8x8 swatch
    assert snapshot.colour_count(box.crop(image), (255, 127, 14)).pixels == 64
    check = check_playback(image)
    assert any(p.startswith("panel z1: msm line missing") for p in check.problems)


# --- the viewer's state and the crash page (no browser) ----------------------------------------


def _field(number: int, payload: bytes) -> bytes:
    assert len(payload) < 128
    return bytes([number << 3 | 2, len(payload)]) + payload


def test_active_timeline_is_read_from_the_time_cursor_not_the_saved_cursors():
    def timeline_state(name: str) -> bytes:
        return _field(1, _field(1, name.encode())) + bytes([2 << 3, 2])  # + a varint field

    recording_state = (
        _field(1, b"Recording:harness:abc")
        + _field(2, timeline_state("log_time"))  # saved cursor of another timeline
        + _field(2, timeline_state("tau"))
        + _field(3, timeline_state("tau"))  # the active cursor
    )
    state = _field(1, b"about:recording") + _field(3, recording_state)
    assert snapshot.active_timeline(state) == "tau"
    wrong = _field(3, _field(2, timeline_state("tau")) + _field(3, timeline_state("log_time")))
    assert snapshot.active_timeline(wrong) == "log_time"
    assert snapshot.active_timeline(b"") is None
    assert snapshot.active_timeline(b"\x1a\x7f") is None  # truncated


class _FakePage:
    def __init__(self, center_text: str):
        self.center_text = center_text

    def query_selector(self, selector):
        return object()

    def inner_text(self, selector):
        return self.center_text


@pytest.mark.parametrize("text", ["Rerun has crashed.\npanicked at re_viewer", "An error occurred during loading: x"])
def test_crash_page_is_an_error(text):
    with pytest.raises(SnapshotError, match="crash page"):
        snapshot._raise_if_broken(_FakePage(text), [])


def test_page_error_is_an_error():
    with pytest.raises(SnapshotError, match="page error in the viewer: boom"):
        snapshot._raise_if_broken(_FakePage(""), ["boom"])
    snapshot._raise_if_broken(_FakePage("loading…"), [])  # neither: no error


def test_without_chromium_snapshot_says_so(monkeypatch, tmp_path):
    monkeypatch.setenv("HARNESS_CHROMIUM", str(tmp_path / "no-such-chromium"))
    with pytest.raises(BrowserUnavailable, match="chromium not available"):
        snapshot.snapshot(tmp_path / "x.rrd", tmp_path / "x.png")
