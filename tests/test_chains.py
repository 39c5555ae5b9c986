"""Issue 11 at the level of a run: springs given as a list (``--spring``, ``[[springs]]``), the
chain presets, the derived source, refusals with the computed bound, and `harness check`.

The solver-level acceptance lives beside each solver: tests/test_spring_laws.py and
tests/test_n_springs.py (laws, N springs, exact period, reference), tests/test_mujoco_chain.py
(the N-spring MjSpec model, the paper's two springs bitwise, the generalised mu law within 20 %,
user laws at native speed), tests/test_derivation.py (the derived asymptotics reproduce
(29)-(33); next-order scaling).
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest

from harness.cli import main
from harness.core.case import Case, ScaledCase
from harness.core.chain_spec import parse_spring
from harness.runs.api import execute, prepare
from harness.runs.oscillator import OscillatorOptions
from harness.runs.oscillator import prepare as prepare_oscillator
from harness.systems.oscillator.chain import PhysicalChain
from harness.systems.oscillator.params import PRESETS, PositionVelocity

from helpers import assert_refused_in_one_line


def _json_run(arguments, tmp_path):
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        status = main(["run", *arguments, "--out", str(tmp_path), "--json"])
    assert status == 0, stderr.getvalue()
    return json.loads(stdout.getvalue())


def test_springs_on_the_command_line_run_with_the_derived_source(tmp_path):
    summary = _json_run(
        ["oscillator", "--spring", "cubic:k=1,Lambda=0.8", "--spring", "linear:k=8", "--set", "z0=0.3", "--periods", "2"],
        tmp_path,
    )
    assert set(summary["sources"]) == {"reference", "mujoco", "derived"}
    assert "msm_not_applicable" in json.dumps(summary["flags"])
    # The reference's measured period is the exact one (estimator: ~1e-15 on the oscillator).
    assert summary["period"]["reference"] == pytest.approx(summary["period"]["exact"], rel=1e-9)


def test_two_cubic_springs_given_as_a_list_are_the_papers_chain(tmp_path):
    # k1 = 11/10, k2 = 11: lam = 10 ... the paper's parameters, so the MSM applies.
    listed = prepare("oscillator", springs=["cubic:k=1.1,Lambda=1.9", "cubic:k=0.11,Lambda=1.4"])
    assert type(listed.scaled.case.params).__name__ == "OscillatorParams"
    assert listed.scaled.case.params.lam == pytest.approx(0.1, rel=1e-15)
    assert listed.inversion.applicable


def test_the_general_chain_path_of_two_cubic_springs_equals_the_papers_path():
    # The same fig2b springs as a general chain (not mapped to lam, alpha): the reference is the
    # same motion to <= 1e-12 (issue 11), and MuJoCo the same run to round-off (bitwise at the
    # solver level: tests/test_mujoco_chain.py).
    paper = prepare("fig2b", overrides={"z0": 0.55}, periods=3)
    params = paper.scaled.case.params
    physical = params.to_physical()
    springs = [
        parse_spring(f"cubic:k={physical.k1!r},Lambda={physical.Lambda1!r},L0={physical.L10!r}"),
        parse_spring(f"cubic:k={physical.k2!r},Lambda={physical.Lambda2!r},L0={physical.L20!r}"),
    ]
    chain = PhysicalChain(m=physical.m, springs=tuple(springs))
    case = ScaledCase(Case(chain.to_dimensionless(), PositionVelocity(0.55, 0.0), "fig2b"), chain.scales)
    general = prepare_oscillator(case, OscillatorOptions(periods=3))
    assert general.exact_period == pytest.approx(paper.exact_period, rel=1e-13)
    a, b = execute(paper), execute(general)
    grid = np.linspace(0.0, paper.t_end, 2001)
    for signal in ("x", "z1", "z2"):
        reference_gap = np.max(np.abs(a.solutions["reference"].evaluate(grid)[signal] - b.solutions["reference"].evaluate(grid)[signal]))
        assert reference_gap <= 1e-12, signal
        mujoco_gap = np.max(np.abs(a.solutions["mujoco"].evaluate(grid)[signal] - b.solutions["mujoco"].evaluate(grid)[signal]))
        # Measured 0 to 1e-15: the SI spring constants differ by an ulp at most.
        assert mujoco_gap <= 1e-12, signal


@pytest.mark.parametrize("name", ["telli_kopmaz", "five_cubic", "soft_spring"])
def test_chain_presets_run_and_mujoco_follows_the_generalised_mu_law(name):
    run = execute(prepare(name, periods=3))
    assert run.signals == (*(f"z{i}" for i in range(1, len(run.prepared.chain.springs) + 1)), "x")
    measured = run.comparison.metrics["mujoco"].errors["x"]
    # Issue 11: within 20 % of the law (measured 1.0000 at every preset).
    assert measured == pytest.approx(run.details.mujoco_predicted_x_error, rel=0.2)
    assert "derived" in run.solutions


def test_a_soft_spring_beyond_its_monotone_range_is_refused_with_the_bound(tmp_path, capsys):
    # 1/sqrt(3 * 0.5) = 0.8165 m is where the soft law stops increasing.
    assert_refused_in_one_line(
        "oscillator", ["--spring", "cubic:k=2,Lambda=-0.5", "--spring", "linear:k=2", "--set", "z0=2.0"],
        "x must be <", "0.816", tmp_path / "out", capsys,
    )


def test_a_law_not_increasing_at_rest_is_refused(tmp_path, capsys):
    assert_refused_in_one_line(
        "oscillator", ["--spring", "expression:k=1,f=z**3", "--spring", "linear:k=2", "--set", "z0=0.1"],
        "strictly increasing at z = 0", "f'(0)", tmp_path / "out", capsys,
    )


@pytest.mark.parametrize(
    "spring, message",
    [("cubic:k=1", "cubic spring must give Lambda"), ("cubic:Lambda=1", "spring k must be given"), ("wire:k=1", "spring law must be one of")],
)
def test_malformed_springs_are_one_line(spring, message, tmp_path, capsys):
    assert_refused_in_one_line("oscillator", ["--spring", spring, "--set", "z0=0.1"], message, "", tmp_path / "out", capsys)


def test_harness_check_works_on_a_chain_preset_unchanged(tmp_path, capsys):
    assert main(["baseline", "five_cubic", "--out", str(tmp_path / "golden"), "--workers", "1"]) == 0
    assert main(["check", "five_cubic", "--baselines", str(tmp_path / "golden"), "--workers", "1", "--out", str(tmp_path)]) == 0
    # A changed start is a regression, caught. (A changed mass is not: the dimensionless motion,
    # in tau = omega t, does not depend on m.)
    arguments = ["check", "five_cubic", "--baselines", str(tmp_path / "golden"), "--workers", "1", "--out", str(tmp_path)]
    assert main([*arguments, "--set", "z0=0.45"]) == 1
    assert main([*arguments, "--set", "m=1.1"]) == 0
    capsys.readouterr()


def test_presets_keep_the_papers_cases():
    assert {"fig2a", "fig2b"} <= set(PRESETS) and math.isclose(PRESETS["fig2b"].params.lam, 0.1)


def test_a_user_law_by_import_path_runs_from_a_scenario_file(tmp_path):
    scenario = tmp_path / "fene.toml"
    scenario.write_text(
        'format_version = 1\nsystem = "oscillator"\n'
        '[[springs]]\nlaw = "user"\nk = 2.0\nforce = "harness.core.example_laws:fene"\n'
        'slope = "harness.core.example_laws:fene_slope"\n'
        '[[springs]]\nlaw = "linear"\nk = 2.0\n[initial]\nz0 = 0.5\n[run]\nperiods = 2\n'
    )
    # A scenario file is data: its user law is imported on request only.
    summary = _json_run([str(scenario), "--allow-user-laws"], tmp_path / "out")
    # No symbolic form, so no derived source; MuJoCo ran the law in the native callback and
    # follows the mu law (measured 1.000).
    assert set(summary["sources"]) == {"reference", "mujoco"}
    # ... and the run says why.
    assert "no derived source either: a user law given by import path has no symbolic form" in json.dumps(summary["flags"])
    assert summary["errors"]["mujoco"]["x"] == pytest.approx(summary["mujoco_predicted_x_error"], rel=0.2)


def test_advise_on_five_springs_meets_its_target():
    from harness.studies.advise import advise, check_advice

    advice = advise(prepare("five_cubic"), target=1e-3)
    check = check_advice(advice)
    # The fastest of the four junction modes sets h; measured/target 0.999 here.
    assert check.met and check.measured_error > 0.5 * advice.target
