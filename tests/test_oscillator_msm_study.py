"""The oscillator's MSM study (`harness.studies.oscillator_msm`) and its report sections.

The leading b0^4 coefficient C of the period error of (33) against measured errors at small b0
is tested in ``tests/test_period_coefficient.py``; here: the corrected period T33 / (1 + C b0^4)
(`asymptotics.improved_period`) is O(b0^6), the waveform of (29)-(30) is O(b0^4), the fold mask
is `fold_amplitude`'s, and each section of the session's quick report has its figures.
"""

import json
import math

import matplotlib.image
import numpy as np
import pytest

from harness.core.errors import ParameterError, ScenarioError
from harness.runs.api import prepare
from harness.runs.scenario import resolve_scenarios
from harness.solvers.msm import oscillator as msm
from harness.studies import oscillator_msm as study
from harness.systems.oscillator import asymptotics, exact
from harness.systems.oscillator.params import PRESETS, AmplitudePhase, OscillatorParams

#: (params, amplitudes, D / C): D / C of the b0^6 term of e = C b0^4 + D b0^6 + ..., from the
#: b0^6 expansion quoted (and matched by measurement) in tests/test_period_coefficient.py.
SMALL_AMPLITUDE_CASES = {
    "fig2b": (PRESETS["fig2b"].params, (0.01, 0.02, 0.04), -1.1583),
    "fig2a": (PRESETS["fig2a"].params, (0.002, 0.004, 0.008), -72.557),
    "lam1": (OscillatorParams(lam=1.0, alpha1=0.8, alpha2=1.4), (0.01, 0.02, 0.04), 8.1144),
}


def _points(params, amplitudes, periods=0.0):
    return [study.solve_point(study.PointSpec(params, b, periods)) for b in amplitudes]


@pytest.mark.parametrize("name", SMALL_AMPLITUDE_CASES)
def test_corrected_period_error_is_of_order_b0_to_the_sixth(name):
    # Measured: slopes 5.9987 (fig2b), 5.9970 (fig2a), 5.9954 (lam1); e_improved / (D b0^6) - 1
    # at the smallest b0 is -2.7e-4, -2.6e-4, -1.5e-4 (the b0^8 term); |e_improved / e_33| is
    # 1.2e-4..1.9e-3, 2.9e-4..4.6e-3, 8.1e-4..1.3e-2 (= (D / C) b0^2).
    params, amplitudes, d_over_c = SMALL_AMPLITUDE_CASES[name]
    points = _points(params, amplitudes)
    b = np.array(amplitudes)
    improved = np.array([p.improved_error for p in points])
    eq33 = np.array([p.period_error for p in points])
    slope = np.polyfit(np.log(b), np.log(np.abs(improved)), 1)[0]
    assert slope == pytest.approx(6.0, abs=0.02)  # 4x the largest measured bend
    sixth_order = d_over_c * asymptotics.period_error_coefficient(params)
    assert improved[0] / (sixth_order * b[0] ** 6) == pytest.approx(1.0, abs=1e-3)
    assert np.all(np.abs(improved) < 0.02 * np.abs(eq33))


def test_corrected_period_is_eq33_over_one_plus_c_b0_to_the_fourth_and_refuses_a_negative_factor():
    params = PRESETS["fig2b"].params
    b0 = 0.5
    eq33 = msm.msm_period(params, b0)
    coefficient = asymptotics.period_error_coefficient(params)
    assert asymptotics.improved_period(params, b0, eq33_period=eq33) == pytest.approx(eq33 / (1.0 + coefficient * b0**4), rel=1e-15)
    # fig2a's C = -1489: 1 + C b0^4 = 0 at b0 = 0.161.
    with pytest.raises(ValueError, match="1 \\+ C b0\\^4 must be > 0"):
        asymptotics.improved_period(PRESETS["fig2a"].params, 0.2, eq33_period=1.0)


def test_waveform_only_error_of_eq29_30_is_of_order_b0_to_the_fourth():
    # (29)-(30) drop O(b0^5) terms of x, whose amplitude is O(b0): the relative waveform error is
    # O(b0^4). Measured on 3 periods: slope 3.9987, error / b0^4 = 0.0621 (fig2b springs).
    params, amplitudes, _ = SMALL_AMPLITUDE_CASES["fig2b"]
    errors = np.array([p.waveform_error for p in _points(params, amplitudes, periods=3.0)])
    slope = np.polyfit(np.log(amplitudes), np.log(errors), 1)[0]
    assert slope == pytest.approx(4.0, abs=0.01)  # 2x the largest measured bend


def test_a_point_is_the_period_of_eq33_against_the_quadrature_from_eq31_32():
    params, b0 = PRESETS["fig2a"].params, 0.05
    (point,) = _points(params, [b0])
    state = msm.initial_state(params, AmplitudePhase(b0))
    turning = exact.turning_point(params.chain, x0=state.z0, v0=state.v0)
    assert point.exact_period == exact.period(params.chain, turning)
    assert point.period_error == msm.msm_period(params, b0) / point.exact_period - 1.0
    assert point.amplitude == turning.x == pytest.approx(state.z0, rel=1e-14)  # v0 = 0 at psi0 = 0
    assert math.isnan(point.waveform_error)  # not asked for


