"""The oscillator in MuJoCo: model from `harness/models/oscillator.xml` edited through MjSpec,
a run started on the slow manifold, and the result as a dimensionless `Solution`.

The model is built in physical units from `PhysicalOscillatorParams`; inputs and outputs are
dimensionless (tau = omega t, z = Z / L). The massless junction of the theory is a body of
mass mu m, which adds a fast mode of frequency omega_j ~ sqrt((k1 + k2) / (mu m)); the
timestep is set from it and the run starts on the slow manifold so that mode is barely excited.
"""

from __future__ import annotations

import mujoco
import numpy as np

from harness.core.springs import TurningPoint
from harness.core.trajectory import Trajectory
from harness.core.validation import require_finite
from harness.solvers.mujoco.engine import (
    DIVERGENCE_FACTOR,
    MujocoSolution,
    configure,
    fast_cycles_steps,
    require_end,
    model_path,
    run_steps,
    scale_visuals,
    set_mass,
    set_spring,
    solution_of_run,
)
from harness.solvers.mujoco.options import MujocoOptions, SlowStart, Timestep, choose_timestep
from harness.systems.oscillator.equations import OscillatorManifold, energy
from harness.systems.oscillator.exact import turning_point
from harness.systems.oscillator.params import PhysicalOscillatorParams


def build_model(physical: PhysicalOscillatorParams, options: MujocoOptions, h: float) -> mujoco.MjModel:
    """Compile `harness/models/oscillator.xml` for these parameters and a timestep h (tau units).

    The XML is drawn for L = 1; every geom and site is scaled by L.
    """
    scales = physical.scales
    length = scales.length
    spec = mujoco.MjSpec.from_file(str(model_path("oscillator.xml")))
    configure(spec, options, h, scales.omega)
    scale_visuals(spec, length)
    junction, body = spec.body("junction"), spec.body("body")
    junction.pos = [physical.L10, 0.0, 0.0]
    body.pos = [physical.L20, 0.0, 0.0]
    for frame, mass in ((junction, options.mu * physical.m), (body, physical.m)):
        # Slides never rotate a body; the inertia only has to be positive.
        set_mass(frame, mass, mass * (0.05 * length) ** 2)
    for name, k, cubic in (("z1", physical.k1, physical.Lambda1), ("z2", physical.k2, physical.Lambda2)):
        set_spring(spec.joint(name), k, k * cubic, 0.0, options.stiffness)
    return spec.compile()


def simulate_oscillator(
    physical: PhysicalOscillatorParams,
    *,
    x0: float,
    v0: float,
    t_end: float,
    options: MujocoOptions,
    turning: TurningPoint | None = None,
    timestep: Timestep | None = None,
    skip_checks: bool = False,
) -> MujocoSolution:
    """Run the oscillator in MuJoCo from the body state (x0, v0) to tau = t_end.

    Parameters
    ----------
    physical : PhysicalOscillatorParams
        The system, SI units.
    x0, v0 : float
        Body displacement and velocity at tau = 0, dimensionless; the junction starts on the
        slow manifold (`SlowStart`).
    t_end : float
        End time, tau units.
    options : MujocoOptions
    turning, timestep : optional
        The motion's turning point and the step chosen for it, when the caller has them
        already (a prepared run); computed here otherwise.
    skip_checks : bool
        Accept a ``dt`` over the stability limit (to show that divergence is detected).

    Returns
    -------
    MujocoSolution

    Raises
    ------
    ParameterError
        x0 or v0 not finite.
    OptionError
        t_end not positive, or dt above the stability limit.
    """
    x0, v0 = require_finite("x0", x0), require_finite("v0", v0)
    t_end = require_end(t_end)
    params = physical.to_dimensionless()
    manifold = OscillatorManifold(params, options.mu)
    chain = manifold.chain
    if turning is None:
        turning = turning_point(chain, x0=x0, v0=v0)
    if timestep is None:
        timestep = choose_timestep(chain, turning, options, skip_checks=skip_checks)
    h, omega_j = timestep.h, timestep.omega_j_max
    z1, z1_rate = manifold.start(x0, v0, correct=options.slow_start is SlowStart.FIRST_ORDER)

    model = build_model(physical, options, h)
    length, omega = physical.scales.length, physical.scales.omega
    qpos0 = length * np.array([z1, x0 - z1])
    qvel0 = length * omega * np.array([z1_rate, v0 - z1_rate])
    bound = np.full(2, DIVERGENCE_FACTOR * max(turning.x, 1e-12) * length)
    run = run_steps(model, qpos0, qvel0, t_end=t_end, h=h, omega=omega, bound=bound, stiffness=options.stiffness)

    tau = run.times * omega
    z = run.qpos / length
    rate = run.qvel / (length * omega)
    x, v = z[:, 0] + z[:, 1], rate[:, 0] + rate[:, 1]
    samples = Trajectory(
        "mujoco",
        tau,
        {
            "z1": z[:, 0],
            "z2": z[:, 1],
            "x": x,
            "v": v,
            "energy": energy(chain, (z[:, 0], z[:, 1]), v, mu=options.mu, junction_rate=rate[:, 0]),
        },
    )
    # The body obeys x'' = -F2 / m exactly: the junction mass does not enter its equation.
    c2, spring2 = chain.stiffnesses[1], chain.springs[1]
    rates = {"z1": rate[:, 0], "z2": rate[:, 1], "x": v, "v": -c2 * spring2.force(z[:, 1])}

    fast = fast_cycles_steps(run.steps, omega_j, h)
    fast_mode = max(abs(z[i, 0] - manifold.z1(x[i], v[i])) for i in range(fast + 1))
    return solution_of_run(
        run, samples=samples, rates=rates, t_end=t_end, timestep=timestep, options=options, fast_mode=fast_mode
    )
