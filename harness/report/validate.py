"""``harness validate``: every section built in turn into one folder, then report.md, report.html
(the same Markdown rendered self-contained: `harness.report.html`) and report.json.

The report is assembled in a hidden staging folder beside ``out`` and its files are moved into
``out`` only once every section, figure and snapshot is written: an error or Ctrl-C leaves
``out`` as it was. Sections run one after another, each timed; inside a section, sweeps use
the executor (a local process pool of ``jobs`` workers, or one given, e.g. a Dask client's).
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import importlib
import json
import math
import shutil
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, TextIO

from harness.core.version import __version__, library_versions
from harness.outputs.files import require_writable_directory, write_atomically
from harness.report.claims import Claim, build_claims, claims_markdown
from harness.report.html import report_html
from harness.report.section import Context, Goal, Section, Table
from harness.core.validation import require_process_count
from harness.studies.sweep import local_pool

#: Every section, in report order: (module of `harness.report`, its build function).
SECTIONS: tuple[tuple[str, str], ...] = (
    ("time_histories", "build_time_histories"),
    ("oscillator_msm", "build_fig3"),
    ("oscillator_msm", "build_fig4"),
    ("pendulum_msm", "build_fig7_8"),
    ("oscillator_msm", "build_msm_validity"),
    ("pendulum_msm", "build_pendulum_validity"),
    ("tiny_mass", "build_tiny_mass"),
    ("tiny_mass_variants", "build_tiny_mass_variants"),
    ("chains", "build_chains"),
    ("errata", "build_errata"),
)


@dataclasses.dataclass(frozen=True)
class Report:
    """A written report: its folder, sections, snapshots and what was skipped."""

    out: Path
    sections: tuple[Section, ...]
    snapshots: tuple[str, ...]
    snapshot_note: str
    wall_seconds: float
    claims: tuple[Claim, ...] = ()

    @property
    def goals(self) -> tuple[Goal, ...]:
        """Every section's goals, checks (`Goal.by_construction`) left out."""
        return _judged([goal for section in self.sections for goal in section.goals], checks=False)

    @property
    def checks(self) -> tuple[Goal, ...]:
        """The numbers made to meet their targets (an advised run): checks of a construction."""
        return _judged([goal for section in self.sections for goal in section.goals], checks=True)


def _judged(goals: Sequence[Goal], *, checks: bool) -> tuple[Goal, ...]:
    """The checks (`Goal.by_construction`) among ``goals``, or the goals proper."""
    return tuple(goal for goal in goals if goal.by_construction == checks)


def section_builders() -> list[Callable[[Context], Section]]:
    """The build functions of `SECTIONS` (imported here: each pulls in its own studies)."""
    return [getattr(importlib.import_module(f"harness.report.{module}"), name) for module, name in SECTIONS]


def _plain(value: Any) -> Any:
    """``value`` with NaN and inf as None (JSON has neither) and tuples as lists."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):
        return _plain(value.tolist())
    return value


def report_json(report: Report, *, quick: bool) -> str:
    sections = {
        section.key: {
            "title": section.title,
            "wall_seconds": section.wall_seconds,
            "figures": [dataclasses.asdict(figure) for figure in section.figures],
            "recordings": list(section.recordings),
            "goals": [_goal_json(goal) for goal in _judged(section.goals, checks=False)],
            "checks": [_goal_json(goal) for goal in _judged(section.goals, checks=True)],
            "numbers": section.numbers,
        }
        for section in report.sections
    }
    document = {
        "harness": __version__,
        "versions": library_versions(),
        "quick": quick,
        "wall_seconds": report.wall_seconds,
        "snapshots": list(report.snapshots),
        "snapshot_note": report.snapshot_note,
        "claims": [claim.as_json() for claim in report.claims],
        "sections": sections,
    }
    return json.dumps(_plain(document), indent=1, allow_nan=False) + "\n"


def _goal_json(goal: Goal) -> dict[str, Any]:
    return {
        "name": goal.name,
        "value": goal.value,
        "target": goal.target,
        "source": goal.source.value,
        "why": goal.why,
        "met": goal.met,
    }


def _format(value: float) -> str:
    return f"{value:.3g}"


def _goals_table(goals: Sequence[Goal]) -> str:
    return Table(
        header=("goal", "value", "target", "target's source", "met"),
        rows=tuple(
            (g.name, _format(g.value), _format(g.target), f"{g.source.value}: {g.why}", "yes" if g.met else "**no**")
            for g in goals
        ),
    ).markdown()


def report_markdown(report: Report, *, quick: bool) -> str:
    lines = [
        "# Validation report",
        "",
        f"harness {__version__}, {'quick (lower resolution)' if quick else 'full'} run, {report.wall_seconds:.1f} s. "
        "Every number below is in `report.json` under its section's key, computed by the code the tests check.",
        "",
    ]
    goals = report.goals
    if goals:
        lines += ["## Goals", "", f"{sum(g.met for g in goals)} of {len(goals)} met.", ""]
        lines += [_goals_table(goals), ""]
    checks = report.checks
    if checks:
        lines += [
            "## Checks",
            "",
            "Numbers built to meet their targets (an advised run aims at the target it was given): "
            f"reaching it checks the construction and cannot measure more. {sum(g.met for g in checks)} of "
            f"{len(checks)} met.",
            "",
            _goals_table(checks),
            "",
        ]
    if report.claims:
        lines += [claims_markdown(report.claims), ""]
    lines += ["## Contents", ""]
    lines += [f"{i}. [{s.title}](#section-{s.key}) ({s.wall_seconds:.1f} s)" for i, s in enumerate(report.sections, 1)]
    lines += ["", f"Snapshots: {report.snapshot_note}", ""]
    for section in report.sections:
        lines += [f'<a id="section-{section.key}"></a>', "", f"## {section.title}", "", section.body.strip(), ""]
        for figure in section.figures:
            lines += [f"![{figure.caption}]({figure.file})", "", f"*{figure.caption}*", ""]
        for recording in section.recordings:
            snapshot = snapshot_name(recording)
            shown = f" ![viewer snapshot of {recording}]({snapshot})" if snapshot in report.snapshots else ""
            lines += [f"Recording: `{recording}` (`harness view {recording}`).{shown}", ""]
    return "\n".join(lines)


def snapshot_name(recording: str) -> str:
    """The file name of a recording's viewer snapshot: ``fig2a.rrd`` -> ``fig2a.snapshot.png``."""
    return Path(recording).name.removesuffix(".rrd") + ".snapshot.png"


