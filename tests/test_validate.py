"""`harness validate` (issue 10): the report's assembly, its sweeps' executors and a clean Ctrl-C.

The full `--quick` report is built once per session, through the CLI (the ``quick_report``
fixture of conftest.py), and every test of its contents reads that folder; the section test
files read their sections' numbers and figures from it too.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import queue
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.outputs.snapshot import read_png
from harness.report.errata import errata_items, errata_text
from harness.report.section import Context, Goal, GoalSource, Section
from harness.report.validate import SECTIONS, snapshot_name, validate
from harness.report.time_histories import run_case
from harness.studies.sweep import local_pool, sweep

ROOT = Path(__file__).resolve().parent.parent


#: The report's sections (issue 10, "Sections of the report", 1 to 7).
SECTION_KEYS = {
    "time_histories", "fig3", "fig4", "fig7_8", "msm_validity_oscillator", "msm_validity_pendulum",
    "tiny_mass", "tiny_mass_variants", "chains", "errata",
}


def test_quick_report_has_every_section_figure_and_parsable_json(quick_report):
    report = json.loads((quick_report.out / "report.json").read_text())
    markdown = (quick_report.out / "report.md").read_text()
    sections = report["sections"]
    assert set(sections) == SECTION_KEYS and len(SECTIONS) == len(SECTION_KEYS)
    for key, section in sections.items():
        assert f'<a id="section-{key}"></a>' in markdown and f"## {section['title']}" in markdown
        assert section["wall_seconds"] >= 0.0
        for figure in section["figures"]:
            assert f"]({figure['file']})" in markdown
            image = read_png(quick_report.out / figure["file"])
            # Not blank: a plot has at least a few distinct colours over a sizeable area.
            assert image.shape[0] > 100 and image.shape[1] > 100, figure["file"]
            # Distinct colours counted as packed 24-bit integers: the same count as np.unique over
            # pixel rows (axis=0), measured 40 times faster on a 3840 x 1024 image (13 s -> 0.3 s).
            rgb = image.reshape(-1, 3).astype(np.uint32)
            assert len(np.unique(rgb[:, 0] << 16 | rgb[:, 1] << 8 | rgb[:, 2])) > 20, figure["file"]
            assert image.std() > 5.0, figure["file"]
        for recording in section["recordings"]:
            assert (quick_report.out / recording).stat().st_size > 10_000
    assert report["snapshot_note"] in markdown


def test_quick_report_says_the_snapshots_were_not_asked_for(quick_report):
    report = json.loads((quick_report.out / "report.json").read_text())
    assert report["snapshots"] == [] and report["snapshot_note"].startswith("snapshots skipped: not asked for")


def test_the_command_prints_the_sections_and_goals_it_wrote(quick_report):
    report = quick_report.report
    met = sum(goal.met for goal in report.goals)
    first = quick_report.stdout.splitlines()[0]
    assert first == (
        f"{report.out / 'report.md'}: {len(SECTIONS)} sections, {met} of {len(report.goals)} goals met; "
        f"{report.snapshot_note}"
    )


def _one_recording(context: Context) -> Section:
    from helpers import write_synthetic_recording

    write_synthetic_recording(context.out / "synthetic.rrd")
    return Section(key="one", title="One recording", body="A synthetic recording.", recordings=("synthetic.rrd",))


# 31-44 s in a real browser. The fast twins stay in the default run: the session test below (every
# shot in one browser, with fakes) and the real-browser playback of tests/test_e2e_playback.py.
@pytest.mark.slow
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


def _two_recordings(context: Context) -> Section:
    for name in ("a.rrd", "b.rrd"):
        (context.out / name).write_bytes(b"not read: the snapshots are fakes")
    return Section(key="two", title="Two recordings", body="Two files.", recordings=("a.rrd", "b.rrd"))


def test_the_report_takes_every_snapshot_in_one_browser_session(tmp_path, monkeypatch):
    from harness.outputs import snapshot as snapshots

    sessions, shots = [], []

    @contextlib.contextmanager
    def session():
        sessions.append(object())
        yield sessions[-1]

    def shot(recording, png, *, every_source, session):
        shots.append((Path(recording).name, session, every_source))
        Path(png).write_bytes(b"png")
        return Path(png)

    monkeypatch.setattr(snapshots, "snapshot_session", session)
    monkeypatch.setattr(snapshots, "snapshot", shot)
    report = validate(tmp_path / "r", quick=True, jobs=1, builders=[_two_recordings], log=io.StringIO())
    assert len(sessions) == 1
    assert shots == [("a.rrd", sessions[0], False), ("b.rrd", sessions[0], False)]
    assert report.snapshots == ("a.snapshot.png", "b.snapshot.png")


@pytest.mark.slow
def test_every_recording_of_the_quick_report_gets_a_drawn_snapshot(quick_report, tmp_path, capsys):
    """The slow twin of the one-recording test above: the quick report's own recordings, all
    taken in one browser session as ``harness validate`` takes them, each checked from its pixels."""
    from harness.outputs.snapshot import BrowserUnavailable, check_playback, find_chromium, recording_layout, source_colours

    try:
        find_chromium()
    except BrowserUnavailable as error:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI must have chromium (.ci/run installs it): {error}")
        pytest.skip(str(error))
    recordings = tuple(recording for section in quick_report.report.sections for recording in section.recordings)

    def copied(context: Context) -> Section:
        for recording in recordings:
            shutil.copy(quick_report.out / recording, context.out / recording)
        return Section(key="copied", title="The quick report's recordings", body="Copied.", recordings=recordings)

    log = io.StringIO()
    report = validate(tmp_path / "r", quick=True, jobs=1, builders=[copied], log=log)
    with capsys.disabled():
        print("\n" + log.getvalue())
    assert len(recordings) >= 2 and report.snapshots == tuple(snapshot_name(r) for r in recordings)
    for recording, png in zip(recordings, report.snapshots):
        signals, sources = recording_layout(tmp_path / "r" / recording)
        check = check_playback(tmp_path / "r" / png, colours=source_colours(sources), signals=signals, every_source=False)
        assert check.ok, f"{png}: " + "; ".join(check.problems)


def test_without_chromium_the_report_says_snapshots_skipped(tmp_path, monkeypatch):
    monkeypatch.setenv("HARNESS_CHROMIUM", str(tmp_path / "no-such-chromium"))
    report = validate(tmp_path / "r", quick=True, jobs=1, builders=[_one_recording], log=io.StringIO())
    assert report.snapshots == ()
    assert report.snapshot_note.startswith("snapshots skipped: no chromium")
    assert "snapshots skipped: no chromium" in (tmp_path / "r" / "report.md").read_text()


def test_quick_report_leaves_no_staging_folder(quick_report):
    assert [p.name for p in quick_report.out.parent.iterdir()] == ["quick"]


def test_errata_section_has_one_row_per_item_of_the_shipped_file(quick_report):
    report = json.loads((quick_report.out / "report.json").read_text())
    items = report["sections"]["errata"]["numbers"]["items"]
    assert [item["number"] for item in items] == list(range(1, 12))
    markdown = (quick_report.out / "report.md").read_text()
    for item in errata_items(errata_text()):
        assert f"| {item.number}: " in markdown
        assert all(test in markdown for test in item.tests)


def test_the_goals_table_lists_every_goal(quick_report):
    report = json.loads((quick_report.out / "report.json").read_text())
    goals = [goal for section in report["sections"].values() for goal in section["goals"]]
    markdown = (quick_report.out / "report.md").read_text()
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


# 17-24 s (a local cluster starts 2 worker processes). Its fast twin, the process pool against
# in-process, stays in the default run: both go through the same `sweep(executor=)` seam.
@pytest.mark.slow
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

    def take(seconds):
        # stdout, which the command leaves empty until it succeeds: the test waits for this line.
        # One write of the whole line: two workers print at once, and print() writes the text
        # and its newline separately, so their lines could interleave ("took a pointtook a point").
        sys.stdout.write("took a point\\n")
        sys.stdout.flush()
        time.sleep(seconds)

    def build(context):
        sweep(take, [1.0] * 120, executor=context.executor)
        raise AssertionError("not interrupted")

    if __name__ == "__main__":  # workers import this file as __mp_main__ to unpickle take
        validate.section_builders = lambda: [build]
        sys.exit(main(["validate", "--out", sys.argv[1], "--jobs", "2", "--no-snapshots"]))
    """
)
#: Seconds to wait for a worker's first point, from the start of the command (its imports, the
#: pool's forkserver): measured 30 and 44 s at a load average of 16 on 2 cores. Only a pool
#: that never starts waits this long.
FIRST_POINT_TIMEOUT = 180.0
#: Seconds from Ctrl-C to the exit: measured 3.9 and 9.2 s at that load (the running points end,
#: the pool shuts down). The 120 points of 1 s would take 60 s on 2 workers: half of that is
#: the bound between cancelled and run out.
CANCEL_BOUND = 30.0


