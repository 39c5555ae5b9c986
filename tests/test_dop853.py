"""The compiled DOP853 (harness.solvers.reference.dop853) against scipy's solve_ivp(method="DOP853")."""

import math

import numpy as np
import pytest
from scipy import integrate

from harness.solvers.reference import dop853
from harness.systems.oscillator import exact
from harness.solvers.reference.oscillator import MIN_STEPS_PER_PERIOD, ReferenceSolution
from harness.core.springs import SeriesChain

RTOL = 1e-12

# (lam, alphas, x0): the brief's two cubic cases and a linear one.
CASES = {
    "lam8": (8.0, (0.8, 1.4), 0.614),
    "lam0.1": (0.1, (1.9, 1.4), 0.568),
    "linear": (8.0, (0.0, 0.0), 0.614),
}


def _chain(lam, alphas):
    return SeriesChain.cubic(((1 + lam) / lam, 1 + lam), alphas)


def _scipy_rhs(chain):
    """The plain-Python right-hand side of harness.solvers.reference.oscillator.solve_reference."""

    def rhs(_t, y):
        force = float(y[0])
        return [y[1] / chain.compliance(chain.elongations(force)), -force]

    return rhs


def _both(chain, f0, t_end, rtol, atol, max_step):
    ref = integrate.solve_ivp(
        _scipy_rhs(chain),
        (0.0, t_end),
        [f0, 0.0],
        method="DOP853",
        rtol=rtol,
        atol=atol,
        max_step=max_step,
        dense_output=True,
    )
    assert ref.success
    alphas = np.array([s.alpha for s in chain.springs])
    fast = dop853.solve_cubic_chain(np.array(chain.stiffnesses), alphas, (f0, 0.0), t_end, rtol, atol, max_step)
    return ref, fast


def _assert_close(ref, fast, t_end):
    assert fast.n_steps == len(ref.t) - 1
    assert fast.nfev == ref.nfev
    # The port sums the stages left to right, scipy through numpy's BLAS, whose order depends on
    # the CPU: the two round differently by ~1e-16 per step. Over the ~400 steps of these runs
    # (386 measured) that stays under 1e-13 relative in the step times and 1e-12 absolute in the
    # O(1) states. Measured on an AMD EPYC (AVX2; this test, printing the maxima): step times equal, states
    # within 1.9e-15 (lam8), 5.6e-16 (lam0.1), 5.0e-16 (linear): the step cap sets these steps.
    np.testing.assert_allclose(fast.ts, ref.t, rtol=1e-13, atol=0.0)
    np.testing.assert_allclose(fast.y_old, ref.y.T[:-1], rtol=0.0, atol=1e-12)
    t = np.linspace(0.0, t_end, 2001)
    np.testing.assert_allclose(fast(t), ref.sol(t), rtol=0.0, atol=1e-12)
    # At the step boundaries the segment choice (side="left") matters for the interpolant used.
    np.testing.assert_allclose(fast(ref.t), ref.sol(ref.t), rtol=0.0, atol=1e-12)
    # Scalar call has the shape of OdeSolution's scalar call.
    assert fast(0.5 * t_end).shape == (2,)
    np.testing.assert_allclose(fast(0.5 * t_end), ref.sol(0.5 * t_end), rtol=0.0, atol=1e-12)


@pytest.mark.parametrize("name", list(CASES))
def test_matches_scipy_dop853_with_step_cap(name):
    lam, alphas, x0 = CASES[name]
    chain = _chain(lam, alphas)
    turning = exact.turning_point(chain, x0=x0, v0=0.0)
    period = exact.period(chain, turning)
    t_end = 3 * period
    ref, fast = _both(
        chain, chain.force_at(x0), t_end, RTOL, RTOL * turning.force, period / MIN_STEPS_PER_PERIOD
    )
    _assert_close(ref, fast, t_end)


