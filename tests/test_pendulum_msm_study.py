"""The pendulum's MSM study (issue 10, Figs. 7-8 and the validity map): numbers, then the sections."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from matplotlib import image

import harness
from harness.solvers.msm.pendulum import Gammas, Variant
from harness.studies import pendulum_msm as study


@pytest.fixture(scope="module")
def fig6_point():
    return study.solve_point(study.PendulumPoint(2.5, 0.7, 0.07, 0.27, Variant.PRINTED))


def test_a_point_gives_the_formula_periods_of_eqs_41_to_43(fig6_point):
    gammas = Gammas.of(fig6_point.point.params, 0.07, 0.27)
    assert fig6_point.formula == {"z": 2 * math.pi / gammas.longitudinal, "phi": 2 * math.pi / gammas.swing}


def test_a_point_measures_what_harness_run_measures(fig6_point):
    run = harness.run("fig6")
    for motion in ("z", "phi"):
        # The same reference from the same state, the same estimator: equal to round-off of the
        # dense output on the two grids (measured 3e-13 relative).
        assert fig6_point.reference[motion].value == pytest.approx(run.details.periods["reference"][motion], rel=1e-9)
    for signal in ("z1", "z2", "phi"):
        amplitude = float(np.max(np.abs(run.comparison.trajectories["reference"][signal])))
        # Waveform-only errors on two grids (MuJoCo's steps against 20 per unit tau): the sampled
        # maxima agree to ~(pi/20)^2/2 = 1.2 % of themselves (measured 0.2 %).
        assert fig6_point.waveform_errors[signal] == pytest.approx(run.details.waveform_errors[signal] / amplitude, rel=0.02)


def test_the_variants_share_the_formula_but_not_the_reference(fig6_point):
    corrected = study.solve_point(study.PendulumPoint(2.5, 0.7, 0.07, 0.27, Variant.CORRECTED))
    assert corrected.formula == fig6_point.formula
    # Two starts, two motions: T_z 6.1090 and 6.1112, far apart against their uncertainties.
    gap = abs(corrected.reference["z"].value - fig6_point.reference["z"].value)
    assert gap > 10 * (corrected.reference["z"].uncertainty + fig6_point.reference["z"].uncertainty)


def test_the_w_axis_keeps_out_of_the_resonance_guard_and_holds_fig6_and_the_edge():
    ws = study.w_axis(40)
    assert not any(study.resonance_excluded(w) for w in ws)
    assert study.FIG7_W in ws
    assert min(abs(4 * w * w - 1) for w in ws) < 0.06  # the edge of |4 w^2 - 1| < 0.05


def test_the_validity_map_is_indexed_scale_by_w(quick_report):
    # The quick report's map (conftest's session report): validity_study(w_count=2, scale_count=1).
    numbers = quick_report.section("msm_validity_pendulum").numbers
    ws = np.array(numbers["ws"])
    period_z, waveform = np.array(numbers["period_error_z"]), np.array(numbers["waveform_error"])
    resolved = np.array(numbers["resolved"])
    # w: 0.3, the resonance edge, Fig. 6's 0.7, 0.98; scales: 0.125 and 1.
    assert ws.size == 4 and numbers["scales"] == [0.125, 1.0] and numbers["variant"] == Variant.PRINTED.value
    assert period_z.shape == (2, 4) == waveform.shape == resolved.shape
    fig7, resonance = ws.tolist().index(study.FIG7_W), 1
    fig6 = study.solve_point(study.PendulumPoint(2.5, 0.7, 0.07, 0.27, Variant.PRINTED))
    # The map's point ran in a pool worker, this one here: the same code on the same machine,
    # equal to round-off (1e-12 relative; the neighbouring points differ by 5 % and more).
    assert period_z[1, fig7] == pytest.approx(fig6.period_errors["z"], rel=1e-12)
    # The amplitudes shrink by 8: the MSM's errors shrink with them at w = 0.3 (T_z) and 0.7
    # (waveform); measured 4.4e-5 against 3.3e-3 and 1.2e-2 against 7.4e-2.
    assert period_z[0, 0] < period_z[1, 0]
    assert waveform[0, fig7] < waveform[1, fig7]
    # Next to 4 w^2 = 1 the lines are not resolved over 10 swings; at 0.3 and 0.7 they are.
    assert resolved[:, resonance].tolist() == [False, False]
    assert resolved[:, [0, fig7]].all()


def test_largest_valid_scale_reads_each_column_from_the_smallest_scale():
    scales = np.array([0.1, 0.2, 0.4])
    values = np.array([[0.001, 0.5, 0.001], [0.02, 0.5, 0.001], [0.002, 0.5, 0.001]])
    assert study.largest_valid_scale(values, scales, 0.01) == [0.1, None, 0.4]


def _png_is_not_blank(path) -> bool:
    pixels = image.imread(path)
    return pixels.ndim == 3 and float(np.std(pixels[..., :3])) > 0.01


@pytest.mark.parametrize("key", ["fig7_8", "msm_validity_pendulum"])
def test_each_section_in_quick_mode_writes_its_figures_and_serialisable_numbers(key, quick_report):
    # The section as `harness validate --quick` built it (conftest's session report).
    section = quick_report.section(key)
    assert section.key == key
    assert section.figures
    for figure in section.figures:
        assert (quick_report.out / figure.file).exists() and _png_is_not_blank(quick_report.out / figure.file)
    json.loads(json.dumps(section.numbers, allow_nan=True))
    # Fig. 6's period errors are quoted in the body, formatted from the numbers.
    if key == "msm_validity_pendulum":
        assert f"{100 * section.numbers['at_fig6']['period_error_z']:.3g} %" in section.body
    else:
        fig6 = section.numbers["summary"]["printed"]["fig6_period_error"]
        assert f"{100 * fig6['z']:.3g} %" in section.body
        assert section.numbers["mujoco_runs"] >= 2


def test_a_point_whose_amplitudes_map_to_no_state_is_kept_unmeasured():
    # Next to 4 w^2 = 1 at twice Fig. 6's amplitudes the 1 / (4 w^2 - 1) terms of (43) put phi0
    # beyond pi: there is no motion to start, which the map shows as a hole, not an error.
    # (w = 0.4855, the first point of the full map below the guard, had phi0 = 3.44.)
    edge = study.RESONANCE_BAND[0] * 0.999
    result = study.solve_point(study.PendulumPoint(2.5, edge, 0.14, 0.54, Variant.PRINTED))
    assert result.no_state is not None and "phi0 must be in (-pi, pi)" in result.no_state
    assert math.isnan(result.period_errors["z"]) and math.isnan(result.waveform_error)
    assert math.isfinite(result.formula["z"])
