"""`harness validate` (issue 10): the report's assembly, its sweeps' executors and a clean Ctrl-C.

The full `--quick` report is built once per session (`quick_report`), through the CLI, and every
test of its contents reads that folder.
"""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.outputs.snapshot import read_png
from harness.report.errata import errata_items, errata_text
from harness.report.section import Context, Section
from harness.report.validate import SECTIONS, validate
from harness.report.time_histories import run_case
from harness.studies.sweep import local_pool, sweep

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    # Without the viewer snapshots (about 20 s each, 7 recordings): the snapshot path is tested
    # on one recording below.
    out = tmp_path_factory.mktemp("report") / "quick"
    status = main(["validate", "--quick", "--out", str(out), "--no-snapshots"])
    assert status == 0
    return out


#: The report's sections (issue 10, "Sections of the report", 1 to 7).
SECTION_KEYS = {
    "time_histories", "fig3", "fig4", "fig7_8", "msm_validity_oscillator", "msm_validity_pendulum",
    "tiny_mass", "tiny_mass_variants", "chains", "errata",
}


def test_quick_report_has_every_section_figure_and_parsable_json(quick_report):
    report = json.loads((quick_report / "report.json").read_text())
    markdown = (quick_report / "report.md").read_text()
    sections = report["sections"]
    assert set(sections) == SECTION_KEYS and len(SECTIONS) == len(SECTION_KEYS)
    for key, section in sections.items():
        assert f'<a id="section-{key}"></a>' in markdown and f"## {section['title']}" in markdown
        assert section["wall_seconds"] >= 0.0
        for figure in section["figures"]:
            assert f"]({figure['file']})" in markdown
            image = read_png(quick_report / figure["file"])
            # Not blank: a plot has at least a few distinct colours over a sizeable area.
            assert image.shape[0] > 100 and image.shape[1] > 100, figure["file"]
            assert len(np.unique(image.reshape(-1, image.shape[-1]), axis=0)) > 20, figure["file"]
            assert image.std() > 5.0, figure["file"]
        for recording in section["recordings"]:
            assert (quick_report / recording).stat().st_size > 10_000
    assert report["snapshot_note"] in markdown


def test_quick_report_says_the_snapshots_were_not_asked_for(quick_report):
    report = json.loads((quick_report / "report.json").read_text())
    assert report["snapshots"] == [] and report["snapshot_note"].startswith("snapshots skipped: not asked for")


def _one_recording(context: Context) -> Section:
    from helpers import write_synthetic_recording

    write_synthetic_recording(context.out / "synthetic.rrd")
    return Section(key="one", title="One recording", body="A synthetic recording.", recordings=("synthetic.rrd",))


def test_each_recording_gets_a_snapshot_or_the_report_says_why_not(tmp_path):
    from harness.outputs.snapshot import BrowserUnavailable, find_chromium, _playwright

    report = validate(tmp_path / "r", quick=True, jobs=1, builders=[_one_recording], log=io.StringIO())
    markdown = (tmp_path / "r" / "report.md").read_text()
    try:
        find_chromium(), _playwright()
    except BrowserUnavailable:
        if os.environ.get("CI") == "true":
            pytest.fail("CI must have chromium and playwright (.ci/run installs them)")
        assert report.snapshots == () and "snapshots skipped: no chromium" in markdown
        return
    assert report.snapshots == ("synthetic.snapshot.png",)
    assert read_png(tmp_path / "r" / "synthetic.snapshot.png").std() > 5.0
    assert "](synthetic.snapshot.png)" in markdown


def test_without_chromium_the_report_says_snapshots_skipped(tmp_path, monkeypatch):
    monkeypatch.setenv("HARNESS_CHROMIUM", str(tmp_path / "no-such-chromium"))
    report = validate(tmp_path / "r", quick=True, jobs=1, builders=[_one_recording], log=io.StringIO())
    assert report.snapshots == ()
    assert report.snapshot_note.startswith("snapshots skipped: no chromium")
    assert "snapshots skipped: no chromium" in (tmp_path / "r" / "report.md").read_text()


def test_quick_report_leaves_no_staging_folder(quick_report):
    assert [p.name for p in quick_report.parent.iterdir()] == ["quick"]


