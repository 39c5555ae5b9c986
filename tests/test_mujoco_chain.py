"""MuJoCo with N springs in series: the general builder, its laws in the callback, the slow
manifold and timestep of N - 1 junctions, and the 3D scene (issue 11, part 3)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
import rerun as rr

from callback_checks import assert_nothing_installed
from helpers import max_difference

from harness.core.case import Scales
from harness.core.errors import OptionError
from harness.core.laws import FunctionSpring, LinearSpring, PolynomialSpring
from harness.core.springs import CubicSpring, SeriesChain, junction_balance, junction_frequency
from harness.outputs.scenes import OscillatorScene, log_scene_oscillator
from harness.runs.oscillator import predicted_junction_inertia_error
from harness.solvers.msm import oscillator as msm
from harness.solvers.mujoco import callback
from harness.solvers.mujoco.engine import run_steps
from harness.solvers.mujoco.options import Integrator, MujocoOptions, SlowStart, Stiffness, choose_timestep
from harness.solvers.mujoco.oscillator import MujocoChain, build_model, oscillator_job
from harness.solvers.reference.oscillator import solve_reference
from harness.systems.oscillator import equations, exact
from harness.systems.oscillator.params import PRESETS

SAVED = Path(__file__).parent / "data" / "mujoco_two_springs_values.json"
SIGNALS = ("z1", "z2", "x", "v")
SCALES = Scales(mass=2.0, length=0.5, stiffness=3.0)

#: Five equal cubic springs whose series has the law x (1 + x^2) (c_i = 5, alpha_i = 25 = 5^2).
FIVE = SeriesChain.cubic([5.0] * 5, [25.0] * 5)
#: Five equal linear springs: the four junction modes keep their frequencies over the motion.
LINEAR_FIVE = SeriesChain((5.0,) * 5, (LinearSpring(),) * 5)
#: A full cubic (f' = 1 + 0.6 z + 1.5 z^2 > 0 everywhere, not odd) in series with a cubic spring.
MIXED = SeriesChain((2.0, 2.0), (PolynomialSpring((0.0, 1.0, 0.3, 0.5)), CubicSpring(0.8)))


def chain_run(chain: SeriesChain, x0: float, t_end: float, v0: float = 0.0, skip_checks: bool = False, **options):
    """A MuJoCo run of ``chain`` in the units of `SCALES`, equal rest lengths."""
    n = len(chain.springs)
    system = MujocoChain.of_chain(chain, scales=SCALES, rest_fractions=[1.0 / n] * n)
    return oscillator_job(
        system, x0=x0, v0=v0, t_end=t_end, options=MujocoOptions(**options), skip_checks=skip_checks
    ).run()


# --- N = 2: the paper's springs are the two-spring model of before, to round-off ----------------

#: How far a saved qpos/qvel row may move. Measured: moving x0 by 1 ulp moves qpos by at most
#: 1.6e-14 and qvel by 8.0e-14 over these 30 tau (the junction's fast mode takes up the offset;
#: the four runs of `test_two_cubic_springs_step_as_the_two_spring_model`, x0 * (1 + eps)). A
#: CPU that rounds differently perturbs every one of the ~1e4 steps by about that much: a random
#: walk of sqrt(1e4) = 100 such kicks, 8e-12, which 1e-11 covers.
SAVED_ROW_ATOL = 1e-11


def _two_spring_run(preset: str, stiffness: Stiffness, t_end: float):
    case = PRESETS[preset]
    state = msm.initial_state(case.params, case.initial)
    job = oscillator_job(
        case.params.to_physical(), x0=state.z0, v0=state.v0, t_end=t_end, options=MujocoOptions(stiffness=stiffness)
    )
    return run_steps(job.model, job.qpos0, job.qvel0, t_end=job.t_end, h=job.h, omega=job.omega, bound=job.bound, stiffness=stiffness)


@pytest.mark.parametrize("preset", ["fig2a", "fig2b"])
@pytest.mark.parametrize("stiffness", [Stiffness.CALLBACK, Stiffness.NATIVE_POLYNOMIAL], ids=lambda s: s.value)
def test_two_cubic_springs_step_as_the_two_spring_model(preset, stiffness):
    saved = json.loads(SAVED.read_text())
    run = _two_spring_run(preset, stiffness, saved["t_end"])
    expected = saved["cases"][f"{preset}/{stiffness.value}"]
    assert run.steps == expected["steps"]
    rows = expected["rows"]
    np.testing.assert_allclose(run.qpos[rows], expected["qpos"], rtol=0.0, atol=SAVED_ROW_ATOL)
    np.testing.assert_allclose(run.qvel[rows], expected["qvel"], rtol=0.0, atol=SAVED_ROW_ATOL)


@pytest.mark.parametrize("stiffness", [Stiffness.CALLBACK, Stiffness.NATIVE_POLYNOMIAL], ids=lambda s: s.value)
def test_a_repeated_run_steps_bit_for_bit_in_one_process(stiffness):
    # Same process, same machine: nothing may differ, not even round-off.
    first, second = (_two_spring_run("fig2a", stiffness, 3.0) for _ in range(2))
    assert first.steps == second.steps
    np.testing.assert_array_equal(first.qpos, second.qpos)
    np.testing.assert_array_equal(first.qvel, second.qvel)


def test_two_cubic_springs_reach_jnt_user_as_the_same_floats():
    physical = PRESETS["fig2a"].params.to_physical(Scales(mass=2.5, length=0.3, stiffness=40.0))
    model = build_model(physical, MujocoOptions(), h=0.01)
    tag = callback.SPRING_TAG
    expected = [[tag, physical.k1, physical.k1 * physical.Lambda1, 0.0], [tag, physical.k2, physical.k2 * physical.Lambda2, 0.0]]
    assert model.nuser_jnt == callback.USER_SIZE
    np.testing.assert_array_equal(model.jnt_user, expected)
    assert [model.body(i).name for i in range(model.nbody)] == ["world", "junction", "body"]


def test_the_junction_balance_of_two_springs_is_the_papers():
    # z1 by bisection-free Newton (SeriesChain.split), r1 = g1/(g1 + g2) and its x-derivative by
    # finite differences of r1: central differences with step 1e-5 are accurate to O(1e-10) here.
    chain = PRESETS["fig2a"].params.chain
    x = np.linspace(-1.3, 1.3, 11)
    balance = junction_balance(chain, x)
    z1, z2 = chain.elongations(balance.force)
    np.testing.assert_array_equal(balance.positions[0], z1)
    np.testing.assert_allclose(z1 + z2, x, rtol=0.0, atol=8 * np.finfo(float).eps)
    (c1, c2), (spring1, spring2) = chain.stiffnesses, chain.springs
    g1, g2 = 1.0 / (c1 * spring1.slope(z1)), 1.0 / (c2 * spring2.slope(z2))
    np.testing.assert_allclose(balance.sensitivities[0], g1 / (g1 + g2), rtol=4 * np.finfo(float).eps)
    step = 1e-5
    ahead, behind = junction_balance(chain, x + step), junction_balance(chain, x - step)
    derivative = (ahead.sensitivities[0] - behind.sensitivities[0]) / (2 * step)
    np.testing.assert_allclose(balance.curvatures[0], derivative, rtol=0.0, atol=1e-8)
    turning = exact.turning_point(chain, x0=0.9, v0=0.0)
    kappa = [c * s.slope(z) for c, s, z in zip(chain.stiffnesses, chain.springs, turning.elongations)]
    assert junction_frequency(chain, turning.elongations, mu=1e-4) == math.sqrt((kappa[0] + kappa[1]) / 1e-4)


@pytest.mark.parametrize("preset", ["fig2a", "fig2b"])
def test_the_general_shift_of_two_springs_is_the_papers_to_round_off(preset):
    # One junction: delta = -mu lam a_1 / ((1 + lam)(f_1'(z_1) + lam f_2'(z_2))), the paper's form
    # of mu a = -K delta with K = c1 f1' + c2 f2', c = ((1 + lam)/lam, 1 + lam).
    params = PRESETS[preset].params
    x, v = np.linspace(-1.0, 1.0, 9), np.linspace(0.7, -0.7, 9)
    manifold = equations.OscillatorManifold(params.chain, 1e-3)
    balance = manifold.balance(x)
    z1, z2 = balance.elongations
    spring1, spring2 = params.chain.springs
    lam = params.lam
    acceleration = balance.sensitivities[0] * -balance.force + balance.curvatures[0] * v * v
    paper = -1e-3 * lam * acceleration / ((1.0 + lam) * (spring1.slope(z1) + lam * spring2.slope(z2)))
    general = manifold.shift(x, v)[0]
    # Two orderings of the same quotient: measured 4.4e-16 (fig2a), 3.0e-16 (fig2b) of max |delta|.
    assert np.max(np.abs(paper - general)) <= 1e-14 * np.max(np.abs(paper))


def test_two_springs_as_a_general_chain_match_the_paper_path_to_round_off():
    params = PRESETS["fig2b"].params
    paper = oscillator_job(params.to_physical(SCALES), x0=0.55, v0=0.0, t_end=3.0, options=MujocoOptions()).run()
    general = chain_run(params.chain, 0.55, 3.0)
    # SI numbers formed in another order (k alpha / L^2 against k Lambda): measured 7.8e-16 over
    # 3 tau (this test, printing it); 1e-13 is 130x.
    assert max_difference(paper, general, SIGNALS) <= 1e-13


def test_physical_springs_reach_the_model_in_si():
    from harness.core.chain_spec import parse_spring
    from harness.systems.oscillator.chain import PhysicalChain

    springs = tuple(parse_spring(text) for text in ("linear:k=8,L0=0.3", "cubic:k=1.5,Lambda=0.8,L0=0.2"))
    physical = PhysicalChain(m=2.0, springs=springs)
    model = build_model(physical, MujocoOptions(), h=0.01)
    tag = callback.SPRING_TAG
    # F = k L f(Z / L) with alpha = Lambda L^2: k Z + k Lambda Z^3, through c_i k_e (rounding only).
    np.testing.assert_allclose(model.jnt_user, [[tag, 8.0, 0.0, 0.0], [tag, 1.5, 1.5 * 0.8, 0.0]], rtol=1e-14, atol=0)
    np.testing.assert_allclose(model.body_pos[1:, 0], [0.3, 0.2], rtol=1e-15)
    np.testing.assert_allclose(model.body_mass[1:], [2e-4, 2.0], rtol=1e-15)


# --- N = 5 equal cubic springs: the mu <s^2>/2 law of four junctions --------------------------


@pytest.mark.parametrize("mu", [1e-3, 1e-4])
def test_five_springs_match_the_reference_within_the_junction_inertia_prediction(mu):
    x0 = 0.8
    turning = exact.turning_point(FIVE, x0=x0, v0=0.0)
    t_end = 3.0 * exact.period(FIVE, turning)
    solution = chain_run(FIVE, x0, t_end, mu=mu)
    reference = solve_reference(FIVE, x0=x0, v0=0.0, t_end=t_end)
    grid = solution.samples.t
    error = float(np.max(np.abs(solution.samples["x"] - reference.evaluate(grid)["x"])))
    scale = exact.junction_inertia_time_scale(FIVE, turning, mu=mu)
    predicted = predicted_junction_inertia_error(reference, grid, scale)
    # The acceptance: within 20 % of mu <s^2>/2 summed over the four junctions. Measured ratio
    # 1.0001 (mu = 1e-3, error 7.9e-3) and 1.0000 (mu = 1e-4, 7.9e-4): the O(mu^2) rest and
    # RK4's step are far below.
    assert abs(error / predicted - 1.0) <= 0.2
    # Equal springs share x equally at every amplitude, s_k = k/5: the effective mass is
    # 1 + mu (1 + 4 + 9 + 16)/25 everywhere and T_mu/T = sqrt(1 + 1.2 mu) exactly (measured to 2e-16).
    assert scale == pytest.approx(math.sqrt(1.0 + 1.2 * mu), rel=1e-14)


def test_first_order_start_of_five_springs_leaves_a_much_smaller_fast_mode():
    first = chain_run(FIVE, 0.8, 1.0, mu=1e-3)
    balance = chain_run(FIVE, 0.8, 1.0, mu=1e-3, slow_start=SlowStart.BALANCE)
    # Balance misplaces the junctions by O(mu) (measured 1.6e-4 at mu = 1e-3); the first-order
    # shift of all four (K delta = -mu a) leaves O(mu^2) (measured 2.7e-7). Demand 100x.
    assert first.fast_mode_amplitude < 1e-2 * balance.fast_mode_amplitude
    assert balance.fast_mode_amplitude > 1e-5


def test_fastest_junction_mode_of_five_springs_sets_the_step():
    turning = exact.turning_point(FIVE, x0=0.8, v0=0.0)
    timestep = choose_timestep(FIVE, turning, MujocoOptions(mu=1e-3))
    # The dense stiffness matrix of the four junctions at the turning point, independently.
    kappa = [c * s.slope(z) for c, s, z in zip(FIVE.stiffnesses, FIVE.springs, turning.elongations)]
    matrix = np.diag(np.add(kappa[:-1], kappa[1:])) - np.diag(kappa[1:-1], 1) - np.diag(kappa[1:-1], -1)
    assert timestep.omega_j_max == pytest.approx(math.sqrt(np.linalg.eigvalsh(matrix)[-1] / 1e-3), rel=1e-13)
    assert timestep.h == 1.0 / timestep.omega_j_max


@pytest.mark.parametrize("alpha", [-0.5, 0.5], ids=["softening", "hardening"])
def test_the_step_follows_the_stiffest_point_of_the_motion(alpha):
    chain = SeriesChain.cubic((2.0, 2.0), (alpha, 0.0))
    turning = exact.turning_point(chain, x0=0.5, v0=0.0)
    timestep = choose_timestep(chain, turning, MujocoOptions(mu=1e-3))
    at_rest = junction_frequency(chain, (0.0, 0.0), mu=1e-3)
    at_turning = junction_frequency(chain, turning.elongations, mu=1e-3)
    # A softening spring is stiffest at rest, a hardening one at the turning point.
    assert timestep.omega_j_max == (at_rest if alpha < 0.0 else at_turning)
    assert (at_rest > at_turning) == (alpha < 0.0)


@pytest.mark.parametrize("integrator", list(Integrator))
def test_stability_limit_of_five_springs_is_where_their_fastest_mode_starts_to_grow(integrator, tmp_path, monkeypatch):
    # Linear springs: the four junction modes keep their frequencies over the whole motion, so
    # the limit is sharp (hardening springs exceed it only near the turning points).
    monkeypatch.chdir(tmp_path)
    turning = exact.turning_point(LINEAR_FIVE, x0=0.8, v0=0.0)
    limit = choose_timestep(LINEAR_FIVE, turning, MujocoOptions(mu=1e-3, integrator=integrator)).limit

    def run(factor: float):
        return chain_run(LINEAR_FIVE, 0.8, 10.0, mu=1e-3, integrator=integrator, dt=factor * limit, skip_checks=True)

    # Measured: 5 % over the limit diverges by tau = 2.1 (RK4), 0.62 (Euler, implicitfast);
    # 2 % under it stays bounded over the 10 tau.
    blown = run(1.05)
    assert blown.diverged_at is not None and blown.diverged_at < 10.0
    assert run(0.98).diverged_at is None
    with pytest.raises(OptionError, match="dt must be in"):
        chain_run(LINEAR_FIVE, 0.8, 1.0, mu=1e-3, integrator=integrator, dt=1.05 * limit)


# --- N = 1: no junction --------------------------------------------------------------------


@pytest.mark.parametrize("law", [LinearSpring(), CubicSpring(1.0)], ids=["linear", "cubic"])
def test_one_spring_runs_without_junction_and_returns_after_its_exact_period(law):
    chain = SeriesChain((1.0,), (law,))
    turning = exact.turning_point(chain, x0=0.7, v0=0.0)
    period = exact.period(chain, turning)
    if isinstance(law, LinearSpring):
        assert period == pytest.approx(2.0 * math.pi, rel=1e-14)
    solution = chain_run(chain, 0.7, 2.2 * period)
    assert solution.fast_mode_amplitude == 0.0 and solution.diverged_at is None
    back = solution.evaluate(np.array([period, 2.0 * period]))
    # RK4 at 1068 steps per period of the stiffest motion lags in phase by (h omega)^5 / 120 per
    # step, 1.3e-10 rad after two linear periods: 9e-11 in v = -x0 sin(phase), measured 8.8e-11
    # (linear), 5.5e-11 (cubic); x is at its turning point, second order in the lag: measured
    # 4.3e-13 (linear), 1.4e-12 (cubic, the Hermite interpolation between steps).
    np.testing.assert_allclose(back["x"], 0.7, rtol=0, atol=1e-11)
    np.testing.assert_allclose(back["v"], 0.0, rtol=0, atol=3e-10)


# --- laws in the callback ----------------------------------------------------------------------


def test_polynomial_law_in_the_callback_equals_native_polynomial_stiffness():
    ours = chain_run(MIXED, 0.6, 12.0, v0=0.1)
    native = chain_run(MIXED, 0.6, 12.0, v0=0.1, stiffness=Stiffness.NATIVE_POLYNOMIAL)
    # Same law, same integrator: rounding of Horner's sum against MuJoCo's, measured 2.4e-15 over
    # 12 tau (this test, printing it); 1e-13 is 40x.
    assert max_difference(ours, native, SIGNALS) <= 1e-13
    model = build_model(MujocoChain.of_chain(MIXED, scales=SCALES, rest_fractions=(0.5, 0.5)), MujocoOptions(), h=0.01)
    assert model.jnt_user[0, 0] == callback.POLYNOMIAL_TAG and model.jnt_user[1, 0] == callback.SPRING_TAG


def test_polynomial_and_user_rows_get_their_forces_from_both_callbacks():
    unit, k, offset = 0.5, 3.0, 0.05
    fene = FunctionSpring.from_import_path("harness.core.example_laws:fene", "harness.core.example_laws:fene_slope")
    law_id = callback.register_function(fene.force_function, fene.native_functions()[0])
    assert callback.register_function(fene.force_function) == law_id
    b = [2.0, -0.5, 1.5, 0.25, 0.125]
    rows = [callback.polynomial_user(b, offset), callback.function_user(law_id, k, unit, offset), [1.0]]
    size = max(len(row) for row in rows)
    users = [" ".join(repr(value) for value in row + [0.0] * (size - len(row))) for row in rows]
    xml = f"""<mujoco><size nuser_jnt="{size}"/><worldbody><body><joint type="slide" user="{users[0]}"/><geom size=".1"/>
      <body><joint type="hinge" user="{users[1]}"/><joint type="slide" user="{users[2]}"/><geom size=".1"/></body></body>
      </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    assert callback.laws_of([model]) == {law_id}
    qpos = np.array([0.3, 0.2, 0.4])
    z = qpos[:2] + offset
    expected = [-sum(bj * z[0] ** (j + 1) for j, bj in enumerate(b)), -k * unit * fene.force_function(z[1] / unit), 0.0]
    for install in (lambda: callback.native_callback({law_id}), callback.python_callback):
        with install():
            data = mujoco.MjData(model)
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            # One Horner chain and one call per joint: a few ulps of O(1) forces.
            np.testing.assert_allclose(data.qfrc_passive, expected, rtol=0, atol=1e-15)
    # A callback not compiled for the law gives NaN, never a run without the spring.
    with callback.native_callback():
        data = mujoco.MjData(model)
        data.qpos[:] = qpos
        mujoco.mj_forward(model, data)
        assert math.isnan(data.qfrc_passive[1]) and not math.isnan(data.qfrc_passive[0])
    assert_nothing_installed()


