"""``report.html``: the Markdown of ``report.md`` as one self-contained page.

The page needs neither the report's folder nor a network: every image is embedded as a
``data:`` URI, the style is inline, and a Content-Security-Policy lets the browser load
nothing else (no script, no font, no image outside the page).

Raw HTML in the Markdown: the report holds two kinds, the anchors ``<a id="section-KEY"></a>``
that `harness.report.validate.report_markdown` writes before each section (its contents link to
them) and ``<br>`` line breaks inside table cells (the errata). markdown-it's ``html`` option is
on so that these two are parsed as tags, and only they are written as HTML; any other tag is
written as escaped text, as report.md's source shows it. A cell that says ``mu <S>/2`` shows
``<S>`` (with raw HTML passed through it would start a strike-through), and a ``<script>`` is
shown, never run.
"""

from __future__ import annotations

import base64
import errno
import html
import mimetypes
import re
import urllib.parse
from collections.abc import Sequence
from pathlib import Path

from markdown_it import MarkdownIt
from markdown_it.token import Token

#: The raw tags written as HTML (see the module docstring); an anchor only with its ``</a>``.
_ANCHOR = re.compile(r'<a id="(section-[A-Za-z0-9_-]+)">')
_LINE_BREAK = re.compile(r"<br\s*/?>")

_STYLE = """
body { max-width: 64rem; margin: 2rem auto; padding: 0 1rem; font: 16px/1.5 sans-serif; color: #222; }
nav { border: 1px solid #ccc; background: #f7f7f7; padding: 0.5rem 1rem; }
table { border-collapse: collapse; margin: 1rem 0; display: block; overflow-x: auto; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.5rem; text-align: left; vertical-align: top; }
th { background: #eee; }
tbody tr:nth-child(even) { background: #fafafa; }
img { max-width: 100%; height: auto; }
code { background: #f2f2f2; padding: 0 0.2em; }
/* Long code in a cell (the errata's test names) wraps; a cell of lines (<br>) keeps 24 characters. */
td code { overflow-wrap: anywhere; }
td:has(br) { min-width: 24ch; }
"""

# Nothing but the page itself: its inline style and its data: images.
_POLICY = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"


def _markdown() -> MarkdownIt:
    md = MarkdownIt("commonmark", {"html": True}).enable("table")

    def html_inline(self, tokens: Sequence[Token], idx: int, options, env) -> str:
        token = tokens[idx]
        return token.content if token.meta.get("kept") else html.escape(token.content)

    # Neither kept kind is a block (an anchor followed by its </a> starts no HTML block in
    # CommonMark): a raw HTML block is always written as text.
    def html_block(self, tokens: Sequence[Token], idx: int, options, env) -> str:
        return f"<p>{html.escape(tokens[idx].content.strip())}</p>\n"

    md.add_render_rule("html_inline", html_inline)
    md.add_render_rule("html_block", html_block)
    return md


def _data_uri(src: str, folder: Path) -> str:
    """The image file ``src`` of ``folder`` as a ``data:`` URI."""
    parts = urllib.parse.urlsplit(src)
    if parts.scheme or parts.netloc or src.startswith("/"):
        raise ValueError(f"image must be a file of the report's folder, got {src!r}")
    path = folder / urllib.parse.unquote(parts.path)
    kind = mimetypes.guess_type(path.name)[0]
    if kind is None or not kind.startswith("image/"):
        raise ValueError(f"image must be an image file (.png, ...), got {src!r}")
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise FileNotFoundError(errno.ENOENT, f"image {src} of the report not found", str(path)) from None
    return f"data:{kind};base64,{base64.b64encode(data).decode('ascii')}"


def _mark_kept_html(children: Sequence[Token]) -> str | None:
    """Mark the raw tags of an inline run written as HTML; the anchor's id if the run is one alone."""
    anchor = None
    for i, token in enumerate(children):
        if token.type != "html_inline":
            continue
        opened = _ANCHOR.fullmatch(token.content)
        closes = i + 1 < len(children) and children[i + 1].type == "html_inline" and children[i + 1].content == "</a>"
        if opened and closes:
            token.meta["kept"] = children[i + 1].meta["kept"] = True
            anchor = opened.group(1) if len(children) == 2 else None
        elif _LINE_BREAK.fullmatch(token.content):
            token.meta["kept"] = True
    return anchor


def _heading_id(text: str, taken: set[str]) -> str:
    """An id for a heading without an anchor before it, ``heading-goals``, unique in the page."""
    slug = "heading-" + (re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-") or "untitled")
    candidate, n = slug, 1
    while candidate in taken:
        n += 1
        candidate = f"{slug}-{n}"
    return candidate


def report_html(markdown: str, *, folder: Path) -> str:
    """``markdown`` (report.md's text) as one HTML page with its images embedded.

    Each ``##`` heading gets an entry in the page's table of contents, linked to the
    ``<a id="section-...">`` anchor just before it, or else to an id given to the heading. The
    page's ``<title>`` is the first ``#`` heading, and the contents follow it.

    Parameters
    ----------
    markdown : str
        The report's Markdown (CommonMark with tables).
    folder : Path
        Where the images it names are, by paths relative to it.

    Raises
    ------
    FileNotFoundError
        An image it names is not in ``folder`` (the message names it): no page is made.
    ValueError
        An image is a URL or an absolute path, or not an image file by its name.
    """
    md = _markdown()
    tokens = md.parse(markdown)
    anchors: dict[int, str] = {}  # index of an inline run that is an anchor alone -> its id
    headings: list[tuple[str, Token]] = []  # (id, inline run) of each ## heading
    title, after_title = None, 0
    for i, token in enumerate(tokens):
        if token.type == "inline":
            for child in token.children or ():
                if child.type == "image":
                    child.attrSet("src", _data_uri(str(child.attrGet("src")), folder))
            anchor = _mark_kept_html(token.children or ())
            if anchor is not None:
                anchors[i] = anchor
        elif token.type == "heading_open" and token.tag == "h1" and title is None:
            title, after_title = tokens[i + 1].content, i + 3  # heading_open, inline, heading_close
        elif token.type == "heading_open" and token.tag == "h2":
            # The anchor's paragraph ends just before the heading: paragraph_open, inline, paragraph_close.
            id_ = anchors.get(i - 2) if tokens[i - 1].type == "paragraph_close" else None
            if id_ is None:
                id_ = _heading_id(tokens[i + 1].content, {h for h, _ in headings})
                token.attrSet("id", id_)
            headings.append((id_, tokens[i + 1]))
    render = md.renderer.render
    entries = "\n".join(
        f'<li><a href="#{html.escape(id_)}">{md.renderer.renderInline(inline.children or [], md.options, {})}</a></li>'
        for id_, inline in headings
    )
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f'<meta http-equiv="Content-Security-Policy" content="{_POLICY}">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{html.escape(title or 'report')}</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n"
        f"<main>\n{render(tokens[:after_title], md.options, {})}"
        f'<nav aria-label="Table of contents">\n<ol>\n{entries}\n</ol>\n</nav>\n'
        f"{render(tokens[after_title:], md.options, {})}</main>\n</body>\n</html>\n"
    )
