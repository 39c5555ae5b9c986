"""Section 1: the paper's Figs. 2(a), 2(b) and 6, from their scenario files, all three sources.

Each case is the shipped scenario run exactly as ``harness run fig2a`` runs it (the same
`Scenario.prepare` and `execute`), written as its ``.rrd`` with the run's own summary, and drawn
as a PNG: the signals its system's report plots (`harness.report.systems`: the oscillator's z1,
z2 and x, the pendulum's z1, z2 and phi) of every source against time, and each source's error
against the reference on a log scale (the largest error in each display bin, so no peak is
lost between plotted points). A system may draw other readings of each scenario too
(`SystemReport.also_drawn`: the pendulum's corrected MSM variant): each is one more run and
figure, with its summary but no recording.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path

from matplotlib.figure import Figure as MplFigure

from harness.core.case import Parameters
from harness.core.chain_spec import Spring
from harness.outputs.registry import summarize, write_outputs
from harness.outputs.summaries.common import markdown
from harness.report.figures import new_figure, save_figure
from harness.report.section import Context, Figure, Section
from harness.report.systems import REPORTS
from harness.runs.api import case_hash, execute
from harness.runs.base import Run, display_grid
from harness.runs.registry import RUNNERS
from harness.runs.scenario import prepare_scenario, resolve_scenarios
from harness.studies.sweep import sweep

#: The paper's time-history figures, by the names of their shipped scenario files.
CASES = ("fig2a", "fig2b", "fig6")


@dataclasses.dataclass(frozen=True)
class Style:
    """How one source's lines are drawn, and how a caption says so."""

    colour: str | None
    linestyle: str
    width: float
    zorder: float
    words: str


#: MuJoCo's error is 0.1-0.3 % of the amplitude in these runs (their summaries: fig2a 0.22 %,
#: fig6 about 0.1 %), under a pixel, so it lies on the reference: the reference is drawn last,
#: in dashes, over a wide MuJoCo line, and both stay visible.
STYLES = {
    "reference": Style("black", "--", 1.3, 3.0, "black dashes, on top"),
    "mujoco": Style("tab:blue", "-", 3.0, 1.0, "a wide blue line, under the reference"),
    "msm": Style("tab:orange", "-", 1.0, 2.0, "a thin orange line"),
    "derived": Style("tab:green", "-", 1.0, 2.0, "a thin green line"),
}
#: Any other source (a data file).
OTHER_STYLE = Style(None, "-", 1.0, 2.0, "a thin line")


def _style(source: str) -> Style:
    return STYLES.get(source, OTHER_STYLE)


def run_case(name: str, **choices: str) -> Run:
    """The scenario ``name`` (a shipped one's name, or a .toml file), run as ``harness run NAME``
    runs it, with its system's run choices (``variant="corrected"``) replaced by ``choices``."""
    return execute(prepare_scenario(name, **choices))


def run_point(point: tuple[str, Mapping[str, str]]) -> Run:
    """`run_case` of one (scenario, choices) point of a sweep."""
    case, choices = point
    return run_case(case, **choices)


def _parameter_text(params: Parameters) -> str:
    """The run's fixed dimensionless parameters, "lam = 8, alpha1 = 0.8, ...": every number of
    the parameters dataclass, and a chain's springs in their dimensionless form."""
    parts = []
    for field in dataclasses.fields(params):
        value = getattr(params, field.name)
        if isinstance(value, (int, float)):
            parts.append(f"{field.name} = {value:g}")
        elif isinstance(value, tuple) and value and all(isinstance(spring, Spring) for spring in value):
            parts.append(" + ".join(spring.describe(dimensionless=True) for spring in value))
    return ", ".join(parts)


def _choices(run: Run) -> list[str]:
    """The run's system's run choices (`harness.runs.registry.Runner.choices`) as the run read
    them: ["variant corrected"] for the pendulum, ["msm_order second"] for the oscillator."""
    options = run.prepared.options
    return [f"{name} {getattr(options, name).value}" for name in RUNNERS[run.system].choices]


