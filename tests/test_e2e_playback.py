"""Playback you can trust: a real recording, served as ``harness view --web`` serves it, drawn by
the real rerun web viewer in headless Chromium, and checked from the screenshot's pixels.

The browser tests are marked ``e2e`` and run by default: one capture of fig2b (the oscillator)
and three captures in a row of one fig6 recording (the pendulum, whose shots came out blank or
partly drawn with a fixed wait: issue 8). Without Chromium (a laptop without the Debian
package) they are skipped with the reason; under ``CI=true`` they fail instead. Their
screenshots are kept in ``tests/artifacts/`` (git-ignored); the paths are printed.

The unit tests of the pixel check read saved screenshots in ``tests/data/`` and need no
browser: ``playback-good.png`` (fig2b), ``playback-fig6.png`` (fig6, where msm shows least),
``playback-missing-entities.png`` (every signal view and the 3D view point at entities that do
not exist) and ``playback-wrong-timeline.png`` (the blueprint's time panel names log_time).
Regenerate them with
``HARNESS_REGENERATE_FIXTURES=1 pytest tests/test_e2e_playback.py -k regenerate``.
The tests of when `capture` is done drive it with a fake browser that serves those screenshots.
"""

from __future__ import annotations

import contextlib
import importlib.util
import itertools
import os
import re
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from helpers import RECORDING_SIGNALS as SIGNALS
from helpers import RECORDING_SOURCES as SOURCES
from helpers import run_preset

from harness.core.errors import RecordingError
from harness.outputs import snapshot
from harness.outputs.snapshot import BrowserUnavailable, SnapshotError, capture, check_playback, read_png

DATA = Path(__file__).parent / "data"
ARTIFACTS = Path(__file__).parent / "artifacts"
GOOD = DATA / "playback-good.png"
FIG6 = DATA / "playback-fig6.png"
FIG6_SIGNALS = ("z1", "z2", "phi")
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


def _print_capture(shot, check) -> None:
    print(
        f"\nscreenshot: {shot.path} ({shot.seconds:.1f} s in the browser, {shot.frames} frames, "
        f"{shot.changed_pixels} px changed between the last two)"
    )
    for signal, counts in check.counts.items():
        print(f"  {signal}: " + ", ".join(f"{s} {c.pixels} px/{c.columns} cols" for s, c in counts.items()))
    print(f"  scene: {check.scene_pixels} px")


# --- in the browser ------------------------------------------------------------------------


@pytest.mark.e2e
def test_recording_plays_back_in_the_web_viewer(browser, fig2b_run, capsys):
    png = ARTIFACTS / "playback-fig2b.png"
    # Raises SnapshotError on the crash page, a page error, or no drawn and still frame in time.
    shot = capture(fig2b_run.recording, png)
    check = check_playback(shot.path)
    with capsys.disabled():
        _print_capture(shot, check)
    assert (shot.signals, shot.sources) == (SIGNALS, SOURCES)
    assert shot.active_timeline == "tau", f"the viewer opened on {shot.active_timeline!r}, not tau"
    assert check.ok, "\n".join(check.problems) + f"\nscreenshot: {shot.path}"
    assert shot.check == check and shot.changed_pixels == 0 and shot.frames >= 2
    # Only blocked outside hosts (fonts, analytics, update check) may fail; nothing local.
    local = [url for url in shot.failed_requests if "://127.0.0.1" in url or "://localhost" in url]
    assert not local, f"local requests failed: {local}"
    _assert_errors_drawn_as_curves(shot.path, SIGNALS)


#: Rows an error curve must span in its panel's line region (166 rows at 1024x640). Measured with
#: the log10 panels (--periods 2): mujoco 35-38 rows in fig2b, 43-64 in fig6; msm 33-79. A flat
#: line, as MuJoCo's 1e-5 error was on the old linear axis shared with the MSM's 1, spans 1-3.
MIN_ERROR_ROWS = 15