def _take_snapshots(staging: Path, recordings: Sequence[str], log: TextIO) -> tuple[tuple[str, ...], str]:
    """A viewer snapshot of each recording, or none and why (no Chromium, no Playwright).

    One browser takes every shot, each in a page of its own (`snapshot_session`). That saves the
    browser's start per shot, and no more: measured on fig2b at a load average of 8 on 2 cores,
    Playwright and Chromium started in 4.3 s, a page loaded the viewer in 8-10 s (no faster in a
    browser that had loaded it before), and drawing until two frames agreed took 52 s.
    """
    from harness.outputs.snapshot import BrowserUnavailable, snapshot, snapshot_session

    taken: list[str] = []
    try:
        with snapshot_session() as session:
            for recording in recordings:
                png = snapshot_name(recording)
                started = time.perf_counter()
                # Corrected and derived sources lie on top of the reference: one visible line per
                # panel shows the recording is drawn.
                snapshot(staging / recording, staging / png, every_source=False, session=session)
                print(f"harness: snapshot {png}: {time.perf_counter() - started:.1f} s", file=log)
                taken.append(png)
    except BrowserUnavailable as error:
        return tuple(taken), f"snapshots skipped: no chromium ({error})"
    return tuple(taken), f"{len(taken)} viewer snapshots (headless Chromium), one per recording"


@contextlib.contextmanager
def _executor(jobs: int, given: concurrent.futures.Executor | None) -> Iterator[concurrent.futures.Executor | None]:
    if given is not None:
        yield given
    elif jobs == 1:
        yield None
    else:
        with local_pool(jobs) as pool:
            yield pool


@contextlib.contextmanager
def _staging(out: Path) -> Iterator[Path]:
    """A hidden folder beside ``out``, removed whatever happens."""
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = out.parent / f".{out.name}.partial-{time.time_ns()}"
    staging.mkdir()
    try:
        yield staging
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def validate(
    out: str | Path,
    *,
    quick: bool = False,
    jobs: int = 2,
    executor: concurrent.futures.Executor | None = None,
    snapshots: bool = True,
    builders: Sequence[Callable[[Context], Section]] | None = None,
    log: TextIO = sys.stderr,
) -> Report:
    """Build every section into ``out`` and write ``report.md``, ``report.html`` and ``report.json`` there.

    Parameters
    ----------
    out : path
        The report's folder; created if missing; files of an earlier report are replaced.
    quick : bool
        Every section at lower resolution (under a minute on 2 cores, snapshots aside).
    jobs : int
        Workers of the local process pool for sweeps, and threads for MuJoCo batches.
    executor : Executor or None
        Run sweeps here instead of a local pool (e.g. ``distributed.Client(...).get_executor()``).
    snapshots : bool
        Take a viewer snapshot of each recording where Chromium is present.
    builders : sequence of callables or None
        The sections to build (default: `section_builders`, every section).
    log : text stream
        Where each section's wall time is printed.
    """
    out, jobs = require_writable_directory(out), require_process_count("jobs", jobs)
    every_section = builders is None
    builders = section_builders() if every_section else list(builders)
    started = time.perf_counter()
    with _staging(out) as staging, _executor(jobs, executor) as pool:
        context = Context(out=staging, quick=quick, executor=pool, threads=jobs)
        sections = []
        for build in builders:
            section_started = time.perf_counter()
            section = build(context)
            section = dataclasses.replace(section, wall_seconds=time.perf_counter() - section_started)
            print(f"harness: {section.key}: {section.wall_seconds:.1f} s", file=log)
            sections.append(section)
        recordings = [recording for section in sections for recording in section.recordings]
        if snapshots:
            taken, note = _take_snapshots(staging, recordings, log)
        else:
            taken, note = (), "snapshots skipped: not asked for (--no-snapshots)"
        # A report of chosen builders (the Python API, tests) has no claims table: most claims
        # would read "not tested" for want of their sections.
        claims = build_claims({section.key: section for section in sections}) if every_section else ()
        report = Report(out, tuple(sections), taken, note, time.perf_counter() - started, claims)
        write_atomically(staging / "report.json", report_json(report, quick=quick).encode())
        markdown = report_markdown(report, quick=quick)
        write_atomically(staging / "report.md", markdown.encode())
        write_atomically(staging / "report.html", report_html(markdown, folder=staging).encode())
        out.mkdir(parents=True, exist_ok=True)
        for file in sorted(staging.iterdir()):
            file.replace(out / file.name)
    print(f"harness: report written to {out / 'report.md'} and report.html in {report.wall_seconds:.1f} s", file=log)
    return report
