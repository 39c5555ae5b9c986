"""What every MuJoCo run shares: model edits, the stepping loop, and its dimensionless result.

Systems build their model (`harness.solvers.mujoco.oscillator`, `.pendulum`) with the edits
here, step it with `run_steps` and wrap the samples in a `MujocoSolution`.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import functools
import importlib.resources
import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import mujoco
import numpy as np
from scipy.interpolate import CubicHermiteSpline

from harness.core.errors import OptionError
from harness.core.trajectory import Trajectory
from harness.core.validation import require_finite
from harness.solvers.mujoco import callback
from harness.solvers.mujoco.options import Integrator, MujocoOptions, Stiffness, Timestep, steps_to


#: Called as ``progress(steps_done, steps_total)`` every `_CHECK_EVERY` steps of `run_steps`,
#: when a caller (the CLI's progress bar) sets it; stepping itself never prints.
STEP_PROGRESS: contextvars.ContextVar[Callable[[int, int], None] | None] = contextvars.ContextVar(
    "step_progress", default=None
)


def model_path(name: str) -> Path:
    """The MJCF file ``name`` shipped in the package (``harness/models``)."""
    return Path(str(importlib.resources.files("harness") / "models" / name))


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
class MujocoSolution:
    """A MuJoCo run, dimensionless, satisfying `harness.core.trajectory.Solution`.

    Attributes
    ----------
    source : str
        "mujoco".
    t_end : float
        End of the valid interval (the last finite sample if the run diverged).
    samples : Trajectory
        Every step: the system's signals (oscillator z1, z2, x, v; pendulum z1, z2, z, phi, v,
        omega) and the harness-computed energy.
    rates : mapping of str to ndarray
        d/dtau of every interpolated signal at the samples (oscillator: z1', z2', v, x''), for
        Hermite interpolation.
    h : float
        Timestep, tau units.
    omega_j_max : float
        Junction frequency at the motion's amplitude, 1/tau units.
    stability_limit : float
        Largest stable timestep, tau units.
    integrator : Integrator
    mu : float
    fast_mode_amplitude : float
        max |z1 - z1_slow| over the first fast cycles (z1_slow: the first-order slow manifold
        at the sampled slow state).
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
        """Every signal with a rate (cubic Hermite) and energy (linear) at the times ``t``."""
        t = np.asarray(t, dtype=float)
        signals = {name: spline(t) for name, spline in self._splines.items()}
        signals["energy"] = np.interp(t, self.samples.t, self.samples["energy"])
        return Trajectory(self.source, t, signals)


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


def installed(stiffness: Stiffness):
    """The context holding the passive callback ``stiffness`` needs (none for native stiffness)."""
    if stiffness is Stiffness.CALLBACK:
        return callback.native_callback()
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
    with installed(stiffness), callback.captured_warnings():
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

    bad = np.flatnonzero(~np.all(np.abs(qpos[: done + 1]) < bound, axis=1))
    diverged_at = None
    if bad.size or warned:
        first_bad = int(bad[0]) if bad.size else done
        diverged_at = float(times[first_bad] * omega)
        done = max(first_bad - 1, 1)
    return StepRun(times[: done + 1], qpos[: done + 1], qvel[: done + 1], done, diverged_at, wall)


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
