"""Figs. 7 and 8 of the report (issue 17): each panel plots the period its title names, for both
variants, and no line crosses the band around 2 w = 1 where (41)-(43) are refused."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pytest

from harness.compare.metrics import MeasuredPeriod
from harness.report import pendulum_msm as report
from harness.report.section import Context
from harness.solvers.msm.pendulum import Variant
from harness.studies import pendulum_msm as study

#: Made-up offsets of the reference from the formula, one per (variant, motion), all distinct: a
#: panel that draws another variant's or motion's periods cannot match the one it is checked with.
OFFSETS = {
    (Variant.PRINTED, "z"): 0.01,
    (Variant.PRINTED, "phi"): 0.02,
    (Variant.CORRECTED, "z"): 0.03,
    (Variant.CORRECTED, "phi"): 0.04,
}
LOW, HIGH = study.RESONANCE_BAND
#: Reference points of the made-up curves; along w on both sides of the refused band.
ALONG = {"lam": (0.2, study.FIG8_LAM, 6.0), "w": (0.3, LOW * 0.999, HIGH * 1.001, study.FIG7_W)}


def _made_up_result(point: study.PendulumPoint) -> study.PointResult:
    formula = study.formula_periods(point.params, point.amplitudes)

    def measured(scale: float) -> dict[str, MeasuredPeriod]:
        return {
            m: MeasuredPeriod(formula[m] * (1 + scale * OFFSETS[point.variant, m]), 1e-3, math.nan) for m in formula
        }

    mujoco = measured(2.0) if point.mujoco else None
    return study.PointResult(point, formula, measured(1.0), mujoco, dict.fromkeys(("z1", "z2", "phi"), 0.0))


def _made_up_curve(axis: str) -> study.Curve:
    """A `Curve` with the real formula and made-up reference and MuJoCo periods (`OFFSETS`)."""
    low, high = study.LAM_RANGE if axis == "lam" else study.W_RANGE
    x, formula = study.formula_curve(
        axis, np.concatenate([np.linspace(low, high, 41), ALONG[axis], [study.RESONANCE_W]])
    )
    points = {}
    for variant in Variant:
        points[variant] = tuple(
            _made_up_result(
                study.PendulumPoint(value, study.FIG7_W, study.A10, study.A20, variant, mujoco=i == 1)
                if axis == "lam"
                else study.PendulumPoint(study.FIG8_LAM, value, study.A10, study.A20, variant, mujoco=i == 1)
            )
            for i, value in enumerate(ALONG[axis])
        )
    return study.Curve(axis, x, formula, points)


@pytest.fixture(scope="module")
def curves() -> study.Curves:
    return study.Curves(lam=_made_up_curve("lam"), w=_made_up_curve("w"))


@pytest.fixture(scope="module")
def drawn(curves):
    periods, errors = report._draw_curves(curves)
    yield periods, errors
    plt.close(periods)
    plt.close(errors)


def _data(line) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(line.get_xdata(), dtype=float), np.asarray(line.get_ydata(), dtype=float)


def _labelled(ax, label: str):
    """The data line of the series whose legend entry is ``label`` (an errorbar's or a plot's)."""
    lines = [c.lines[0] for c in ax.containers if c.get_label() == label]
    lines += [line for line in ax.get_lines() if line.get_label() == label]
    assert len(lines) == 1, (ax.get_title(), label)
    return lines[0]


def _at_points(line, x: np.ndarray) -> np.ndarray:
    """The line's y at ``x``; any other vertex must be a NaN gap at 2 w = 1."""
    line_x, line_y = _data(line)
    on = np.isin(line_x, x)
    assert np.array_equal(line_x[on], x)
    assert np.all(line_x[~on] == study.RESONANCE_W) and np.all(np.isnan(line_y[~on]))
    return line_y[on]


def _panels(curves) -> dict[str, tuple[study.Curve, str]]:
    """The four period panels by title: Fig. 7 (along lam) and Fig. 8 (along w), T_z and T_phi."""
    fixed = {"lam": (7, f"w = {study.FIG7_W:g}"), "w": (8, f"lam = {study.FIG8_LAM:g}")}
    names = {"z": "T_z (longitudinal)", "phi": "T_phi (swing)"}
    return {
        f"Fig. {fixed[c.axis][0]} ({fixed[c.axis][1]}): {names[m]}": (c, m)
        for c in (curves.lam, curves.w)
        for m in names
    }


def test_each_period_panel_plots_the_period_its_title_names_for_both_variants(curves, drawn):
    # The reviewer's bug (issue 17): the left panels were titled T_phi and the corrected
    # variant's T_phi was drawn there. Here every series is read back and compared exactly.
    periods, _ = drawn
    panels = _panels(curves)
    assert sorted(ax.get_title() for ax in periods.axes) == sorted(panels)
    assert "w = 0.7" in periods.get_suptitle() and "lam = 2.5" in periods.get_suptitle()
    for ax in periods.axes:
        curve, motion = panels[ax.get_title()]
        formula_x, formula_y = _data(_labelled(ax, "(41)-(43), both variants"))
        np.testing.assert_array_equal(formula_x, curve.formula_x)
        np.testing.assert_array_equal(formula_y, curve.formula[motion])
        for variant in Variant:
            reference = _labelled(ax, f"reference from the {variant.value} start")
            np.testing.assert_array_equal(_at_points(reference, curve.x(variant)), curve.reference(variant, motion))
            mujoco_x, mujoco_y = _data(_labelled(ax, f"MuJoCo ({variant.value} start)"))
            with_mujoco = [r for r in curve.points[variant] if r.mujoco is not None]
            np.testing.assert_array_equal(mujoco_x, [getattr(r.point, curve.axis) for r in with_mujoco])
            np.testing.assert_array_equal(mujoco_y, [r.mujoco[motion].value for r in with_mujoco])


