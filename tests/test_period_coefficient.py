"""The leading period error of eq. (33): e(b0) = (T_33 - T_exact) / T_exact = C b0^4 + O(b0^6).

T_exact is the exact (quadrature) period of the motion started from the MSM's own initial
state (31)-(32) at psi0 = 0. C is derived here again in sympy, step by step, and compared with
the closed form of `harness.systems.oscillator.asymptotics`; then the measured error is held
against C b0^4 (ERRATA item 3: the coefficient of the b0^4 term in closed form).
"""

import math
import random
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp

from harness.solvers.msm import oscillator as msm
from harness.systems.oscillator import exact
from harness.systems.oscillator.asymptotics import (
    coefficient_formula,
    period_error_coefficient,
    restoring_law_coefficients,
)
from harness.systems.oscillator.params import PRESETS, AmplitudePhase, OscillatorParams

lam, a1, a2 = sp.symbols("lambda alpha1 alpha2", positive=True)
F, x, u, A, b0, psi0 = sp.symbols("F x u A b0 psi0")


def _truncate(expression, variable, order):
    """The polynomial part of ``expression`` in ``variable`` up to ``variable**order``."""
    expression = sp.expand(expression)
    return sum(expression.coeff(variable, k) * variable**k for k in range(order + 1))


def _vanishes_to(expression, variable, order):
    """Whether ``expression`` = O(variable**(order + 1)): every lower coefficient simplifies to 0."""
    expression = sp.expand(expression)
    return all(sp.cancel(expression.coeff(variable, k)) == 0 for k in range(order + 1))


def _power(expression, exponent, variable, order):
    """expression**exponent to O(variable**(order + 1)), for expression = 1 + O(variable):
    the binomial series, truncated at each product and with each coefficient cancelled
    (much faster here than sympy's series)."""
    rest = _truncate(expression, variable, order) - 1
    assert sp.cancel(rest.subs(variable, 0)) == 0
    total, term = sp.Integer(1), sp.Integer(1)
    for n in range(1, order + 1):
        term = _truncate(term * rest, variable, order)
        total += sp.binomial(exponent, n) * term
    total = sp.expand(total)
    return sum(sp.cancel(total.coeff(variable, k)) * variable**k for k in range(order + 1))


def _invert_odd(y_of_u, order=5):
    """u(y) = y + k3 y^3 + k5 y^5 with y_of_u(u(y)) = y + O(y^7), by undetermined coefficients."""
    y = sp.Symbol("y")
    k3, k5 = sp.symbols("k3 k5")
    trial = y + k3 * y**3 + k5 * y**5
    residual = _truncate(y_of_u.subs(u, trial) - y, y, order)
    solution = sp.solve([residual.coeff(y, 3), residual.coeff(y, 5)], [k3, k5], dict=True)[0]
    inverse = trial.subs(solution)
    assert _vanishes_to(y_of_u.subs(u, inverse) - y, y, order + 1)
    return sp.Lambda(y, sp.expand(inverse))


