"""The MuJoCo error is the modelling error of a junction of mass mu, not numerical error.

Derivation (harness.systems.oscillator.exact): on the slow manifold the junction moves by z1(x), so a junction of
mass mu adds the kinetic energy mu (s xdot)^2 / 2, s = dz1/dx. The slow motion then has the
effective mass 1 + mu s(x)^2 and the period T_mu = T (1 + mu <s^2>/2 + O(mu^2)), <.> the time
average over a period. Its x error after n periods is that of a motion slowed by T_mu / T.
"""

import numpy as np
import pytest

from harness.systems.oscillator import exact
from harness.runs.api import run


def _run(preset: str, mu: float, periods: float = 8.0):
    return run(preset, periods=periods, mu=mu)


@pytest.mark.parametrize("preset", ["fig2a", "fig2b"])
def test_mujoco_x_error_matches_the_junction_inertia_prediction(preset):
    run = _run(preset, 1e-4)
    measured = run.comparison.metrics["mujoco"].errors["x"]
    # The prediction is first order in mu: measured relative differences 4.4e-5 (fig2a) and
    # 1.9e-4 (fig2b) at mu = 1e-4 (this test, printing them); 2e-3 is 10x the larger.
    assert measured == pytest.approx(run.details.mujoco_predicted_x_error, rel=2e-3)
    if preset == "fig2a":
        # The figure quoted in the issue: ~1.8e-3 of max|x| over 8 periods.
        assert measured / run.prepared.turning.x == pytest.approx(1.8e-3, rel=0.1)


def test_mujoco_error_is_linear_in_mu():
    mus = np.array([1e-2, 1e-3, 1e-4])
    errors = [_run("fig2a", mu).comparison.metrics["mujoco"].errors["x"] for mu in mus]
    slope = np.polyfit(np.log(mus), np.log(errors), 1)[0]
    # First order in mu (module docstring); the O(mu^2) term bends the line by ~mu <s^2> < 1 %
    # at the largest mu. Measured slope 0.99913 (this test, printing it).
    assert slope == pytest.approx(1.0, abs=1e-2)


def test_first_order_period_shift_is_half_the_mean_squared_junction_rate(preset_reference):
    # d(T_mu/T)/d(mu) at 0 from the quadrature equals <s^2>/2 computed independently.
    chain, turning = preset_reference.chain, preset_reference.turning
    mu = 1e-6
    shift = exact.junction_inertia_time_scale(chain, turning, mu=mu) - 1.0
    predicted = 0.5 * mu * exact.mean_junction_rate_squared(chain, turning)
    # Relative difference O(mu <s^2>) ~ 1e-6, plus the quadrature's 2e-14 / 1e-6 ~ 2e-8.
    assert shift == pytest.approx(predicted, rel=1e-5)


def test_mujoco_period_matches_the_adiabatic_period():
    run = _run("fig2a", 1e-3, periods=10)
    measured = run.comparison.metrics["mujoco"].period
    # T_mu is exact to first order; the O(mu^2) ~ 1e-6 remainder and RK4's phase error
    # (h^4 / 120 per unit time ~ 1e-9) bound the difference: measured 3.7e-8 (this test,
    # printing it).
    assert measured == pytest.approx(run.details.mujoco_predicted_period, rel=1e-6)
    assert abs(measured - run.prepared.exact_period) > 10 * abs(measured - run.details.mujoco_predicted_period)
