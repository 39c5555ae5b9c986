"""The spring pendulum in MuJoCo: model geometry, spring forces, slow start, mu -> 0 limit."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy import integrate, optimize

from callback_checks import assert_nothing_installed
from helpers import max_difference, run_mujoco

from harness.solvers.mujoco import callback
from harness.core.errors import OptionError
from harness.solvers.mujoco.options import STABILITY_LIMIT, Integrator, MujocoOptions, SlowStart, Stiffness
from harness.systems.oscillator.params import Scales
from harness.solvers.mujoco.pendulum import build_pendulum_model
from harness.solvers.reference.pendulum import solve_pendulum_reference
from harness.systems.pendulum.equations import turning_point
from harness.systems.pendulum.params import PendulumParams, PendulumState

FIG6 = PendulumParams(lam=2.5, alpha1=0.35, alpha2=0.25, w=0.7)
STATE = PendulumState(z0=0.2, v0=0.0, phi0=0.27, omega0=0.0)
SPIN = PendulumState(z0=-0.05, v0=0.1, phi0=0.0, omega0=0.4)  # starts with phi' and r' != 0
SWING = 2.0 * math.pi / FIG6.w  # linearised swing period, tau units
SIGNALS = ("z1", "z2", "phi", "v", "omega")


def run(*, t_end=2 * SWING, params=FIG6, state=STATE, **options):
    return run_mujoco(params, state, t_end=t_end, **options)


def massless_reference(params: PendulumParams, state: PendulumState, t_end: float):
    """``evaluate(t)`` (z1, z2, phi) of the massless pendulum (34)-(36), integrated here without
    harness code: only the parameters come from ``params``.

    State (r, r', phi, phi') in units of L_s; the massless junction is placed by the force balance
    c1 f1(Z1) = c2 f2(Z2) with Z1 + Z2 = r - 1 + z1r + z2r (total elongations), solved by Brent's
    method on the cubic laws f_i(Z) = Z (1 + alpha_i Z^2), c1 = (1 + lam)/lam, c2 = 1 + lam; then

        r'' = r phi'^2 + w^2 cos phi - c2 f2(Z2),    phi'' = -(2 r' phi' + w^2 sin phi) / r,

    by scipy's DOP853 at rtol 1e-12.
    """
    lam, alpha1, alpha2, w2 = params.lam, params.alpha1, params.alpha2, params.w**2
    c1, c2 = (1.0 + lam) / lam, 1.0 + lam

    def force1(z):
        return c1 * z * (1.0 + alpha1 * z * z)

    def force2(z):
        return c2 * z * (1.0 + alpha2 * z * z)

    def root(g, lo, hi):
        return optimize.brentq(g, lo, hi, xtol=1e-16, rtol=4 * np.finfo(float).eps) if hi > lo else lo

    # Static elongations, (38) with item 4: each spring carries the weight, c_i f_i(z_ir) = w^2;
    # f_i(z) >= z puts the root in [0, w^2 / c_i].
    z1r = root(lambda z: force1(z) - w2, 0.0, w2 / c1)
    z2r = root(lambda z: force2(z) - w2, 0.0, w2 / c2)

    def split(r):
        total = r - 1.0 + z1r + z2r
        # c1 f1(Z1) - c2 f2(total - Z1) increases with Z1 and changes sign on [0, total].
        big_z1 = root(lambda z: force1(z) - force2(total - z), min(0.0, total), max(0.0, total))
        return big_z1, total - big_z1

    def rhs(_t, y):
        r, v, phi, omega = y
        _, big_z2 = split(r)
        return [v, r * omega**2 + w2 * math.cos(phi) - force2(big_z2), omega, -(2.0 * v * omega + w2 * math.sin(phi)) / r]

    y0 = [1.0 + state.z0, state.v0, state.phi0, state.omega0]
    sol = integrate.solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)
    assert sol.success, sol.message

    def evaluate(t):
        r, _, phi, _ = sol.sol(t)
        z1 = np.array([split(radius)[0] for radius in r]) - z1r
        return {"z1": z1, "z2": r - 1.0 - z1, "phi": phi}

    return evaluate


@pytest.fixture(scope="module")
def massless():
    """The massless pendulum from STATE over two swings (`massless_reference`)."""
    return massless_reference(FIG6, STATE, 2 * SWING)


def test_model_geometry_gravity_and_masses():
    physical = FIG6.to_physical(Scales(mass=2.0, length=0.5, stiffness=3.0))
    mu = 1e-3
    model = build_pendulum_model(physical, MujocoOptions(mu=mu), h=0.01)
    m, g = physical.m, physical.g
    (z1r, _), length = physical.static_elongations, physical.scales.length
    # Rod (mass on the hinge axis), junction mu m, bob m; nothing derived from geoms.
    np.testing.assert_array_equal(model.body_mass, [0.0, mu * m, mu * m, m])
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET
    assert model.jnt_user[model.joint("phi").id][0] != callback.SPRING_TAG
    phi = 0.3
    with callback.native_callback():
        data = mujoco.MjData(model)
        data.qpos[:] = (phi, 0.0, 0.0)
        mujoco.mj_forward(model, data)
        net = data.qfrc_passive - data.qfrc_bias
        bob, junction = data.body("bob").xpos.copy(), data.body("junction").xpos.copy()
    # qpos = 0 is the massless static point: bob at radius L_s, junction at L10 + Z1r, swung by
    # phi towards -x in the x-z plane.
    np.testing.assert_allclose(bob, length * np.array([-math.sin(phi), 0.0, -math.cos(phi)]), rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(junction), physical.L10 + z1r, rtol=1e-14)
    # Each spring carries the weight m g there, so along the rod only gravity's excess on the
    # junction and the bob's cos phi deficit remain; the hinge feels the restoring torque.
    expected = [
        -g * math.sin(phi) * (m * length + mu * m * (physical.L10 + z1r)),
        (1 + mu) * m * g * math.cos(phi) - m * g,
        m * g * math.cos(phi) - m * g,
    ]
    np.testing.assert_allclose(net, expected, rtol=1e-12, atol=1e-12 * m * g)


def test_callback_matches_native_polynomial_stiffness():
    ours = run(t_end=3 * SWING, stiffness=Stiffness.CALLBACK)
    native = run(t_end=3 * SWING, stiffness=Stiffness.NATIVE_POLYNOMIAL)
    # Same law, only the rounding of k Z + k Lambda Z^3 (Z = qpos + Z_r vs qpos - springref)
    # differs: measured 6.4e-16 over 3 swings (this test, printing it); 1e-14 is 16x.
    assert max_difference(ours, native, SIGNALS) <= 1e-14
    assert ours.diverged_at is None and ours.steps > 5000


def test_no_callback_left_after_run_exception_and_refused_dt(monkeypatch):
    solution = run(t_end=1.0)
    assert_nothing_installed()
    dt = 1.01 * solution.stability_limit
    with pytest.raises(OptionError, match=rf"dt must be in \(0, {solution.stability_limit:.6g}\] .*got {dt!r}"):
        run(t_end=1.0, dt=dt)
    assert_nothing_installed()
    assert solution.stability_limit == pytest.approx(STABILITY_LIMIT[Integrator.RK4] * solution.h)

    def boom(model, data):
        assert callback.installed_callback_count() == 1
        raise FloatingPointError("step failed")

    monkeypatch.setattr(mujoco, "mj_step", boom)
    with pytest.raises(FloatingPointError, match="step failed"):
        run(t_end=1.0)
    assert_nothing_installed()


@pytest.mark.parametrize("state", [STATE, SPIN], ids=["released", "spinning"])
def test_first_order_start_leaves_a_smaller_fast_mode_than_balance(state):
    first = run(t_end=1.0, state=state, slow_start=SlowStart.FIRST_ORDER)
    balance = run(t_end=1.0, state=state, slow_start=SlowStart.BALANCE)
    # BALANCE misplaces the junction by delta = O(mu): measured 1.19e-5 (released) and
    # 8.6e-6 (spinning, where the centripetal term mu r_j phi'^2 counts) at mu = 1e-4; the
    # first-order start leaves O(mu^2), measured 9.9e-10 and 6.7e-10. Demand 100x.
    assert first.fast_mode_amplitude < 1e-2 * balance.fast_mode_amplitude
    assert balance.fast_mode_amplitude > 1e-6
    # And it is O(mu^2): at mu = 1e-3 it is ~100x larger (measured 100x and 128x).
    coarse = run(t_end=1.0, state=state, mu=1e-3)
    assert 30.0 < coarse.fast_mode_amplitude / first.fast_mode_amplitude < 300.0


def test_hermite_rates_are_the_derivatives_of_the_samples():
    solution = run(t_end=2 * SWING, state=SPIN)
    h, samples = solution.h, solution.samples
    # Fourth-order central differences (error O(h^4) ~ 1e-10 here) of the sampled signals
    # against the model's exact rates: measured 1.6e-11 (z), 3.8e-11 (phi), 9.7e-11 (omega) and
    # 2.4e-9 (v: spring 2's force carries the unresolved 1e-9 fast mode) (this test, printing
    # the maxima); each bound is ~10x its measurement. The junction's share of the hinge's
    # angular momentum alone changes omega' by ~1e-6, so a missing term shows.
    tolerances = {"z": 2e-10, "phi": 4e-10, "v": 3e-8, "omega": 1e-9}
    for name, tolerance in tolerances.items():
        y = samples[name]
        derivative = (-y[4:] + 8 * y[3:-1] - 8 * y[1:-3] + y[:-4]) / (12 * h)
        assert np.max(np.abs(derivative - solution.rates[name][2:-2])) <= tolerance, name


def test_the_independent_massless_pendulum_agrees_with_the_reference(massless):
    # The yardstick of the next test, checked once: two DOP853 runs at rtol 1e-12 of the same
    # equations in different coordinates ((r, r', phi, phi') with a Brent split here, the chain
    # force F in harness.solvers.reference.pendulum). Measured 1.5e-12 (z1), 6.9e-13 (z2), 1.1e-12
    # (phi) over two swings (this test, printing the maxima); 2e-11 is 13x the largest.
    t = np.linspace(0.0, 2 * SWING, 1501)
    ours, reference = massless(t), solve_pendulum_reference(FIG6, STATE, t_end=2 * SWING).evaluate(t)
    for name in ("z1", "z2", "phi"):
        assert np.max(np.abs(ours[name] - reference[name])) <= 2e-11, name


def test_error_against_the_massless_pendulum_is_linear_in_mu(massless):
    t_end = 2 * SWING
    mus = np.array([1e-2, 1e-3, 1e-4])
    errors = []
    for mu in mus:
        solution = run(t_end=t_end, mu=mu)
        t = np.linspace(0.0, solution.t_end, 1501)
        ours, ref = solution.evaluate(t), massless(t)
        errors.append(max(float(np.max(np.abs(ours[n] - ref[n]))) for n in ("z1", "z2", "phi")))
    slope = np.polyfit(np.log(mus), np.log(errors), 1)[0]
    # The junction's inertia perturbs the slow motion by O(mu): measured errors 6.062e-3,
    # 6.066e-4, 6.066e-5, slope 0.99985 (this test, printing them). RK4 error (h^4 ~ mu^2), the
    # O(mu^2) fast mode and the O(mu^2) term of the perturbation change the errors by a relative
    # O(mu) <= 1e-2, so the slope is within 1e-2 of 1 (measured 1.5e-4 off). The yardstick's own
    # error (1.5e-12, test above) is 4e7 times below the smallest error.
    assert abs(slope - 1.0) <= 1e-2, (slope, errors)
    assert errors[-1] <= 1e-4  # measured 6.07e-5


def test_energy_is_conserved_and_interpolation_hits_the_samples():
    solution = run(t_end=4 * SWING)
    energy = solution.samples["energy"]
    # RK4 at h omega_j = 1 on a conservative model, energy computed with every inertia the
    # model has: measured drift 3.9e-13 relative (|E| = 0.33) over 4 swings (this test, printing
    # it); 4e-12 is 10x.
    assert np.ptp(energy) <= 4e-12 * abs(energy[0])
    resampled = solution.evaluate(solution.samples.t[::97])
    for name in (*SIGNALS, "z"):
        # A Hermite spline passes through its nodes exactly, up to rounding of O(1) values.
        np.testing.assert_allclose(resampled[name], solution.samples[name][::97], rtol=0, atol=1e-14)
    # Between nodes the Hermite rates must be the model's: midpoints of the slow signals agree
    # with a run of half the step to O(h^4) (measured 6.1e-13 (z), 6.6e-14 (phi), 1.1e-11 (v),
    # 1.6e-13 (omega), this test printing the maxima; 1e-10 is 9x the largest); a wrong rate
    # would leave O(h^2) ~ 1e-5. z1 and z2 alone also carry the O(mu^2) fast mode (~1e-9 at
    # h omega_j = 1, unresolved by the spline), so they are checked through z = z1 + z2.
    fine = run(t_end=1.0, dt=0.5 * solution.h)
    mid = fine.samples.t[1:-1:2]
    coarse = solution.evaluate(mid)
    for name in ("z", "phi", "v", "omega"):
        assert np.max(np.abs(coarse[name] - fine.samples[name][1:-1:2])) <= 1e-10, name
    assert solution.source == "mujoco" and solution.diverged_at is None


def test_run_is_independent_of_physical_units():
    canonical = run(t_end=3.0)
    scaled = run(t_end=3.0, scales=Scales(mass=2.5, length=0.3, stiffness=40.0))
    assert scaled.h == pytest.approx(canonical.h, rel=1e-12)
    # Same dimensionless problem; unit conversions round at 1e-16 per step, and the bodies'
    # tiny hinge inertia (floored at 1e-13 kg m^2) differs by ~1e-12 m L_s^2 between units:
    # measured 2.5e-13 (this test, printing it); 3e-12 is 12x.
    assert max_difference(scaled, canonical, SIGNALS) <= 3e-12


def test_turning_point_bounds_the_chain_force():
    solution = run(t_end=2 * SWING)
    turning = turning_point(FIG6, STATE, mu=solution.mu)
    z2r = FIG6.static_elongations[1]
    c2, spring2 = FIG6.chain.stiffnesses[1], FIG6.chain.springs[1]
    force = c2 * spring2.force(z2r + solution.samples["z2"])
    # Conservative by construction (energy conservation with cos phi = 1): the bound's force
    # exceeds the motion's largest, but not wildly (measured 0.808 vs 0.715, weight 0.49).
    assert np.max(force) <= turning.force
    assert turning.force < 1.5 * np.max(force)


def test_dt_over_the_limit_diverges_and_is_detected(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs warnings to MUJOCO_LOG.TXT
    limit = run(t_end=0.1).stability_limit

    def attempt(factor):
        return run(t_end=5.0, skip_checks=True, dt=factor * limit)

    # The oscillator's RK4 limit holds here too (the junction mode is the same): 10% over it the
    # run blows up (measured at tau = 0.55), 2% under it stays bounded.
    blown = attempt(1.1)
    assert blown.diverged_at is not None and blown.diverged_at < 5.0
    assert np.all(np.isfinite(blown.samples["z1"])) and blown.t_end < blown.diverged_at
    assert attempt(0.98).diverged_at is None
