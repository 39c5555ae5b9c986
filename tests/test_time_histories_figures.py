"""The time-history figures (harness issue 17): Fig. 2's z1, z2 and x, Fig. 6's z1, z2 and phi in
both MSM variants, the reference visible over MuJoCo, each figure naming what it holds fixed.

The figures are read back from the matplotlib objects `history_figure` builds (before
`save_figure` closes them): each panel's title names a signal, and its lines must be that
signal of the run's display trajectories (or its binned error), bit for bit, since both come
from the same `Run.display` in one process.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pytest

from harness.report.section import Context
from harness.report.systems import REPORTS
from harness.report.time_histories import history_figure, histories, run_case
from harness.runs.base import display_grid
from harness.solvers.msm.pendulum import Variant, initial_state


@pytest.fixture(scope="module")
def fig6(tmp_path_factory):
    """fig6 through the section's own path: its printed run and the corrected one."""
    out = tmp_path_factory.mktemp("histories")
    return out, histories(Context(out=out, quick=True, executor=None), ("fig6",), "fig6")


@pytest.fixture(scope="module")
def fig2a():
    return run_case("fig2a")


def _panels(run, name):
    """(values panels, error panels) of the run's figure, by the signal each title names."""
    figure = history_figure(run, name)
    try:
        axes = figure.get_axes()
        values = {ax.get_title().split(" of every source")[0]: ax for ax in axes if " of every source" in ax.get_title()}
        errors = {ax.get_title().split("|")[1].split(" - reference")[0]: ax for ax in axes if ax.get_title().startswith("|")}
        return figure.get_suptitle(), [ax.get_title() for ax in axes], values, errors
    finally:
        plt.close(figure)


def _runs(fig6, fig2a):
    _, shown = fig6
    return {**shown.runs, "fig2a": fig2a}


@pytest.mark.parametrize("name", ["fig2a", "fig6", "fig6_corrected"])
def test_each_panel_draws_the_signal_its_title_names(fig6, fig2a, name):
    run = _runs(fig6, fig2a)[name]
    plotted = REPORTS[run.system].plotted
    _, titles, values, errors = _panels(run, name)
    # Fig. 2 draws z1, z2 and their sum x; Fig. 6 z1, z2 and phi: one row each, values and error.
    assert plotted == (("z1", "z2", "x") if run.system == "oscillator" else ("z1", "z2", "phi"))
    assert list(values) == list(plotted) and list(errors) == list(plotted) and len(titles) == 2 * len(plotted)
    display = run.display(run.signals)
    for signal in plotted:
        lines = {line.get_label(): line for line in values[signal].get_lines()}
        assert set(lines) == set(run.sources)
        for source, line in lines.items():
            assert np.array_equal(line.get_xdata(), display.trajectories[source].t)
            assert np.array_equal(line.get_ydata(), display.trajectories[source][signal], equal_nan=True), (signal, source)
        error_lines = {line.get_label(): line for line in errors[signal].get_lines()}
        assert set(error_lines) == set(run.sources) - {"reference"}
        for source, line in error_lines.items():
            assert np.array_equal(line.get_ydata(), 10.0 ** display.log_errors[source][signal], equal_nan=True)


@pytest.mark.parametrize("name", ["fig2a", "fig6", "fig6_corrected"])
def test_the_reference_is_dashed_on_top_of_a_wider_mujoco_line(fig6, fig2a, name):
    run = _runs(fig6, fig2a)[name]
    _, _, values, _ = _panels(run, name)
    for signal, panel in values.items():
        lines = {line.get_label(): line for line in panel.get_lines()}
        reference, mujoco = lines["reference"], lines["mujoco"]
        # MuJoCo's error is 0.1-0.3 % of the amplitude here (the runs' summaries), under a pixel:
        # only dashes drawn above it, over a wider line, leave the reference visible.
        assert reference.get_zorder() > max(line.get_zorder() for label, line in lines.items() if label != "reference")
        assert reference.get_linestyle() == "--", signal
        assert mujoco.get_linestyle() == "-" and mujoco.get_linewidth() > reference.get_linewidth()


