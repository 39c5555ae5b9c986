"""Screenshots of a recording in the real rerun web viewer, and a check of what they show.

`snapshot` serves a recording exactly as ``harness view --web`` does
(`harness.outputs.viewer.start_web_server`), opens the viewer in headless Chromium through
Playwright and saves a PNG once the viewer has finished drawing. `check_playback` reads such a
screenshot back and says, from the pixels, whether every source's line is drawn in every signal
panel and the 3D panel is not empty.

When is a shot done? The viewer streams the recording in and the software renderer draws it over
several seconds, with easing animations (plot axes, the 3D camera) at the end; how long that takes
depends on the machine and its load, so no fixed wait is right (a 5 s wait gave blank fig6 shots).
`capture` takes a screenshot every `FRAME_INTERVAL` seconds and stops at the first one that

* passes `check_playback` for the recording's own signals and sources (read from the file:
  `recording_layout`), and
* is pixel for pixel the one before it (`MAX_CHANGED_PIXELS` = 0),

and raises `SnapshotError` naming what is missing if none does within ``timeout``. Agreement
alone is not enough (two blank frames agree), nor are the pixel checks alone (a frame can pass
them while the axes are still easing in).

The browser is the system's Chromium (Debian package ``chromium``), never one downloaded by
Playwright. It renders through software WebGL2 (SwiftShader) and every host but 127.0.0.1 is
unresolvable, so a snapshot needs neither a GPU nor the network. Without Chromium or
Playwright `snapshot` raises `BrowserUnavailable`. `snapshot_session` keeps one browser for many
shots (``harness validate`` takes all of its shots in one), each in a page of its own.

For a layout that is the same on every machine the snapshot hides the viewer's top bar and
its blueprint and selection panels, collapses the time panel to its one-line bar (which
still names the timeline), and uses the light theme: the viewport then fills the page with the
recording's own blueprint (signals | errors | scene over summary).
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import os
import shutil
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from harness.core.errors import RecordingError, ViewerError
from harness.outputs.viewer import free_port_pair, start_web_server

if TYPE_CHECKING:  # Playwright is optional (the test extra): only its type is needed here
    from playwright.sync_api import Browser

DEFAULT_SIZE = (1024, 640)
CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "chromium", "chromium-browser")
CHROMIUM_ARGS = (
    "--no-sandbox",
    # Software WebGL2; WebGPU flags crash the viewer.
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # No outside host resolves: fonts, analytics and update checks fail fast, offline.
    "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
)
# renderer=webgl: WebGPU is unusable here; persist=0: no state from an earlier session.
URL_OPTIONS = "&renderer=webgl&persist=0&hide_welcome_screen&theme=light"
CANVAS = "#the_canvas_id"
# Seconds from browser launch until the shot must be done (viewer started, drawn and still).
# Measured on a 2-CPU machine with software rendering (tests/test_e2e_playback.py): fig2b done
# after 15-20 s, fig6 after 18-20 s; with another browser test running at the same time (load
# average 8) fig6 took 29-37 s. 90 s leaves room for a loaded machine; only a failing shot
# waits that long.
DEFAULT_TIMEOUT = 90.0
# Seconds between two screenshots that must agree. While the viewer still draws, a screenshot
# itself takes 1-5 s; once it is idle, under 0.15 s.
FRAME_INTERVAL = 0.5
# Pixels (of 1024 x 640 = 655360) that may differ between the two agreeing screenshots: none. A
# pixel differs when any channel differs at all. Measured with screenshots every ~0.45 s: once
# drawn, fig2b and fig6 gave bit-identical frames in every one of 70+ successive pairs (the
# renderer is deterministic and the viewer idle); the last changes before that were the 3D
# camera's easing, 369 px (fig2b) and 2104 px (fig6) between the last two differing frames, and
# the plot axes' easing, 30 000-77 000 px. Nothing between 0 and 369 was ever seen, so any
# allowance would only risk taking a frame whose camera is still moving.
MAX_CHANGED_PIXELS = 0
# The index page replaces the canvas by one of these when the wasm app panics or fails to load.
CRASH_TEXTS = ("Rerun has crashed", "An error occurred during loading")
_PANELS_SCRIPT = """
for (const [panel, state] of [["top", "hidden"], ["blueprint", "hidden"],
                              ["selection", "hidden"], ["time", "collapsed"]]) {
    window._handle.override_panel_state(panel, state);
}
"""


class BrowserUnavailable(ViewerError):
    """No Chromium or no Playwright here: callers may report "skipped: chromium not available"."""


class SnapshotError(RuntimeError):
    """The viewer crashed, raised a page error, or was not drawn and still within the timeout."""


@dataclasses.dataclass(frozen=True)
class Capture:
    """A screenshot and what the browser said while taking it.

    Attributes
    ----------
    path : Path
        The PNG.
    active_timeline : str or None
        Timeline the viewer was on, from its viewer state (None if it could not be read).
    viewer_state : bytes
        The viewer's encoded state (protobuf ``GetStateResponse``).
    failed_requests : tuple of str
        URLs that failed; outside hosts are blocked, so fonts and analytics land here.
    seconds : float
        Wall time from browser launch to the last screenshot.
    frames : int
        Screenshots taken, the last one saved.
    changed_pixels : int or None
        Pixels that differed between the last two screenshots (None after only one).
    check : PlaybackCheck or None
        `check_playback` of the last screenshot (None when ``require_drawn`` was False).
    signals, sources : tuple of str
        The recording's signal panels (top to bottom) and sources, as checked.
    """

    path: Path
    active_timeline: str | None
    viewer_state: bytes
    failed_requests: tuple[str, ...]
    seconds: float
    frames: int = 0
    changed_pixels: int | None = None
    check: PlaybackCheck | None = None
    signals: tuple[str, ...] = ()
    sources: tuple[str, ...] = ()


def find_chromium() -> Path:
    """The Chromium executable: ``HARNESS_CHROMIUM``, else /usr/bin/chromium, else on PATH."""
    override = os.environ.get("HARNESS_CHROMIUM")
    for candidate in (override,) if override else CHROMIUM_CANDIDATES:
        found = shutil.which(candidate)
        if found:
            return Path(found)
    where = override or ", ".join(CHROMIUM_CANDIDATES)
    raise BrowserUnavailable(f"chromium not available (looked for {where}; on Debian: apt-get install chromium)")


def _playwright():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        raise BrowserUnavailable("playwright not installed (pip install -e '.[test]')") from None
    return sync_playwright


def _playwright_error() -> type[BaseException] | tuple[()]:
    """Playwright's base exception class (a fake Playwright may have none: then nothing)."""
    return getattr(sys.modules.get("playwright.sync_api"), "Error", ())