def _derive():
    """Steps 1-4 of the module docstring; returns (e1, e2, C) as sympy expressions.

    The series work is done on placeholder symbols (alpha, c; P, Q; E1, E2; the coefficients
    of A(b0) and Gamma) and the parameters go in at the end: sympy is slow at expanding series
    whose coefficients are rational functions of lam, alpha1, alpha2.
    """
    # Step 1: z(F) from c z (1 + alpha z^2) = F for each spring, x = z_1 + z_2, and F(x).
    alpha, c, P, Q = sp.symbols("alpha c P Q")
    elongation = _invert_odd(u + alpha * u**3)(F / c)
    assert _vanishes_to(c * elongation * (1 + alpha * elongation**2) - F, F, 6)
    stiffness = {a1: (1 + lam) / lam, a2: 1 + lam}  # k_i / k_e
    x_of_f = sum(elongation.subs({alpha: a, c: k}) for a, k in stiffness.items())
    assert sp.cancel(x_of_f.coeff(F, 1) - 1) == 0  # 1/c_1 + 1/c_2 = 1: k_e is the series stiffness
    p, q = -x_of_f.coeff(F, 3), x_of_f.coeff(F, 5)
    assert sp.cancel(p - (a1 * lam**3 + a2) / (1 + lam) ** 3) == 0
    assert sp.cancel(q - 3 * (a1**2 * lam**5 + a2**2) / (1 + lam) ** 5) == 0
    f_of_x = _invert_odd(u - P * u**3 + Q * u**5)(x)  # x = F - P F^3 + Q F^5 solved for F
    assert sp.expand(f_of_x - (x + P * x**3 + (3 * P**2 - Q) * x**5)) == 0
    e1, e2 = sp.factor(p), sp.factor(3 * p**2 - q)

    # Step 2: the exact period of x'' = -(x + E1 x^3 + E2 x^5) at amplitude A, from the energy
    # integral with x = A s, s = sin(theta): V(A) - V(As) = A^2 (1 - s^2) R(s) / 2.
    E1, E2, s, theta = sp.symbols("E1 E2 s theta")
    potential = lambda y: y**2 / 2 + E1 * y**4 / 4 + E2 * y**6 / 6  # noqa: E731
    ratio = sp.cancel((potential(A) - potential(A * s)) / (A**2 * (1 - s**2) / 2))
    density = _power(ratio, sp.Rational(-1, 2), A, 4)
    period_of_a = sp.expand(4 * sp.integrate(sp.expand(density.subs(s, sp.sin(theta))), (theta, 0, sp.pi / 2)))
    t2, t4 = -sp.Rational(3, 8) * E1, sp.Rational(57, 256) * E1**2 - sp.Rational(5, 16) * E2
    assert sp.expand(period_of_a - 2 * sp.pi * (1 + t2 * A**2 + t4 * A**4)) == 0
    # ... and the same frequency by Lindstedt-Poincare.
    omega_squared = _lindstedt_omega_squared(E1, E2)
    assert sp.expand(omega_squared - (1 + sp.Rational(3, 4) * E1 * A**2 + (sp.Rational(5, 8) * E2 - sp.Rational(3, 128) * E1**2) * A**4)) == 0
    assert _vanishes_to(_power(period_of_a / (2 * sp.pi), -2, A, 4) - omega_squared, A, 4)

    # Step 3: the amplitude is (31) at psi0 = 0 (b10, psi10 read as b0, psi0: ERRATA item 2),
    # A = m1 b0 + m3 b0^3.
    eq31 = (b0 / 32) * sp.cos(psi0) * (
        32 * (1 + lam) - b0**2 * (a2 - 24 * a2 * lam + 25 * a1 * lam**3) + 2 * b0**2 * (a2 + a1 * lam**3) * sp.cos(2 * psi0)
    )
    amplitude = sp.expand(eq31.subs(psi0, 0))
    kappa = 23 * a1 * lam**3 - a2 * (1 + 24 * lam)
    assert sp.expand(amplitude - ((1 + lam) * b0 - kappa * b0**3 / 32)) == 0
    m1, m3 = sp.symbols("m1 m3")
    exact_period = _truncate(period_of_a.subs(A, m1 * b0 + m3 * b0**3), b0, 4)

    # Step 4: (33) is 2 pi / Gamma, Gamma = 1 + g b0^2; e = T_33 / T_exact - 1.
    eq33 = 16 * sp.pi * (lam + 1) / (3 * a1 * b0**2 * lam**3 + 3 * a2 * b0**2 + 8 * (lam + 1))
    g_value = 3 * (a2 + a1 * lam**3) / (8 * (1 + lam))
    assert sp.cancel(eq33 - 2 * sp.pi / (1 + g_value * b0**2)) == 0
    g = sp.Symbol("g")
    error = _truncate(_power(1 + g * b0**2, -1, b0, 4) * _power(exact_period / (2 * sp.pi), -1, b0, 4) - 1, b0, 4)
    values = {E1: e1, E2: e2, m1: amplitude.coeff(b0, 1), m3: amplitude.coeff(b0, 3), g: g_value}
    assert error.coeff(b0, 0) == 0 and sp.cancel(error.coeff(b0, 2).subs(values)) == 0
    return e1, e2, sp.factor(error.coeff(b0, 4).subs(values))


