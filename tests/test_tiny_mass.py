"""The tiny junction mass (issue 10, section 6): MuJoCo batches, the error against mu, and MuJoCo
corrected to the goal of <= 1e-5 of the amplitude over the oscillator presets' full duration.

The study runs once, in the session's quick report (conftest's ``quick_report``: quick
resolution, the corrections always at full duration), and every test reads its numbers and
figures there.
"""

import dataclasses
import json
import math

import matplotlib.image
import numpy as np
import pytest

from harness.core.errors import OptionError
from harness.outputs.recording import read_recording
from harness.report import tiny_mass as report
from harness.solvers.mujoco.batch import run_batch
from harness.solvers.mujoco.options import Integrator, MujocoOptions, Stiffness
from harness.solvers.mujoco.oscillator import oscillator_job
from harness.solvers.mujoco.pendulum import pendulum_job
from harness.studies import tiny_mass as study


@pytest.fixture(scope="module")
def quick_study(quick_report):
    """The numbers of `study.tiny_mass_study` at `study.QUICK`, as the quick report's section has them."""
    return quick_report.section(report.KEY).numbers


def _jobs():
    """Oscillator runs of three lengths, integrators and masses, a pendulum, and a run past RK4's limit."""
    jobs = []
    for preset, mu, integrator, dt_fraction in (
        ("fig2a", 1e-3, Integrator.RK4, None),
        ("fig2a", 1e-2, Integrator.EULER, 0.7),
        ("fig2b", 1e-4, Integrator.IMPLICITFAST, None),
    ):
        prepared = study.prepare_case(preset, periods=1.0, mu=mu, integrator=integrator)
        dt = None if dt_fraction is None else dt_fraction * prepared.timestep.limit
        options = MujocoOptions(mu=mu, integrator=integrator, dt=dt)
        jobs.append(
            oscillator_job(
                prepared.scaled.physical,
                x0=prepared.state.z0,
                v0=prepared.state.v0,
                t_end=prepared.t_end,
                options=options,
            )
        )
    prepared = study.prepare_case("fig6", periods=1.0, mu=1e-3)
    jobs.append(
        pendulum_job(
            prepared.scaled.physical, state=prepared.state, t_end=prepared.t_end, options=MujocoOptions(mu=1e-3)
        )
    )
    prepared = study.prepare_case("fig2a", periods=1.0, mu=1e-3)
    beyond = MujocoOptions(mu=1e-3, dt=1.05 * prepared.timestep.limit)
    jobs.append(
        oscillator_job(
            prepared.scaled.physical,
            x0=prepared.state.z0,
            v0=prepared.state.v0,
            t_end=prepared.t_end,
            options=beyond,
            skip_checks=True,
        )
    )
    return jobs


def test_rollout_batch_equals_the_serial_runs_bit_for_bit(monkeypatch):
    jobs = _jobs()
    assert len({job.steps for job in jobs}) == len(jobs)  # every round boundary is exercised
    # Rounds shorter than the shortest job: every run continues from a rolled-out state.
    monkeypatch.setattr("harness.solvers.mujoco.batch.ROUND_STEPS", 97)
    serial = [job.run() for job in jobs]
    batched = run_batch(jobs, threads=2)
    for one, other in zip(serial, batched):
        assert one.steps == other.steps
        # The run past the limit: the bound is crossed before MuJoCo warns, in both (measured).
        assert one.diverged_at == other.diverged_at
        assert np.array_equal(one.samples.t, other.samples.t)
        for name in one.samples.signals:
            assert np.array_equal(one.samples[name], other.samples[name]), name
        for name in one.rates:
            assert np.array_equal(one.rates[name], other.rates[name]), name
        assert one.fast_mode_amplitude == other.fast_mode_amplitude
    assert serial[-1].diverged_at is not None and all(s.diverged_at is None for s in serial[:-1])


def test_a_batch_refuses_the_python_callback_and_bad_thread_counts():
    (job, *_) = _jobs()
    with pytest.raises(OptionError, match="stiffness of a batched run must be one of"):
        run_batch([dataclasses.replace(job, stiffness=Stiffness.PYTHON_CALLBACK)])
    with pytest.raises(OptionError, match="threads must be a whole number >= 1, got 0"):
        run_batch([job], threads=0)


def test_richardson_weights_cancel_the_low_powers_of_mu():
    assert study.richardson_weights(2) == pytest.approx((-1.0, 2.0), abs=1e-15)
    assert study.richardson_weights(3) == pytest.approx((1 / 3, -2.0, 8 / 3), abs=1e-14)
    # x(mu) = 1 + 2 mu + 3 mu^2 + 4 mu^3: three runs leave exactly 4 mu^3 sum_k w_k 8^-k.
    mu, weights = 1e-3, study.richardson_weights(3)
    combined = sum(w * (1 + 2 * m + 3 * m**2 + 4 * m**3) for w, m in zip(weights, (mu, mu / 2, mu / 4)))
    assert combined - 1.0 == pytest.approx(4 * mu**3 * sum(w / 8**k for k, w in enumerate(weights)), rel=1e-6)


def test_mujoco_error_is_proportional_to_mu_with_slope_one(quick_study):
    assert [p["mu"] for p in quick_study["mass_sweeps"]["fig2a"]["points"]] == list(study.QUICK.mus)
    for preset, sweep in quick_study["mass_sweeps"].items():
        # First order in mu; O(mu^2) bends the line by ~mu <S> at mu = 1e-2. Measured (quick,
        # 3 periods, mu = 1e-2 ... 1e-4): fig2a 0.99936, fig2b 1.00027, fig6 0.99865.
        assert sweep["slope"] == pytest.approx(1.0, abs=3e-3), preset
        for point in sweep["points"]:
            if sweep["system"] == "oscillator":
                # The first-order law: measured / law 0.99841 ... 1.00114 (same runs).
                assert point["error"] == pytest.approx(point["predicted"], rel=3e-3), (preset, point["mu"])
            else:
                assert math.isnan(point["predicted"])


