"""Fig. 4's extrema and fold, root-solved (`harness.studies.oscillator_msm.fig4_extrema`).

At alpha1 = 0.8, alpha2 = 1.4, b0 = 0.1, psi0 = 0 the curves are closed forms, differentiated
here by hand, independently of the study's central difference:

    T(lam)  = 16 pi (lam + 1) / D,  D = 3 alpha1 b0^2 lam^3 + 3 alpha2 b0^2 + 8 (lam + 1),       (33)
    T'(lam) = 48 pi b0^2 (alpha2 - 2 alpha1 lam^3 - 3 alpha1 lam^2) / D^2,
    A(lam)  = z0 of (31) at psi0 = 0 = b0 (1 + lam) - b0^3 (23 alpha1 lam^3 - alpha2 (1 + 24 lam)) / 32,
    A'(lam) = b0 - b0^3 (69 alpha1 lam^2 - 24 alpha2) / 32,

so T peaks where 2 alpha1 lam^3 + 3 alpha1 lam^2 = alpha2 and A where
lam^2 = (32 + 24 alpha2 b0^2) / (69 alpha1 b0^2). The fold of (31) along psi0 = 0 is where
dz0/db0 = (1 + lam) - 3 b0^2 (23 alpha1 lam^3 - alpha2 (1 + 24 lam)) / 32 = 0.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from harness.report import oscillator_msm as report
from harness.report.section import Context
from harness.solvers.msm import oscillator as msm
from harness.studies import oscillator_msm as study
from harness.systems.oscillator.params import AmplitudePhase, OscillatorParams

A1, A2, B0 = study.FIG4_ALPHA1, study.FIG4_ALPHA2, study.FIG4_B0
PERIOD, AMPLITUDE = study.Fig4Quantity.PERIOD, study.Fig4Quantity.AMPLITUDE


def eq33(lam):
    return 16.0 * np.pi * (lam + 1.0) / (3.0 * A1 * B0**2 * lam**3 + 3.0 * A2 * B0**2 + 8.0 * (lam + 1.0))


def eq33_slope(lam):
    denominator = 3.0 * A1 * B0**2 * lam**3 + 3.0 * A2 * B0**2 + 8.0 * (lam + 1.0)
    return 48.0 * np.pi * B0**2 * (A2 - 2.0 * A1 * lam**3 - 3.0 * A1 * lam**2) / denominator**2


def eq31(lam):
    """z0 of (31) as printed, psi0 = 0 (cos psi0 = cos 2 psi0 = 1)."""
    return (B0 / 32.0) * (32.0 * (1.0 + lam) - B0**2 * (A2 - 24.0 * A2 * lam + 25.0 * A1 * lam**3) + 2.0 * B0**2 * (A2 + A1 * lam**3))


def eq31_slope(lam):
    return B0 - B0**3 * (69.0 * A1 * lam**2 - 24.0 * A2) / 32.0


CURVES = {PERIOD: (eq33, eq33_slope), AMPLITUDE: (eq31, eq31_slope)}
#: Relative distance within which each located lam must hold the derivative's zero: ~6x the
#: error measured against the closed-form zeros (1.6e-9 for T, 1.2e-11 for A; the central
#: difference of `study.FIG4_DIFFERENCE_STEP`, whose comment gives the reason).
ZERO_TOLERANCE = {PERIOD: 1e-8, AMPLITUDE: 1e-10}


@pytest.fixture(scope="module")
def found():
    return study.fig4_extrema()


def _extremum(found, quantity):
    (extremum,) = [e for e in found.extrema if e.quantity is quantity]
    return extremum


def test_fig4_has_one_maximum_of_t_and_one_of_a_below_the_fold_and_none_beyond(found):
    assert [(e.quantity, e.kind) for e in found.extrema] == [(PERIOD, study.ExtremumKind.MAX), (AMPLITUDE, study.ExtremumKind.MAX)]
    assert found.beyond_fold == ()
    assert all(e.lam < found.fold_lam for e in found.extrema)
    # The reviewer's numbers (issue 17): T peaks near lam = 0.640, A at 7.654 (0.6157), fold at 8.179.
    assert _extremum(found, PERIOD).lam == pytest.approx(0.640, abs=5e-4)
    assert _extremum(found, AMPLITUDE).lam == pytest.approx(7.654, abs=5e-4)
    assert _extremum(found, AMPLITUDE).value == pytest.approx(0.6157, abs=5e-5)
    assert found.fold_lam == pytest.approx(8.179, abs=5e-4)


@pytest.mark.parametrize("quantity", [PERIOD, AMPLITUDE], ids=lambda q: q.value)
def test_the_derivative_of_eq33_and_eq31_vanishes_at_each_located_extremum(found, quantity):
    extremum = _extremum(found, quantity)
    _, slope = CURVES[quantity]
    delta = ZERO_TOLERANCE[quantity]
    below, at, above = (slope(extremum.lam * f) for f in (1.0 - delta, 1.0, 1.0 + delta))
    # A maximum: the hand-derived slope falls through zero within lam* (1 +- delta) ...
    assert below > 0.0 > above
    # ... and at lam* it is smaller than the change of the slope over delta lam*.
    assert abs(at) < min(abs(below), abs(above))


@pytest.mark.parametrize("quantity", [PERIOD, AMPLITUDE], ids=lambda q: q.value)
def test_each_maximum_exceeds_the_curve_at_lam_times_one_plus_or_minus_1e_3(found, quantity):
    extremum = _extremum(found, quantity)
    curve, _ = CURVES[quantity]
    for factor in (1.0 - 1e-3, 1.0 + 1e-3):
        assert extremum.value > curve(extremum.lam * factor)
        assert extremum.value > quantity.at(extremum.lam * factor)


def test_the_located_zeros_are_the_closed_form_ones(found):
    (t_peak,) = [r.real for r in np.roots([2.0 * A1, 3.0 * A1, 0.0, -A2]) if abs(r.imag) < 1e-12 and r.real > 0.0]
    a_peak = math.sqrt((32.0 + 24.0 * A2 * B0**2) / (69.0 * A1 * B0**2))
    # dz0/db0 = 0 as a cubic in lam: 69 a1 b0^2 lam^3 - (72 a2 b0^2 + 32) lam - (3 a2 b0^2 + 32) = 0.
    (fold,) = [
        r.real
        for r in np.roots([69.0 * A1 * B0**2, 0.0, -(72.0 * A2 * B0**2 + 32.0), -(3.0 * A2 * B0**2 + 32.0)])
        if abs(r.imag) < 1e-12 and r.real > 0.0
    ]
    assert _extremum(found, PERIOD).lam == pytest.approx(t_peak, rel=ZERO_TOLERANCE[PERIOD])
    assert _extremum(found, AMPLITUDE).lam == pytest.approx(a_peak, rel=ZERO_TOLERANCE[AMPLITUDE])
    # brentq on a closed form (1 / b_fold^2 - 1 / b0^2): measured 2e-16 from the cubic's root.
    assert found.fold_lam == pytest.approx(fold, rel=1e-13)


def test_the_fold_is_where_fold_amplitude_starts_to_mask_the_curve(found):
    # `solve_point` masks by `msm.fold_amplitude` (the Jacobian of (31)-(32)); the located fold
    # is its edge: measured to switch between lam_fold (1 -+ 1e-9) already.
    def folds(lam):
        return msm.fold_amplitude(OscillatorParams(lam=lam, alpha1=A1, alpha2=A2), AmplitudePhase(B0, 0.0))

    assert folds(found.fold_lam * (1.0 - 1e-6)) is None
    fold = folds(found.fold_lam * (1.0 + 1e-6))
    assert fold is not None and fold == pytest.approx(B0, rel=1e-5)


@pytest.mark.parametrize("quantity", [PERIOD, AMPLITUDE], ids=lambda q: q.value)
def test_a_dense_sampling_finds_each_maximum_within_its_spacing(found, quantity):
    extremum = _extremum(found, quantity)
    curve, slope = CURVES[quantity]
    lam = np.linspace(extremum.lam * (1.0 - 1e-2), extremum.lam * (1.0 + 1e-2), 20001)
    spacing = lam[1] - lam[0]
    values = curve(lam)
    i = int(np.argmax(values))
    assert 0 < i < lam.size - 1  # inside the sampled window
    assert abs(lam[i] - extremum.lam) <= spacing
    # Between grid points the curve falls below its peak by at most |f''| spacing^2 / 2 (f''
    # from the hand-derived slope); 4 eps for the rounding of both evaluations.
    curvature = abs(slope(extremum.lam * (1.0 + 1e-6)) - slope(extremum.lam * (1.0 - 1e-6))) / (2e-6 * extremum.lam)
    rounding = 4.0 * np.finfo(float).eps * extremum.value
    assert -rounding <= extremum.value - values[i] <= curvature * spacing**2 / 2.0 + rounding


def test_the_located_values_are_eq33_eq31_and_the_msm_amplitude_there(found):
    t_peak, a_peak = _extremum(found, PERIOD), _extremum(found, AMPLITUDE)
    assert t_peak.value == pytest.approx(eq33(t_peak.lam), rel=4e-16)
    assert a_peak.value == pytest.approx(eq31(a_peak.lam), rel=4e-16)
    # A of Fig. 4 is the MSM's max |x| of (29)-(30) over a period: at psi0 = 0 it is x(0) = z0.
    theta = np.linspace(0.0, 2.0 * np.pi, 4097)
    params = OscillatorParams(lam=a_peak.lam, alpha1=A1, alpha2=A2)
    z1, z2, _, _ = msm.MsmCoefficients.of(params, B0).state(theta, 1.0)
    assert np.max(np.abs(z1 + z2)) == pytest.approx(a_peak.value, rel=4e-16)


def test_the_fig4_section_reports_the_root_solved_extrema_and_its_grid(tmp_path: Path, found):
    section = report.build_fig4(Context(out=tmp_path, quick=True, executor=None))
    numbers = section.numbers
    assert numbers["fold_lam"] == found.fold_lam
    assert numbers["extrema"] == [
        {"quantity": e.quantity.value, "kind": e.kind.value, "lam": e.lam, "value": e.value} for e in found.extrema
    ]
    assert numbers["beyond_fold"] == []
    for key in ("eq33_maximum", "exact_maximum", "amplitude_maximum"):  # the sampled peaks, gone
        assert key not in numbers
    body = section.body
    for extremum in found.extrema:
        assert f"{extremum.value:.5g} at lam = {extremum.lam:.4g}" in body
    assert f"fold of (31)-(32) at lam = {found.fold_lam:.4g}" in body
    points = report.FIG4_POINTS[True]
    assert f"at {points} values of lam, log-spaced over [0.1, 10]" in body and len(numbers["lam"]) == points
    assert "no interior maximum" not in body and "peaks at" not in body  # the sampled statements, gone
    assert (tmp_path / "fig4.png").stat().st_size > 0


def test_a_grid_point_flags_a_spring_compressed_past_zero_length_as_harness_run_does():
    # fig2a's own point, solved as the maps solve their points, against the run's flag: spring 1
    # is compressed to -0.03302 L (`harness run fig2a`), with L10 = L20 = L/2 assumed.
    from harness.runs.scenario import prepare_scenario
    from harness.runs.api import execute
    from harness.systems.oscillator.params import PRESETS

    case = PRESETS["fig2a"]
    point = study.solve_point(study.PointSpec(case.params, case.initial.b0))
    run = execute(prepare_scenario("fig2a"))
    (flag,) = [f for f in run.flags if f.kind.value == "negative_spring_length"]
    shown = float(flag.message.split("compressed to length ")[1].split()[0])
    assert point.shortest_spring_length < 0.0
    assert point.shortest_spring_length == pytest.approx(shown, abs=5e-5)  # the flag prints 4 digits
    # A small amplitude compresses nothing: the flag is the motion's, not the springs'.
    small = study.solve_point(study.PointSpec(case.params, 0.05))
    assert small.shortest_spring_length > 0.0
