"""The IDA solution of the oscillator DAE against the exact linear solution and the invariants."""

from __future__ import annotations

import numpy as np
import pytest

from harness.solvers.reference.ida import consistent_initial_state, solve_oscillator_ida
from harness.systems.oscillator.params import OscillatorParams
from harness.core.springs import SeriesChain

# Ten periods of the linear oscillator (period 2 pi in tau); the hardening cases are a little
# faster, so this is slightly more than ten of their periods.
TEN_PERIODS = 20.0 * np.pi
T_EVAL = np.linspace(0.0, TEN_PERIODS, 2001)

FIG2A = (OscillatorParams(lam=8.0, alpha1=0.8, alpha2=1.4), 0.9)
FIG2B = (OscillatorParams(lam=0.1, alpha1=1.9, alpha2=1.4), 0.55)


def junction_residual(params: OscillatorParams, z1: np.ndarray, z2: np.ndarray) -> np.ndarray:
    return z1 * (1.0 + params.alpha1 * z1**2) - params.lam * z2 * (1.0 + params.alpha2 * z2**2)


def energy(params: OscillatorParams, z1: np.ndarray, z2: np.ndarray, v: np.ndarray) -> np.ndarray:
    lam = params.lam
    spring1 = z1**2 / 2.0 + params.alpha1 * z1**4 / 4.0
    spring2 = z2**2 / 2.0 + params.alpha2 * z2**4 / 4.0
    return v**2 / 2.0 + ((1.0 + lam) / lam) * spring1 + (1.0 + lam) * spring2


@pytest.mark.parametrize(("lam", "x0", "v0"), [(8.0, 0.9, 0.0), (0.1, 0.55, 0.3)])
def test_linear_case_matches_exact_solution(lam: float, x0: float, v0: float) -> None:
    params = OscillatorParams(lam=lam, alpha1=0.0, alpha2=0.0)
    trajectory = solve_oscillator_ida(params, x0=x0, v0=v0, t_eval=T_EVAL, rtol=1e-11).trajectory
    x_exact = x0 * np.cos(T_EVAL) + v0 * np.sin(T_EVAL)
    v_exact = -x0 * np.sin(T_EVAL) + v0 * np.cos(T_EVAL)
    z2_exact = x_exact / (1.0 + lam)
    # Measured at rtol = 1e-11 over ten periods: max error 2.3e-9 (lam = 8) and 1.0e-9
    # (lam = 0.1) in x, v, z1, z2; BDF's phase error grows linearly in time. 1e-8 is ~4x margin.
    tolerance = 1e-8
    for name, exact in (("x", x_exact), ("v", v_exact), ("z2", z2_exact), ("z1", lam * z2_exact)):
        np.testing.assert_allclose(trajectory[name], exact, rtol=0.0, atol=tolerance, err_msg=name)


@pytest.mark.parametrize("t_eval", [np.array([TEN_PERIODS]), np.array([1.0, 7.5]), np.linspace(2.0, 30.0, 9)])
def test_output_times_need_not_start_at_zero(t_eval: np.ndarray) -> None:
    # One- and two-point spans, and spans not starting at 0, take the padding path; the
    # integration still starts at tau = 0.
    params = OscillatorParams(lam=8.0, alpha1=0.0, alpha2=0.0)
    trajectory = solve_oscillator_ida(params, x0=0.9, v0=0.0, t_eval=t_eval).trajectory
    np.testing.assert_array_equal(trajectory.t, t_eval)
    # Same bound as the linear test (at most ten periods, default rtol = 1e-11): measured 2.2e-9,
    # 9.8e-11 and 5.6e-10 for these three spans (this test, printing the maxima).
    np.testing.assert_allclose(trajectory["x"], 0.9 * np.cos(t_eval), rtol=0.0, atol=1e-8)


