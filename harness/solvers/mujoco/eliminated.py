"""The oscillator and the pendulum in MuJoCo with the junction eliminated: the balance solved in the callback.

The tiny-mass model (`harness.solvers.mujoco.oscillator`) gives the junction a mass mu m, which
costs a modelling error K mu in x and a fast mode omega_j ~ mu^(-1/2) that sets the timestep.
Here the junction has no degree of freedom: the body slides on one joint ``x`` whose passive
force is -F(x), F the force both springs carry once the massless junction balances them
(`harness.solvers.mujoco.callback.chain_split`, solved to round-off at every call). The model is
then exactly the massless DAE (5)-(6) written as x'' = -F(x), with no fast mode, so the timestep
follows from the slow motion alone.

The pendulum's model (`models/pendulum_eliminated.xml`) is the rod's hinge ``phi`` and
the bob's slide ``z`` on it, the callback giving -F at the total elongation z1r + z2r + z: the
massless equations (34)-(36), but for the rod's and the bob's own rotational inertia i_h ~ 1e-12
(MuJoCo needs it positive), which the energy and the Hermite rates count exactly.

Timestep rule
-------------
h = T / N, with N steps per exact period T. RK4 on a linear oscillator lags in phase by
theta^5 / 120 per step, theta = h omega = 2 pi / N, so after n periods the x error is about

    e / A = C n / N^4,    C = (2 pi)^5 / 120 = 81.6,

and `steps_per_period` takes the least N with C n / N^4 <= target. The cubic springs stiffen
the motion near the turning points, so the measured C is a little larger; the rule uses the
measured value (`STEP_ERROR`, with the first-order Euler law beside it).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import mujoco
import numpy as np

from harness.core.errors import OptionError
from harness.core.springs import SeriesChain, TurningPoint
from harness.core.trajectory import Trajectory
from harness.core.validation import require_finite
from harness.solvers.mujoco import callback
from harness.solvers.mujoco.engine import (
    SteppedSolution,
    StepRun,
    DIVERGENCE_FACTOR,
    configure,
    model_path,
    require_end,
    run_steps,
    scale_visuals,
    set_mass,
)
from harness.solvers.mujoco.options import STABILITY_LIMIT, Integrator, MujocoOptions, Stiffness
from harness.systems.oscillator.equations import energy
from harness.systems.oscillator.exact import turning_point
from harness.systems.oscillator.params import PhysicalOscillatorParams
from harness.systems.pendulum import equations as pendulum_equations
from harness.systems.pendulum.params import PendulumState, PhysicalPendulumParams

SOURCE = "mujoco_eliminated"


@dataclasses.dataclass(frozen=True)
class StepErrorLaw:
    """The slow motion's timestep error, e / A = coefficient * periods**growth / N**order.

    N = T / h steps per exact period T, over ``periods`` periods; A the amplitude. The junction
    does not enter it: the tiny-mass model's slow motion shows the same timestep error.
    """

    coefficient: float
    order: int
    growth: float

    def error(self, *, steps_per_period: float, periods: float) -> float:
        """e / A at N = ``steps_per_period``."""
        return self.coefficient * periods**self.growth / steps_per_period**self.order

    def steps_per_period(self, *, target: float, periods: float) -> float:
        """The N (not rounded) at which ``error`` equals ``target``."""
        return (self.coefficient * periods**self.growth / target) ** (1.0 / self.order)


#: Timestep error of each integrator (module docstring), measured against the reference over 10
#: periods (max |x error| / A):
#:
#: - RK4 lags in phase, so its error grows with the run: linear theory C = (2 pi)^5 / 120 = 81.6;
#:   measured at N = 100 ... 800, fig2a 111 ... 97, fig2b 129 ... 108 (it grows at coarser steps,
#:   fig2b 153 at N = 50); the law takes the largest for N >= 100, rounded up.
#: - Semi-implicit Euler (MuJoCo's Euler, and implicitfast, which treats no callback force
#:   implicitly) samples x half a step out of phase, e / A = pi / N, not growing: measured
#:   N e = 3.21 ... 3.09 at N = 1000 ... 8000 on both presets, the same over the first period;
#:   the law takes 3.3.
STEP_ERROR = {
    Integrator.RK4: StepErrorLaw(130.0, 4, 1.0),
    Integrator.EULER: StepErrorLaw(3.3, 1, 0.0),
    Integrator.IMPLICITFAST: StepErrorLaw(3.3, 1, 0.0),
}

#: The default accuracy target of the timestep rule, max |x error| / amplitude over the run:
#: about 100 times the reference's own error (DOP853 at rtol 1e-12), so a comparison sees the
#: MuJoCo step, not the reference; RK4 takes N = 1068 steps per period over 10 periods.
DEFAULT_TARGET = 1e-9


def steps_per_period(*, target: float, periods: float, integrator: Integrator = Integrator.RK4) -> int:
    """The least N whose `STEP_ERROR` is at most ``target`` over ``periods`` periods.

    Raises
    ------
    OptionError
        ``target`` not in (0, 1) or ``periods`` not > 0.
    """
    target = require_finite("target", target, OptionError)
    if not 0.0 < target < 1.0:
        raise OptionError(f"target must be in (0, 1) (x error / amplitude), got {target!r}")
    periods = require_finite("periods", periods, OptionError)
    if periods <= 0.0:
        raise OptionError(f"periods must be > 0, got {periods!r}")
    return math.ceil(STEP_ERROR[integrator].steps_per_period(target=target, periods=periods) - 1e-9)


def stiffest_frequency(chain: SeriesChain, turning: TurningPoint) -> float:
    """sqrt(dF/dx) at the turning point, where the chain is stiffest (1/tau units)."""
    return 1.0 / math.sqrt(chain.compliance(turning.elongations))


@dataclasses.dataclass(frozen=True)
class EliminatedSolution(SteppedSolution):
    """A run of the eliminated-junction model (`SteppedSolution`, ``source``
    "mujoco_eliminated"): its ``samples`` hold the system's signals, z1 and z2 the balance split
    (`SeriesChain.split`) — oscillator z1, z2, x, v; pendulum z1, z2, z, phi, v, omega — and the
    energy; its ``stability_limit`` is the integrator's over `stiffest_frequency`."""

    @classmethod
    def of_run(
        cls, run: StepRun, samples: Trajectory, rates: Mapping[str, np.ndarray], *, t_end: float, h: float,
        limit: float, integrator: Integrator,
    ) -> EliminatedSolution:
        """The solution of a stepped run whose samples and rates are already dimensionless."""
        return cls(
            source=SOURCE,
            t_end=min(t_end, float(samples.t[-1])),
            samples=samples,
            rates=rates,
            h=h,
            stability_limit=limit,
            integrator=integrator,
            steps=run.steps,
            diverged_at=run.diverged_at,
            wall_seconds=run.wall_seconds,
        )



