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

import contextlib
import importlib.util
import os
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from helpers import RECORDING_SIGNALS as SIGNALS
from helpers import RECORDING_SOURCES as SOURCES
from helpers import run_preset

from harness.outputs import snapshot
from harness.outputs.snapshot import BrowserUnavailable, SnapshotError, capture, check_playback, read_png

DATA = Path(__file__).parent / "data"
ARTIFACTS = Path(__file__).parent / "artifacts"
GOOD = DATA / "playback-good.png"
MISSING_ENTITIES = DATA / "playback-missing-entities.png"
WRONG_TIMELINE = DATA / "playback-wrong-timeline.png"


def _require_browser() -> None:
    try:
        snapshot.find_chromium()
        if importlib.util.find_spec("playwright") is None:
            raise BrowserUnavailable("playwright not installed (pip install -e '.[test]')")
    except BrowserUnavailable as error:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"CI=true and {error}")
        pytest.skip(f"skipped: {error}")


@pytest.fixture
def browser() -> None:
    """Skip (fail under CI=true) before any work when Chromium or Playwright is missing."""
    _require_browser()


def _run_fig2b(out: Path) -> Path:
    return run_preset("oscillator", "fig2b", out).recording


# --- in the browser ------------------------------------------------------------------------


@pytest.mark.e2e
def test_recording_plays_back_in_the_web_viewer(browser, fig2b_run, capsys):
    png = ARTIFACTS / "playback-fig2b.png"
    shot = capture(fig2b_run.recording, png)  # raises SnapshotError on the crash page or a page error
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


# What `check_playback` counts on the saved screenshots, measured with
#   .venv/bin/python -c "from harness.outputs.snapshot import check_playback as c; \
#       print(c('tests/data/playback-good.png'))"   (and the two broken ones):
#   good              reference 990-1000 px / 302 columns, mujoco 639-644 px / 268-270,
#                     msm 516-530 px / 214-223 (the thinnest: msm in z2, 516 px in 214 columns);
#                     scene 1473 px
#   missing entities  reference 27-28 px / 10 columns (tick labels), msm and mujoco 0; scene 0
#   wrong timeline    reference 71-72 px / 18 columns (labels), msm and mujoco 0
# The file sizes were 137706, 64613 and 79037 bytes.
MSM_COLOUR = (255, 127, 14)  # harness.outputs.recording.SOURCE_STYLES["msm"]


def test_fixtures_are_small():
    # A repository-size policy, not a measurement: every fixture under 200 kB.
    for png in (GOOD, MISSING_ENTITIES, WRONG_TIMELINE):
        assert png.stat().st_size < 200_000, png


def test_good_screenshot_passes_with_every_line_in_every_panel():
    check = check_playback(GOOD)
    assert check.ok, check.problems
    assert set(check.counts) == set(SIGNALS)
    for signal in SIGNALS:
        assert set(check.counts[signal]) == set(SOURCES)
        for count in check.counts[signal].values():
            # The thresholds are not tuned to the edge: harness.outputs.snapshot puts MIN_PIXELS
            # under 0.4x the thinnest line (0.4 x 516 = 206 >= 200 measured) and MIN_COLUMNS well
            # inside the plot width (1.4 x 150 = 210 <= 214 measured).
            assert 0.4 * count.pixels >= snapshot.MIN_PIXELS, (signal, count)
            assert count.columns >= 1.4 * snapshot.MIN_COLUMNS, (signal, count)
    # Measured 1473 px, 2.9x MIN_SCENE_PIXELS; 2.5x is demanded.
    assert check.scene_pixels >= 2.5 * snapshot.MIN_SCENE_PIXELS


def _assert_every_line_missing(check) -> None:
    """Every source's line is reported missing in every panel, and not by a hair: what the broken
    screenshots show (labels) stays 2.5x under MIN_PIXELS (measured at most 72 px against 200)
    and 8x under MIN_COLUMNS (at most 18 columns against 150)."""
    assert not check.ok
    for signal in SIGNALS:
        for source in SOURCES:
            assert any(p.startswith(f"panel {signal}: {source} line missing") for p in check.problems)
            count = check.counts[signal][source]
            assert 2.5 * count.pixels <= snapshot.MIN_PIXELS and 8 * count.columns <= snapshot.MIN_COLUMNS


def test_views_pointing_at_missing_entities_fail_the_check():
    check = check_playback(MISSING_ENTITIES)
    _assert_every_line_missing(check)
    assert any("3D panel is empty" in p for p in check.problems)


def test_wrong_timeline_leaves_the_signal_panels_empty():
    _assert_every_line_missing(check_playback(WRONG_TIMELINE))


