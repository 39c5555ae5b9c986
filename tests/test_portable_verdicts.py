"""Verdicts independent of the CPU (issue 16, part 1): a baseline made on one machine passes
`harness check` where only round-off differs, and fails where the physics changed.

(a) the check in a child process that runs numpy's baseline loops only (every entry of its
CPU dispatch disabled) and numba's generic CPU; (b) the check of a run whose initial state moved
by 4 ulp; (c) the check with the stiffness ratio moved by 1e-6 relative.
"""

from __future__ import annotations

import dataclasses
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.core.case import ScaledCase
from harness.regression.baseline import baseline_path, read_baseline
from harness.regression.check import CheckStatus, compare_run, new_signals
from harness.runs.api import execute
from harness.runs.registry import runner_of
from harness.runs.scenario import load_scenario

#: fig2b over 1.5 periods: every signal swings through its extremes, and the run takes seconds.
SCENARIO = 'format_version = 1\nsystem = "oscillator"\npreset = "fig2b"\n[run]\nperiods = 1.5\n'
#: The preset's stiffness ratio (harness/scenarios/fig2b.toml).
FIG2B_LAM = 0.1

#: Run in the child: assert that numpy's dispatch and numba's host CPU are off, then check the
#: parent's baseline and save the child's own baseline of the same scenario for the bit comparison.
CHILD = """
import sys
import numba
from numpy._core import _multiarray_umath
from numpy.lib.introspect import opt_func_info
on = [name for name in _multiarray_umath.__cpu_dispatch__ if _multiarray_umath.__cpu_features__.get(name)]
assert not on, f"numpy dispatch targets still enabled: {on}"
chosen = {target["current"] for kernels in opt_func_info().values() for target in kernels.values()}
assert all(choice.startswith("baseline") for choice in chosen), f"numpy kernels not at baseline: {chosen}"
assert numba.config.CPU_NAME == "generic", numba.config.CPU_NAME
from harness.cli import main
scenario, baselines, out, own = sys.argv[1:]
status = main(["check", scenario, "--baselines", baselines, "--out", out, "--workers", "1"])
assert main(["baseline", scenario, "--out", own, "--workers", "1"]) == 0
sys.exit(status)
"""


def _cpu_name() -> str:
    """The CPU's model name (Linux /proc/cpuinfo), else what `platform` knows."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


@pytest.fixture(scope="module")
def baselined(tmp_path_factory) -> tuple[Path, Path]:
    """The short fig2b scenario and its baseline, made in this process."""
    folder = tmp_path_factory.mktemp("portable")
    scenario = folder / "portable.toml"
    scenario.write_text(SCENARIO)
    assert main(["baseline", str(scenario), "--out", str(folder / "golden"), "--workers", "1"]) == 0
    return scenario, folder / "golden"


def test_a_baseline_passes_its_check_under_numpys_baseline_loops_and_numbas_generic_cpu(baselined, tmp_path):
    from numpy._core import _multiarray_umath

    scenario, golden = baselined
    environment = {
        **os.environ,
        "NPY_DISABLE_CPU_FEATURES": " ".join(_multiarray_umath.__cpu_dispatch__),
        "NUMBA_CPU_NAME": "generic",
    }
    own = tmp_path / "child"
    child = subprocess.run(
        [sys.executable, "-c", CHILD, str(scenario), str(golden), str(tmp_path / "out"), str(own)],
        env=environment,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert child.returncode == 0, child.stdout + child.stderr
    assert "portable: passed" in child.stdout
    parent = read_baseline(baseline_path(golden, load_scenario(scenario)))
    theirs = read_baseline(baseline_path(own, load_scenario(scenario)))
    assert set(theirs.signals) == set(parent.signals)
    differing = [key for key in parent.signals if not np.array_equal(parent.signals[key], theirs.signals[key])]
    if not differing:
        pytest.skip(
            f"on this CPU ({_cpu_name()}) no stored series differs in its bits between numpy's dispatched and "
            f"baseline loops (and numba's host and generic CPU): the check passed but exercised no difference"
        )


def test_a_run_whose_initial_state_moved_by_4_ulp_passes_its_check(baselined):
    scenario_path, golden = baselined
    scenario = load_scenario(scenario_path)
    baseline = read_baseline(baseline_path(golden, scenario))
    prepared = scenario.prepare()
    case = prepared.scaled.case
    b0 = case.initial.b0
    nudged_b0 = b0 + 4 * np.spacing(b0)
    initial = dataclasses.replace(case.initial, b0=nudged_b0)
    scaled = ScaledCase(dataclasses.replace(case, initial=initial), prepared.scaled.scales)
    nudged = runner_of(prepared).prepare(scaled, prepared.options)
    assert nudged.state.z0 != prepared.state.z0, "the nudge must reach the initial state"
    run = execute(nudged)
    moved = new_signals(run, baseline.tau, baseline.signals)
    assert any(not np.array_equal(moved[key], baseline.signals[key]) for key in baseline.signals), "nothing moved"
    check = compare_run(scenario, baseline, run)
    assert check.status is CheckStatus.PASSED, (check.signals, check.regressions)


def test_a_stiffness_ratio_moved_by_1e_6_relative_fails_its_check_naming_the_signal(baselined, tmp_path, capsys):
    scenario, golden = baselined
    lam = FIG2B_LAM * (1 + 1e-6)
    status = main(
        ["check", str(scenario), "--baselines", str(golden), "--out", str(tmp_path), "--workers", "1", "--json", "--set", f"lam={lam!r}"]
    )
    report = json.loads(capsys.readouterr().out)
    assert status == 1 and report[0]["status"] == "regressed"
    failing = {failure["key"] for failure in report[0]["signals"]}
    # z1 = F/c1 with c1 = (1 + lam)/lam: its share of x moves by 1e-6/(1 + lam) = 9.1e-7 relative,
    # and the period by O(1e-7), so x near its zero crossings (tube 2e-9 there: abs + rel * nominal)
    # leaves by the phase shift (measured excess 4.2e-8 for x, 3.5e-9 for z1).
    assert {"reference/x", "reference/z1"} <= failing, report[0]
    assert failing <= set(read_baseline(baseline_path(golden, load_scenario(scenario))).signals)
