"""The command line as a new user meets it (issue 15): help that names both forms of ``harness
run``, one convention for every command's counts and output folder, data files from other tools,
options that do not apply refused rather than ignored, a progress line for every stage of a run.
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import harness
from harness import cli
from harness.cli import main
from harness.core.errors import HarnessInputError
from harness.outputs.recording import read_recording, series_path
from harness.runs import api


def _cli(argv: list) -> tuple[int, str, str]:
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        try:
            status = main([str(a) for a in argv])
        except SystemExit as exit_:  # --help
            status = int(exit_.code or 0)
    return status, stdout.getvalue(), stderr.getvalue()


def _one_line_refusal(argv: list, *tokens: str) -> str:
    status, stdout, stderr = _cli(argv)
    lines = stderr.strip().splitlines()
    assert status == 2, stderr
    assert len(lines) == 1 and lines[0].startswith("harness: error: "), stderr
    for token in tokens:
        assert token in lines[0], (token, lines[0])
    assert stdout == ""
    return lines[0]


@pytest.fixture
def nothing_computed(monkeypatch):
    """Any refusal below must come before a solver runs."""

    def computed(*args, **kwargs):
        raise AssertionError("refused input must not reach a run")

    monkeypatch.setattr(api, "execute", computed)
    from harness.report import validate

    monkeypatch.setattr(validate, "validate", computed)


# --- help ---------------------------------------------------------------------------------------


def test_run_help_names_both_forms_and_the_scenario_files():
    status, stdout, _ = _cli(["run", "--help"])
    assert status == 0
    assert "TOML scenario files (.toml)" in stdout and "harness run SCENARIO..." in stdout
    assert "oscillator, pendulum" in stdout and "fig2b" in stdout


def test_a_scenario_run_names_the_options_it_takes_and_where_the_others_go(nothing_computed):
    line = _one_line_refusal(["run", "fig2b", "--periods", "3"], "got '--periods'", "[run] table")
    assert "--set, --out, --force, --export, --json, --allow-user-laws" in line
    # ... and the command that takes it as given.
    assert "harness run oscillator --preset fig2b --periods 3" in line
    assert "harness run pendulum --preset fig6 --mu" in _one_line_refusal(["run", "fig6", "--mu", "1e-3"])


def test_an_unknown_run_target_lists_systems_presets_and_files(nothing_computed):
    _one_line_refusal(["run", "trampoline"], "a system (oscillator, pendulum", "a preset (fig2a", ".toml", "'trampoline'")


# --- one convention for every command -------------------------------------------------------------


def test_a_count_that_is_not_a_number_says_so_in_the_flags_words(nothing_computed):
    line = _one_line_refusal(["validate", "--jobs", "abc"])
    assert line == "harness: error: --jobs must be a whole number, got 'abc'"


COUNTS = [
    ["validate", "--jobs"],
    ["baseline", "fig2a", "--out", "golden", "--workers"],
    ["check", "fig2a", "--baselines", "golden", "--workers"],
]


@pytest.mark.parametrize("value", ["0", "-1", "2.5"])
@pytest.mark.parametrize("command", COUNTS, ids=["validate", "baseline", "check"])
def test_every_count_refuses_zero_negatives_and_fractions_alike(command, value, nothing_computed, tmp_path):
    flag = command[-1]
    _one_line_refusal([*command, value], f"{flag} must be a whole number", repr(value))


def test_a_count_above_the_cores_is_capped_with_a_note(monkeypatch, capsys):
    monkeypatch.setattr(cli, "available_cores", lambda: 2)
    args = cli._parser().parse_args(["validate", "--jobs", "40"])
    assert args.jobs == 2
    assert capsys.readouterr().err == "harness: note: --jobs 40 is more than the 2 cores; using 2\n"
    args = cli._parser().parse_args(["check", "fig2a", "--baselines", "b", "--workers", "2"])
    assert args.workers == 2 and capsys.readouterr().err == ""


#: A folder no one can write, root included: sysfs refuses new files (EACCES).
READ_ONLY = Path("/sys/harness-test-out")

OUT_COMMANDS = [
    ["validate", "--quick"],
    ["run", "oscillator", "--periods", "1"],
    ["run", "fig2a"],
    ["baseline", "fig2a"],
    ["check", "fig2a", "--baselines", "{tmp}"],
]


def _refuses_new_files(folder: Path) -> bool:
    try:
        (folder / READ_ONLY.name).touch()
    except OSError:
        return True
    return False


@pytest.mark.skipif(not (Path("/sys").is_dir() and _refuses_new_files(Path("/sys"))), reason="needs Linux sysfs")
@pytest.mark.parametrize("command", OUT_COMMANDS, ids=["validate", "run-system", "run-scenario", "baseline", "check"])
def test_a_read_only_out_is_bad_input_for_every_command(command, nothing_computed, tmp_path, monkeypatch):
    from harness.regression import check

    monkeypatch.setattr(check, "load_baselines", lambda *args, **kwargs: [])  # the baselines are not the point
    argv = [word.replace("{tmp}", str(tmp_path)) for word in command]
    _one_line_refusal([*argv, "--out", READ_ONLY], "--out must be a folder you can write to", "Permission denied")
    assert not READ_ONLY.exists()


@pytest.mark.parametrize("command", OUT_COMMANDS, ids=["validate", "run-system", "run-scenario", "baseline", "check"])
def test_an_empty_out_is_refused_for_every_command(command, nothing_computed, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = [word.replace("{tmp}", str(tmp_path)) for word in command]
    _one_line_refusal([*argv, "--out", ""], "--out must not be empty")
    assert list(tmp_path.iterdir()) == []


def test_the_python_validate_refuses_an_empty_or_read_only_out(tmp_path):
    from harness.report.validate import validate

    with pytest.raises(HarnessInputError, match="out must not be empty") as caught:
        validate("", quick=True)
    assert caught.value.field == "out"
    with pytest.raises(HarnessInputError, match="out must be a folder you can write to"):
        validate(READ_ONLY, quick=True)


# --- options that do not apply are refused ------------------------------------------------------


def test_msm_order_on_a_general_chain_is_refused_naming_why(nothing_computed):
    springs = ["--spring", "cubic:k=1,Lambda=0.5", "--spring", "linear:k=2", "--set", "z0=0.2", "--set", "v0=0"]
    line = _one_line_refusal(["run", "oscillator", *springs, "--msm-order", "first"], "msm_order", "paper's two cubic springs")
    assert "Lindstedt-Poincare" in line
    with pytest.raises(HarnessInputError) as caught:
        api.prepare("oscillator", springs=springs[1:4:2], overrides=["z0=0.2", "v0=0"], msm_order="first")
    assert caught.value.field == "msm_order"
    # The paper's chain takes it.
    assert api.prepare("fig2b", msm_order="first").options.msm_order.value == "first"


# --- a user law from the current folder, and what the table says about it ------------------------

USER_LAW = """
def force(z):
    return z + 0.5 * z ** 3


