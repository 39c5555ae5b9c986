"""The oscillator's part of the studies: its registration in the studies layer (an entry point
of group ``harness.studies``, `harness.studies.registry`)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np

from harness.compare.comparison import compare
from harness.core.trajectory import Solution, Trajectory
from harness.runs.oscillator import PreparedOscillator, predicted_junction_inertia_error, signals_of
from harness.solvers.mujoco.eliminated import simulate_eliminated
from harness.solvers.mujoco.engine import MujocoSolution, StepJob
from harness.solvers.mujoco.options import MujocoOptions, fastest_frequency
from harness.solvers.mujoco.oscillator import oscillator_job
from harness.solvers.reference.oscillator import ReferenceSolution, solve_reference
from harness.studies.advise import LAW_REMAINDER, Motion
from harness.studies.registry import JunctionLaw, SystemStudy
from harness.studies.tiny_mass import rescaled, warped
from harness.systems.oscillator import exact
from harness.systems.oscillator.system import OSCILLATOR

#: Points per exact period of the grid on which the law's x error is maximised: the error
#: peaks where |v| does, and this grid misses the peak by (pi / 2000)^2 / 2 ~ 1e-6 relative.
_LAW_GRID_PER_PERIOD = 2000


def motion(prepared: PreparedOscillator) -> Motion:
    """The oscillator's `Motion` (solves its reference)."""
    t_end = prepared.t_end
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
        junction=len(chain.springs) > 1,
        simulate=lambda options: oscillator_job(
            prepared.scaled.physical, x0=state.z0, v0=state.v0, t_end=t_end, options=options, turning=turning
        ).run(),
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


def _law(prepared: PreparedOscillator, motion: Motion) -> Callable[[float], float]:
    """mu -> the first-order law's max x error at mu, relative to the amplitude."""
    grid = np.linspace(0.0, prepared.t_end, math.ceil(_LAW_GRID_PER_PERIOD * motion.periods) + 1)

    def law(mu: float) -> float:
        scale = exact.junction_inertia_time_scale(prepared.chain, prepared.turning, mu=mu)
        return predicted_junction_inertia_error(motion.reference, grid, scale) / prepared.turning.x

    return law



def modelling(prepared: PreparedOscillator, motion: Motion) -> tuple[Callable[[float], float], str, float]:
    """The first-order law T_mu / T, with its O(mu) remainder `LAW_REMAINDER`."""
    return _law(prepared, motion), "the first-order law T_mu / T", LAW_REMAINDER


def reference(prepared: PreparedOscillator) -> ReferenceSolution:
    """The reference from the body's state to ``prepared.t_end``."""
    state = prepared.state
    return solve_reference(prepared.chain, x0=state.z0, v0=state.v0, t_end=prepared.t_end)


def job(prepared: PreparedOscillator, options: MujocoOptions, t_end: float, *, skip_checks: bool = False) -> StepJob:
    """The MuJoCo run of the case from the body's state under ``options``, to ``t_end``."""
    state = prepared.state
    return oscillator_job(
        prepared.scaled.physical, x0=state.z0, v0=state.v0, t_end=t_end, options=options, skip_checks=skip_checks
    )


def _time_scale(prepared: PreparedOscillator, mu: float) -> float:
    return exact.junction_inertia_time_scale(prepared.chain, prepared.turning, mu=mu)


def _predicted_error(prepared: PreparedOscillator, reference: Solution, on_grid: Trajectory, mu: float) -> float:
    """The law's max x error on the grid of ``on_grid`` (the reference there), over the amplitude."""
    amplitude = float(np.max(np.abs(on_grid["x"])))
    return predicted_junction_inertia_error(reference, on_grid.t, _time_scale(prepared, mu)) / amplitude


def _corrections(prepared: PreparedOscillator, run: MujocoSolution, time_scale: float) -> list[Solution]:
    return [rescaled(run, time_scale), warped(run, prepared.chain)]


#: The oscillator's registration in the studies layer (an entry point of group ``harness.studies``).
STUDY = SystemStudy(
    name=OSCILLATOR.name,
    # The body's x.
    measured=("x",),
    reference=reference,
    job=job,
    motion=motion,
    modelling=modelling,
    law=JunctionLaw(time_scale=_time_scale, predicted_error=_predicted_error, corrections=_corrections),
)
