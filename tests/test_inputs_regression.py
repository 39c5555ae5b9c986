"""Hostile and damaged inputs to `harness baseline` and `harness check` (issue 15, rows 9-15 and
the "Baselines" bullets; issue 16, the baseline's hash version): each gets its exit status and
one clear line, and a damaged baseline never passes."""

from __future__ import annotations

import dataclasses
import errno
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import harness
from harness.cli import main
from harness.core.errors import OptionError
from harness.core.toml import shipped_scenarios
from harness.core.validation import available_cores
from harness.outputs import recording as recording_module
from harness.regression import check as check_module
from harness.regression.baseline import Baseline, read_baseline, write_baseline
from harness.regression.check import (
    CheckStatus,
    compare_run,
    record_regression,
    report_lines,
    require_workers,
)
from harness.runs.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = 'format_version = 1\nsystem = "oscillator"\npreset = "fig2b"\n[run]\nperiods = {periods}\n'


@pytest.fixture(scope="module")
def golden(tmp_path_factory):
    """A one-period fig2b scenario and its fresh baseline folder."""
    folder = tmp_path_factory.mktemp("regression")
    scenario = folder / "case.toml"
    scenario.write_text(SCENARIO.format(periods=1))
    assert main(["baseline", str(scenario), "--out", str(folder / "golden"), "--workers", "1"]) == 0
    return scenario, folder / "golden"


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def _hand_edit(source: Path, target: Path, edit) -> None:
    """What a user with numpy does: load every array, change some, save them all with np.savez."""
    with np.load(source, allow_pickle=False) as data:
        arrays = {key: data[key] for key in data.files}
    edit(arrays)
    target.parent.mkdir(parents=True, exist_ok=True)
    with open(target, "wb") as file:
        np.savez(file, **arrays)


def _nan_at_10(arrays):
    arrays["reference/x"] = arrays["reference/x"].copy()
    arrays["reference/x"][10] = np.nan


def _scaled(arrays):
    arrays["mujoco/x"] = arrays["mujoco/x"] * 1.0001