def recording_layout(recording: str | os.PathLike[str]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The signals (in panel order, top to bottom) and the sources of a harness recording.

    Read from its series ``/signals/<signal>/base/reference`` and
    ``/signals/<signal>/overlay/<source>``: signals in the order they were logged, which is the
    order of the blueprint's signal column; the reference first, then the other sources in the
    order they were logged (the order `harness.outputs.recording.source_style` colours them in).

    Raises
    ------
    RecordingError
        The file cannot be read, or holds no ``/signals`` series.
    """
    from harness.outputs.recording import read_recording

    signals: list[str] = []
    sources: list[str] = []
    for path in read_recording(recording).series:
        parts = path.split("/")
        if len(parts) == 5 and parts[1] == "signals" and parts[3] in ("base", "overlay"):
            if parts[2] not in signals:
                signals.append(parts[2])
            if parts[4] not in sources:
                sources.append(parts[4])
    if not signals:
        raise RecordingError(f"recording {recording} has no /signals/<signal>/<layer>/<source> series to check")
    sources.sort(key=lambda source: source != "reference")  # stable: the rest keep their order
    return tuple(signals), tuple(sources)


def source_colours(sources: Sequence[str]) -> dict[str, tuple[int, int, int]]:
    """Source -> RGB of its line, as `harness.outputs.recording` draws a run of these sources."""
    from harness.outputs.recording import source_style

    return {source: tuple(source_style(source, sources).color) for source in sources}


@dataclasses.dataclass(frozen=True)
class SnapshotSession:
    """A headless Chromium that several `snapshot` or `capture` calls share (`snapshot_session`).

    Attributes
    ----------
    browser : playwright.sync_api.Browser
        The running browser; each shot opens a page of its own in it and closes it.
    """

    browser: Browser


@contextlib.contextmanager
def snapshot_session() -> Iterator[SnapshotSession]:
    """Start headless Chromium once for many snapshots; close it on leaving the block.

    ``with snapshot_session() as session: snapshot(a, a_png, session=session); ...`` saves a
    browser start per shot (measured in ``harness validate``: see `harness.report.validate`).
    Pages never share state: each shot's page loads the viewer afresh. While a session is open,
    give it to every shot of its thread: Playwright's sync API runs one instance per thread, so
    a shot that starts its own browser there fails.

    Raises
    ------
    BrowserUnavailable
        Chromium or Playwright is missing.
    """
    chromium = find_chromium()
    sync_playwright = _playwright()
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=str(chromium), args=list(CHROMIUM_ARGS), headless=True)
        try:
            yield SnapshotSession(browser)
        finally:
            browser.close()


def snapshot(
    recording: str | os.PathLike[str],
    png_path: str | os.PathLike[str],
    *,
    size: Sequence[int] = DEFAULT_SIZE,
    timeout: float = DEFAULT_TIMEOUT,
    every_source: bool = True,
    session: SnapshotSession | None = None,
) -> Path:
    """Save a screenshot of ``recording`` in the web viewer to ``png_path``; return the path.

    The screenshot is taken once every source's line is drawn in every signal panel (with
    ``every_source=False``: some source's line, for recordings whose sources lie on top of one
    another, as corrected sources do), the 3D view is not empty and two successive frames agree
    (see `capture`). Given a ``session`` (`snapshot_session`), its browser takes the shot in a
    new page; otherwise a browser is started for this one shot.

    Raises
    ------
    BrowserUnavailable
        Chromium or Playwright is missing.
    RecordingError
        The recording cannot be read or has no signal series.
    SnapshotError
        The viewer crashed or raised an uncaught page error, or within ``timeout`` seconds no
        frame was both fully drawn and still; the message names what was missing.
    """
    return capture(recording, png_path, size=size, timeout=timeout, every_source=every_source, session=session).path


def capture(
    recording: str | os.PathLike[str],
    png_path: str | os.PathLike[str],
    *,
    size: Sequence[int] = DEFAULT_SIZE,
    timeout: float = DEFAULT_TIMEOUT,
    require_drawn: bool = True,
    every_source: bool = True,
    session: SnapshotSession | None = None,
) -> Capture:
    """`snapshot`, returning also the viewer's state, the failed requests and the last check.

    Parameters
    ----------
    recording, png_path : path-like
        The ``.rrd`` file and the PNG to write. ``png_path`` is written only when the shot is
        done; on a timeout the last frame goes to ``<stem>.unfinished.png`` beside it instead.
    size : (int, int)
        Viewport width and height in pixels. The pixel thresholds are for `DEFAULT_SIZE`.
    timeout : float
        Seconds from browser launch (with a ``session``: from opening the page) until the shot
        must be done.
    require_drawn : bool
        If False, the first frame that agrees with the one before it is taken, drawn or not
        (for screenshots of deliberately broken recordings).
    session : SnapshotSession or None
        A running browser (`snapshot_session`) to take the shot in, in a page of its own that is
        closed afterwards; None starts a browser for this shot and closes it.

    Raises
    ------
    BrowserUnavailable, RecordingError, SnapshotError
        As `snapshot`.
    """
    if session is None:
        # Before the recording is read: a missing browser is said first, whatever the file.
        find_chromium()
        _playwright()
    signals, sources = recording_layout(recording)
    colours = source_colours(sources)
    png_path = Path(png_path)
    png_path.parent.mkdir(parents=True, exist_ok=True)
    width, height = (int(v) for v in size)
    with start_web_server(Path(recording), port=free_port_pair()) as server:
        start = time.monotonic()
        deadline = start + timeout
        with contextlib.ExitStack() as stack:
            browser = (session or stack.enter_context(snapshot_session())).browser
            page = browser.new_page(viewport={"width": width, "height": height}, color_scheme="light")
            stack.callback(page.close)
            page_errors: list[str] = []
            failed: list[str] = []
            page.on("pageerror", lambda error: page_errors.append(str(error).splitlines()[0]))
            page.on("requestfailed", lambda request: failed.append(request.url))
            page.goto(server.url + URL_OPTIONS)
            _wait_until_started(page, page_errors, deadline, timeout)
            page.evaluate(_PANELS_SCRIPT)
            png, frames, changed, check = _wait_until_drawn_and_still(
                page, page_errors, deadline, timeout, start, png_path,
                signals=signals if require_drawn else None, colours=colours, every_source=every_source,
            )
            state = bytes(page.evaluate("Array.from(window._handle.viewer_state())"))
            _raise_if_broken(page, page_errors)
        seconds = time.monotonic() - start
    png_path.write_bytes(png)
    return Capture(
        png_path, active_timeline(state), state, tuple(failed), seconds,
        frames=frames, changed_pixels=changed, check=check, signals=signals, sources=sources,
    )


def _wait_until_started(page, page_errors: list[str], deadline: float, timeout: float) -> None:
    while True:
        _raise_if_broken(page, page_errors)
        if page.is_visible(CANVAS) and page.evaluate("typeof window._handle === 'object'"):
            return
        if time.monotonic() > deadline:
            raise SnapshotError(f"the viewer did not start within {timeout:g} s ({CANVAS} never visible)")
        page.wait_for_timeout(100)


def changed_pixels(a: np.ndarray, b: np.ndarray) -> int:
    """Pixels in which two RGB images differ in any channel (every pixel if their sizes differ)."""
    if a.shape != b.shape:
        return max(a.shape[0] * a.shape[1], b.shape[0] * b.shape[1])
    return int((a != b).any(axis=2).sum())


def _decode_png(data: bytes) -> np.ndarray:
    from PIL import Image

    with Image.open(io.BytesIO(data)) as image:
        return np.asarray(image.convert("RGB"))


def _wait_until_drawn_and_still(
    page, page_errors, deadline, timeout, start, png_path, *, signals, colours, every_source=True
) -> tuple[bytes, int, int | None, PlaybackCheck | None]:
    """Screenshots every `FRAME_INTERVAL` s until one passes the checks (``signals`` None: no
    checks) and agrees with the one before it; return its PNG, the frame count, the pixels that
    changed and its check."""
    previous: np.ndarray | None = None
    frames = 0
    while True:
        _raise_if_broken(page, page_errors)
        remaining_ms = max(1000.0, (deadline - time.monotonic()) * 1000)
        try:
            png = page.screenshot(timeout=remaining_ms)
        except _playwright_error() as error:  # its TimeoutError, or the page closed
            _raise_if_broken(page, page_errors)
            detail = str(error).splitlines()[0] if str(error) else type(error).__name__
            raise SnapshotError(f"after {time.monotonic() - start:.0f} s: no screenshot ({detail})") from error
        frames += 1
        image = _decode_png(png)
        check = (
            check_playback(image, colours=colours, signals=signals, every_source=every_source)
            if signals is not None
            else None
        )
        changed = None if previous is None else changed_pixels(previous, image)
        drawn = check is None or check.ok
        still = changed is not None and changed <= MAX_CHANGED_PIXELS
        if drawn and still:
            return png, frames, changed, check
        if time.monotonic() > deadline:
            unfinished = png_path.with_name(f"{png_path.stem}.unfinished.png")
            unfinished.write_bytes(png)
            missing = [] if drawn else list(check.missing)
            if changed is None:
                missing.append("only one frame taken")
            elif not still:
                missing.append(f"frames still changing ({changed} px differ between the last two)")
            raise SnapshotError(
                f"after {time.monotonic() - start:.0f} s ({frames} frames, timeout {timeout:g} s): "
                + "; ".join(missing)
                + f" (last frame: {unfinished})"
            )
        previous = image
        page.wait_for_timeout(FRAME_INTERVAL * 1000)


def _raise_if_broken(page, page_errors: list[str]) -> None:
    if page_errors:
        raise SnapshotError(f"page error in the viewer: {page_errors[0]}")
    text = page.inner_text("#center_text") if page.query_selector("#center_text") else ""
    for crash in CRASH_TEXTS:
        if crash in text:
            detail = " ".join(text.split())[:300]
            raise SnapshotError(f"the viewer shows its crash page: {detail}")


# --- the viewer's state -----------------------------------------------------------------------

# Field path of the active timeline's name in the viewer's GetStateResponse (rerun 0.41):
# 3 = the active recording's state, 3 = its time cursor, 1 = the timeline, 1 = its name.
# (3.2, repeated, holds one saved cursor per timeline visited, so it is not the active one.)
# Found by decoding the message (rerun-sdk ships no schema) with the blueprint's time panel
# set to tau and, on purpose, to log_time.
ACTIVE_TIMELINE_FIELD = (3, 3, 1, 1)


def _varint(data: bytes, i: int) -> tuple[int, int]:
    value = shift = 0
    while True:
        byte = data[i]
        i += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return value, i


def protobuf_field(data: bytes, path: Sequence[int]) -> bytes | None:
    """The first length-delimited field at ``path`` (field numbers, outermost first), or None."""
    i = 0
    try:
        while i < len(data):
            key, i = _varint(data, i)
            number, wire = key >> 3, key & 7
            if wire == 0:
                _, i = _varint(data, i)
            elif wire == 1:
                i += 8
            elif wire == 5:
                i += 4
            elif wire == 2:
                length, i = _varint(data, i)
                value = data[i : i + length]
                i += length
                if number == path[0]:
                    found = value if len(path) == 1 else protobuf_field(value, path[1:])
                    if found is not None:
                        return found
            else:
                return None
    except IndexError:
        return None
    return None


def active_timeline(viewer_state: bytes) -> str | None:
    """Name of the timeline the viewer is on, from its encoded state."""
    name = protobuf_field(viewer_state, ACTIVE_TIMELINE_FIELD)
    return name.decode("utf-8", "replace") if name is not None else None


# --- pixels -----------------------------------------------------------------------------------


def read_png(path: str | os.PathLike[str]) -> np.ndarray:
    """(height, width, 3) uint8 RGB of an image file.

    Pillow is a dependency of rerun-sdk, so it is present wherever the harness is installed.
    """
    from PIL import Image

    with Image.open(path) as image:
        return np.asarray(image.convert("RGB"))


@dataclasses.dataclass(frozen=True)
class Box:
    """A screen rectangle in pixels, [x0, x1) x [y0, y1)."""

    x0: int
    y0: int
    x1: int
    y1: int

    def crop(self, image: np.ndarray) -> np.ndarray:
        return image[self.y0 : self.y1, self.x0 : self.x1]

    def right(self, fraction: float) -> "Box":
        """The right ``fraction`` of the box's width."""
        return Box(self.x1 - round(fraction * (self.x1 - self.x0)), self.y0, self.x1, self.y1)


