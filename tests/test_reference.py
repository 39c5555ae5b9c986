"""The reference integrator of the DAE (5)-(6) against exact results and against IDA."""

import itertools
import math

import numpy as np
import pytest

from harness.systems.oscillator import exact
from harness.solvers.reference.ida import solve_oscillator_ida
from harness.compare.metrics import mode_period
from harness.systems.oscillator.params import OscillatorParams
from harness.solvers.reference.oscillator import solve_reference

GRID = list(itertools.product((0.0, 0.8, 1.9), (0.0, 1.4), (0.1, 1.0, 8.0), (0.05, 0.3)))


def _reference(params, x0, v0=0.0, periods=10):
    chain = params.chain
    period = exact.period(chain, exact.turning_point(chain, x0=x0, v0=v0))
    return solve_reference(chain, x0=x0, v0=v0, t_end=periods * period)


@pytest.mark.parametrize(("alpha1", "alpha2", "lam", "b0"), GRID)
def test_measured_period_equals_quadrature_period(alpha1, alpha2, lam, b0):
    # b0 sets the amplitude of z2 as in (30): x0 = b0 (1 + lam).
    solution = _reference(OscillatorParams(lam, alpha1, alpha2), x0=b0 * (1 + lam))
    measured = mode_period(solution, period=solution.exact_period)
    # DOP853 at rtol 1e-12: measured at most 1.6e-12 relative over GRID, by the estimator and by
    # the crossings alike (this test, printing the ratios); 2e-11 is ~13x that.
    assert abs(measured.value - solution.exact_period) <= 2e-11 * solution.exact_period
    assert abs(measured.crossings - solution.exact_period) <= 2e-11 * solution.exact_period


def test_linear_springs_give_the_harmonic_solution_exactly():
    params = OscillatorParams(lam=2.0, alpha1=0.0, alpha2=0.0)
    solution = _reference(params, x0=0.3, v0=0.4)
    assert solution.exact_period == pytest.approx(2 * math.pi, rel=1e-14)
    t = np.linspace(0, solution.t_end, 5001)
    x = 0.3 * np.cos(t) + 0.4 * np.sin(t)
    trajectory = solution.evaluate(t)
    # Global error of DOP853 at rtol 1e-12 (with the step cap) over 10 periods: measured 2.4e-15
    # in x and 7.9e-16 in z2 (this test, printing the maxima); 3e-14 is ~12x.
    assert np.max(np.abs(trajectory["x"] - x)) <= 3e-14
    assert np.max(np.abs(trajectory["z2"] - x / 3.0)) <= 3e-14


@pytest.mark.parametrize("x0", [0.55, 0.9, 3.0])
def test_energy_is_conserved_and_the_junction_balanced(x0):
    # x0 = 3 is far into the cubic regime, where an uncapped step was seen to jump across the
    # region where the cubic terms switch on (energy jumps ~1e-9 per period).
    solution = _reference(OscillatorParams(lam=8.0, alpha1=0.8, alpha2=1.4), x0=x0)
    t = np.linspace(0, solution.t_end, 20001)
    energy = solution.evaluate(t)["energy"]
    # Measured (this test, printing the maxima) |E - E0| / E0 = 8.3e-15, 9.1e-15, 6.3e-13 at
    # x0 = 0.55, 0.9, 3 (E0 = 0.16, 0.49, 12.1); 5e-12 is 8x the largest. The balance holds by
    # construction (F is the coordinate): round-off, measured at most 1.8e-14 (x0 = 3); 2e-13 is 11x.
    assert np.max(np.abs(energy - solution.turning.energy)) <= 5e-12 * solution.turning.energy
    assert np.max(solution.junction_residual(t)) <= 2e-13


@pytest.mark.parametrize(("lam", "alpha1", "alpha2", "x0"), [(8.0, 0.8, 1.4, 0.614), (0.1, 1.9, 1.4, 0.568)])
def test_reference_agrees_with_sundials_ida_over_ten_periods(lam, alpha1, alpha2, x0):
    params = OscillatorParams(lam, alpha1, alpha2)
    solution = _reference(params, x0=x0)
    t = np.linspace(0, solution.t_end, 2001)
    # IDA (BDF) at rtol 1e-13 carries the larger error: measured max differences (this test,
    # printing them) 2.4e-11 (lam = 8, v) and 8.8e-11 (lam = 0.1, v); 1e-9 is 11x the larger.
    ida = solve_oscillator_ida(params, x0=x0, v0=0.0, t_eval=t, rtol=1e-13, atol=1e-15).trajectory
    ours = solution.evaluate(t)
    for name in ("x", "z1", "z2", "v"):
        assert np.max(np.abs(ours[name] - ida[name])) <= 1e-9, name


def test_quadrature_period_tends_to_two_pi_with_the_lindstedt_correction():
    # Small amplitude: x'' + x + beta x^3 ~ 0 with beta = (alpha2 + alpha1 lam^3)/(1+lam)^3,
    # so T = 2 pi (1 - 3 beta A^2 / 8 + O(A^4)).
    lam, alpha1, alpha2 = 1.0, 0.8, 1.4
    chain = OscillatorParams(lam, alpha1, alpha2).chain
    beta = (alpha2 + alpha1 * lam**3) / (1 + lam) ** 3
    for amplitude in (1e-2, 2e-2):
        turning = exact.turning_point(chain, x0=amplitude, v0=0.0)
        lindstedt = 2 * math.pi * (1 - 3 * beta * amplitude**2 / 8)
        # The neglected term is O(A^4): measured (T - T_lindstedt) / (2 pi beta^2 A^4) = 0.292 at
        # both amplitudes (this test, printing the ratio), the A^4 coefficient; 0.5 bounds it.
        assert abs(exact.period(chain, turning) - lindstedt) <= 0.5 * 2 * math.pi * beta**2 * amplitude**4


def test_native_fast_path_reproduces_the_scipy_path(preset_reference):
    chain, state_force = preset_reference.chain, preset_reference.evaluate([0.0])
    x0, v0 = float(state_force["x"][0]), float(state_force["v"][0])
    slow = solve_reference(chain, x0=x0, v0=v0, t_end=preset_reference.t_end, native=False)
    t = np.linspace(0, preset_reference.t_end, 4001)
    fast_x, slow_x = preset_reference.evaluate(t)["x"], slow.evaluate(t)["x"]
    # The port follows scipy's DOP853 step for step (tests/test_dop853.py); only the summation
    # order of the stages may differ from numpy's BLAS: at worst an ulp (2.2e-16 of |x| <= 1) per
    # step over the ~1600 steps (nfev 19217, 12 per step), 3.5e-13, which 1e-12 covers 3x.
    # Measured here 0 (fig2a) and 1.3e-15 (fig2b).
    assert preset_reference.nfev == slow.nfev
    assert np.max(np.abs(fast_x - slow_x)) <= 1e-12