def build_model(physical: PhysicalOscillatorParams, h: float, integrator: Integrator = Integrator.RK4) -> mujoco.MjModel:
    """Compile `models/oscillator_eliminated.xml` for these parameters and step h (tau units)."""
    scales = physical.scales
    length = scales.length
    spec = mujoco.MjSpec.from_file(str(model_path("oscillator_eliminated.xml")))
    configure(spec, MujocoOptions(integrator=integrator), h, scales.omega)
    scale_visuals(spec, length)
    body = spec.body("body")
    body.pos = [length, 0.0, 0.0]
    set_mass(body, physical.m, physical.m * (0.05 * length) ** 2)
    k1, k2 = physical.k1, physical.k2
    # Slot 0 of mjData.userdata keeps the last balance for the next call's warm start.
    spec.joint("x").userdata = [callback.CHAIN_TAG, k1, k1 * physical.Lambda1, k2, k2 * physical.Lambda2, 0.0, 0.0]
    return spec.compile()


def simulate_eliminated(
    physical: PhysicalOscillatorParams,
    *,
    x0: float,
    v0: float,
    t_end: float,
    h: float,
    integrator: Integrator = Integrator.RK4,
    turning: TurningPoint | None = None,
) -> EliminatedSolution:
    """Run the eliminated-junction oscillator from (x0, v0) to tau = t_end with step h.

    Parameters
    ----------
    physical : PhysicalOscillatorParams
    x0, v0 : float
        Body displacement and velocity at tau = 0, dimensionless; no junction state to place.
    t_end, h : float
        End time and timestep, tau units (h from `steps_per_period`, e.g. period / N).
    integrator : Integrator
    turning : TurningPoint, optional
        The motion's turning point, if the caller has it.

    Raises
    ------
    ParameterError
        x0 or v0 not finite.
    OptionError
        t_end or h not positive, or h over the integrator's stability limit.
    """
    x0, v0 = require_finite("x0", x0), require_finite("v0", v0)
    t_end = require_end(t_end)
    h = require_finite("h", h, OptionError)
    chain = physical.to_dimensionless().chain
    if turning is None:
        turning = turning_point(chain, x0=x0, v0=v0)
    limit = STABILITY_LIMIT[integrator] / stiffest_frequency(chain, turning)
    if not 0.0 < h <= limit:
        raise OptionError(f"h must be in (0, {limit:.6g}] (tau units: {integrator.value} stability limit), got {h!r}")

    model = build_model(physical, h, integrator)
    length, omega = physical.scales.length, physical.scales.omega
    bound = np.array([DIVERGENCE_FACTOR * max(turning.x, 1e-12) * length])
    run = run_steps(
        model,
        np.array([length * x0]),
        np.array([length * omega * v0]),
        t_end=t_end,
        h=h,
        omega=omega,
        bound=bound,
        stiffness=Stiffness.CALLBACK,
    )
    tau = run.times * omega
    x = run.qpos[:, 0] / length
    v = run.qvel[:, 0] / (length * omega)
    force, z = chain.split(x)
    sensitivities = chain.junction_sensitivities(z)
    samples = Trajectory(SOURCE, tau, {"z1": z[0], "z2": z[1], "x": x, "v": v, "energy": energy(chain, z, v)})
    rates = {"z1": sensitivities[0] * v, "z2": sensitivities[1] * v, "x": v, "v": -force}
    return EliminatedSolution.of_run(run, samples, rates, t_end=t_end, h=h, limit=limit, integrator=integrator)


