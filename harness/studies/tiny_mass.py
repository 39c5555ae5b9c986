"""The tiny junction mass: MuJoCo's modelling error against mu and the timestep, and MuJoCo corrected.

MuJoCo models the massless junction as a body of mass mu m. On the slow manifold the slow motion
then has the effective mass 1 + mu S(x), S = sum_k s_k^2 with s_k = d(junction k)/dx
(`harness.systems.oscillator.exact.junction_kinetic_excess`): an error in x proportional to mu,
modelling error, not timestep error. Three studies, on the shipped scenarios:

1. `mass_sweeps`: the x error against mu at Figs. 2(a), 2(b) (and z, phi at Fig. 6), with the
   fitted log-log slope and, for the oscillator, the first-order prediction (the reference
   slowed by T_mu/T, `harness.runs.oscillator.predicted_junction_inertia_error`).
2. `step_sweep`: the timestep error against h for RK4, Euler and implicitfast at one mu, up to
   just under each stability limit (`harness.solvers.mujoco.options.STABILITY_LIMIT`) and one
   step past it, measured against a fine RK4 run at the same mu (against the reference, the
   modelling error would swamp it).
3. `corrections`: corrected MuJoCo as sources in their own right (each a `Solution`), measured
   against the reference with the comparison's own metrics (max |source - reference| on every
   MuJoCo step, over the run and over its first period, `harness.compare.metrics`; the full
   `compare` would add a period estimate of about a second per source that nothing here reads),
   over the full run (`GOAL_PERIODS` periods at `GOAL_MU`):

   - Richardson in mu. At fixed t, x(mu) = x0 + a mu + b mu^2 + O(mu^3), so from runs at mu,
     mu/2, mu/4 (`richardson_weights`)

         R2 = 2 x(mu/2) - x(mu)                      leaves -b mu^2 / 2,
         R3 = (x(mu) - 6 x(mu/2) + 8 x(mu/4)) / 3    leaves O(mu^3).

     The coefficients grow with t (the phase error is mu t <S>/2), so the remainder grows too.
   - Rescaled (oscillator): x_mu(t) ~ x_0(t T/T_mu), hence x(t) ~ x_mu(t T_mu/T) with the
     exact T_mu/T (`junction_inertia_time_scale`). It leaves the O(mu) change of waveform: the
     effective mass depends on x, so the motion is not a uniformly slowed copy.
   - Warped (oscillator): the same law applied along the motion. By energy,
     (1 + mu S) x_mu'^2 = x_0'^2 at the same x, so the path is the same and only the clock
     differs: dt_mu = sqrt(1 + mu S) dt_0. MuJoCo's own samples give t_0(t_mu) =
     int dt_mu / sqrt(1 + mu S(z1, z2)), and x(t_0) = x_mu(t_mu(t_0)).

   The three runs share one step, the default step of the smallest mass (h omega_j,max = 1 at
   mu/4, 0.5 at mu), and every source is evaluated from the runs' Hermite splines
   (`MujocoSolution.evaluate`), so no step grid has to coincide. The timestep error of each
   source is measured as its change when the step is halved: 4.5e-10, 3.7e-10 and 1.6e-9 of the
   amplitude at Figs. 2(a), 2(b) and 6, against the goal 1e-5. (The largest mass's step, half
   the steps, gives 6e-9 ... 2e-8: then the three-run errors at Figs. 2(b) and 6 would be the
   step's, not the junction's.)

All MuJoCo runs go through `harness.solvers.mujoco.batch.run_batch` on ``threads`` threads;
the reference solves through `harness.studies.sweep.sweep` on ``executor``.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import functools
import math
import time
from collections.abc import Mapping, Sequence

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from harness.compare.comparison import Comparison
from harness.compare.metrics import difference, max_abs_difference
from harness.core.errors import OptionError
from harness.core.springs import SeriesChain
from harness.core.trajectory import Solution, Trajectory
from harness.runs.base import Display, Prepared, Run
from harness.runs.registry import runner_of
from harness.runs.scenario import prepare_scenario
from harness.solvers.mujoco.batch import run_batch
from harness.solvers.mujoco.engine import MujocoSolution, StepJob
from harness.solvers.mujoco.options import Integrator, MujocoOptions
from harness.studies.registry import study_of
from harness.studies.sweep import sweep
from harness.systems.oscillator import exact

#: The shipped scenarios studied: the oscillator's two figures and the pendulum's.
OSCILLATOR_PRESETS = ("fig2a", "fig2b")
PENDULUM_PRESETS = ("fig6",)
PRESETS = OSCILLATOR_PRESETS + PENDULUM_PRESETS

#: The goal of issue 10: corrected MuJoCo within this fraction of the amplitude over the
#: oscillator presets' full duration (`GOAL_PERIODS`) at mu = `GOAL_MU`.
GOAL = 1e-5
GOAL_MU = 1e-3
GOAL_PERIODS = 10.0

MUJOCO = "mujoco"
RICHARDSON2 = "richardson2"
RICHARDSON3 = "richardson3"
RESCALED = "rescaled"
WARPED = "warped"
#: The corrected sources, in the order reported.
CORRECTED = (RICHARDSON2, RICHARDSON3, RESCALED, WARPED)

#: The dt sweep's fine run: RK4 at this fraction of the smallest step swept (RK4 is fourth
#: order, so its own error is 4^-4 of the smallest RK4 point's).
FINE_FRACTION = 0.25
#: The observed order of an integrator is the log-log slope between these two steps (fractions
#: of its limit). Smaller RK4 steps reach a floor of ~1e-10 of the amplitude at mu = 1e-3
#: (measured: 1.2e-10 ... 1.7e-10 below a quarter of the limit, rising as h shrinks): the
#: imprint on x of the O(mu^2) fast mode, about mu times its amplitude in z1, which RK4 damps
#: at large h omega_j and keeps at small; a fit through the floor would not be RK4's order.
ORDER_FRACTIONS = (0.25, 0.5)


@dataclasses.dataclass(frozen=True)
class TinyMassConfig:
    """Resolution of the sweeps (the corrections always run `GOAL_PERIODS` at `GOAL_MU`).

    Attributes
    ----------
    mus : tuple of float
        Masses of the mu sweep, each in (0, 1), at least two.
    sweep_periods : float
        Length of the mu- and dt-sweep runs, in the system's periods.
    fractions : tuple of float
        Timesteps of the dt sweep as fractions of each integrator's stability limit, in (0, 1].
    beyond : float
        One more step per integrator at this multiple (> 1) of its limit, run with
        ``skip_checks``: the limit is real if it diverges.
    step_mu : float
        mu of the dt sweep.
    step_preset : str
        The scenario of the dt sweep.
    """

    mus: tuple[float, ...]
    sweep_periods: float
    fractions: tuple[float, ...]
    beyond: float = 1.05
    step_mu: float = GOAL_MU
    step_preset: str = "fig2a"

    def __post_init__(self) -> None:
        if len(self.mus) < 2 or not all(0.0 < mu < 1.0 for mu in self.mus):
            raise OptionError(f"mus must be at least two masses in (0, 1), got {self.mus!r}")
        if not all(0.0 < f <= 1.0 for f in self.fractions) or not set(ORDER_FRACTIONS) <= set(self.fractions):
            raise OptionError(
                f"fractions must be steps in (0, 1] of the stability limit including {ORDER_FRACTIONS} (the "
                f"observed order), got {self.fractions!r}"
            )
        if not self.beyond > 1.0:
            raise OptionError(f"beyond must be > 1 (a step past the stability limit), got {self.beyond!r}")
        if not 0.0 < self.sweep_periods <= GOAL_PERIODS:
            raise OptionError(f"sweep_periods must be in (0, {GOAL_PERIODS:g}], got {self.sweep_periods!r}")
        if not 0.0 < self.step_mu < 1.0:
            raise OptionError(f"step_mu must be in (0, 1), got {self.step_mu!r}")
        if self.step_preset not in PRESETS:
            raise OptionError(f"step_preset must be one of {', '.join(PRESETS)}, got {self.step_preset!r}")


#: ``harness validate --quick``: three masses, 3 periods, three steps per integrator.
QUICK = TinyMassConfig(mus=(1e-2, 1e-3, 1e-4), sweep_periods=3.0, fractions=(0.95, 0.5, 0.25))
#: The full report: seven masses over 1e-2 ... 1e-5 and nine steps, over 10 periods.
FULL = TinyMassConfig(
    mus=(1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5),
    sweep_periods=10.0,
    fractions=(0.98, 0.7, 0.5, 0.35, 0.25, 0.18, 0.125, 0.09, 0.0625),
)


# -- corrected sources ------------------------------------------------------------------------


def richardson_weights(count: int) -> tuple[float, ...]:
    """Weights w_k of x(mu / 2^k), k < count, that cancel the O(mu^p) terms for 0 < p < count:
    sum_k w_k 2^(-k p) = 1 for p = 0 and 0 for 0 < p < count. (2: (-1, 2); 3: (1/3, -2, 8/3).)"""
    if isinstance(count, bool) or not isinstance(count, int) or count < 2:
        raise OptionError(f"count must be a whole number >= 2 (runs combined), got {count!r}")
    ratios = 0.5 ** np.arange(count)
    powers = np.vander(ratios, count, increasing=True).T
    return tuple(float(w) for w in np.linalg.solve(powers, np.eye(count)[0]))


@dataclasses.dataclass(frozen=True)
class CombinedSolution:
    """sum_k w_k s_k(t): runs at several mu combined (Richardson); a `Solution`.

    Every signal the parts share is combined except "energy": each part's is its own model's.
    """

    source: str
    parts: tuple[Solution, ...]
    weights: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.parts) != len(self.weights) or not self.parts:
            raise ValueError(
                f"parts and weights must have one common length >= 1, got {len(self.parts)}, {len(self.weights)}"
            )

    @property
    def t_end(self) -> float:
        return min(part.t_end for part in self.parts)

    def evaluate(self, t: np.ndarray) -> Trajectory:
        t = np.asarray(t, dtype=float)
        values = [part.evaluate(t) for part in self.parts]
        names = [name for name in values[0].signals if name != "energy"]
        return Trajectory(
            self.source, t, {name: sum(w * v[name] for w, v in zip(self.weights, values)) for name in names}
        )


@dataclasses.dataclass(frozen=True)
class ClockedSolution:
    """An oscillator run read on another clock: x(t) = x_run(clock(t)), v(t) = v_run clock'(t).

    Attributes
    ----------
    source : str
    run : Solution
        The oscillator run (z1, z2, x, v).
    clock : CubicHermiteSpline
        The run's time at each massless time t, increasing.
    t_end : float
        The massless time at the run's end.
    """

    source: str
    run: Solution
    clock: CubicHermiteSpline
    t_end: float

    @functools.cached_property
    def _rate(self):
        return self.clock.derivative()

    def evaluate(self, t: np.ndarray) -> Trajectory:
        t = np.asarray(t, dtype=float)
        inner = self.run.evaluate(self.clock(t))
        signals = {name: inner[name] for name in ("z1", "z2", "x")}
        signals["v"] = inner["v"] * self._rate(t)
        return Trajectory(self.source, t, signals)


def rescaled(run: MujocoSolution, time_scale: float, *, source: str = RESCALED) -> ClockedSolution:
    """``run`` read at t T_mu/T (``time_scale``): the first-order law, uniformly."""
    end = run.t_end
    clock = CubicHermiteSpline([0.0, end / time_scale], [0.0, end], [time_scale, time_scale])
    return ClockedSolution(source, run, clock, end / time_scale)


def warped(run: MujocoSolution, chain: SeriesChain, *, source: str = WARPED) -> ClockedSolution:
    """``run`` read on the massless clock dt_0 = dt_mu / sqrt(1 + mu S(z1, z2)) (module docstring).

    The clock is the antiderivative of a cubic spline through 1/sqrt(1 + mu S) on the run's
    samples, fourth order in the step, so its error stays below the run's own.
    """
    samples = run.samples
    slowing = np.sqrt(1.0 + run.mu * exact.junction_kinetic_excess(chain, (samples["z1"], samples["z2"])))
    massless = CubicSpline(samples.t, 1.0 / slowing).antiderivative()(samples.t)
    clock = CubicHermiteSpline(massless, samples.t, slowing)
    return ClockedSolution(source, run, clock, float(np.interp(run.t_end, samples.t, massless)))


# -- results ------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class MassPoint:
    """One MuJoCo run of the mu sweep (default step, h omega_j = 1).

    Attributes
    ----------
    mu, h : float
    steps : int
    error : float
        The largest of ``signal_errors``.
    signal_errors : dict
        max |s - s_ref| / max |s_ref| over the run, per measured signal
        (`harness.studies.registry.SystemStudy.measured`).
    predicted : float
        The first-order law's x error / amplitude (oscillator); NaN where there is no law.
    """

    mu: float
    h: float
    steps: int
    error: float
    signal_errors: dict[str, float]
    predicted: float


@dataclasses.dataclass(frozen=True)
class MassSweep:
    """MuJoCo's error against mu at one scenario, with the log-log fit error = c mu^slope.

    ``predicted_slope`` is the fit of the predicted errors (NaN without a law).
    """

    preset: str
    system: str
    periods: float
    points: tuple[MassPoint, ...]
    slope: float
    coefficient: float
    predicted_slope: float


@dataclasses.dataclass(frozen=True)
class StepPoint:
    """One run of the dt sweep.

    Attributes
    ----------
    integrator : str
    fraction : float
        h over the integrator's stability limit (> 1: past it).
    h : float
    steps : int
    error : float
        Timestep error: max |x - x_fine| / amplitude, x_fine the fine RK4 run at the same mu;
        NaN if the run diverged.
    total_error : float
        max |x - x_ref| / amplitude against the reference (modelling error included); NaN if diverged.
    diverged_at : float or None
    """

    integrator: str
    fraction: float
    h: float
    steps: int
    error: float
    total_error: float
    diverged_at: float | None


@dataclasses.dataclass(frozen=True)
class StepSweep:
    """The timestep error against h per integrator, at one scenario and mu.

    Attributes
    ----------
    limits : dict
        Integrator -> its stability limit on h (tau units).
    orders : dict
        Integrator -> the slope of log error against log h between the steps `ORDER_FRACTIONS`
        of its limit (NaN if either diverged).
    fine_h : float
        Step of the fine RK4 run.
    modelling_error : float
        The fine run's max |x - x_ref| / amplitude: the error the junction mass causes.
    """

    preset: str
    mu: float
    periods: float
    limits: dict[str, float]
    orders: dict[str, float]
    fine_h: float
    modelling_error: float
    points: tuple[StepPoint, ...]


@dataclasses.dataclass(frozen=True)
class Correction:
    """Corrected MuJoCo at one scenario over `GOAL_PERIODS` at `GOAL_MU`.

    Attributes
    ----------
    h : float
        The step the runs at mu, mu/2, mu/4 share.
    h_omega_j : tuple of float
        h omega_j,max of each of them (the stiffness of the step).
    steps : int
        Steps of each run.
    time_scale : float
        T_mu/T by the system's first-order law (the oscillator's); NaN where it has none (the pendulum).
    errors : dict
        Source -> the largest of its measured signals' (`SystemStudy.measured`) max |s - s_ref| /
        max |s_ref|.
    signal_errors : dict
        Source -> signal -> that relative error.
    first_period_errors : dict
        Source -> the same over the first period only.
    timestep_errors : dict
        Source -> max |s(h) - s(h/2)| / max |s_ref|: how much of its error the step makes.
    display : Display
        Every source and its log error on the display grid (`Run.display`), for figures and
        recordings.
    rest_lengths : tuple of float
        The springs' rest lengths (the recording's scene).
    """

    preset: str
    system: str
    mu: float
    periods: float
    h: float
    h_omega_j: tuple[float, ...]
    steps: int
    time_scale: float
    errors: dict[str, float]
    signal_errors: dict[str, dict[str, float]]
    first_period_errors: dict[str, float]
    timestep_errors: dict[str, float]
    display: Display
    rest_lengths: tuple[float, ...]


@dataclasses.dataclass(frozen=True)
class TinyMassStudy:
    """Every number of the tiny-mass section; ``wall_seconds`` per part of the study."""

    mass: tuple[MassSweep, ...]
    steps: StepSweep
    corrections: tuple[Correction, ...]
    wall_seconds: dict[str, float]


# -- cases, references, jobs ----------------------------------------------------------------------


def prepare_case(name: str, *, periods: float, mu: float, integrator: Integrator = Integrator.RK4) -> Prepared:
    """The shipped scenario ``name`` with these run options (default timestep rule)."""
    return prepare_scenario(name, periods=periods, mu=mu, dt=None, integrator=integrator)


def solve_case_reference(name: str) -> Solution:
    """The reference of scenario ``name`` over `GOAL_PERIODS` (every study's runs fit inside)."""
    prepared = prepare_case(name, periods=GOAL_PERIODS, mu=GOAL_MU)
    return study_of(prepared).reference(prepared)


def _job(prepared: Prepared, options: MujocoOptions, t_end: float, *, skip_checks: bool = False) -> StepJob:
    return study_of(prepared).job(prepared, options, t_end, skip_checks=skip_checks)


def _period_unit(prepared: Prepared) -> float:
    return prepared.t_end / prepared.options.periods


def _grid(run: MujocoSolution, t_end: float) -> np.ndarray:
    """The run's own samples up to t_end (its steps: nothing between them is skipped)."""
    t = run.samples.t
    return t[t <= min(t_end, run.t_end)]


def _relative(source: Trajectory, reference: Trajectory, signals: Sequence[str]) -> dict[str, float]:
    errors = max_abs_difference(source, reference, signals)
    return {s: errors[s] / float(np.max(np.abs(reference[s]))) for s in signals}


def _fit(mus: Sequence[float], errors: Sequence[float]) -> tuple[float, float]:
    """(slope, coefficient) of error = coefficient mu^slope, least squares in log-log."""
    slope, intercept = np.polyfit(np.log(mus), np.log(errors), 1)
    return float(slope), float(math.exp(intercept))


# -- the studies -------------------------------------------------------------------------------------


def mass_sweeps(
    config: TinyMassConfig, references: Mapping[str, Solution], *, threads: int = 1
) -> tuple[MassSweep, ...]:
    """MuJoCo's error against mu at every preset (module docstring, 1)."""
    cases = {name: prepare_case(name, periods=config.sweep_periods, mu=GOAL_MU) for name in PRESETS}
    keys = [(name, mu) for name in PRESETS for mu in config.mus]
    jobs = [_job(cases[name], MujocoOptions(mu=mu), cases[name].t_end) for name, mu in keys]
    runs = dict(zip(keys, run_batch(jobs, threads=threads)))
    sweeps = []
    for name in PRESETS:
        prepared, reference = cases[name], references[name]
        study = study_of(prepared)
        signals = study.measured
        points = []
        for mu in config.mus:
            run = runs[(name, mu)]
            grid = _grid(run, prepared.t_end)
            on_grid = reference.evaluate(grid)
            signal_errors = _relative(run.evaluate(grid), on_grid, signals)
            predicted = math.nan if study.law is None else study.law.predicted_error(prepared, reference, on_grid, mu)
            points.append(MassPoint(mu, run.h, run.steps, max(signal_errors.values()), signal_errors, predicted))
        slope, coefficient = _fit(config.mus, [p.error for p in points])
        predicted_slope = (
            _fit(config.mus, [p.predicted for p in points])[0] if not math.isnan(points[0].predicted) else math.nan
        )
        sweeps.append(
            MassSweep(name, study.name, config.sweep_periods, tuple(points), slope, coefficient, predicted_slope)
        )
    return tuple(sweeps)


def step_sweep(config: TinyMassConfig, reference: Solution, *, threads: int = 1) -> StepSweep:
    """The timestep error against h per integrator (module docstring, 2)."""
    name, mu = config.step_preset, config.step_mu
    cases = {i: prepare_case(name, periods=config.sweep_periods, mu=mu, integrator=i) for i in Integrator}
    limits = {i: cases[i].timestep.limit for i in Integrator}
    t_end = cases[Integrator.RK4].t_end
    signals = study_of(cases[Integrator.RK4]).measured
    fine_h = FINE_FRACTION * min(config.fractions) * limits[Integrator.RK4]
    keys = [(i, f) for i in Integrator for f in (*config.fractions, config.beyond)]
    jobs = [_job(cases[Integrator.RK4], MujocoOptions(mu=mu, dt=fine_h), t_end)]
    jobs += [
        _job(cases[i], MujocoOptions(mu=mu, integrator=i, dt=f * limits[i]), t_end, skip_checks=f > 1.0)
        for i, f in keys
    ]
    fine, *runs = run_batch(jobs, threads=threads)
    grid = _grid(fine, t_end)
    on_grid, fine_on_grid = reference.evaluate(grid), fine.evaluate(grid)
    modelling = max(_relative(fine_on_grid, on_grid, signals).values())
    amplitudes = {s: float(np.max(np.abs(on_grid[s]))) for s in signals}
    points = []
    for (integrator, fraction), run in zip(keys, runs):
        if run.diverged_at is not None:
            error = total = math.nan
        else:
            values = run.evaluate(grid)
            steps = max_abs_difference(values, fine_on_grid, signals)
            error = max(steps[s] / amplitudes[s] for s in signals)
            total = max(_relative(values, on_grid, signals).values())
        points.append(StepPoint(integrator.value, fraction, run.h, run.steps, error, total, run.diverged_at))
    orders = {}
    for integrator in Integrator:
        pair = [p for p in points if p.integrator == integrator.value and p.fraction in ORDER_FRACTIONS]
        finite = all(math.isfinite(p.error) and p.error > 0.0 for p in pair)
        orders[integrator.value] = _fit([p.h for p in pair], [p.error for p in pair])[0] if finite else math.nan
    return StepSweep(
        preset=name,
        mu=mu,
        periods=config.sweep_periods,
        limits={i.value: limits[i] for i in Integrator},
        orders=orders,
        fine_h=fine_h,
        modelling_error=modelling,
        points=tuple(points),
    )


def _sources(prepared: Prepared, runs: Sequence[MujocoSolution], time_scale: float) -> list[Solution]:
    """MuJoCo at mu and its corrections, from the runs at mu, mu/2, mu/4."""
    sources: list[Solution] = [
        runs[0],
        CombinedSolution(RICHARDSON2, tuple(runs[:2]), richardson_weights(2)),
        CombinedSolution(RICHARDSON3, tuple(runs), richardson_weights(3)),
    ]
    law = study_of(prepared).law
    if law is not None:
        sources += law.corrections(prepared, runs[0], time_scale)
    return sources


def corrections(
    references: Mapping[str, Solution], *, presets: Sequence[str] = PRESETS, threads: int = 1
) -> tuple[Correction, ...]:
    """Corrected MuJoCo at every preset over `GOAL_PERIODS` at `GOAL_MU` (module docstring, 3)."""
    mu = GOAL_MU
    masses = (mu, mu / 2.0, mu / 4.0)
    cases = {name: prepare_case(name, periods=GOAL_PERIODS, mu=mu) for name in presets}
    scales, ends, steps, jobs = {}, {}, {}, []
    for name in presets:
        prepared = cases[name]
        scales[name] = math.nan
        ends[name] = prepared.t_end
        law = study_of(prepared).law
        if law is not None:
            scales[name] = law.time_scale(prepared, mu)
            # The corrected clocks read the run up to t_end T_mu/T; one more factor is the margin.
            ends[name] = prepared.t_end * scales[name] ** 2
        steps[name] = _job(prepared, MujocoOptions(mu=masses[-1]), ends[name]).h
        for h in (steps[name], steps[name] / 2.0):
            jobs += [_job(prepared, MujocoOptions(mu=m, dt=h), ends[name]) for m in masses]
    runs = run_batch(jobs, threads=threads)
    results = []
    for index, name in enumerate(presets):
        prepared, reference = cases[name], references[name]
        system = runner_of(prepared).system
        signals = study_of(prepared).measured
        compared = tuple(dict.fromkeys((*system.signals, *signals)))
        coarse, fine = runs[6 * index : 6 * index + 3], runs[6 * index + 3 : 6 * index + 6]
        sources = _sources(prepared, coarse, scales[name])
        halved = _sources(prepared, fine, scales[name])
        grid = _grid(coarse[0], prepared.t_end)
        on_grid = reference.evaluate(grid)
        amplitudes = {s: float(np.max(np.abs(on_grid[s]))) for s in signals}
        unit = _period_unit(prepared)
        trajectories, differences = {"reference": on_grid}, {}
        signal_errors, first_period, timestep = {}, {}, {}
        for source, other in zip(sources, halved):
            values = trajectories[source.source] = source.evaluate(grid)
            differences[source.source] = difference(values, on_grid, compared)
            errors = max_abs_difference(values, on_grid, signals)
            early = max_abs_difference(values, on_grid, signals, t_max=unit)
            signal_errors[source.source] = {s: errors[s] / amplitudes[s] for s in signals}
            first_period[source.source] = max(early[s] / amplitudes[s] for s in signals)
            change = max_abs_difference(values, other.evaluate(grid), signals)
            timestep[source.source] = max(change[s] / amplitudes[s] for s in signals)
        # A run only to reuse its display grid; no source metric of it is read.
        run = Run(
            system=system.name,
            prepared=prepared,
            solutions={"reference": reference, **{s.source: s for s in sources}},
            comparison=Comparison(grid=grid, trajectories=trajectories, errors=differences, metrics={}, signals=compared),
            flags=(),
            details=None,
            wall_seconds=sum(r.wall_seconds for r in (*coarse, *fine)),
        )
        results.append(
            Correction(
                preset=name,
                system=system.name,
                mu=mu,
                periods=GOAL_PERIODS,
                h=steps[name],
                h_omega_j=tuple(r.h * r.omega_j_max for r in coarse),
                steps=coarse[-1].steps,
                time_scale=scales[name],
                errors={s: max(e.values()) for s, e in signal_errors.items()},
                signal_errors=signal_errors,
                first_period_errors=first_period,
                timestep_errors=timestep,
                display=run.display(compared),
                rest_lengths=tuple(prepared.scaled.case.params.rest_lengths),
            )
        )
    return tuple(results)


def tiny_mass_study(
    config: TinyMassConfig, *, executor: concurrent.futures.Executor | None = None, threads: int = 1
) -> TinyMassStudy:
    """The three studies; references on ``executor``, MuJoCo batches on ``threads`` threads."""
    wall = {}
    started = time.perf_counter()
    references = dict(
        zip(PRESETS, sweep(solve_case_reference, PRESETS, executor=executor, label="tiny-mass references"))
    )
    wall["references"] = time.perf_counter() - started
    started = time.perf_counter()
    found = corrections(references, threads=threads)
    wall["corrections"] = time.perf_counter() - started
    started = time.perf_counter()
    mass = mass_sweeps(config, references, threads=threads)
    wall["mass_sweeps"] = time.perf_counter() - started
    started = time.perf_counter()
    steps = step_sweep(config, references[config.step_preset], threads=threads)
    wall["step_sweep"] = time.perf_counter() - started
    return TinyMassStudy(mass=mass, steps=steps, corrections=found, wall_seconds=wall)
