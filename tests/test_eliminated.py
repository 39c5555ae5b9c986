"""The junction eliminated inside the passive callback: the massless DAE (5)-(6) in MuJoCo, x'' = -F(x).

The callback solves the junction balance (6), f1(z1) = f2(x - z1), at every call; the model then
has no fast mode and its only error is RK4's, of order 4 in the step (harness.solvers.mujoco.eliminated).
"""

import functools
import math

import mpmath
import mujoco
import numpy as np
import pytest
from callback_checks import assert_nothing_installed

from harness.compare.comparison import compare
from harness.core.case import Scales
from harness.core.errors import OptionError
from harness.core.springs import SeriesChain
from harness.runs.api import prepare
from harness.solvers.mujoco import callback, eliminated
from harness.solvers.mujoco.engine import STEP_PROGRESS
from harness.solvers.reference.oscillator import solve_reference
from harness.studies.advise import motion_of
from harness.studies.tiny_mass_variants import eliminated_source
from harness.systems.oscillator.params import OscillatorParams
from harness.systems.oscillator.system import OSCILLATOR

EPS = np.finfo(float).eps


@functools.cache
def _prepared(preset: str):
    return prepare(preset, sources=["reference", "mujoco"])


@functools.cache
def _reference(preset: str):
    p = _prepared(preset)
    return solve_reference(p.chain, x0=p.state.z0, v0=p.state.v0, t_end=p.t_end)


def _x_error(preset: str, solution) -> float:
    p = _prepared(preset)
    comparison = compare(
        _reference(preset),
        [solution],
        grid=solution.samples.t,
        first_period=p.exact_period,
        signals=OSCILLATOR.signals,
        energy=functools.partial(OSCILLATOR.massless_energy, p.scaled.case.params),
    )
    return comparison.metrics[solution.source].errors["x"] / p.turning.x


def _run(preset: str, steps_per_period: int, **kwargs):
    p = _prepared(preset)
    return eliminated.simulate_eliminated(
        p.scaled.physical, x0=p.state.z0, v0=p.state.v0, t_end=p.t_end, h=p.exact_period / steps_per_period, **kwargs
    )


def _passive_forces(model, positions, install, dof: int = 0) -> np.ndarray:
    forces = []
    with install():
        data = mujoco.MjData(model)
        for x in positions:
            data.qpos[dof] = x
            mujoco.mj_forward(model, data)
            forces.append(-data.qfrc_passive[dof])
    return np.array(forces)


@pytest.mark.parametrize("preset", ["fig2a", "fig2b"])
def test_native_callback_force_is_the_series_chain_force_to_round_off(preset):
    p = _prepared(preset)
    # Non-unit scales: the callback works in SI, F_SI = k_e L F.
    scales = Scales(mass=2.5, length=0.3, stiffness=40.0)
    physical = p.scaled.case.params.to_physical(scales)
    model = eliminated.build_model(physical, 0.01)
    amplitude = p.turning.x
    x = np.concatenate([np.linspace(-3 * amplitude, 3 * amplitude, 201), [1e-9, -1e-300, 0.0, 40.0]])
    native = _passive_forces(model, x * scales.length, callback.native_callback) / (scales.stiffness * scales.length)
    # force_at stops once its residual is at the round-off of summing the elongations (8 eps |x|):
    # it is within 13 ulp of a 40-digit solution, the callback within 3.6 (measured with mpmath,
    # below): 16 eps covers both.
    np.testing.assert_allclose(native, p.chain.force_at(x), rtol=16 * EPS, atol=0)
    (c1, c2), (s1, s2) = p.chain.stiffnesses, p.chain.springs
    mpmath.mp.dps = 40
    for xi, fi in zip(x[::10], native[::10]):
        xi = mpmath.mpf(float(xi))

        def imbalance(z, xi=xi):
            return c1 * (z + s1.alpha * z**3) - c2 * ((xi - z) + s2.alpha * (xi - z) ** 3)

        z1 = mpmath.findroot(imbalance, xi * c2 / (c1 + c2))
        exact = float(c1 * (z1 + s1.alpha * z1**3))
        assert abs(fi - exact) <= 8 * EPS * abs(exact)
    # The Python callback runs the same `chain_split` in plain Python: the same bits.
    python = _passive_forces(model, x * scales.length, callback.python_callback) / (scales.stiffness * scales.length)
    assert np.array_equal(python, native)


