"""Section 6, last part: the junction eliminated inside the callback, and `harness advise` checked by runs.

The study is `harness.studies.tiny_mass_variants`; this module formats and draws its numbers.
"""

from __future__ import annotations

from collections.abc import Sequence

from harness.report.figures import new_figure, save_figure
from harness.report.section import Context, Figure, Goal, GoalSource, Section, Table
from harness.solvers.mujoco import eliminated
from harness.solvers.mujoco.options import Integrator
from harness.studies.advise import AdviceCheck
from harness.studies.sweep import sweep
from harness.studies.tiny_mass_variants import (
    EliminatedPoint,
    advice_specs,
    eliminated_specs,
    variant_point,
)


def _draw(points: Sequence[EliminatedPoint], context: Context) -> Figure:
    figure, axes = new_figure(len(points), 1, width=5.0, height=3.4)
    for axis, point in zip(axes[0], points):
        measured = " and ".join(point.signals)
        tiny_label = f"tiny mass (mu = {point.tiny_mass_mu:g})"
        axis.plot(point.grid, 10.0**point.tiny_mass_log_error, color="tab:blue", lw=1.0, label=tiny_label)
        axis.plot(point.grid, 10.0**point.eliminated_log_error, color="tab:green", lw=1.0, label="junction eliminated")
        axis.set(
            xlabel="tau",
            ylabel=f"|{measured} - reference| / amplitude",
            yscale="log",
            title=f"{point.spec.preset}: MuJoCo {measured} error",
        )
        axis.legend(loc="lower right", fontsize="small")
    return save_figure(
        figure,
        context,
        "tiny_mass_variants.png",
        "MuJoCo's error against the reference, relative to the amplitude (largest in each display bin): the "
        "tiny-mass junction against the junction eliminated in the callback",
    )


def _eliminated_numbers(point: EliminatedPoint) -> dict:
    reference_period = point.reference.period
    return {
        "signals": list(point.signals),
        "steps_per_period": point.steps_per_period,
        "error": point.eliminated_error,
        "first_period_error": point.eliminated_first_period_error,
        "predicted_step_error": point.predicted_step_error,
        "energy_drift": point.eliminated.energy_drift,
        "period_error": abs(point.eliminated.period - reference_period) / reference_period,
        "steps": point.eliminated_steps,
        "wall_seconds": point.eliminated_seconds,
        "tiny_mass_mu": point.tiny_mass_mu,
        "tiny_mass_error": point.tiny_mass_error,
        "tiny_mass_steps": point.tiny_mass_steps,
        "tiny_mass_wall_seconds": point.tiny_mass_seconds,
        "tiny_mass_steps_for_same_error": point.tiny_mass_steps_for_same_error,
        "convergence_steps_per_period": list(point.spec.convergence),
        "convergence_errors": list(point.convergence_errors),
        "convergence_slope": point.convergence_slope,
    }


def _advice_numbers(check: AdviceCheck) -> dict:
    advice = check.advice
    return {
        "scenario": advice.prepared.scaled.case.name,
        "signals": list(advice.signals),
        "target": advice.target,
        "mu": advice.mu,
        "h": advice.h,
        "integrator": advice.integrator.value,
        "steps": advice.steps,
        "coefficient": advice.coefficient,
        "coefficient_source": advice.coefficient_source,
        "predicted_modelling_error": advice.modelling_error,
        "predicted_timestep_error": advice.timestep_error,
        "predicted_error": advice.predicted_error,
        "measured_error": check.measured_error,
        "wall_seconds": check.wall_seconds,
        "met": check.met,
    }


