"""Shared fixtures: the paper's two oscillator cases and their reference solutions, the CLI runs
of the presets, the synthetic recording, and the callback-leak check of every test."""

import atexit
import contextlib
import dataclasses
import io
import os
import shutil
import signal
import tempfile
from pathlib import Path

import pytest
from callback_checks import assert_nothing_installed
from helpers import run_preset, write_synthetic_recording

from harness.cli import main
from harness.report.section import Section
from harness.report.validate import Report
from harness.solvers.msm import oscillator as msm
from harness.systems.oscillator.params import PRESETS
from harness.solvers.reference.oscillator import solve_reference

# Tests send SIGINT to the CLI in subprocesses (tests/test_signals.py and others). A shell starts a
# background job with SIGINT ignored, and an ignored signal stays ignored across exec, so CLI
# children of a backgrounded pytest would never see it (Python installs its KeyboardInterrupt
# handler only where SIGINT is not ignored at start). Catching it here gives the children the
# default again; a Ctrl-C at a terminal still interrupts pytest.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

# Tests never read or write the user's cache folder (~/.cache/harness): a folder of this session
# unless the caller chose one. Set at import, so that CLI subprocesses inherit it.
if not os.environ.get("HARNESS_CACHE"):
    os.environ["HARNESS_CACHE"] = tempfile.mkdtemp(prefix="harness-test-cache-")
    atexit.register(shutil.rmtree, os.environ["HARNESS_CACHE"], ignore_errors=True)


#: Session fixtures that cost tens of seconds: every test that uses one runs on the same xdist
#: worker (``--dist loadgroup`` in pyproject.toml), so that each is built once per run.
SHARED_EXPENSIVE = ("quick_report",)


@pytest.hookimpl(tryfirst=True)  # before xdist's own hook reads the xdist_group marks
def pytest_collection_modifyitems(items):
    for item in items:
        for name in SHARED_EXPENSIVE:
            if name in getattr(item, "fixturenames", ()):
                item.add_marker(pytest.mark.xdist_group(name))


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


@dataclasses.dataclass(frozen=True)
class QuickReport:
    """The session's ``harness validate --quick --no-snapshots``: its folder, what it printed, and
    the `Report` the report runner returned (the sections' numbers with NaN kept, unlike
    report.json)."""

    out: Path
    report: Report
    stdout: str

    def section(self, key: str) -> Section:
        (section,) = [section for section in self.report.sections if section.key == key]
        return section


@pytest.fixture(scope="session")
def quick_report(tmp_path_factory) -> QuickReport:
    """Built once per session, through the CLI: every test that only reads a quick section's
    numbers, figures or recordings reads them here instead of building the section again."""
    from harness.report import validate as runner

    returned = []

    def keep(*args, **kwargs):
        report = build(*args, **kwargs)
        returned.append(report)
        return report

    build, out, stdout = runner.validate, tmp_path_factory.mktemp("report") / "quick", io.StringIO()
    with pytest.MonkeyPatch.context() as patch, contextlib.redirect_stdout(stdout):
        patch.setattr(runner, "validate", keep)
        status = main(["validate", "--quick", "--out", str(out), "--no-snapshots"])
    assert status == 0
    (report,) = returned
    return QuickReport(out, report, stdout.getvalue())