@pytest.mark.parametrize(
    "lam, alpha1, alpha2", [(1e4, 0.8, 1.4), (1e-4, 1.9, 1.4), (1.0, 1e8, 0.0), (8.0, 0.0, 0.0)], ids=str
)
@pytest.mark.parametrize("start", [math.nan, -5.0, 0.0, 1.0])
def test_chain_split_balances_extreme_chains_from_any_start(lam, alpha1, alpha2, start):
    chain = SeriesChain.paper(lam, alpha1, alpha2)
    (c1, c2), (s1, s2) = chain.stiffnesses, chain.springs
    for x in (-7.0, -0.3, 1e-6, 0.61, 250.0):
        z1, iterations = callback.chain_split(x, c1, c1 * s1.alpha, c2, c2 * s2.alpha, start)
        force = c1 * s1.force(z1)
        assert iterations <= callback.CHAIN_MAX_ITERATIONS
        # Stiff chains (alpha = 1e8, lam = 1e4) make F ill-conditioned in z1; the bound is the
        # round-off of F over a few ulp of z1: measured <= 4.6 such ulp, in at most 29 iterations
        # (bisection steps where Newton leaves the bracket) (this test, printing them).
        slope = c1 * s1.slope(z1)
        assert abs(force - chain.force_at(x)) <= 16 * EPS * (abs(force) + slope * abs(z1))


@pytest.mark.parametrize("preset", ["fig2a", "fig2b"])
def test_balance_takes_at_most_four_newton_iterations_on_the_presets(preset):
    p = _prepared(preset)
    model = eliminated.build_model(p.scaled.physical, p.exact_period / 200)
    iterations = []
    with callback.native_callback():
        data = mujoco.MjData(model)
        data.qpos[0], data.qvel[0] = p.state.z0, p.state.v0
        for _ in range(200):
            mujoco.mj_step(model, data)
            iterations.append(data.userdata[1])
    # Quadratic convergence from a start within ~1e-3 relative: two steps to round-off, one
    # to find the step below an ulp; measured max 4 (fig2a, fig2b), mean 3.0 ... 3.9.
    assert 1 <= min(iterations) and max(iterations) <= 4


@pytest.mark.parametrize("preset", ["fig2a", "fig2b"])
def test_eliminated_error_falls_as_the_fourth_power_of_the_step(preset):
    errors = [_x_error(preset, _run(preset, n)) for n in (100, 200)]
    slope = math.log2(errors[0] / errors[1])
    # RK4's phase error is O(h^4); measured 4.11 (fig2a) and 4.14 (fig2b) from N = 100 to 200,
    # the h^6 term still visible.
    assert slope == pytest.approx(4.0, abs=0.25)
    # The step rule's law bounds them (C = 130 is the largest measured coefficient, rounded up).
    law = eliminated.STEP_ERROR[eliminated.Integrator.RK4]
    for n, error in zip((100, 200), errors):
        assert error <= law.error(steps_per_period=n, periods=10.0)


@pytest.mark.parametrize("preset", ["fig2a", "fig2b"])
def test_eliminated_source_meets_its_step_rule_target(preset):
    solution = eliminated_source(_prepared(preset))
    error = _x_error(preset, solution)
    assert solution.source == "mujoco_eliminated" and solution.diverged_at is None
    # Measured 7.4e-10 (fig2a) and 8.2e-10 (fig2b) against the rule's 1e-9; the reference's own
    # error is ~1e-12, so this is the MuJoCo step's.
    assert 1e-11 < error <= eliminated.DEFAULT_TARGET
    # z1, z2 are the balance split of x: the junction is exactly massless.
    samples = solution.samples
    assert np.max(_prepared(preset).chain.residual((samples["z1"], samples["z2"]))) <= 1e-14
    # A conservative system stepped by RK4 at N = 1068: measured drift 2.5e-12 (fig2a) and
    # 2.8e-12 (fig2b) of E ~ 0.2; the balance residual 6.7e-16 (round-off of F ~ 1).
    assert np.ptp(samples["energy"]) <= 1e-11