def slope(z):
    return 1.0 + 1.5 * z ** 2
"""


@pytest.fixture(scope="module")
def user_law_run(tmp_path_factory):
    """``harness run oscillator --spring user:...`` with the law in a module of the current
    folder, and a linear second spring; run from that folder, without PYTHONPATH."""
    folder = tmp_path_factory.mktemp("user")
    (folder / "my_rig_law.py").write_text(textwrap.dedent(USER_LAW))
    user = "user:k=1,force=my_rig_law:force,slope=my_rig_law:slope"
    argv = ["run", "oscillator", "--spring", user, "--spring", "linear:k=2", "--set", "z0=0.2", "--set", "v0=0",
            "--periods", "1", "--out", folder / "out"]
    path = list(sys.path)
    assert str(folder) not in path and "my_rig_law" not in sys.modules
    try:
        with contextlib.chdir(folder):
            return _cli(argv)
    finally:
        sys.path[:] = path
        sys.modules.pop("my_rig_law", None)


def test_a_user_law_in_the_current_folder_imports_without_pythonpath(user_law_run):
    status, stdout, stderr = user_law_run
    assert status == 0, stderr
    assert "recording:" in stdout


def test_for_a_user_law_the_msm_line_and_the_flag_say_the_same(user_law_run):
    _, stdout, _ = user_law_run
    (msm_line,) = [line for line in stdout.splitlines() if line.startswith("MSM:")]
    (flag,) = [line for line in stdout.splitlines() if line.startswith("FLAG msm_not_applicable")]
    reason = msm_line.removeprefix("MSM: NOT applicable (").removesuffix(")")
    assert flag == f"FLAG msm_not_applicable: MSM not applicable: {reason}"
    assert "no derived source either: a user law given by import path" in reason and "is the formula source" not in reason


def test_the_table_header_names_stiffnesses_in_words(user_law_run):
    _, stdout, _ = user_law_run
    title = stdout.splitlines()[0]
    assert "c=" not in title
    assert "linear(stiffness 3 k_e)" in title and "stiffnesses in k_e = 1 / (1/k1 + ... + 1/kN)" in title


def test_a_single_spring_has_no_junction_mass_prediction(tmp_path):
    summary = json.loads(
        _cli(["run", "oscillator", "--spring", "cubic:k=1,Lambda=0.5", "--set", "z0=0.2", "--set", "v0=0",
              "--periods", "1", "--out", tmp_path, "--json"])[1]
    )
    status, stdout, stderr = _cli(["run", "oscillator", "--spring", "cubic:k=1,Lambda=0.5", "--set", "z0=0.2",
                                   "--set", "v0=0", "--periods", "1", "--out", tmp_path])
    assert status == 0, stderr
    assert "predicted (mu)" not in stdout and "junction-mass prediction" not in stdout
    assert summary["mujoco_predicted_x_error"] is None and summary["period"]["mujoco_predicted"] is None


# --- progress ----------------------------------------------------------------------------------


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_ends_mujoco_at_100_percent_then_shows_comparing_and_recording():
    terminal = _Terminal()
    progress = cli._RunProgress(file=terminal, delay=0.0)
    # MuJoCo reports every 1000 steps of 2500 and not at its last: 2000 is its last report.
    for done in (1000, 2000):
        progress.steps(done, 2500)
    progress.steps(2500, 2500)  # a late report changes nothing once the stage is over
    progress.stage("recording")
    progress.close()
    text = terminal.getvalue()
    assert "MuJoCo: 100%" in text and "2500/2500" in text
    assert text.index("MuJoCo: 100%") < text.index("comparing") < text.index("recording")


def test_the_progress_draws_nothing_off_a_terminal():
    quiet = io.StringIO()
    progress = cli._RunProgress(file=quiet, delay=0.0)
    progress.steps(1000, 1000)
    progress.stage("recording")
    progress.close()
    assert quiet.getvalue() == ""


# --- recordings, data files and the Python API ---------------------------------------------------


def test_a_truncated_recording_is_one_plain_line_and_exit_2(synthetic_recording, tmp_path, capfd):
    truncated = tmp_path / "cut.rrd"
    truncated.write_bytes(synthetic_recording.read_bytes()[:300])
    assert main(["view", str(truncated)]) == 2
    err = capfd.readouterr().err  # the file descriptor: rerun's native logger writes there
    assert err == f"harness: error: cannot read recording {truncated}: it is truncated or its writer did not close it (no footer)\n"


def test_run_export_names_the_valid_signals_and_refuses_a_lone_string(fig2b_api_run):
    run = fig2b_api_run
    with pytest.raises(HarnessInputError, match=r"signals must be among z1, z2, x .*got 'nosuch'") as caught:
        run.export(["nosuch"])
    assert caught.value.field == "signals"
    with pytest.raises(HarnessInputError, match=r"signals must be a list of signal names among z1, z2, x, got 'z1'"):
        run.export("z1")
    assert set(run.export(["x"]).signals) == {"reference/x", "msm/x", "mujoco/x"}


@pytest.fixture(scope="module")
def fig2b_api_run():
    return harness.run("fig2b", periods=1)


def test_an_export_of_a_five_spring_chain_is_valid_data_for_it(tmp_path):
    run = ["run", "oscillator", "--preset", "five_cubic", "--periods", "1", "--json"]
    status, stdout, stderr = _cli([*run, "--out", tmp_path, "--export", "csv"])
    assert status == 0, stderr
    exported = tmp_path / f"{Path(json.loads(stdout)['recording']).stem}.reference.csv"
    assert exported.read_text().splitlines()[0] == "tau,z1,z2,z3,z4,z5,x"
    status, stdout, stderr = _cli([*run, "--out", tmp_path / "back", "--compare-with", exported])
    assert status == 0, stderr
    summary = json.loads(stdout)
    # The reference read back where it was written: exact (tests/test_external_data.py's docstring).
    assert summary["errors"]["data"] == dict.fromkeys(["z1", "z2", "z3", "z4", "z5", "x"], 0.0)


def test_a_file_denser_than_the_display_grid_is_recorded_on_the_grid(tmp_path):
    from harness.runs.base import display_grid
    from harness.solvers.reference.oscillator import solve_reference

    prepared = api.prepare("fig2b", periods=2)
    reference = solve_reference(prepared.chain, x0=prepared.state.z0, v0=prepared.state.v0, t_end=prepared.t_end)
    rows = 100_000  # 250 per display-grid point: far denser than the grid
    tau = np.linspace(0.0, prepared.t_end, rows)
    x = reference.evaluate(tau)["x"]
    x[rows // 3] += 1e-3  # one sample off: its bin must show it
    data_file = tmp_path / "dense.csv"
    np.savetxt(data_file, np.column_stack([tau, x]), fmt="%.17g", delimiter=",", header="tau,x", comments="")
    summary = json.loads(_cli(["run", "oscillator", "--preset", "fig2b", "--periods", "2", "--out", tmp_path / "out",
                               "--compare-with", data_file, "--json"])[1])
    # The metrics are over every sample: the one moved by 1e-3 (to half an ulp of x ~ 0.57).
    assert summary["errors"]["data"]["x"] == pytest.approx(1e-3, abs=np.spacing(0.57))
    assert summary["compare_with"]["samples"] == rows
    recording = Path(summary["recording"])
    contents = read_recording(recording)
    grid = display_grid(prepared.t_end, prepared.shortest_period)
    drawn_tau, _ = contents.series[series_path("signals", "x", "data")]
    assert drawn_tau.size == grid.size  # the grid, not the 100 000 rows
    _, log_error = contents.series[series_path("errors", "x", "data")]
    # The bin of the moved sample shows its error, taken over every sample in it.
    assert np.max(log_error) == pytest.approx(np.log10(1e-3), abs=1e-6)
    # One float64 per row of one signal would already be 0.8 MB; the recording holds the grid
    # (401 points per series; measured 0.3 MB with or without the file).
    assert recording.stat().st_size < 0.6e6


@pytest.mark.parametrize("samples, measured", [(11, False), (15, False), (16, True), (400, True)])
def test_a_data_files_period_is_null_below_sixteen_samples_as_the_readme_says(samples, measured):
    # The README's rule (section "Your own data as a source"): the frequency estimator needs 16
    # samples; below that the period is null, however many crossings the samples have.
    from harness.compare.metrics import HARMONIC_ORDER, sampled_periods
    from harness.core.trajectory import Trajectory

    t = np.linspace(0.0, 4.0 * 2.0 * np.pi, samples)  # four periods of 2 pi: eight crossings
    period = sampled_periods(Trajectory("data", t, {"x": np.sin(t)}), {"x": 2.0 * np.pi}, order=HARMONIC_ORDER)["x"]
    assert bool(np.isfinite(period.value)) is measured
    if measured and samples >= 400:
        # 100 samples a period: the estimator's fit, well within 1e-3 of 2 pi.
        assert period.value == pytest.approx(2.0 * np.pi, rel=1e-3)
