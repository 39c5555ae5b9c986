"""The tables and JSON of issue 8, section 4: relative errors, the pendulum's table matching the
oscillator's, periods in seconds, wording that follows the measurement, and the integrator notes.

Every expected value is computed here from the run's own trajectories or from the physical
parameters, not read back from the summary that is under test.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

import harness
from harness.outputs.registry import summarize
from harness.outputs.summaries.common import dominance_note, markdown, markdown_cell, text_table, to_json
from harness.solvers.msm import pendulum as pm

#: The physical oscillator case of the redesign baseline (k_e != 1, so omega != 1).
PHYSICAL_OSCILLATOR = {"k1": 2.5, "Lambda2": 0.3, "Z0": 0.4}
#: A physical pendulum: m = 2 kg, g = 9.81 m/s^2, k1 = 30 N/m, k2 = 75 N/m, L10 = L20 = 0.5 m,
#: with phases, so that v0 and omega0 are not 0.
PHYSICAL_PENDULUM = {
    "m": 2.0,
    "g": 9.81,
    "k1": 30.0,
    "k2": 75.0,
    "L10": 0.5,
    "L20": 0.5,
    "a10": 0.07,
    "a20": 0.27,
    "psi10": 0.5,
    "psi20": 0.3,
}


def _summarized(target: str, **options):
    run = harness.run(target, **options)
    summary = summarize(run)
    # Valid JSON (allow_nan=False): to_json raises on NaN or inf.
    assert json.loads(to_json(summary)) == summary.data
    return run, summary


@pytest.fixture(scope="module")
def fig2b():
    return _summarized("fig2b", periods=10)


@pytest.fixture(scope="module")
def fig6():
    return _summarized("fig6", periods=10)


@pytest.fixture(scope="module")
def fig6_corrected():
    return _summarized("fig6", periods=10, variant="corrected")


@pytest.fixture(scope="module")
def fig2b_euler():
    return _summarized("fig2b", periods=10, integrator="euler")


def _row(summary, label: str) -> dict[str, str]:
    (row,) = [row for row in summary.rows if row[0] == label]
    return dict(zip(summary.sources, row[1:]))


def _reference_amplitude(run, signal: str) -> float:
    return float(np.max(np.abs(run.comparison.trajectories["reference"][signal])))


# --- 1. errors relative to the amplitude --------------------------------------------------------


@pytest.mark.parametrize("case", ["fig2b", "fig6"])
def test_relative_errors_are_the_errors_over_the_reference_amplitude(case, request):
    run, summary = request.getfixturevalue(case)
    data = summary.data
    signals = list(data["errors"]["msm"])
    for key in ("errors", "first_period_errors"):
        assert set(data[f"{key}_relative"]) == set(data[key]) == {"msm", "mujoco"}
        for source in ("msm", "mujoco"):
            for signal in signals:
                expected = data[key][source][signal] / _reference_amplitude(run, signal)
                assert data[f"{key}_relative"][source][signal] == pytest.approx(expected, rel=1e-12)
    for signal in signals:
        assert data["reference_amplitudes"][signal] == _reference_amplitude(run, signal)
        expected = data["waveform_errors"]["msm"][signal] / _reference_amplitude(run, signal)
        assert data["waveform_errors_relative"]["msm"][signal] == pytest.approx(expected, rel=1e-12)


def test_fig2b_msm_run_error_is_43_percent_of_the_amplitude_in_its_cell(fig2b):
    run, summary = fig2b
    error = run.comparison.metrics["msm"].errors["x"]
    fraction = error / _reference_amplitude(run, "x")
    assert round(100.0 * fraction, 1) == 43.1  # the figure: 0.245 is 43 % of 0.568
    cell = _row(summary, "max |x - ref| (run)")["msm"]
    assert cell == f"{error:.6g} ({100.0 * fraction:.3g} %)" == "0.245132 (43.1 %)"


@pytest.mark.parametrize("case", ["fig2b", "fig6"])
def test_every_error_cell_of_the_text_and_markdown_tables_has_its_relative_error(case, request):
    _, summary = request.getfixturevalue(case)
    error_rows = [row for row in summary.rows if row[0].startswith("max |") and "predicted" not in row[0]]
    assert len(error_rows) >= 7
    text, md = text_table(summary), markdown(summary)
    for row in error_rows:
        cells = dict(zip(summary.sources, row[1:]))
        filled = {source: cell for source, cell in cells.items() if source != "reference" and cell}
        assert filled, row
        for cell in filled.values():
            assert re.fullmatch(r"\S+ \(\S+ %\)", cell), row
        assert "  ".join(row[:2]) in text or row[0] in text
        assert markdown_cell(row[0]) in md and all(markdown_cell(cell) in md for cell in filled.values())


def test_a_signal_without_motion_has_no_relative_error_and_the_json_stays_valid():
    # Purely radial: the reference's phi is 0 throughout, so "relative to its amplitude" is undefined.
    run, summary = _summarized("fig6", overrides={"z0": 0.05, "v0": 0, "phi0": 0, "omega0": 0}, periods=2)
    data = summary.data
    assert _reference_amplitude(run, "phi") == 0.0
    assert data["errors_relative"]["msm"]["phi"] is None and data["errors_relative"]["mujoco"]["phi"] is None
    assert data["errors_relative"]["mujoco"]["z1"] is not None
    assert "%" not in _row(summary, "max |phi - ref| (run)")["mujoco"]
    # No swing: the reference's phi period cannot be measured, so there is no waveform-only run.
    assert data["period"]["phi"]["reference"] is None
    assert data["waveform_errors"]["msm"] == {"z1": None, "z2": None, "phi": None}


# --- 2. the pendulum's table matches the oscillator's -------------------------------------------


def test_pendulum_table_has_amplitude_rows_per_source(fig6):
    run, summary = fig6
    for motion in ("z", "phi"):
        row = _row(summary, f"amplitude max|{motion}|")
        for source in run.sources:
            expected = float(np.max(np.abs(run.comparison.trajectories[source][motion])))
            assert summary.data["amplitude"][motion][source] == expected
            assert row[source] == f"{expected:.6g}"


def test_pendulum_title_gives_the_initial_state_and_the_amplitudes(fig6):
    run, summary = fig6
    state = run.prepared.state
    for name in ("z0", "v0", "phi0", "omega0"):
        assert f"{name} = {getattr(state, name):.6g}" in summary.title
    assert "a10 = 0.07, a20 = 0.27, psi10 = 0, psi20 = 0 (given)" in summary.title
    inverted = summarize(harness.run("fig6", overrides={"z0": 0.2, "phi0": 0.1}, periods=1))
    assert re.search(r"a10 = \S+, a20 = \S+, psi10 = \S+, psi20 = \S+ \(inverted\)", inverted.title)


def test_pendulum_mu_prediction_row_says_there_is_none(fig6):
    _, summary = fig6
    assert _row(summary, "max |phi - ref| predicted (mu)") == {"reference": "", "msm": "", "mujoco": "n/a"}
    assert "mujoco_predicted_x_error" not in summary.data


@pytest.mark.parametrize("variant", list(pm.Variant))
def test_with_frequencies_at_the_msm_own_reproduces_it(variant):
    params = pm.PendulumParams(lam=2.5, alpha1=0.35, alpha2=0.25, w=0.7)
    msm = pm.PendulumMsmSolution.of(params, pm.PendulumAmplitudes(0.07, 0.27, 0.4, -0.9), t_end=60.0, variant=variant)
    same = msm.with_frequencies(msm.gammas.longitudinal, msm.gammas.swing, source="again")
    t = np.linspace(0.0, 60.0, 3001)
    a, b = msm.evaluate(t), same.evaluate(t)
    assert same.source == "again"
    for signal in ("z1", "z2", "z", "phi", "v", "omega"):
        # Round-off of Gamma3 = Gamma1 and Gamma4 = -2 (Gamma5 + Gamma6), times tau <= 60.
        assert np.max(np.abs(a[signal] - b[signal])) < 1e-12


@pytest.mark.parametrize("variant, k", [(pm.Variant.PRINTED, 2), (pm.Variant.CORRECTED, 1)])
def test_with_frequencies_builds_each_combination_as_the_variant_does(variant, k):
    params = pm.PendulumParams(lam=2.5, alpha1=0.35, alpha2=0.25, w=0.7)
    msm = pm.PendulumMsmSolution.of(params, pm.PendulumAmplitudes(0.07, 0.27, 0.4, -0.9), t_end=1.0, variant=variant)
    oz, op = 1.1, 0.6  # far from the MSM's own 1.03, 0.69
    moved = msm.with_frequencies(oz, op, source="moved")
    # (41)-(42): the fundamental, 2 Omega_phi and Omega_z -/+ 2k Omega_phi (Gamma4 = -2 Omega_phi).
    z_frequencies = sorted([oz, 2 * op, oz - 2 * k * op, oz + 2 * k * op])
    # (43): Omega_phi, Omega_phi -/+ Omega_z, Omega_phi -/+ 2 Omega_z, 3 Omega_phi.
    phi_frequencies = sorted([op, op - oz, op + oz, op - 2 * oz, op + 2 * oz, 3 * op])
    for name, expected in (("z1", z_frequencies), ("z2", z_frequencies), ("phi", phi_frequencies)):
        old, new = getattr(msm, name), getattr(moved, name)
        assert sorted(f for _, f, _ in new.terms) == pytest.approx(expected, abs=1e-15)
        # Amplitudes, phases and the constant are the MSM's.
        assert new.constant == old.constant
        assert sorted((a, p) for a, _, p in new.terms) == sorted((a, p) for a, _, p in old.terms)
    assert moved.longitudinal_period == pytest.approx(2 * math.pi / oz) and moved.swing_period == pytest.approx(2 * math.pi / op)


def test_pendulum_waveform_errors_advance_the_msm_at_the_reference_measured_frequencies(fig6):
    run, summary = fig6
    measured = run.details.periods["reference"]
    waveform = run.solutions["msm"].with_frequencies(2 * math.pi / measured["z"], 2 * math.pi / measured["phi"], source="w")
    grid, reference = run.comparison.grid, run.comparison.trajectories["reference"]
    on_grid = waveform.evaluate(grid)
    for signal in ("z1", "z2", "phi"):
        expected = float(np.max(np.abs(on_grid[signal] - reference[signal])))
        assert summary.data["waveform_errors"]["msm"][signal] == expected
        assert _row(summary, f"max |{signal} - ref| waveform only")["msm"].startswith(f"{expected:.6g} (")
    # Not the MSM's own errors: the frequencies did change.
    assert summary.data["waveform_errors"]["msm"] != summary.data["errors"]["msm"]


def test_pendulum_notes_print_the_state_each_variant_starts_from(fig6, fig6_corrected):
    starts = []
    for run, summary in (fig6, fig6_corrected):
        state, variant = run.prepared.state, run.prepared.options.variant.value
        (note,) = [n for n in summary.notes if n.startswith("start (")]
        assert note.startswith(
            f"start (variant {variant}): z0 = {state.z0:.6g}, v0 = {state.v0:.6g}, "
            f"phi0 = {state.phi0:.6g}, omega0 = {state.omega0:.6g}"
        )
        starts.append(state)
    # The same amplitudes, two states, and with them two reference periods: 6.1090 and 6.1112 by
    # the frequency estimator (issue 10), 6.1294 and 6.1318 by the crossings (issue 8's figures).
    assert starts[0] != starts[1]
    assert round(fig6[1].data["period"]["z"]["reference"], 4) == 6.1090
    assert round(fig6_corrected[1].data["period"]["z"]["reference"], 4) == 6.1112
    assert round(fig6[1].data["period_crossings"]["z"]["reference"], 4) == 6.1294
    assert round(fig6_corrected[1].data["period_crossings"]["z"]["reference"], 4) == 6.1318


# --- 3. physical cases in seconds ---------------------------------------------------------------


def _omega_from_si(physical: dict) -> float:
    k1, k2, m = physical["k1"], physical["k2"], physical["m"]
    return math.sqrt(k1 * k2 / (k1 + k2) / m)


def _assert_divided(period, period_si, omega: float) -> None:
    assert set(period_si) == set(period)
    for key, value in period.items():
        if isinstance(value, dict):
            _assert_divided(value, period_si[key], omega)
        elif value is None:
            assert period_si[key] is None
        else:
            assert period_si[key] == pytest.approx(value / omega, rel=1e-13)


def test_physical_oscillator_reports_periods_in_seconds_and_its_si_initial_state():
    _, summary = _summarized("fig2b", overrides=PHYSICAL_OSCILLATOR, periods=2)
    data = summary.data
    omega = _omega_from_si(data["physical_si"])
    assert abs(omega - 1.0) > 0.1  # so dividing by it shows
    _assert_divided(data["period"], data["period_si"], omega)
    assert data["physical_si"]["Z0"] == pytest.approx(0.4, rel=1e-14)
    assert data["physical_si"]["V0"] == 0.0


def test_dimensionless_case_also_has_period_si_equal_to_period(fig2b):
    # Always reported: a dimensionless case is its default physical form m = L = k_e = 1.
    _, summary = fig2b
    assert summary.data["period_si"] == summary.data["period"]


def test_physical_pendulum_reports_periods_in_seconds_and_its_si_initial_state():
    run, summary = _summarized("fig6", overrides=PHYSICAL_PENDULUM, periods=2)
    data, physical = summary.data, summary.data["physical_si"]
    omega = _omega_from_si(physical)
    _assert_divided(data["period"], data["period_si"], omega)
    # L_s = L10 + L20 + Z1r + Z2r, each Z_ir solving Z (1 + Lambda_i Z^2) = m g / k_i.
    static = []
    for k, lam in ((physical["k1"], physical["Lambda1"]), (physical["k2"], physical["Lambda2"])):
        roots = np.roots([lam, 0.0, 1.0, -physical["m"] * physical["g"] / k])
        static.append(float(min(r.real for r in roots if abs(r.imag) < 1e-12 and r.real > 0)))
    length = physical["L10"] + physical["L20"] + sum(static)
    initial = data["initial"]
    assert initial["v0"] != 0.0 and initial["omega0"] != 0.0
    assert physical["Z0"] == pytest.approx(initial["z0"] * length, rel=1e-12)
    assert physical["V0"] == pytest.approx(initial["v0"] * length * omega, rel=1e-12)
    assert physical["phi0"] == initial["phi0"]
    assert physical["omega0_si"] == pytest.approx(initial["omega0"] * omega, rel=1e-12)


# --- 4. wording that follows the measurement ----------------------------------------------------


def _msm_line(summary) -> str:
    (line,) = [n for n in summary.notes if n.startswith("MSM: ")]
    return line


def test_pendulum_near_resonance_flagged_poor_is_not_called_fine():
    run, summary = _summarized("fig6", overrides={"w": 0.53}, periods=3)
    data = summary.data
    assert any(flag["kind"] == "msm_poor" for flag in data["flags"])
    assert "away from" not in data["msm_reason"]
    assert "|4 w^2 - 1| = 0.124 (the singular guard is 0.05)" in data["msm_reason"]
    line = _msm_line(summary)
    assert "; measured poor: period error " in line
    # The same numbers as the flag's (which has two decimals).
    (flag,) = [f["message"] for f in data["flags"] if f["kind"] == "msm_poor"]
    flagged = [float(x) for x in re.findall(r"([\d.]+)% \((?:z|phi)\)", flag)]
    noted = [float(x) for x in re.findall(r"([\d.]+) % \((?:z|phi)\)", line)]
    assert len(flagged) == len(noted) == 2
    assert noted == pytest.approx(flagged, rel=2e-3)


def test_a_run_not_flagged_poor_says_nothing_of_poor(fig6):
    _, summary = fig6
    assert not any(flag["kind"] == "msm_poor" for flag in summary.data["flags"])
    assert "measured poor" not in _msm_line(summary)
    assert _msm_line(summary).endswith("|4 w^2 - 1| = 0.96 (the singular guard is 0.05))")


def test_oscillator_flagged_poor_says_what_was_measured():
    _, summary = _summarized("fig2a", periods=2)
    line = _msm_line(summary)
    assert re.search(r"; measured poor: period error 8\.\d+ %, waveform-only x error [\d.]+ % of the amplitude$", line)


# --- 5. integrators -----------------------------------------------------------------------------


def test_euler_and_implicitfast_are_identical_and_the_notes_say_so(fig2b_euler):
    run, summary = fig2b_euler
    implicit_run, implicit = _summarized("fig2b", periods=10, integrator="implicitfast")
    assert implicit_run.comparison.metrics["mujoco"].errors == run.comparison.metrics["mujoco"].errors
    for s in (summary, implicit):
        assert any("euler and implicitfast give identical results here" in note for note in s.notes)


def test_rk4_has_no_integrator_note(fig2b):
    _, summary = fig2b
    assert not any("identical results" in note for note in summary.notes)


def test_euler_x_error_is_timestep_error_and_the_notes_say_so(fig2b_euler):
    run, summary = fig2b_euler
    measured = run.comparison.metrics["mujoco"].errors["x"]
    ratio = measured / run.details.mujoco_predicted_x_error
    assert 20 < ratio < 40  # issue 8: 8.3e-4, 28x the prediction
    assert (
        f"MuJoCo's x error is {ratio:.3g}x the junction-mass prediction: timestep error dominates (reduce --dt)"
        in summary.notes
    )


def test_rk4_x_error_is_the_junction_mass_error_and_the_notes_say_so(fig2b):
    _, summary = fig2b
    assert any(
        note.startswith("MuJoCo's x error matches the junction-mass prediction (mu): modelling error dominates")
        for note in summary.notes
    )


def test_pendulum_says_nothing_of_dominance():
    _, summary = _summarized("fig6", periods=2, integrator="euler")
    assert any("identical results" in note for note in summary.notes)
    assert not any("junction-mass prediction" in note for note in summary.notes)


@pytest.mark.parametrize(
    "measured, predicted, expected",
    [
        (2.01, 1.0, "timestep error dominates"),
        (2.0, 1.0, "modelling error dominates"),
        (0.5, 1.0, "modelling error dominates"),
        (0.4, 1.0, "0.4x the junction-mass prediction"),
    ],
)
def test_dominance_wording_by_ratio(measured, predicted, expected):
    (note,) = dominance_note(measured, predicted)
    assert expected in note
    assert dominance_note(None, 1.0) == dominance_note(1.0, None) == []