def _assert_errors_drawn_as_curves(png: Path, signals) -> None:
    image = read_png(png)
    height, width = image.shape[:2]
    for signal, box in snapshot.error_panel_boxes(width, height, signals).items():
        region = box.right(snapshot.LINE_REGION).crop(image)
        for source in ("msm", "mujoco"):
            rows = snapshot.colour_rows(region, snapshot.source_colours((source,))[source])
            assert rows >= MIN_ERROR_ROWS, f"error panel {signal}: {source} spans {rows} rows, a flat line ({png})"


@pytest.mark.e2e
# 95-110 s: three real fig6 shots. The fast twins stay in the default run: the fig2b playback above
# (one real browser), and the fig6 fixture screenshot's pixel checks below.
@pytest.mark.slow
def test_fig6_snapshots_pass_their_checks_three_times_in_a_row(browser, fig6_run, capsys):
    """Issue 8: three of three fig6 shots came out blank or partly drawn, without an error.

    The first two share one browser (`snapshot_session`, as `harness validate` takes its shots),
    the third starts its own through the public call."""
    recording = fig6_run.recording
    assert snapshot.recording_layout(recording) == (FIG6_SIGNALS, SOURCES)
    with snapshot.snapshot_session() as session:
        shots = [capture(recording, ARTIFACTS / f"playback-fig6-{k}.png", session=session) for k in (1, 2)]
    public = ARTIFACTS / "playback-fig6-3.png"
    assert snapshot.snapshot(recording, public) == public  # the public call, once
    for shot in shots:
        assert shot.signals == FIG6_SIGNALS and shot.changed_pixels == 0 and shot.active_timeline == "tau"
    for k, path in enumerate([*(shot.path for shot in shots), public], 1):
        check = check_playback(path, signals=FIG6_SIGNALS)
        with capsys.disabled():
            if k <= len(shots):
                _print_capture(shots[k - 1], check)
            else:
                print(f"\nscreenshot: {path} (snapshot)")
        assert check.ok, f"run {k}: " + "\n".join(check.problems) + f"\nscreenshot: {path}"
        _assert_errors_drawn_as_curves(path, FIG6_SIGNALS)


@pytest.mark.skipif(not os.environ.get("HARNESS_REGENERATE_FIXTURES"), reason="set HARNESS_REGENERATE_FIXTURES=1")
def test_regenerate_fixtures(browser, tmp_path, monkeypatch):
    """Rewrite tests/data/playback-*.png from two good and two deliberately broken recordings."""
    import rerun.blueprint as rrb

    from harness.outputs import recording

    good = _run_fig2b(tmp_path / "good")
    fig6 = run_preset("pendulum", "fig6", tmp_path / "fig6").recording
    original = recording.build_blueprint

    def missing_entities(series, errors, scene, summary, **options):
        series = {s: [p.replace("/signals/", "/nowhere/") for p in paths] for s, paths in series.items()}
        return original(series, errors, [p.replace("/scene", "/noscene") for p in scene], summary, **options)

    monkeypatch.setattr(recording, "build_blueprint", missing_entities)
    missing = _run_fig2b(tmp_path / "missing")

    def wrong_timeline(series, errors, scene, summary, **options):
        blueprint = original(series, errors, scene, summary, **options)
        return rrb.Blueprint(blueprint.root_container, rrb.TimePanel(timeline="log_time"))

    def summary_on_log_time(rec, markdown):  # gives the recording a log_time timeline
        import rerun as rr

        rec.set_log_time_enabled(True)
        rec.log(recording.SUMMARY_PATH, rr.TextDocument(markdown, media_type=rr.MediaType.MARKDOWN))
        return recording.SUMMARY_PATH

    monkeypatch.setattr(recording, "build_blueprint", wrong_timeline)
    monkeypatch.setattr(recording, "log_summary", summary_on_log_time)
    wrong = _run_fig2b(tmp_path / "wrong")

    # The broken ones are never "drawn": they are taken once two frames agree.
    for rrd, png, drawn in ((good, GOOD, True), (fig6, FIG6, True), (missing, MISSING_ENTITIES, False), (wrong, WRONG_TIMELINE, False)):
        shot = capture(rrd, tmp_path / png.name, require_drawn=drawn)
        from PIL import Image

        with Image.open(shot.path) as image:
            image.convert("RGB").save(png, optimize=True)
        assert png.stat().st_size < 200_000