def test_timestep_error_has_each_integrators_order_and_the_limits_hold(quick_study):
    sweep = quick_study["step_sweep"]
    # Measured (fig2a, mu = 1e-3, 3 periods): RK4 3.86, Euler and implicitfast 1.01 (identical:
    # no damping for implicitfast to treat implicitly).
    assert sweep["orders"]["rk4"] == pytest.approx(4.0, abs=0.3)
    assert sweep["orders"]["euler"] == pytest.approx(1.0, abs=0.1)
    euler = [p for p in sweep["points"] if p["integrator"] == "euler"]
    implicit = [p for p in sweep["points"] if p["integrator"] == "implicitfast"]
    assert euler and [(p["h"], p["error"]) for p in euler] == [(p["h"], p["error"]) for p in implicit]
    for point in sweep["points"]:
        # Under the limit every run stays bounded; at 1.05 times it every one diverges.
        assert (point["diverged_at"] is not None) == (point["fraction"] > 1.0), point


@pytest.mark.parametrize("preset", study.OSCILLATOR_PRESETS)
def test_corrected_mujoco_meets_the_goal_at_the_oscillator_presets(quick_study, preset):
    correction = quick_study["corrections"][preset]
    assert correction["mu"] == study.GOAL_MU == 1e-3 and correction["periods"] == study.GOAL_PERIODS == 10
    errors = correction["errors"]
    # Measured at mu = 1e-3 over 10 periods: Richardson-3 2.3e-7 (fig2a), 3.9e-10 (fig2b); warped
    # 2.6e-6, 7.8e-8; rescaled 1.17e-5, 1.9e-6.
    assert errors[study.RICHARDSON3] <= study.GOAL
    assert errors[study.WARPED] <= study.GOAL
    # Raw MuJoCo is far from it, and the timestep is not what the corrections leave: halving
    # it changes every source by at most 4.6e-10 (fig2a), 3.7e-10 (fig2b) (measured).
    assert errors[study.MUJOCO] > 50 * study.GOAL
    assert max(correction["timestep_errors"].values()) < 1e-3 * study.GOAL
    if preset == "fig2b":
        assert errors[study.RESCALED] <= study.GOAL
    else:
        # The goal is missed here by the uniform rescaling: 1.169e-5 (measured), 9.99e-6 of it in
        # the first period already, a waveform error the x-dependent inertia makes, not drift.
        assert errors[study.RESCALED] == pytest.approx(1.169e-5, rel=0.02)
        assert correction["first_period_errors"][study.RESCALED] > 0.8 * errors[study.RESCALED]
        # Two runs leave "about 1e-4" (the issue): measured 1.40e-4.
        assert errors[study.RICHARDSON2] == pytest.approx(1.4e-4, rel=0.05)


def test_richardson_at_the_pendulum_removes_the_junction_error(quick_study):
    (correction,) = [c for c in quick_study["corrections"].values() if c["system"] == "pendulum"]
    errors = correction["errors"]
    # Measured at fig6, mu = 1e-3, 10 swings: raw 1.17e-2, two runs 3.4e-5 (2.9e-3 of raw), three
    # 3.5e-8 (1.0e-3 of two), the step's own part 1.6e-9.
    assert errors[study.MUJOCO] > 1e-2
    assert errors[study.RICHARDSON2] < 1e-2 * errors[study.MUJOCO]
    assert errors[study.RICHARDSON3] < 1e-2 * errors[study.RICHARDSON2]
    assert max(correction["timestep_errors"].values()) < 0.1 * errors[study.RICHARDSON3]
    assert study.RESCALED not in errors  # no law for the pendulum


def test_the_quick_section_draws_and_records_the_study(quick_report):
    section = quick_report.section(report.KEY)
    assert section.key == "tiny_mass"
    assert len(section.figures) == 3
    for figure in section.figures:
        image = matplotlib.image.imread(quick_report.out / figure.file)
        # Not blank: a drawn plot has many distinct colours and varies over the image.
        assert image.shape[0] > 100 and np.std(image[..., :3]) > 0.05, figure.file
        # Distinct colours as packed 24-bit integers (a PNG's levels are k / 255): the count of
        # np.unique over pixel rows, about 40 times faster.
        rgb = np.rint(image[..., :3].reshape(-1, 3) * 255).astype(np.uint32)
        assert len(np.unique(rgb[:, 0] << 16 | rgb[:, 1] << 8 | rgb[:, 2])) > 50, figure.file
    json.dumps(section.numbers)
    assert {g.name.split(",")[-1].strip() for g in section.goals} == set(study.OSCILLATOR_PRESETS)
    (missed,) = [g for g in section.goals if not g.met]
    assert "rescaled" in missed.name and missed.name.endswith("fig2a")
    (recording,) = section.recordings
    contents = read_recording(quick_report.out / recording)
    for source in ("reference", study.MUJOCO, *study.CORRECTED):
        assert f"/signals/x/{'base' if source == 'reference' else 'overlay'}/{source}" in contents.series
    fig2a = section.numbers["corrections"]["fig2a"]["errors"]
    assert f"three {fig2a[study.RICHARDSON3]:.3g}" in section.body  # the body quotes the study's numbers
