"""A system outside the package, registered only through HARNESS_PLUGINS, goes through the CLI's
``run``, ``baseline`` and ``check`` (worker processes included) and a report section; the
registries refuse bad registrations in one line.

The toy system is `tests/plugins/toy_spring.py`: one body on one linear spring. Each test runs
in a child process, whose registries load the plugin on their first lookup, from the
environment it inherits.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

PLUGINS = Path(__file__).parent / "plugins"
#: A child process's bound: a cold start imports MuJoCo and numba (measured ~10 s on 2 shared cores).
TIMEOUT = 240


def _environment(plugins: str = "toy_spring:PLUGIN") -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(PLUGINS), "HARNESS_PLUGINS": plugins}


def _harness(*args: str, cwd: Path, plugins: str = "toy_spring:PLUGIN") -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "harness.cli", *args]
    return subprocess.run(command, cwd=cwd, env=_environment(plugins), capture_output=True, text=True, timeout=TIMEOUT)


def _scenario(folder: Path, name: str, body: str) -> Path:
    path = folder / f"{name}.toml"
    path.write_text('format_version = 1\nsystem = "toy_spring"\n' + textwrap.dedent(body))
    return path


def test_a_plugin_system_runs_through_harness_run_with_its_own_summary(tmp_path):
    done = _harness("run", "toy_spring", "--periods", "2", "--set", "x0=0.2", "--json", "--out", str(tmp_path), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["system"] == "toy_spring"
    # RK4 at 20 steps per radian: a local error ~(h omega)^5 / 120 per step, ~1e-7 of x0 over
    # two periods (measured 1.2e-7 at x0 = 0.2); 1e-5 leaves room, a wrong model is off by ~x0.
    assert 0.0 < summary["errors"]["mujoco"]["x"] < 1e-5 * 0.2
    assert Path(summary["recording"]).is_file()


def test_the_plugin_is_listed_under_harness_run_help(tmp_path):
    done = _harness("run", "--help", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "toy_spring" in done.stdout


def test_a_plugin_baseline_checks_in_worker_processes_and_a_model_change_regresses(tmp_path):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    _scenario(folder, "slow", "[initial]\nx0 = 0.2\n[run]\nperiods = 2\n")
    _scenario(folder, "stiff", "[parameters]\nk = 2.0\n[run]\nperiods = 1\n")
    made = _harness("baseline", str(folder), "--out", "base", "--workers", "2", cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    checked = _harness("check", str(folder), "--baselines", "base", "--workers", "2", "--json", cwd=tmp_path)
    assert checked.returncode == 0, checked.stderr + checked.stdout
    assert {c["scenario"]: c["status"] for c in json.loads(checked.stdout)} == {"slow": "passed", "stiff": "passed"}
    # k moved by 1e-6 relative: x moves by ~1e-6 x0 t, outside the default tube.
    moved = _harness("check", str(folder / "slow.toml"), "--baselines", "base", "--set", "k=1.000001", cwd=tmp_path)
    assert moved.returncode == 1, moved.stderr + moved.stdout
    assert "regressed" in moved.stdout and "mujoco/x" in moved.stdout


def test_a_plugin_system_is_drawn_by_the_time_history_section_on_forkserver_workers(tmp_path):
    scenario = _scenario(tmp_path, "toy", "[run]\nperiods = 1\n")
    script = textwrap.dedent(
        f"""
        from pathlib import Path
        from harness.report.section import Context
        from harness.report.time_histories import histories
        from harness.studies.sweep import local_pool

        out = Path({str(tmp_path / "report")!r})
        out.mkdir()
        with local_pool(1) as pool:
            shown = histories(Context(out=out, quick=True, executor=pool), ({str(scenario)!r},), "toy")
        print(shown.recordings[0], shown.figures[0].file, shown.numbers["toy"]["system"])
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=tmp_path, env=_environment(), capture_output=True, text=True, timeout=TIMEOUT
    )
    assert done.returncode == 0, done.stderr
    recording, figure, system = done.stdout.split()
    assert (recording, figure, system) == ("toy.rrd", "toy.png", "toy_spring")
    assert (tmp_path / "report" / "toy.png").stat().st_size > 0
    assert (tmp_path / "report" / "toy.rrd").stat().st_size > 0


@pytest.mark.parametrize(
    ("plugins", "says"),
    [
        ("toy_spring", "HARNESS_PLUGINS items must be module:object, got 'toy_spring'"),
        ("no_such_module:PLUGIN", "HARNESS_PLUGINS item 'no_such_module:PLUGIN' must name an importable module"),
        ("toy_spring:NOTHING", "must name an object of toy_spring, got no 'NOTHING'"),
        ("toy_spring:PLUGIN,toy_spring:PLUGIN", "system 'toy_spring' must be registered once"),
    ],
)
def test_a_bad_harness_plugins_is_one_line_and_exit_2(tmp_path, plugins, says):
    done = _harness("run", "toy_spring", "--periods", "1", cwd=tmp_path, plugins=plugins)
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and says in done.stderr and "Traceback" not in done.stderr
