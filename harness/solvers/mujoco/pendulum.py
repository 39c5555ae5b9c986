"""The spring pendulum (paper Section 3) in MuJoCo: model, slow start, run, dimensionless result.

Units are those of `harness.systems.pendulum.params`: lengths in the static length L_s, tau = omega t
with omega = sqrt(k_e/m), w^2 = g / (L_s omega^2); z_i = (Z_i - Z_ir)/L_s is the deviation of
spring i from its static elongation z_ir = Z_ir/L_s, and c_i = k_i/k_e.

Model (`models/pendulum.xml`, edited through MjSpec): a hinge "phi" (axis y, swing in the x-z
plane, phi from the downward vertical) carries the rod; on it the junction of mass mu m slides
("z1", outward) and on the junction the bob of mass m slides ("z2", outward). qpos = (phi,
L_s z1, L_s z2), so qpos = 0 is the static equilibrium. Radii, unit L_s:

    r   = 1 + z1 + z2               (bob)
    r_j = l1 + z1r + z1             (junction; l1 = L10/L_s)

The slides carry the harness cubic springs, -(k Z + k Lambda Z^3) with the total elongation
Z = qpos + Z_ir (callback z_offset = Z_ir, or native polynomial stiffness with springref =
-Z_ir); the hinge carries none. MuJoCo needs a positive mass and inertia on every moving body,
so the rod has the mass mu m on the hinge axis (no lever arm: it adds nothing) and all three
bodies get the rotational inertia max(mass (1e-6 L_s)^2, 1e-13 kg m^2); their sum, i_h in
units of m L_s^2 (~1e-12), is counted exactly in the energy and the Hermite rates.

Equations of the model (dimensionless; F_i = c_i f_i(z_ir + z_i)):

    bob, along the rod:       r'' - r phi'^2 = w^2 cos phi - F2
    junction, along the rod:  mu (r_j'' - r_j phi'^2) = mu w^2 cos phi + F2 - F1
    hinge:   d/dtau[(r^2 + mu r_j^2 + i_h) phi'] = -w^2 (r + mu r_j) sin phi

At mu = 0 the junction equation is the algebraic balance F1 = F2 = F and the system is the
massless one of the paper (34)-(36): r'' - r phi'^2 - w^2 cos phi + F = 0,
r phi'' + 2 r' phi' + w^2 sin phi = 0.

Slow start (`SlowStart.FIRST_ORDER`)
------------------------------------
The given state is the bob's: u = z1 + z2 = z0, u' = v0, phi0, phi0' = omega0. The junction is
placed on the slow manifold to first order in mu:

1. Balance (mu = 0): split the total elongation s + u (s = z1r + z2r) by F1 = F2, giving
   z1b(u) = Z1(F(s + u)) - z1r, and the radial rate by the stiffness ratio,
   z1b' = r1 u', r1 = dz1/du = g1/(g1 + g2), g_i = 1/(c_i f_i'(Z_i)).
2. Correction: with mu > 0 the junction must accelerate along the rod, so the springs differ
   by the junction's own inertia, gravity and centripetal terms:

       F1 - F2 = mu (w^2 cos phi + r_j phi'^2 - r_j'').

   Shifting the junction by delta at fixed u (z1 -> z1 + delta, z2 -> z2 - delta) changes
   F1 - F2 by K delta, K = c1 f1'(Z1) + c2 f2'(Z2). To first order r_j'' = z1'' is the massless
   value, z1'' = r1 u'' + (dr1/du) u'^2 with u'' = r phi'^2 + w^2 cos phi - F, hence

       delta = mu (w^2 cos phi + r_j phi'^2 - r1 u'' - (dr1/du) u'^2) / K,

   and z1 = z1b + delta, z1' = r1 u' + delta', delta' by a central difference along the
   massless flow (u, u', phi, phi')' = (u', u'', phi', -(2 u' phi' + w^2 sin phi)/r).
   The start then leaves a fast mode of O(mu^2); `SlowStart.BALANCE` (delta = 0) one of O(mu).

`fast_mode_amplitude` is max |z1 - z1_slow| over the first ~20 fast cycles, z1_slow being the
first-order manifold (z1b + delta) at the sampled bob state.

Timestep bound
--------------
`choose_timestep` needs the largest junction frequency, i.e. the largest chain stiffness the
motion reaches: `harness.systems.pendulum.equations.turning_point` bounds it by energy.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from harness.core.errors import OptionError
from harness.core.springs import TurningPoint
from harness.core.trajectory import Trajectory
from harness.solvers.mujoco.engine import (
    DIVERGENCE_FACTOR,
    MujocoSolution,
    StepJob,
    StepRun,
    configure,
    fast_cycles_steps,
    require_end,
    model_path,
    scale_visuals,
    set_mass,
    set_spring,
    solution_of_run,
)
from harness.solvers.mujoco.options import MujocoOptions, SlowStart, Timestep, choose_timestep
from harness.systems.pendulum.equations import (
    PendulumManifold,
    deviation_bound,
    energy,
    radial_acceleration,
    tiny_mass_swing_acceleration,
    turning_point,
)
from harness.systems.pendulum.params import PendulumState, PhysicalPendulumParams

# Rotational inertia of the point bodies: this fraction of L_s as radius of gyration, but at
# least _MIN_INERTIA kg m^2 (MuJoCo refuses moving bodies with inertia below mjMINVAL = 1e-15).
_GYRATION = 1e-6
_MIN_INERTIA = 1e-13


def _inertia(mass: float, length: float) -> float:
    return max(mass * (_GYRATION * length) ** 2, _MIN_INERTIA)


def hinge_inertia(physical: PhysicalPendulumParams, mu: float) -> float:
    """i_h: the three bodies' own inertia about the hinge axis, units of m L_s^2."""
    length, m = physical.scales.length, physical.m
    return sum(_inertia(mass, length) for mass in (mu * m, mu * m, m)) / (m * length**2)


