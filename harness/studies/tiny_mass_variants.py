"""Two answers to the tiny junction mass: eliminate the junction, or size mu and h for a target.

- `eliminated_point`: at a scenario, the eliminated-junction MuJoCo source
  (`harness.solvers.mujoco.eliminated`, the fourth source "mujoco_eliminated") and the tiny-mass
  source at the scenario's mu, both measured against the reference on one grid with
  `harness.compare.comparison.compare`; the eliminated model's error against its step (RK4
  order 4), and what the tiny-mass model would cost for the eliminated one's error (`advise`).
- `advice_point`: `harness.studies.advise.advise` at a target, checked by a run.

Errors are those `advise` targets (`harness.studies.advise.Motion`): the oscillator's max |x
error| / max |x|, the pendulum's larger of its z and phi errors, each over its amplitude.
Numbers only; `harness.report.tiny_mass_variants` draws and formats them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from harness.compare.comparison import SourceMetrics
from harness.compare.metrics import binned_log_error
from harness.core.trajectory import Solution, Trajectory
from harness.runs.base import Prepared, display_grid
from harness.runs.scenario import prepare_scenario
from harness.solvers.mujoco import eliminated
from harness.studies.advise import AdviceCheck, Motion, advise, check_advice, motion_of


def eliminated_source(
    prepared: Prepared, *, target: float = eliminated.DEFAULT_TARGET, motion: Motion | None = None
) -> eliminated.EliminatedSolution:
    """The eliminated-junction source of a prepared oscillator or pendulum run, with RK4 at the
    step rule h = T / N for an error of ``target`` over the run (`eliminated.steps_per_period`).

    ``motion`` is the run's `motion_of`, if the caller has it (it solves the reference).
    """
    motion = motion or motion_of(prepared)
    n = eliminated.steps_per_period(target=target, periods=motion.periods)
    return motion.simulate_eliminated(motion.period / n)


@dataclasses.dataclass(frozen=True)
class EliminatedSpec:
    """One scenario's comparison: the shipped scenario (its run: mu, duration), the eliminated
    rule's target and the steps per period of the convergence runs."""

    preset: str
    target: float = eliminated.DEFAULT_TARGET
    convergence: tuple[int, ...] = (100, 200, 400)


@dataclasses.dataclass(frozen=True)
class EliminatedPoint:
    """The eliminated-junction and tiny-mass sources at one scenario (errors relative to the amplitude).

    Attributes
    ----------
    spec : EliminatedSpec
    signals : tuple of str
        The signals measured (module docstring).
    period : float
        T of the step rule (the oscillator's exact period, the pendulum's shorter linear one).
    tiny_mass_mu : float
        The scenario's junction mass.
    steps_per_period : int
        N of the eliminated run (rule of `harness.solvers.mujoco.eliminated`).
    reference, eliminated, tiny_mass : SourceMetrics
        The reference's metrics and both sources' against it, on the tiny-mass run's steps.
    eliminated_error, tiny_mass_error : float
        Their errors relative to the amplitude (module docstring).
    eliminated_first_period_error : float
        The eliminated source's over the first period.
    eliminated_steps, tiny_mass_steps : int
    eliminated_seconds, tiny_mass_seconds : float
        Wall time of each stepping loop.
    predicted_step_error : float
        The rule's `STEP_ERROR` at N, relative.
    convergence_errors : tuple of float
        The eliminated model's relative error at ``spec.convergence`` steps per period.
    convergence_slope : float
        -d log(error) / d log(N) fitted to them: 4 for RK4.
    tiny_mass_steps_for_same_error : int
        The steps `advise` predicts the tiny-mass model needs for the eliminated one's measured error.
    grid : ndarray
        Display grid of the error curves.
    eliminated_log_error, tiny_mass_log_error : ndarray
        log10 of the largest relative error in each bin of ``grid`` (`binned_log_error`).
    """

    spec: EliminatedSpec
    signals: tuple[str, ...]
    period: float
    tiny_mass_mu: float
    steps_per_period: int
    reference: SourceMetrics
    eliminated: SourceMetrics
    tiny_mass: SourceMetrics
    eliminated_error: float
    tiny_mass_error: float
    eliminated_first_period_error: float
    eliminated_steps: int
    tiny_mass_steps: int
    eliminated_seconds: float
    tiny_mass_seconds: float
    predicted_step_error: float
    convergence_errors: tuple[float, ...]
    convergence_slope: float
    tiny_mass_steps_for_same_error: int
    grid: np.ndarray
    eliminated_log_error: np.ndarray
    tiny_mass_log_error: np.ndarray


