"""Issue 15, rows 2 and 3 and the advise bullets: every input `harness advise` takes gets a clean
answer. A target below what the run's round-off lets it reach is refused with the smallest
reachable one, computed; a chain of one spring gets the advice for its timestep alone; advice
over ``max_steps`` says so; a missed target under ``--check`` exits 1 (harness.studies.advise)."""

from __future__ import annotations

import re

import pytest

from harness.cli import main
from harness.core.errors import OptionError
from harness.runs.api import prepare
from harness.runs.scenario import prepare_scenario
from harness.solvers.mujoco.eliminated import StepErrorLaw
from harness.solvers.mujoco.options import Integrator
from harness.studies import advise as advising

#: A chain of one cubic spring: no junction, so no mu to advise.
ONE_SPRING = """\
format_version = 1
system = "oscillator"

[[springs]]
law = "cubic"
k = 1.0
Lambda = 2.0
L0 = 0.2

[initial]
z0 = 0.5
v0 = 0.0
"""


@pytest.fixture(scope="module")
def one_spring(tmp_path_factory):
    path = tmp_path_factory.mktemp("advise") / "one_spring.toml"
    path.write_text(ONE_SPRING, encoding="utf-8")
    return path


def _advise(arguments, capsys) -> tuple[int, str, list[str]]:
    """``harness advise ARGUMENTS``: its status, stdout and stderr lines."""
    status = main(["advise", *arguments])
    captured = capsys.readouterr()
    return status, captured.out, captured.err.strip().splitlines()


# --- row 2: a target the run's round-off cannot reach ------------------------------------------


@pytest.mark.parametrize("target", ["1e-14", "1e-17", "1e-20"])
def test_a_target_below_the_round_off_floor_is_refused_naming_the_smallest_reachable(target, capsys):
    status, out, err = _advise(["--target", target], capsys)
    assert status == 2 and out == ""
    assert len(err) == 1 and "Traceback" not in err[0] and "ZeroDivisionError" not in err[0], err
    assert re.match(r"harness: error: target must be >= \S+ for fig2b over 10 periods", err[0]), err[0]
    assert "round-off" in err[0] and err[0].endswith("(--target)")


def test_the_smallest_reachable_target_printed_is_reached_and_a_smaller_one_is_not(capsys):
    _, _, (line,) = _advise(["--target", "1e-14"], capsys)
    printed = float(re.search(r">= (\S+) for", line).group(1))
    prepared = prepare("fig2b")
    motion = advising.motion_of(prepared)
    at_floor = advising.advise(prepared, target=printed, motion=motion)
    # The printed floor is rounded up, so it is reachable: its parts sum to the target.
    assert at_floor.reachable and at_floor.predicted_error <= printed * (1 + 1e-6)
    assert at_floor.roundoff_error == pytest.approx(advising.roundoff_per_step(10.0) * at_floor.steps, rel=1e-12)
    below = advising.advise(prepared, target=0.9 * at_floor.reach.smallest_target, motion=motion)
    assert not below.reachable
    # Unreachable advice spends the whole target on modelling and timestep: round-off takes it over.
    assert below.predicted_error > below.target
    with pytest.raises(OptionError, match=r"target must be >= ") as refused:
        advising.require_reachable(below)
    assert refused.value.field == "target" and "--target" not in str(refused.value)


def test_the_reach_is_least_where_round_off_is_the_budget_over_the_growth():
    # fig2b over 10 periods: S(b) = 4.77e6 (b / 1e-9)^-1/2 is its advice's cost (the step rule binds).
    reach = advising.Reach(budget=1e-9, steps=4_766_807, growth=0.5, per_step=advising.roundoff_per_step(10.0))
    best = reach.best_budget
    assert reach.roundoff(reach.steps_at(best)) == pytest.approx(best / 0.5, rel=1e-12)
    assert reach.smallest_target == pytest.approx(best * (1 + 1 / 0.5), rel=1e-12)
    assert reach.reached(0.9 * best) > reach.smallest_target < reach.reached(1.1 * best)
    target = 3.0 * reach.smallest_target
    budget = reach.budget_for(target)
    assert best < budget < target and reach.reached(budget) == pytest.approx(target, rel=1e-12)


