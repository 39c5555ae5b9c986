"""`harness run oscillator` end to end: JSON summary, recording read back, no callback left."""

import json
from pathlib import Path

import numpy as np
import pytest
from callback_checks import assert_nothing_installed

from harness.cli import main
from harness.outputs.recording import read_recording, series_path


def test_json_summary_has_the_documented_keys_and_sane_values(fig2b_run):
    out, summary = fig2b_run.out, fig2b_run.summary
    assert "period (exact" in fig2b_run.stderr  # the table went to stderr
    assert set(summary["params"]) >= {"lam", "alpha1", "alpha2"}
    assert set(summary["period"]) >= {"exact", "reference", "msm", "mujoco"}
    for source in ("msm", "mujoco"):
        assert set(summary["errors"][source]) == {"x", "z1", "z2"}
        assert set(summary["first_period_errors"][source]) == {"x", "z1", "z2"}
    for key in ("waveform_errors", "msm_applicable", "msm_reason", "fast_mode_amplitude", "flags", "provenance"):
        assert key in summary
    assert {"harness", "mujoco", "numpy", "scipy", "integrator", "h", "mu", "units"} <= set(summary["provenance"])
    recording = Path(summary["recording"])
    # --periods 2 is not the preset's 10: the name is the preset's plus 8 hex digits of the case.
    assert recording.parent == out and recording.name.startswith("fig2b-") and len(recording.stem) == len("fig2b") + 9
    # The reference period is the quadrature's to 1e-10 (tests/test_reference.py).
    assert summary["period"]["reference"] == pytest.approx(summary["period"]["exact"], rel=1e-10)
    # Fig. 2(b) at mu = 1e-4: junction-inertia error ~4e-6 over 2 periods; 1e-4 is far above it
    # and far below any real mistake (amplitude 0.57).
    assert summary["errors"]["mujoco"]["x"] < 1e-4
    assert summary["msm_applicable"] is True
    assert not (out / "MUJOCO_LOG.TXT").exists()


def test_recording_reads_back_what_the_run_computed(fig2b_run):
    summary = fig2b_run.summary
    contents = read_recording(fig2b_run.recording)
    t, x_mujoco = contents.series[series_path("signals", "x", "mujoco")]
    _, x_reference = contents.series[series_path("signals", "x", "reference")]
    _, log_error = contents.series[series_path("errors", "x", "mujoco")]
    # The display grid: uniform up to the 1 ns rounding of the duration timeline.
    assert t[0] == 0.0 and np.ptp(np.diff(t)) <= 2e-9
    assert len(t) == 200 * summary["periods"] + 1
    assert "fig2b" in contents.markdown
    # The error panel draws log10 of the largest |error| per bin over every MuJoCo step, so its
    # peak is the run's full-resolution error (measured: equal to 3e-16 relative)...
    assert 10.0 ** np.max(log_error) == pytest.approx(summary["errors"]["mujoco"]["x"], rel=1e-12)
    # ... and it lies above the error between the drawn signals at every display point.
    assert np.all(10.0 ** log_error >= np.abs(x_mujoco - x_reference) * (1 - 1e-12))


def test_no_callback_is_left_installed_after_runs_and_refusals(tmp_path, capsys):
    assert main(["run", "oscillator", "--periods", "1", "--out", str(tmp_path)]) == 0
    assert main(["run", "oscillator", "--dt", "9", "--out", str(tmp_path / "x")]) == 2
    assert_nothing_installed()


def test_msm_not_applicable_beyond_the_fold_and_the_run_goes_on(tmp_path, capsys):
    argv = ["run", "oscillator", "--preset", "fig2a", "--set", "z0=0.7", "--periods", "1", "--out", str(tmp_path), "--json"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["msm_applicable"] is False
    assert "fold" in summary["msm_reason"]
    assert summary["errors"]["msm"] == {"x": None, "z1": None, "z2": None}
    assert summary["errors"]["mujoco"]["x"] is not None
    assert "msm_not_applicable" in [flag["kind"] for flag in summary["flags"]]


def test_view_without_display_says_so_in_one_line(fig2b_run, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(fig2b_run.recording)]) == 2
    line = capsys.readouterr().err.strip()
    assert "no display" in line and "--web" in line and "\n" not in line


def test_view_refuses_an_unreadable_recording(tmp_path, capsys):
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"not a recording")
    assert main(["view", str(bad), "--web"]) == 2
    assert capsys.readouterr().err.startswith("harness: error: cannot read recording")
