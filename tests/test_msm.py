"""The MSM solution (29)-(33): internal consistency (sympy), the code against the printed
formulas, its order of accuracy, and where it breaks down."""

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from harness.systems.oscillator import exact
from harness.solvers.msm import oscillator as msm
from harness.systems.oscillator.params import PRESETS, AmplitudePhase, OscillatorParams, PositionVelocity


lam, a1, a2, b0, psi0, tau = sp.symbols("lambda alpha1 alpha2 b0 psi0 tau", real=True)
GAMMA = 1 + 3 * b0**2 * (a2 + a1 * lam**3) / (8 * (1 + lam))
THETA = GAMMA * tau + psi0
# Transcribed from the paper, eqs. (29)-(33), with b10, psi10 in (31) read as b0, psi0.
Z1 = (
    b0 * lam * sp.cos(THETA)
    + b0**3 * lam * (3 * a2 * (5 + 8 * lam) - a1 * lam**2 * (16 + 25 * lam)) / (32 * (1 + lam)) * sp.cos(THETA)
    + 2 * b0**3 * lam * (9 * a2 + a1 * (lam - 8) * lam**2) / (32 * (1 + lam)) * sp.cos(THETA) * sp.cos(2 * THETA)
)
Z2 = b0 * sp.cos(THETA) + b0**3 * (a2 - 8 * a2 * lam + 9 * a1 * lam**3) / (32 * (1 + lam)) * sp.cos(3 * THETA)
EQ31 = (b0 / 32) * sp.cos(psi0) * (
    32 * (1 + lam) - b0**2 * (a2 - 24 * a2 * lam + 25 * a1 * lam**3) + 2 * b0**2 * (a2 + a1 * lam**3) * sp.cos(2 * psi0)
)
EQ32 = (
    -b0
    * (32 * (1 + lam) + 3 * b0**2 * (a2 + 8 * a2 * lam - 7 * a1 * lam**3) + 6 * b0**2 * (a2 + a1 * lam**3) * sp.cos(2 * psi0))
    * (8 * (1 + lam) + 3 * b0**2 * (a2 + a1 * lam**3))
    * sp.sin(psi0)
    / (256 * (1 + lam))
)
EQ33 = 16 * sp.pi * (lam + 1) / (3 * a1 * b0**2 * lam**3 + 3 * a2 * b0**2 + 8 * (lam + 1))


def _vanishes(expression) -> bool:
    return sp.simplify(sp.expand_trig(sp.expand(expression))) == 0


_numeric = sp.lambdify((lam, a1, a2, b0, psi0, tau), [Z1, Z2, sp.diff(Z1 + Z2, tau), EQ31, EQ32, EQ33])

#: (lam, alpha1, alpha2, b0, psi0) at which the identities are checked in the code too.
_IDENTITY_SAMPLES = [(8.0, 0.8, 1.4, 0.1, 0.4), (0.1, 1.9, 1.4, 0.5, 1.2), (2.0, 0.3, 0.0, 0.3, -2.5)]


def _in_the_code(sample):
    """The code's MSM solution, its state at tau = 0 by (29)-(30), its (31)-(32), and the
    transcribed (sympy) x, v by (29)-(30) and z0, v0, T by (31)-(33)."""
    lam_, a1_, a2_, b0_, psi0_ = sample
    params, amplitude = OscillatorParams(lam_, a1_, a2_), AmplitudePhase(b0_, psi0_)
    z1, z2, v, z0, v0, period = _numeric(lam_, a1_, a2_, b0_, psi0_, 0.0)
    solution = msm.MsmSolution.of(params, amplitude, t_end=1.0)
    return solution, solution.evaluate([0.0]), msm.initial_state(params, amplitude), (z1 + z2, v, z0, v0, period)


def _assert_tau_zero_identity(derivative: int) -> None:
    """(31) (derivative 0) or (32) (derivative 1) is (29) + (30) or its rate at tau = 0: in the
    paper, symbolically, and in the code, to a few ulps of the O(1) terms."""
    printed, signal, index = ((EQ31, "x", 0), (EQ32, "v", 1))[derivative]
    assert _vanishes(sp.diff(Z1 + Z2, tau, derivative).subs(tau, 0) - printed)
    for sample in _IDENTITY_SAMPLES:
        _, at_zero, state, transcribed = _in_the_code(sample)
        from_29_30, from_31_32 = transcribed[index], transcribed[2 + index]
        assert from_29_30 == pytest.approx(from_31_32, rel=1e-14)
        assert (state.z0, state.v0)[index] == pytest.approx(from_31_32, rel=1e-14)
        assert at_zero[signal][0] == pytest.approx(from_31_32, rel=1e-14)


def test_eq31_is_eq29_plus_eq30_at_tau_zero():
    _assert_tau_zero_identity(0)


def test_eq32_is_the_time_derivative_of_eq29_plus_eq30_at_tau_zero():
    _assert_tau_zero_identity(1)


