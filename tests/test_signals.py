"""A signal ends harness with its status at any moment, imports and compilation included
(issue 15, row 23), and leaves nothing behind.

The child processes are told when to expect the signal by events, not by the clock: a wrapper
around `harness.cli.main` reports on stderr when MuJoCo steps, or sends the signal to itself as
a chosen module is first imported (where a handler's exception used to surface as
``ImportError: initialization failed``).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: Sends SIGTERM to the process itself as the module named by argv[1] is first imported: the
#: handler then runs inside the import machinery, in the middle of that import.
SIGNAL_AT_IMPORT = """
import importlib.abc, os, signal, sys
target, signum, argv = sys.argv[1], int(sys.argv[2]), sys.argv[3:]

class SignalAtImport(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target_=None):
        if name == target:
            sys.meta_path.remove(self)
            os.kill(os.getpid(), signum)
        return None

from harness.cli import main
sys.meta_path.insert(0, SignalAtImport())
raise SystemExit(main(argv))
"""

#: Prints STEPPING on stderr once MuJoCo has stepped, through the progress hook of
#: `harness.runs.api.execute` (the CLI looks it up at call time).
REPORT_STEPPING = """
import sys
from harness.runs import api

real_execute = api.execute

def execute(prepared, *, progress=None):
    said = []
    def report(done, total):
        if done and not said:
            said.append(True)
            print("STEPPING", file=sys.stderr, flush=True)
        if progress is not None:
            progress(done, total)
    return real_execute(prepared, progress=report)

api.execute = execute
from harness.cli import main
raise SystemExit(main(sys.argv[1:]))
"""

#: A bound on waiting for a child, generous for 2 loaded cores (a whole run here takes ~8 s).
TIMEOUT = 120


def _files(directory: Path) -> list[str]:
    return sorted(str(p.relative_to(directory)) for p in directory.rglob("*")) if directory.exists() else []


def _environment() -> dict[str, str]:
    # A fresh numba cache, as on a fresh clone: the imports then compile, the moment of row 23.
    return {**os.environ, "PYTHONUNBUFFERED": "1"}


# Python packages and C extensions (their initialisation is where ImportError used to surface),
# each imported only once a run starts (measured: absent from sys.modules after importing the CLI).
@pytest.mark.parametrize("module", ["numba", "numba._helperlib", "mujoco._functions", "rerun_bindings", "sympy"])
def test_sigterm_during_an_import_exits_143_in_one_line_and_leaves_nothing(module, tmp_path):
    out = tmp_path / "out"
    command = [sys.executable, "-c", SIGNAL_AT_IMPORT, module, str(int(signal.SIGTERM)), "run", "oscillator", "--periods", "1", "--out", str(out)]
    result = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, timeout=TIMEOUT, env=_environment())
    if "SignalAtImport" in result.stderr or result.returncode == 0:
        pytest.fail(f"{module} was not imported during the run, or the signal was lost: {result.stderr[-500:]}")
    assert result.returncode == 143, result.stderr
    assert result.stderr.strip().splitlines() == ["harness: terminated"], result.stderr
    assert _files(out) == []


def test_sigint_during_an_import_exits_130(tmp_path):
    out = tmp_path / "out"
    command = [sys.executable, "-c", SIGNAL_AT_IMPORT, "numba", str(int(signal.SIGINT)), "run", "oscillator", "--periods", "1", "--out", str(out)]
    result = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, timeout=TIMEOUT, env=_environment())
    assert result.returncode == 130, result.stderr
    assert result.stderr.strip().splitlines() == ["harness: interrupted"], result.stderr
    assert _files(out) == []


def stepping_run(out: Path) -> subprocess.Popen:
    """A run of about 6e5 MuJoCo steps (5 s here), which says STEPPING on stderr once it steps."""
    command = [sys.executable, "-c", REPORT_STEPPING, "run", "oscillator", "--dt", "9.07e-5", "--out", str(out)]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)


def wait_until_stepping(process: subprocess.Popen) -> None:
    """Block until the child says STEPPING (a bounded wait: `TIMEOUT` through communicate's caller)."""
    line = process.stderr.readline()
    assert line == "STEPPING\n", line + process.stderr.read()


@pytest.mark.parametrize("sig, status, line", [(signal.SIGINT, 130, "harness: interrupted"), (signal.SIGTERM, 143, "harness: terminated")])
def test_a_signal_while_stepping_exits_with_its_status_and_leaves_nothing(sig, status, line, tmp_path):
    process = stepping_run(tmp_path)
    try:
        wait_until_stepping(process)
        process.send_signal(sig)
        out, err = process.communicate(timeout=TIMEOUT)
    finally:
        process.kill()
    assert process.returncode == status, err
    assert err.strip().splitlines() == [line] and out == ""
    assert _files(tmp_path) == []


def test_a_bug_prints_its_traceback_and_exits_1(tmp_path, capsys, monkeypatch):
    from harness.cli import main
    from harness.runs import api

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(api, "execute", broken)
    assert main(["run", "oscillator", "--periods", "1", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "ZeroDivisionError: a bug" in err
    assert err.strip().splitlines()[-1].startswith("harness: error: internal error")


def test_an_option_error_names_the_flag_that_set_the_field(tmp_path, capsys):
    from harness.cli import main

    assert main(["run", "oscillator", "--periods", "1", "--max-steps", "10", "--out", str(tmp_path)]) == 2
    line = capsys.readouterr().err.strip()
    assert "max_steps" in line and "(--max-steps)" in line, line
    assert main(["run", "oscillator", "--set", "lam=-1", "--out", str(tmp_path)]) == 2
    line = capsys.readouterr().err.strip()
    assert line.startswith("harness: error: lam must be > 0") and line.endswith("(--set lam)"), line