# Bottom bar of the collapsed time panel, in pixels at any window size.
TIME_BAR_HEIGHT = 28
# Title row of each panel, and the tick-label row under each plot.
PANEL_TITLE_HEIGHT = 24
TICK_LABEL_HEIGHT = 14


def panel_boxes(width: int, height: int, signals: Sequence[str] = ("z1", "z2", "x")) -> dict[str, Box]:
    """Plot areas of the signal panels and the 3D panel in a `snapshot` of the harness blueprint.

    The blueprint is three equal columns (signals | errors | scene over summary) and the signal
    column stacks one panel per signal; the snapshot gives the viewport the whole page above
    the time bar. Each box leaves out the panel's title row and its tick labels, and a few
    pixels at every border.
    """
    viewport = height - TIME_BAR_HEIGHT
    column = width // 3
    boxes = {}
    row = viewport / len(signals)
    for k, signal in enumerate(signals):
        top, bottom = round(k * row), round((k + 1) * row)
        boxes[signal] = Box(4, top + PANEL_TITLE_HEIGHT, column - 4, bottom - TICK_LABEL_HEIGHT)
    boxes["scene"] = Box(2 * column + 4, PANEL_TITLE_HEIGHT, width - 4, viewport // 2 - 4)
    return boxes


# A pixel is "of" a colour when every channel is within this many levels of it: the core of a
# line is in, and its anti-aliased edges where they are still mostly its colour; a blend of half
# one line and half another is out. (30 left out most of msm in fig6's phi panel, where msm lies
# within a pixel of mujoco, which is drawn over it: see the measurements below.)
COLOUR_TOLERANCE = 45
# The lines are counted in the right LINE_REGION of each plot box only. Its left part holds the
# y tick labels and the legend (rerun puts it in the bottom-left corner, ~120 px wide with
# "reference"), whose dark text is within tolerance of the reference's colour (40, 40, 40): a
# legend alone gives the reference colour ~250 px in ~55 columns, more than a thin line. The
# right 60 % starts ~15 px right of the legend at 1024 px wide; it holds nothing but the lines,
# the grid and the time cursor.
LINE_REGION = 0.6
# Thresholds, from 1024x640 snapshots (--periods 2) of fig2b (the oscillator; msm visibly apart
# from mujoco, which hides the middle of the wide reference line) and fig6 (the pendulum; in its
# phi panel msm stays within ~2 px of mujoco, which is drawn over it, so little of msm shows).
# Counted in the line region (200 columns) at COLOUR_TOLERANCE, per signal panel:
#
#   fig2b                     reference ~600 px / 200 columns, msm ~510-525 px / ~185-190,
#                             mujoco ~540-555 px / ~200
#   fig6                      reference ~790-940 px / 200, mujoco ~370-570 px / 200,
#                             msm 310-314 px / 129-138 in z1 and z2, 137 px / 106 columns in phi
#   views at missing entities reference 1 px / 1 column, msm 0, mujoco 0
#   time panel on log_time    reference 46 px / 9 columns (the time cursor), msm 0, mujoco 0
#
# MIN_PIXELS = 80 sits 1.7x under the thinnest line (msm in fig6's phi, 137 px) and 1.7x over
# the time cursor (46 px); MIN_COLUMNS = 30 sits 3.5x under that line's 106 columns and 3.3x
# over the cursor's 9. The whole-frame checks above (frames that agree) take care of lines still
# being drawn; these thresholds tell a drawn line from none.
MIN_PIXELS = 80
MIN_COLUMNS = 30
# The 3D panel is "not empty" when this many pixels differ from its background (by more than
# 40 levels; the grid is fainter). Measured: 1177 (fig2b), 1248 (fig6) and 1473 (the good
# fixture) with the scene drawn, 0 without.
MIN_SCENE_PIXELS = 500


@dataclasses.dataclass(frozen=True)
class ColourCount:
    pixels: int
    columns: int


@dataclasses.dataclass(frozen=True)
class PlaybackCheck:
    """What `check_playback` found.

    Attributes
    ----------
    counts : mapping of str to mapping of str to ColourCount
        Panel -> source -> pixels and columns of the source's colour in the panel's line region.
    scene_pixels : int
        Pixels of the 3D panel that differ from its background.
    problems : tuple of str
        One line per missing line or empty panel, with the numbers; empty when all is well.
    missing : tuple of str
        The same, short: "mujoco not drawn in panel phi", "3D view empty".
    """

    counts: Mapping[str, Mapping[str, ColourCount]]
    scene_pixels: int
    problems: tuple[str, ...]
    missing: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return not self.problems


def error_panel_boxes(width: int, height: int, signals: Sequence[str] = ("z1", "z2", "x")) -> dict[str, Box]:
    """Plot areas of the error panels: the middle column, one panel per signal as in `panel_boxes`."""
    column = width // 3
    return {
        signal: Box(column + 4, box.y0, 2 * column - 4, box.y1)
        for signal, box in panel_boxes(width, height, signals).items()
        if signal != "scene"
    }


def colour_rows(region: np.ndarray, colour: Sequence[int], tolerance: int = COLOUR_TOLERANCE) -> int:
    """How many rows of ``region`` hold ``colour``: a flat line takes a few, a curve many."""
    near = np.abs(region.astype(np.int16) - np.asarray(colour, dtype=np.int16)).max(axis=2) <= tolerance
    return int(near.any(axis=1).sum())


def colour_count(region: np.ndarray, colour: Sequence[int], tolerance: int = COLOUR_TOLERANCE) -> ColourCount:
    """Pixels of ``region`` within ``tolerance`` of ``colour`` in every channel, and their columns."""
    near = np.abs(region.astype(np.int16) - np.asarray(colour, dtype=np.int16)).max(axis=2) <= tolerance
    return ColourCount(int(near.sum()), int(near.any(axis=0).sum()))


def check_playback(
    image: np.ndarray | str | os.PathLike[str],
    *,
    colours: Mapping[str, Sequence[int]] | None = None,
    signals: Sequence[str] = ("z1", "z2", "x"),
    min_pixels: int = MIN_PIXELS,
    min_columns: int = MIN_COLUMNS,
    every_source: bool = True,
) -> PlaybackCheck:
    """Check a `snapshot` of a harness recording from its pixels.

    Every source's series colour must cover at least ``min_pixels`` pixels and ``min_columns``
    columns of the line region (the right `LINE_REGION` of the plot) of every signal panel, and
    the 3D panel must not be blank.

    Parameters
    ----------
    image : ndarray or path
        RGB screenshot, or a PNG file.
    colours : mapping of str to RGB, optional
        Source -> series colour; default `harness.outputs.recording.SOURCE_STYLES` (for a given
        recording: ``source_colours(recording_layout(path)[1])``).
    signals : sequence of str
        The signal panels, top to bottom (for a given recording: ``recording_layout(path)[0]``).
    every_source : bool
        Require every source's line in every panel; False: at least one source's (lines that
        coincide hide each other).
    """
    if not isinstance(image, np.ndarray):
        image = read_png(image)
    if colours is None:
        from harness.outputs.recording import SOURCE_STYLES

        colours = {source: style.color for source, style in SOURCE_STYLES.items()}
    height, width = image.shape[:2]
    boxes = panel_boxes(width, height, signals)
    problems = []
    missing = []
    counts = {}
    for signal in signals:
        region = boxes[signal].right(LINE_REGION).crop(image)
        counts[signal] = {source: colour_count(region, colour) for source, colour in colours.items()}
        shown = [s for s, c in counts[signal].items() if c.pixels >= min_pixels and c.columns >= min_columns]
        for source, count in counts[signal].items():
            if source not in shown and (every_source or not shown):
                problems.append(
                    f"panel {signal}: {source} line missing ({count.pixels} px < {min_pixels} or "
                    f"{count.columns} columns < {min_columns} of colour {tuple(colours[source])})"
                )
                missing.append(f"{source} not drawn in panel {signal}")
    scene = boxes["scene"].crop(image).astype(np.int16)
    background = np.median(scene.reshape(-1, 3), axis=0)
    scene_pixels = int((np.abs(scene - background).max(axis=2) > 40).sum())
    if scene_pixels < MIN_SCENE_PIXELS:
        problems.append(f"3D panel is empty ({scene_pixels} px differ from its background < {MIN_SCENE_PIXELS})")
        missing.append("3D view empty")
    return PlaybackCheck(counts, scene_pixels, tuple(problems), tuple(missing))
