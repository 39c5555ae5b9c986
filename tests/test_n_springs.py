"""N springs in series with any laws (issue 11, part 2): the chain force, the turning points, the exact
period by quadrature and the reference, against closed forms and against each other.

Units: c_i in units of k_e, so a chain of linear laws with sum_i 1/c_i = 1 has frequency 1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.compare.frequency import estimate_frequency
from harness.core.errors import ParameterError
from harness.core.laws import FunctionSpring, LinearSpring, PolynomialSpring
from harness.core.springs import CubicSpring, SeriesChain, TurningPoint
from harness.solvers.reference.oscillator import solve_reference
from harness.systems.oscillator import exact

EPS = np.finfo(float).eps
ASYMMETRIC = (0.0, 1.0, 0.3, 1.0)  # f = z + 0.3 z^2 + z^3, increasing everywhere
FENE = ("harness.core.example_laws:fene", "harness.core.example_laws:fene_slope")

LINEAR_CHAINS = {
    "one spring": SeriesChain((1.0,), (LinearSpring(),)),
    "three mixed": SeriesChain((2.0, 4.0, 4.0), (LinearSpring(), PolynomialSpring((0.0, 1.0)), FunctionSpring.from_expression("z"))),
    "five polynomial": SeriesChain((5.0,) * 5, (PolynomialSpring((0.0, 1.0)),) * 5),
}


@pytest.mark.parametrize("name", LINEAR_CHAINS)
def test_linear_chains_of_any_length_recover_the_period_two_pi(name):
    chain = LINEAR_CHAINS[name]
    assert chain.linear_stiffness() == pytest.approx(1.0, rel=4 * EPS)
    turning = exact.turning_point(chain, x0=0.7, v0=0.2)
    assert turning.x == pytest.approx(math.hypot(0.7, 0.2), rel=4 * EPS)
    # Quadrature tolerance 2e-14 (exact._layer_integral); measured exactly 2 pi.
    assert exact.period(chain, turning) == pytest.approx(2.0 * math.pi, rel=1e-13)


def test_reference_of_a_linear_chain_through_the_general_path_is_the_harmonic_solution():
    # The expression law takes scipy's DOP853 with the bracketed-Newton inverse law.
    chain = LINEAR_CHAINS["three mixed"]
    reference = solve_reference(chain, x0=0.7, v0=0.2, t_end=4.0 * math.pi)
    t = np.linspace(0.0, 4.0 * math.pi, 401)
    x = reference.evaluate(t)["x"]
    # rtol = 1e-12 over two periods: measured 1.6e-15.
    assert np.max(np.abs(x - (0.7 * np.cos(t) + 0.2 * np.sin(t)))) < 1e-12


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8])
def test_n_equal_cubic_springs_have_the_closed_form_effective_law(n):
    # N springs of stiffness c = N, law z (1 + alpha z^2): each carries F = N f(z) and x = N z,
    # so F(x) = N f(x / N) = x (1 + alpha x^2 / N^2).
    alpha = 0.8
    chain = SeriesChain.cubic((float(n),) * n, (alpha,) * n)
    x = np.array([-40.0, -3.0, -0.5, 1e-6, 0.3, 2.0, 25.0])
    # Measured 8.9e-16 relative (the Newton solve stops at the round-off of summing N elongations).
    assert np.allclose(chain.force_at(x), x * (1.0 + alpha * x**2 / n**2), rtol=8 * EPS, atol=0.0)


def test_five_equal_cubic_springs_move_as_one_spring_of_alpha_over_25():
    five = SeriesChain.cubic((5.0,) * 5, (1.0,) * 5)
    one = SeriesChain.cubic((1.0,), (1.0 / 25.0,))
    t = np.linspace(0.0, 30.0, 301)
    a = solve_reference(five, x0=3.0, v0=0.0, t_end=30.0)
    b = solve_reference(one, x0=3.0, v0=0.0, t_end=30.0)
    assert a.exact_period == pytest.approx(b.exact_period, rel=1e-14)  # measured 3.3e-16
    # Same ODE up to the round-off of the chain sums: measured 7.5e-15 over ~5 periods.
    assert np.max(np.abs(a.evaluate(t)["x"] - b.evaluate(t)["x"])) < 1e-12


@pytest.mark.parametrize("form", ["polynomial", "expression"])
def test_two_cubic_springs_as_general_laws_give_the_cubic_reference(form):
    lam, alpha1, alpha2 = 0.5, 1.0, 2.0
    cubic = SeriesChain.paper(lam, alpha1, alpha2)
    if form == "polynomial":
        laws = tuple(PolynomialSpring((0.0, 1.0, 0.0, a)) for a in (alpha1, alpha2))
    else:
        laws = tuple(FunctionSpring.from_expression(f"z + {a!r}*z**3") for a in (alpha1, alpha2))
    general = SeriesChain(cubic.stiffnesses, laws)
    t = np.linspace(0.0, 20.0, 401)
    expected = solve_reference(cubic, x0=1.5, v0=0.0, t_end=20.0)  # the native fast path
    got = solve_reference(general, x0=1.5, v0=0.0, t_end=20.0)  # scipy, inverse law by Newton
    assert got.exact_period == pytest.approx(expected.exact_period, rel=1e-14)
    a, b = expected.evaluate(t), got.evaluate(t)
    # Measured 3.3e-15 (polynomial) and 1.3e-14 (expression) over ~4 periods.
    for signal in ("x", "v", "z1", "z2", "energy"):
        assert np.max(np.abs(a[signal] - b[signal])) <= 1e-12, signal


def test_a_soft_spring_is_refused_beyond_its_monotone_range_with_the_bound():
    # Spring 1 softens (alpha = -0.5, increasing for |z| < 1/sqrt(1.5)); spring 2 hardens.
    chain = SeriesChain((2.0, 2.0), (CubicSpring(-0.5), CubicSpring(0.2)))
    lower, upper = chain.range_ends()
    assert upper.spring == 0 and upper.elongation == pytest.approx(1.0 / math.sqrt(1.5), rel=4 * EPS)
    assert lower.displacement == -upper.displacement
    turning = exact.turning_point(chain, x0=0.9 * upper.displacement, v0=0.0)
    assert turning.x == pytest.approx(0.9 * upper.displacement, rel=1e-14)
    with pytest.raises(ParameterError, match=rf"x must be < {upper.displacement:.17g}, where spring 1 \(cubic\(alpha=-0.5\)\)"):
        exact.turning_point(chain, x0=1.01 * upper.displacement, v0=0.0)
    with pytest.raises(ParameterError, match=rf"the energy must be < {upper.potential:.17g}, .* spring 1 .* z = 0.8164965809"):
        solve_reference(chain, x0=0.0, v0=1.01 * math.sqrt(2.0 * upper.potential), t_end=1.0)


def test_a_soft_spring_within_its_range_conserves_energy_in_the_reference():
    chain = SeriesChain((2.0, 2.0), (CubicSpring(-0.5), CubicSpring(0.2)))
    reference = solve_reference(chain, x0=1.2, v0=0.0, t_end=30.0)
    energy = reference.evaluate(np.linspace(0.0, 30.0, 301))["energy"]
    # rtol = 1e-12 DOP853: measured 4.7e-14 relative drift over ~5 periods.
    assert np.max(np.abs(energy / reference.turning.energy - 1.0)) < 1e-12


def test_asymmetric_motion_turns_at_two_forces_of_equal_energy():
    chain = SeriesChain((2.0, 2.0), (PolynomialSpring(ASYMMETRIC), LinearSpring()))
    turning = exact.turning_point(chain, x0=1.0, v0=0.3)
    assert turning.lower is not None and turning.lower.force < 0.0 < turning.force
    for point in (turning, turning.lower):
        assert chain.potential(point.elongations) == pytest.approx(turning.energy, rel=4 * EPS)
    # The quadratic term stiffens extension and softens compression: x_min is farther out.
    assert -turning.x_min > turning.x


@pytest.mark.parametrize("junction_mass", [0.0, 0.01])
def test_asymmetric_period_formula_gives_the_quarter_period_one_for_odd_laws(junction_mass):
    chain = SeriesChain.paper(0.3, 2.0, 0.5)
    turning = exact.turning_point(chain, x0=2.5, v0=0.4)
    mirrored = TurningPoint(
        turning.energy, turning.force, turning.elongations, lower=TurningPoint(turning.energy, -turning.force, tuple(-z for z in turning.elongations))
    )
    # Two quadratures of the same integral at epsrel 2e-14; the integrands agree to 1 ulp and the
    # periods were measured equal to the last bit.
    symmetric = exact.period(chain, turning, junction_mass=junction_mass)
    assert exact.period(chain, mirrored, junction_mass=junction_mass) == pytest.approx(symmetric, rel=1e-14)
    assert exact.mean_junction_rate_squared(chain, mirrored) == pytest.approx(exact.mean_junction_rate_squared(chain, turning), rel=1e-14)


@pytest.mark.parametrize(
    "chain",
    [
        SeriesChain((1.0,), (PolynomialSpring(ASYMMETRIC),)),
        SeriesChain((2.0, 2.0), (PolynomialSpring(ASYMMETRIC), LinearSpring())),
    ],
    ids=["one spring", "with a linear spring"],
)
def test_exact_period_of_an_asymmetric_law_is_the_reference_measured_period(chain):
    reference = solve_reference(chain, x0=1.0, v0=0.0, t_end=31.0 * 6.1)
    period = reference.exact_period
    t = np.linspace(0.0, 30.0 * period, 30 * 256 + 1)
    estimate = estimate_frequency(t, reference.evaluate(t)["x"])
    # Measured 1.1e-10 and 2.3e-11 relative over 30 periods (fit uncertainty 1.6e-9, 4.2e-10).
    assert estimate.period == pytest.approx(period, rel=1e-9)


def test_a_chain_with_a_user_law_by_import_path_keeps_its_period():
    # Three FENE springs (finite extension 2 each, so |x| < 6) in series with c = 3 each.
    fene = FunctionSpring.from_import_path(*FENE)
    chain = SeriesChain((3.0,) * 3, (fene,) * 3)
    lower, upper = chain.range_ends()
    assert upper.displacement == pytest.approx(6.0, rel=4 * EPS) and lower.displacement == -upper.displacement
    reference = solve_reference(chain, x0=3.0, v0=0.0, t_end=5.0 * 5.0)
    t = np.linspace(0.0, 25.0, 251)
    energy = reference.evaluate(t)["energy"]
    # Measured 2e-14 relative energy drift.
    assert np.max(np.abs(energy / reference.turning.energy - 1.0)) < 1e-12
    # It equals one FENE law of extension 6: F = 3 f(x/3) = x / (1 - (x/6)^2). The closed form's own
    # round-off grows as 1 / (1 - (x/6)^2) towards the pole: measured 1.4 eps times that.
    x = np.array([-5.0, -1.0, 0.5, 4.0, 5.9])
    closed = x / (1.0 - (x / 6.0) ** 2)
    assert np.all(np.abs(chain.force_at(x) / closed - 1.0) * (1.0 - (x / 6.0) ** 2) <= 4 * EPS)


def test_a_linear_spring_rides_the_native_path_as_the_cubic_law_at_alpha_zero():
    # Telli & Kopmaz's linear + cubic pair: LinearSpring is CubicSpring(0) operation by operation,
    # so the native DOP853 takes it and every sample is bit for bit the alpha = 0 chain's.
    stiffnesses = (3.0, 1.5)
    linear = solve_reference(SeriesChain(stiffnesses, (LinearSpring(), CubicSpring(0.8))), x0=2.0, v0=0.0, t_end=20.0)
    cubic = solve_reference(SeriesChain.cubic(stiffnesses, (0.0, 0.8)), x0=2.0, v0=0.0, t_end=20.0)
    t = np.linspace(0.0, 20.0, 201)
    assert linear.nfev == cubic.nfev and linear.exact_period == cubic.exact_period
    a, b = linear.evaluate(t), cubic.evaluate(t)
    assert all(np.array_equal(a[signal], b[signal]) for signal in ("x", "v", "z1", "z2", "energy"))
