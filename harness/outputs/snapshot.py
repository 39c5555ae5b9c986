"""Screenshots of a recording in the real rerun web viewer, and a check of what they show.

`snapshot` serves a recording exactly as ``harness view --web`` does
(`harness.outputs.viewer.start_web_server`), opens the viewer in headless Chromium through Playwright
and saves a PNG once the viewer has drawn. `check_playback` reads such a screenshot back and
says, from the pixels, whether every source's line is drawn in every signal panel and the 3D
panel is not empty.

The browser is the system's Chromium (Debian package ``chromium``), never one downloaded by
Playwright. It renders through software WebGL2 (SwiftShader) and every host but 127.0.0.1 is
unresolvable, so a snapshot needs neither a GPU nor the network. Without Chromium or
Playwright `snapshot` raises `BrowserUnavailable`.

For a layout that is the same on every machine the snapshot hides the viewer's top bar and
its blueprint and selection panels, collapses the time panel to its one-line bar (which
still names the timeline), and uses the light theme: the viewport then fills the page with the
recording's own blueprint (signals | errors | scene over summary).
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from harness.core.errors import ViewerError
from harness.outputs.viewer import free_port_pair, start_web_server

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
LOAD_TIMEOUT = 40.0
SETTLE_SECONDS = 5.0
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
    """The viewer crashed, raised a page error, or did not draw in time."""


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
        Wall time from browser launch to screenshot.
    """

    path: Path
    active_timeline: str | None
    viewer_state: bytes
    failed_requests: tuple[str, ...]
    seconds: float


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


def snapshot(recording: str | os.PathLike[str], png_path: str | os.PathLike[str], *, size=DEFAULT_SIZE) -> Path:
    """Save a screenshot of ``recording`` in the web viewer to ``png_path``; return the path.

    Raises
    ------
    BrowserUnavailable
        Chromium or Playwright is missing.
    SnapshotError
        The viewer crashed, raised an uncaught page error or did not draw in time.
    """
    return capture(recording, png_path, size=size).path


def capture(
    recording: str | os.PathLike[str],
    png_path: str | os.PathLike[str],
    *,
    size: Sequence[int] = DEFAULT_SIZE,
    settle: float = SETTLE_SECONDS,
) -> Capture:
    """`snapshot`, returning also the viewer's state and the failed requests."""
    chromium = find_chromium()
    sync_playwright = _playwright()
    png_path = Path(png_path)
    png_path.parent.mkdir(parents=True, exist_ok=True)
    width, height = (int(v) for v in size)
    with start_web_server(Path(recording), port=free_port_pair()) as server:
        start = time.monotonic()
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=str(chromium), args=list(CHROMIUM_ARGS), headless=True)
            try:
                page = browser.new_page(viewport={"width": width, "height": height}, color_scheme="light")
                page_errors: list[str] = []
                failed: list[str] = []
                page.on("pageerror", lambda error: page_errors.append(str(error).splitlines()[0]))
                page.on("requestfailed", lambda request: failed.append(request.url))
                page.goto(server.url + URL_OPTIONS)
                _wait_until_drawn(page, page_errors)
                page.evaluate(_PANELS_SCRIPT)
                # The canvas is visible once the app started; the recording streams in and the
                # software renderer draws it over the next seconds.
                deadline = time.monotonic() + settle
                while time.monotonic() < deadline:
                    page.wait_for_timeout(250)
                    _raise_if_broken(page, page_errors)
                state = bytes(page.evaluate("Array.from(window._handle.viewer_state())"))
                page.screenshot(path=str(png_path))
                _raise_if_broken(page, page_errors)
            finally:
                browser.close()
        seconds = time.monotonic() - start
    return Capture(png_path, active_timeline(state), state, tuple(failed), seconds)