def test_a_line_hidden_under_another_fails_the_check():
    # Paint msm's colour out of the good screenshot's z2 panel: as if msm were drawn underneath.
    # Twice the check's COLOUR_TOLERANCE takes every pixel it counts and the line's anti-aliased
    # fringe, and stays far from the other sources' colours (>= 215 levels away in some channel).
    image = read_png(GOOD).copy()
    box = snapshot.panel_boxes(image.shape[1], image.shape[0])["z2"]
    region = box.crop(image)
    near = np.abs(region.astype(int) - MSM_COLOUR).max(axis=2) <= 2 * snapshot.COLOUR_TOLERANCE
    region[near] = (40, 40, 40)
    check = check_playback(image)
    assert [p.split(" (")[0] for p in check.problems] == ["panel z2: msm line missing"]


def test_a_legend_swatch_alone_is_not_a_line():
    image = np.full((640, 1024, 3), 255, dtype=np.uint8)
    box = snapshot.panel_boxes(1024, 640)["z1"]
    image[box.y0 + 100 : box.y0 + 108, box.x0 + 20 : box.x0 + 28] = MSM_COLOUR  # 8x8 swatch
    assert snapshot.colour_count(box.crop(image), MSM_COLOUR).pixels == 64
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
    """The part of Playwright's page that `capture` uses: a viewer that starts at once, then
    shows ``center_text`` and reports ``page_errors`` (as the browser would, on loading)."""

    def __init__(self, center_text: str, page_errors: tuple[str, ...] = ()):
        self.center_text, self.page_errors, self.handlers = center_text, page_errors, {}

    def on(self, event, handler):
        self.handlers[event] = handler

    def goto(self, url):
        for error in self.page_errors:
            self.handlers["pageerror"](error)

    def is_visible(self, selector):
        return True

    def evaluate(self, script):
        if "viewer_state" in script:
            return []
        return "typeof window._handle" in script or None

    def query_selector(self, selector):
        return object() if self.center_text else None

    def inner_text(self, selector):
        return self.center_text

    def wait_for_timeout(self, milliseconds):
        pass

    def screenshot(self, path):
        Path(path).write_bytes(b"png")


@pytest.fixture
def fake_browser(monkeypatch):
    """`capture` against a fake Playwright and web server: set ``.page``; ``.closed`` says
    whether the browser was closed."""
    state = types.SimpleNamespace(page=None, closed=False)

    class Browser:
        def new_page(self, **options):
            return state.page

        def close(self):
            state.closed = True

    @contextlib.contextmanager
    def sync_playwright():
        yield types.SimpleNamespace(chromium=types.SimpleNamespace(launch=lambda **options: Browser()))

    @contextlib.contextmanager
    def web_server(recording, port):
        yield types.SimpleNamespace(url="http://127.0.0.1:9/")

    fake = types.ModuleType("playwright.sync_api")
    fake.sync_playwright = sync_playwright
    monkeypatch.setitem(sys.modules, "playwright.sync_api", fake)
    monkeypatch.setattr(snapshot, "start_web_server", web_server)
    monkeypatch.setenv("HARNESS_CHROMIUM", sys.executable)  # any executable: it is not started
    return state


@pytest.mark.parametrize("text", ["Rerun has crashed.\npanicked at re_viewer", "An error occurred during loading: x"])
def test_crash_page_is_an_error(fake_browser, tmp_path, text):
    fake_browser.page = _FakePage(text)
    with pytest.raises(SnapshotError, match="crash page"):
        capture(tmp_path / "x.rrd", tmp_path / "x.png", settle=0.0)
    assert fake_browser.closed


def test_page_error_is_an_error(fake_browser, tmp_path):
    fake_browser.page = _FakePage("", ("boom\n    at wasm-function",))
    with pytest.raises(SnapshotError, match="^page error in the viewer: boom$"):
        capture(tmp_path / "x.rrd", tmp_path / "x.png", settle=0.0)
    assert fake_browser.closed


def test_a_viewer_that_neither_crashes_nor_errs_is_captured(fake_browser, tmp_path):
    fake_browser.page = _FakePage("loading…")
    shot = capture(tmp_path / "x.rrd", tmp_path / "x.png", settle=0.0)
    assert shot.path.read_bytes() == b"png" and shot.active_timeline is None and shot.failed_requests == ()
    assert fake_browser.closed


def test_without_chromium_snapshot_says_so(monkeypatch, tmp_path):
    monkeypatch.setenv("HARNESS_CHROMIUM", str(tmp_path / "no-such-chromium"))
    with pytest.raises(BrowserUnavailable, match="chromium not available"):
        snapshot.snapshot(tmp_path / "x.rrd", tmp_path / "x.png")
