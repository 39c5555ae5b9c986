"""Every failure path of `harness run` is clean (issue 8, section 1), and a run's cost is bounded
(section 2): the exit status, one line on stderr with no traceback, and no file left under the
final name or as a hidden partial."""

from __future__ import annotations

import errno
import json
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.outputs import files
from harness.outputs.recording import read_recording

ROOT = Path(__file__).resolve().parent.parent


def _files(directory: Path) -> list[str]:
    """Every file under ``directory``, hidden partials included."""
    return sorted(str(p.relative_to(directory)) for p in directory.rglob("*")) if directory.exists() else []


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


# Rows of the issue's table that are refused before computing: (system, arguments, what the
# one line must say).
REFUSED = [
    ("oscillator", ["--dt", "1e-9"], "estimated 5.65e+10 MuJoCo steps"),
    ("oscillator", ["--set", "alpha1=1e8"], "b0 must be < 0.002259"),
    ("oscillator", ["--set", "lam=1e4"], "b0 must be < 4.941e-05"),
    ("oscillator", ["--set", "lam=1e-9"], "max_steps = 1e+07"),
    ("oscillator", ["--periods", "1e-6"], "periods must be in [1, 10000]"),
    ("oscillator", ["--periods", "10000"], "estimated 2.08e+07 MuJoCo steps"),
    ("pendulum", ["--dt", "1e-9"], "max_steps = 1e+07"),
]


@pytest.mark.parametrize("system, arguments, message", REFUSED)
def test_refused_before_computing_in_one_line(system, arguments, message, tmp_path, capsys, monkeypatch):
    from harness.runs import api

    monkeypatch.setattr(api, "execute", lambda *a, **k: pytest.fail("computed before refusing"))
    assert main(["run", system, *arguments, "--out", str(tmp_path / "out")]) == 2
    captured = capsys.readouterr()
    line = _one_line(captured.err)
    assert line.startswith("harness: error: ") and message in line, line
    assert captured.out == "" and not (tmp_path / "out").exists()


@pytest.mark.parametrize("assignment", ["alpha1=1e8", "lam=1e4"])
def test_stiff_chains_are_solved_once_given_a_state(assignment, tmp_path, capsys):
    # With a (z0, v0) state the MSM's fold no longer applies: the chain split must converge.
    from harness.core.springs import SeriesChain

    lam, alpha1 = (1e4, 1.9) if assignment.startswith("lam") else (0.1, 1e8)
    chain = SeriesChain.paper(lam, alpha1, 1.4)
    for x in (-8983.48, -1.7e11, 0.5, 3e-7):
        force, z = chain.split(x)
        # Round-off of the closed-form elongations: measured <= 4e-16 relative.
        assert abs(sum(z) - x) <= 1e-14 * abs(x)


def test_the_exact_period_is_right_far_into_the_cubic_regime(tmp_path, capsys):
    # z0 = 1e3: the plain quadrature stalled at 7.5e-12 and warned; the reference's measured
    # period came out 5x too long because the crossing scan was coarser than the motion.
    assert main(["run", "oscillator", "--set", "z0=1e3", "--periods", "2", "--out", str(tmp_path), "--json"]) == 0
    captured = capsys.readouterr()
    assert "Warning" not in captured.err
    period = json.loads(captured.out)["period"]
    # Hardening springs: T ~ 1/amplitude in the cubic regime, so 30 L gives 0.336 and 1e3 L 0.0101.
    assert period["exact"] == pytest.approx(0.0101043, rel=1e-5)
    # The reference over two periods, measured: 1.3e-7 relative to the exact period.
    assert period["reference"] == pytest.approx(period["exact"], rel=1e-6)


def test_a_full_disk_fails_with_status_1_and_leaves_no_file(tmp_path, capsys, monkeypatch):
    written = []

    def full(descriptor, data):
        written.append(len(data))
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(files.os, "write", full)
    assert main(["run", "oscillator", "--periods", "1", "--out", str(tmp_path)]) == 1
    line = _one_line(capsys.readouterr().err)
    assert line.startswith("harness: error: cannot write") and "No space left on device" in line
    assert written and _files(tmp_path) == []


