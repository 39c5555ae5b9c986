"""The oscillator in MuJoCo: model from `models/oscillator.xml` edited through MjSpec, a run
started on the slow manifold, and the result as a dimensionless `Solution`.

The model is built in physical units from `PhysicalOscillatorParams`; inputs and outputs are
dimensionless (tau = omega t, z = Z / L). The massless junction of the theory is a body of
mass mu m, which adds a fast mode of frequency omega_j ~ sqrt((k1 + k2) / (mu m)); the
timestep is set from it and the run starts on the slow manifold so that mode is barely excited.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import time
from collections.abc import Mapping
from pathlib import Path

import mujoco
import numpy as np
from scipy.interpolate import CubicHermiteSpline

from harness import callback, exact
from harness.errors import OptionError
from harness.mujoco_options import Integrator, MujocoOptions, SlowStart, Stiffness, choose_timestep
from harness.params import OscillatorParams, PhysicalOscillatorParams, require_finite
from harness.springs import SeriesChain
from harness.trajectory import Trajectory

MODEL_PATH = Path(__file__).resolve().parent.parent / "models" / "oscillator.xml"


_MJ_INTEGRATORS = {
    Integrator.RK4: mujoco.mjtIntegrator.mjINT_RK4,
    Integrator.EULER: mujoco.mjtIntegrator.mjINT_EULER,
    Integrator.IMPLICITFAST: mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}

# A run is diverged once |z| exceeds this many amplitudes (a bounded motion stays within one).
_DIVERGENCE_FACTOR = 1e3
# Steps between divergence checks: rare enough to cost nothing, short enough to stop early.
_CHECK_EVERY = 1024
# Fast cycles over which the fast-mode amplitude is measured (RK4 damps it later).
_FAST_CYCLES = 20


@dataclasses.dataclass(frozen=True)
class MujocoSolution:
    """A MuJoCo run, dimensionless, satisfying `harness.trajectory.Solution`.

    Attributes
    ----------
    source : str
        "mujoco".
    t_end : float
        End of the valid interval (the last finite sample if the run diverged).
    samples : Trajectory
        Every step: z1, z2, x, v and the harness-computed energy.
    rates : mapping of str to ndarray
        d/dtau of z1, z2, x, v at the samples (z1', z2', v, x''), for Hermite interpolation.
    h : float
        Timestep, tau units.
    omega_j_max : float
        Junction frequency at the motion's amplitude, 1/tau units.
    stability_limit : float
        Largest stable timestep, tau units.
    integrator : Integrator
    mu : float
    fast_mode_amplitude : float
        max |z1 - z1_slow(x, v)| over the first fast cycles.
    diverged_at : float or None
        tau at which the run blew up, or None.
    steps : int
    wall_seconds : float
        Wall time of the stepping loop.
    """

    source: str
    t_end: float
    samples: Trajectory
    rates: Mapping[str, np.ndarray]
    h: float
    omega_j_max: float
    stability_limit: float
    integrator: Integrator
    mu: float
    fast_mode_amplitude: float
    diverged_at: float | None
    steps: int
    wall_seconds: float

    @functools.cached_property
    def _splines(self) -> dict[str, CubicHermiteSpline]:
        t = self.samples.t
        return {name: CubicHermiteSpline(t, self.samples[name], self.rates[name]) for name in self.rates}

    def evaluate(self, t: np.ndarray) -> Trajectory:
        """Signals z1, z2, x, v (cubic Hermite) and energy (linear) at the times ``t``."""
        t = np.asarray(t, dtype=float)
        signals = {name: spline(t) for name, spline in self._splines.items()}
        signals["energy"] = np.interp(t, self.samples.t, self.samples["energy"])
        return Trajectory(self.source, t, signals)


@dataclasses.dataclass(frozen=True)
class _SlowManifold:
    """The massless chain and its first-order correction for a junction of mass mu."""

    params: OscillatorParams
    mu: float

    @functools.cached_property
    def chain(self) -> SeriesChain:
        return SeriesChain.cubic(self.params.stiffnesses, self.params.alphas)

    def balance(self, x: float) -> tuple[float, float, float]:
        """(z1, r1, dr1/dx) on the massless manifold at x."""
        _, z = self.chain.split(x)
        r = self.chain.junction_sensitivities(z)
        # r1 = g1/(g1+g2), g_i = 1/(c_i f_i'(z_i)), dz_i/dx = r_i.
        parts = list(zip(self.chain.stiffnesses, self.chain.springs, z, r))
        g = [1.0 / (c * s.slope(zi)) for c, s, zi, _ in parts]
        dg = [-s.curvature(zi) * ri / (c * s.slope(zi) ** 2) for c, s, zi, ri in parts]
        dr1 = (dg[0] * g[1] - g[0] * dg[1]) / (g[0] + g[1]) ** 2
        return z[0], r[0], dr1

    def acceleration(self, x: float) -> float:
        """x'' = -(1 + lam) f2(z2) = -F on the manifold."""
        return -self.chain.force_at(x)

    def shift(self, x: float, v: float) -> float:
        """delta: the z1 offset (x fixed) whose force imbalance gives the junction a1 = d2 z1/dtau2."""
        lam = self.params.lam
        z1, r1, dr1 = self.balance(x)
        z2 = x - z1
        a1 = r1 * self.acceleration(x) + dr1 * v * v
        spring1, spring2 = self.chain.springs
        stiffness = spring1.slope(z1) + lam * spring2.slope(z2)
        return -self.mu * lam * a1 / ((1.0 + lam) * stiffness)

    def z1(self, x: float, v: float) -> float:
        """z1 on the slow manifold to first order in mu."""
        return self.balance(x)[0] + self.shift(x, v)

    def start(self, x0: float, v0: float, correct: bool) -> tuple[float, float]:
        """(z1, z1') of the junction at tau = 0."""
        z1, r1, _ = self.balance(x0)
        rate = r1 * v0
        if correct:
            # d(delta)/dtau along the massless flow (x' = v, v' = x''); delta is O(mu), so a
            # central difference with this step is accurate to O(mu eps^2).
            eps = 1e-5
            a0 = self.acceleration(x0)
            rate += (self.shift(x0 + eps * v0, v0 + eps * a0) - self.shift(x0 - eps * v0, v0 - eps * a0)) / (2 * eps)
            z1 += self.shift(x0, v0)
        return z1, rate


def build_model(physical: PhysicalOscillatorParams, options: MujocoOptions, h: float) -> mujoco.MjModel:
    """Compile `models/oscillator.xml` for these parameters and a timestep h (tau units).

    The XML is drawn for L = 1; every geom and site is scaled by L.
    """
    scales = physical.scales
    length = scales.length
    spec = mujoco.MjSpec.from_file(str(MODEL_PATH))
    spec.option.timestep = h / scales.omega
    spec.option.integrator = int(_MJ_INTEGRATORS[options.integrator])
    # Divergence must show as divergence, not as a silent restart from qpos0.
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    for geom in spec.geoms:
        geom.pos = np.asarray(geom.pos) * length
        geom.size = np.asarray(geom.size) * length
    for site in spec.sites:
        site.pos = np.asarray(site.pos) * length
        site.size = np.asarray(site.size) * length
    junction, body = spec.body("junction"), spec.body("body")
    junction.pos = [physical.L10, 0.0, 0.0]
    body.pos = [physical.L20, 0.0, 0.0]
    for frame, mass in ((junction, options.mu * physical.m), (body, physical.m)):
        frame.explicitinertial = True
        frame.mass = mass
        # Slides never rotate a body; the inertia only has to be positive.
        frame.inertia = [mass * (0.05 * length) ** 2] * 3
    for name, k, cubic in (("z1", physical.k1, physical.Lambda1), ("z2", physical.k2, physical.Lambda2)):
        joint = spec.joint(name)
        if options.stiffness is Stiffness.NATIVE_POLYNOMIAL:
            # MuJoCo 4.0.1: force = -(a d + b d^2 + c d^3), d = qpos - springref (springref = 0).
            joint.stiffness = [k, 0.0, k * cubic]
            joint.userdata = [0.0] * callback.USER_SIZE
        else:
            joint.stiffness = [0.0, 0.0, 0.0]
            joint.userdata = [callback.SPRING_TAG, k, k * cubic, 0.0]
    return spec.compile()


def _installed(stiffness: Stiffness):
    if stiffness is Stiffness.CALLBACK:
        return callback.native_callback()
    if stiffness is Stiffness.PYTHON_CALLBACK:
        return callback.python_callback()
    return contextlib.nullcontext()


def simulate_oscillator(
    physical: PhysicalOscillatorParams, *, x0: float, v0: float, t_end: float, options: MujocoOptions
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
    return _simulate(physical, x0=x0, v0=v0, t_end=t_end, options=options, check_stability=True)


def _simulate(
    physical: PhysicalOscillatorParams,
    *,
    x0: float,
    v0: float,
    t_end: float,
    options: MujocoOptions,
    check_stability: bool,
) -> MujocoSolution:
    x0, v0 = require_finite("x0", x0), require_finite("v0", v0)
    t_end = require_finite("t_end", t_end, OptionError)
    if t_end <= 0.0:
        raise OptionError(f"t_end must be > 0 (tau units), got {t_end!r}")
    params = physical.to_dimensionless()
    manifold = _SlowManifold(params, options.mu)
    turning = exact.amplitude(manifold.chain, x0=x0, v0=v0)
    timestep = choose_timestep(manifold.chain, turning, options, skip_checks=not check_stability)
    h, omega_j, limit = timestep.h, timestep.omega_j_max, timestep.limit
    amplitude = turning.x
    z1, z1_rate = manifold.start(x0, v0, correct=options.slow_start is SlowStart.FIRST_ORDER)

    model = build_model(physical, options, h)
    length, omega = physical.scales.length, physical.scales.omega
    steps = math.ceil(t_end / h - 1e-9)
    qpos = np.empty((steps + 1, 2))
    qvel = np.empty((steps + 1, 2))
    times = np.empty(steps + 1)
    bound = _DIVERGENCE_FACTOR * max(amplitude, 1e-12) * length
    badqacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
    done = steps
    with _installed(options.stiffness):
        data = mujoco.MjData(model)
        data.qpos[:] = (length * z1, length * (x0 - z1))
        data.qvel[:] = (length * omega * z1_rate, length * omega * (v0 - z1_rate))
        data_qpos, data_qvel = data.qpos, data.qvel
        qpos[0], qvel[0], times[0] = data_qpos, data_qvel, data.time
        step = mujoco.mj_step
        started = time.perf_counter()
        for i in range(1, steps + 1):
            step(model, data)
            qpos[i] = data_qpos
            qvel[i] = data_qvel
            times[i] = data.time
            if i % _CHECK_EVERY == 0 and (not np.all(np.abs(data_qpos) < bound) or data.warning[badqacc].number):
                done = i
                break
        wall = time.perf_counter() - started
        warned = data.warning[badqacc].number > 0

    bad = np.flatnonzero(~np.all(np.abs(qpos[: done + 1]) < bound, axis=1))
    diverged_at = None
    if bad.size or warned:
        first_bad = int(bad[0]) if bad.size else done
        diverged_at = float(times[first_bad] * omega)
        done = max(first_bad - 1, 1)

    tau = times[: done + 1] * omega
    z = qpos[: done + 1] / length
    rate = qvel[: done + 1] / (length * omega)
    x, v = z[:, 0] + z[:, 1], rate[:, 0] + rate[:, 1]
    c1, c2 = params.stiffnesses
    spring1, spring2 = SeriesChain.cubic(params.stiffnesses, params.alphas).springs
    energy = 0.5 * v**2 + 0.5 * options.mu * rate[:, 0] ** 2 + c1 * spring1.potential(z[:, 0]) + c2 * spring2.potential(z[:, 1])
    samples = Trajectory("mujoco", tau, {"z1": z[:, 0], "z2": z[:, 1], "x": x, "v": v, "energy": energy})
    # The body obeys x'' = -F2 / m exactly: the junction mass does not enter its equation.
    rates = {"z1": rate[:, 0], "z2": rate[:, 1], "x": v, "v": -c2 * spring2.force(z[:, 1])}

    fast = min(done, math.ceil(_FAST_CYCLES * 2.0 * math.pi / (omega_j * h)))
    fast_mode = max(abs(z[i, 0] - manifold.z1(x[i], v[i])) for i in range(fast + 1))
    return MujocoSolution(
        source="mujoco",
        t_end=min(t_end, float(tau[-1])),
        samples=samples,
        rates=rates,
        h=h,
        omega_j_max=omega_j,
        stability_limit=limit,
        integrator=options.integrator,
        mu=options.mu,
        fast_mode_amplitude=float(fast_mode),
        diverged_at=diverged_at,
        steps=done,
        wall_seconds=wall,
    )