def build_pendulum_model(physical: PhysicalPendulumParams, options: MujocoOptions, h: float) -> mujoco.MjModel:
    """Compile `models/pendulum.xml` for these parameters and a timestep h (tau units).

    The XML is drawn for L_s = 1; geoms, sites, tendon widths, camera and light scale by L_s.
    """
    scales = physical.scales
    length = scales.length
    z1r, z2r = physical.static_elongations
    spec = mujoco.MjSpec.from_file(str(model_path("pendulum.xml")))
    configure(spec, options, h, scales.omega)
    spec.option.gravity = [0.0, 0.0, -physical.g]
    scale_visuals(spec, length)
    for tendon in spec.tendons:
        tendon.width = tendon.width * length
    for item in (*spec.cameras, *spec.lights):
        item.pos = np.asarray(item.pos) * length
    rod, junction, bob = spec.body("rod"), spec.body("junction"), spec.body("bob")
    junction.pos = [0.0, 0.0, -(physical.L10 + z1r)]
    bob.pos = [0.0, 0.0, -(physical.L20 + z2r)]
    for frame, mass in ((rod, options.mu * physical.m), (junction, options.mu * physical.m), (bob, physical.m)):
        set_mass(frame, mass, _inertia(mass, length))
    hinge = spec.joint("phi")
    hinge.stiffness = [0.0, 0.0, 0.0]
    hinge.userdata = [0.0] * 4
    for name, k, cubic, offset in (
        ("z1", physical.k1, physical.Lambda1, z1r),
        ("z2", physical.k2, physical.Lambda2, z2r),
    ):
        set_spring(spec.joint(name), k, k * cubic, offset, options.stiffness)
    return spec.compile()