@pytest.mark.parametrize(("params", "x0"), [FIG2A, FIG2B], ids=["fig2a", "fig2b"])
def test_consistent_initial_state(params: OscillatorParams, x0: float) -> None:
    v0 = 0.4
    y0, yp0 = consistent_initial_state(params, x0, v0)
    z2 = y0[2]
    # Round-off of O(1) forces after the Newton polish: measured 2.2e-16 (fig2a), 2.8e-17 (fig2b).
    assert abs(junction_residual(params, x0 - z2, z2)) <= 1e-14
    chain = SeriesChain.cubic(params.stiffnesses, params.alphas)
    step = 1e-5
    dz2_dx = (chain.split(x0 + step)[1][1] - chain.split(x0 - step)[1][1]) / (2.0 * step)
    # Central difference: truncation O(step^2) ~ 1e-10 times z2''' (O(1)), rounding 1e-16/step.
    assert yp0[2] == pytest.approx(dz2_dx * v0, abs=1e-9)
    assert yp0[0] == v0
    assert yp0[1] == pytest.approx(-(1.0 + params.lam) * z2 * (1.0 + params.alpha2 * z2**2), rel=1e-15)


@pytest.mark.parametrize(("params", "x0"), [FIG2A, FIG2B], ids=["fig2a", "fig2b"])
def test_junction_balance_holds_on_output(params: OscillatorParams, x0: float) -> None:
    # IDA meets the algebraic equation only to its Newton tolerance (a fraction of the error
    # weights), so the residual is ~rtol * |F|: measured 1.5e-11 (fig2a) and 6e-12 (fig2b) at
    # rtol = 1e-11, 1.8e-13 and 3.7e-14 at rtol = 1e-13. The 1e-12 bound needs rtol = 1e-13.
    trajectory = solve_oscillator_ida(params, x0=x0, v0=0.0, t_eval=T_EVAL, rtol=1e-13, atol=1e-15).trajectory
    assert np.max(np.abs(junction_residual(params, trajectory["z1"], trajectory["z2"]))) <= 1e-12
    # z1 = x - z2 is formed in floating point: x = z1 + z2 up to one rounding of |x| <= 1.
    np.testing.assert_allclose(trajectory["z1"] + trajectory["z2"], trajectory["x"], rtol=0.0, atol=2.3e-16)


@pytest.mark.parametrize(("params", "x0"), [FIG2A, FIG2B], ids=["fig2a", "fig2b"])
def test_energy_is_conserved_to_the_tolerance(params: OscillatorParams, x0: float) -> None:
    trajectory = solve_oscillator_ida(params, x0=x0, v0=0.0, t_eval=T_EVAL, rtol=1e-11).trajectory
    e = energy(params, trajectory["z1"], trajectory["z2"], trajectory["v"])
    # BDF is not symplectic: the energy drifts like the global error, a few hundred rtol after
    # ten periods (measured 3.3e-9 fig2a, 4.2e-9 fig2b, relative). 1e-8 = 1000 rtol, ~2.4x margin.
    assert np.max(np.abs(e - e[0])) / e[0] <= 1e-8


def test_nfev_counts_every_residual_call(monkeypatch: pytest.MonkeyPatch) -> None:
    import sksundae.ida

    calls = 0
    original = sksundae.ida.IDA

    def counting_ida(resfn, **options):
        def counted(t, y, yp, res):
            nonlocal calls
            calls += 1
            resfn(t, y, yp, res)

        return original(counted, **options)

    monkeypatch.setattr(sksundae.ida, "IDA", counting_ida)
    params, x0 = FIG2A
    result = solve_oscillator_ida(params, x0=x0, v0=0.0, t_eval=np.linspace(0.0, 2.0 * np.pi, 50))
    # Exact: with the analytic Jacobian no residual call escapes IDAGetNumResEvals.
    assert result.nfev == calls
    assert result.njev > 0


def test_ida_failure_raises_with_its_message() -> None:
    params, x0 = FIG2A
    # rtol far below the unit roundoff: IDA refuses the first step ("too much accuracy").
    with pytest.raises(RuntimeError, match="IDA failed at tau = 0.0: Could not satisfy demanded accuracy"):
        solve_oscillator_ida(params, x0=x0, v0=0.0, t_eval=T_EVAL, rtol=1e-30, atol=1e-32)


@pytest.mark.parametrize(
    "t_eval", [np.array([0.0]), np.array([-1.0, 1.0]), np.array([0.0, 2.0, 1.0]), np.zeros((2, 2))]
)
def test_bad_output_times_are_rejected(t_eval: np.ndarray) -> None:
    params, x0 = FIG2A
    with pytest.raises(ValueError, match="t_eval"):
        solve_oscillator_ida(params, x0=x0, v0=0.0, t_eval=t_eval)