# --- the pixel check on saved screenshots (no browser) ---------------------------------------


# What `check_playback` counts on the saved screenshots (in each plot's line region, the right
# LINE_REGION of it), measured with
#   .venv/bin/python -c "from harness.outputs.snapshot import check_playback as c; \
#       print(c('tests/data/playback-good.png'))"   (and the others; fig6 with signals=FIG6_SIGNALS):
#   good (fig2b)      reference 613-626 px / 200 columns, mujoco 552-556 px / 199-200,
#                     msm 513-522 px / 185-191; scene 1473 px
#   fig6              reference 793-936 px / 200, mujoco 368-571 px / 200, msm 310-314 px /
#                     129-138 in z1 and z2 and 137 px / 106 columns in phi (the thinnest line of
#                     all: msm lies within ~2 px of mujoco, drawn over it); scene 1248 px
#   missing entities  reference 1 px / 1 column, msm and mujoco 0; scene 0
#   wrong timeline    reference 46 px / 9 columns (the time cursor), msm and mujoco 0
# The file sizes were 137706, 169841, 64613 and 79037 bytes.
MSM_COLOUR = (255, 127, 14)  # harness.outputs.recording.SOURCE_STYLES["msm"]
REFERENCE_COLOUR = (40, 40, 40)


def test_fixtures_are_small():
    # A repository-size policy, not a measurement: every fixture under 200 kB.
    for png in (GOOD, FIG6, MISSING_ENTITIES, WRONG_TIMELINE):
        assert png.stat().st_size < 200_000, png


def _assert_every_line_drawn(check, signals) -> None:
    assert check.ok, check.problems
    assert check.missing == ()
    assert list(check.counts) == list(signals)
    for signal in signals:
        assert set(check.counts[signal]) == set(SOURCES)
        for count in check.counts[signal].values():
            # The thresholds are not tuned to the edge: harness.outputs.snapshot puts MIN_PIXELS
            # 1.7x under the thinnest line (msm in fig6's phi, 1.7 x 80 = 136 <= 137 measured)
            # and MIN_COLUMNS 3.5x under its columns (3.5 x 30 = 105 <= 106 measured).
            assert count.pixels >= 1.7 * snapshot.MIN_PIXELS, (signal, count)
            assert count.columns >= 3.5 * snapshot.MIN_COLUMNS, (signal, count)
    # Measured 1473 (this fig2b fixture; 1177 in today's fig2b shots) and 1248 px (fig6), at
    # least 2.35x MIN_SCENE_PIXELS; 2.2x is demanded.
    assert check.scene_pixels >= 2.2 * snapshot.MIN_SCENE_PIXELS


def test_good_screenshot_passes_with_every_line_in_every_panel():
    _assert_every_line_drawn(check_playback(GOOD), SIGNALS)


def test_fig6_screenshot_passes_with_every_line_in_every_panel():
    # The pendulum's panels are z1, z2, phi; msm shows least in phi, where mujoco covers most of it.
    _assert_every_line_drawn(check_playback(FIG6, signals=FIG6_SIGNALS), FIG6_SIGNALS)


def _assert_every_line_missing(check) -> None:
    """Every source's line is reported missing in every panel, and not by a hair: what the broken
    screenshots show in the line regions (the time cursor) stays 1.7x under MIN_PIXELS (measured
    at most 46 px against 80) and 3.3x under MIN_COLUMNS (at most 9 columns against 30)."""
    assert not check.ok
    for signal in SIGNALS:
        for source in SOURCES:
            assert any(p.startswith(f"panel {signal}: {source} line missing") for p in check.problems)
            assert f"{source} not drawn in panel {signal}" in check.missing
            count = check.counts[signal][source]
            assert 1.7 * count.pixels <= snapshot.MIN_PIXELS and 3.3 * count.columns <= snapshot.MIN_COLUMNS