def eliminated_point(spec: EliminatedSpec) -> EliminatedPoint:
    """Run the reference, the tiny-mass and the eliminated source of a scenario and compare them."""
    prepared = prepare_scenario(spec.preset)
    motion = motion_of(prepared)
    tiny = motion.simulate(prepared.options.mujoco)
    solution = eliminated_source(prepared, target=spec.target, motion=motion)
    comparison = motion.compare([tiny, solution], tiny.samples.t)
    grid = display_grid(prepared.t_end, motion.first_period)
    reference_on_grid = motion.reference.evaluate(grid)

    def log_error(source: Solution) -> np.ndarray:
        full = comparison.errors[source.source]
        on_grid = source.evaluate(grid)
        logs = []
        for name in motion.signals:
            amplitude = motion.amplitudes[name]
            scaled = Trajectory(full.source, full.t, {name: full[name] / amplitude})
            at_grid = Trajectory(source.source, grid, {name: (on_grid[name] - reference_on_grid[name]) / amplitude})
            logs.append(binned_log_error(scaled, grid, at_grid, [name])[name])
        return np.max(logs, axis=0)

    def first_period_error(metrics: SourceMetrics) -> float:
        return max(metrics.first_period_errors[name] / motion.amplitudes[name] for name in motion.signals)

    errors = [motion.error(motion.simulate_eliminated(motion.period / n)) for n in spec.convergence]
    slope = -float(np.polyfit(np.log(spec.convergence), np.log(errors), 1)[0])
    steps_per_period = round(motion.period / solution.h)
    measured_error = motion.relative_error(comparison, solution.source)
    return EliminatedPoint(
        spec=spec,
        signals=motion.signals,
        period=motion.period,
        tiny_mass_mu=prepared.options.mujoco.mu,
        steps_per_period=steps_per_period,
        reference=comparison.metrics["reference"],
        eliminated=comparison.metrics[solution.source],
        tiny_mass=comparison.metrics[tiny.source],
        eliminated_error=measured_error,
        tiny_mass_error=motion.relative_error(comparison, tiny.source),
        eliminated_first_period_error=first_period_error(comparison.metrics[solution.source]),
        eliminated_steps=solution.steps,
        tiny_mass_steps=tiny.steps,
        eliminated_seconds=solution.wall_seconds,
        tiny_mass_seconds=tiny.wall_seconds,
        predicted_step_error=eliminated.STEP_ERROR[solution.integrator].error(
            steps_per_period=steps_per_period, periods=motion.periods
        ),
        convergence_errors=tuple(errors),
        convergence_slope=slope,
        tiny_mass_steps_for_same_error=advise(prepared, target=measured_error, motion=motion).steps,
        grid=grid,
        eliminated_log_error=log_error(solution),
        tiny_mass_log_error=log_error(tiny),
    )


@dataclasses.dataclass(frozen=True)
class AdviceSpec:
    preset: str
    target: float


def advice_point(spec: AdviceSpec) -> AdviceCheck:
    """`advise` for a shipped scenario's run (as ``harness advise --target E NAME``) and its check."""
    return check_advice(advise(prepare_scenario(spec.preset), target=spec.target))


def eliminated_specs(quick: bool) -> Sequence[EliminatedSpec]:
    """The scenarios of the eliminated-junction comparison: Figs. 2(a), 2(b); the full run adds
    the pendulum's Fig. 6."""
    presets = ("fig2a", "fig2b") if quick else ("fig2a", "fig2b", "fig6")
    return [EliminatedSpec(preset, convergence=convergence_steps(quick)) for preset in presets]


def convergence_steps(quick: bool) -> tuple[int, ...]:
    """Steps per period of the convergence runs: a factor 2 apart, where RK4's error is
    far above the reference's and far below its coarse-step regime."""
    return (100, 200, 400) if quick else (100, 200, 400, 800)


def advice_specs(quick: bool) -> Sequence[AdviceSpec]:
    """The targets the report checks: fig2b at 1e-3 and 1e-4; the full run adds 1e-5, fig2a, and
    the pendulum's fig6 (its modelling error from two probe runs)."""
    targets = (1e-3, 1e-4) if quick else (1e-3, 1e-4, 1e-5)
    presets = ("fig2b",) if quick else ("fig2b", "fig2a", "fig6")
    return [AdviceSpec(preset, target) for preset in presets for target in targets]


def variant_point(spec: EliminatedSpec | AdviceSpec) -> EliminatedPoint | AdviceCheck:
    """`eliminated_point` or `advice_point`, by the kind of ``spec``: one sweep runs both."""
    if isinstance(spec, EliminatedSpec):
        return eliminated_point(spec)
    return advice_point(spec)