def _lindstedt_omega_squared(E1, E2):
    """omega^2 = 1 + w2 A^2 + w4 A^4 of x'' + x + E1 x^3 + E2 x^5 = 0, x(0) = A, x'(0) = 0.

    In theta = omega tau and x = A X: omega^2 X'' + X + E1 A^2 X^3 + E2 A^4 X^5 = 0 with
    X = cos(theta) + A^2 u3 + A^4 u5, worked in the basis e^{ik theta} (w = e^{i theta},
    cos(theta) = (w + 1/w)/2). At each order u'' + u + r = 0: the e^{+-i theta} part of r
    (secular) fixes w2, then w4; the rest solves as u_k = -r_k / (1 - k^2), plus the cos(theta)
    multiple that makes u(0) = 0 (X(0) = 1; u'(0) = 0 as u is even in theta).
    """
    w, w2, w4 = sp.symbols("w w2 w4")
    cos = (w + 1 / w) / 2

    def second_derivative(series):  # d^2/dtheta^2 of a Laurent polynomial in w = e^{i theta}
        series = sp.expand(series)
        return sum(-(k**2) * series.coeff(w, k) * w**k for k in range(-7, 8))

    def solve(residual):  # u'' + u + residual = 0 with u(0) = 0
        residual = sp.expand(residual)
        assert residual.coeff(w, 1) == 0 and residual.coeff(w, -1) == 0
        particular = sum(-residual.coeff(w, k) * w**k / (1 - k**2) for k in range(-7, 8) if abs(k) != 1)
        return sp.expand(particular - particular.subs(w, 1) * cos)

    def residual(shape, omega_squared, order):  # the A^order coefficient of the equation
        equation = omega_squared * second_derivative(shape) + shape + E1 * A**2 * shape**3 + E2 * A**4 * shape**5
        return sp.expand(equation).coeff(A, order)

    order2 = residual(cos, 1 + w2 * A**2, 2)
    w2_value = sp.solve(sp.expand(order2).coeff(w, 1), w2)[0]
    u3 = solve(order2.subs(w2, w2_value))
    omega_squared = 1 + w2_value * A**2 + w4 * A**4
    order4 = residual(cos + A**2 * u3, omega_squared, 4)
    w4_value = sp.solve(sp.expand(order4).coeff(w, 1), w4)[0]
    solve(order4.subs(w4, w4_value))  # no secular term is left
    return 1 + w2_value * A**2 + w4_value * A**4


def test_coefficient_rederived_in_sympy_equals_the_closed_form():
    e1, e2, derived = _derive()
    assert [sp.simplify(d - m) for d, m in zip((e1, e2), restoring_law_coefficients(lam, a1, a2))] == [0, 0]
    assert sp.simplify(derived - coefficient_formula(lam, a1, a2)) == 0
    # And at random rational points, exactly (Fraction arithmetic in the module's formula).
    generator = random.Random(10)
    for _ in range(5):
        point = [Fraction(generator.randint(1, 400), generator.randint(1, 60)) for _ in range(3)]
        value = derived.subs(dict(zip((lam, a1, a2), (sp.Rational(v.numerator, v.denominator) for v in point))))
        assert sp.Rational(coefficient_formula(*point).numerator, coefficient_formula(*point).denominator) == value
        params = OscillatorParams(lam=float(point[0]), alpha1=float(point[1]), alpha2=float(point[2]))
        assert period_error_coefficient(params) == pytest.approx(float(value), rel=1e-12)


def _relative_error(params, b):
    state = msm.initial_state(params, AmplitudePhase(b, 0.0))
    chain = params.chain
    period = exact.period(chain, exact.turning_point(chain, x0=state.z0, v0=state.v0))
    return (msm.msm_period(params, b) - period) / period


