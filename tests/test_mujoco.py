"""MuJoCo model, native passive callback and its installation, MuJoCo runs."""

from __future__ import annotations

import ctypes
import math
import threading

import mujoco
import numpy as np
import pytest

from callback_checks import assert_nothing_installed
from helpers import max_difference, run_mujoco

from harness.solvers.mujoco import callback
from harness.core.errors import OptionError
from harness.solvers.mujoco.options import STABILITY_LIMIT, Integrator, MujocoOptions, SlowStart, Stiffness
from harness.solvers.mujoco.oscillator import build_model
from harness.systems.oscillator.params import OscillatorParams, Scales

FIG2A = (OscillatorParams(lam=8.0, alpha1=0.8, alpha2=1.4), 0.9)
FIG2B = (OscillatorParams(lam=0.1, alpha1=1.9, alpha2=1.4), 0.55)
SIGNALS = ("z1", "z2", "x", "v")


def run(case, *, t_end=4 * math.pi, **options):
    params, x0 = case
    return run_mujoco(params, x0, t_end=t_end, **options)


GENERIC_XML = """
<mujoco>
  <size nuser_jnt="{nuser}"/>
  <worldbody>
    <body>
      <joint name="slide" type="slide" user="{user_slide}"/>
      <geom size=".1"/>
      <body>
        <joint name="hinge" type="hinge" user="{user_hinge}"/>
        <joint name="untagged" type="slide" user="{user_other}"/>
        <geom size=".1"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def generic_model(tag: float = callback.SPRING_TAG, nuser: int = 4) -> mujoco.MjModel:
    users = {"user_slide": f"{tag!r} 2 3 0.1", "user_hinge": f"{tag!r} 5 7 -0.05", "user_other": "1 5 7 0"}
    if nuser == 0:
        users = dict.fromkeys(users, "")
    return mujoco.MjModel.from_xml_string(GENERIC_XML.format(nuser=nuser, **users))


def passive_forces(model: mujoco.MjModel, install) -> np.ndarray:
    with install():
        data = mujoco.MjData(model)
        data.qpos[:] = (0.3, 0.2, 0.4)
        mujoco.mj_forward(model, data)
        return data.qfrc_passive.copy()


@pytest.mark.parametrize("install", [callback.native_callback, callback.python_callback])
def test_callback_applies_the_cubic_law_to_tagged_scalar_joints(install):
    forces = passive_forces(generic_model(), install)
    z_slide, z_hinge = 0.3 + 0.1, 0.2 - 0.05
    expected = [-(2 * z_slide + 3 * z_slide**3), -(5 * z_hinge + 7 * z_hinge**3), 0.0]
    # One multiply-add chain per joint: a few ulps of O(1) forces.
    np.testing.assert_allclose(forces, expected, rtol=0, atol=1e-15)


@pytest.mark.parametrize("model", [generic_model(tag=1.0), generic_model(nuser=0)], ids=["tag-absent", "no-user-data"])
def test_callback_leaves_untagged_models_alone(model):
    assert np.all(passive_forces(model, callback.native_callback) == 0.0)


def test_native_callback_is_installed_as_a_c_pointer():
    with callback.native_callback():
        # A CFunc object would be accepted too, but as a slow Python callable.
        assert isinstance(mujoco.get_mjcb_passive(), ctypes._CFuncPtr)


@pytest.mark.parametrize("case", [FIG2A, FIG2B], ids=["fig2a", "fig2b"])
def test_callback_matches_native_polynomial_stiffness(case):
    ours = run(case, stiffness=Stiffness.CALLBACK)
    native = run(case, stiffness=Stiffness.NATIVE_POLYNOMIAL)
    # Same law, same integrator: only the rounding of k Z + k Lambda Z^3 differs: measured
    # 1.2e-14 (fig2a) and 2.3e-15 (fig2b) over two periods (this test, printing it); 1e-13 is 8x.
    assert max_difference(ours, native, SIGNALS) <= 1e-13


def test_python_callback_matches_native_callback():
    ours = run(FIG2A, stiffness=Stiffness.CALLBACK, t_end=2.0)
    python = run(FIG2A, stiffness=Stiffness.PYTHON_CALLBACK, t_end=2.0)
    # Same floating-point expression in both, up to evaluation order: rounding only, measured
    # 1.7e-15 (this test, printing it); 2e-14 is 12x.
    assert max_difference(ours, python, SIGNALS) <= 2e-14


def test_run_is_independent_of_physical_units():
    canonical = run(FIG2B, t_end=3.0)
    scaled = run(FIG2B, t_end=3.0, scales=Scales(mass=2.5, length=0.3, stiffness=40.0))
    assert scaled.h == pytest.approx(canonical.h, rel=1e-12)
    # The dimensionless problem is identical; unit conversions round at 1e-16 per step: measured
    # 7.8e-16 (this test, printing it); 1e-14 is 13x.
    assert max_difference(scaled, canonical, SIGNALS) <= 1e-14


def test_energy_is_conserved_and_interpolation_hits_the_samples():
    solution = run(FIG2A)
    energy = solution.samples["energy"]
    # RK4 at h omega_j = 1 on a conservative system: measured drift 9.4e-13 relative over two
    # periods (this test, printing it); 1e-11 is 11x.
    assert np.ptp(energy) <= 1e-11 * energy[0]
    resampled = solution.evaluate(solution.samples.t[::97])
    for name in SIGNALS:
        # A Hermite spline passes through its nodes exactly, up to rounding of O(1) values.
        np.testing.assert_allclose(resampled[name], solution.samples[name][::97], rtol=0, atol=1e-14)
    assert solution.source == "mujoco" and solution.diverged_at is None


def test_first_order_start_leaves_a_smaller_fast_mode_than_balance():
    first = run(FIG2A, t_end=1.0, slow_start=SlowStart.FIRST_ORDER)
    balance = run(FIG2A, t_end=1.0, slow_start=SlowStart.BALANCE)
    # BALANCE misplaces the junction by delta = O(mu) (measured 7.9e-6 at mu = 1e-4); the
    # first-order start leaves O(mu^2) plus RK4 error (measured 2.0e-9). Demand 100x.
    assert first.fast_mode_amplitude < 1e-2 * balance.fast_mode_amplitude
    assert balance.fast_mode_amplitude > 1e-6


def test_dt_over_the_stability_limit_is_refused_with_the_limit():
    reference = run(FIG2A, t_end=0.1)
    dt = 1.01 * reference.stability_limit
    with pytest.raises(OptionError, match=rf"dt must be in \(0, {reference.stability_limit:.6g}\] .*got {dt!r}"):
        run(FIG2A, dt=dt)
    assert_nothing_installed()
    assert reference.stability_limit == pytest.approx(STABILITY_LIMIT[Integrator.RK4] * reference.h)


@pytest.mark.parametrize("mu", [0.0, 1.0, -1e-4, math.nan, "x"])
def test_mu_out_of_range_is_refused(mu):
    with pytest.raises(OptionError, match="mu must be"):
        MujocoOptions(mu=mu)


@pytest.mark.parametrize("dt", [0.0, -1.0, math.inf])
def test_bad_dt_is_refused(dt):
    with pytest.raises(OptionError, match="dt must be"):
        MujocoOptions(dt=dt)


@pytest.mark.parametrize("integrator", list(Integrator))
def test_stability_limit_is_where_runs_start_to_diverge(integrator, tmp_path, monkeypatch):
    # MuJoCo's default handler would log the divergence warning to MUJOCO_LOG.TXT in the
    # working directory; the runs capture warnings instead (callback.captured_warnings).
    monkeypatch.chdir(tmp_path)
    limit = STABILITY_LIMIT[integrator] * run(FIG2A, t_end=0.1).h

    def diverged(factor: float):
        return run(FIG2A, t_end=2.0, skip_checks=True, integrator=integrator, dt=factor * limit)

    # 10% over the limit the fast mode grows by > 1.3x per step near the turning point,
    # where the run starts (measured blow-up at tau ~ 0.34 for RK4, 0.16 for Euler).
    blown = diverged(1.1)
    assert blown.diverged_at is not None and blown.diverged_at < 2.0
    assert np.all(np.isfinite(blown.samples["x"])) and blown.t_end < blown.diverged_at
    # 2% under the limit every integrator stays bounded.
    assert diverged(0.98).diverged_at is None
    assert any("unstable" in message for message in callback.recent_warnings())
    assert list(tmp_path.iterdir()) == [] and mujoco.get_mju_user_warning() is None


def test_model_disables_auto_reset_and_sets_masses():
    params, _ = FIG2A
    physical = params.to_physical(Scales(mass=3.0, length=0.5, stiffness=2.0))
    model = build_model(physical, MujocoOptions(mu=1e-3), h=0.01)
    # With auto-reset MuJoCo would restart a diverged run from qpos0 and hide the blow-up.
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET
    # No geom-derived mass: junction mu m, body m (world body first).
    np.testing.assert_array_equal(model.body_mass, [0.0, 3e-3, 3.0])
    np.testing.assert_allclose(model.opt.timestep * physical.scales.omega, 0.01, rtol=1e-15)
    np.testing.assert_allclose(model.body_pos[1:, 0], [physical.L10, physical.L20], rtol=1e-15)


def test_exception_inside_with_uninstalls():
    with pytest.raises(ZeroDivisionError):
        with callback.native_callback():
            assert mujoco.get_mjcb_passive() is not None
            1 / 0
    assert_nothing_installed()


def test_mixing_native_and_python_callbacks_is_refused():
    with callback.native_callback():
        with pytest.raises(RuntimeError, match="native passive callback is installed"):
            with callback.python_callback():
                pass
        assert callback.installed_callback_count() == 1


def test_nested_and_threaded_users_keep_the_callback_until_the_last_leaves():
    threads = 4
    barrier = threading.Barrier(threads)
    seen: list[int] = []
    lock = threading.Lock()

    def user():
        with callback.native_callback():
            barrier.wait(timeout=30)
            with lock:
                seen.append(callback.installed_callback_count())
            barrier.wait(timeout=30)

    with callback.native_callback():
        with callback.native_callback():
            assert callback.installed_callback_count() == 2
        workers = [threading.Thread(target=user) for _ in range(threads)]
        for worker in workers:
            worker.start()
        for worker in workers:
            worker.join()
        assert seen == [threads + 1] * threads
        # Every thread has left; the outer block still holds it.
        assert callback.installed_callback_count() == 1 and mujoco.get_mjcb_passive() is not None
    assert_nothing_installed()


def test_concurrent_runs_match_serial_runs():
    serial = [run(FIG2A, t_end=1.0), run(FIG2B, t_end=1.0)]
    results = [None, None]

    def worker(i, case):
        results[i] = run(case, t_end=1.0)

    workers = [threading.Thread(target=worker, args=(i, case)) for i, case in enumerate((FIG2A, FIG2B))]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    for alone, together in zip(serial, results):
        # Deterministic arithmetic: a run must not see the other's state.
        assert max_difference(alone, together, SIGNALS) == 0.0