def _user_cubic(chain: SeriesChain) -> SeriesChain:
    return SeriesChain(
        chain.stiffnesses, tuple(FunctionSpring.from_expression(f"z*(1 + {s.alpha!r}*z**2)") for s in chain.springs)
    )


def test_user_law_runs_in_the_native_callback_as_the_built_in_cubic():
    chain = PRESETS["fig2a"].params.chain
    builtin = chain_run(chain, 0.9, 6.0)
    user = chain_run(_user_cubic(chain), 0.9, 6.0)
    # The same law written z (1 + alpha z^2) and evaluated at Z / L: rounding only, measured
    # 3.3e-15 over 6 tau (this test, printing it); 1e-13 is 30x.
    assert max_difference(builtin, user, SIGNALS) <= 1e-13
    assert_nothing_installed()


def test_fene_chain_matches_the_reference_within_the_junction_inertia_prediction():
    fene = FunctionSpring.from_import_path("harness.core.example_laws:fene", "harness.core.example_laws:fene_slope")
    chain = SeriesChain((3.0, 1.5), (fene, CubicSpring(0.5)))
    x0 = 1.2
    turning = exact.turning_point(chain, x0=x0, v0=0.0)
    t_end = 2.0 * exact.period(chain, turning)
    solution = chain_run(chain, x0, t_end, mu=1e-3)
    reference = solve_reference(chain, x0=x0, v0=0.0, t_end=t_end)
    grid = solution.samples.t
    error = float(np.max(np.abs(solution.samples["x"] - reference.evaluate(grid)["x"])))
    predicted = predicted_junction_inertia_error(reference, grid, exact.junction_inertia_time_scale(chain, turning, mu=1e-3))
    # Measured ratio 0.998 (error 1.0e-3; FENE at z = 0.45 of its extension 2): the user law's run
    # is the tiny-mass model as any other.
    assert abs(error / predicted - 1.0) <= 0.2