def test_views_pointing_at_missing_entities_fail_the_check():
    check = check_playback(MISSING_ENTITIES)
    _assert_every_line_missing(check)
    assert any("3D panel is empty" in p for p in check.problems)
    assert check.missing[-1] == "3D view empty"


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
    region[near] = REFERENCE_COLOUR
    check = check_playback(image)
    assert [p.split(" (")[0] for p in check.problems] == ["panel z2: msm line missing"]
    assert check.missing == ("msm not drawn in panel z2",)


def test_a_legend_swatch_alone_is_not_a_line():
    image = np.full((640, 1024, 3), 255, dtype=np.uint8)
    box = snapshot.panel_boxes(1024, 640)["z1"]
    lines = box.right(snapshot.LINE_REGION)
    # An 8x8 swatch where the legend is, and one in the line region.
    for x0 in (box.x0 + 20, lines.x0 + 20):
        image[box.y0 + 100 : box.y0 + 108, x0 : x0 + 8] = MSM_COLOUR
    assert snapshot.colour_count(box.crop(image), MSM_COLOUR).pixels == 128
    check = check_playback(image)
    assert any(p.startswith("panel z1: msm line missing") for p in check.problems)
    assert check.counts["z1"]["msm"] == snapshot.ColourCount(64, 8)


def test_the_legend_text_is_not_the_reference_line():
    # The legend's dark text matches the reference's colour: measured ~250 px in ~55 columns
    # (more than a thin line) at the left of the plot, left of the line region.
    image = np.full((640, 1024, 3), 255, dtype=np.uint8)
    box = snapshot.panel_boxes(1024, 640)["z1"]
    lines = box.right(snapshot.LINE_REGION)
    assert lines.x0 >= 122 + 10  # the legend with "reference" ends at x ~ 122 px (1024 px wide)
    image[box.y1 - 60 : box.y1 - 10 : 5, box.x0 + 30 : box.x0 + 118] = REFERENCE_COLOUR  # "text" rows
    assert snapshot.colour_count(box.crop(image), REFERENCE_COLOUR).columns == 88
    check = check_playback(image)
    assert check.counts["z1"]["reference"] == snapshot.ColourCount(0, 0)
    assert "reference not drawn in panel z1" in check.missing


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


def _png(image: np.ndarray) -> bytes:
    import io

    from PIL import Image

    out = io.BytesIO()
    Image.fromarray(image).save(out, format="PNG")
    return out.getvalue()


BLANK = _png(np.full((640, 1024, 3), 255, dtype=np.uint8))


class _FakePage:
    """The part of Playwright's page that `capture` uses: a viewer that starts at once, then
    shows ``center_text``, reports ``page_errors`` (as the browser would, on loading) and
    returns ``frames`` (PNG bytes) as its successive screenshots, over and over."""

    def __init__(self, center_text: str = "", page_errors: tuple[str, ...] = (), frames: tuple[bytes, ...] = (BLANK,)):
        self.center_text, self.page_errors, self.handlers = center_text, page_errors, {}
        self.frames, self.shots, self.closed = frames, 0, False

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

    def screenshot(self, timeout=None):
        frame = self.frames[self.shots % len(self.frames)]
        self.shots += 1
        return frame

    def close(self):
        self.closed = True


class _FakePlaywrightError(Exception):
    """Stands for playwright.sync_api.Error (its TimeoutError is a subclass)."""