def build_tiny_mass_variants(context: Context) -> Section:
    """The eliminated-junction source at Figs. 2(a), 2(b), and `advise` checked at two targets or more."""
    specs = eliminated_specs(context.quick)
    checks_specs = advice_specs(context.quick)
    results = sweep(variant_point, [*specs, *checks_specs], executor=context.executor, label="tiny-mass variants")
    points: list[EliminatedPoint] = results[: len(specs)]
    checks: list[AdviceCheck] = results[len(specs) :]

    eliminated_numbers = {point.spec.preset: _eliminated_numbers(point) for point in points}
    advice_numbers = [_advice_numbers(check) for check in checks]
    first = next(iter(eliminated_numbers.values()))

    source_table = Table(
        (
            "scenario",
            "error in",
            "eliminated: error / A",
            "rule's bound",
            "steps",
            f"tiny mass (mu = {first['tiny_mass_mu']:g}): error / A",
            "steps",
            "tiny-mass steps for the eliminated error (advise)",
            "RK4 order measured",
        ),
        tuple(
            (
                name,
                ", ".join(n["signals"]),
                f"{n['error']:.3g}",
                f"{n['predicted_step_error']:.3g}",
                f"{n['steps']}",
                f"{n['tiny_mass_error']:.3g}",
                f"{n['tiny_mass_steps']}",
                f"{n['tiny_mass_steps_for_same_error']:.3g}",
                f"{n['convergence_slope']:.3f}",
            )
            for name, n in eliminated_numbers.items()
        ),
    )
    convergence_rows = tuple(
        (name, *(f"{e:.3g}" for e in n["convergence_errors"])) for name, n in eliminated_numbers.items()
    )
    convergence_table = Table(
        ("scenario", *(f"N = {steps}" for steps in first["convergence_steps_per_period"])), convergence_rows
    )
    advice_table = Table(
        ("scenario", "error in", "target", "mu", "h (tau)", "steps", "K", "predicted", "measured", "measured <= target"),
        tuple(
            (
                a["scenario"],
                ", ".join(a["signals"]),
                f"{a['target']:.3g}",
                f"{a['mu']:.4g}",
                f"{a['h']:.4g}",
                f"{a['steps']}",
                f"{a['coefficient']:.4g}",
                f"{a['predicted_error']:.4g}",
                f"{a['measured_error']:.4g}",
                "yes" if a["met"] else "**no**",
            )
            for a in advice_numbers
        ),
    )
    steps = sorted({steps for n in eliminated_numbers.values() for steps in n["convergence_steps_per_period"]})
    grid = (
        f"Grid: the eliminated junction's convergence at N = {', '.join(str(n) for n in steps)} steps per period; "
        f"advice at {len(advice_numbers)} targets ({', '.join(format(a['target'], 'g') for a in advice_numbers)})."
    )
    body = "\n\n".join(
        [
            grid,
            "**The junction eliminated inside the callback** (source `mujoco_eliminated`). One slide joint carries "
            "the body; at every call the passive callback solves the junction balance f1(z1) = f2(x - z1) by a "
            "safeguarded Newton iteration, warm-started from its last solve, to round-off, and applies -F. The "
            "model is then the massless DAE itself, with no fast mode: its step follows the slow motion, h = T / N "
            f"with N the least for which RK4's phase-error law e / A = {eliminated.STEP_ERROR[Integrator.RK4].coefficient:g} "
            f"n / N^4 over n periods stays below {eliminated.DEFAULT_TARGET:g} (N = {first['steps_per_period']}). "
            "Errors are max |x - x_reference| / A over the run, on the tiny-mass run's steps (for the pendulum "
            "the larger of z's and phi's, each over its amplitude, T its shorter linear period; its model is the "
            "hinge and one slide, the callback giving the chain force at the total elongation).",
            source_table.markdown(),
            "Its x error / A against the steps per period N (the order is the fitted slope of log error against "
            "log N; RK4's is 4):",
            convergence_table.markdown(),
            "**`harness advise --target E`**: the mu and h MuJoCo's tiny-mass model needs for a max x error E of "
            "the amplitude over the scenario's run. The modelling error K mu comes from the first-order law "
            "T_mu / T = 1 + mu <s^2> / 2 (for the pendulum, which has no law, from two runs at larger mu, fitted), "
            "the timestep error from the slow motion's RK4 law above, and the step rule "
            "caps h at 1 / omega_j,max ~ mu^(1/2); the budget split is the one of least cost. Each advice is then "
            "run, and its measured error set against the target:",
            advice_table.markdown(),
        ]
    )
    goals = tuple(
        Goal(
            f"eliminated-junction MuJoCo error / amplitude, {name}",
            n["error"],
            eliminated.DEFAULT_TARGET,
            source=GoalSource.PHYSICS,
            why="the timestep rule's default: 100 times the reference's own error (DOP853 at rtol 1e-12), so the "
            "comparison sees MuJoCo's step, not the reference",
        )
        for name, n in eliminated_numbers.items()
    ) + tuple(
        Goal(
            f"advised MuJoCo run's error / amplitude, {a['scenario']} at target {a['target']:g}",
            a["measured_error"],
            a["target"],
            source=GoalSource.USER,
            why="the target handed to `harness advise`; the advice is built to reach it, so the run checks the advice's "
            "error model",
            by_construction=True,
        )
        for a in advice_numbers
    )
    return Section(
        key="tiny_mass_variants",
        title="The tiny junction mass: the junction eliminated, and advice on mu and h",
        body=body,
        figures=(_draw(points, context),),
        numbers={
            "eliminated": eliminated_numbers,
            "advice": advice_numbers,
            "rule_target": eliminated.DEFAULT_TARGET,
            "grid": {
                "convergence_steps_per_period": {name: n["convergence_steps_per_period"] for name, n in eliminated_numbers.items()},
                "advice_targets": [a["target"] for a in advice_numbers],
            },
            "rule_coefficient": eliminated.STEP_ERROR[Integrator.RK4].coefficient,
        },
        goals=goals,
    )