def run_label(run: Run, name: str) -> str:
    """``name`` and the run's choices, "fig6, variant printed": what tells a figure's panels apart."""
    return ", ".join([name, *_choices(run)])


def fixed_text(run: Run) -> str:
    """What a figure of ``run`` holds fixed: its parameters, its system's run choices (the
    pendulum's MSM variant), MuJoCo's junction mass and the run's length, all read from the run."""
    options = run.prepared.options
    return "; ".join(
        [
            _parameter_text(run.prepared.scaled.case.params),
            *_choices(run),
            f"MuJoCo mu = {options.mujoco.mu:g}",
            f"{options.periods:g} periods (tau to {run.prepared.t_end:.4g})",
        ]
    )


def history_figure(run: Run, name: str) -> MplFigure:
    """The time-history figure of ``run``: one row per signal of its system's
    `SystemReport.plotted`, the signal of every source against tau on the left (titled
    "SIGNAL of every source, `run_label`"), each source's error against the reference on the right
    (titled "|SIGNAL - reference|, `run_label`": the largest in each display bin, log scale)."""
    display = run.display(run.signals)
    plotted = REPORTS[run.system].plotted
    shown = run_label(run, name)
    figure, axes = new_figure(2, len(plotted), width=6.0, height=3.0)
    figure.suptitle(f"{name}: {fixed_text(run)}", fontsize="medium")
    for row, signal in enumerate(plotted):
        values, errors = axes[row]
        for source, trajectory in display.trajectories.items():
            style = _style(source)
            values.plot(
                trajectory.t, trajectory[signal], style.linestyle, color=style.colour, lw=style.width,
                zorder=style.zorder, label=source,
            )
        for source, log_error in display.log_errors.items():
            style = _style(source)
            errors.plot(
                log_error.t, 10.0 ** log_error[signal], color=style.colour, lw=1.0, zorder=style.zorder, label=source
            )
        values.set(xlabel="tau", ylabel=signal, title=f"{signal} of every source, {shown}")
        errors.set(xlabel="tau", ylabel=f"|{signal} - reference|", yscale="log", title=f"|{signal} - reference|, {shown}")
        values.legend(loc="upper right", fontsize="small")
        errors.legend(loc="lower right", fontsize="small")
    return figure


def caption(run: Run, name: str) -> str:
    """The caption of `history_figure`: what is drawn, how each source is drawn, what is fixed."""
    plotted = REPORTS[run.system].plotted
    drawn = "; ".join(f"{source}: {_style(source).words}" for source in run.sources)
    return (
        f"{name}: {', '.join(plotted)} of every source against tau (left) and each source's largest error "
        f"against the reference in each display bin (right, log scale); {drawn}. Fixed: {fixed_text(run)}"
    )


def _draw(run: Run, context: Context, name: str) -> Figure:
    return save_figure(history_figure(run, name), context, f"{name}.png", caption(run, name))


def _demoted(text: str) -> str:
    """A summary's Markdown with its headings two levels down, under the section's."""
    return "\n".join(f"##{line}" if line.startswith("#") else line for line in text.splitlines())


@dataclasses.dataclass(frozen=True)
class Histories:
    """Shipped scenarios run, drawn and recorded: their runs and what a section shows of them.

    Attributes
    ----------
    runs : dict of str to Run
        By output name: each scenario's own run under its name, then the other readings its
        system draws (`SystemReport.also_drawn`) under the name and the readings' values.
    parts : list of str
        Each run's summary as Markdown, headed by what its figure draws.
    figures : tuple of Figure
        One per run, ``NAME.png``.
    recordings : tuple of str
        One per scenario, its own run's (the other readings are drawn, not recorded).
    numbers : dict
        Each run's summary data, by output name.
    drawn : dict
        By output name: the signals drawn, the display grid's point count and the run's sample
        count (its comparison grid, over which each display bin's largest error is taken).
    """

    runs: dict[str, Run]
    parts: list[str]
    figures: tuple[Figure, ...]
    recordings: tuple[str, ...]
    numbers: dict
    drawn: dict


