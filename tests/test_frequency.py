"""The frequency estimator (issue 10, "precise frequencies"): refined Fourier lines, then a joint
least-squares fit of their frequencies (`harness.compare.frequency`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.compare.frequency import estimate_frequency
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