#: The bodies' own rotational inertia: this fraction of L_s as radius of gyration, but at least
#: the floor in kg m^2 (MuJoCo refuses moving bodies with inertia below mjMINVAL = 1e-15).
_GYRATION = 1e-6
_INERTIA_FLOOR = 1e-13


def build_pendulum_model(
    physical: PhysicalPendulumParams, h: float, integrator: Integrator = Integrator.RK4
) -> tuple[mujoco.MjModel, float]:
    """(model, i_h): `models/pendulum_eliminated.xml` compiled for these parameters and
    step h (tau units), and the bodies' inertia about the hinge in units of m L_s^2.

    The rod's mass (that of the bob; it sits on the hinge axis, so only its inertia counts)
    and both inertias are explicit.
    """
    scales = physical.scales
    length, m = scales.length, physical.m
    z1r, z2r = physical.static_elongations
    spec = mujoco.MjSpec.from_file(str(model_path("pendulum_eliminated.xml")))
    configure(spec, MujocoOptions(integrator=integrator), h, scales.omega)
    spec.option.gravity = [0.0, 0.0, -physical.g]
    scale_visuals(spec, length)
    for tendon in spec.tendons:
        tendon.width = tendon.width * length
    inertia = max(m * (_GYRATION * length) ** 2, _INERTIA_FLOOR)
    rod, bob = spec.body("rod"), spec.body("bob")
    bob.pos = [0.0, 0.0, -length]
    for frame in (rod, bob):
        set_mass(frame, m, inertia)
    spec.joint("phi").userdata = [0.0] * callback.CHAIN_USER_SIZE
    k1, k2 = physical.k1, physical.k2
    spec.joint("z").userdata = [callback.CHAIN_TAG, k1, k1 * physical.Lambda1, k2, k2 * physical.Lambda2, z1r + z2r, 0.0]
    return spec.compile(), 2.0 * inertia / (m * length**2)


