"""Three time scales against two (`harness.studies.time_scales`): the paper's Conclusions claim.

For x'' + x + eps^2 c3 x^3 + eps^4 c5 x^5 = 0 (the body's effective law under the paper's
ordering (10)) the secular condition at eps^1 forces dB/dtau1 = 0, (21); the two-scale
(tau0, tau2) and three-scale (11)-(12) solutions then agree identically in amplitude equation,
frequency and waveform to eps^2, and agree with (22), (29)-(30) and with the Lindstedt-Poincare
derivation. A cubic at first order is the negative control: there T1 matters.
"""

import json

import pytest
import sympy as sp

from harness.core.errors import OptionError, ParameterError
from harness.systems import derivation as dv
from harness.systems.oscillator.asymptotics import restoring_law_coefficients
from harness.systems.oscillator.params import PRESETS
from harness.studies import time_scales as ts
from harness.studies.time_scales import AMP, AMP_BAR, B, C3, C5, EPS

lam, a1, a2, b0 = sp.symbols("lam alpha1 alpha2 b0", positive=True)
#: Gamma of (29)-(30), b0 the first harmonic of z2.
GAMMA = 1 + 3 * b0**2 * (a2 + a1 * lam**3) / (8 * (1 + lam))


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    # derive() writes a disk cache; keep it out of the user's home.
    monkeypatch.setenv("HARNESS_CACHE", str(tmp_path_factory.getbasetemp() / "harness-cache"))


def _paper_values():
    # c3, c5 of the springs' effective law; x's first harmonic is (1 + lam) b0 to O(b0^3).
    c3, c5 = restoring_law_coefficients(lam, a1, a2)
    return {EPS: 1, C3: c3, C5: c5, B: (1 + lam) * b0}


def test_secular_condition_at_eps1_forces_db_dtau1_zero_eq21_and_gives_eq22():
    three = ts.compare_time_scales().three
    assert three.scales == (0, 1, 2)
    assert three.rates[0] == 0  # (21): D1 A = 0, A = A(T2)
    assert three.secular_residues == (0, 0)
    # (22) in the body coordinate: dA/dT2 = (3 i / 2) c3 A^2 conj(A).
    assert sp.expand(three.rates[1] - sp.Rational(3, 2) * sp.I * C3 * AMP**2 * AMP_BAR) == 0


def test_two_and_three_scale_frequencies_are_identical_and_equal_gamma_of_eq29():
    comparison = ts.compare_time_scales()
    assert comparison.two.scales == (0, 2)
    assert sp.simplify(comparison.two.frequency - comparison.three.frequency) == 0
    assert sp.expand(comparison.three.frequency - (1 + sp.Rational(3, 8) * EPS**2 * C3 * B**2)) == 0
    # The paper's Gamma: exact here, since Omega has no b^4 term and b = (1 + lam) b0 + O(b0^3).
    assert sp.simplify(comparison.three.frequency.subs(_paper_values()) - GAMMA) == 0


def test_two_and_three_scale_waveforms_are_equal_term_by_term_and_match_eqs_29_30():
    comparison = ts.compare_time_scales()
    two, three = comparison.two.harmonics, comparison.three.harmonics
    assert len(two) == len(three) == 4  # cos(0 ... 3 theta) to eps^2
    for k, (h2, h3) in enumerate(zip(two, three, strict=True)):
        assert sp.simplify(h2 - h3) == 0, k
    assert three[1] == B and three[0] == 0 and three[2] == 0
    # cos(3 theta) of x = z1 + z2 from (29)-(30): (30)'s term plus half of (29)'s cos(theta) cos(2 theta).
    z2_part = b0**3 * (a2 - 8 * a2 * lam + 9 * a1 * lam**3) / (32 * (1 + lam))
    z1_part = 2 * b0**3 * lam * (9 * a2 + a1 * (lam - 8) * lam**2) / (32 * (1 + lam)) / 2
    assert sp.simplify(three[3].subs(_paper_values()) - (z1_part + z2_part)) == 0


def test_same_form_holds_for_the_papers_ordering_and_serialises():
    comparison = ts.compare_time_scales()
    assert comparison.t1_drops_out and comparison.same_amplitude_equation
    assert comparison.same_frequency and comparison.same_waveform and comparison.no_secular_residue
    assert comparison.same_form
    assert "identical" in comparison.statement
    data = json.loads(json.dumps(comparison.as_json()))
    assert data["same_form"] is True and data["three"]["frequency"] == str(comparison.three.frequency)
    assert ts.compare_time_scales() is comparison  # cached: one cheap call for the claims table


