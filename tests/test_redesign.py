"""The redesign (issue 7) changed no number, and its seams hold.

`tests/data/redesign_baseline.json` holds the ``--json`` summaries of four runs, saved from the
tree before the redesign (commit 03fa5ea, on a CPU with AVX-512), and every series
`read_recording` returns from their recordings, every `EVERY`-th point and the last (saved
from commit d1da6df on an AMD EPYC with AVX2; issue 16 replaced their SHA-256 digests, which
no other CPU could match, by values). Work that changes outputs on purpose lists the keys it
changed and re-saves the file with ``HARNESS_REGENERATE_FIXTURES=1 pytest tests/test_redesign.py``.
"""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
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
#: Every number may move by this much of its scale, max(|number|, 1): the numbers are lengths,
#: times and energies in the units L, 1/omega, k_e L^2, or ratios of them, so round-off in them is
#: relative to 1 even where the number is a small difference. Measured: the largest move of a
#: summary number between the CPU of the saved file (AVX-512) and an AMD EPYC (AVX2) is 1.7e-11
#: (fig6 waveform_errors_relative/msm/phi; the measured periods behind it 2.5e-11 of 9.07, the
#: least-squares period fit amplifies round-off), and of a series value, between the DOP853
#: kernel's old BLAS-ordered and its plain stage sums, 2.5e-15 (fig2b reference x). 1e-9 is 60x
#: the first, and 1000x below the 1e-6 of `harness check`'s default tube.
ROUND_OFF = 1e-9
#: The series are saved at every EVERY-th point of their grid, and the last.
EVERY = 40


def _sampled(values: np.ndarray) -> list[float]:
    index = np.unique(np.append(np.arange(0, values.size, EVERY), values.size - 1))
    return values[index].tolist()


def _capture(name: str, tmp_path: Path, capsys) -> dict:
    out = tmp_path / name
    assert main(["run", *CASES[name], "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    contents = read_recording(next(out.glob("*.rrd")))
    series = {
        entity: {"n": int(tau.size), "tau": _sampled(tau), "values": _sampled(values)}
        for entity, (tau, values) in sorted(contents.series.items())
    }
    return {"summary": summary, "series": series}


def _linear(path: str, values: np.ndarray) -> np.ndarray:
    """The recorded values in the units of their signal: the error series hold log10 |error|."""
    return 10.0**values if path.removeprefix("/series/").startswith("/errors/") else values


def _differences(before, after, path: str = "") -> list[str]:
    """Every leaf where ``after`` differs from ``before`` by more than `ROUND_OFF` of its scale."""
    if isinstance(before, dict):
        if set(before) != set(after):
            return [f"{path}: keys {sorted(set(before) ^ set(after))}"]
        return [d for key in before if key not in VOLATILE for d in _differences(before[key], after[key], f"{path}/{key}")]
    if isinstance(before, list) and before and all(isinstance(b, float) for b in before):
        if len(before) != len(after):
            return [f"{path}: length {len(before)} != {len(after)}"]
        old, new = _linear(path, np.array(before)), _linear(path, np.array(after, dtype=float))
        scale = max(float(np.max(np.abs(old))), 1.0)
        worst = int(np.argmax(np.abs(new - old)))
        if abs(new[worst] - old[worst]) <= ROUND_OFF * scale:
            return []
        return [f"{path}[{worst}]: {old[worst]!r} != {new[worst]!r} (scale {scale:.3g})"]
    if isinstance(before, list):
        if len(before) != len(after):
            return [f"{path}: length {len(before)} != {len(after)}"]
        return [d for i, (b, a) in enumerate(zip(before, after)) for d in _differences(b, a, f"{path}[{i}]")]
    if before == after:
        return []
    if isinstance(before, float) and isinstance(after, float) and abs(after - before) <= ROUND_OFF * max(abs(before), 1.0):
        return []
    return [f"{path}: {before!r} != {after!r}"]


@pytest.fixture(scope="module")
def baseline() -> dict:
    return json.loads(BASELINE.read_text())


@pytest.mark.parametrize("name", list(CASES))
def test_redesign_changed_no_number_and_no_recorded_series_beyond_round_off(name, baseline, tmp_path, capsys):
    saved = baseline["cases"][name]
    if baseline["versions"] != library_versions():
        pytest.skip(f"baseline saved under {baseline['versions']}, running {library_versions()}: numbers may differ")
    current = _capture(name, tmp_path, capsys)
    assert _differences(saved, current) == []


def test_a_number_moved_beyond_round_off_is_reported(baseline):
    # The rule above must be able to fail: a summary number and a series value moved by 10x the
    # tolerance of their scale.
    saved = baseline["cases"]["fig2b"]
    moved = json.loads(json.dumps(saved))
    moved["summary"]["period"]["exact"] += 10 * ROUND_OFF * max(abs(moved["summary"]["period"]["exact"]), 1.0)
    moved["series"]["/signals/x/base/reference"]["values"][3] += 10 * ROUND_OFF
    # An error series holds log10 |error|: moved in the error itself, not in its logarithm.
    errors = moved["series"]["/errors/x/overlay/mujoco"]["values"]
    errors[5] = float(np.log10(10.0 ** errors[5] + 10 * ROUND_OFF))
    errors[6] = float(np.log10(10.0 ** errors[6] + 0.1 * ROUND_OFF))  # within round-off: not reported
    found = _differences(saved, moved)
    assert [d.split(":")[0] for d in found] == [
        "/series//errors/x/overlay/mujoco/values[5]",
        "/series//signals/x/base/reference/values[3]",
        "/summary/period/exact",
    ]


@pytest.mark.skipif(not os.environ.get("HARNESS_REGENERATE_FIXTURES"), reason="set HARNESS_REGENERATE_FIXTURES=1")
def test_regenerate_baseline(tmp_path, capsys):
    cases = {name: _capture(name, tmp_path, capsys) for name in CASES}
    BASELINE.write_text(json.dumps({"versions": library_versions(), "every": EVERY, "cases": cases}, indent=1, sort_keys=True) + "\n")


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
    with pytest.raises(harness.core.errors.OptionError, match="keywords of a run of the oscillator must be among overrides, .*, msm_order, got variant"):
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