def _wait_until_drawn(page, page_errors: list[str]) -> None:
    deadline = time.monotonic() + LOAD_TIMEOUT
    while True:
        _raise_if_broken(page, page_errors)
        if page.is_visible(CANVAS) and page.evaluate("typeof window._handle === 'object'"):
            return
        if time.monotonic() > deadline:
            raise SnapshotError(f"the viewer did not start within {LOAD_TIMEOUT:g} s ({CANVAS} never visible)")
        page.wait_for_timeout(100)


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


# A pixel is "of" a colour when every channel is within this many levels of it: anti-aliased
# edges and the blending of a thin line over the wide reference stay out, the line's core is in.
COLOUR_TOLERANCE = 30
# Thresholds, from 1024x640 snapshots of fig2b at --periods 2 (mu = 1e-4, where MuJoCo and
# the reference differ by well under a pixel, so each thin line hides the middle of the wide
# reference line and only its edges stay visible). Per signal panel, measured:
#
#   good recording            reference ~970-1000 px / ~302 columns, msm ~520-540 px / ~214-226,
#                             mujoco ~636-646 px / ~267-271
#   views at missing entities reference 27-28 px / 10 columns (axis tick labels), msm 0, mujoco 0
#   time panel on log_time    reference 71-72 px / 18 columns (labels), msm 0, mujoco 0
#
# A legend swatch (drawn only when the series is) adds ~50 px in ~10 columns. MIN_PIXELS = 200
# is ~3x what labels and a swatch give and under 0.4x the thinnest line (msm, ~520): a line
# drawn in only part of a panel, or hidden under another, fails it. MIN_COLUMNS = 150 asks
# that the colour spans about half the plot width (~330 columns), which no label or swatch does.
MIN_PIXELS = 200
MIN_COLUMNS = 150
# The 3D panel is "not empty" when this many pixels differ from its background (by more than
# 40 levels; the grid is fainter). Measured: 1200-1500 with the scene drawn, 0 without.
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
        Panel -> source -> pixels and columns of the source's colour.
    scene_pixels : int
        Pixels of the 3D panel that differ from its background.
    problems : tuple of str
        One line per missing line or empty panel; empty when all is well.
    """

    counts: Mapping[str, Mapping[str, ColourCount]]
    scene_pixels: int
    problems: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.problems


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
) -> PlaybackCheck:
    """Check a `snapshot` of a harness recording from its pixels.

    Every source's series colour must cover at least ``min_pixels`` pixels and
    ``min_columns`` columns of every signal panel, and the 3D panel must not be blank.

    Parameters
    ----------
    image : ndarray or path
        RGB screenshot, or a PNG file.
    colours : mapping of str to RGB, optional
        Source -> series colour; default `harness.outputs.recording.SOURCE_STYLES`.
    signals : sequence of str
        The signal panels, top to bottom.
    """
    if not isinstance(image, np.ndarray):
        image = read_png(image)
    if colours is None:
        from harness.outputs.recording import SOURCE_STYLES

        colours = {source: style.color for source, style in SOURCE_STYLES.items()}
    height, width = image.shape[:2]
    boxes = panel_boxes(width, height, signals)
    problems = []
    counts = {}
    for signal in signals:
        region = boxes[signal].crop(image)
        counts[signal] = {source: colour_count(region, colour) for source, colour in colours.items()}
        for source, count in counts[signal].items():
            if count.pixels < min_pixels or count.columns < min_columns:
                problems.append(
                    f"panel {signal}: {source} line missing ({count.pixels} px < {min_pixels} or "
                    f"{count.columns} columns < {min_columns} of colour {tuple(colours[source])})"
                )
    scene = boxes["scene"].crop(image).astype(np.int16)
    background = np.median(scene.reshape(-1, 3), axis=0)
    scene_pixels = int((np.abs(scene - background).max(axis=2) > 40).sum())
    if scene_pixels < MIN_SCENE_PIXELS:
        problems.append(f"3D panel is empty ({scene_pixels} px differ from its background < {MIN_SCENE_PIXELS})")
    return PlaybackCheck(counts, scene_pixels, tuple(problems))