def pendulum_job(
    physical: PhysicalPendulumParams,
    *,
    state: PendulumState,
    t_end: float,
    options: MujocoOptions,
    turning: TurningPoint | None = None,
    timestep: Timestep | None = None,
    skip_checks: bool = False,
) -> StepJob:
    """The MuJoCo run of the spring pendulum from the bob's state to tau = t_end, ready to step.

    Parameters
    ----------
    physical : PhysicalPendulumParams
        The system, SI units.
    state : PendulumState
        z0 = z1 + z2 (deviation from static, unit L_s), its rate v0, phi0 and omega0 = phi'
        at tau = 0; the junction starts on the slow manifold (`SlowStart`).
    t_end : float
        End time, tau units.
    options : MujocoOptions
    turning, timestep : optional
        The bound of `turning_point` and the step chosen for it, when the caller has them
        already (a prepared run); computed here otherwise.
    skip_checks : bool
        Accept a ``dt`` over the stability limit (to show that divergence is detected).

    Returns
    -------
    StepJob
        Its ``run()`` gives the `MujocoSolution`: ``samples`` with z1, z2, z (= z1 + z2), phi, v
        (= z1' + z2'), omega (= phi') and the energy of the model
        (`harness.systems.pendulum.equations.energy`); Hermite ``evaluate``.

    Raises
    ------
    OptionError
        t_end not positive, or dt above the stability limit.
    """
    if not isinstance(state, PendulumState):
        raise OptionError(f"state must be a PendulumState, got {state!r}")
    t_end = require_end(t_end)
    params = physical.to_dimensionless()
    mu = options.mu
    manifold = PendulumManifold(params, mu)
    chain = manifold.chain
    if turning is None:
        turning = turning_point(params, state, mu=mu)
    if timestep is None:
        timestep = choose_timestep(chain, turning, options, skip_checks=skip_checks)
    h = timestep.h
    z1, z1_rate = manifold.start(state, correct=options.slow_start is SlowStart.FIRST_ORDER)

    model = build_pendulum_model(physical, options, h)
    length, omega = physical.scales.length, physical.scales.omega
    qpos0 = np.array([state.phi0, length * z1, length * (state.z0 - z1)])
    qvel0 = np.array([omega * state.omega0, length * omega * z1_rate, length * omega * (state.v0 - z1_rate)])
    # Slides: a bounded motion stays within the deviation bound; the angle may wind freely.
    slide_bound = DIVERGENCE_FACTOR * max(deviation_bound(params, turning), 1e-3) * length
    bound = np.array([np.inf, slide_bound, slide_bound])
    finish = functools.partial(
        _solution, physical=physical, manifold=manifold, t_end=t_end, timestep=timestep, options=options
    )
    return StepJob(model, qpos0, qvel0, t_end, h, omega, bound, options.stiffness, finish)


def _solution(
    run: StepRun,
    *,
    physical: PhysicalPendulumParams,
    manifold: PendulumManifold,
    t_end: float,
    timestep: Timestep,
    options: MujocoOptions,
) -> MujocoSolution:
    params, chain, mu = manifold.params, manifold.chain, options.mu
    length, omega = physical.scales.length, physical.scales.omega
    h, omega_j = timestep.h, timestep.omega_j_max
    tau = run.times * omega
    phi = run.qpos[:, 0]
    omega_s = run.qvel[:, 0] / omega
    z = run.qpos[:, 1:] / length
    rate = run.qvel[:, 1:] / (length * omega)
    u, v = z[:, 0] + z[:, 1], rate[:, 0] + rate[:, 1]
    w2 = params.w**2
    (z1r, z2r), (l1, _) = params.static_elongations, params.rest_lengths
    r = 1.0 + u
    rj = l1 + z1r + z[:, 0]
    hinge = hinge_inertia(physical, mu)
    total = (z1r + z[:, 0], z2r + z[:, 1])
    model_energy = energy(chain, total, r, v, omega_s, phi, w2, mu=mu, junction_radius=rj, junction_rate=rate[:, 0], hinge=hinge)
    samples = Trajectory(
        "mujoco", tau, {"z1": z[:, 0], "z2": z[:, 1], "z": u, "phi": phi, "v": v, "omega": omega_s, "energy": model_energy}
    )
    # Exact right-hand sides of the model: the bob's radial equation (the rod's constraint
    # force is normal to it) and the hinge's angular momentum balance.
    c2, spring2 = chain.stiffnesses[1], chain.springs[1]
    rates = {
        "z1": rate[:, 0],
        "z2": rate[:, 1],
        "z": v,
        "phi": omega_s,
        "v": radial_acceleration(r, omega_s, phi, c2 * spring2.force(total[1]), w2),
        "omega": tiny_mass_swing_acceleration(
            r, v, omega_s, phi, w2, mu=mu, junction_radius=rj, junction_rate=rate[:, 0], hinge=hinge
        ),
    }

    fast = fast_cycles_steps(run.steps, omega_j, h) + 1
    # The manifold takes arrays: one vectorised chain split, not one per sample.
    fast_mode = np.max(np.abs(z[:fast, 0] - manifold.z1(u[:fast], v[:fast], phi[:fast], omega_s[:fast])))
    return solution_of_run(
        run, samples=samples, rates=rates, t_end=t_end, timestep=timestep, options=options, fast_mode=fast_mode
    )
