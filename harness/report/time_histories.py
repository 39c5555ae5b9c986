"""Section 1: the paper's Figs. 2(a), 2(b) and 6, from their scenario files, all three sources.

Each case is the shipped scenario run exactly as ``harness run fig2a`` runs it (the same
`Scenario.prepare` and `execute`), written as its ``.rrd`` with the run's own summary, and drawn
as a PNG: the compared signals of every source against time, and each source's error
against the reference on a log scale (the largest error in each display bin, so no peak is
lost between plotted points).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from harness.outputs.registry import write_outputs
from harness.outputs.summaries.common import markdown
from harness.report.figures import new_figure, save_figure
from harness.report.section import Context, Figure, Section
from harness.report.systems import REPORTS
from harness.runs.api import case_hash, execute
from harness.runs.base import Run
from harness.runs.scenario import prepare_scenario
from harness.studies.sweep import sweep

#: The paper's time-history figures, by the names of their shipped scenario files.
CASES = ("fig2a", "fig2b", "fig6")
COLOURS = {"reference": "black", "msm": "tab:orange", "derived": "tab:green", "mujoco": "tab:blue"}


def run_case(name: str) -> Run:
    """The scenario ``name`` (a shipped one's name, or a .toml file), run as ``harness run NAME`` runs it."""
    return execute(prepare_scenario(name))


def _draw(run: Run, context: Context, name: str) -> Figure:
    signals = run.signals
    display = run.display(signals)
    plotted = REPORTS[run.system].plotted
    figure, axes = new_figure(2, len(plotted), width=6.0, height=3.0)
    for row, signal in enumerate(plotted):
        values, errors = axes[row]
        for source, trajectory in display.trajectories.items():
            style = "--" if source in ("msm", "derived") else "-"
            values.plot(trajectory.t, trajectory[signal], style, color=COLOURS.get(source), lw=1.0, label=source)
        for source, log_error in display.log_errors.items():
            errors.plot(log_error.t, 10.0 ** log_error[signal], color=COLOURS.get(source), lw=1.0, label=source)
        values.set(xlabel="tau", ylabel=signal, title=f"{name}: {signal}")
        errors.set(xlabel="tau", ylabel=f"|{signal} - reference|", yscale="log", title=f"{name}: error against the reference")
        values.legend(loc="upper right", fontsize="small")
        errors.legend(loc="lower right", fontsize="small")
    return save_figure(figure, context, f"{name}.png", f"{name}: {', '.join(plotted)} of every source, and their errors")


def _demoted(text: str) -> str:
    """A summary's Markdown with its headings two levels down, under the section's."""
    return "\n".join(f"##{line}" if line.startswith("#") else line for line in text.splitlines())


@dataclasses.dataclass(frozen=True)
class Histories:
    """Shipped scenarios run, drawn and recorded: their runs and what a section shows of them."""

    runs: dict[str, Run]
    parts: list[str]
    figures: tuple[Figure, ...]
    recordings: tuple[str, ...]
    numbers: dict


def histories(context: Context, cases: tuple[str, ...], label: str) -> Histories:
    """Run the scenarios ``cases`` (shipped scenarios' names or .toml files, of any system, on the
    executor) and write each one's recording and figure, named after the scenario."""
    runs = sweep(run_case, cases, executor=context.executor, label=label)
    parts, figures, recordings, numbers = [], [], [], {}
    names = tuple(Path(case).stem for case in cases)
    for name, run in zip(names, runs):
        recording = f"{name}.rrd"
        summary = write_outputs(run, context.out / recording, title=name, case_hash=case_hash(run.prepared))
        figures.append(_draw(run, context, name))
        recordings.append(recording)
        numbers[name] = summary.data
        parts.append(_demoted(markdown(summary)).replace(str(context.out / recording), recording))
    return Histories(dict(zip(names, runs)), parts, tuple(figures), tuple(recordings), numbers)


def build_time_histories(context: Context) -> Section:
    """Run Figs. 2(a), 2(b) and 6 and write their recordings, figures and error tables."""
    shown = histories(context, CASES, "time histories")
    body = (
        "Each case is its shipped scenario file run as `harness run NAME` runs it; the tables are the runs' own "
        "summaries (errors are max |source - reference| over the run, with the percentage of the reference's "
        "amplitude).\n\n" + "\n\n".join(shown.parts)
    )
    return Section(
        key="time_histories",
        title="Figs. 2(a), 2(b) and 6: time histories",
        body=body,
        figures=shown.figures,
        numbers=shown.numbers,
        recordings=shown.recordings,
    )