def _lines(stream) -> queue.Queue:
    """The lines of ``stream`` as they come, read by a daemon thread (None at its end)."""
    lines: queue.Queue = queue.Queue()

    def read() -> None:
        for line in stream:
            lines.put(line.strip())
        lines.put(None)

    threading.Thread(target=read, daemon=True).start()
    return lines


def test_ctrl_c_during_a_sweep_cancels_it_exits_130_and_writes_nothing(tmp_path):
    out, script = tmp_path / "report", tmp_path / "interrupted_sweep.py"
    script.write_text(_INTERRUPTED_SWEEP)
    process = subprocess.Popen(
        [sys.executable, str(script), str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
    )
    try:
        # The event, not a guess at the pool's start-up time: a worker has taken a point.
        assert _lines(process.stdout).get(timeout=FIRST_POINT_TIMEOUT) == "took a point"
    except BaseException:
        process.kill()
        raise
    process.send_signal(signal.SIGINT)
    started = time.monotonic()
    err = process.communicate(timeout=120)[1]
    # Cancelled, not run out.
    assert time.monotonic() - started < CANCEL_BOUND
    assert process.returncode == 130, err
    # Workers ignore SIGINT: no KeyboardInterrupt traceback from them, one line from the parent.
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "harness: interrupted"
    assert [p.name for p in tmp_path.iterdir()] == [script.name]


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


def _goal_and_check(context: Context) -> Section:
    goal = Goal("an error", 2e-6, 1e-5, source=GoalSource.PHYSICS, why="ten times the reference's error")
    check = Goal("an advised run", 0.99e-3, 1e-3, source=GoalSource.USER, why="the target advised for", by_construction=True)
    return Section(key="judged", title="Judged", body="Numbers.", goals=(goal, check))


def test_a_goal_names_its_targets_source_and_a_number_built_to_meet_its_target_is_a_check(tmp_path):
    report = validate(tmp_path / "r", quick=True, jobs=1, snapshots=False, builders=[_goal_and_check], log=io.StringIO())
    assert [g.name for g in report.goals] == ["an error"] and [g.name for g in report.checks] == ["an advised run"]
    markdown = (tmp_path / "r" / "report.md").read_text()
    goals_part = markdown[markdown.index("## Goals") : markdown.index("## Checks")]
    assert "1 of 1 met." in goals_part and "the physics: ten times the reference's error" in goals_part
    assert "an advised run" not in goals_part and "an advised run" in markdown[markdown.index("## Checks") :]
    (section,) = json.loads((tmp_path / "r" / "report.json").read_text())["sections"].values()
    assert [g["name"] for g in section["goals"]] == ["an error"] and [c["name"] for c in section["checks"]] == ["an advised run"]
    assert section["goals"][0]["source"] == "the physics" and section["checks"][0]["why"] == "the target advised for"


def test_every_goal_of_the_quick_report_states_its_source_and_the_advised_runs_are_checks(quick_report):
    report = json.loads((quick_report.out / "report.json").read_text())
    goals = [goal for section in report["sections"].values() for goal in section["goals"]]
    checks = [check for section in report["sections"].values() for check in section["checks"]]
    assert goals and all(goal["source"] in {s.value for s in GoalSource} and len(goal["why"]) > 10 for goal in goals)
    assert {check["name"].split(",")[0] for check in checks} == {"advised MuJoCo run's error / amplitude"}
    assert not any(goal["name"].startswith("advised") for goal in goals)


def test_the_mu_law_goal_allows_twice_the_laws_next_order_term_measured_at_twice_mu(quick_report):
    # chains: each preset run again at 2 mu; (error / law)(2 mu) - (error / law)(mu) is the law's
    # next-order term c mu, and the goal's target is twice it (harness/report/chains.py).
    section = quick_report.section("chains")
    for name, case in section.numbers["cases"].items():
        (goal,) = [g for g in section.goals if g.name.endswith(f", {name}")]
        next_order = case["law_next_order_term"]
        assert case["mujoco_over_law_at_double_mu"] - case["mujoco_over_law"] == pytest.approx(next_order, rel=1e-9)
        assert goal.target == 2.0 * abs(next_order) > 0.0 and goal.source is GoalSource.PHYSICS
        assert goal.value == abs(case["mujoco_over_law"] - 1.0)


def test_every_section_that_draws_from_a_grid_states_it_in_its_body_and_its_numbers(quick_report):
    # issue 17, part 4: "each section states its grid", in the Markdown and in report.json.
    report = json.loads((quick_report.out / "report.json").read_text())
    for key, section in report["sections"].items():
        if key in ("errata", "time_histories"):  # no grid: a table of items; runs with their own counts
            continue
        assert "grid" in section["numbers"], key
        assert "Grid: " in quick_report.section(key).body, key
    assert report["sections"]["time_histories"]["numbers"]["drawn"]