def test_native_stiffness_refuses_laws_it_cannot_express():
    quintic = SeriesChain((2.0, 2.0), (PolynomialSpring((0.0, 1.0, 0.0, 0.0, 0.0, 0.2)), CubicSpring(0.8)))
    with pytest.raises(OptionError, match="degree <= 3.*degree 5"):
        chain_run(quintic, 0.5, 1.0, stiffness=Stiffness.NATIVE_POLYNOMIAL)
    with pytest.raises(OptionError, match="polynomial laws only"):
        chain_run(_user_cubic(PRESETS["fig2a"].params.chain), 0.5, 1.0, stiffness=Stiffness.NATIVE_POLYNOMIAL)
    # The quintic's own row in the callback: degree 5 needs 3 + 5 user entries.
    model = build_model(MujocoChain.of_chain(quintic, scales=SCALES, rest_fractions=(0.5, 0.5)), MujocoOptions(), h=0.01)
    assert model.nuser_jnt == 8 and model.jnt_user[0, 2] == 5.0
    assert_nothing_installed()


# --- the process-global hook --------------------------------------------------------------------


def test_user_law_callbacks_share_or_refuse_the_hook_and_always_uninstall(monkeypatch):
    fene = FunctionSpring.from_import_path("harness.core.example_laws:fene", "harness.core.example_laws:fene_slope")
    soft = FunctionSpring.from_import_path("harness.core.example_laws:tanh_like", "harness.core.example_laws:tanh_like_slope")
    a = callback.register_function(fene.force_function, fene.native_functions()[0])
    b = callback.register_function(soft.force_function, soft.native_functions()[0])
    with callback.native_callback({a, b}):
        # A callback compiled for more laws serves runs that need fewer.
        with callback.native_callback({a}), callback.native_callback():
            assert callback.installed_callback_count() == 3
    with callback.native_callback({a}):
        with pytest.raises(RuntimeError, match="user laws .*fene.*cannot install.*tanh_like"):
            with callback.native_callback({b}):
                pass
        assert callback.installed_callback_count() == 1
    assert_nothing_installed()

    chain = SeriesChain((3.0, 1.5), (fene, CubicSpring(0.5)))

    def broken(model, data):
        raise RuntimeError("step failed")

    monkeypatch.setattr(mujoco, "mj_step", broken)
    with pytest.raises(RuntimeError, match="step failed"):
        chain_run(chain, 0.5, 1.0)
    assert_nothing_installed()


# --- the 3D scene -----------------------------------------------------------------------------


def test_scene_draws_every_spring_and_junction_of_the_chain():
    solution = chain_run(FIVE, 0.8, 1.0, mu=1e-3)
    rec = rr.RecordingStream("harness-test-chain-scene")
    rec.memory_recording()
    paths = log_scene_oscillator(rec, OscillatorScene(rest_lengths=(0.2,) * 5), solution.samples)
    names = [path.rsplit("/", 1)[-1] for path in paths[1:]]
    assert names == ["wall", *(f"spring{i}" for i in range(1, 6)), *(f"junction{k}" for k in range(1, 5)), "body"]
    two = log_scene_oscillator(rec, OscillatorScene(rest_lengths=(0.4, 0.6)), chain_run(MIXED, 0.6, 1.0).samples)
    assert [path.rsplit("/", 1)[-1] for path in two[1:]] == ["wall", "spring1", "spring2", "junction", "body"]