def _grid_and_signals_halved(arrays):
    for key in list(arrays):
        if key == "tau" or "/" in key:
            arrays[key] = arrays[key][: arrays[key].size // 2]


def _no_manifest(arrays):
    metadata = json.loads(arrays["metadata"].item())
    del metadata["manifest"]
    arrays["metadata"] = np.array(json.dumps(metadata))


DAMAGES = {
    # rows 9-12 of issue 15
    "signal key deleted": (lambda a: a.pop("mujoco/x"), "mujoco/x is in its manifest but not in the file"),
    "NaN in a signal": (_nan_at_10, "signal reference/x is not finite at 1 points"),
    "grid cut to half": (lambda a: a.update(tau=a["tau"][: a["tau"].size // 2]), "signal msm/x has shape"),
    "metric_values shortened": (
        lambda a: a.update(metric_values=a["metric_values"][:-1]),
        "one value per name",
    ),
    # edits that keep the file consistent: only the manifest sees them
    "an array edited, its manifest not": (_scaled, "mujoco/x does not match its SHA-256 in the manifest"),
    "grid and signals cut to half": (_grid_and_signals_halved, "x has shape"),
    "a signal added": (lambda a: a.update({"mujoco/extra": a["mujoco/x"]}), "mujoco/extra is in the file but not"),
    "manifest removed": (_no_manifest, "its manifest is missing"),
}


@pytest.mark.parametrize("damage", DAMAGES)
def test_a_hand_damaged_baseline_is_a_corrupt_baseline_never_a_pass(damage, golden, tmp_path, capsys):
    scenario, folder = golden
    edit, named = DAMAGES[damage]
    _hand_edit(folder / "case.npz", tmp_path / "damaged" / "case.npz", edit)
    status = main(["check", str(scenario), "--baselines", str(tmp_path / "damaged"), "--out", str(tmp_path / "out")])
    line = _one_line(capsys.readouterr().err)
    assert status == 2
    assert "corrupt baseline" in line and str(tmp_path / "damaged" / "case.npz") in line and named in line, line
    assert not (tmp_path / "out").exists()


def test_the_undamaged_copy_of_a_hand_edited_baseline_still_passes(golden, tmp_path, capsys):
    # The damage tests refuse an edit, not np.savez's own way of writing the same arrays.
    scenario, folder = golden
    _hand_edit(folder / "case.npz", tmp_path / "copy" / "case.npz", lambda arrays: None)
    assert main(["check", str(scenario), "--baselines", str(tmp_path / "copy"), "--out", str(tmp_path)]) == 0


def test_a_baseline_of_an_older_harness_is_refused_with_the_command_that_remakes_it(golden, tmp_path, capsys):
    scenario, folder = golden

    def version_1(arrays):  # what harness wrote before the manifest and the hash version
        metadata = json.loads(arrays["metadata"].item())
        metadata["format_version"] = 1
        del metadata["manifest"], metadata["hash_version"]
        arrays["metadata"] = np.array(json.dumps(metadata))

    _hand_edit(folder / "case.npz", tmp_path / "old" / "case.npz", version_1)
    assert main(["check", str(scenario), "--baselines", str(tmp_path / "old"), "--out", str(tmp_path)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "made by an older harness" in line and f"re-run harness baseline {scenario} --out {tmp_path / 'old'}" in line


def _synthetic_baseline(folder: Path, name: str, scenario_hash: str) -> Path:
    """A consistent baseline file of no real run (a flat signal), for refusals and interrupts."""
    tau = np.linspace(0.0, 1.0, 5)
    return write_baseline(folder / f"{name}.npz", Baseline(tau, {"reference/x": np.zeros(5)}, {}, name, scenario_hash, {}))


def test_a_baseline_made_from_another_scenario_says_so_and_names_the_preset_not_its_path(tmp_path, capsys):
    tmp_path.joinpath("golden").mkdir()
    _synthetic_baseline(tmp_path / "golden", "fig2b", "0" * 64)
    assert main(["check", "fig2b", "--baselines", str(tmp_path / "golden"), "--out", str(tmp_path / "out")]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "made from another scenario" in line and "stale" not in line
    assert f"re-run harness baseline fig2b --out {tmp_path / 'golden'}" in line
    assert str(shipped_scenarios()["fig2b"].parent) not in line  # no path inside the package


def test_a_missing_baseline_of_a_preset_names_the_command_that_makes_it(tmp_path, capsys):
    assert main(["check", "fig2b", "--baselines", str(tmp_path), "--out", str(tmp_path / "out")]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "baseline not found" in line and f"harness baseline fig2b --out {tmp_path}" in line


def test_a_baseline_file_given_for_the_folder_is_refused_naming_the_folder(golden, tmp_path, capsys):
    scenario, folder = golden
    assert main(["check", str(scenario), "--baselines", str(folder / "case.npz"), "--out", str(tmp_path)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "must be the folder of the golden files" in line and f"give its folder {folder}" in line


@pytest.mark.parametrize("command", ["baseline", "check"])
def test_two_scenarios_of_one_name_are_refused_before_anything_runs(command, tmp_path, capsys, monkeypatch):
    for folder in ("a", "b"):
        tmp_path.joinpath(folder).mkdir()
        tmp_path.joinpath(folder, "case.toml").write_text(SCENARIO.format(periods=1))
    monkeypatch.setattr(check_module, "_execute", lambda prepared: pytest.fail("ran before refusing"))
    where = ["--out", str(tmp_path / "golden")] if command == "baseline" else ["--baselines", str(tmp_path), "--out", str(tmp_path / "out")]
    assert main([command, str(tmp_path / "a" / "case.toml"), str(tmp_path / "b" / "case.toml"), *where]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "scenarios must have different names" in line and "'case'" in line and "--name" not in line
    assert not (tmp_path / "golden").exists() and not (tmp_path / "out").exists()


def test_a_full_disk_for_the_check_recording_exits_3_and_still_prints_the_report(golden, tmp_path, capsys, monkeypatch):
    scenario, folder = golden

    def full(path, **_):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(recording_module, "write_tube_recording", full)
    argv = ["check", str(scenario), "--baselines", str(folder), "--out", str(tmp_path), "--set", "lam=0.101"]
    assert main(argv) == 3  # the scenario could not complete: not "a regression" (1)
    out = capsys.readouterr().out
    assert "case: regressed" in out and "reference/x" in out
    assert f"recording not written: cannot write {tmp_path / 'case.check.rrd'}: No space left on device" in out
    assert list(tmp_path.iterdir()) == []


def test_across_scenarios_the_worst_outcome_wins_and_every_report_is_printed(golden, tmp_path, capsys, monkeypatch):
    scenario, folder = golden
    crashing = tmp_path / "crash.toml"
    crashing.write_text(SCENARIO.format(periods=1.5))
    _synthetic_baseline(tmp_path, "crash", load_scenario(crashing).hash)
    (tmp_path / "case.npz").write_bytes((folder / "case.npz").read_bytes())
    real = check_module._execute

    def crash_one(prepared):
        if prepared.scaled.case.name == "crash":
            raise RuntimeError("worker lost")
        return real(prepared)

    monkeypatch.setattr(check_module, "_execute", crash_one)
    argv = ["check", str(scenario), str(crashing), "--baselines", str(tmp_path), "--workers", "1", "--out", str(tmp_path / "out")]
    assert main([*argv, "--set", "lam=0.101", "--json"]) == 3  # 3 (could not run) over 1 (regressed)
    report = {entry["scenario"]: entry for entry in json.loads(capsys.readouterr().out)}
    assert report["case"]["status"] == "regressed" and report["case"]["recording"]
    assert report["crash"]["status"] == "failed_to_run" and report["crash"]["error"] == "RuntimeError: worker lost"


def test_a_regression_in_metrics_alone_writes_a_recording_and_says_where(golden, tmp_path, capsys):
    scenario, folder = golden
    baseline = read_baseline(folder / "case.npz")
    amplitude = baseline.metrics["reference/amplitude"]
    assert math.isfinite(amplitude)
    # 1 % is 10^4 times the value tolerance rel = 1e-6 (the default [tolerances]).
    edited = dataclasses.replace(baseline, metrics={**baseline.metrics, "reference/amplitude": amplitude * 1.01})
    (tmp_path / "golden").mkdir()
    write_baseline(tmp_path / "golden" / "case.npz", edited)  # a consistent file, with its manifest
    assert main(["check", str(scenario), "--baselines", str(tmp_path / "golden"), "--out", str(tmp_path / "out")]) == 1
    out = capsys.readouterr().out
    path = tmp_path / "out" / "case.check.rrd"
    assert "metric reference/amplitude" in out and "signal " not in out  # no signal left its tube
    assert f"recording: {path}" in out
    drawn = recording_module.read_recording(path)
    assert "metric reference/amplitude" in drawn.markdown
    assert any(entity.endswith("/baseline") for entity in drawn.series)  # every signal, in its tube


@pytest.fixture(scope="module")
def one_and_two_periods(tmp_path_factory):
    """Runs of fig2b over one and two periods, and the scenario of the first."""
    path = tmp_path_factory.mktemp("short") / "case.toml"
    path.write_text(SCENARIO.format(periods=1))
    return load_scenario(path), harness.run("fig2b", periods=1), harness.run("fig2b", periods=2)


def test_a_shorter_new_run_says_where_each_ends_not_inf_for_every_signal(one_and_two_periods):
    from harness.regression.baseline import baseline_of

    scenario, short, long = one_and_two_periods
    baseline = baseline_of(long, scenario, long.signals)
    check = compare_run(scenario, baseline, short)
    assert check.status is CheckStatus.REGRESSED
    assert check.ends == (short.prepared.t_end, baseline.tau[-1])
    lines = report_lines([check])
    assert f"  the new run ends at τ = {short.prepared.t_end:.6g}, the baseline at {baseline.tau[-1]:.6g}" in lines
    # Signals are compared where both runs exist: any that fails there, fails by a finite excess.
    assert all(math.isfinite(failure.result.worst_excess) for failure in check.signals)
    assert not any("inf" in line or "nan" in line for line in lines)


def test_two_checks_writing_one_recording_at_once_leave_one_whole_file(one_and_two_periods, tmp_path):
    from harness.regression.baseline import baseline_of

    scenario, short, long = one_and_two_periods
    baseline = baseline_of(short, scenario, short.signals)
    checks = [compare_run(scenario, baseline, run) for run in (short, long)]
    checks = [dataclasses.replace(c, status=CheckStatus.REGRESSED, error=f"writer {i}") for i, c in enumerate(checks)]
    start = threading.Barrier(2)
    written = []

    def write(check):
        start.wait(timeout=60)
        written.append(record_regression(scenario, baseline, check, short, tmp_path))

    threads = [threading.Thread(target=write, args=(check,)) for check in checks]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(timeout=120)
    assert [w.recording for w in written] == [str(tmp_path / "case.check.rrd")] * 2
    # Each writes a unique temporary file and renames it: the last rename wins, whole.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.check.rrd"]
    markdown = recording_module.read_recording(tmp_path / "case.check.rrd").markdown
    assert ("writer 0" in markdown) != ("writer 1" in markdown)


@pytest.mark.parametrize("failure", ["crash", "full disk"])
def test_a_scenario_that_cannot_be_baselined_exits_3_and_the_others_are_still_written(failure, tmp_path, capsys, monkeypatch):
    from harness.outputs import files

    for name in ("good", "bad"):
        tmp_path.joinpath(f"{name}.toml").write_text(SCENARIO.format(periods=1))
    real_execute, real_write = check_module._execute, files.write_atomically

    def crash_bad(prepared):
        if prepared.scaled.case.name == "bad":
            raise RuntimeError("worker lost")
        return real_execute(prepared)

    def fill_bad(path, data):
        if path.name == "bad.npz":
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real_write(path, data)

    if failure == "crash":
        monkeypatch.setattr(check_module, "_execute", crash_bad)
    else:
        monkeypatch.setattr("harness.regression.baseline.write_atomically", fill_bad)
    golden = tmp_path / "golden"
    assert main(["baseline", str(tmp_path / "bad.toml"), str(tmp_path / "good.toml"), "--out", str(golden), "--workers", "1"]) == 3
    captured = capsys.readouterr()
    line = _one_line(captured.err)
    assert ("failed to run: RuntimeError: worker lost" if failure == "crash" else "No space left on device") in line
    assert "bad" in line and captured.out == f"baseline: {golden / 'good.npz'}\n"
    assert sorted(p.name for p in golden.iterdir()) == ["good.npz"]


def test_the_scenario_bar_shows_on_a_terminal_after_its_delay_and_never_off_one(monkeypatch):
    import io

    from harness import cli

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    with cli._scenario_bar(3, "check") as bar:
        bar.update()  # within the 2 s delay: nothing yet
        assert terminal.getvalue() == ""
        bar.start_t -= 2.5  # as if 2.5 s had passed (the bar's own clock, not a sleep)
        bar.last_print_t -= 2.5
        bar.update()
        assert "check:" in terminal.getvalue() and "2/3" in terminal.getvalue()
    log = io.StringIO()  # a file or a pipe: logs and CI stay clean
    monkeypatch.setattr(sys, "stderr", log)
    with cli._scenario_bar(3, "check") as bar:
        bar.update(3)
    assert bar.disable and log.getvalue() == ""


def test_workers_below_one_are_refused_and_above_the_cores_capped():
    for workers in (0, -1, True, 1.5):
        with pytest.raises(OptionError, match="workers must be a whole number >= 1") as refused:
            require_workers(workers)
        assert refused.value.field == "workers"
    assert require_workers(10**6) == require_workers(None) == available_cores()


# --- SIGINT and SIGTERM ---------------------------------------------------------------------------

LONG = SCENARIO.format(periods=2000)  # minutes of work: still running whenever the signal comes
#: Bound on the exit after the signal on a loaded 2-core machine. Measured at load 7-8: 0.6 s
#: with the workers computing; 0.5-1.3 s (23 trials) when the signal comes the moment the
#: workers exist, as here (a worker forked that instant takes the 1 s SIGKILL fallback).
EXIT_BOUND = 5.0


def _children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(child) for child in path.read_text().split()] if path.exists() else []


def _wait_for_workers(process: subprocess.Popen, count: int, timeout: float = 120.0) -> list[int]:
    """The pool's worker pids, once ``count`` exist (the event: the pool has started)."""
    deadline = time.monotonic() + timeout
    while len(children := _children(process.pid)) < count:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the pool never started"
        time.sleep(0.02)  # the interval between looks at /proc, not a wait for time to pass
    return children


@pytest.mark.parametrize(
    "command, sig, status, line",
    [("baseline", signal.SIGINT, 130, "harness: interrupted"), ("check", signal.SIGTERM, 143, "harness: terminated")],
    ids=["baseline-SIGINT", "check-SIGTERM"],
)
def test_a_signal_ends_the_workers_and_exits_within_seconds_leaving_nothing(command, sig, status, line, tmp_path):
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    for name in ("one", "two", "three"):
        scenarios.joinpath(f"{name}.toml").write_text(LONG)
    golden, out = tmp_path / "golden", tmp_path / "out"
    if command == "check":
        golden.mkdir()
        for path in scenarios.iterdir():
            _synthetic_baseline(golden, path.stem, load_scenario(path).hash)
        where = ["--baselines", str(golden), "--out", str(out)]
    else:
        where = ["--out", str(out)]
    argv = [sys.executable, "-m", "harness.cli", command, str(scenarios), *where, "--workers", "2"]
    process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, start_new_session=True)
    try:
        workers = _wait_for_workers(process, 2)
        signalled = time.monotonic()
        # Ctrl-C reaches the whole foreground group; SIGTERM (a supervisor) often the parent alone.
        os.killpg(process.pid, sig) if sig == signal.SIGINT else process.send_signal(sig)
        stdout, stderr = process.communicate(timeout=60)
        elapsed = time.monotonic() - signalled
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert process.returncode == status, stderr
    assert elapsed < EXIT_BOUND, elapsed
    assert _one_line(stderr) == line and stdout == ""
    assert not [pid for pid in workers if Path(f"/proc/{pid}").exists()]  # reaped before the exit
    assert not out.exists() or list(out.iterdir()) == []