@pytest.fixture
def fake_browser(monkeypatch):
    """`capture` against a fake Playwright and web server: set ``.page``; ``.closed`` says
    whether the browser was closed, ``.launches`` how many browsers were started."""
    state = types.SimpleNamespace(page=None, closed=False, launches=0)

    class Browser:
        def new_page(self, **options):
            return state.page

        def close(self):
            state.closed = True

    def launch(**options):
        state.launches += 1
        return Browser()

    @contextlib.contextmanager
    def sync_playwright():
        yield types.SimpleNamespace(chromium=types.SimpleNamespace(launch=launch))

    @contextlib.contextmanager
    def web_server(recording, port):
        yield types.SimpleNamespace(url="http://127.0.0.1:9/")

    fake = types.ModuleType("playwright.sync_api")
    fake.sync_playwright = sync_playwright
    fake.Error = _FakePlaywrightError
    monkeypatch.setitem(sys.modules, "playwright.sync_api", fake)
    monkeypatch.setattr(snapshot, "start_web_server", web_server)
    monkeypatch.setenv("HARNESS_CHROMIUM", sys.executable)  # any executable: it is not started
    # The shot's clock moves FAKE_TICK at every reading, not with the wall: how many frames fit
    # in a timeout is then the same on an idle machine and a loaded one.
    readings = itertools.count()
    monkeypatch.setattr(snapshot, "time", types.SimpleNamespace(monotonic=lambda: FAKE_TICK * next(readings)))
    return state


# Seconds the fake clock moves per reading: `capture` reads it twice a frame, so 0.3 s is 15 frames.
FAKE_TICK = 0.01
FAKE_TIMEOUT = 0.3


@pytest.mark.parametrize("text", ["Rerun has crashed.\npanicked at re_viewer", "An error occurred during loading: x"])
def test_crash_page_is_an_error(fake_browser, synthetic_recording, tmp_path, text):
    fake_browser.page = _FakePage(text)
    with pytest.raises(SnapshotError, match="crash page"):
        capture(synthetic_recording, tmp_path / "x.png", timeout=FAKE_TIMEOUT)
    assert fake_browser.closed and not (tmp_path / "x.png").exists()


def test_page_error_is_an_error(fake_browser, synthetic_recording, tmp_path):
    fake_browser.page = _FakePage("", ("boom\n    at wasm-function",))
    with pytest.raises(SnapshotError, match="^page error in the viewer: boom$"):
        capture(synthetic_recording, tmp_path / "x.png", timeout=FAKE_TIMEOUT)
    assert fake_browser.closed


def test_the_shot_is_the_first_drawn_frame_that_agrees_with_the_one_before(fake_browser, synthetic_recording, tmp_path):
    good = GOOD.read_bytes()
    fake_browser.page = _FakePage("loading…", frames=(BLANK, good, good, BLANK))
    shot = capture(synthetic_recording, tmp_path / "x.png", timeout=10.0)
    assert shot.path.read_bytes() == good and fake_browser.page.shots == shot.frames == 3
    assert shot.changed_pixels == 0 and shot.check.ok
    assert (shot.signals, shot.sources) == (SIGNALS, SOURCES)  # read from the recording
    assert shot.active_timeline is None and shot.failed_requests == ()
    assert fake_browser.closed


def test_blank_frames_agree_but_are_not_done(fake_browser, synthetic_recording, tmp_path):
    fake_browser.page = _FakePage(frames=(BLANK,))
    with pytest.raises(SnapshotError) as raised:
        capture(synthetic_recording, tmp_path / "x.png", timeout=FAKE_TIMEOUT)
    message = str(raised.value)
    assert re.match(r"after \d+ s \(\d+ frames, timeout 0.3 s\): reference not drawn in panel z1; ", message), message
    for signal in SIGNALS:
        for source in SOURCES:
            assert f"{source} not drawn in panel {signal}" in message
    assert "; 3D view empty (last frame: " in message and "changing" not in message
    # The requested file is written only when the shot is done; the last frame is kept beside it.
    assert not (tmp_path / "x.png").exists() and (tmp_path / "x.unfinished.png").read_bytes() == BLANK
    assert fake_browser.closed


def test_drawn_frames_that_keep_changing_are_not_done(fake_browser, synthetic_recording, tmp_path):
    # Both frames pass the pixel checks; they differ in 10 pixels of the summary panel.
    image = read_png(GOOD).copy()
    image[500, 800:810] = (255, 0, 0)
    fake_browser.page = _FakePage(frames=(GOOD.read_bytes(), _png(image)))
    with pytest.raises(SnapshotError, match=r": frames still changing \(10 px differ between the last two\) \(last"):
        capture(synthetic_recording, tmp_path / "x.png", timeout=FAKE_TIMEOUT)