def test_errata_section_has_one_row_per_item_of_the_shipped_file(quick_report):
    report = json.loads((quick_report / "report.json").read_text())
    items = report["sections"]["errata"]["numbers"]["items"]
    assert [item["number"] for item in items] == list(range(1, 12))
    markdown = (quick_report / "report.md").read_text()
    for item in errata_items(errata_text()):
        assert f"| {item.number}: " in markdown
        assert all(test in markdown for test in item.tests)


def test_the_goals_table_lists_every_goal(quick_report):
    report = json.loads((quick_report / "report.json").read_text())
    goals = [goal for section in report["sections"].values() for goal in section["goals"]]
    markdown = (quick_report / "report.md").read_text()
    assert f"{sum(g['met'] for g in goals)} of {len(goals)} met." in markdown
    for goal in goals:
        assert goal["met"] == (goal["value"] <= goal["target"])


def test_sweep_on_a_process_pool_returns_what_runs_in_process():
    with local_pool(2) as pool:
        pooled = sweep(run_case, ["fig2b", "fig2a"], executor=pool)
    serial = sweep(run_case, ["fig2b", "fig2a"])
    assert [r.prepared.scaled.case.name for r in pooled] == ["fig2b", "fig2a"]
    for a, b in zip(pooled, serial):
        assert a.flat_metrics() == b.flat_metrics()


def test_a_dask_local_cluster_gives_the_same_numbers_as_the_local_pool():
    distributed = pytest.importorskip("distributed", reason="dask.distributed is the optional extra 'cluster'")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            on_dask = sweep(run_case, ["fig2b", "fig6"], executor=client.get_executor())
    with local_pool(2) as pool:
        on_pool = sweep(run_case, ["fig2b", "fig6"], executor=pool)
    for a, b in zip(on_dask, on_pool):
        assert a.flat_metrics() == b.flat_metrics()
        assert a.details == b.details


_INTERRUPTED_SWEEP = textwrap.dedent(
    """
    import sys, time
    import harness.report.validate as validate
    from harness.cli import main
    from harness.studies.sweep import sweep

    def build(context):
        print("sweeping", file=sys.stderr, flush=True)
        sweep(time.sleep, [1.0] * 40, executor=context.executor)
        raise AssertionError("not interrupted")

    validate.section_builders = lambda: [build]
    sys.exit(main(["validate", "--out", sys.argv[1], "--jobs", "2", "--no-snapshots"]))
    """
)


def test_ctrl_c_during_a_sweep_cancels_it_exits_130_and_writes_nothing(tmp_path):
    out = tmp_path / "report"
    process = subprocess.Popen(
        [sys.executable, "-c", _INTERRUPTED_SWEEP, str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
    )
    assert process.stderr.readline().strip() == "sweeping"
    time.sleep(2.0)  # the workers start (forkserver) and take their first points
    process.send_signal(signal.SIGINT)
    started = time.monotonic()
    _, err = process.communicate(timeout=60)
    # Cancelled, not run out: 40 points of 1 s on 2 workers would take 20 s.
    assert time.monotonic() - started < 10.0
    assert process.returncode == 130, err
    # Workers ignore SIGINT: no KeyboardInterrupt traceback from them, one line from the parent.
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "harness: interrupted"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "arguments, field",
    [(["--jobs", "0"], "jobs must be a whole number >= 1"), (["--jobs", "1.5"], "--jobs")],
)
def test_bad_validate_options_are_one_line_and_exit_2(arguments, field, tmp_path, capsys):
    assert main(["validate", "--out", str(tmp_path / "r"), *arguments]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]
    assert not (tmp_path / "r").exists()


def test_out_that_is_a_file_is_refused(tmp_path, capsys):
    file = tmp_path / "taken"
    file.write_text("x")
    assert main(["validate", "--out", str(file)]) == 2
    assert "--out must be a folder" in capsys.readouterr().err
    assert file.read_text() == "x"


def test_context_is_what_sections_are_given(tmp_path):
    # A section builds from its context alone: here the errata, which needs no executor.
    from harness.report.errata import build_errata

    section = build_errata(Context(out=tmp_path, quick=True, executor=None))
    assert section.key == "errata" and section.numbers["counts"]["confirmed"] >= 1