def simulate_pendulum_eliminated(
    physical: PhysicalPendulumParams,
    *,
    state: PendulumState,
    t_end: float,
    h: float,
    integrator: Integrator = Integrator.RK4,
) -> EliminatedSolution:
    """Run the eliminated-junction pendulum from the bob's state to tau = t_end with step h.

    Parameters
    ----------
    physical : PhysicalPendulumParams
    state : PendulumState
        z0 (deviation of the chain from static, unit L_s), v0, phi0, omega0 at tau = 0.
    t_end, h : float
        End time and timestep, tau units.
    integrator : Integrator

    Raises
    ------
    OptionError
        t_end or h not positive, or h over the stability limit of the stiffer of the chain's
        stiffest radial motion and the swing.
    """
    if not isinstance(state, PendulumState):
        raise OptionError(f"state must be a PendulumState, got {state!r}")
    t_end = require_end(t_end)
    h = require_finite("h", h, OptionError)
    params = physical.to_dimensionless()
    chain, w2 = params.chain, params.w**2
    # mu only ranks the two candidate turning points by stiffness; any value ranks them alike.
    turning = pendulum_equations.turning_point(params, state, mu=1.0)
    limit = STABILITY_LIMIT[integrator] / max(stiffest_frequency(chain, turning), params.w)
    if not 0.0 < h <= limit:
        raise OptionError(f"h must be in (0, {limit:.6g}] (tau units: {integrator.value} stability limit), got {h!r}")

    model, hinge = build_pendulum_model(physical, h, integrator)
    length, omega = physical.scales.length, physical.scales.omega
    # The slide stays within the deviation bound; the angle may wind freely.
    bound = np.array([np.inf, DIVERGENCE_FACTOR * max(pendulum_equations.deviation_bound(params, turning), 1e-3) * length])
    run = run_steps(
        model,
        np.array([state.phi0, length * state.z0]),
        np.array([omega * state.omega0, length * omega * state.v0]),
        t_end=t_end,
        h=h,
        omega=omega,
        bound=bound,
        stiffness=Stiffness.CALLBACK,
    )
    tau = run.times * omega
    phi, swing = run.qpos[:, 0], run.qvel[:, 0] / omega
    u, v = run.qpos[:, 1] / length, run.qvel[:, 1] / (length * omega)
    statics = params.static_elongations
    force, total = chain.split(sum(statics) + u)
    sensitivities = chain.junction_sensitivities(total)
    radius = 1.0 + u
    model_energy = pendulum_equations.energy(chain, total, radius, v, swing, phi, w2, hinge=hinge)
    samples = Trajectory(
        SOURCE,
        tau,
        {
            "z1": total[0] - statics[0],
            "z2": total[1] - statics[1],
            "z": u,
            "phi": phi,
            "v": v,
            "omega": swing,
            "energy": model_energy,
        },
    )
    rates = {
        "z1": sensitivities[0] * v,
        "z2": sensitivities[1] * v,
        "z": v,
        "phi": swing,
        "v": pendulum_equations.radial_acceleration(radius, swing, phi, force, w2),
        "omega": pendulum_equations.tiny_mass_swing_acceleration(
            radius, v, swing, phi, w2, mu=0.0, junction_radius=0.0, junction_rate=0.0, hinge=hinge
        ),
    }
    return EliminatedSolution.of_run(run, samples, rates, t_end=t_end, h=h, limit=limit, integrator=integrator)
