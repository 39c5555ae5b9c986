"""Shared fixtures: the paper's two oscillator cases and their reference solutions, the CLI runs
of the presets, the synthetic recording, and the callback-leak check of every test."""

import pytest
from callback_checks import assert_nothing_installed
from helpers import run_preset, write_synthetic_recording

from harness.solvers.msm import oscillator as msm
from harness.systems.oscillator.params import PRESETS
from harness.solvers.reference.oscillator import solve_reference


@pytest.fixture(scope="session", params=["fig2a", "fig2b"])
def preset_case(request):
    return PRESETS[request.param]


@pytest.fixture(scope="session")
def preset_reference(preset_case):
    """10 exact periods of the reference from the preset's (31)-(32) initial state."""
    params = preset_case.params
    state = msm.initial_state(params, preset_case.initial)
    chain = params.chain
    from harness.systems.oscillator import exact

    period = exact.period(chain, exact.turning_point(chain, x0=state.z0, v0=state.v0))
    return solve_reference(chain, x0=state.z0, v0=state.v0, t_end=10 * period)


@pytest.fixture(scope="session")
def fig2b_run(tmp_path_factory):
    """`helpers.CliRun` of ``harness run oscillator --preset fig2b --periods 2 --json``."""
    return run_preset("oscillator", "fig2b", tmp_path_factory.mktemp("fig2b"))


@pytest.fixture(scope="session")
def fig6_run(tmp_path_factory):
    """`helpers.CliRun` of ``harness run pendulum --preset fig6 --periods 2 --json``."""
    return run_preset("pendulum", "fig6", tmp_path_factory.mktemp("fig6"))


@pytest.fixture(scope="session")
def synthetic_recording(tmp_path_factory):
    """Path of `helpers.write_synthetic_recording`; read it, do not change it."""
    return write_synthetic_recording(tmp_path_factory.mktemp("recording") / "run.rrd")


@pytest.fixture(autouse=True)
def no_callback_left():
    """Every test starts and must end with no passive callback: one left behind would act on
    every later model in the process."""
    assert_nothing_installed()
    yield
    assert_nothing_installed()