@pytest.mark.parametrize(("name", "x0", "rtol"), [("lam8", 3.0, 1e-6), ("lam0.1", 2.0, 1e-4)])
def test_takes_the_step_count_of_scipy_dop853_with_rejected_steps(name, x0, rtol):
    # No step cap and loose tolerances at large amplitude: the controller then rejects steps
    # (about a third of the attempts), so the rejection logic is compared too. An accept/reject
    # decision is discontinuous in the error norm, and the port's sums round differently from
    # numpy's BLAS, so the step sequences may part: the accepted steps are compared in number.
    # Measured (this machine): 124 vs scipy's 123 (lam8) and 68 vs 67 (lam0.1), 0.8 % and 1.5 %;
    # 2 % bounds one step more or fewer in either run.
    lam, alphas, _ = CASES[name]
    chain = _chain(lam, alphas)
    f0 = chain.force_at(x0)
    ref, fast = _both(chain, f0, 30.0, rtol, rtol * f0, np.inf)
    for solution, steps in (("scipy", len(ref.t) - 1), ("port", fast.n_steps)):
        nfev = ref.nfev if solution == "scipy" else fast.nfev
        accepted_cost = 15 * steps + 2  # 12 + 3 dense stages per step, 2 initial calls
        assert nfev > accepted_cost + 12 * 10, f"{solution}: case no longer exercises rejected steps"
    assert abs(fast.n_steps - (len(ref.t) - 1)) <= 0.02 * (len(ref.t) - 1)
    assert fast.t_max == 30.0


def test_linear_force_is_the_cosine():
    # alpha = 0: X'(F) = sum 1/c_i = 1 for these c, so F = x = x0 cos(tau).
    lam, alphas, x0 = CASES["linear"]
    chain = _chain(lam, alphas)
    t_end = 10 * 2 * math.pi
    fast = dop853.solve_cubic_chain(
        np.array(chain.stiffnesses), np.zeros(2), (chain.force_at(x0), 0.0), t_end, RTOL, RTOL * x0,
        2 * math.pi / MIN_STEPS_PER_PERIOD,
    )
    t = np.linspace(0.0, t_end, 2001)
    force, v = fast(t)
    # Global error of DOP853 at rtol 1e-12 with the step cap over 10 periods: measured 2.2e-15
    # (F) and 2.3e-15 (v) (this test, printing the maxima); 3e-14 is ~13x.
    np.testing.assert_allclose(force, x0 * np.cos(t), rtol=0.0, atol=3e-14)
    np.testing.assert_allclose(v, -x0 * np.sin(t), rtol=0.0, atol=3e-14)


def test_replaces_scipy_dense_output_in_reference_solution():
    lam, alphas, x0 = CASES["lam8"]
    chain = _chain(lam, alphas)
    turning = exact.turning_point(chain, x0=x0, v0=0.0)
    period = exact.period(chain, turning)
    fast = dop853.solve_chain(
        chain, (chain.force_at(x0), 0.0), 2 * period, rtol=RTOL, atol=RTOL * turning.force,
        max_step=period / MIN_STEPS_PER_PERIOD,
    )
    solution = ReferenceSolution(chain, turning, period, 2 * period, fast.nfev, fast)
    trajectory = solution.evaluate(np.linspace(0.0, 2 * period, 101))
    # Energy is conserved by the motion; DOP853 at rtol 1e-12 holds it to a measured 2.5e-15
    # relative over these two periods (this test, printing it); 3e-14 is 12x.
    assert np.max(np.abs(trajectory.signals["energy"] - turning.energy)) <= 3e-14 * turning.energy
    # The junction balance holds by construction (F is the coordinate): round-off only, a few
    # ulps of the O(1) forces (measured 3.3e-16).
    assert np.max(solution.junction_residual(np.linspace(0.0, 2 * period, 101))) <= 1e-14


def test_step_size_underflow_raises():
    # Huge F and v overflow the stages to inf/nan; the controller shrinks the step below 10 ulp of
    # tau, which scipy reports as a failure too, after the same number of evaluations.
    chain = SeriesChain.cubic((1.0, 1.0), (1e6, 1e6))
    with np.errstate(all="ignore"):
        ref = integrate.solve_ivp(
            _scipy_rhs(chain), (0.0, 1.0), [1e300, 1e300], method="DOP853", rtol=1e-12, atol=0.0
        )
    assert ref.status == -1
    with pytest.raises(RuntimeError, match=rf"step size.*nfev = {ref.nfev}$"):
        dop853.solve_cubic_chain(np.ones(2), np.full(2, 1e6), (1e300, 1e300), 1.0, 1e-12, 0.0, np.inf)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"t_end": 0.0},
        {"t_end": -1.0},
        {"max_step": 0.0},
        {"atol": -1.0},
        {"y0": (np.nan, 0.0)},
        {"c": np.array([1.0])},
        {"alpha": np.array([-1.0, 0.0])},
    ],
)
def test_bad_input_is_rejected(kwargs):
    args = {"c": np.ones(2), "alpha": np.zeros(2), "y0": (1.0, 0.0), "t_end": 1.0, "rtol": 1e-6, "atol": 1e-9,
            "max_step": 0.1}
    args.update(kwargs)
    with pytest.raises(ValueError):
        dop853.solve_cubic_chain(**args)
