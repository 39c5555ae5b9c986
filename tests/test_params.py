"""Parameters: the exact physical <-> dimensionless map (ERRATA item 1 checked numerically)."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from harness.systems.oscillator import exact
from harness.solvers.mujoco.options import MujocoOptions
from harness.solvers.mujoco.oscillator import oscillator_job
from harness.systems.oscillator.params import OscillatorParams, PhysicalOscillatorParams, Scales
from harness.solvers.reference.oscillator import solve_reference
from harness.core.schema import build_case
from harness.systems.oscillator.params import SCHEMA

positive = st.floats(1e-3, 1e3)


@given(positive, positive, positive, st.floats(0, 10), st.floats(0, 10), positive, positive)
def test_physical_to_dimensionless_and_back_is_exact(m, k1, k2, big_lambda1, big_lambda2, l10, l20):
    physical = PhysicalOscillatorParams(m, k1, k2, big_lambda1, big_lambda2, l10, l20)
    back = physical.to_dimensionless().to_physical(physical.scales)
    length = l10 + l20
    for name in ("m", "k1", "k2", "Lambda1", "Lambda2", "L10", "L20"):
        # A handful of roundings each way; L20 = (1 - L10/L) L amplifies them by L / L_i.
        condition = length / getattr(physical, name) if name in ("L10", "L20") else 1.0
        assert getattr(back, name) == pytest.approx(getattr(physical, name), rel=1e-14 * condition, abs=1e-300)


def test_time_scale_is_sqrt_of_series_stiffness_over_mass():
    # ERRATA item 1: omega = sqrt(k_e/m), k_e = k1 k2 / (k1 + k2), and v0 = V0 / (L omega).
    # Simulate a physical system in SI units in MuJoCo and compare, in tau = omega t, with the
    # dimensionless reference: any other time scale would put the periods apart by O(1).
    physical = PhysicalOscillatorParams(m=2.5, k1=3.0, k2=7.0, Lambda1=2.0, Lambda2=5.0, L10=0.15, L20=0.25)
    params, scales = physical.to_dimensionless(), physical.scales
    assert scales.omega == pytest.approx(math.sqrt(3.0 * 7.0 / 10.0 / 2.5), rel=1e-15)
    x0, v0 = 0.3, 0.2
    chain = params.chain
    period = exact.period(chain, exact.turning_point(chain, x0=x0, v0=v0))
    reference = solve_reference(chain, x0=x0, v0=v0, t_end=2 * period)
    mujoco = oscillator_job(physical, x0=x0, v0=v0, t_end=2 * period, options=MujocoOptions(mu=1e-4)).run()
    t = mujoco.samples.t
    # Junction-inertia error over 2 periods at mu = 1e-4: ~2 pi * 2 * mu <s^2>/2 * A ~ 1e-4.
    assert np.max(np.abs(mujoco.samples["x"] - reference.evaluate(t)["x"])) < 5e-4


def test_physical_set_edits_the_physical_form_of_the_preset():
    scaled = build_case("fig2a", {"k1": 2.0}, SCHEMA)
    base = build_case("fig2a", {}, SCHEMA).physical
    assert scaled.physical.k1 == pytest.approx(2.0, rel=1e-15)
    assert scaled.physical.k2 == pytest.approx(base.k2, rel=1e-15)
    assert scaled.case.params.lam == pytest.approx(base.k2 / 2.0, rel=1e-15)


def test_physical_initial_state_is_scaled_by_length_and_omega():
    scaled = build_case("fig2b", {"Z0": 0.5, "V0": 0.25}, SCHEMA)
    omega = Scales().omega
    assert scaled.case.initial.z0 == 0.5 and scaled.case.initial.v0 == 0.25 / omega
    assert OscillatorParams(1.0, 0.0, 0.0).stiffnesses == (2.0, 2.0)