def test_a_reachable_target_budgets_the_round_off_of_its_run():
    advice = advising.advise(prepare("fig2b", periods=1), target=1e-9)
    # About 1.4e5 steps: round-off 3.5e-11, taken out of the modelling and timestep budget.
    assert advice.reachable and advice.roundoff_error > 1e-2 * advice.target
    assert advice.predicted_error == pytest.approx(advice.target, rel=1e-3)
    assert advice.predicted_error <= advice.target * (1 + 1e-9)


def test_target_errors_name_the_field_not_the_flag():
    with pytest.raises(OptionError) as refused:
        advising.require_target(1.5)
    assert refused.value.field == "target" and "--target" not in str(refused.value)


# --- row 3: one spring, no junction ------------------------------------------------------------


def test_one_spring_gets_the_advice_for_its_timestep_alone(one_spring, capsys):
    status, out, err = _advise(["--target", "1e-4", str(one_spring)], capsys)
    assert status == 0, err
    assert "mu =" not in out and "one spring: no junction, so no mu to advise" in out
    assert "dt = " in out and "h omega_b,max" in out
    advice = advising.advise(prepare_scenario(str(one_spring)), target=1e-4)
    assert advice.mu is None and advice.modelling_error == 0.0 and advice.timestep_share == 1.0
    assert advice.predicted_error <= advice.target
    # No coarser than MIN_STEPS_PER_PERIOD steps per exact period, where STEP_ERROR was measured.
    assert advice.h <= advice.prepared.exact_period / advising.MIN_STEPS_PER_PERIOD * (1 + 1e-12)


def test_one_spring_advice_checked_meets_its_target(one_spring, capsys):
    status, out, err = _advise(["--target", "1e-6", "--check", str(one_spring)], capsys)
    assert status == 0, err
    # RK4's law over-estimates this soft spring's step error: measured 6.3e-7 against 1e-6.
    measured = float(re.search(r"measured error: (\S+) \(met: target 1e-06\)", out).group(1))
    assert 0.3e-6 < measured <= 1e-6


# --- max_steps and --check ---------------------------------------------------------------------


def test_advice_over_max_steps_says_so_in_one_line(one_spring, capsys):
    status, out, err = _advise(["--target", "1e-6", "--max-steps", "1000", str(one_spring)], capsys)
    assert status == 0, err
    (line,) = [line for line in out.splitlines() if "max_steps" in line]
    steps = int(re.search(r"cost: (\d+) MuJoCo steps", out).group(1))
    assert steps > 1000 and f"over max_steps: {steps} steps needed, max_steps is 1000" in line


def test_a_check_over_max_steps_is_refused_before_anything_is_printed(one_spring, capsys):
    status, out, err = _advise(["--target", "1e-6", "--max-steps", "1000", "--check", str(one_spring)], capsys)
    assert status == 2 and out == ""
    assert len(err) == 1 and "over max_steps = 1000" in err[0] and err[0].endswith("(--max-steps)"), err


def test_a_missed_target_under_check_exits_1(one_spring, monkeypatch, capsys):
    # A step-error law 1e4 times too optimistic advises too coarse a step (capped at 100 steps
    # per period), so the run misses: measured about 1.3e-5 against 1e-6.
    monkeypatch.setitem(advising.STEP_ERROR, Integrator.RK4, StepErrorLaw(0.013, 4, 1.0))
    status, out, err = _advise(["--target", "1e-6", "--check", str(one_spring)], capsys)
    assert status == 1, err
    assert "(MISSED: target 1e-06)" in out and err == []