def test_an_output_path_that_is_a_directory_is_refused_before_computing(tmp_path, capsys, monkeypatch):
    from harness.runs import api

    (tmp_path / "fig2a.rrd").mkdir()
    monkeypatch.setattr(api, "execute", lambda *a, **k: pytest.fail("computed before refusing"))
    assert main(["run", "oscillator", "--preset", "fig2a", "--out", str(tmp_path)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "fig2a.rrd" in line and "a directory" in line


def test_sigterm_while_the_recording_is_written_exits_143_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    real_write = os.write

    def interrupted(descriptor, data):
        os.kill(os.getpid(), signal.SIGTERM)  # delivered to harness's handler before write returns
        return real_write(descriptor, data)

    monkeypatch.setattr(files.os, "write", interrupted)
    assert main(["run", "oscillator", "--periods", "1", "--out", str(tmp_path)]) == 143
    assert _one_line(capsys.readouterr().err) == "harness: terminated"
    assert _files(tmp_path) == []


# A signal while stepping and during the imports: tests/test_signals.py (waits for events).


def test_a_closed_pipe_ends_quietly(tmp_path):
    command = [sys.executable, "-m", "harness.cli", "run", "oscillator", "--periods", "1", "--json", "--out", str(tmp_path)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    process.stdout.close()  # like `| true`: the reader is gone before harness prints
    err = process.stderr.read().decode()
    process.wait(timeout=60)
    assert process.returncode == 141
    # The table goes to stderr under --json; nothing else may follow it.
    assert "Traceback" not in err and "BrokenPipe" not in err and "harness: error" not in err


def test_runs_of_different_cases_into_one_directory_keep_both(tmp_path, capsys):
    for z0 in ("0.3", "3e-1", "0.4"):
        assert main(["run", "oscillator", "--set", f"z0={z0}", "--periods", "1", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    names = _files(tmp_path)
    # 0.3 and 3e-1 are one case (the resolved values are hashed); 0.4 is another.
    assert len(names) == 2 and all(n.startswith("oscillator-") and n.endswith(".rrd") for n in names)


def test_a_name_holding_another_case_is_refused_unless_forced(tmp_path, capsys):
    base = ["run", "oscillator", "--periods", "1", "--out", str(tmp_path), "--name", "mine"]
    assert main(base) == 0
    assert main(base) == 0  # the same case replaces its own output
    capsys.readouterr()
    assert main([*base, "--set", "z0=0.4"]) == 2
    assert "--name must not name the output of a different case" in _one_line(capsys.readouterr().err)
    assert main([*base, "--set", "z0=0.4", "--force"]) == 0
    assert _files(tmp_path) == ["mine.rrd"]
    assert main(["run", "oscillator", "--name", "../escape", "--out", str(tmp_path)]) == 2


def test_a_finer_step_keeps_the_recording_size_and_the_full_resolution_metrics(tmp_path, capsys):
    # 30x finer than the default h = 1/omega_j,max (fig2b: h = 2.72e-3) over 3 periods.
    default, fine = tmp_path / "default", tmp_path / "fine"
    assert main(["run", "oscillator", "--periods", "3", "--out", str(default), "--json"]) == 0
    coarse = json.loads(capsys.readouterr().out)
    h = coarse["provenance"]["h"]
    assert main(["run", "oscillator", "--periods", "3", "--dt", repr(h / 30), "--out", str(fine), "--json"]) == 0
    finer = json.loads(capsys.readouterr().out)
    sizes = [next(d.glob("*.rrd")).stat().st_size for d in (default, fine)]
    assert sizes[1] <= 1.5 * sizes[0]
    # The metrics are taken on every step: 30 times the samples.
    assert finer["samples"] == pytest.approx(30 * coarse["samples"], rel=1e-3)
    # And the recording holds the same display grid in both.
    grids = [read_recording(next(d.glob("*.rrd"))).series["/signals/x/base/reference"][0] for d in (default, fine)]
    assert np.array_equal(grids[0], grids[1])


def test_progress_is_reported_while_stepping_and_stderr_stays_clean_off_a_terminal(tmp_path, capsys):
    from harness.runs.api import execute, prepare

    seen = []
    execute(prepare("fig2b", periods=1), progress=lambda done, total: seen.append((done, total)))
    assert seen and all(total == seen[0][1] for _, total in seen)
    assert [done for done, _ in seen] == sorted(done for done, _ in seen)
    assert main(["run", "oscillator", "--periods", "1", "--out", str(tmp_path), "--json"]) == 0
    captured = capsys.readouterr()
    json.loads(captured.out)  # stdout stays pure JSON
    assert "MuJoCo" not in captured.err.split("\n")[0] and "step/s" not in captured.err


def test_binned_log_error_keeps_peaks_between_grid_points_and_never_dives_at_sign_changes():
    from harness.compare.metrics import LOG_ERROR_FLOOR, binned_log_error
    from harness.core.trajectory import Trajectory

    t = np.linspace(0.0, 10.0, 10_001)
    full = Trajectory("s", t, {"x": 1e-5 * np.sin(7.0 * t) * (t != 5.0)})
    grid = np.linspace(0.0, 10.0, 11)  # far coarser than the error's oscillation
    at_grid = Trajectory("s", grid, {"x": np.zeros(grid.size)})  # zero at every grid point
    drawn = binned_log_error(full, grid, at_grid, ["x"])["x"]
    # Every bin spans at least 0.5 of a period 2 pi/7 = 0.9: its peak 1e-5 is in it.
    assert np.all(drawn > np.log10(0.9e-5)) and np.max(drawn) <= -5.0
    silent = binned_log_error(Trajectory("s", t, {"x": 0.0 * t}), grid, at_grid, ["x"])["x"]
    assert np.all(silent == np.log10(LOG_ERROR_FLOOR))


def test_the_recording_titles_say_what_is_drawn_and_open_on_the_whole_run(tmp_path, capsys):
    assert main(["run", "oscillator", "--periods", "2", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    contents = read_recording(next(tmp_path.glob("*.rrd")))
    assert "x (tau shown as s)" in contents.view_names
    assert "log10 |x - ref|, max per bin" in contents.view_names
    assert contents.case_hash and len(contents.case_hash) == 64


def test_exports_hold_every_source_on_the_display_grid_and_read_back_exactly(tmp_path, capsys):
    argv = ["run", "oscillator", "--periods", "2", "--out", str(tmp_path), "--export", "csv", "--export", "npz", "--json"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    stem = Path(summary["recording"]).stem
    contents = read_recording(summary["recording"])
    for source in ("reference", "msm", "mujoco"):
        table = np.genfromtxt(tmp_path / f"{stem}.{source}.csv", delimiter=",", names=True)
        arrays = np.load(tmp_path / f"{stem}.{source}.npz")
        expected = ["tau", "z1", "z2", "x"] + ([] if source == "reference" else ["z1_error", "z2_error", "x_error"])
        assert list(table.dtype.names) == expected and sorted(arrays.files) == sorted(expected)
        for name in expected:
            np.testing.assert_array_equal(table[name], arrays[name])  # %.17g reads back exactly
        t, x = contents.series[f"/signals/x/{'base' if source == 'reference' else 'overlay'}/{source}"]
        np.testing.assert_array_equal(arrays["x"], x)
        # The recording's tau is rounded to whole nanoseconds (rerun's duration timeline).
        np.testing.assert_allclose(arrays["tau"], t, rtol=0, atol=1e-9)


def test_a_pendulum_going_over_the_top_runs_with_the_msm_flagged_outside_its_validity(tmp_path, capsys):
    argv = ["run", "pendulum", "--set", "z0=0.05", "--set", "phi0=0", "--set", "omega0=3", "--periods", "2"]
    assert main([*argv, "--out", str(tmp_path), "--json"]) == 0
    flags = {flag["kind"]: flag["message"] for flag in json.loads(capsys.readouterr().out)["flags"]}
    assert "goes over the top" in flags["msm_out_of_validity"]


def test_the_finest_step_of_the_issue_is_accepted_under_the_default_limit():
    # `--dt 1e-5` over 10 periods of fig2b: 5.65e6 steps, under the default 1e7, so it runs
    # (about 80 s here, with a progress bar on a terminal); the finer-step test above runs a
    # scaled copy of it.
    from harness.runs.api import prepare
    from harness.solvers.mujoco.options import check_cost

    prepared = prepare("fig2b", dt=1e-5)
    assert check_cost(prepared.t_end, prepared.timestep, prepared.options.mujoco) == 5_653_947


def test_a_long_run_shows_progress_on_a_terminal(tmp_path):
    import fcntl
    import pty
    import struct
    import termios

    primary, secondary = pty.openpty()
    # A terminal of 24 x 100: a new pty has 0 columns, where tqdm draws nothing.
    fcntl.ioctl(secondary, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    # About 6e5 steps, 4 s of stepping here: past the bar's 2 s delay. The event awaited is the
    # bar on the terminal; the run is then ended (SIGTERM), not waited for.
    command = [sys.executable, "-m", "harness.cli", "run", "oscillator", "--dt", "9.07e-5", "--out", str(tmp_path)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=secondary, cwd=ROOT)
    os.close(secondary)
    seen = b""
    try:
        deadline = time.monotonic() + 120
        while not (b"MuJoCo" in seen and b"step" in seen) and time.monotonic() < deadline:
            if not select.select([primary], [], [], deadline - time.monotonic())[0]:
                break
            try:
                chunk = os.read(primary, 4096)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            seen += chunk
    finally:
        process.terminate()
        process.communicate(timeout=60)
        os.close(primary)
    assert b"MuJoCo" in seen and b"step" in seen, seen[-500:]
    # Ended while stepping, by the signal: the run had not finished on its own before the bar.
    assert process.returncode == 128 + signal.SIGTERM, seen[-500:]


def test_a_failed_export_leaves_neither_the_exports_nor_the_recording(tmp_path, capsys, monkeypatch):
    from harness.outputs import files

    real = files.os.replace
    calls = []

    def full_at_the_third(src, dst):
        calls.append(dst)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(src, dst)

    monkeypatch.setattr(files.os, "replace", full_at_the_third)
    assert main(["run", "oscillator", "--periods", "1", "--export", "csv", "--out", str(tmp_path)]) == 1
    line = _one_line(capsys.readouterr().err)
    assert "No space left on device" in line and ".csv" in line  # the file is named
    assert _files(tmp_path) == []


def test_a_diverged_mujoco_run_is_not_drawn_past_its_end():
    import dataclasses

    from harness.runs.api import execute, prepare
    from harness.solvers.mujoco.options import STABILITY_LIMIT, Integrator, Timestep

    base = prepare("fig2b", periods=1)
    limit = STABILITY_LIMIT[Integrator.RK4] / base.timestep.omega_j_max
    # 1.3 x the limit, past what prepare accepts: the run diverges near tau = 0.17 (measured).
    unstable = Timestep(1.3 * limit, limit, base.timestep.omega_j_max, Integrator.RK4)
    run = execute(dataclasses.replace(base, timestep=unstable))
    assert run.mujoco.diverged_at is not None
    display = run.display(("z1", "z2", "x"))
    beyond = display.grid > run.mujoco.t_end
    assert beyond.any() and np.all(np.isnan(display.trajectories["mujoco"]["x"][beyond]))
    assert np.all(np.isfinite(display.trajectories["reference"]["x"]))
