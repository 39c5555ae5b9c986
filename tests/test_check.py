"""Golden baselines and `harness check` (issue 9, parts 2 and 3)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import harness
from harness.cli import main
from harness.regression import check as check_module
from harness.regression.baseline import read_baseline
from harness.regression.check import compare_metrics, new_signals
from harness.regression.tube import check_signal
from harness.runs.scenario import HASH_VERSION, Tolerances, load_scenario

SCENARIO = 'format_version = 1\nsystem = "oscillator"\npreset = "fig2b"\n[run]\nperiods = 3\n'


@pytest.fixture(scope="module")
def baselined(tmp_path_factory):
    """A 3-period fig2b scenario and its fresh baseline."""
    folder = tmp_path_factory.mktemp("check")
    scenario = folder / "case.toml"
    scenario.write_text(SCENARIO)
    assert main(["baseline", str(scenario), "--out", str(folder / "golden"), "--workers", "1"]) == 0
    return scenario, folder / "golden"


def _check(scenario: Path, golden: Path, tmp_path: Path, capsys, *extra: str) -> tuple[int, list[dict]]:
    status = main(["check", str(scenario), "--baselines", str(golden), "--out", str(tmp_path), "--workers", "1", "--json", *extra])
    captured = capsys.readouterr()
    return status, (json.loads(captured.out) if captured.out.strip() else [])


def test_an_unchanged_scenario_passes_bit_for_bit_against_its_fresh_baseline(baselined, tmp_path, capsys):
    scenario, golden = baselined
    status, report = _check(scenario, golden, tmp_path, capsys)
    assert status == 0 and report[0]["status"] == "passed" and not report[0]["improvements"]
    baseline = read_baseline(golden / "case.npz")
    run = harness.run("fig2b", periods=3)
    for key, values in new_signals(run, baseline.tau, baseline.signals).items():
        np.testing.assert_array_equal(values, baseline.signals[key])


def test_the_baseline_file_is_small_deterministic_and_read_by_numpy_alone(baselined, tmp_path):
    scenario, golden = baselined
    path = golden / "case.npz"
    assert path.stat().st_size <= 300_000
    with np.load(path, allow_pickle=False) as data:
        assert {"tau", "reference/x", "mujoco/z1", "metric_names", "metric_values", "metadata"} <= set(data.files)
        metadata = json.loads(data["metadata"].item())
    assert metadata["scenario_hash"] == load_scenario(scenario).hash
    assert metadata["hash_version"] == HASH_VERSION
    assert set(metadata["manifest"]) == set(data.files) - {"metadata"}  # every array, listed
    assert {"harness", "mujoco", "numpy", "scipy"} <= set(metadata["versions"])
    assert main(["baseline", str(scenario), "--out", str(tmp_path), "--workers", "1"]) == 0
    assert (tmp_path / "case.npz").read_bytes() == path.read_bytes()


def test_a_one_percent_stiffness_change_fails_where_and_by_how_much_it_should(baselined, tmp_path, capsys):
    scenario, golden = baselined
    status, report = _check(scenario, golden, tmp_path, capsys, "--set", "lam=0.101")
    assert status == 1 and report[0]["status"] == "regressed"
    failures = {f["key"]: f["result"] for f in report[0]["signals"]}
    assert {"reference/x", "mujoco/x"} <= set(failures)
    # The report's worst point is where the changed motion is farthest outside the tube.
    baseline = read_baseline(golden / "case.npz")
    changed = harness.run("fig2b", periods=3, overrides={"lam": 0.101})
    new = new_signals(changed, baseline.tau, ["reference/x"])["reference/x"]
    tolerances = load_scenario(scenario).tolerances
    excess = np.abs(new - baseline.signals["reference/x"]) - (
        tolerances.abs + tolerances.rel * np.maximum(np.abs(baseline.signals["reference/x"]), tolerances.nominal)
    )
    worst = int(np.nanargmax(excess))
    assert failures["reference/x"]["worst_tau"] == baseline.tau[worst]
    assert failures["reference/x"]["worst_excess"] == pytest.approx(excess[worst], rel=1e-12)
    assert (tmp_path / "case.check.rrd").exists()


def test_a_baseline_of_an_edited_scenario_is_reported_as_made_from_another_scenario(baselined, tmp_path, capsys):
    scenario, golden = baselined
    edited = tmp_path / "case.toml"
    edited.write_text(SCENARIO.replace("periods = 3", "periods = 4"))
    assert main(["check", str(edited), "--baselines", str(golden), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "baseline made from another scenario" in err and f"re-run harness baseline {edited} --out {golden}" in err


@pytest.mark.parametrize("damage", ["truncated", "garbage", "missing"])
def test_a_corrupt_truncated_or_missing_baseline_is_a_clear_error(damage, baselined, tmp_path, capsys):
    scenario, golden = baselined
    folder = tmp_path / "golden"
    folder.mkdir()
    if damage == "truncated":
        (folder / "case.npz").write_bytes((golden / "case.npz").read_bytes()[:5000])
    elif damage == "garbage":
        (folder / "case.npz").write_bytes(b"not a zip")
    assert main(["check", str(scenario), "--baselines", str(folder), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert ("not found" if damage == "missing" else "not a readable harness baseline") in err


def test_a_scenario_that_fails_to_run_exits_3_not_as_a_regression(baselined, tmp_path, capsys, monkeypatch):
    scenario, golden = baselined

    def crash(prepared):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(check_module, "_execute", crash)
    status, report = _check(scenario, golden, tmp_path, capsys)
    assert status == 3 and report[0]["status"] == "failed_to_run" and "No space left" in report[0]["error"]


def test_a_set_name_no_scenario_knows_is_refused(baselined, tmp_path, capsys):
    scenario, golden = baselined
    assert main(["check", str(scenario), "--baselines", str(golden), "--set", "w=0.5", "--out", str(tmp_path)]) == 2
    assert "--set names must be known to some scenario" in capsys.readouterr().err


# --- the tube ------------------------------------------------------------------------------------

TAU = np.linspace(0.0, 4.0 * math.pi, 801)


def test_a_tiny_phase_shift_at_a_zero_crossing_passes_with_a_time_tolerance_only():
    baseline = np.cos(TAU)
    shifted = np.cos(TAU - 1e-3)  # at each zero crossing the value moves by the full 1e-3
    strict = Tolerances(abs=1e-6, rel=1e-6, nominal=1e-3, time=0.0)
    assert not check_signal(TAU, baseline, shifted, strict).passed
    # Grid step 0.0157: one step of time tolerance covers the 1e-3 shift.
    assert check_signal(TAU, baseline, shifted, Tolerances(abs=1e-6, rel=1e-6, nominal=1e-3, time=0.016)).passed


def test_near_zero_signals_are_held_to_the_nominal_floor_not_to_nothing():
    baseline = 1e-14 * np.sin(TAU)
    noisy = baseline + 3e-12 * np.cos(5.0 * TAU)
    # Without a floor, rel * |b| ~ 1e-20 and abs alone decide.
    assert not check_signal(TAU, baseline, noisy, Tolerances(abs=0.0, rel=1e-6, nominal=1e-300)).passed
    assert check_signal(TAU, baseline, noisy, Tolerances(abs=0.0, rel=1e-6, nominal=1e-3)).passed


def test_a_signal_that_ends_early_is_outside_its_tube():
    new = np.sin(TAU)
    new[700:] = np.nan
    result = check_signal(TAU, np.sin(TAU), new, Tolerances())
    assert not result.passed and result.outside == 101


def test_error_metrics_regress_by_factor_with_a_floor_and_improvements_are_reported():
    tolerances = Tolerances(metric_factor=2.0, metric_floor=1e-12)
    baseline = {"mujoco/energy_drift": 1e-15, "mujoco/errors/x": 1e-4, "msm/errors/x": 0.2, "reference/period": 5.65}
    new = {"mujoco/energy_drift": 2e-15, "mujoco/errors/x": 1e-4, "msm/errors/x": 0.01, "reference/period": 5.65}
    regressions, improvements = compare_metrics(baseline, new, tolerances)
    assert regressions == [] and [f.key for f in improvements] == ["msm/errors/x"]
    worse = {**new, "mujoco/errors/x": 2.1e-4, "reference/period": 5.66}
    regressions, _ = compare_metrics(baseline, worse, tolerances)
    assert [f.key for f in regressions] == ["mujoco/errors/x", "reference/period"]


def test_an_improvement_passes_with_a_hint_to_rebaseline():
    from harness.regression.check import (
        CheckStatus,
        MetricFinding,
        ScenarioCheck,
        exit_status,
        report_lines,
    )

    check = ScenarioCheck(
        "case",
        CheckStatus.PASSED,
        improvements=(MetricFinding("msm/errors/x", 0.2, 0.01, 0.4),),
        baseline_versions={"mujoco": "4.0.0"},
        versions={"mujoco": "4.1.0"},
    )
    lines = report_lines([check])
    assert exit_status([check]) == 0
    assert any("re-baseline" in line for line in lines)
    assert any("4.0.0" in line and "4.1.0" in line for line in lines)  # both sets of versions named


def test_several_scenarios_run_on_a_process_pool_with_the_same_verdicts(tmp_path, capsys):
    for lam in ("0.1", "0.2"):
        (tmp_path / f"lam{lam}.toml").write_text(SCENARIO.replace("[run]", f"[parameters]\nlam = {lam}\n[run]").replace("periods = 3", "periods = 1"))
    golden = tmp_path / "golden"
    assert main(["baseline", str(tmp_path), "--out", str(golden), "--workers", "2"]) == 0
    capsys.readouterr()
    pooled = main(["check", str(tmp_path), "--baselines", str(golden), "--out", str(tmp_path), "--workers", "2", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert pooled == 0 and [r["status"] for r in report] == ["passed", "passed"]
    argv = ["check", str(tmp_path), "--baselines", str(golden), "--set", "alpha1=2.0", "--out", str(tmp_path)]
    assert main([*argv, "--workers", "2", "--json"]) == 1
    assert [r["status"] for r in json.loads(capsys.readouterr().out)] == ["regressed", "regressed"]
