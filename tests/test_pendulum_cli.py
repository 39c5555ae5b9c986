"""`harness run pendulum`: the bad-input table extended for the pendulum, and the JSON summary."""

import json
from pathlib import Path

import pytest
from helpers import assert_refused_in_one_line

from harness.cli import main
from harness.outputs.recording import read_recording, series_path

BAD_INPUTS = [
    (["--set", "w=0"], "w", "(0, "),
    (["--set", "w=-0.5"], "w", "(0, "),
    (["--set", "w=1.2"], "w", "natural length"),  # fig6 springs: bound 1.0589
    (["--set", "w=nan"], "w", "finite"),
    (["--set", "g=0"], "g", "> 0"),
    (["--set", "g=-9.81"], "g", "> 0"),
    (["--set", "lam=0"], "lam", "> 0"),
    (["--set", "alpha1=-1"], "alpha1", ">= 0"),
    (["--set", "a10=0", "--set", "a20=0"], "a10 and a20", "not both be 0"),
    (["--set", "a10=-0.1"], "a10 and a20", ">= 0"),
    (["--set", "a10=0.1", "--set", "z0=0.1"], "initial state", "one group"),
    (["--set", "z0=0", "--set", "v0=0", "--set", "phi0=0", "--set", "omega0=0"], "z0, v0, phi0, omega0", "not all be 0"),
    (["--set", "z0=0.1", "--set", "phi0=4"], "phi0", "(-pi, pi)"),
    (["--set", "z0=-1.5", "--set", "phi0=0.1"], "z0", "> -1"),
    (["--set", "w=0.49"], "initial state", "internal resonance"),
    (["--set", "b0=0.1"], "--set", "name must be one of"),
    (["--set", "w=0.7", "--set", "g=9.81"], "--set", "not both"),
    (["--variant", "fixed"], "--variant", "choose from"),
    (["--mu", "0"], "mu", "(0, 1)"),
    (["--dt", "1"], "dt", "stability limit"),
    (["--periods", "0"], "periods", "[1, 10000]"),
]


@pytest.mark.parametrize(("arguments", "field", "range_token"), BAD_INPUTS)
def test_bad_pendulum_input_is_refused_in_one_line(arguments, field, range_token, tmp_path, capsys):
    assert_refused_in_one_line("pendulum", arguments, field, range_token, tmp_path / "out", capsys)


def test_pendulum_summary_has_the_documented_keys(fig6_run):
    summary = fig6_run.summary
    assert set(summary["params"]) >= {"lam", "alpha1", "alpha2", "w"}
    for motion in ("z", "phi"):
        assert set(summary["period"][motion]) >= {"reference", "msm", "msm_measured", "mujoco"}
    for source in ("msm", "mujoco"):
        assert set(summary["errors"][source]) == {"z1", "z2", "phi"}
    recording = Path(summary["recording"])
    # --periods 2 is not the preset's 10: the name is the preset's plus 8 hex digits of the case.
    assert recording.parent == fig6_run.out and recording.name.startswith("fig6-") and len(recording.stem) == len("fig6") + 9
    assert summary["variant"] == "printed" and summary["msm_applicable"] is True
    assert any("w = 0.7" in note for note in summary["notes"])
    assert {"harness", "mujoco", "integrator", "h", "mu", "units"} <= set(summary["provenance"])
    # The swing period is measured to ~1e-10 on the reference; MuJoCo at mu = 1e-4 differs from it
    # by the junction-inertia shift, ~mu <s^2>/2 ~ 1e-5 relative (tests/test_pendulum_mujoco.py).
    assert summary["period"]["phi"]["mujoco"] == pytest.approx(summary["period"]["phi"]["reference"], rel=1e-4)
    assert summary["errors"]["mujoco"]["phi"] < 1e-3


def test_pendulum_recording_reads_back(fig6_run):
    summary = fig6_run.summary
    contents = read_recording(fig6_run.recording)
    _, phi = contents.series[series_path("signals", "phi", "mujoco")]
    _, phi_reference = contents.series[series_path("signals", "phi", "reference")]
    _, log_error = contents.series[series_path("errors", "phi", "mujoco")]
    # The error panel's peak is the full-resolution error (measured: equal to 4e-16 relative);
    # the signals themselves are drawn on the display grid, between the MuJoCo steps.
    assert 10.0 ** max(log_error) == pytest.approx(summary["errors"]["mujoco"]["phi"], rel=1e-12)
    assert max(abs(phi - phi_reference)) <= summary["errors"]["mujoco"]["phi"] * (1 + 1e-12)
    assert {"/scene/pivot", "/scene/body", "/scene/spring1"} <= set(contents.entity_paths)


def test_near_internal_resonance_the_msm_is_not_applicable_and_the_run_goes_on(tmp_path, capsys):
    argv = ["run", "pendulum", "--set", "w=0.49", "--set", "z0=0.05", "--set", "phi0=0.2", "--periods", "1"]
    assert main([*argv, "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["msm_applicable"] is False and "4 w^2 = 1" in summary["msm_reason"]
    assert summary["errors"]["msm"] == {"z1": None, "z2": None, "phi": None}
    assert summary["errors"]["mujoco"]["phi"] is not None
    assert "msm_not_applicable" in [flag["kind"] for flag in summary["flags"]]
