"""Your own data as a source (issue 9, part 4): ``harness run ... --compare-with FILE``.

A trajectory file (CSV with a header, or NPZ) becomes the source "data", compared against the
reference on its own times. The exports of a run are the natural test data: the reference's own
trajectory, exported and read back, must agree with the reference to round-off, and a copy with
one sample moved must show exactly that move as its error.

Why the round trip is exact (tolerance 0, not "small"): the exports hold the reference on the
display grid; CSV numbers are written with %.17g, which round-trips every float64, and NPZ holds
the float64 themselves, so the file's tau are the display grid bit for bit and its signals the
reference's values there. The data is compared where it was sampled (no resampling), and the
reference's dense output at a time depends on that time only, so data - reference is 0.0 exactly
(measured: 0.0 for every signal of fig2a, fig2b and fig6). This is the export, not the recording:
the recording stores tau as integer nanoseconds (`harness.outputs.scenes.tau_column`), so times
read back from a ``.rrd`` are off by up to 0.5 ns and would not round-trip.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import pickle
from pathlib import Path

import numpy as np
import pytest

import harness
from harness.cli import main
from harness.core.errors import DataError
from harness.outputs.recording import read_recording, series_path
from harness.outputs.registry import summarize
from harness.runs import api
from harness.runs.data import TIME_TOLERANCE

EPS = np.finfo(float).eps
OSCILLATOR_SIGNALS = ("z1", "z2", "x")
PENDULUM_SIGNALS = ("z1", "z2", "phi")


# --- helpers --------------------------------------------------------------------------------------


def _cli(argv: list[str]) -> tuple[int, str, str]:
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        status = main([str(a) for a in argv])
    return status, stdout.getvalue(), stderr.getvalue()


def _run_json(argv: list[str]) -> dict:
    status, stdout, stderr = _cli([*argv, "--json"])
    assert status == 0, stderr
    return json.loads(stdout)


def _fig2b(out: Path, *extra) -> list:
    """``run oscillator --preset fig2b --periods 2 --out OUT EXTRA``."""
    return ["run", "oscillator", "--preset", "fig2b", "--periods", "2", "--out", out, *extra]


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    header = path.read_text().splitlines()[0].split(",")
    values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: values[:, i] for i, name in enumerate(header)}


def _write_csv(path: Path, columns: dict[str, np.ndarray]) -> Path:
    np.savetxt(path, np.column_stack(list(columns.values())), fmt="%.17g", delimiter=",", header=",".join(columns), comments="")
    return path


def _exported(system: str, preset: str, out: Path, *extra: str) -> tuple[Path, str, dict]:
    """``harness run SYSTEM --preset PRESET --periods 2 --export csv --export npz EXTRA``: the
    output directory, the output name and the JSON summary."""
    exports = ["--export", "csv", "--export", "npz"]
    summary = _run_json(["run", system, "--preset", preset, "--periods", "2", "--out", out, *exports, *extra])
    return out, Path(summary["recording"]).stem, summary


@pytest.fixture(scope="module")
def fig2b(tmp_path_factory):
    return _exported("oscillator", "fig2b", tmp_path_factory.mktemp("fig2b"))


@pytest.fixture(scope="module")
def fig6(tmp_path_factory):
    return _exported("pendulum", "fig6", tmp_path_factory.mktemp("fig6"))


# --- the reference read back: agreement to round-off -----------------------------------------------


@pytest.mark.parametrize("fmt", ["csv", "npz"])
def test_the_exported_reference_read_back_agrees_exactly(fig2b, fmt, tmp_path):
    out, name, _ = fig2b
    data_file = out / f"{name}.reference.{fmt}"
    summary = _run_json(_fig2b(tmp_path, "--compare-with", data_file))
    exported = _read_csv(out / f"{name}.reference.csv")
    # Exact: see the module docstring (%.17g round-trips, compared where sampled).
    assert summary["errors"]["data"] == {"z1": 0.0, "z2": 0.0, "x": 0.0}
    assert summary["first_period_errors"]["data"] == {"z1": 0.0, "z2": 0.0, "x": 0.0}
    assert summary["errors_relative"]["data"] == {"z1": 0.0, "z2": 0.0, "x": 0.0}
    # The other sources are untouched by a data file.
    assert summary["errors"]["mujoco"]["x"] > 0.0 and summary["errors"]["msm"]["x"] > 0.0
    block = summary["compare_with"]
    assert block["path"] == str(data_file) and block["format"] == fmt and block["time_column"] == "tau"
    assert block["samples"] == exported["tau"].size and block["signals"] == ["z1", "z2", "x"]
    assert block["missing_signals"] == [] and block["ignored_columns"] == []
    assert (block["tau_first"], block["tau_last"]) == (0.0, summary["t_end"])
    # No velocities: no energy, so no energy drift.
    assert summary["energy_drift"]["data"] is None
    assert summary["amplitude"]["data"] == float(np.max(np.abs(exported["x"])))
    # Its period, from linear interpolation of the crossings of its samples: the display grid
    # has exactly 200 points per exact period, so every crossing falls at the same phase between
    # two samples and the interpolation error, the same at each, cancels from the mean interval
    # (measured: equal to the last bit at fig2a and fig2b).
    assert summary["period"]["data"] == pytest.approx(summary["period"]["reference"], rel=1e-12)
    assert summary["period_si"]["data"] == summary["period"]["data"]  # omega = 1


def test_the_data_is_recorded_on_its_own_samples_and_tabled_like_the_others(fig2b, tmp_path):
    out, name, _ = fig2b
    data_file = out / f"{name}.reference.csv"
    status, stdout, stderr = _cli(_fig2b(tmp_path, "--compare-with", data_file, "--export", "csv"))
    assert status == 0, stderr
    header = [line for line in stdout.splitlines() if line.startswith("quantity")][0]
    assert header.split() == ["quantity", "reference", "msm", "mujoco", "data"]
    (energy_row,) = [line for line in stdout.splitlines() if line.startswith("energy drift")]
    assert energy_row.split()[-1] == "n/a"
    assert f"data: {data_file}" in stdout
    exported = _read_csv(data_file)
    recording = tmp_path / f"{name}.rrd"
    contents = read_recording(recording)
    for signal in OSCILLATOR_SIGNALS:
        tau, values = contents.series[series_path("signals", signal, "data")]
        # Its own samples (no interpolation): the file's values; tau to the timeline's 0.5 ns.
        assert np.array_equal(values, exported[signal])
        assert np.max(np.abs(tau - exported["tau"])) <= 0.5e-9
        _, log_error = contents.series[series_path("errors", signal, "data")]
        assert np.all(log_error == -16.0)  # |error| = 0, floored at 1e-16
    assert "data" in contents.markdown
    # Its export: its own samples again, with errors 0, and it reads back the same.
    again = _read_csv(tmp_path / f"{name}.data.csv")
    assert list(again) == ["tau", "z1", "z2", "x", "z1_error", "z2_error", "x_error"]
    assert np.array_equal(again["tau"], exported["tau"]) and np.array_equal(again["x"], exported["x"])
    assert not np.any(again["x_error"])


def test_a_perturbed_sample_is_caught_and_its_error_is_the_perturbation(fig2b, tmp_path):
    out, name, _ = fig2b
    columns = _read_csv(out / f"{name}.reference.csv")
    row = int(np.searchsorted(columns["tau"], 1.5 * api.prepare("fig2b").exact_period))  # after the first period
    columns["x"][row] += 1e-3
    run = harness.run("fig2b", periods=2, compare_with=_write_csv(tmp_path / "moved.csv", columns))
    metrics = run.comparison.metrics["data"]
    # fl(x + 1e-3) - x is 1e-3 to within one rounding of x + 1e-3 (x ~ 0.57): half an ulp of 0.57.
    assert metrics.errors["x"] == pytest.approx(1e-3, abs=np.spacing(0.57))
    assert metrics.errors["z1"] == metrics.errors["z2"] == 0.0
    assert metrics.first_period_errors["x"] == 0.0  # the moved sample is in the second period
    error = run.comparison.errors["data"]
    assert np.flatnonzero(error["x"]).tolist() == [row]
    # The error panel draws it at its own sample.
    log_error = run.display(OSCILLATOR_SIGNALS).log_errors["data"]["x"]
    assert log_error[row] == pytest.approx(-3.0, abs=1e-12) and np.all(np.delete(log_error, row) == -16.0)


def test_error_columns_are_ignored_and_the_data_is_compared_where_it_was_sampled(fig2b, tmp_path):
    # The MSM's export: its signals on the display grid and its x_error = msm - reference there.
    out, name, summary = fig2b
    msm = _read_csv(out / f"{name}.msm.csv")
    run = harness.run("fig2b", periods=2, compare_with=out / f"{name}.msm.csv")
    assert run.prepared.data.ignored == ("z1_error", "z2_error", "x_error")
    for signal in OSCILLATOR_SIGNALS:
        # Exactly the file's own error column: compared at its own times, not resampled onto
        # MuJoCo's grid (where the MSM's error is the run's, measured there).
        assert run.comparison.metrics["data"].errors[signal] == float(np.max(np.abs(msm[f"{signal}_error"])))
    assert run.comparison.metrics["data"].errors["x"] != summary["errors"]["msm"]["x"]


def test_a_file_with_some_signals_shows_the_others_as_n_a(fig2b, tmp_path):
    out, name, _ = fig2b
    columns = _read_csv(out / f"{name}.reference.csv")
    data_file = _write_csv(tmp_path / "x_only.csv", {"tau": columns["tau"], "x": columns["x"]})
    summary = _run_json(_fig2b(tmp_path / "out", "--compare-with", data_file, "--export", "csv"))
    assert summary["errors"]["data"] == {"z1": None, "z2": None, "x": 0.0}
    assert summary["errors_relative"]["data"] == {"z1": None, "z2": None, "x": 0.0}
    assert summary["compare_with"]["missing_signals"] == ["z1", "z2"]
    run = harness.run("fig2b", periods=2, compare_with=data_file)
    table = summarize(run)
    cells = {row[0]: dict(zip(table.sources, row[1:])) for row in table.rows}
    assert cells["max |z1 - ref| (run)"]["data"] == "n/a" and cells["max |x - ref| (run)"]["data"] == "0 (0 %)"
    assert cells["energy drift"]["data"] == "n/a"
    assert any("n/a for z1, z2 (not in the file)" in note for note in table.notes)
    contents = read_recording(Path(summary["recording"]))
    assert series_path("signals", "x", "data") in contents.series
    assert series_path("signals", "z1", "data") not in contents.series
    assert series_path("errors", "z1", "data") not in contents.series
    assert list(_read_csv(tmp_path / "out" / f"{Path(summary['recording']).stem}.data.csv")) == ["tau", "x", "x_error"]


# --- physical units: t_s and metres ------------------------------------------------------------------

#: fig2b in SI with k_e != 1 (omega != 1) and L = L10 + L20 = 1.2 m (lengths != L).
PHYSICAL = ["--set", "k1=2.5", "--set", "L10=0.7", "--set", "Z0=0.4"]


def test_a_file_in_seconds_and_metres_is_converted_to_tau_and_l(tmp_path):
    out, name, summary = _exported("oscillator", "fig2b", tmp_path / "si", *PHYSICAL)
    run = harness.run("fig2b", periods=2, overrides={"k1": 2.5, "L10": 0.7, "Z0": 0.4})
    scales = run.prepared.scaled.scales
    assert scales.omega != 1.0 and scales.length == pytest.approx(1.2)
    columns = _read_csv(out / f"{name}.reference.csv")
    si = {"t_s": columns["tau"] / scales.omega, **{f"{s}_m": columns[s] * scales.length for s in OSCILLATOR_SIGNALS}}
    data_file = _write_csv(tmp_path / "si.csv", si)
    converted = _run_json(_fig2b(tmp_path / "o", *PHYSICAL, "--compare-with", data_file))
    assert converted["compare_with"]["time_column"] == "t_s"
    # Each conversion there and back rounds twice: tau = omega (tau / omega) is within 2 eps tau,
    # which moves a signal by at most its rate, |dz_i/dtau| <= |v| (the springs share dx), times
    # that; a length (x L) / L is within 2 eps of itself.
    reference = run.solutions["reference"].evaluate(columns["tau"])
    for signal in OSCILLATOR_SIGNALS:
        bound = 2 * EPS * (run.prepared.t_end * np.max(np.abs(reference["v"])) + np.max(np.abs(columns[signal])))
        assert converted["errors"]["data"][signal] <= bound, signal
    # The periods in seconds are the tau ones over omega.
    assert converted["period_si"]["data"] == pytest.approx(converted["period"]["data"] / scales.omega, rel=1e-15)


def test_times_within_the_tolerance_are_clipped_into_the_run_and_beyond_it_refused(tmp_path):
    t_end = api.prepare("fig2b", periods=2).t_end
    inside = _write_csv(tmp_path / "in.csv", {"tau": np.array([-0.5e-9 * t_end, 1.0, t_end * (1 + 0.5e-9)]), "x": np.zeros(3)})
    data = api.prepare("fig2b", periods=2, compare_with=inside).data
    assert data.samples.t[0] == 0.0 and data.samples.t[-1] == t_end
    beyond = np.array([0.0, 1.0, t_end * (1 + 2 * TIME_TOLERANCE)])
    outside = _write_csv(tmp_path / "out.csv", {"tau": beyond, "x": np.zeros(3)})
    with pytest.raises(DataError, match=r"row 3 \(line 4\), column tau must be in \[0, "):
        api.prepare("fig2b", periods=2, compare_with=outside)


# --- malformed files: one line, exit 2, before any computing -------------------------------------


def _t_end() -> float:
    return api.prepare("fig2b", periods=2).t_end


#: (what is wrong, file name, contents, tokens the one line must hold). ``T`` is replaced by a
#: time past the run's end.
MALFORMED_CSV = [
    ("missing time column", "a.csv", "x,z1\n0,0\n", ["header (line 1)", "time column, tau", "t_s"]),
    ("unknown column", "a.csv", "tau,x,v\n0,0,0\n", ["header (line 1), column 3 'v'", "must be one of z1, z2, x"]),
    ("metres with tau", "a.csv", "tau,x_m\n0,0\n", ["column 2 'x_m'", "x_m goes with time column t_s"]),
    ("repeated column", "a.csv", "tau,x,x\n0,0,0\n", ["column 3 'x'", "must not repeat column 2"]),
    ("both time columns", "a.csv", "tau,t_s,x\n0,0,0\n", ["column 2 't_s'", "only time column"]),
    ("no signal", "a.csv", "tau\n0\n1\n", ["header (line 1)", "at least one signal"]),
    ("non-monotone time", "a.csv", "tau,x\n0,0\n0.2,0\n0.1,0\n", ["row 3 (line 4), column tau", "increase", "0.1 after 0.2"]),
    ("repeated time", "a.csv", "tau,x\n0,0\n0.1,0\n0.1,0\n", ["row 3 (line 4), column tau", "must increase"]),
    ("NaN", "a.csv", "tau,x\n0,0\n0.1,nan\n", ["row 2 (line 3), column x", "must be finite, got nan"]),
    ("infinity", "a.csv", "tau,x,z1\n0,0,0\n0.1,0,inf\n", ["row 2 (line 3), column z1", "must be finite, got inf"]),
    ("time after the run", "a.csv", "tau,x\n0,0\nT,0\n", ["row 2 (line 3), column tau", "must be in [0, "]),
    ("time before the run", "a.csv", "tau,x\n-0.001,0\n1,0\n", ["row 1 (line 2), column tau", "must be in [0, ", "got -0.001"]),
    ("seconds after the run", "a.csv", "t_s,x_m\n0,0\nT,0\n", ["row 2 (line 3), column t_s", " s] (the run"]),
    ("text in a cell", "a.csv", "tau,x\n0,0\n0.1,abc\n", ["row 2 (line 3), column x", "must be a number, got 'abc'"]),
    ("ragged row", "a.csv", "tau,x\n0,0\n0.1\n", ["row 2 (line 3)", "must have 2 fields like the header, got 1"]),
    ("no header", "a.csv", "0,0\n1,0\n", ["header (line 1)", "got the numbers"]),
    ("no rows", "a.csv", "tau,x\n", ["at least one row"]),
    ("empty file", "a.csv", "", ["a header line and at least one row"]),
    ("not text", "a.csv", b"\xff\xfe\x00tau", ["must be a readable CSV file", "codec"]),
    ("missing file", None, None, ["must be a readable CSV file with a header, or an NPZ file", "No such file"]),
    ("a directory", "", None, ["must be a readable CSV file", "directory"]),
    # Files from other tools (issue 15): the message names the delimiter or the column found.
    ("semicolons", "a.csv", "tau;x\n0;0\n", ["must be comma-separated", "'tau;x'", "semicolons (';')"]),
    ("tabs", "a.csv", "tau\tx\n0\t0\n", ["must be comma-separated", "tabs"]),
    ("upper-case time", "a.csv", "tAU,X\n0,0\n", ["must name a time column", "'tAU' must be written 'tau'"]),
    ("upper-case signal", "a.csv", "tau,X\n0,0\n", ["column 2 'X'", "'X' must be written 'x'"]),
    ("trailing comma", "a.csv", "tau,x,\n0,0,\n", ["must not end with a comma", "column 3 has no name"]),
    ("trailing comma in rows", "a.csv", "tau,x\n0,0,\n", ["row 1 (line 2)", "got 3 (a trailing comma?)"]),
    ("pandas index", "a.csv", ",tau,x\n0,0,0\n", ["column 1", "pandas index", "index=False"]),
    ("pandas index named", "a.csv", "Unnamed: 0,tau,x\n0,0,0\n", ["'Unnamed: 0'", "pandas index"]),
    ("text named .npz", "a.npz", "tau,x\n0,0\n", ["is not an NPZ archive", "it looks like text: 'tau,x'"]),
    ("bytes named .npz", "a.npz", b"\x00\x01\x02", ["is not an NPZ archive", "it starts with the bytes"]),
]


def _npz(**arrays):
    def write(path: Path):
        np.savez(path, **arrays)

    return write


MALFORMED_NPZ = [
    ("missing time column", _npz(x=np.zeros(2)), ["the arrays must name a time column"]),
    ("unknown column", _npz(tau=np.zeros(1), phi=np.zeros(1)), ["array 'phi'", "must be one of z1, z2, x"]),
    ("NaN", _npz(tau=np.array([0.0, 0.1, 0.2]), z2=np.array([0, 0, np.nan])), ["row 3 (index 2), column z2", "finite, got nan"]),
    ("non-monotone time", _npz(tau=np.array([0.0, 0.2, 0.1]), x=np.zeros(3)), ["row 3 (index 2), column tau", "must increase"]),
    ("time after the run", _npz(tau=np.array([0.0, 1e3]), x=np.zeros(2)), ["row 2 (index 1), column tau", "must be in [0, "]),
    ("lengths differ", _npz(tau=np.zeros(2), x=np.zeros(3)), ["array 'x'", "as many rows as 'tau' (2), got 3"]),
    ("two-dimensional", _npz(tau=np.zeros(2), x=np.zeros((2, 1))), ["array 'x'", "one-dimensional"]),
    ("not numbers", _npz(tau=np.array(["a", "b"]), x=np.zeros(2)), ["array 'tau'", "real numbers"]),
    ("no rows", _npz(tau=np.zeros(0), x=np.zeros(0)), ["at least one row"]),
    ("corrupt archive", lambda path: path.write_bytes(b"PK\x03\x04 not a zip"), ["must be a readable CSV file", "zip"]),
]


def _refused(data_file: Path, tokens: list[str], tmp_path: Path, monkeypatch):
    def computed(*args, **kwargs):
        raise AssertionError("a malformed data file must be refused before anything is computed")

    monkeypatch.setattr(api, "execute", computed)
    out = tmp_path / "out"
    status, stdout, stderr = _cli(_fig2b(out, "--compare-with", data_file))
    lines = stderr.strip().splitlines()
    assert status == 2, stderr
    assert len(lines) == 1, stderr
    assert lines[0].startswith(f"harness: error: data file {data_file}"), lines[0]
    for token in tokens:
        assert token in lines[0], (token, lines[0])
    assert stdout == "" and not out.exists()


@pytest.mark.parametrize("what, name, contents, tokens", MALFORMED_CSV, ids=[case[0] for case in MALFORMED_CSV])
def test_a_malformed_csv_is_refused_in_one_line_naming_row_and_column(what, name, contents, tokens, tmp_path, monkeypatch):
    if name is None:
        data_file = tmp_path / "missing.csv"
    elif name == "":
        data_file = tmp_path
    else:
        data_file = tmp_path / name
        if isinstance(contents, bytes):
            data_file.write_bytes(contents)
        else:
            data_file.write_text(contents.replace("T", repr(1.001 * _t_end())))
    _refused(data_file, tokens, tmp_path, monkeypatch)


@pytest.mark.parametrize("what, write, tokens", MALFORMED_NPZ, ids=[case[0] for case in MALFORMED_NPZ])
def test_a_malformed_npz_is_refused_in_one_line_naming_row_and_column(what, write, tokens, tmp_path, monkeypatch):
    data_file = tmp_path / "a.npz"
    write(data_file)
    _refused(data_file, tokens, tmp_path, monkeypatch)


def test_the_python_api_refuses_before_computing_and_takes_a_good_file(fig2b, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("tau,x\n0,0\n0.1,nan\n")
    with pytest.raises(DataError, match=r"row 2 \(line 3\), column x must be finite"):
        api.prepare("fig2b", periods=2, compare_with=bad)
    assert issubclass(DataError, harness.core.errors.HarnessInputError)
    out, name, _ = fig2b
    prepared = api.prepare("fig2b", periods=2, compare_with=out / f"{name}.reference.npz")
    # The data does not change the case: same hash and output name as without it.
    plain = api.prepare("fig2b", periods=2)
    assert api.case_hash(prepared) == api.case_hash(plain) and api.output_name(prepared) == api.output_name(plain)
    run = api.execute(prepared)
    assert run.sources == ("reference", "msm", "mujoco", "data")
    assert "data" not in run.solutions  # no dense form: it is in comparison.samples
    restored = pickle.loads(pickle.dumps(run))
    assert restored.sources == run.sources and restored.comparison.metrics["data"].errors["x"] == 0.0
    exported = run.export(OSCILLATOR_SIGNALS)
    assert exported.metrics["data/errors/x"] == 0.0 and math.isnan(exported.metrics["data/energy_drift"])
    assert not any(key.startswith("data/") for key in exported.signals)  # its samples are on their own times


def test_a_run_without_data_has_no_data_keys(fig2b_run):
    assert "compare_with" not in fig2b_run.summary
    assert "data" not in fig2b_run.summary["errors"] and "data" not in fig2b_run.summary["period"]


# --- the pendulum ---------------------------------------------------------------------------------


def test_pendulum_reference_read_back_agrees_exactly_and_its_periods_are_measured_on_the_samples(fig6, tmp_path):
    out, name, _ = fig6
    data_file = out / f"{name}.reference.csv"
    summary = _run_json(["run", "pendulum", "--preset", "fig6", "--periods", "2", "--out", tmp_path, "--compare-with", data_file])
    assert summary["errors"]["data"] == {"z1": 0.0, "z2": 0.0, "phi": 0.0}
    assert summary["energy_drift"]["data"] is None
    columns = _read_csv(out / f"{name}.reference.csv")
    assert summary["amplitude"]["phi"]["data"] == float(np.max(np.abs(columns["phi"])))
    assert summary["amplitude"]["z"]["data"] == float(np.max(np.abs(columns["z1"] + columns["z2"])))
    # The frequency estimator on the samples and on the dense form's own grid: two fits of one
    # motion over 2 swings, each within its uncertainty (measured: 1.3e-3 apart in T_z against
    # uncertainties of 0.11 each, the lines being unresolved over 2 swings). The crossings, by linear interpolation of 200
    # samples per shortest period, are off by up to h^2/8 |f''/f'| each (measured 6.9e-7 (z)
    # and 7.2e-6 (phi) relative from the dense form's).
    uncertainty = summary["period_uncertainty"]
    for motion in ("z", "phi"):
        gap = abs(summary["period"][motion]["data"] - summary["period"][motion]["reference"])
        assert gap <= uncertainty[motion]["data"] + uncertainty[motion]["reference"]
        crossings = summary["period_crossings"][motion]
        assert crossings["data"] == pytest.approx(crossings["reference"], rel=2e-5)


def test_pendulum_file_with_phi_only_shows_n_a_for_the_springs(fig6, tmp_path):
    out, name, _ = fig6
    columns = _read_csv(out / f"{name}.reference.csv")
    data_file = _write_csv(tmp_path / "phi.csv", {"tau": columns["tau"], "phi": columns["phi"]})
    run = harness.run("fig6", periods=2, compare_with=data_file)
    summary = summarize(run)
    data = summary.data
    assert data["errors"]["data"] == {"z1": None, "z2": None, "phi": 0.0}
    assert data["amplitude"]["z"]["data"] is None and data["amplitude"]["phi"]["data"] is not None
    assert data["period"]["z"]["data"] is None and data["period"]["phi"]["data"] is not None
    assert data["period_si"]["z"]["data"] is None
    cells = {row[0]: dict(zip(summary.sources, row[1:])) for row in summary.rows}
    assert cells["max |z1 - ref| (run)"]["data"] == "n/a" and cells["period z"]["data"] == "n/a"
    assert cells["amplitude max|z|"]["data"] == "n/a" and cells["energy drift"]["data"] == "n/a"
    assert json.loads(json.dumps(data, allow_nan=False)) == data


def test_pendulum_file_in_seconds_keeps_phi_in_radians_and_converts_metres(tmp_path):
    overrides = {"m": 2.0, "g": 9.81, "k1": 30.0, "k2": 75.0, "L10": 0.5, "L20": 0.5, "a10": 0.07, "a20": 0.27}
    run = harness.run("fig6", periods=1, overrides=overrides)
    scales = run.prepared.scaled.scales
    assert scales.omega != 1.0 and scales.length != 1.0  # L_s = L10 + L20 + static elongations
    tau = np.linspace(0.0, run.prepared.t_end, 301)
    reference = run.solutions["reference"].evaluate(tau)
    data_file = _write_csv(
        tmp_path / "si.csv", {"t_s": tau / scales.omega, "z1_m": reference["z1"] * scales.length, "phi": reference["phi"]}
    )
    with_data = harness.run("fig6", periods=1, overrides=overrides, compare_with=data_file)
    errors = with_data.comparison.metrics["data"].errors
    assert math.isnan(errors["z2"])
    # As for the oscillator: 2 eps of tau times the rate (|dz1/dtau| <= |v|, |dphi/dtau| = |omega|),
    # plus 2 eps of a length converted there and back (phi is not converted).
    shift = 2 * EPS * run.prepared.t_end
    assert errors["z1"] <= shift * np.max(np.abs(reference["v"])) + 2 * EPS * np.max(np.abs(reference["z1"]))
    assert errors["phi"] <= shift * np.max(np.abs(reference["omega"]))


def test_a_chains_signals_are_valid_columns_for_that_chain(tmp_path):
    # An export of a chain of five springs (z1 ... z5, x) reads back for that chain, and a
    # column of a longer chain is refused naming the chain's own signals.
    from harness.runs.data import load_data
    from harness.systems.oscillator.system import OSCILLATOR

    prepared = api.prepare("five_cubic", periods=1)
    assert prepared.signals == ("z1", "z2", "z3", "z4", "z5", "x")
    columns = {"tau": np.array([0.0, 0.5]), **{name: np.array([0.1, 0.2]) for name in prepared.signals}}
    path = _write_csv(tmp_path / "chain.csv", {**columns, "z3_error": np.zeros(2)})
    data = load_data(path, system=OSCILLATOR, scales=prepared.scaled.scales, t_end=prepared.t_end, signals=prepared.signals)
    assert data.signals == prepared.signals and data.ignored == ("z3_error",)
    longer = _write_csv(tmp_path / "longer.csv", {**columns, "z6": np.zeros(2)})
    with pytest.raises(DataError, match=r"column 8 'z6' must be one of z1, z2, z3, z4, z5, x with time column tau"):
        load_data(longer, system=OSCILLATOR, scales=prepared.scaled.scales, t_end=prepared.t_end, signals=prepared.signals)