#: (params, amplitudes, k): |e / (C b0^4) - 1| <= k b0^2. Measured (this test, printing them):
#: fig2b springs (C = -0.15293): ratios 0.999884, 0.999537, 0.998149 at b0 = 0.01, 0.02, 0.04,
#:   (ratio - 1) / b0^2 = -1.158; slope of log|e| on log b0 = 3.9987.
#: fig2a springs (C = -1488.93): ratios 0.999710, 0.998840, 0.995377 at b0 = 0.002, 0.004, 0.008,
#:   (ratio - 1) / b0^2 = -72.5 (fig2a's fold of (31) is at b0 = 0.102); slope 3.9969.
#: lam = 1, alpha1 = 0.8, alpha2 = 1.4 (the springs of test_msm's b0^4 test; C = +0.03035 > 0:
#:   (33) runs long there): ratios 1.000811, 1.003241, 1.012899, (ratio - 1) / b0^2 = +8.1; slope 4.0087.
#: The same derivation taken one order further (b0^6; done alongside, too slow for this file)
#: predicts (ratio - 1) / b0^2 -> D / C = -1.1583, -72.557, +8.1144 for these three.
#: k is the measured |ratio - 1| / b0^2 plus 10 %; the slope tolerance 0.02 is about twice the
#: largest bend of the log-log line by that O(b0^2) term.
CASES = {
    "fig2b": (PRESETS["fig2b"].params, (0.01, 0.02, 0.04), 1.3),
    "fig2a": (PRESETS["fig2a"].params, (0.002, 0.004, 0.008), 80.0),
    "lam1": (OscillatorParams(lam=1.0, alpha1=0.8, alpha2=1.4), (0.01, 0.02, 0.04), 9.0),
}


@pytest.mark.parametrize("name", CASES)
def test_measured_error_tends_to_c_b0_to_the_fourth(name):
    params, amplitudes, k = CASES[name]
    coefficient = period_error_coefficient(params)
    errors = np.array([_relative_error(params, b) for b in amplitudes])
    ratios = errors / (coefficient * np.array(amplitudes) ** 4)
    print(name, "C =", coefficient, "ratios", ratios, "(ratio - 1) / b0^2", (ratios - 1) / np.array(amplitudes) ** 2)
    for b, ratio in zip(amplitudes, ratios):
        assert abs(ratio - 1.0) <= k * b**2
    slope = np.polyfit(np.log(amplitudes), np.log(np.abs(errors)), 1)[0]
    print(name, "slope", slope)
    assert slope == pytest.approx(4.0, abs=0.02)


def test_where_c_vanishes_the_error_is_of_order_b0_to_the_sixth():
    # lam = 1, alpha2 = 1: C = 0 at alpha1 = (150 - sqrt(2816)) / 266 (a root of the quadratic form
    # 133 a1^2 - 150 a1 a2 + 37 a2^2); between the roots C > 0. Measured: e / b0^6 = 0.1484,
    # 0.1480, 0.1465 at b0 = 0.02, 0.04, 0.08 (the b0^6 expansion: 0.14856), slope 5.9907.
    params = OscillatorParams(lam=1.0, alpha1=(150.0 - math.sqrt(2816.0)) / 266.0, alpha2=1.0)
    assert abs(period_error_coefficient(params)) < 1e-15
    amplitudes = np.array([0.02, 0.04, 0.08])
    errors = np.array([_relative_error(params, b) for b in amplitudes])
    slope = np.polyfit(np.log(amplitudes), np.log(np.abs(errors)), 1)[0]
    print("C = 0: e / b0^6", errors / amplitudes**6, "slope", slope)
    assert slope == pytest.approx(6.0, abs=0.05)


def test_how_well_c_b0_to_the_fourth_predicts_the_error_at_the_presets():
    # At the presets' own amplitudes the O(b0^4) term is no longer the whole error. Measured:
    #   fig2b (b0 = 0.5):  e = -0.7314 %, C b0^4 = -0.9558 %, e / (C b0^4) = 0.7652;
    #   fig2a (b0 = 0.1):  e = -8.452 %,  C b0^4 = -14.89 %,  e / (C b0^4) = 0.5676.
    # C b0^4 has the right sign and order of magnitude but overstates the error by 31 % at
    # fig2b and 76 % at fig2a: the small parameter of fig2a (alpha1 (lam b0)^2 = 0.51) is not small.
    measured = {}
    for name, expected in (("fig2b", 0.7652), ("fig2a", 0.5676)):
        case = PRESETS[name]
        b = case.initial.b0
        error = _relative_error(case.params, b)
        prediction = period_error_coefficient(case.params) * b**4
        measured[name] = (b, error, prediction, error / prediction)
        assert error / prediction == pytest.approx(expected, abs=1e-3)
    print("preset: (b0, e, C b0^4, e / (C b0^4))", measured)