def test_the_fold_mask_is_exactly_where_fold_amplitude_says():
    # Fig. 4's b0 = 0.1 crosses the fold near lam = 8.1; a (b0, lam) map across it.
    curve = study.fig4_curve(points=7)
    period_map = study.validity_map(study.Slice.LAMBDA, b0_points=4, other_points=3, periods=1.0)
    points = [*curve, *(p for row in period_map.points for p in row)]
    expected = [msm.fold_amplitude(p.spec.params, AmplitudePhase(p.spec.b0, 0.0)) for p in points]
    assert [p.fold for p in points] == expected
    assert {p.folded for p in curve} == {True, False}
    for point in points:
        assert point.folded == (not math.isfinite(point.exact_period))
        assert point.folded == (not math.isfinite(point.waveform_error)) or point in curve
        if point.folded:
            assert point.fold <= point.spec.b0
    assert period_map.folded.tolist() == [[p.folded for p in row] for row in period_map.points]


def test_a_tiny_validity_map_and_its_summaries():
    period_map = study.validity_map(study.Slice.ALPHA, b0_points=3, other_points=2, periods=2.0)
    assert period_map.field("period_error").shape == (2, 3)
    assert period_map.x == pytest.approx([0.01, 0.1, 1.0]) and period_map.y == pytest.approx([0.1, 10.0])
    assert not period_map.folded.any()  # alpha1 = alpha2 at lam = 1: (31) does not fold
    columns = study.column_summaries(period_map)
    # Over both full maps |e / (C b0^4) - 1| at b0 = 0.01 is at most 1.1e-2 (lam = 10); here
    # alpha <= 10 at lam = 1: measured 8.8e-4.
    assert all(abs(c.ratio_at_smallest_b0 - 1.0) < 2e-3 for c in columns)
    # alpha = 10: (33) errs by 22.9 % at b0 = 1, so it crosses 1 % and 10 % inside the grid.
    assert 0.1 < columns[1].eq33_crossings[0] < columns[1].eq33_crossings[1] < 1.0
    summary = study.error_summary(period_map, "period_error")
    assert summary.max == pytest.approx(abs(period_map.points[1][2].period_error))
    assert summary.max_at == (1.0, 10.0)
    gain = study.improvement_summary(period_map)
    assert gain.median_ratio < 1.0 and gain.masked_fraction == 0.0


def test_first_crossing_interpolates_in_log_axis_and_skips_masked_points():
    axis = np.geomspace(1e-3, 1.0, 4)
    values = np.log10(axis) + 3.0  # 0, 1, 2, 3: linear in log axis
    assert study.first_crossing(axis, values, 1.5) == pytest.approx(10**-1.5, rel=1e-12)
    assert study.first_crossing(axis, values, 0.0) == axis[0]
    assert math.isnan(study.first_crossing(axis, values, 5.0))
    # The NaN at 1e-2 is skipped: the crossing is interpolated between 1e-3 and 1e-1.
    assert study.first_crossing(axis, [0.0, np.nan, 2.0, 3.0], 1.0) == pytest.approx(1e-2, rel=1e-12)


@pytest.mark.parametrize("psi0", [0.0, 0.7, 3.0])
def test_a_case_given_as_b0_beyond_the_fold_is_refused(psi0):
    # Issue 10: the fold check applies to b0 as well; prepare raises before any solve.
    params = PRESETS["fig2a"].params
    fold = msm.fold_amplitude(params, AmplitudePhase(0.2, psi0))
    assert fold is not None and fold < 0.2
    with pytest.raises(ParameterError, match=f"b0 must be < {fold:.4g} at psi0 = {psi0:g}, the fold"):
        prepare("fig2a", overrides={"b0": 0.2, "psi0": psi0})
    assert prepare("fig2a", overrides={"b0": 0.99 * fold, "psi0": psi0}).inversion.applicable


def test_a_scenario_file_with_b0_beyond_the_fold_is_refused(tmp_path):
    path = tmp_path / "folded.toml"
    path.write_text('format_version = 1\nsystem = "oscillator"\npreset = "fig2a"\n\n[initial]\nb0 = 0.2\n')
    (scenario,) = resolve_scenarios([str(path)])
    with pytest.raises(ScenarioError, match="folded.toml: .*b0 must be < 0.1024 at psi0 = 0, the fold"):
        scenario.prepare()


def _plain(value):
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item) for item in value]
    return value


@pytest.mark.parametrize("key", ["fig3", "fig4", "msm_validity_oscillator"])
def test_each_section_builds_in_quick_mode(quick_report, key):
    # The section as `harness validate --quick` built it (conftest's session report).
    section = quick_report.section(key)
    assert section.key == key and section.body.strip() and section.figures
    for figure in section.figures:
        image = matplotlib.image.imread(quick_report.out / figure.file)
        assert image.ndim == 3 and image.shape[0] > 100 and np.std(image[..., :3]) > 0.05  # not blank
    text = json.dumps(_plain(dict(section.numbers)), allow_nan=False)
    assert len(text) < 30_000  # quick grids; the full run's three sections measured 99 kB together
    assert "nan" not in section.body.lower()


def test_the_zeros_of_c_along_the_slices():
    # Along (b0, lam) at alpha1 = 0.8, alpha2 = 1.4, C > 0 between two zeros near lam = 1 (C(1) =
    # +0.0304); along alpha1 = alpha2 = alpha at lam = 1, C = -60 alpha^2 / 1024 < 0 throughout.
    zeros = study.coefficient_zeros(study.Slice.LAMBDA)
    assert len(zeros) == 2 and zeros[0] < 1.0 < zeros[1]
    for zero in zeros:
        below, above = (asymptotics.period_error_coefficient(study.Slice.LAMBDA.params(zero * f)) for f in (1 - 1e-9, 1 + 1e-9))
        assert below * above < 0.0
    assert study.coefficient_zeros(study.Slice.ALPHA) == ()
