"""`harness advise`: the junction mass and timestep MuJoCo needs for a given error, and its cost.

MuJoCo models the massless junction as a body of mass mu m. Its error over a run, relative to
the amplitude (oscillator: max |x error| / max |x|; pendulum: the larger of the radial z and the
swing phi errors, each over its own amplitude), is the sum of its parts (`Advice`):

- the modelling error, K mu to first order, K growing with the run's length:
  - oscillator: from the first-order law, the junction's inertia slowing the motion by
    T_mu / T = 1 + mu <s^2>/2 (`harness.systems.oscillator.exact.junction_inertia_time_scale`),
    the x error being the reference's slowed by it
    (`harness.runs.oscillator.predicted_junction_inertia_error`);
  - pendulum, which has no law yet: two MuJoCo runs of the whole duration at mu = 1e-2 and
    5e-3 (`PENDULUM_PROBES`, cheap: h ~ mu^(1/2)), fitted by e = K0 mu + K1 mu^2;
- the timestep error of the slow motion, e_h = C n^q / N^p, N = T / h steps per period over n
  periods (`harness.solvers.mujoco.eliminated.STEP_ERROR`, measured on the oscillator without a
  junction: the junction adds no timestep error of its own at h omega_j <= 1; for the pendulum T
  is its shorter linear period, and its eliminated model measures C = 58 ... 106 at N = 100 ...
  1600 at fig6, within the law's 130).

The step rule (`harness.solvers.mujoco.options.choose_timestep`) caps h at 1 / omega_j,max, and
omega_j,max ~ mu^(-1/2) grows as mu shrinks. A budget fraction beta goes to the timestep and
1 - beta to the modelling error: mu = (1 - beta) E / K, h = min(1 / omega_j,max(mu), T / N_beta)
with e_h(N_beta) = beta E. The cost t_end / h is least where both caps meet (a smaller beta
shrinks N_beta's step, a larger one shrinks mu and so the rule's step), and `advise` takes that
beta by bisection, on the linear coefficient. Last, mu is refined on the modelling model itself
(the law, or the fit), with the margin below.

The oscillator's law is first order in mu: MuJoCo's measured error exceeds it by a relative
1e-4 at mu = 1e-4 ... 1e-3 (tests/test_junction_inertia.py) and by c mu above, c = 0.09 ... 0.14
(fig2a, fig2b at mu = 3e-3 ... 5e-2). The modelling budget is therefore
e(mu) (1 + `LAW_MARGIN` + `LAW_REMAINDER` mu) = (1 - beta) E (the pendulum's fit has its own mu^2
term: `LAW_MARGIN` only).

A third part is the run's round-off, e_r = r S over its S steps (`roundoff_per_step`: the state's
and MuJoCo's clock's, which grows with the run's length). A tighter target
needs more steps (S ~ b^-g for a budget b of the two parts above: g = 1/2 where the step rule
binds, h ~ mu^(1/2)), so the error the advice can reach, b + e_r(b), is least at
the b* where e_r(b*) = b* / g: the smallest reachable target is b* (1 + 1 / g) (`Reach`, g
measured between two budgets a factor 2 apart). A larger target gets the largest budget b for
which b + e_r(b) = E; a smaller one is not reachable (`require_reachable` refuses it, as
``harness advise`` does), and its advice is the one for b = E, missing it by its round-off.

A chain of one spring has no junction: no mu to advise, and the whole budget goes to the
timestep error, at h <= `STABILITY_LIMIT` / omega_b,max.

Advice over the run's ``max_steps`` is still given (`Advice.within_max_steps` is False, and
`advise_lines` says so), but `check_advice` refuses to run it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Sequence

import numpy as np

from harness.compare.comparison import Comparison
from harness.core.errors import OptionError
from harness.core.trajectory import Solution
from harness.runs.base import Prepared
from harness.solvers.mujoco.eliminated import STEP_ERROR, EliminatedSolution
from harness.solvers.mujoco.engine import MujocoSolution
from harness.solvers.mujoco.options import (
    STABILITY_LIMIT,
    Integrator,
    MujocoOptions,
    steps_to,
)
from harness.studies.registry import study_of

#: The modelling model's relative shortfall held back at small mu (module docstring): 5x the
#: largest measured, 1.9e-4 (fig2b, mu = 1e-4).
LAW_MARGIN = 1e-3
#: The oscillator law's relative shortfall per unit mu (module docstring): 2x the largest
#: measured, 0.141 (fig2b, mu = 5e-2; `harness run fig2b --mu M`, MuJoCo's x error against the law's).
LAW_REMAINDER = 0.3
#: The pendulum's probe masses: large, so their runs are short (h ~ mu^(1/2)), and a factor 2
#: apart, so the fit's mu^2 term is measured. fig6 (error of z and phi over their amplitudes):
#: 0.1169 and 0.05844 at these, 1.1688e-3 at mu = 1e-4, so e / mu = 11.69 throughout.
PENDULUM_PROBES = (1e-2, 5e-3)
#: The largest mu advised: there the oscillator law's O(mu^2) remainder is ~mu <s^2> ~ 10 %, so a
#: looser target gets this mu and a predicted error below the target (the pendulum's too).
MAX_MU = 0.1

#: A MuJoCo run's round-off, relative to the amplitude, grows linearly with its S steps:
#: e_r <= ROUNDOFF eps S. Measured with RK4 over one period, as error / (eps S) where the step
#: error is below 1e-15: a one-spring chain (k = 1, Lambda = 2, z0 = 0.5) 0.16, 0.18, 0.27 at
#: S = 1e4, 1e5, 1e6; the eliminated-junction model at fig2b 0.20 ... 0.32 at S = 1e4 ... 1e6.
#: The tiny-mass model at fig2b, as (error - the law's) / (eps S): 0.03, 0.15 at S = 4.2e5,
#: 7.7e5 (advice for 1e-10, 3e-11 checked), 0.08 at S = 1.3e6 (two periods, 1e-10). These
#: include the clock's drift (`CLOCK_DRIFT`, up to 0.3 eps S over one period), so 0.5, above
#: every one, bounds the state's own generously.
ROUNDOFF = 0.5
#: MuJoCo's clock ``data.time`` (the samples' times) accumulates t += h: after S steps it is off
#: i h by about CLOCK_DRIFT eps t_end S, and x by max |v| times that, ~ (2 pi / T) A per unit time.
#: Measured on fig2b: max |data.time - i h| = 0.051 and 0.071 eps t_end S at S = 7.7e5 (one
#: period) and 2.9e6 (ten): at the latter its x error, 2.7e-9 of the amplitude, is the whole
#: excess of the measured 5.38e-9 over the predicted 3.0e-9 (with the times i h: 2.67e-9).
CLOCK_DRIFT = 0.1
#: The fewest steps per period advised: `STEP_ERROR`'s laws were measured at N >= 100 (RK4's
#: coefficient grows at coarser steps).
MIN_STEPS_PER_PERIOD = 100

_EPS = float(np.finfo(float).eps)

#: The probe mass of the law's linear coefficient: its O(mu) nonlinearity is then ~1e-6.
_PROBE_MU = 1e-6
#: Refinements of mu on the modelling model: each cuts its nonlinearity by a factor ~mu K.
_REFINEMENTS = 4


@dataclasses.dataclass(frozen=True)
class Advice:
    """What MuJoCo needs for a max error of ``target`` (relative to the amplitude), and its cost.

    Attributes
    ----------
    prepared : Prepared
        The scenario's case; its run length is the duration advised for.
    target : float
        The max error / amplitude over the run (module docstring: x, or the pendulum's z and phi).
    mu : float or None
        Junction mass over body mass; None for a chain of one spring, which has no junction.
    h : float
        Timestep, tau units.
    integrator : Integrator
    steps : int
        MuJoCo steps to the end of the run: the cost.
    coefficient : float
        K: the predicted modelling error / mu at ``mu`` (0 without a junction).
    coefficient_source : str
        Where K comes from: the first-order law, or the pendulum's probe runs.
    modelling_error, timestep_error, roundoff_error : float
        The predicted parts, relative to the amplitude; their sum is at most ``target``.
    timestep_share : float
        beta: the fraction of the budget left by round-off that goes to the timestep error.
    omega_j_max : float
        The fastest mode's largest frequency at ``mu`` (1/tau units): the junctions', or the
        body's for one spring.
    signals : tuple of str
        The signals whose error is measured.
    max_steps : int
        The most steps a run of the advice may take (`within_max_steps`).
    reach : Reach
        How far the run's round-off lets a target go: ``reachable`` is ``target`` >=
        ``reach.smallest_target``. An unreachable target's advice spends the whole target on
        modelling and timestep, and misses it by its round-off (`require_reachable` refuses it).
    """

    prepared: Prepared
    target: float
    mu: float | None
    h: float
    integrator: Integrator
    steps: int
    coefficient: float
    coefficient_source: str
    modelling_error: float
    timestep_error: float
    roundoff_error: float
    timestep_share: float
    omega_j_max: float
    signals: tuple[str, ...]
    max_steps: int
    reach: Reach

    @property
    def reachable(self) -> bool:
        return bool(self.target >= self.reach.smallest_target)

    @property
    def predicted_error(self) -> float:
        """modelling_error + timestep_error + roundoff_error, relative to the amplitude."""
        return self.modelling_error + self.timestep_error + self.roundoff_error

    @property
    def within_max_steps(self) -> bool:
        return self.steps <= self.max_steps

    @property
    def options(self) -> MujocoOptions:
        """The MuJoCo options of the advised run (without a junction, mu stays the case's)."""
        base = self.prepared.options.mujoco
        mu = base.mu if self.mu is None else self.mu
        return dataclasses.replace(base, mu=mu, dt=self.h, max_steps=self.max_steps)


@dataclasses.dataclass(frozen=True)
class AdviceCheck:
    """An `Advice` run in MuJoCo and measured against the reference.

    Attributes
    ----------
    advice : Advice
    measured_error : float
        The run's max error / amplitude (``advice.signals``).
    steps : int
    wall_seconds : float
        MuJoCo's stepping loop.
    """

    advice: Advice
    measured_error: float
    steps: int
    wall_seconds: float

    @property
    def met(self) -> bool:
        return bool(self.measured_error <= self.advice.target)

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.wall_seconds if self.wall_seconds > 0.0 else math.nan


def require_target(target: float) -> float:
    """``target`` as a float in (0, 1), or `OptionError` about the field ``target``."""
    number = float(target) if isinstance(target, (int, float)) and not isinstance(target, bool) else math.nan
    if not 0.0 < number < 1.0:  # NaN fails this too
        raise OptionError(
            f"target must be in (0, 1) (the max error over the run relative to the amplitude), got {target!r}",
            field="target",
        )
    return number


@dataclasses.dataclass(frozen=True)
class Motion:
    """What advice, its check and the eliminated-junction comparison need of a system's run.

    Attributes
    ----------
    period, periods : float
        T and n of the step-error law (`STEP_ERROR`): the oscillator's exact period, the
        pendulum's shorter linear period; n = t_end / T.
    first_period : float
        The comparison's first-period window: the exact period, the linear swing period.
    signals : tuple of str
        The signals whose error, over their amplitude, is the error advised for.
    amplitudes : dict
        max |signal| of the reference.
    omega_j : callable
        mu -> omega_j,max, the junction's largest frequency (the body's, for one spring).
    junction : bool
        Whether the chain has a junction, a mass mu to advise: not for one spring.
    simulate : callable
        MujocoOptions -> the tiny-mass MuJoCo run of the case.
    simulate_eliminated : callable
        h -> the eliminated-junction run of the case (RK4).
    reference : Solution
    compare : callable
        solutions, grid -> `harness.compare.comparison.Comparison` with the system's signals.
    """

    period: float
    periods: float
    first_period: float
    signals: tuple[str, ...]
    amplitudes: dict[str, float]
    omega_j: Callable[[float], float]
    junction: bool
    simulate: Callable[[MujocoOptions], MujocoSolution]
    simulate_eliminated: Callable[[float], EliminatedSolution]
    reference: Solution
    compare: Callable[[Sequence[Solution], np.ndarray], Comparison]

    def relative_error(self, comparison: Comparison, source: str) -> float:
        """max over ``signals`` of the source's max |error| / amplitude in ``comparison``."""
        return max(comparison.metrics[source].errors[s] / self.amplitudes[s] for s in self.signals)

    def error(self, solution: MujocoSolution | EliminatedSolution) -> float:
        """The run's `relative_error`, on its own steps."""
        return self.relative_error(self.compare([solution], solution.samples.t), solution.source)


def motion_of(prepared: Prepared) -> Motion:
    """The `Motion` of a prepared run, by its system's study (`harness.studies.registry`; solves its reference)."""
    return study_of(prepared).motion(prepared)


@dataclasses.dataclass(frozen=True)
class _Modelling:
    """The modelling error's model: mu -> e(mu), its source, its O(mu) remainder held back and
    its linear coefficient (e / mu at `_PROBE_MU`)."""

    law: Callable[[float], float]
    source: str
    remainder: float
    linear: float

    def error(self, mu: float) -> float:
        """e(mu); below `_PROBE_MU` its linear part, which is then exact to ~1e-6 while the law,
        a difference of two evaluations of the reference, loses its digits to round-off (K off
        by 1 % at mu = 2e-12 on fig2b, and 0 below ~1e-16)."""
        return self.law(mu) if mu >= _PROBE_MU else self.linear * mu


def _modelling(prepared: Prepared, motion: Motion) -> _Modelling | None:
    """The system's modelling model (the oscillator's law, the pendulum's probe fit); None
    without a junction (one spring)."""
    if not motion.junction:
        return None
    error, source, remainder = study_of(prepared).modelling(prepared, motion)
    return _Modelling(error, source, remainder, error(_PROBE_MU) / _PROBE_MU)


@dataclasses.dataclass(frozen=True)
class _Plan:
    """mu, h and their predicted modelling and timestep errors for a budget of their sum."""

    mu: float | None
    h: float
    steps: int
    share: float
    omega: float
    modelling_error: float
    timestep_error: float


def _plan(budget: float, *, prepared: Prepared, motion: Motion, modelling: _Modelling | None) -> _Plan:
    """The cheapest mu and h whose modelling and timestep errors sum to ``budget`` (module docstring)."""
    integrator = prepared.options.mujoco.integrator
    law = STEP_ERROR[integrator]
    period, periods = motion.period, motion.periods
    coarsest = period / MIN_STEPS_PER_PERIOD
    if modelling is None:
        # One spring: the body's own frequency (mu does not enter it) bounds h by stability alone.
        omega = motion.omega_j(prepared.options.mujoco.mu)
        accuracy = law.steps_per_period(target=budget, periods=periods)
        h = min(period / accuracy, coarsest, STABILITY_LIMIT[integrator] / omega)
        timestep = law.error(steps_per_period=period / h, periods=periods)
        return _Plan(None, h, steps_to(prepared.t_end, h), 1.0, omega, 0.0, timestep)
    total = budget / (1.0 + LAW_MARGIN)

    def excess(log_share: float) -> float:
        # > 0 while the accuracy cap is the tighter one (beta too small).
        share = math.exp(log_share)
        accuracy = law.steps_per_period(target=share * budget, periods=periods)
        return math.log(accuracy) - math.log(period * motion.omega_j((1.0 - share) * total / modelling.linear))

    lo, hi = math.log(1e-300), math.log1p(-1e-12)
    # 100 halvings of a log interval of 690 leave 5e-28: far below float64's resolution.
    for _ in range(100):
        middle = 0.5 * (lo + hi)
        lo, hi = (middle, hi) if excess(middle) > 0.0 else (lo, middle)
    share = math.exp(hi)

    mu = min(MAX_MU, (1.0 - share) * total / modelling.linear)
    for _ in range(_REFINEMENTS):
        allowed = (1.0 - share) * budget / (1.0 + LAW_MARGIN + modelling.remainder * mu)
        mu = min(MAX_MU, mu * allowed / modelling.error(mu))
    omega = motion.omega_j(mu)
    accuracy = law.steps_per_period(target=share * budget, periods=periods)
    h = min(1.0 / omega, period / accuracy, coarsest)
    timestep = law.error(steps_per_period=period / h, periods=periods)
    return _Plan(mu, h, steps_to(prepared.t_end, h), share, omega, modelling.error(mu), timestep)


def roundoff_per_step(periods: float) -> float:
    """r: the round-off bound per MuJoCo step of a run of ``periods`` periods, relative to the
    amplitude: the state's (`ROUNDOFF`) and the clock's (`CLOCK_DRIFT`)."""
    return _EPS * (ROUNDOFF + CLOCK_DRIFT * 2.0 * math.pi * periods)


@dataclasses.dataclass(frozen=True)
class Reach:
    """How far round-off lets a target go (module docstring).

    About the plan for a budget ``budget`` (of the modelling and timestep errors) of ``steps``
    steps, a budget b takes S(b) = steps (b / budget)^-growth steps, whose round-off is
    ``per_step`` S(b); the error reached is b + that.

    Attributes
    ----------
    budget : float
    steps : int
    growth : float
        g >= 0: 1/2 where the step rule h <= 1 / omega_j ~ mu^(1/2) binds, 1/4 for RK4's
        accuracy alone (one spring), 0 where mu is at `MAX_MU`.
    per_step : float
        r, `roundoff_per_step` of the run.
    """

    budget: float
    steps: int
    growth: float
    per_step: float

    def steps_at(self, budget: float) -> float:
        return self.steps * (budget / self.budget) ** -self.growth

    def roundoff(self, steps: float) -> float:
        """The round-off bound of a run of ``steps`` steps."""
        return self.per_step * steps

    def reached(self, budget: float) -> float:
        """budget + the round-off of its run."""
        return budget + self.roundoff(self.steps_at(budget))

    @property
    def best_budget(self) -> float:
        """b*, where the error reached is least: there round-off is b* / g (0 for g = 0)."""
        g = self.growth
        if g == 0.0:
            return 0.0
        return self.budget * (g * self.roundoff(self.steps) / self.budget) ** (1.0 / (1.0 + g))

    @property
    def smallest_target(self) -> float:
        """b* (1 + 1 / g): the least error any budget reaches."""
        return self.reached(self.best_budget)

    def budget_for(self, target: float) -> float:
        """The largest budget whose error reached is ``target`` (at least `smallest_target`)."""
        lo, hi = self.best_budget, target
        # reached(lo) <= target < reached(hi) = target + its round-off; 80 halvings: 1e-24 of target.
        for _ in range(80):
            middle = 0.5 * (lo + hi)
            lo, hi = (middle, hi) if self.reached(middle) <= target else (lo, middle)
        return lo


def _round_up(value: float) -> float:
    """``value`` rounded up to two significant digits, so that the number printed is allowed."""
    unit = 10.0 ** (math.floor(math.log10(value)) - 1)
    return math.ceil(value / unit * (1.0 - 1e-12)) * unit


def advise(
    prepared: Prepared, *, target: float, motion: Motion | None = None, max_steps: int | None = None
) -> Advice:
    """The mu and timestep for a max error of ``target`` over the prepared run (module docstring).

    Parameters
    ----------
    prepared : Prepared
        From `harness.runs.api.prepare` or a scenario's ``prepare()``: the case, its duration
        and the integrator (its mu and dt are what is advised, so they are ignored).
    target : float
        max error / amplitude, in (0, 1).
    motion : Motion, optional
        The run's `motion_of`, if the caller has it (it solves the reference).
    max_steps : int, optional
        The most steps a run of the advice may take; the case's ``max_steps`` by default.

    Raises
    ------
    OptionError
        ``target`` outside (0, 1), or ``max_steps`` not a whole number >= 1. A target below
        the smallest the run's round-off lets it reach is advised for, but not reachable
        (`Advice.reach`, `require_reachable`).
    """
    target = require_target(target)
    if max_steps is not None:  # validated as a run's option
        max_steps = dataclasses.replace(prepared.options.mujoco, max_steps=max_steps).max_steps
    motion = motion or motion_of(prepared)
    modelling = _modelling(prepared, motion)
    plan = functools.partial(_plan, prepared=prepared, motion=motion, modelling=modelling)
    first, tighter = plan(target), plan(0.5 * target)
    growth = max(0.0, math.log(tighter.steps / first.steps) / math.log(2.0))
    reach = Reach(target, first.steps, growth, roundoff_per_step(motion.periods))
    chosen = plan(reach.budget_for(target)) if target >= reach.smallest_target else first
    return Advice(
        prepared=prepared,
        target=target,
        mu=chosen.mu,
        h=chosen.h,
        integrator=prepared.options.mujoco.integrator,
        steps=chosen.steps,
        coefficient=0.0 if chosen.mu is None else chosen.modelling_error / chosen.mu,
        coefficient_source="no junction (one spring)" if modelling is None else modelling.source,
        modelling_error=chosen.modelling_error,
        timestep_error=chosen.timestep_error,
        roundoff_error=reach.roundoff(chosen.steps),
        timestep_share=chosen.share,
        omega_j_max=chosen.omega,
        signals=motion.signals,
        max_steps=prepared.options.mujoco.max_steps if max_steps is None else max_steps,
        reach=reach,
    )


def require_reachable(advice: Advice) -> Advice:
    """``advice`` if its target is reachable, or `OptionError` about ``target`` giving the
    smallest reachable one and why (`Reach`)."""
    if advice.reachable:
        return advice
    reach, prepared = advice.reach, advice.prepared
    steps = reach.steps_at(reach.best_budget)
    over = f", over max_steps = {advice.max_steps}" if steps > advice.max_steps else ""
    raise OptionError(
        f"target must be >= {_round_up(reach.smallest_target):.2g} for {prepared.scaled.case.name} over "
        f"{_periods(prepared.options.periods)}, got {advice.target!r}: a tighter one needs more MuJoCo steps than "
        f"their round-off allows (about {reach.per_step / _EPS:.2g} eps of the amplitude each, the clock's "
        f"growing with the run's length; {steps:.3g} steps there{over})",
        field="target",
    )


def _periods(periods: float) -> str:
    return f"{periods:g} period" + ("" if periods == 1 else "s")


def require_within_max_steps(advice: Advice) -> Advice:
    """``advice`` if a run of it is within its case's ``max_steps``, or `OptionError` about ``max_steps``."""
    if not advice.within_max_steps:
        raise OptionError(
            f"the advice needs {advice.steps} MuJoCo steps, over max_steps = {advice.max_steps}: raise max_steps "
            "to run it, or loosen the target",
            field="max_steps",
        )
    return advice


def check_advice(advice: Advice) -> AdviceCheck:
    """Run MuJoCo with the advised mu and h on the advised case and measure its error on its steps.

    Raises
    ------
    OptionError
        The advice needs more steps than the case's ``max_steps`` (`require_within_max_steps`):
        it is not run.
    """
    require_within_max_steps(advice)
    motion = motion_of(advice.prepared)
    run = motion.simulate(advice.options)
    return AdviceCheck(advice=advice, measured_error=motion.error(run), steps=run.steps, wall_seconds=run.wall_seconds)


def advise_lines(advice: Advice) -> list[str]:
    """The advice as the lines ``harness advise`` prints."""
    prepared = advice.prepared
    name = prepared.scaled.case.name
    signals = " and ".join(advice.signals)
    lines = [
        f"{name}: max {signals} error <= {advice.target:.3g} of the amplitude over "
        f"{_periods(prepared.options.periods)} (tau = {prepared.t_end:.6g})"
    ]
    if advice.mu is not None:
        lines.append(f"  mu = {advice.mu:.4g}   (--mu)")
    fastest = "omega_b,max" if advice.mu is None else "omega_j,max"
    lines.append(
        f"  dt = {advice.h:.4g} tau units   (--dt; h {fastest} = {advice.h * advice.omega_j_max:.3g}, "
        f"{advice.integrator.value})"
    )
    lines.append(f"  cost: {advice.steps} MuJoCo steps")
    if not advice.within_max_steps:
        lines.append(
            f"  over max_steps: {advice.steps} steps needed, max_steps is {advice.max_steps} (--max-steps); "
            "a run of this advice is refused"
        )
    parts = f"timestep {advice.timestep_error:.3g} + round-off {advice.roundoff_error:.3g}"
    if advice.mu is None:
        split = f"{parts} (one spring: no junction, so no mu to advise)"
    else:
        split = (
            f"modelling {advice.modelling_error:.3g} (K mu, K = {advice.coefficient:.4g} from "
            f"{advice.coefficient_source}) + {parts}"
        )
    lines.append(f"  predicted error: {advice.predicted_error:.3g} = {split}")
    return lines


def check_lines(check: AdviceCheck) -> list[str]:
    """The check of an advice as the lines ``harness advise --check`` may print."""
    verdict = "met" if check.met else "MISSED"
    return [
        f"  measured error: {check.measured_error:.4g} ({verdict}: target {check.advice.target:.3g}), "
        f"{check.steps} steps in {check.wall_seconds:.3g} s"
    ]