@pytest.mark.parametrize("name", ["fig2a", "fig6", "fig6_corrected"])
def test_each_figure_names_its_fixed_parameters_from_the_run(fig6, fig2a, name):
    run = _runs(fig6, fig2a)[name]
    suptitle, titles, _, _ = _panels(run, name)
    params, options = run.prepared.scaled.case.params, run.prepared.options
    names = ("lam", "alpha1", "alpha2") + (("w",) if run.system == "pendulum" else ())
    for parameter in names:
        assert f"{parameter} = {getattr(params, parameter):g}" in suptitle
    assert f"MuJoCo mu = {options.mujoco.mu:g}" in suptitle and f"{options.periods:g} periods" in suptitle
    if run.system == "pendulum":
        # Every panel says which reading of (41)-(43) it draws.
        variant = f"variant {options.variant.value}"
        assert variant in suptitle and all(variant in title for title in titles)


def test_fig6_is_drawn_in_both_variants_each_from_its_own_start(fig6):
    out, shown = fig6
    printed, corrected = shown.runs["fig6"], shown.runs["fig6_corrected"]
    assert list(shown.runs) == ["fig6", "fig6_corrected"]
    assert (printed.prepared.options.variant, corrected.prepared.options.variant) == (Variant.PRINTED, Variant.CORRECTED)
    params, amplitudes = printed.prepared.params, printed.prepared.inversion.amplitudes
    for run, variant in ((printed, Variant.PRINTED), (corrected, Variant.CORRECTED)):
        start = initial_state(params, amplitudes, variant)
        assert run.prepared.state == start
        # The reference starts there: z = z1 + z2 (37) at tau = 0, within the junction solve's
        # rounding (1e-12 of an O(0.3) stretch).
        at_start = run.solutions["reference"].evaluate(np.array([0.0]))
        assert at_start["z1"][0] + at_start["z2"][0] == pytest.approx(start.z0, abs=1e-12)
        assert at_start["phi"][0] == pytest.approx(start.phi0, abs=1e-12)
    # The two readings map the same amplitudes to different starts (ERRATA items 8-9): two runs.
    assert printed.prepared.state != corrected.prepared.state
    # One recording, the scenario's own; a figure and the summary's numbers for each run.
    assert shown.recordings == ("fig6.rrd",) and not (out / "fig6_corrected.rrd").exists()
    assert [figure.file for figure in shown.figures] == ["fig6.png", "fig6_corrected.png"]
    assert all((out / figure.file).stat().st_size > 0 for figure in shown.figures)
    assert shown.numbers["fig6"]["variant"] == "printed" and shown.numbers["fig6_corrected"]["variant"] == "corrected"
    assert shown.numbers["fig6_corrected"]["recording"] is None
    # Each figure's caption says how every source is drawn and what is fixed.
    for figure in shown.figures:
        assert "reference: black dashes, on top" in figure.caption and "mujoco: a wide blue line" in figure.caption
    assert "variant corrected" in shown.figures[1].caption and "variant printed" in shown.figures[0].caption


def test_the_parts_state_the_display_grid_and_the_runs_sample_count(fig6):
    _, shown = fig6
    for (name, run), part in zip(shown.runs.items(), shown.parts):
        drawn = shown.drawn[name]
        points = display_grid(run.prepared.t_end, run.prepared.shortest_period).size
        assert drawn == {"signals": ["z1", "z2", "phi"], "display_points": points, "samples": run.comparison.grid.size}
        assert part.startswith(f"### {name}\n")
        assert f"on {points} display points" in part and f"the run's {run.comparison.grid.size} samples" in part


def test_a_scenario_already_in_the_corrected_variant_is_run_once(tmp_path):
    scenario = tmp_path / "corrected.toml"
    scenario.write_text('format_version = 1\nsystem = "pendulum"\n[run]\nvariant = "corrected"\nperiods = 1\n')
    shown = histories(Context(out=tmp_path, quick=True, executor=None), (str(scenario),), "corrected")
    assert list(shown.runs) == ["corrected"] and shown.runs["corrected"].prepared.options.variant is Variant.CORRECTED
