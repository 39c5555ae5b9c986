"""Issue 8, section 5 and part of section 3: the shipped errata, the user-facing command line
(--help, --version, negative numbers, bench units) and Markdown-safe summary tables."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from markdown_it import MarkdownIt

import harness
from harness import bench
from harness.cli import main
from harness.core.version import __version__
from harness.outputs.registry import summarize
from harness.outputs.summaries.common import markdown, markdown_cell, text_table

ROOT = Path(__file__).resolve().parent.parent
ERRATA = ROOT / "harness" / "errata.md"
#: A test named in the errata: a list item `tests/file.py::test_name`.
TEST_REFERENCE = re.compile(r"^- `(tests/[\w/]+\.py)::(\w+)`$", re.MULTILINE)
VERDICT = re.compile(r"\*\*Verdict: (confirmed|refuted|nuanced)\b")


# --- 1. the errata ----------------------------------------------------------------------------


def _errata_sections() -> dict[str, str]:
    """{"1": text, ..., "11": text, "variants": text}: each entry of harness/errata.md."""
    text = ERRATA.read_text(encoding="utf-8")
    sections = {}
    for heading in re.finditer(r"^### Item (\d+)\b.*$|^## The two variants\b.*$", text, flags=re.MULTILINE):
        following = re.compile(r"^##", re.MULTILINE).search(text, heading.end())
        body = text[heading.end() : following.start() if following else len(text)]
        sections[heading.group(1) or "variants"] = body
    return sections


def test_errata_has_one_entry_per_item_each_with_a_verdict_and_tests():
    sections = _errata_sections()
    assert sorted(sections) == sorted([str(i) for i in range(1, 12)] + ["variants"])
    for item, body in sections.items():
        assert "**Claim.**" in body, item
        assert len(VERDICT.findall(body)) == 1, item
        assert TEST_REFERENCE.search(body), item


def test_every_test_named_in_the_errata_exists():
    references = TEST_REFERENCE.findall(ERRATA.read_text(encoding="utf-8"))
    assert len(references) >= 11
    sources: dict[str, str] = {}
    for path, name in references:
        file = ROOT / path
        assert file.is_file(), path
        source = sources.setdefault(path, file.read_text(encoding="utf-8"))
        assert re.search(rf"^(async )?def {name}\(", source, flags=re.MULTILINE), f"{path}::{name}"


def test_harness_source_points_to_the_shipped_errata():
    stale = [p for p in (ROOT / "harness").rglob("*.py") if "shared/ERRATA" in p.read_text(encoding="utf-8")]
    assert stale == []


# --- 2, 3. --help and --version ---------------------------------------------------------------


def test_top_level_help_is_for_users_and_names_the_commands(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "map user errors" not in out and "harness.runs.api" not in out
    for command in ("run", "view", "bench"):
        assert re.search(rf"^\s+{command}\s+\S", out, flags=re.MULTILINE), command
    for system in ("oscillator", "pendulum"):
        assert system in out
    assert "--version" in out


def test_version_prints_the_package_version(capsys):
    assert main(["--version"]) == 0
    captured = capsys.readouterr()
    assert captured.out == f"harness {__version__}\n"
    assert captured.err == ""
    assert __version__ == harness.__version__


# --- 4. bench: units and meanings -------------------------------------------------------------

FAKE_FIGURES = {
    "callback_over_native": 0.995,
    "python_callback_over_native": 0.27,
    "native_steps_per_s": 612345.0,
    "reference_speedup_vs_ida": 16.2,
    "reference_seconds": 0.0123,
    "ida_seconds": 0.199,
    "reference_x_error": 7.1e-15,
    "ida_x_error": 3.2e-9,
    "rerun_samples_per_s": 4.5e5,
    "check_speedup_2_over_1": 1.8,
}


def test_bench_table_gives_every_figure_a_value_unit_and_meaning():
    lines = bench.format_table(FAKE_FIGURES).splitlines()
    assert lines[0].split() == ["key", "value", "unit", "meaning"]
    assert len(lines) == 1 + len(FAKE_FIGURES)
    for line, (name, value) in zip(lines[1:], FAKE_FIGURES.items()):
        key, shown, unit, *meaning = line.split()
        unit_, meaning_ = bench.FIGURES[name]
        assert (key, float(shown), unit) == (name, pytest.approx(value, rel=1e-3), unit_)
        assert " ".join(meaning) == meaning_ and len(meaning_) > 10


def test_bench_json_keeps_the_flat_figures_and_adds_their_units():
    data = json.loads(bench.to_json(FAKE_FIGURES))
    assert {key: value for key, value in data.items() if key != "units"} == FAKE_FIGURES
    assert list(data) == [*FAKE_FIGURES, "units"]
    assert data["units"] == {name: bench.FIGURES[name][0] for name in FAKE_FIGURES}
    assert data["units"]["native_steps_per_s"] == "steps/s" and data["units"]["ida_seconds"] == "s"


def test_bench_refuses_a_figure_without_a_unit():
    with pytest.raises(ValueError, match="new_figure"):
        bench.format_table({**FAKE_FIGURES, "new_figure": 1.0})


def test_every_figure_measure_returns_is_documented(monkeypatch):
    """measure() with its timed parts faked: the keys it assembles are exactly FIGURES."""
    rates = {s.value: 100.0 + i for i, s in enumerate(bench.Stiffness)}
    solvers = {"reference_seconds": 0.5, "ida_seconds": 8.0, "reference_x_error": 1e-14, "ida_x_error": 1e-9}
    monkeypatch.setattr(bench, "step_rates", lambda: rates)
    monkeypatch.setattr(bench, "reference_versus_ida", lambda: solvers)
    monkeypatch.setattr(bench, "recording_throughput", lambda samples: 1e5)
    monkeypatch.setattr(bench, "check_speedup", lambda: 1.8)
    figures = bench.measure()
    assert list(figures) == list(bench.FIGURES)
    assert figures["reference_speedup_vs_ida"] == 16.0


@pytest.mark.parametrize("as_json", [False, True])
def test_bench_command_prints_the_units(as_json, monkeypatch, capsys):
    monkeypatch.setattr(bench, "measure", lambda: dict(FAKE_FIGURES))
    assert main(["bench", *(["--json"] if as_json else [])]) == 0
    out = capsys.readouterr().out
    if as_json:
        assert json.loads(out)["units"]["rerun_samples_per_s"] == "samples/s"
    else:
        assert "samples/s" in out and "steps/s" in out and out.startswith("key")


# --- 5. negative numbers are values -----------------------------------------------------------


@pytest.mark.parametrize(
    ("system", "arguments", "message"),
    [
        ("oscillator", ["--mu", "-1e-4"], "mu must be in (0, 1)"),
        ("pendulum", ["--mu", "-1E-4"], "mu must be in (0, 1)"),
        ("oscillator", ["--dt", "-1e-3"], "dt must be in (0, "),
        ("oscillator", ["--periods", "-5"], "periods must be in [1, 10000]"),
        ("oscillator", ["--periods", "-2.5e1"], "periods must be in [1, 10000]"),
        ("oscillator", ["--set", "lam=-1"], "lam must be > 0"),
    ],
)
def test_negative_numbers_reach_the_range_check(system, arguments, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", system, *arguments, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"harness: error: {message}"), lines[0]
    value = float(arguments[1].split("=")[-1])
    assert lines[0].endswith(f", got {value}") or lines[0].endswith(f", got {value:g}"), lines[0]
    assert "expected one argument" not in captured.err and "Traceback" not in captured.err
    assert captured.out == "" and not out.exists()


def test_a_negative_number_does_not_swallow_the_next_option(tmp_path, capsys):
    """The value after an option that takes none is still refused, in one line."""
    assert main(["run", "oscillator", "--json", "-1e-4", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip().splitlines() == ["harness: error: unrecognized arguments: -1e-4"]


# --- 6. Markdown tables -----------------------------------------------------------------------


@pytest.fixture(scope="module", params=[("fig2b", 2.5), ("fig6", 1.5)], ids=["fig2b", "fig6"])
def summary(request):
    name, periods = request.param
    return summarize(harness.run(name, periods=periods))


def _tables(text: str) -> list[list[list[str]]]:
    """Each table of ``text`` as rendered by a real Markdown parser: rows of cell contents."""
    tables, row = [], None
    for token in MarkdownIt("commonmark").enable("table").parse(text):
        if token.type == "table_open":
            tables.append([])
        elif token.type == "tr_open":
            row = []
            tables[-1].append(row)
        elif token.type == "inline" and row is not None:
            row.append("".join(child.content for child in token.children))
        elif token.type == "tr_close":
            row = None
    return tables


def test_markdown_table_cells_survive_a_markdown_parser(summary):
    assert any("|" in cell for row in summary.rows for cell in row)  # so the test can fail
    (table,) = _tables(markdown(summary))
    header = ["quantity", *summary.sources]
    assert table[0] == header
    assert len(table) == 1 + len(summary.rows)
    for rendered, row in zip(table[1:], summary.rows):
        assert len(rendered) == len(header)
        assert rendered == [cell.strip() for cell in row]


def test_text_table_is_not_escaped(summary):
    table = text_table(summary)
    assert "\\|" not in table and "max |z1 - ref| (run)" in table


def test_markdown_cell_escapes_every_pipe():
    assert markdown_cell("max |x - ref|") == "max \\|x - ref\\|"
    assert markdown_cell("6.3, n/a") == "6.3, n/a"
