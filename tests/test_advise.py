"""`harness advise`: the mu and h for a target x error, predicted from the first-order law and
RK4's order, and checked by running MuJoCo with them (harness.studies.advise)."""

import json
import math

import numpy as np
import pytest
from PIL import Image

from harness.core.errors import OptionError
from harness.report.section import Context
from harness.report.tiny_mass_variants import build_tiny_mass_variants
from harness.runs.api import prepare
from harness.solvers.mujoco.eliminated import STEP_ERROR
from harness.solvers.mujoco.options import Integrator
from harness.studies import advise as advise_module
from harness.studies.advise import advise, advise_lines, check_advice


@pytest.mark.parametrize("target", [0.0, 1.0, -1e-3, 2.0])
def test_target_outside_the_unit_interval_is_refused_naming_the_field(target):
    with pytest.raises(OptionError, match=r"target must be in \(0, 1\) \(the max error") as refused:
        advise(prepare("fig2b"), target=target)
    assert refused.value.field == "target"


@pytest.mark.parametrize("target", [math.nan, "tight"])
def test_target_that_is_not_a_number_is_refused(target):
    # One message for every bad target: the allowed range (NaN is not in it).
    with pytest.raises(OptionError, match=r"target must be in \(0, 1\) \(the max error") as refused:
        advise(prepare("fig2b"), target=target)
    assert refused.value.field == "target"


def test_pendulum_advice_from_two_probe_runs_meets_its_target():
    advice = advise(prepare("fig6"), target=1e-3)
    assert advice.signals == ("z", "phi") and "two RK4 runs" in advice.coefficient_source
    check = check_advice(advice)
    # The fit e = K0 mu + K1 mu^2 through mu = 1e-2, 5e-3 extrapolated to mu = 8.5e-5: measured
    # 0.9987e-3 against the predicted 0.999e-3 (this test, printing it).
    assert check.met
    assert check.measured_error == pytest.approx(advice.predicted_error, rel=1e-2)


@pytest.mark.parametrize("preset", ["fig2a", "fig2b"])
def test_advised_rk4_run_meets_its_target_as_predicted(preset):
    advice = advise(prepare(preset), target=1e-3)
    check = check_advice(advice)
    assert check.met
    # The law and RK4's bound leave a relative 1e-3 of the target unspent (LAW_MARGIN);
    # measured / predicted: 1.00003 (fig2a), 1.00011 (fig2b) (this test, printing it).
    assert check.measured_error == pytest.approx(advice.predicted_error, rel=1e-3)
    assert check.steps == advice.steps
    # The step rule h <= 1 / omega_j,max holds, and RK4's error takes almost none of the budget.
    assert advice.h * advice.omega_j_max <= 1.0 + 1e-12
    # (At the cheapest split both caps on h meet, so the share is spent up to rounding.)
    assert advice.timestep_error <= advice.timestep_share * advice.target * (1 + 1e-12)
    assert advice.timestep_share < 1e-3


def test_advised_mu_is_proportional_to_the_target_and_cost_to_its_inverse_square_root():
    prepared = prepare("fig2b")
    loose, tight = advise(prepared, target=1e-3), advise(prepared, target=1e-5)
    # The modelling error K mu is linear to O(mu <s^2>) ~ 1e-3 here; the step is 1 / omega_j ~ mu^(1/2).
    # Measured: mu ratio 1.0006e-2, steps ratio 9.9956, K ratio 1.00002.
    assert tight.mu / loose.mu == pytest.approx(1e-2, rel=2e-3)
    assert tight.steps / loose.steps == pytest.approx(10.0, rel=2e-3)
    assert tight.coefficient == pytest.approx(loose.coefficient, rel=1e-3)


def test_euler_spends_most_of_the_budget_on_the_step_and_still_meets_the_target():
    advice = advise(prepare("fig2b", integrator="euler"), target=1e-3)
    law = STEP_ERROR[Integrator.EULER]
    # Euler's error pi / N does not shrink with mu: the cheapest split gives the step most of it.
    assert advice.timestep_share > 0.5
    assert advice.timestep_error == pytest.approx(law.error(steps_per_period=advice.prepared.exact_period / advice.h, periods=10.0))
    check = check_advice(advice)
    # The two errors peak at different times, so their sum bounds the run's: measured 0.90 of
    # the target (this test, printing it).
    assert check.met and check.measured_error > 0.5 * advice.target


def test_a_loose_target_gets_the_largest_mu_advised():
    advice = advise(prepare("fig2b"), target=0.5)
    assert advice.mu == advise_module.MAX_MU
    assert advice.predicted_error < advice.target


def test_advice_prints_the_options_to_pass():
    advice = advise(prepare("fig2b"), target=1e-4)
    text = "\n".join(advise_lines(advice))
    assert f"mu = {advice.mu:.4g}" in text and f"dt = {advice.h:.4g}" in text
    assert f"{advice.steps} MuJoCo steps" in text


def test_tiny_mass_variants_section_reports_its_numbers_and_figure(tmp_path):
    section = build_tiny_mass_variants(Context(tmp_path, quick=True, executor=None))
    assert section.key == "tiny_mass_variants"
    json.dumps(section.numbers)
    for goal in section.goals:
        assert goal.met, goal
    eliminated = section.numbers["eliminated"]
    for name in ("fig2a", "fig2b"):
        # Order 4 fitted over N = 100, 200, 400: measured 4.08, 4.11 (printed in the section).
        assert eliminated[name]["convergence_slope"] == pytest.approx(4.0, abs=0.25)
        assert f"{eliminated[name]['error']:.3g}" in section.body
    assert [a["target"] for a in section.numbers["advice"]] == [1e-3, 1e-4]
    (figure,) = section.figures
    with Image.open(tmp_path / figure.file) as image:
        assert image.size[0] > 500 and len(np.unique(np.asarray(image.convert("L")))) > 10


def test_the_advise_command_prints_the_advice_and_its_check(capsys):
    from harness.cli import main

    assert main(["advise", "fig2b", "--target", "1e-3", "--check"]) == 0
    out = capsys.readouterr().out
    assert "mu = " in out and "--dt" in out and "MuJoCo steps" in out
    # The check ran the advice: the measured error met its target (measured 9.985e-4 here).
    assert "(met: target 0.001)" in out


@pytest.mark.parametrize("target", ["0", "1", "-1e-3", "nan"])
def test_the_advise_command_refuses_a_target_outside_0_1(target, capsys):
    from harness.cli import main

    assert main(["advise", "--target", target]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    # The study names the field; the command line adds its flag.
    assert len(err) == 1 and "target must be in (0, 1)" in err[0] and err[0].endswith("(--target)")