def test_eq33_is_two_pi_over_gamma():
    assert sp.simplify(EQ33 - 2 * sp.pi / GAMMA) == 0
    for sample in _IDENTITY_SAMPLES:
        solution, _, _, (*_, period) = _in_the_code(sample)
        # The code's (33) and its 2 pi / Gamma: two roundings of the same quotient.
        assert msm.msm_period(OscillatorParams(*sample[:3]), sample[3]) == pytest.approx(period, rel=1e-15)
        assert solution.period == pytest.approx(period, rel=1e-15)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.05, 10), st.floats(0, 2), st.floats(0, 2), st.floats(0.01, 0.6), st.floats(-3, 3), st.floats(0, 50)
)
def test_code_evaluates_the_printed_formulas(lam_, a1_, a2_, b0_, psi0_, tau_):
    params = OscillatorParams(lam_, a1_, a2_)
    amplitude = AmplitudePhase(b0_, psi0_)
    z1, z2, v, z0, v0, period = _numeric(lam_, a1_, a2_, b0_, psi0_, tau_)
    trajectory = msm.MsmSolution.of(params, amplitude, t_end=tau_ + 1).evaluate([tau_])
    state = msm.initial_state(params, amplitude)
    scale = 1 + abs(z1) + abs(z2) + abs(v)
    # Same formula, different association of floating-point operations: a few ulps of the terms,
    # plus the round-off of the phase theta = Gamma tau + psi0, which moves each signal by up to
    # ~|theta| eps times its size (theta reaches ~1e3 at lam = 10, tau = 50; hypothesis found a
    # v off by 1.3e-10 = 2.2e-13 relative there).
    theta = abs(msm.MsmCoefficients.of(params, b0_).gamma * tau_) + abs(psi0_)
    tolerance = (1e-13 + 8 * np.finfo(float).eps * theta) * scale
    assert trajectory["z1"][0] == pytest.approx(z1, abs=tolerance)
    assert trajectory["z2"][0] == pytest.approx(z2, abs=tolerance)
    assert trajectory["v"][0] == pytest.approx(v, abs=tolerance)
    assert state.z0 == pytest.approx(z0, abs=1e-13 * scale)
    assert state.v0 == pytest.approx(v0, abs=1e-13 * scale)
    assert msm.msm_period(params, b0_) == pytest.approx(period, rel=1e-14)


def test_first_order_truncation_keeps_gamma_and_drops_the_cubic_terms():
    params, amplitude = PRESETS["fig2b"].params, PRESETS["fig2b"].initial
    first = msm.MsmSolution.of(params, amplitude, t_end=10, order=msm.MsmOrder.FIRST)
    second = msm.MsmSolution.of(params, amplitude, t_end=10, order=msm.MsmOrder.SECOND)
    assert first.frequency == second.frequency
    t = np.linspace(0, 10, 101)
    theta = first.frequency * t + amplitude.psi0
    np.testing.assert_allclose(first.evaluate(t)["z2"], amplitude.b0 * np.cos(theta), atol=1e-15)
    np.testing.assert_allclose(first.evaluate(t)["z1"], params.lam * amplitude.b0 * np.cos(theta), atol=1e-15)


def test_period_error_of_eq33_scales_as_b0_to_the_fourth():
    # (33) is exact to O(b0^2); the first neglected term is O(b0^4) (ERRATA item 3).
    params = OscillatorParams(lam=1.0, alpha1=0.8, alpha2=1.4)
    chain = params.chain
    amplitudes = np.array([0.01, 0.015, 0.02, 0.03, 0.04])
    errors = []
    for b in amplitudes:
        state = msm.initial_state(params, AmplitudePhase(b, 0.0))
        period = exact.period(chain, exact.turning_point(chain, x0=state.z0, v0=state.v0))
        errors.append(abs(msm.msm_period(params, b) - period))
    slope = np.polyfit(np.log(amplitudes), np.log(errors), 1)[0]
    # b0 in [0.01, 0.04]: the b0^6 term bends the log-log line by ~(b0 / O(1))^2 < 1e-2.
    assert slope == pytest.approx(4.0, abs=0.1)


def test_inverse_map_recovers_amplitude_and_phase():
    params = PRESETS["fig2b"].params
    for amplitude in (AmplitudePhase(0.5, 0.0), AmplitudePhase(0.3, 1.2), AmplitudePhase(0.2, -2.5)):
        inversion = msm.invert_initial_state(params, msm.initial_state(params, amplitude))
        assert inversion.applicable
        # Newton to machine precision on a map with O(1) Jacobian: measured at most 2.8e-17 (b0)
        # and 2.2e-16 (psi0) (this test, printing them).
        assert inversion.amplitude.b0 == pytest.approx(amplitude.b0, abs=1e-14)
        assert math.remainder(inversion.amplitude.psi0 - amplitude.psi0, 2 * math.pi) == pytest.approx(0, abs=1e-14)


def test_inverse_map_reports_the_fold_of_eq31_at_fig2a():
    params = PRESETS["fig2a"].params
    b_fold, z_fold = msm.fold_of_first_equation(params)
    assert b_fold == pytest.approx(0.102, abs=1e-3)
    assert z_fold == pytest.approx(0.6145, abs=1e-4)
    below = msm.invert_initial_state(params, PositionVelocity(z_fold * 0.999, 0.0))
    above = msm.invert_initial_state(params, PositionVelocity(z_fold * 1.001, 0.0))
    assert below.applicable and below.amplitude.b0 < b_fold
    assert not above.applicable
    assert "fold" in above.reason


def test_msm_is_poor_at_fig2a_and_good_to_first_order_at_fig2b(preset_case, preset_reference):
    """Measured, not assumed: at Fig. 2(a) the period of (33) is off by over 1 %
    (alpha1 (lam b0)^2 = 0.51 is not small); at Fig. 2(b) by under 1 %."""
    solution = msm.MsmSolution.of(preset_case.params, preset_case.initial, t_end=preset_reference.t_end)
    period_error = abs(solution.period - preset_reference.exact_period) / preset_reference.exact_period
    if preset_case.name == "fig2a":
        assert period_error > 0.05  # measured 8.5 %
    else:
        assert period_error < 0.01  # measured 0.73 %
