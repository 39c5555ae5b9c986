"""report.html (harness issue 17): report.md's Markdown as one self-contained page.

The unit tests render a small Markdown with the report's constructs (a table, anchors written as
raw HTML, ``<br>`` in a cell, an image); one test writes the page through ``validate`` with a
fake section; the e2e test opens that page in headless Chromium from a ``file://`` URL.
"""

from __future__ import annotations

import base64
import contextlib
import io
import os
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from harness.outputs.snapshot import BrowserUnavailable, snapshot_session
from harness.report.figures import new_figure, save_figure
from harness.report.html import report_html
from harness.report.section import Context, Section, Table
from harness.report.validate import validate

MARKDOWN = """# Tiny report

## Plain heading

Some text.

<a id="section-one"></a>

## One `x`

| name | value |
| --- | --- |
| <script>alert(1)</script> | 1<br>2 |
| mu <S>/2 | <a href="http://example.com">out</a> |

![a red dot](dot.png)

<div onclick="alert(2)">a raw block</div>
"""


def _dot(folder: Path) -> bytes:
    Image.new("RGB", (4, 3), (255, 0, 0)).save(folder / "dot.png")
    return (folder / "dot.png").read_bytes()


def test_the_page_embeds_its_image_and_links_its_contents_to_each_heading(tmp_path):
    png = _dot(tmp_path)
    page = report_html(MARKDOWN, folder=tmp_path)
    assert f'<img src="data:image/png;base64,{base64.b64encode(png).decode()}" alt="a red dot" />' in page
    assert "<title>Tiny report</title>" in page and '<meta charset="utf-8">' in page
    assert page.index("<h1>Tiny report</h1>") < page.index("<nav") < page.index("<h2")
    # The heading after an anchor links to the anchor; one without gets an id of its own.
    assert '<p><a id="section-one"></a></p>' in page
    assert '<li><a href="#section-one">One <code>x</code></a></li>' in page
    assert '<h2 id="heading-plain-heading">Plain heading</h2>' in page
    assert '<li><a href="#heading-plain-heading">Plain heading</a></li>' in page
    assert "<table>" in page and "<td>1<br>2</td>" in page
    assert 'src="http' not in page and 'href="http' not in page


def test_raw_html_other_than_the_anchors_and_line_breaks_is_escaped(tmp_path):
    _dot(tmp_path)
    page = report_html(MARKDOWN, folder=tmp_path)
    assert "<td>&lt;script&gt;alert(1)&lt;/script&gt;</td>" in page and "<script" not in page
    # <S> parses as a tag (strike-through, were it passed through); the text shows it.
    assert "<td>mu &lt;S&gt;/2</td>" in page
    # A link's </a> is not kept: only an anchor's own.
    assert "<td>&lt;a href=&quot;http://example.com&quot;&gt;out&lt;/a&gt;</td>" in page
    assert "<p>&lt;div onclick=&quot;alert(2)&quot;&gt;a raw block&lt;/div&gt;</p>" in page and "<div" not in page


def test_a_missing_image_is_an_error_naming_it(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"image dot\.png of the report not found.*dot\.png"):
        report_html(MARKDOWN, folder=tmp_path)


def test_an_image_from_a_url_is_refused(tmp_path):
    with pytest.raises(ValueError, match="image must be a file of the report's folder, got 'http://example.com/a.png'"):
        report_html("![remote](http://example.com/a.png)", folder=tmp_path)


def _one_figure(context: Context) -> Section:
    figure, axes = new_figure()
    axes[0, 0].plot(np.linspace(0.0, 1.0, 11) ** 2)
    table = Table(header=("test", "status"), rows=(("`a`<br>`b`", "confirmed"),))
    return Section(
        key="one",
        title="One figure",
        body="A parabola.\n\n" + table.markdown(),
        figures=(save_figure(figure, context, "parabola.png", "a parabola"),),
    )


def _report(out: Path) -> tuple[str, io.StringIO]:
    log = io.StringIO()
    validate(out, quick=True, jobs=1, snapshots=False, builders=[_one_figure], log=log)
    return (out / "report.html").read_text(encoding="utf-8"), log


def test_validate_writes_report_html_with_the_sections_figure(tmp_path):
    page, log = _report(tmp_path / "r")
    figure = base64.b64encode((tmp_path / "r" / "parabola.png").read_bytes()).decode()
    assert f'<img src="data:image/png;base64,{figure}" alt="a parabola" />' in page
    assert '<li><a href="#section-one">One figure</a></li>' in page
    assert log.getvalue().splitlines()[-1].startswith(f"harness: report written to {tmp_path / 'r' / 'report.md'} and report.html in ")
    # Written in the staging folder and moved with the rest: nothing is left beside the report.
    assert [p.name for p in tmp_path.iterdir()] == ["r"]


@pytest.mark.e2e
def test_the_page_shows_every_image_and_its_contents_links_resolve_in_chromium(tmp_path):
    page, _ = _report(tmp_path / "r")
    with contextlib.ExitStack() as stack:
        try:
            session = stack.enter_context(snapshot_session())
        except BrowserUnavailable as error:
            if os.environ.get("CI", "").lower() == "true":
                pytest.fail(f"CI=true and {error}")
            pytest.skip(f"skipped: {error}")
        started = time.perf_counter()
        tab = session.browser.new_page()
        errors, failed = [], []
        tab.on("console", lambda message: errors.append(message.text) if message.type == "error" else None)
        tab.on("requestfailed", lambda request: failed.append(request.url))
        # goto returns after the load event: every <img> has loaded or failed by then.
        tab.goto((tmp_path / "r" / "report.html").as_uri())
        images = tab.evaluate("[...document.images].map(i => i.complete && i.naturalWidth > 0)")
        links = tab.evaluate(
            "[...document.querySelectorAll('a[href^=\"#\"]')]"
            ".map(a => [a.getAttribute('href'), document.getElementById(a.hash.slice(1)) !== null])"
        )
        seconds = time.perf_counter() - started
    # One figure. In-page links: the nav's two (no goals: Contents, One figure) and report.md's own contents.
    assert images == [True]
    assert sorted(href for href, _ in links) == ["#heading-contents", "#section-one", "#section-one"]
    assert all(found for _, found in links), links
    # The Content-Security-Policy lets nothing load but the page: a blocked resource logs an error.
    assert errors == [] and failed == []
    print(f"\nreport.html in chromium: {seconds:.2f} s from new page to checked")
