"""The spring pendulum's part of the studies: its registration in the studies layer (an entry
point of group ``harness.studies``, `harness.studies.registry`). It has no first-order law of
the junction's error yet: advice fits one through probe runs (`PENDULUM_PROBES`)."""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import numpy as np

from harness.compare.comparison import compare
from harness.core.springs import junction_frequency
from harness.runs.pendulum import PreparedPendulum
from harness.solvers.mujoco.eliminated import simulate_pendulum_eliminated
from harness.solvers.mujoco.engine import StepJob
from harness.solvers.mujoco.options import Integrator, MujocoOptions
from harness.solvers.mujoco.pendulum import pendulum_job
from harness.solvers.reference.pendulum import PendulumReferenceSolution, solve_pendulum_reference
from harness.studies.advise import PENDULUM_PROBES, Motion
from harness.studies.registry import SystemStudy
from harness.systems.pendulum.equations import turning_point as pendulum_turning_point
from harness.systems.pendulum.system import PENDULUM


def motion(prepared: PreparedPendulum) -> Motion:
    """The pendulum's `Motion` (solves its reference)."""
    t_end = prepared.t_end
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
        junction=len(params.chain.springs) > 1,
        simulate=lambda options: pendulum_job(prepared.scaled.physical, state=state, t_end=t_end, options=options).run(),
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


def modelling(prepared: PreparedPendulum, motion: Motion) -> tuple[Callable[[float], float], str, float]:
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
    # The fit has its mu^2 term: no remainder is held back.
    return (lambda mu: k0 * mu + k1 * mu * mu), f"two RK4 runs: {probes}", 0.0



def reference(prepared: PreparedPendulum) -> PendulumReferenceSolution:
    """The reference from the bob's state to ``prepared.t_end``."""
    return solve_pendulum_reference(prepared.params, prepared.state, t_end=prepared.t_end)


def job(prepared: PreparedPendulum, options: MujocoOptions, t_end: float, *, skip_checks: bool = False) -> StepJob:
    """The MuJoCo run of the case from the bob's state under ``options``, to ``t_end``."""
    return pendulum_job(prepared.scaled.physical, state=prepared.state, t_end=t_end, options=options, skip_checks=skip_checks)


#: The pendulum's registration in the studies layer (an entry point of group ``harness.studies``).
STUDY = SystemStudy(
    name=PENDULUM.name,
    # The stretch z = z1 + z2 and the swing phi.
    measured=("z", "phi"),
    reference=reference,
    job=job,
    motion=motion,
    modelling=modelling,
)
