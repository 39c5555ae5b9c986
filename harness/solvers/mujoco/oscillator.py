"""The oscillator in MuJoCo: N springs in series, built from `models/oscillator.xml`
through MjSpec, a run started on the slow manifold, and the result as a dimensionless `Solution`.

The model is built in physical units (`MujocoChain`, made from the paper's two cubic springs
`PhysicalOscillatorParams` or from physical springs in series `PhysicalChain`); inputs and
outputs are dimensionless (tau = omega t, z = Z / L).
The XML draws the wall, one junction and the body; `build_model` rebuilds that chain with N
springs: N - 1 junctions drawn like the drawn one, each a body of mass mu m on a slide nested
in the previous one, then the body of mass m. Joint i (``z1`` ... ``zN``) is the elongation of
spring i [m], and carries its law (`harness.solvers.mujoco.engine.set_law`). The massless
junctions of the theory add fast modes of frequencies ~ sqrt(k / (mu m)); the timestep is set
from the fastest (`harness.solvers.mujoco.options.choose_timestep`) and the run starts on the
slow manifold (`harness.systems.oscillator.equations.OscillatorManifold`) so that they are
barely excited.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import operator
from collections.abc import Sequence
from typing import Union

import mujoco
import numpy as np

from harness.core.case import Scales
from harness.core.errors import ParameterError
from harness.core.springs import CubicSpring, SeriesChain, SpringLaw, TurningPoint
from harness.core.trajectory import Trajectory
from harness.core.validation import require_finite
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
    set_law,
    set_mass,
    solution_of_run,
)
from harness.solvers.mujoco.options import MujocoOptions, SlowStart, Timestep, choose_timestep
from harness.systems.oscillator.equations import OscillatorManifold, energy
from harness.systems.oscillator.chain import PhysicalChain
from harness.systems.oscillator.exact import turning_point
from harness.systems.oscillator.params import PhysicalOscillatorParams


@dataclasses.dataclass(frozen=True)
class JointSpring:
    """One spring of a `MujocoChain`, SI: it pulls with k unit f(Z / unit) at elongation Z [m].

    Attributes
    ----------
    k : float
        Stiffness scale [N/m] (the stiffness at rest when f'(0) = 1).
    law : SpringLaw
        f, dimensionless, in the length unit ``unit``.
    unit : float
        The length [m] the law is written in.
    rest_length : float
        Natural length [m]; only the geometry (3D view) sees it.
    """

    k: float
    law: SpringLaw
    unit: float
    rest_length: float

    def __post_init__(self) -> None:
        for name in ("k", "unit", "rest_length"):
            value = require_finite(name, getattr(self, name))
            if value <= 0.0:
                raise ParameterError(f"spring {name} must be > 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        if not isinstance(self.law, SpringLaw):
            raise ParameterError(f"spring law must be a SpringLaw, got {self.law!r}")


@dataclasses.dataclass(frozen=True)
class MujocoChain:
    """N >= 1 springs in series between a wall and a body, as the MuJoCo oscillator is built from them.

    Attributes
    ----------
    springs : tuple of JointSpring
        Wall side first, SI.
    scales : Scales
        m (the body's mass), L and k_e of the dimensionless form.
    chain : SeriesChain
        The same springs dimensionless, c_i = k_i / k_e and laws in L: what the run computes
        with (turning point, timestep, slow manifold, energy).
    """

    springs: tuple[JointSpring, ...]
    scales: Scales
    chain: SeriesChain

    def __post_init__(self) -> None:
        object.__setattr__(self, "springs", tuple(self.springs))
        if not self.springs or len(self.springs) != len(self.chain.springs):
            raise ParameterError(
                f"a chain needs one JointSpring per dimensionless spring (at least one), got {len(self.springs)} "
                f"for {len(self.chain.springs)}"
            )

    @classmethod
    def of_oscillator(cls, physical: PhysicalOscillatorParams) -> MujocoChain:
        """The paper's two cubic springs. Their laws are written in metres (unit 1 m, alpha = Lambda_i
        [1/m^2]), so k_i Lambda_i reaches the model as the same float as in the two-spring model."""
        params = physical.to_dimensionless()
        springs = (
            JointSpring(physical.k1, CubicSpring(physical.Lambda1), 1.0, physical.L10),
            JointSpring(physical.k2, CubicSpring(physical.Lambda2), 1.0, physical.L20),
        )
        return cls(springs, physical.scales, params.chain)

    @classmethod
    def of_chain(cls, chain: SeriesChain, *, scales: Scales, rest_fractions: Sequence[float]) -> MujocoChain:
        """A dimensionless chain (c_i in units of k_e, laws in L) in the units of ``scales``:
        k_i = c_i k_e, the laws in the unit L, rest lengths ``rest_fractions`` (units of L)."""
        fractions = tuple(rest_fractions)
        if len(fractions) != len(chain.springs):
            raise ParameterError(
                f"rest_fractions must give one rest length per spring ({len(chain.springs)}), got {len(fractions)}"
            )
        length = scales.length
        springs = tuple(
            JointSpring(c * scales.stiffness, law, length, fraction * length)
            for c, law, fraction in zip(chain.stiffnesses, chain.springs, fractions)
        )
        return cls(springs, scales, chain)

    @classmethod
    def of_physical(cls, physical: PhysicalChain) -> MujocoChain:
        """A chain of physical springs (`harness.systems.oscillator.chain`), through its dimensionless
        form: k_i = c_i k_e, each law f(z) in the unit L = sum L_i0, as F = k L f(Z / L) there."""
        params = physical.to_dimensionless()
        return cls.of_chain(params.chain, scales=physical.scales, rest_fractions=params.rest_lengths)

    def manifold(self, mu: float) -> OscillatorManifold:
        return OscillatorManifold(self.chain, mu)


#: What the MuJoCo oscillator is built from: the paper's two cubic springs, physical springs in
#: series, or a `MujocoChain` as is.
Physical = Union[PhysicalOscillatorParams, PhysicalChain, MujocoChain]


def mujoco_chain(physical: Physical) -> MujocoChain:
    """``physical`` as a `MujocoChain`."""
    if isinstance(physical, MujocoChain):
        return physical
    if isinstance(physical, PhysicalChain):
        return MujocoChain.of_physical(physical)
    if isinstance(physical, PhysicalOscillatorParams):
        return MujocoChain.of_oscillator(physical)
    raise ParameterError(f"the oscillator must be PhysicalOscillatorParams, PhysicalChain or MujocoChain, got {physical!r}")


def _sum(columns):
    """columns[0] + columns[1] + ... (no leading 0: one column comes back bit for bit)."""
    return functools.reduce(operator.add, columns)


def _differences(ends: list[float]) -> list[float]:
    """The springs' elongations (or rates) from the positions y_1 ... y_N of their body-side ends,
    the wall at 0: y_1, y_2 - y_1, ..."""
    return [ends[0], *(b - a for a, b in zip(ends[:-1], ends[1:]))]


def _drawing(body: mujoco.MjsBody) -> tuple[list[dict], list[np.ndarray]]:
    """The geoms (type, size, pos, rgba) and site positions of a body drawn in the XML."""
    geoms = [
        {"type": g.type, "size": np.array(g.size), "pos": np.array(g.pos), "rgba": np.array(g.rgba)} for g in body.geoms
    ]
    return geoms, [np.array(s.pos) for s in body.sites]


def build_model(physical: Physical, options: MujocoOptions, h: float) -> mujoco.MjModel:
    """Compile the oscillator of N springs for these parameters and a timestep h (tau units).

    Bodies ``junction`` (one junction) or ``junction1`` ... (several) and ``body``, joints ``z1``
    ... ``zN``; spring i runs between sites ``spring{i}_...`` at its ends. The XML is drawn for
    L = 1; every geom and site is scaled by L.

    Raises
    ------
    OptionError, ParameterError
        A law the chosen stiffness cannot express (`harness.solvers.mujoco.engine.set_law`).
    """
    system = mujoco_chain(physical)
    scales = system.scales
    length, mass = scales.length, scales.mass
    spec = mujoco.MjSpec.from_file(str(model_path("oscillator.xml")))
    configure(spec, options, h, scales.omega)
    junction_drawing, body_drawing = _drawing(spec.body("junction")), _drawing(spec.body("body"))
    # The drawn chain (junction and body nested in it) is rebuilt below for N springs.
    spec.delete(spec.body("junction"))
    n = len(system.springs)
    parent, user_sizes = spec.worldbody, []
    for i, spring in enumerate(system.springs, start=1):
        last = i == n
        name = "body" if last else ("junction" if n == 2 else f"junction{i}")
        frame = parent.add_body(name=name, pos=[spring.rest_length, 0.0, 0.0])
        joint = frame.add_joint(name=f"z{i}")
        geoms, sites = body_drawing if last else junction_drawing
        for geom in geoms:
            frame.add_geom(name=name, **geom)
        ends = [f"spring{i}_{'body' if last else name}"] + ([] if last else [f"spring{i + 1}_{name}"])
        for site_name, pos in zip(ends, sites):
            frame.add_site(name=site_name, pos=pos)
        body_mass = mass if last else options.mu * mass
        # Slides never rotate a body; the inertia only has to be positive.
        set_mass(frame, body_mass, body_mass * (0.05 * length) ** 2)
        user_sizes.append(set_law(joint, spring.k, spring.law, spring.unit, 0.0, options.stiffness))
        parent = frame
    spec.nuser_jnt = max(user_sizes)
    scale_visuals(spec, length)
    return spec.compile()


def oscillator_job(
    physical: Physical,
    *,
    x0: float,
    v0: float,
    t_end: float,
    options: MujocoOptions,
    turning: TurningPoint | None = None,
    timestep: Timestep | None = None,
    skip_checks: bool = False,
) -> StepJob:
    """The MuJoCo run of the oscillator from the body state (x0, v0) to tau = t_end, ready to step.

    Parameters
    ----------
    physical : PhysicalOscillatorParams, PhysicalChain or MujocoChain
        The system, SI units: the paper's two cubic springs, or any chain of N >= 1 springs.
    x0, v0 : float
        Body displacement and velocity at tau = 0, dimensionless; the junctions start on the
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
    StepJob
        Its ``finish`` gives the `MujocoSolution`: samples z1 ... zN, x, v and energy.

    Raises
    ------
    ParameterError
        x0 or v0 not finite, or the motion beyond a law's monotone range.
    OptionError
        t_end not positive, dt above the stability limit, or a law the stiffness option cannot express.
    """
    x0, v0 = require_finite("x0", x0), require_finite("v0", v0)
    t_end = require_end(t_end)
    system = mujoco_chain(physical)
    manifold = system.manifold(options.mu)
    chain = system.chain
    if turning is None:
        turning = turning_point(chain, x0=x0, v0=v0)
    if timestep is None:
        timestep = choose_timestep(chain, turning, options, skip_checks=skip_checks)
    h = timestep.h
    positions, rates = manifold.start(x0, v0, correct=options.slow_start is SlowStart.FIRST_ORDER)

    model = build_model(system, options, h)
    length, omega = system.scales.length, system.scales.omega
    qpos0 = length * np.array(_differences([*positions, x0]))
    qvel0 = length * omega * np.array(_differences([*rates, v0]))
    bound = np.full(len(chain.springs), DIVERGENCE_FACTOR * max(turning.x, 1e-12) * length)
    finish = functools.partial(
        _solution, system=system, manifold=manifold, t_end=t_end, timestep=timestep, options=options
    )
    return StepJob(model, qpos0, qvel0, t_end, h, omega, bound, options.stiffness, finish)


def _solution(
    run: StepRun,
    *,
    system: MujocoChain,
    manifold: OscillatorManifold,
    t_end: float,
    timestep: Timestep,
    options: MujocoOptions,
) -> MujocoSolution:
    chain = system.chain
    n = len(chain.springs)
    length, omega = system.scales.length, system.scales.omega
    h, omega_j = timestep.h, timestep.omega_j_max
    tau = run.times * omega
    z = run.qpos / length
    rate = run.qvel / (length * omega)
    elongations = [z[:, i] for i in range(n)]
    x, v = _sum(elongations), _sum([rate[:, i] for i in range(n)])
    # Junction k moves with the sum of the elongations on its wall side.
    junction_rates = list(itertools.accumulate(rate[:, i] for i in range(n - 1)))
    signals = {f"z{i + 1}": elongations[i] for i in range(n)}
    samples = Trajectory(
        "mujoco",
        tau,
        {
            **signals,
            "x": x,
            "v": v,
            "energy": energy(chain, tuple(elongations), v, mu=options.mu, junction_rates=junction_rates),
        },
    )
    # The body obeys x'' = -F_N / m exactly: the junction masses do not enter its equation.
    c_last, spring_last = chain.stiffnesses[-1], chain.springs[-1]
    rates = {f"z{i + 1}": rate[:, i] for i in range(n)}
    rates.update({"x": v, "v": -c_last * spring_last.force(z[:, -1])})

    fast_mode = 0.0
    if n > 1:
        fast = fast_cycles_steps(run.steps, omega_j, h) + 1
        # The manifold takes arrays: one vectorised chain split, not one per sample.
        slow = manifold.junctions(x[:fast], v[:fast])
        positions = itertools.accumulate(z[:fast, i] for i in range(n - 1))
        fast_mode = max(float(np.max(np.abs(y - y_slow))) for y, y_slow in zip(positions, slow))
    return solution_of_run(
        run, samples=samples, rates=rates, t_end=t_end, timestep=timestep, options=options, fast_mode=fast_mode
    )