def test_the_error_panels_plot_each_variants_period_errors_of_both_motions(curves, drawn):
    _, errors = drawn
    by_title = {
        f"Fig. 7 (w = {study.FIG7_W:g}): period error": curves.lam,
        f"Fig. 8 (lam = {study.FIG8_LAM:g}): period error": curves.w,
    }
    assert sorted(ax.get_title() for ax in errors.axes) == sorted(by_title)
    for ax in errors.axes:
        curve = by_title[ax.get_title()]
        for variant in Variant:
            for motion in ("z", "phi"):
                line = _labelled(ax, f"T_{motion}, {variant.value}")
                # The made-up reference is formula * (1 + offset): the error is offset / (1 + offset),
                # to the round-off of |T - T (1 + offset)| (a few ulp of T over offset >= 0.01: < 1e-13).
                offset = OFFSETS[variant, motion]
                np.testing.assert_allclose(_at_points(line, curve.x(variant)), offset / (1 + offset), rtol=1e-12)


def test_no_line_crosses_the_band_refused_around_2w_equal_1_which_is_marked(curves, drawn):
    crossing_checked = 0
    for ax in (ax for figure in drawn for ax in figure.axes if ax.get_xlabel() == "w"):
        marks = [line for line in ax.get_lines() if line.get_label() == "4 w^2 = 1"]
        assert len(marks) == 1 and np.all(_data(marks[0])[0] == study.RESONANCE_W)
        # Lines in data coordinates only (axhline's x runs over the axes, 0 to 1).
        for line in (line for line in ax.get_lines() if line.get_transform() is ax.transData):
            x, y = _data(line)
            finite = np.isfinite(y[:-1]) & np.isfinite(y[1:])
            assert not np.any(finite & (x[:-1] < LOW) & (x[1:] > HIGH)), (ax.get_title(), line.get_label())
            crossing_checked += bool(np.any(x < LOW) and np.any(x > HIGH))
    # Every formula and reference line of the 2 + 1 panels along w has points on both sides:
    # (1 formula + 2 references) x 2 panels + 4 error lines.
    assert crossing_checked == 10


def test_the_full_report_runs_16_reference_points_per_axis_and_40_formula_points():
    formula_count, lam_count, w_count, _ = report.FIG7_8_RESOLUTION[False]
    lams, ws = study.fig7_8_axes(lam_count, w_count)
    assert formula_count >= 40 and lams.size >= 16 and ws.size >= 16


@pytest.fixture(scope="module")
def quick_section(tmp_path_factory):
    # The section as `harness validate --quick` builds it, in this process (~17 s of CPU).
    return report.build_fig7_8(Context(out=tmp_path_factory.mktemp("fig7_8"), quick=True, executor=None))


def test_the_quick_section_reports_dense_formula_curves_and_states_its_grid(quick_section):
    numbers, grid = quick_section.numbers, quick_section.numbers["grid"]
    assert grid["formula_lam_points"] >= 40 and grid["formula_w_points"] - grid["formula_w_refused"] >= 40
    assert grid["reference_lam_points"] >= 3 and grid["reference_w_points"] >= 3
    assert (
        f"the formula at {grid['formula_lam_points']} lam and {grid['formula_w_points']} w values "
        f"({grid['formula_w_refused']} of them refused, left blank), the reference (per variant) at "
        f"{grid['reference_lam_points']} lam and {grid['reference_w_points']} w values"
    ) in quick_section.body
    for axis, count in (("lam", grid["formula_lam_points"]), ("w", grid["formula_w_points"])):
        formula = numbers["formula_curve"][axis]
        assert len(formula[axis]) == len(formula["z"]) == len(formula["phi"]) == count
        # NaN (None in the JSON) exactly where (41)-(43) are refused; along w that includes 2 w = 1.
        w = formula[axis] if axis == "w" else [study.FIG7_W] * count
        refused = [study.resonance_excluded(value) for value in w]
        assert [value is None for value in formula["z"]] == refused == [value is None for value in formula["phi"]]
        assert any(refused) == (axis == "w")
        assert sum(refused) == (grid["formula_w_refused"] if axis == "w" else 0)
        for variant in Variant:
            points = numbers[f"{axis}_curve"][variant.value]
            assert len(points) == grid[f"reference_{axis}_points"]
            for point in points:
                # The formula curve holds every reference point's x: the same formula, bit for bit.
                at = formula[axis].index(point[axis])
                assert {m: formula[m][at] for m in ("z", "phi")} == point["formula"]
