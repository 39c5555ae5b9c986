"""Section: any springs in series, the chain presets run like the paper's cases.

The presets ``telli_kopmaz`` (a linear spring in series with a cubic one), ``five_cubic`` (five
equal cubic springs: four junctions) and ``soft_spring`` (a soft cubic spring within its
monotone range) are run as ``harness run NAME`` runs them: the reference in the chain force,
MuJoCo with N - 1 junction bodies, and, in place of the MSM (which is for the paper's two cubic
springs), the Lindstedt-Poincare solution derived for these laws by sympy (source "derived").
MuJoCo's x error is held against the generalised first-order law of the junctions' inertia,
mu <sum_k s_k^2> / 2 (`harness.systems.oscillator.exact.junction_inertia_time_scale`).
"""

from __future__ import annotations

from harness.report.section import Context, Goal, GoalSource, Section, Table
from harness.report.time_histories import histories, run_point
from harness.runs.base import Run
from harness.studies.sweep import sweep

#: The chain presets, by the names of their shipped scenario files.
CASES = ("telli_kopmaz", "five_cubic", "soft_spring")
#: The law's next-order term is measured from a second run at this multiple of the scenario's mu:
#: with x error = K mu (1 + c mu + ...), (error / law)(2 mu) - (error / law)(mu) = c mu, the
#: size the first-order law leaves at mu. The goal allows it twice over.
NEXT_ORDER_MU_FACTOR = 2.0
NEXT_ORDER_MARGIN = 2.0


def _over_law(run: Run) -> float:
    """MuJoCo's x error over what the first-order law of the junctions' inertia predicts."""
    return run.comparison.metrics["mujoco"].errors["x"] / run.details.mujoco_predicted_x_error


def build_chains(context: Context) -> Section:
    """Run the chain presets; tabulate the derived source and MuJoCo against the law."""
    shown = histories(context, CASES, "chains")
    doubled_points = [(name, {"mu": NEXT_ORDER_MU_FACTOR * run.prepared.options.mujoco.mu}) for name, run in shown.runs.items()]
    doubled = dict(zip(shown.runs, sweep(run_point, doubled_points, executor=context.executor, label="chains at 2 mu")))
    rows, goals, numbers = [], [], {}
    for name, run in shown.runs.items():
        metrics = run.comparison.metrics
        exact = run.prepared.exact_period
        measured = metrics["mujoco"].errors["x"]
        predicted = run.details.mujoco_predicted_x_error
        ratio = _over_law(run)
        next_order = _over_law(doubled[name]) - ratio
        derived = metrics.get("derived")
        derived_period_error = (derived.period - exact) / exact if derived is not None else float("nan")
        derived_x_error = derived.errors["x"] / run.prepared.turning.x if derived is not None else float("nan")
        numbers[name] = {
            "springs": run.prepared.scaled.case.params.describe(),
            "junctions": len(run.prepared.chain.springs) - 1,
            "exact_period": exact,
            "derived_period_error": derived_period_error,
            "derived_x_error_relative": derived_x_error,
            "mujoco_x_error": measured,
            "mujoco_predicted_x_error": predicted,
            "mujoco_over_law": ratio,
            "mujoco_over_law_at_double_mu": ratio + next_order,
            "law_next_order_term": next_order,
        }
        rows.append(
            (
                name,
                numbers[name]["springs"],
                str(numbers[name]["junctions"]),
                f"{exact:.10g}",
                f"{100 * derived_period_error:.3g} %",
                f"{100 * derived_x_error:.3g} %",
                f"{measured:.4g}",
                f"{predicted:.4g}",
                f"{ratio:.4f}",
            )
        )
        goals.append(
            Goal(
                f"MuJoCo x error / generalised mu law - 1, {name}",
                abs(ratio - 1.0),
                NEXT_ORDER_MARGIN * abs(next_order),
                source=GoalSource.PHYSICS,
                why=f"twice the law's next-order term, c mu = {next_order:.3g}, measured by a run at "
                f"{NEXT_ORDER_MU_FACTOR:g} mu: a first-order law leaves no more than that",
            )
        )
    table = Table(
        header=(
            "preset", "springs (c = k / k_e, alpha = Lambda L^2)", "junctions", "exact T", "derived T error", "derived x error / A",
            "MuJoCo x error", "mu law", "MuJoCo / law",
        ),
        rows=tuple(rows),
    )
    body = (
        f"Grid: the {len(CASES)} chain presets, each at its scenario's mu and at {NEXT_ORDER_MU_FACTOR:g} mu.\n\n"
        "The chain presets, each run as `harness run NAME` runs it. The formula source is the second-order "
        "Lindstedt-Poincare solution derived by sympy for the chain's own laws (`derived`; the MSM (29)-(33) is "
        "for the paper's two cubic springs). MuJoCo has N - 1 junction bodies of mass mu m; its x error is held "
        "against the first-order law of their inertia, summed over the junctions.\n\n"
        + table.markdown()
        + "\n\n"
        + "\n\n".join(shown.parts)
    )
    return Section(
        key="chains",
        title="Springs in series: other laws, N springs",
        body=body,
        figures=shown.figures,
        numbers={"cases": numbers, "runs": shown.numbers, "grid": {"presets": len(CASES), "mu": 2}},
        goals=tuple(goals),
        recordings=shown.recordings,
    )
