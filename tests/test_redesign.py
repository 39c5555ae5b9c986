"""The redesign (issue 7) changed no number, and its seams hold.

`tests/data/redesign_baseline.json` holds the ``--json`` summaries of four runs, and a SHA-256
digest of every series `read_recording` returns from their recordings, saved from the tree
before the redesign (commit 03fa5ea). Work that changes outputs on purpose lists the keys it
changed and re-saves the file with ``HARNESS_REGENERATE_FIXTURES=1 pytest tests/test_redesign.py``.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

import harness
from harness.cli import main
from harness.core.springs import SeriesChain, SpringLaw
from harness.core.version import library_versions
from harness.outputs.recording import read_recording

BASELINE = Path(__file__).parent / "data" / "redesign_baseline.json"
ROOT = Path(__file__).resolve().parent.parent

#: The four runs of the acceptance: both oscillator presets, the pendulum, and physical --set names.
CASES = {
    "fig2a": ["oscillator", "--preset", "fig2a"],
    "fig2b": ["oscillator", "--preset", "fig2b"],
    "fig6": ["pendulum", "--preset", "fig6"],
    "physical": ["oscillator", "--preset", "fig2b", "--set", "k1=2.5", "--set", "Lambda2=0.3", "--set", "Z0=0.4"],
}
#: Fields that change from run to run (wall clock, the temporary output path).
VOLATILE = {"wall_seconds", "recording"}
#: Round-off fields whose sum order changed where copies of a formula merged into one: the
#: energies of MuJoCo's samples are now summed by the one energy of each system. They may
#: differ by a few ulp of the energy (measured: fig6 mujoco energy drift 1.6315e-13 before,
#: 1.6320e-13 after, i.e. 5.6e-17, a quarter ulp of the energy 0.3).
ROUND_OFF = {"energy_drift", "junction_residual", "fast_mode_amplitude"}
ROUND_OFF_ULPS = 8


def _digest(values: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(values, dtype=np.float64).tobytes()).hexdigest()


def _capture(name: str, tmp_path: Path, capsys) -> dict:
    out = tmp_path / name
    assert main(["run", *CASES[name], "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    contents = read_recording(next(out.glob("*.rrd")))
    digests = {
        entity: {"tau": _digest(tau), "values": _digest(values), "n": int(tau.size)}
        for entity, (tau, values) in sorted(contents.series.items())
    }
    return {"summary": summary, "series_sha256": digests}


def _differences(before, after, path: str = "") -> list[str]:
    """Every leaf where ``after`` differs from ``before``, round-off fields within their ulps."""
    if isinstance(before, dict):
        if set(before) != set(after):
            return [f"{path}: keys {sorted(set(before) ^ set(after))}"]
        return [d for key in before if key not in VOLATILE for d in _differences(before[key], after[key], f"{path}/{key}")]
    if isinstance(before, list):
        if len(before) != len(after):
            return [f"{path}: length {len(before)} != {len(after)}"]
        return [d for i, (b, a) in enumerate(zip(before, after)) for d in _differences(b, a, f"{path}[{i}]")]
    if before == after:
        return []
    if any(f"/{field}" in path for field in ROUND_OFF) and isinstance(before, float) and isinstance(after, float):
        # A few ulp of the energy (order 1 here), not of the tiny drift itself.
        if abs(after - before) <= ROUND_OFF_ULPS * np.spacing(1.0):
            return []
    return [f"{path}: {before!r} != {after!r}"]


@pytest.fixture(scope="module")
def baseline() -> dict:
    return json.loads(BASELINE.read_text())


@pytest.mark.parametrize("name", list(CASES))
def test_redesign_changed_no_number_and_no_recorded_series(name, baseline, tmp_path, capsys):
    saved = baseline["cases"][name]
    if baseline["versions"] != library_versions():
        pytest.skip(f"baseline saved under {baseline['versions']}, running {library_versions()}: numbers may differ")
    current = _capture(name, tmp_path, capsys)
    assert _differences(saved, current) == []


@pytest.mark.skipif(not os.environ.get("HARNESS_REGENERATE_FIXTURES"), reason="set HARNESS_REGENERATE_FIXTURES=1")
def test_regenerate_baseline(tmp_path, capsys):
    cases = {name: _capture(name, tmp_path, capsys) for name in CASES}
    BASELINE.write_text(json.dumps({"versions": library_versions(), "cases": cases}, indent=1, sort_keys=True) + "\n")


def test_import_layers_contract_holds():
    # import-linter's `layers` contract in pyproject.toml: core <- systems <- solvers | compare
    # <- runs <- outputs <- bench <- cli, siblings independent.
    linter = Path(sys.executable).parent / "lint-imports"
    result = subprocess.run([str(linter), "--config", str(ROOT / "pyproject.toml")], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1 kept, 0 broken" in result.stdout


def test_run_pickles_and_exports_what_a_baseline_stores():
    run = harness.run("fig2b", periods=2.5)
    restored = pickle.loads(pickle.dumps(run))
    assert restored.sources == ("reference", "msm", "mujoco")
    grid = np.linspace(0.0, run.prepared.t_end, 17)
    for source, solution in run.solutions.items():
        assert np.array_equal(restored.solutions[source].evaluate(grid)["x"], solution.evaluate(grid)["x"])
    exported = restored.export(("z1", "z2", "x"), grid)
    assert set(exported.signals) == {f"{s}/{n}" for s in run.sources for n in ("z1", "z2", "x")}
    assert np.array_equal(exported.signals["reference/x"], run.solutions["reference"].evaluate(grid)["x"])
    assert exported.metrics["mujoco/errors/x"] == run.comparison.metrics["mujoco"].errors["x"]
    assert exported.metrics["reference/period"] == run.comparison.metrics["reference"].period
    assert set(exported.versions) >= {"harness", "mujoco", "numpy", "scipy"}


def test_python_api_gives_what_the_cli_gives(tmp_path, capsys):
    assert main(["run", "oscillator", "--preset", "fig2a", "--periods", "2", "--out", str(tmp_path), "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)
    run = harness.run("fig2a", periods=2)
    assert run.comparison.metrics["mujoco"].errors["x"] == cli["errors"]["mujoco"]["x"]
    assert run.prepared.exact_period == cli["period"]["exact"]


def test_python_api_refuses_bad_input_with_the_field_named():
    with pytest.raises(harness.core.errors.ParameterError, match="lam must be > 0"):
        harness.run("fig2a", overrides={"lam": -1})
    with pytest.raises(harness.core.errors.OptionError, match="variant must be one of printed, corrected"):
        harness.run("fig6", variant="typo")
    with pytest.raises(harness.core.errors.OptionError, match="options of oscillator must be among msm_order"):
        harness.run("fig2a", variant="printed")


class LinearSpring:
    """A law written here, not in the harness: f(z) = z."""

    def force(self, z):
        return z * 1.0

    def slope(self, z):
        return 1.0 + 0.0 * z

    def curvature(self, z):
        return 0.0 * z

    def potential(self, z):
        return 0.5 * z * z

    def elongation(self, f):
        return f * 1.0

    def force_divided_difference(self, a, b):
        return 1.0 + 0.0 * a

    def potential_divided_difference(self, a, b):
        return 0.5 * (a + b)


def test_chain_takes_any_law_that_satisfies_the_spring_law_protocol():
    from harness.systems.oscillator import exact

    assert isinstance(LinearSpring(), SpringLaw)
    # Two linear springs of stiffness 2 in series are one of stiffness 1 (units of k_e): the
    # period is 2 pi exactly, so the quadrature must give it to its tolerance (2e-14 relative).
    chain = SeriesChain((2.0, 2.0), (LinearSpring(), LinearSpring()))
    force, (z1, z2) = chain.split(0.3)
    assert force == pytest.approx(0.3, rel=1e-15) and z1 == pytest.approx(0.15, rel=1e-15)
    period = exact.period(chain, exact.turning_point(chain, x0=0.3, v0=0.0))
    assert period == pytest.approx(2.0 * np.pi, rel=1e-13)


def test_a_built_wheel_ships_the_mjcf_models(tmp_path):
    # A plain `pip install .` installs the wheel: the models must be inside it, next to the code.
    # (No build isolation: the test extra brings a setuptools with bdist_wheel; no download.)
    result = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp_path), str(ROOT)],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    with zipfile.ZipFile(next(tmp_path.glob("harness-*.whl"))) as wheel:
        names = set(wheel.namelist())
    assert {"harness/models/oscillator.xml", "harness/models/pendulum.xml"} <= names
