"""The frequency estimator (issue 10, "precise frequencies"): refined Fourier lines, then a joint
least-squares fit of their frequencies (`harness.compare.frequency`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.compare.frequency import estimate_frequency, estimate_fundamentals, naff_lines
from harness.compare.metrics import longitudinal_and_swing_periods, run_mean, upward_crossings
from harness.solvers.msm.pendulum import initial_state as pendulum_initial_state
from harness.solvers.reference.pendulum import solve_pendulum_reference
from harness.systems.pendulum.equations import linear_periods
from harness.systems.pendulum.params import PRESETS as PENDULUM_PRESETS
from harness.solvers.msm.oscillator import initial_state
from harness.solvers.reference.oscillator import solve_reference
from harness.systems.oscillator import exact
from harness.systems.oscillator.params import PRESETS

RUN = 10 * 2 * math.pi  # 10 periods of a line near 1
T = np.linspace(0.0, RUN, 2001)
BIN = 2 * math.pi / RUN
W1 = 1.0 + 1e-3 * math.sqrt(2.0)  # not on an FFT bin


def test_a_two_line_signal_three_bins_apart_gives_its_stronger_line_to_1e_6():
    y = np.cos(W1 * T + 0.3) + 0.4 * np.cos((W1 + 3 * BIN) * T + 1.1)
    estimate = estimate_frequency(T, y)
    # The goal is 1e-6 relative; measured 0 (below round-off), with 6 lines fitted.
    assert abs(estimate.frequency - W1) <= 1e-6 * W1
    assert estimate.amplitude == pytest.approx(1.0, rel=1e-9)
    assert estimate.uncertainty <= 1e-12 * W1


@pytest.mark.parametrize("preset", ["fig2a", "fig2b"])
def test_the_reference_trajectory_gives_the_exact_period(preset):
    case = PRESETS[preset]
    chain, state = case.params.chain, initial_state(case.params, case.initial)
    period = exact.period(chain, exact.turning_point(chain, x0=state.z0, v0=state.v0))
    reference = solve_reference(chain, x0=state.z0, v0=state.v0, t_end=10 * period)
    t = np.linspace(0.0, 10 * period, 2001)
    estimate = estimate_frequency(t, reference.evaluate(t)["x"])
    # Goal 1e-6 relative over 10 periods; measured 2.3e-10 (fig2a) and 3.1e-11 (fig2b).
    assert estimate.period == pytest.approx(period, rel=1e-6)
    assert abs(estimate.period - period) <= 10 * estimate.period_uncertainty + 1e-9 * period


def test_the_uncertainty_measures_the_error_of_a_noisy_line():
    rng = np.random.default_rng(7)
    errors, uncertainties = [], []
    for _ in range(10):
        estimate = estimate_frequency(T, np.cos(W1 * T + 0.3) + 1e-3 * rng.standard_normal(T.size))
        errors.append(estimate.frequency - W1)
        uncertainties.append(estimate.uncertainty)
    # The fit's standard error against the scatter of 10 noisy estimates: the same order
    # (a factor 3 allows for a spread estimated from 10 samples; measured 1.62e-6 against 1.74e-6).
    assert np.std(errors) == pytest.approx(np.median(uncertainties), rel=2.0)
    assert np.std(errors) > 0.0


def test_a_grid_that_is_not_uniform_is_refused():
    with pytest.raises(ValueError, match="uniform grid"):
        estimate_frequency(np.sort(np.random.default_rng(0).uniform(0, 10, 100)), np.zeros(100))


# --- the fundamentals of a quasi-periodic motion (estimate_fundamentals) ---------------------


def _quasi_periodic(t, w1, w2):
    """Two signals with lines at combinations of w1 and w2 up to order 3, as the pendulum's z, phi."""
    z = np.cos(w1 * t + 0.2) + 0.1 * np.cos(2 * w2 * t) + 0.02 * np.cos((w1 + 2 * w2) * t + 0.4)
    phi = np.cos(w2 * t - 0.3) + 0.05 * np.cos((w1 - w2) * t + 1.0) + 0.01 * np.cos(3 * w2 * t)
    return z, phi