def test_callback_is_uninstalled_after_a_run_and_after_an_exception():
    _run("fig2b", 100)
    assert_nothing_installed()

    def fail(done, total):
        raise KeyboardInterrupt

    token = STEP_PROGRESS.set(fail)
    try:
        with pytest.raises(KeyboardInterrupt):
            _run("fig2b", 1000)
    finally:
        STEP_PROGRESS.reset(token)
    assert_nothing_installed()


def test_step_over_the_stability_limit_and_bad_targets_are_refused():
    solution = _run("fig2a", 100)
    with pytest.raises(OptionError, match=r"h must be in \(0, .*rk4 stability limit"):
        eliminated.simulate_eliminated(
            _prepared("fig2a").scaled.physical, x0=_prepared("fig2a").state.z0, v0=0.0, t_end=1.0,
            h=1.01 * solution.stability_limit,
        )
    assert_nothing_installed()
    for target in (0.0, 1.0, -1e-3):
        with pytest.raises(OptionError, match=r"target must be in \(0, 1\)"):
            eliminated.steps_per_period(target=target, periods=10.0)
    with pytest.raises(OptionError, match="target must be a finite real number"):
        eliminated.steps_per_period(target=math.nan, periods=10.0)
    # The rule: least N with 130 n / N^4 <= target.
    assert eliminated.steps_per_period(target=1e-9, periods=10.0) == math.ceil((130 * 10 / 1e-9) ** 0.25)


def test_untagged_and_tiny_mass_models_are_untouched_by_the_chain_law():
    # A chain-tagged joint in a model with too little user data is left alone.
    xml = f"""<mujoco><size nuser_jnt="4"/><worldbody><body><joint type="slide" user="{callback.CHAIN_TAG!r} 1 1 1"/>
    <geom size=".1"/></body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    assert np.all(_passive_forces(model, [0.3], callback.native_callback) == 0.0)
    params = OscillatorParams(lam=1.0, alpha1=0.0, alpha2=0.0)
    model = eliminated.build_model(params.to_physical(), 0.01)
    # Linear springs of stiffness 2 and 2 in series: F = x exactly, in any order of rounding.
    assert np.array_equal(_passive_forces(model, [0.25, -0.5], callback.native_callback), [0.25, -0.5])


@functools.cache
def _fig6():
    prepared = prepare("fig6")
    return prepared, motion_of(prepared)


def test_pendulum_callback_gives_the_chain_force_at_the_total_elongation():
    prepared, _ = _fig6()
    physical, params = prepared.scaled.physical, prepared.params
    model, hinge = eliminated.build_pendulum_model(physical, 0.01)
    deviations = np.linspace(-0.05, 0.05, 11)
    length, stiffness = physical.scales.length, physical.scales.stiffness
    native = _passive_forces(model, deviations * length, callback.native_callback, dof=1) / (stiffness * length)
    # The offset z1r + z2r is the static elongation: at z = 0 the chain carries the weight w^2.
    expected = params.chain.force_at(sum(params.static_elongations) + deviations)
    np.testing.assert_allclose(native, expected, rtol=16 * EPS, atol=0)
    assert native[5] == pytest.approx(params.w**2, rel=16 * EPS)
    # Two bodies of inertia max(m (1e-6 L_s)^2, 1e-13) about the hinge, in units of m L_s^2.
    assert hinge == pytest.approx(2 * max(physical.m * (1e-6 * length) ** 2, 1e-13) / (physical.m * length**2))


def test_pendulum_eliminated_error_is_rk4s_and_meets_the_rule_target():
    prepared, motion = _fig6()
    errors = [motion.error(motion.simulate_eliminated(motion.period / n)) for n in (200, 400)]
    # Measured 5.91e-7 and 3.73e-8 (z, phi over their amplitudes): order 3.99; the law bounds
    # them (C measured 64 at these N, against the law's 130).
    assert math.log2(errors[0] / errors[1]) == pytest.approx(4.0, abs=0.25)
    law = eliminated.STEP_ERROR[eliminated.Integrator.RK4]
    for n, error in zip((200, 400), errors):
        assert error <= law.error(steps_per_period=n, periods=motion.periods)
    solution = eliminated_source(prepared, motion=motion)
    # Measured 5.3e-10 against the rule's 1e-9; energy drift 3.6e-13.
    assert 1e-11 < motion.error(solution) <= eliminated.DEFAULT_TARGET
    assert np.ptp(solution.samples["energy"]) <= 1e-11