def test_a_broken_recording_can_be_taken_without_the_checks(fake_browser, synthetic_recording, tmp_path):
    # For the fixtures of deliberately broken recordings: done once two frames agree.
    fake_browser.page = _FakePage(frames=(BLANK,))
    shot = capture(synthetic_recording, tmp_path / "x.png", timeout=10.0, require_drawn=False)
    assert shot.frames == 2 and shot.changed_pixels == 0 and shot.check is None
    assert shot.path.read_bytes() == BLANK


def test_a_screenshot_that_times_out_is_an_error(fake_browser, synthetic_recording, tmp_path):
    class Page(_FakePage):
        def screenshot(self, timeout=None):
            raise _FakePlaywrightError(f"Timeout {timeout:.0f}ms exceeded.\nCall log: ...")

    fake_browser.page = Page()
    with pytest.raises(SnapshotError, match=r"^after \d+ s: no screenshot \(Timeout 1000ms exceeded.\)$"):
        capture(synthetic_recording, tmp_path / "x.png", timeout=FAKE_TIMEOUT)
    assert fake_browser.closed


def test_a_session_takes_every_shot_in_one_browser_each_in_a_page_it_closes(fake_browser, synthetic_recording, tmp_path):
    good = GOOD.read_bytes()
    with snapshot.snapshot_session() as session:
        for k in range(3):
            fake_browser.page = _FakePage(frames=(good,))
            shot = capture(synthetic_recording, tmp_path / f"{k}.png", timeout=10.0, session=session)
            assert shot.path.read_bytes() == good and shot.check.ok and shot.frames == 2
            assert fake_browser.page.closed and not fake_browser.closed
        assert snapshot.snapshot(synthetic_recording, tmp_path / "public.png", session=session) == tmp_path / "public.png"
    assert fake_browser.launches == 1 and fake_browser.closed


def test_a_crashed_page_in_a_session_is_an_error_and_the_next_shot_is_taken(fake_browser, synthetic_recording, tmp_path):
    with snapshot.snapshot_session() as session:
        fake_browser.page = crashed = _FakePage("Rerun has crashed.\npanicked at re_viewer")
        with pytest.raises(SnapshotError, match="crash page"):
            capture(synthetic_recording, tmp_path / "x.png", timeout=FAKE_TIMEOUT, session=session)
        assert crashed.closed and not fake_browser.closed and not (tmp_path / "x.png").exists()
        fake_browser.page = _FakePage(frames=(GOOD.read_bytes(),))
        assert capture(synthetic_recording, tmp_path / "y.png", timeout=10.0, session=session).check.ok
    assert fake_browser.launches == 1


def test_the_layout_is_read_from_the_recording(synthetic_recording, fig6_run):
    assert snapshot.recording_layout(synthetic_recording) == (SIGNALS, SOURCES)
    assert snapshot.recording_layout(fig6_run.recording) == (FIG6_SIGNALS, SOURCES)
    assert snapshot.source_colours(SOURCES)["msm"] == MSM_COLOUR


def test_an_unreadable_recording_is_refused_before_the_browser_starts(fake_browser, tmp_path):
    (tmp_path / "x.rrd").write_bytes(b"not an rrd")
    fake_browser.page = _FakePage()
    with pytest.raises(RecordingError, match="cannot read recording"):
        capture(tmp_path / "x.rrd", tmp_path / "x.png", timeout=FAKE_TIMEOUT)
    assert not fake_browser.closed  # never launched


def test_without_chromium_snapshot_says_so(monkeypatch, tmp_path):
    monkeypatch.setenv("HARNESS_CHROMIUM", str(tmp_path / "no-such-chromium"))
    with pytest.raises(BrowserUnavailable, match="chromium not available"):
        snapshot.snapshot(tmp_path / "x.rrd", tmp_path / "x.png")