def test_two_fundamentals_are_recovered_from_their_combination_lines():
    w1, w2 = 1.0 + 1e-3 * math.sqrt(2.0), 0.66 + 1e-3 * math.sqrt(3.0)  # resonances >= 3.2 bins off
    estimate = estimate_fundamentals(T, _quasi_periodic(T, w1, w2), [w1 * (1 + 1e-3), w2 * (1 - 1e-3)])
    # Every line is modelled: round-off (measured 1e-15 relative); the goal is 1e-6.
    assert estimate.frequencies == pytest.approx((w1, w2), rel=1e-12)
    assert estimate.resolved
    assert max(estimate.uncertainties) < 1e-12


def test_near_the_one_to_two_resonance_the_lines_are_flagged_unresolved():
    w2 = 0.5 + 1e-3 * math.sqrt(2.0)
    w1 = 2 * w2 + 0.5 * BIN  # w1 - 2 w2 half a bin: the lines of w1 and 2 w2 overlap
    estimate = estimate_fundamentals(T, _quasi_periodic(T, w1, w2), [w1, w2])
    assert not estimate.resolved
    assert estimate.closest_resonance == pytest.approx(0.5 * BIN, rel=1e-3)


# --- the pendulum's periods (issue 10: T_z was the mean crossing interval) --------------------


@pytest.fixture(scope="module")
def fig6_reference():
    case = PENDULUM_PRESETS["fig6"]
    state = pendulum_initial_state(case.params, case.initial)
    return case.params, state, solve_pendulum_reference(case.params, state, t_end=10 * 2 * math.pi / case.params.w)


def test_pendulum_t_z_of_the_estimator_lies_within_the_crossing_method_own_error(fig6_reference):
    params, _, reference = fig6_reference
    measured = longitudinal_and_swing_periods(reference, linear_periods(params.chain, params.w))["z"]
    crossings = upward_crossings(reference, "z", level=run_mean(reference, "z"))
    intervals = np.diff(crossings)
    # The mean interval (t_last - t_first) / (N - 1) is off by the two end crossings' shifts,
    # each at most the spread of single intervals: measured |difference| 2.0e-2, bound 3.4e-2.
    own_error = (intervals.max() - intervals.min()) / (crossings.size - 1)
    assert measured.crossings == (crossings[-1] - crossings[0]) / (crossings.size - 1)
    assert abs(measured.value - measured.crossings) <= own_error
    # ... and that error is the issue's: 3.3e-3 relative at Fig. 6 over 10 swings.
    assert abs(measured.value - measured.crossings) > 2e-3 * measured.value


def test_pendulum_t_z_at_fig6_is_right_to_1e_6_against_a_longer_refined_fourier_measure(fig6_reference):
    params, state, reference = fig6_reference
    measured = longitudinal_and_swing_periods(reference, linear_periods(params.chain, params.w))["z"]
    # Independent: the windowed (Hann^2) Fourier peak alone, no least squares, over 40 swings;
    # measured 2.8e-8 from a 320-swing fit of both fundamentals.
    longer = solve_pendulum_reference(params, state, t_end=40 * 2 * math.pi / params.w)
    t = np.linspace(0.0, longer.t_end, int(longer.t_end * 8) + 1)
    truth = 2 * math.pi / naff_lines(t, longer.evaluate(t)["z"])[0]
    # The goal is 1e-6 relative over 10 periods; measured 4.2e-7.
    assert measured.value == pytest.approx(truth, rel=1e-6)
    assert measured.resolved
    # The uncertainty covers the error (it is the two-window spread here, 1.4e-5 relative).
    assert abs(measured.value - truth) <= measured.uncertainty