def _readings(case: str) -> list[tuple[str, Mapping[str, str]]]:
    """(output name, run choices) of each run drawn of the scenario ``case``: its own, then each
    of its system's `SystemReport.also_drawn` it does not already read so."""
    scenario = resolve_scenarios([case])[0]
    defaults = RUNNERS[scenario.system].choices
    # A scenario file's choices are as written (their enum values); a choice left out is the default.
    own = {key: scenario.options.get(key, default.value) for key, default in defaults.items()}
    name = Path(case).stem
    readings: list[tuple[str, Mapping[str, str]]] = [(name, {})]
    for choices in REPORTS[scenario.system].also_drawn:
        if any(own[key] != value for key, value in choices.items()):
            readings.append(("_".join([name, *choices.values()]), dict(choices)))
    return readings


def histories(context: Context, cases: tuple[str, ...], label: str) -> Histories:
    """Run the scenarios ``cases`` (shipped scenarios' names or .toml files, of any system, on the
    executor), each in its own reading and in its system's other drawn ones; write each
    scenario's recording (its own run's) and each run's figure, named after the run."""
    readings = [(case, name, choices) for case in cases for name, choices in _readings(case)]
    runs = sweep(run_point, [(case, choices) for case, _, choices in readings], executor=context.executor, label=label)
    parts, figures, recordings, numbers, drawn = [], [], [], {}, {}
    for (_, name, choices), run in zip(readings, runs):
        recording = None if choices else f"{name}.rrd"
        if recording is None:
            summary = summarize(run)
        else:
            summary = write_outputs(run, context.out / recording, title=name, case_hash=case_hash(run.prepared))
            recordings.append(recording)
        figures.append(_draw(run, context, name))
        numbers[name] = summary.data
        drawn[name] = {
            "signals": list(REPORTS[run.system].plotted),
            "display_points": int(display_grid(run.prepared.t_end, run.prepared.shortest_period).size),
            "samples": int(run.comparison.grid.size),
        }
        drawn_text = (
            f"`{name}.png` ({run_label(run, name)}) draws {', '.join(drawn[name]['signals'])} on "
            f"{drawn[name]['display_points']} display points; each error point is the largest over its display bin "
            f"of the run's {drawn[name]['samples']} samples."
        )
        # The summary's own heading is its case's name, the same for every reading: head the part
        # with the run's output name instead.
        _, text = _demoted(markdown(summary)).split("\n", 1)
        if recording is not None:
            text = text.replace(str(context.out / recording), recording)
        parts.append(f"### {name}\n\n{drawn_text}\n{text}")
    return Histories(
        {name: run for (_, name, _), run in zip(readings, runs)}, parts, tuple(figures), tuple(recordings), numbers, drawn
    )


def build_time_histories(context: Context) -> Section:
    """Run Figs. 2(a), 2(b) and 6 (the pendulum in both MSM variants) and write their recordings,
    figures and error tables."""
    shown = histories(context, CASES, "time histories")
    body = (
        "Each case is its shipped scenario file run as `harness run NAME` runs it; Fig. 6 is run twice, in the "
        "printed and the corrected reading of (41)-(43) (ERRATA items 8-9), each MSM against the reference and "
        "MuJoCo started from that variant's own state (`fig6_corrected` is drawn, not recorded). Each figure "
        "has one row per signal: the oscillator's z1, z2 and their sum x (Fig. 2), the pendulum's z1, z2 and "
        "phi (Fig. 6); the signal of every source on the left, each source's error against the reference on "
        "the right. The tables are the runs' own summaries (errors are max |source - reference| over the run, "
        "with the percentage of the reference's amplitude). A `negative_spring_length` flag in them assumes "
        "the natural lengths the scenario gives, L10 = L20 = L/2 by default (`l1_fraction` = 0.5, for the "
        "pendulum too): the paper gives neither length, so the flag says where the motion would be unphysical "
        "under that assumption, not that the paper's case is.\n\n" + "\n\n".join(shown.parts)
    )
    return Section(
        key="time_histories",
        title="Figs. 2(a), 2(b) and 6: time histories",
        body=body,
        figures=shown.figures,
        numbers={**shown.numbers, "drawn": shown.drawn},
        recordings=shown.recordings,
    )