def test_three_scale_solution_equals_the_symbolic_lindstedt_derivation():
    # derive() with A the first harmonic of x, as b is here; c3 from the springs' effective law.
    laws = (dv.Z * (1 + a1 * dv.Z**2), dv.Z * (1 + a2 * dv.Z**2))
    derived = dv.derive(laws, ((1 + lam) / lam, 1 + lam), order=2, amplitude=dv.Amplitude("x", dv.Measure.FIRST_HARMONIC))
    values = {**_paper_values(), B: dv.A}
    three = ts.compare_time_scales().three
    assert sp.simplify(three.frequency.subs(values) - derived.frequency) == 0
    body = derived.harmonics[derived.signals.index("x")]
    for k, (ours, theirs) in enumerate(zip(three.harmonics, body, strict=True)):
        assert sp.simplify(ours.subs(values) - theirs) == 0, k


@pytest.mark.parametrize("preset", ["fig2a", "fig2b"])
def test_frequency_error_against_derive_and_exact_period_scales_as_b_to_the_fourth(preset):
    check = ts.frequency_cross_check(PRESETS[preset].params, amplitudes=(0.1, 0.05))
    print(check)
    assert check.expected_ratio == 16
    # derive(order=4) is the polynomial 1 + g b^2 + h b^4 and Omega = 1 + g b^2 (O(eps^3) exact, odd
    # orders vanish), so the error is exactly -h b^4: ratio 2^4 up to round-off (measured
    # 16.000000003 at fig2a, 16.0 at fig2b; an error of 1e-6 at b = 0.05 from 1 - 1 leaves ~1e-10).
    assert check.lindstedt_ratio == pytest.approx(16, rel=1e-6)
    # Against the exact period the b^6 term bends the ratio: measured 15.949 (fig2a) and 15.918
    # (fig2b), the gap 16 - ratio shrinking 4x per halving of b (0.32, 0.082, 0.021 at fig2b for
    # b0 = 0.2, 0.1, 0.05): 0.25 is three times the larger gap. A wrong b^2 coefficient gives 4.
    assert check.exact_ratio == pytest.approx(16, abs=0.25)


def test_negative_control_cubic_at_first_order_needs_t1():
    comparison = ts.compare_time_scales(ts.FIRST_ORDER_CUBIC)
    assert not comparison.same_form
    assert not comparison.t1_drops_out
    assert sp.expand(comparison.three.rates[0] - sp.Rational(3, 2) * sp.I * C3 * AMP**2 * AMP_BAR) == 0
    # Without T1 the eps^1 resonance -3 c3 A^2 conj(A) cannot be removed: a secular term remains.
    assert sp.expand(comparison.two.secular_residues[0] + 3 * C3 * AMP**2 * AMP_BAR) == 0
    assert not comparison.no_secular_residue
    assert not comparison.same_frequency and not comparison.same_waveform
    # The three-scale frequency is the classical Lindstedt one in the first-harmonic amplitude.
    expected = 1 + sp.Rational(3, 8) * EPS * C3 * B**2 + EPS**2 * B**4 * (-sp.Rational(15, 256) * C3**2 + sp.Rational(5, 16) * C5)
    assert sp.expand(comparison.three.frequency - expected) == 0
    assert "differ" in comparison.statement and "no secular residue" in comparison.statement


def test_quadratic_nonlinearity_is_no_negative_control():
    # x'' + x + eps c x^2: x0^2 has no first harmonic, so dA/dT1 = 0 here too and T1 drops out;
    # the frequency is Nayfeh's 1 - 5 eps^2 c^2 b^2 / 12.
    comparison = ts.compare_time_scales((ts.Term(2, 1, C3),))
    assert comparison.same_form
    assert sp.expand(comparison.three.frequency - (1 - sp.Rational(5, 12) * EPS**2 * C3**2 * B**2)) == 0


def test_two_scales_tau0_tau1_with_alpha_of_order_eps_are_the_papers_solution_renamed():
    # [15]'s variant, read as alpha = eps alpha~ with (tau0, tau1) to eps^1: eps -> eps^2 gives (0, 2).
    renamed = ts.solve_multiple_scales(ts.FIRST_ORDER_CUBIC, scales=(0, 1), order=1)
    paper = ts.compare_time_scales().two
    assert sp.expand(renamed.frequency.subs(EPS, EPS**2) - paper.frequency) == 0
    for ours, theirs in zip(renamed.harmonics, paper.harmonics, strict=True):
        assert sp.expand(ours.subs(EPS, EPS**2) - theirs) == 0


@pytest.mark.parametrize("scales", [(1, 2), (0, 0, 2), (0, 3), (2, 0), ()])
def test_scales_must_increase_from_zero_within_the_order(scales):
    with pytest.raises(OptionError, match="scales must be"):
        ts.solve_multiple_scales(ts.PAPER_TERMS, scales=scales, order=2)


def test_bad_order_term_and_amplitudes_are_rejected():
    with pytest.raises(OptionError, match="order must be"):
        ts.compare_time_scales(order=1)
    with pytest.raises(ParameterError, match="term power must be"):
        ts.Term(0, 1, C3)
    with pytest.raises(ParameterError, match="amplitudes must be"):
        ts.frequency_cross_check(PRESETS["fig2b"].params, amplitudes=(0.05, 0.1))
