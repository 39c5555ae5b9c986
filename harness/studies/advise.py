"""`harness advise`: the junction mass and timestep MuJoCo needs for a given error, and its cost.

MuJoCo models the massless junction as a body of mass mu m. Its error over a run, relative to
the amplitude (oscillator: max |x error| / max |x|; pendulum: the larger of the radial z and the
swing phi errors, each over its own amplitude), is the sum of two parts (`Advice`):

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
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Sequence

import numpy as np

from harness.compare.comparison import Comparison, compare
from harness.core.errors import OptionError
from harness.core.trajectory import Solution
from harness.runs.base import Prepared
from harness.runs.oscillator import PreparedOscillator, predicted_junction_inertia_error, signals_of
from harness.runs.pendulum import PreparedPendulum
from harness.solvers.mujoco.eliminated import (
    STEP_ERROR,
    EliminatedSolution,
    simulate_eliminated,
    simulate_pendulum_eliminated,
)
from harness.solvers.mujoco.engine import MujocoSolution
from harness.solvers.mujoco.oscillator import simulate_oscillator
from harness.solvers.mujoco.options import Integrator, MujocoOptions, fastest_frequency, steps_to
from harness.solvers.mujoco.pendulum import simulate_pendulum
from harness.solvers.reference.oscillator import solve_reference
from harness.solvers.reference.pendulum import solve_pendulum_reference
from harness.systems.oscillator import exact
from harness.systems.oscillator.equations import junction_frequency
from harness.systems.pendulum.equations import turning_point as pendulum_turning_point
from harness.systems.registry import OSCILLATOR, PENDULUM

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

#: Points per exact period of the grid on which the law's x error is maximised: the error
#: peaks where |v| does, and this grid misses the peak by (pi / 2000)^2 / 2 ~ 1e-6 relative.
_LAW_GRID_PER_PERIOD = 2000
#: The probe mass of the law's linear coefficient: its O(mu) nonlinearity is then ~1e-6.
_PROBE_MU = 1e-6
#: Refinements of mu on the modelling model: each cuts its nonlinearity by a factor ~mu K.
_REFINEMENTS = 4


@dataclasses.dataclass(frozen=True)
class Advice:
    """What MuJoCo needs for a max error of ``target`` (relative to the amplitude), and its cost.

    Attributes
    ----------
    prepared : PreparedOscillator or PreparedPendulum
        The scenario's case; its run length is the duration advised for.
    target : float
        The max error / amplitude over the run (module docstring: x, or the pendulum's z and phi).
    mu : float
        Junction mass over body mass.
    h : float
        Timestep, tau units.
    integrator : Integrator
    steps : int
        MuJoCo steps to the end of the run: the cost.
    coefficient : float
        K: the predicted modelling error / mu at ``mu``.
    coefficient_source : str
        Where K comes from: the first-order law, or the pendulum's probe runs.
    modelling_error, timestep_error : float
        The predicted parts, relative to the amplitude; their sum is at most ``target``.
    timestep_share : float
        beta: the budget fraction given to the timestep error.
    omega_j_max : float
        The junction's largest frequency at ``mu`` (1/tau units); h * omega_j_max <= 1.
    signals : tuple of str
        The signals whose error is measured.
    """

    prepared: PreparedOscillator | PreparedPendulum
    target: float
    mu: float
    h: float
    integrator: Integrator
    steps: int
    coefficient: float
    coefficient_source: str
    modelling_error: float
    timestep_error: float
    timestep_share: float
    omega_j_max: float
    signals: tuple[str, ...]

    @property
    def predicted_error(self) -> float:
        """modelling_error + timestep_error, relative to the amplitude."""
        return self.modelling_error + self.timestep_error

    @property
    def options(self) -> MujocoOptions:
        """The MuJoCo options of the advised run (the step limit raised to its cost if need be)."""
        base = self.prepared.options.mujoco
        return dataclasses.replace(base, mu=self.mu, dt=self.h, max_steps=max(base.max_steps, self.steps))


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
    """``target`` as a float in (0, 1), or `OptionError` naming ``--target``."""
    number = float(target) if isinstance(target, (int, float)) and not isinstance(target, bool) else math.nan
    if not 0.0 < number < 1.0:  # NaN fails this too
        raise OptionError(
            f"target must be in (0, 1) (--target: the max x error relative to the amplitude), got {target!r}"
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
        mu -> omega_j,max, the junction's largest frequency.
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
    """The `Motion` of a prepared oscillator or pendulum run (solves its reference)."""
    t_end = prepared.t_end
    if isinstance(prepared, PreparedOscillator):
        state, chain, turning = prepared.state, prepared.chain, prepared.turning
        params = prepared.scaled.case.params
        reference = solve_reference(chain, x0=state.z0, v0=state.v0, t_end=t_end)
        return Motion(
            period=prepared.exact_period,
            periods=prepared.options.periods,
            first_period=prepared.exact_period,
            signals=("x",),
            amplitudes={"x": turning.x},
            omega_j=lambda mu: fastest_frequency(chain, turning, mu=mu),
            simulate=lambda options: simulate_oscillator(
                prepared.scaled.physical, x0=state.z0, v0=state.v0, t_end=t_end, options=options, turning=turning
            ),
            simulate_eliminated=lambda h: simulate_eliminated(
                prepared.scaled.physical, x0=state.z0, v0=state.v0, t_end=t_end, h=h, turning=turning
            ),
            reference=reference,
            compare=lambda solutions, grid: compare(
                reference,
                solutions,
                grid=grid,
                first_period=prepared.exact_period,
                signals=signals_of(chain),
                energy=functools.partial(OSCILLATOR.massless_energy, params),
            ),
        )
    if isinstance(prepared, PreparedPendulum):
        params, state = prepared.params, prepared.state
        reference = solve_pendulum_reference(params, state, t_end=t_end)
        signals = ("z", "phi")
        on_grid = reference.evaluate(np.linspace(0.0, t_end, 20_001))
        return Motion(
            period=prepared.shortest_period,
            periods=t_end / prepared.shortest_period,
            first_period=prepared.swing_period,
            signals=signals,
            amplitudes={s: float(np.max(np.abs(on_grid[s]))) for s in signals},
            omega_j=lambda mu: junction_frequency(
                params.chain, pendulum_turning_point(params, state, mu=mu).elongations, mu=mu
            ),
            simulate=lambda options: simulate_pendulum(prepared.scaled.physical, state=state, t_end=t_end, options=options),
            simulate_eliminated=lambda h: simulate_pendulum_eliminated(
                prepared.scaled.physical, state=state, t_end=t_end, h=h
            ),
            reference=reference,
            compare=lambda solutions, grid: compare(
                reference,
                solutions,
                grid=grid,
                first_period=prepared.swing_period,
                signals=(*PENDULUM.signals, "z"),
                energy=functools.partial(PENDULUM.massless_energy, params),
                position=PENDULUM.position,
            ),
        )
    raise OptionError(f"system must be the oscillator or the pendulum, got {type(prepared).__name__}")


def _oscillator_law(prepared: PreparedOscillator, motion: Motion) -> Callable[[float], float]:
    """mu -> the first-order law's max x error at mu, relative to the amplitude."""
    grid = np.linspace(0.0, prepared.t_end, math.ceil(_LAW_GRID_PER_PERIOD * motion.periods) + 1)

    def law(mu: float) -> float:
        scale = exact.junction_inertia_time_scale(prepared.chain, prepared.turning, mu=mu)
        return predicted_junction_inertia_error(motion.reference, grid, scale) / prepared.turning.x

    return law


def _pendulum_fit(prepared: PreparedPendulum, motion: Motion) -> tuple[Callable[[float], float], str]:
    """mu -> K0 mu + K1 mu^2 through two RK4 runs at `PENDULUM_PROBES`, at the step rule."""
    errors = []
    for mu in PENDULUM_PROBES:
        options = dataclasses.replace(prepared.options.mujoco, mu=mu, dt=None, integrator=Integrator.RK4)
        errors.append(motion.error(motion.simulate(options)))
    (a, b), (ea, eb) = PENDULUM_PROBES, errors
    # e/mu = K0 + K1 mu through both points.
    k1 = (ea / a - eb / b) / (a - b)
    k0 = eb / b - k1 * b
    probes = ", ".join(f"{e:.4g} at mu = {mu:g}" for mu, e in zip(PENDULUM_PROBES, errors))
    return (lambda mu: k0 * mu + k1 * mu * mu), f"two RK4 runs: {probes}"


def advise(prepared: Prepared, *, target: float, motion: Motion | None = None) -> Advice:
    """The mu and timestep for a max error of ``target`` over the prepared run (module docstring).

    Parameters
    ----------
    prepared : PreparedOscillator or PreparedPendulum
        From `harness.runs.api.prepare` or a scenario's ``prepare()``: the case, its duration
        and the integrator (its mu and dt are what is advised, so they are ignored).
    target : float
        max error / amplitude, in (0, 1).
    motion : Motion, optional
        The run's `motion_of`, if the caller has it (it solves the reference).

    Raises
    ------
    OptionError
        ``target`` outside (0, 1).
    """
    target = require_target(target)
    motion = motion or motion_of(prepared)
    if isinstance(prepared, PreparedOscillator):
        modelling, source, remainder = _oscillator_law(prepared, motion), "the first-order law T_mu / T", LAW_REMAINDER
    else:
        (modelling, source), remainder = _pendulum_fit(prepared, motion), 0.0
    integrator = prepared.options.mujoco.integrator
    law = STEP_ERROR[integrator]
    linear = modelling(_PROBE_MU) / _PROBE_MU
    budget = target / (1.0 + LAW_MARGIN)

    def excess(log_share: float) -> float:
        # > 0 while the accuracy cap is the tighter one (beta too small).
        share = math.exp(log_share)
        accuracy = law.steps_per_period(target=share * target, periods=motion.periods)
        return math.log(accuracy) - math.log(motion.period * motion.omega_j((1.0 - share) * budget / linear))

    lo, hi = math.log(1e-300), math.log1p(-1e-12)
    # 100 halvings of a log interval of 690 leave 5e-28: far below float64's resolution.
    for _ in range(100):
        middle = 0.5 * (lo + hi)
        lo, hi = (middle, hi) if excess(middle) > 0.0 else (lo, middle)
    share = math.exp(hi)

    mu = min(MAX_MU, (1.0 - share) * budget / linear)
    for _ in range(_REFINEMENTS):
        allowed = (1.0 - share) * target / (1.0 + LAW_MARGIN + remainder * mu)
        mu = min(MAX_MU, mu * allowed / modelling(mu))
    predicted = modelling(mu)
    omega_j = motion.omega_j(mu)
    accuracy = law.steps_per_period(target=share * target, periods=motion.periods)
    h = min(1.0 / omega_j, motion.period / accuracy)
    return Advice(
        prepared=prepared,
        target=target,
        mu=mu,
        h=h,
        integrator=integrator,
        steps=steps_to(prepared.t_end, h),
        coefficient=predicted / mu,
        coefficient_source=source,
        modelling_error=predicted,
        timestep_error=law.error(steps_per_period=motion.period / h, periods=motion.periods),
        timestep_share=share,
        omega_j_max=omega_j,
        signals=motion.signals,
    )


def check_advice(advice: Advice) -> AdviceCheck:
    """Run MuJoCo with the advised mu and h on the advised case and measure its error on its steps."""
    motion = motion_of(advice.prepared)
    run = motion.simulate(advice.options)
    return AdviceCheck(advice=advice, measured_error=motion.error(run), steps=run.steps, wall_seconds=run.wall_seconds)


def advise_lines(advice: Advice) -> list[str]:
    """The advice as the lines ``harness advise`` prints."""
    prepared = advice.prepared
    name = prepared.scaled.case.name
    signals = " and ".join(advice.signals)
    head = (
        f"{name}: max {signals} error <= {advice.target:.3g} of the amplitude over "
        f"{prepared.options.periods:g} periods (tau = {prepared.t_end:.6g})"
    )
    step = (
        f"  dt = {advice.h:.4g} tau units   (--dt; h omega_j,max = {advice.h * advice.omega_j_max:.3g}, "
        f"{advice.integrator.value})"
    )
    split = (
        f"  predicted error: {advice.predicted_error:.3g} = modelling {advice.modelling_error:.3g} "
        f"(K mu, K = {advice.coefficient:.4g} from {advice.coefficient_source}) + timestep {advice.timestep_error:.3g}"
    )
    return [head, f"  mu = {advice.mu:.4g}   (--mu)", step, f"  cost: {advice.steps} MuJoCo steps", split]


def check_lines(check: AdviceCheck) -> list[str]:
    """The check of an advice as the lines ``harness advise --check`` may print."""
    verdict = "met" if check.met else "MISSED"
    return [
        f"  measured error: {check.measured_error:.4g} ({verdict}: target {check.advice.target:.3g}), "
        f"{check.steps} steps in {check.wall_seconds:.3g} s"
    ]

