"""What every MuJoCo run shares: model edits, the stepping loop, and its dimensionless result.

Systems build their model (`harness.solvers.mujoco.oscillator`, `.pendulum`) with the edits
here into a `StepJob`, step it with `run_steps` (or many at once on threads,
`harness.solvers.mujoco.batch`) and wrap the samples in a `MujocoSolution`.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import functools
import importlib.resources
import math
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import mujoco
import numpy as np
from scipy.interpolate import CubicHermiteSpline

from harness.core.errors import OptionError, ParameterError
from harness.core.springs import SpringLaw, describe
from harness.core.trajectory import Trajectory
from harness.core.validation import require_finite
from harness.solvers.mujoco import callback
from harness.solvers.mujoco.options import Integrator, MujocoOptions, Stiffness, Timestep, steps_to


#: Called as ``progress(steps_done, steps_total)`` every `_CHECK_EVERY` steps of `run_steps`, and
#: as ``progress(steps_total, steps_total)`` once its stepping is over, when a caller (the CLI's
#: progress bar) sets it; stepping itself never prints.
STEP_PROGRESS: contextvars.ContextVar[Callable[[int, int], None] | None] = contextvars.ContextVar(
    "step_progress", default=None
)


def model_path(name: str) -> Path:
    """The MJCF file ``name`` shipped in the package ``harness.models`` (the top-level ``models/``)."""
    return Path(str(importlib.resources.files("harness.models") / name))


_MJ_INTEGRATORS = {
    Integrator.RK4: mujoco.mjtIntegrator.mjINT_RK4,
    Integrator.EULER: mujoco.mjtIntegrator.mjINT_EULER,
    Integrator.IMPLICITFAST: mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}

# A run is diverged once |z| exceeds this many amplitudes (a bounded motion stays within one).
DIVERGENCE_FACTOR = 1e3
# Steps between divergence checks: rare enough to cost nothing, short enough to stop early.
_CHECK_EVERY = 1024
# Fast cycles over which the fast-mode amplitude is measured (RK4 damps it later).
_FAST_CYCLES = 20


@dataclasses.dataclass(frozen=True)
class SteppedSolution:
    """A stepped MuJoCo run, dimensionless, satisfying `harness.core.trajectory.Solution`: the
    fields every stepped model shares (`MujocoSolution`, the eliminated junction's
    `harness.solvers.mujoco.eliminated.EliminatedSolution`), and their dense form: each signal
    with a rate by cubic Hermite interpolation between steps, the energy linearly.

    Attributes
    ----------
    source : str
    t_end : float
        End of the valid interval (the last finite sample if the run diverged).
    samples : Trajectory
        Every step: the system's signals and the energy.
    rates : mapping of str to ndarray
        d/dtau of every interpolated signal at the samples, for Hermite interpolation.
    h : float
        Timestep, tau units.
    stability_limit : float
        Largest stable timestep, tau units.
    integrator : Integrator
    steps : int
    diverged_at : float or None
        tau at which the run blew up, or None.
    wall_seconds : float
        Wall time of the stepping loop.
    """

    source: str
    t_end: float
    samples: Trajectory
    rates: Mapping[str, np.ndarray]
    h: float
    stability_limit: float
    integrator: Integrator
    steps: int
    diverged_at: float | None
    wall_seconds: float

    @functools.cached_property
    def _splines(self) -> dict[str, CubicHermiteSpline]:
        t = self.samples.t
        return {name: CubicHermiteSpline(t, self.samples[name], self.rates[name]) for name in self.rates}

    def evaluate(self, t: np.ndarray) -> Trajectory:
        """Every signal with a rate (cubic Hermite) and energy (linear) at the times ``t``."""
        t = np.asarray(t, dtype=float)
        signals = {name: spline(t) for name, spline in self._splines.items()}
        signals["energy"] = np.interp(t, self.samples.t, self.samples["energy"])
        return Trajectory(self.source, t, signals)


@dataclasses.dataclass(frozen=True)
class MujocoSolution(SteppedSolution):
    """A MuJoCo run of a system's full model (`SteppedSolution`, ``source`` "mujoco"): its
    ``samples`` hold the system's signals (oscillator z1, z2, x, v; pendulum z1, z2, z, phi, v,
    omega) and the harness-computed energy; its ``rates`` (oscillator: z1', z2', v, x'').

    Attributes
    ----------
    omega_j_max : float
        Junction frequency at the motion's amplitude, 1/tau units.
    mu : float
    fast_mode_amplitude : float
        max |z1 - z1_slow| over the first fast cycles (z1_slow: the first-order slow manifold
        at the sampled slow state).
    """

    omega_j_max: float
    mu: float
    fast_mode_amplitude: float


def configure(spec: mujoco.MjSpec, options: MujocoOptions, h: float, omega: float) -> None:
    """Timestep h (tau units) and integrator of ``options``; auto-reset off."""
    spec.option.timestep = h / omega
    spec.option.integrator = int(_MJ_INTEGRATORS[options.integrator])
    # Divergence must show as divergence, not as a silent restart from qpos0.
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)


def scale_visuals(spec: mujoco.MjSpec, length: float) -> None:
    """Scale every geom and site of a model drawn for unit length to ``length``."""
    for geom in spec.geoms:
        geom.pos = np.asarray(geom.pos) * length
        geom.size = np.asarray(geom.size) * length
    for site in spec.sites:
        site.pos = np.asarray(site.pos) * length
        site.size = np.asarray(site.size) * length


def set_mass(body: mujoco.MjsBody, mass: float, inertia: float) -> None:
    """Explicit mass and isotropic inertia (kg m^2) at the body origin."""
    body.explicitinertial = True
    body.ipos = [0.0, 0.0, 0.0]
    body.mass = mass
    body.inertia = [inertia] * 3


def set_spring(joint: mujoco.MjsJoint, k: float, k_cubic: float, offset: float, stiffness: Stiffness) -> None:
    """Spring force -(k Z + k_cubic Z^3), Z = qpos + offset (SI), from the harness callback or
    from MuJoCo's native polynomial stiffness (MuJoCo 4.0.1: -(a d + b d^2 + c d^3) with
    d = qpos - springref, so springref = -offset)."""
    if stiffness is Stiffness.NATIVE_POLYNOMIAL:
        joint.stiffness = [k, 0.0, k_cubic]
        joint.springref = -offset
        joint.userdata = [0.0] * callback.USER_SIZE
    else:
        joint.stiffness = [0.0, 0.0, 0.0]
        joint.springref = 0.0
        joint.userdata = [callback.SPRING_TAG, k, k_cubic, offset]


def set_law(
    joint: mujoco.MjsJoint, k: float, law: SpringLaw, unit: float, offset: float, stiffness: Stiffness
) -> int:
    """Spring force -k unit f(Z / unit), Z = qpos + offset [m], for the dimensionless law f in the
    length unit ``unit`` [m]; returns the ``jnt_user`` entries the joint needs.

    A polynomial law (``polynomial_coefficients``) has the SI coefficients b_j = k a_j unit^(1-j):
    an odd cubic (linear, cubic) becomes the cubic spring of `set_spring`, others a polynomial
    row of the callback; native stiffness expresses degree <= 3. Any other law must give
    ``native_functions()`` (f compiled by numba), evaluated by the native callback as a user law.

    Raises
    ------
    OptionError
        Native stiffness for a law it cannot express.
    ParameterError
        A law that is neither polynomial nor compilable.
    """
    coefficients = getattr(law, "polynomial_coefficients", lambda: None)()
    if coefficients is not None:
        b = [k * a * unit ** (1 - j) for j, a in enumerate(coefficients) if j >= 1]
        while len(b) > 1 and b[-1] == 0.0:
            b.pop()
        if len(b) <= 3 and (len(b) < 2 or b[1] == 0.0):
            set_spring(joint, b[0], b[2] if len(b) == 3 else 0.0, offset, stiffness)
            return callback.USER_SIZE
        if stiffness is Stiffness.NATIVE_POLYNOMIAL:
            if len(b) > 3:
                raise OptionError(
                    f"stiffness native_polynomial expresses laws of degree <= 3 (MuJoCo's -(a d + b d^2 + c d^3)), "
                    f"got {describe(law)} of degree {len(b)}"
                )
            joint.stiffness = [*b, 0.0, 0.0][:3]
            joint.springref = -offset
            joint.userdata = [0.0] * callback.USER_SIZE
            return callback.USER_SIZE
        joint.stiffness = [0.0, 0.0, 0.0]
        joint.springref = 0.0
        joint.userdata = callback.polynomial_user(b, offset)
        return len(joint.userdata)
    native = getattr(law, "native_functions", None)
    if native is None:
        raise ParameterError(
            f"spring law {describe(law)} must be a polynomial or give native_functions() (numba) for MuJoCo"
        )
    if stiffness is Stiffness.NATIVE_POLYNOMIAL:
        raise OptionError(f"stiffness native_polynomial expresses polynomial laws only, got {describe(law)}")
    compiled = native()[0]
    # Keyed by the Python function where the law has one: laws rebuilt from it share an id.
    law_id = callback.register_function(getattr(law, "force_function", compiled), compiled)
    joint.stiffness = [0.0, 0.0, 0.0]
    joint.springref = 0.0
    joint.userdata = callback.function_user(law_id, k, unit, offset)
    return callback.FUNCTION_USER_SIZE


def installed(stiffness: Stiffness, models: Sequence[mujoco.MjModel] = ()):
    """The context holding the passive callback ``stiffness`` needs for ``models`` (none for
    native stiffness): the native one serves the user laws their joints carry."""
    if stiffness is Stiffness.CALLBACK:
        return callback.native_callback(callback.laws_of(models))
    if stiffness is Stiffness.PYTHON_CALLBACK:
        return callback.python_callback()
    return contextlib.nullcontext()


@dataclasses.dataclass(frozen=True)
class StepRun:
    """Raw output of `run_steps`: SI samples up to the last valid step."""

    times: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    steps: int
    diverged_at: float | None
    wall_seconds: float


def run_steps(
    model: mujoco.MjModel,
    qpos0: np.ndarray,
    qvel0: np.ndarray,
    *,
    t_end: float,
    h: float,
    omega: float,
    bound: np.ndarray,
    stiffness: Stiffness,
) -> StepRun:
    """Step ``model`` from (qpos0, qvel0) [SI] to tau = t_end, recording every step.

    The callback ``stiffness`` needs is installed only around MjData creation and stepping
    (the model is compiled before). A run is diverged at the first sample with some
    |qpos_i| >= bound_i (or not finite) or at a MuJoCo bad-qacc warning; it is checked every
    `_CHECK_EVERY` steps and the samples are cut just before the first bad one.
    """
    steps = steps_to(t_end, h)
    report = STEP_PROGRESS.get()
    nq, nv = model.nq, model.nv
    qpos = np.empty((steps + 1, nq))
    qvel = np.empty((steps + 1, nv))
    times = np.empty(steps + 1)
    bound = np.asarray(bound, dtype=float)
    badqacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
    done = steps
    with installed(stiffness, (model,)), callback.captured_warnings():
        data = mujoco.MjData(model)
        data.qpos[:] = qpos0
        data.qvel[:] = qvel0
        data_qpos, data_qvel = data.qpos, data.qvel
        qpos[0], qvel[0], times[0] = data_qpos, data_qvel, data.time
        step = mujoco.mj_step
        started = time.perf_counter()
        for i in range(1, steps + 1):
            step(model, data)
            qpos[i] = data_qpos
            qvel[i] = data_qvel
            times[i] = data.time
            if i % _CHECK_EVERY == 0:
                if report is not None:
                    report(i, steps)
                if not np.all(np.abs(data_qpos) < bound) or data.warning[badqacc].number:
                    done = i
                    break
        wall = time.perf_counter() - started
        warned = data.warning[badqacc].number > 0
    if report is not None:
        report(steps, steps)  # the stepping is over (a diverged run's ends early)

    return cut_at_divergence(times, qpos, qvel, done=done, warned=warned, bound=bound, omega=omega, wall=wall)


def cut_at_divergence(
    times: np.ndarray,
    qpos: np.ndarray,
    qvel: np.ndarray,
    *,
    done: int,
    warned: bool,
    bound: np.ndarray,
    omega: float,
    wall: float,
) -> StepRun:
    """The `StepRun` of samples 0..``done``, cut just before the first with some |qpos_i| >=
    bound_i (or not finite), or before sample ``done`` if MuJoCo warned there."""
    bad = np.flatnonzero(~np.all(np.abs(qpos[: done + 1]) < bound, axis=1))
    diverged_at = None
    if bad.size or warned:
        first_bad = int(bad[0]) if bad.size else done
        diverged_at = float(times[first_bad] * omega)
        done = max(first_bad - 1, 1)
    return StepRun(times[: done + 1], qpos[: done + 1], qvel[: done + 1], done, diverged_at, wall)


@dataclasses.dataclass(frozen=True)
class StepJob:
    """A MuJoCo run ready to step: the compiled model, its start and bound [SI], and how its
    samples become a `MujocoSolution`.

    `run` steps it alone (`run_steps`); `harness.solvers.mujoco.batch.run_batch` steps many
    on several threads, with bitwise the same samples.

    Attributes
    ----------
    model : MjModel
        Compiled before the callback is installed (`harness.solvers.mujoco.callback`).
    qpos0, qvel0 : ndarray
        The state at tau = 0, SI.
    t_end, h : float
        End time and step, tau units.
    omega : float
        1/tau in SI (rad/s).
    bound : ndarray
        Divergence bound on |qpos| (`run_steps`).
    stiffness : Stiffness
    finish : callable
        ``finish(step_run) -> MujocoSolution``: the system's dimensionless signals and rates.
    """

    model: mujoco.MjModel
    qpos0: np.ndarray
    qvel0: np.ndarray
    t_end: float
    h: float
    omega: float
    bound: np.ndarray
    stiffness: Stiffness
    finish: Callable[[StepRun], MujocoSolution]

    @property
    def steps(self) -> int:
        return steps_to(self.t_end, self.h)

    def run(self) -> MujocoSolution:
        """Step on this thread (`run_steps`) and finish."""
        return self.finish(
            run_steps(
                self.model,
                self.qpos0,
                self.qvel0,
                t_end=self.t_end,
                h=self.h,
                omega=self.omega,
                bound=self.bound,
                stiffness=self.stiffness,
            )
        )


def solution_of_run(
    run: StepRun,
    *,
    samples: Trajectory,
    rates: Mapping[str, np.ndarray],
    t_end: float,
    timestep: Timestep,
    options: MujocoOptions,
    fast_mode: float,
) -> MujocoSolution:
    """The `MujocoSolution` of a run whose samples and rates are already dimensionless."""
    return MujocoSolution(
        source="mujoco",
        t_end=min(t_end, float(samples.t[-1])),
        samples=samples,
        rates=rates,
        h=timestep.h,
        omega_j_max=timestep.omega_j_max,
        stability_limit=timestep.limit,
        integrator=options.integrator,
        mu=options.mu,
        fast_mode_amplitude=float(fast_mode),
        diverged_at=run.diverged_at,
        steps=run.steps,
        wall_seconds=run.wall_seconds,
    )


def require_end(t_end: float) -> float:
    """The end time of a run as a float; `OptionError` unless finite and > 0 (tau units)."""
    t_end = require_finite("t_end", t_end, OptionError)
    if t_end <= 0.0:
        raise OptionError(f"t_end must be > 0 (tau units), got {t_end!r}")
    return t_end


def fast_cycles_steps(done: int, omega_j: float, h: float) -> int:
    """Samples spanning the first `_FAST_CYCLES` fast cycles (at most ``done``)."""
    return min(done, math.ceil(_FAST_CYCLES * 2.0 * math.pi / (omega_j * h)))
