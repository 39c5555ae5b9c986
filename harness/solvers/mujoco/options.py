"""Options of a MuJoCo run, the integrators' stability limits and the timestep rule.

This module does not import MuJoCo, so a run's options are validated before the heavy imports.

The stiffest motion of the tiny-mass model is the junctions' own (fast) motion. With the body
held, junctions of mass mu m between springs of stiffness kappa_i = k_i f_i'(Z_i) oscillate in
modes of frequencies omega^2 = eigenvalues of K / (mu m), K tridiagonal with K_kk = kappa_k +
kappa_(k+1) and K_k,k+1 = -kappa_(k+1) (`harness.core.springs.junction_frequency`).
In tau units, with c_i = k_i / k_e, and for one junction (N = 2),

    omega_j,max^2 = (c1 f1'(Z1max) + c2 f2'(Z2max)) / mu.

The largest value over the motion decides: at the turning point for hardening laws, where the
elongations are largest, at rest for softening ones; the rule takes the largest over both
turning points, rest and 15 forces between each turning point and rest (`FORCE_SAMPLES`).

The default step is h = 1 / omega_j,max. The limits on h omega_j,max were measured here with
the harness model (bisecting h until the fast mode grows): RK4 is stable to about 2.8 (the
classical RK4 interval on the imaginary axis is 2 sqrt 2 = 2.83), semi-implicit Euler and
implicitfast to 2 (MuJoCo never treats callback stiffness implicitly).

One spring (N = 1) has no junction: the fastest mode is the body's own, omega_b^2 = c1 f1'(Z1),
the same largest over the motion, and h = 1 / omega_j,max would resolve a period in about six
steps. Its default is h = 1 / (`BODY_STEPS_PER_RADIAN` omega_b,max) instead.
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from harness.core.errors import OptionError
from harness.core.springs import SeriesChain, TurningPoint
from harness.core.validation import require_finite
from harness.core.springs import junction_frequency


class Integrator(enum.Enum):
    RK4 = "rk4"
    EULER = "euler"
    IMPLICITFAST = "implicitfast"


class Stiffness(enum.Enum):
    """Where the spring forces come from."""

    CALLBACK = "callback"
    NATIVE_POLYNOMIAL = "native_polynomial"
    PYTHON_CALLBACK = "python_callback"  # benchmark only: the same law through the Python bindings


class SlowStart(enum.Enum):
    """How the junction is placed on the slow manifold at tau = 0."""

    FIRST_ORDER = "first_order"  # force balance plus the O(mu) shift that accelerates the junction
    BALANCE = "balance"  # force balance only: leaves an O(mu) fast oscillation


#: max stable h * omega_j,max (see module docstring).
STABILITY_LIMIT = {Integrator.RK4: 2.8, Integrator.EULER: 2.0, Integrator.IMPLICITFAST: 2.0}

#: Steps per radian of the body's fastest motion when no junction sets the step (N = 1): 1068
#: steps per period of that motion, the eliminated-junction model's default (RK4 x error 1e-9 of
#: the amplitude over 10 periods, `harness.solvers.mujoco.eliminated.DEFAULT_TARGET`).
BODY_STEPS_PER_RADIAN = 1068 / (2.0 * math.pi)

#: Forces sampled between each turning point and rest when looking for the stiffest point of
#: the motion (besides the turning points and rest themselves): a law whose stiffness peaks in
#: between is found to this resolution.
FORCE_SAMPLES = 15


@dataclasses.dataclass(frozen=True)
class MujocoOptions:
    """Options of a MuJoCo run.

    Attributes
    ----------
    mu : float
        Junction mass over body mass, in (0, 1).
    integrator : Integrator
    dt : float or None
        Timestep in tau units; None for 1/omega_j,max. Checked against the stability limit
        when the motion is known (`choose_timestep`).
    stiffness : Stiffness
    slow_start : SlowStart
    max_steps : int
        The most steps a run may take (`check_cost`); the default, 1e7, is a few minutes here
        and about `BYTES_PER_STEP` * 1e7 of memory.
    """

    mu: float = 1e-4
    integrator: Integrator = Integrator.RK4
    dt: float | None = None
    stiffness: Stiffness = Stiffness.CALLBACK
    slow_start: SlowStart = SlowStart.FIRST_ORDER
    max_steps: int = 10_000_000

    def __post_init__(self) -> None:
        mu = require_finite("mu", self.mu, OptionError)
        if not 0.0 < mu < 1.0:
            raise OptionError(f"mu must be in (0, 1) (junction mass / body mass), got {self.mu!r}", field="mu")
        object.__setattr__(self, "mu", mu)
        if self.dt is not None:
            dt = require_finite("dt", self.dt, OptionError)
            if dt <= 0.0:
                raise OptionError(f"dt must be in (0, stability limit] (tau units) or None, got {self.dt!r}", field="dt")
            object.__setattr__(self, "dt", dt)
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) or self.max_steps < 1:
            raise OptionError(f"max_steps must be a whole number >= 1, got {self.max_steps!r}", field="max_steps")
        for name, kind in (("integrator", Integrator), ("stiffness", Stiffness), ("slow_start", SlowStart)):
            if not isinstance(getattr(self, name), kind):
                allowed = ", ".join(member.value for member in kind)
                raise OptionError(f"{name} must be a {kind.__name__} ({allowed}), got {getattr(self, name)!r}", field=name)


@dataclasses.dataclass(frozen=True)
class Timestep:
    """The MuJoCo step in tau units and the limit it was checked against.

    ``omega_j_max`` is the fastest mode's frequency (`fastest_frequency`): the junctions', or the
    body's for a chain of one spring.
    """

    h: float
    limit: float
    omega_j_max: float
    integrator: Integrator


def fastest_frequency(chain: SeriesChain, turning: TurningPoint, *, mu: float) -> float:
    """omega_j,max (1/tau units): the fastest junction mode's frequency, largest over the motion;
    the body's own for a chain without junction (module docstring)."""
    points = [turning.elongations]
    for end in (turning, turning.lower):
        if end is None:
            continue
        points += [chain.elongations(end.force * s) for s in np.arange(FORCE_SAMPLES, 0, -1) / (FORCE_SAMPLES + 1)]
    points.append(tuple(0.0 * z for z in turning.elongations))
    if turning.lower is not None:
        points.append(turning.lower.elongations)
    if len(chain.springs) == 1:
        # The body's mass is the unit: omega_b^2 = dF/dx.
        return max(1.0 / math.sqrt(chain.compliance(z)) for z in points)
    return max(junction_frequency(chain, z, mu=mu) for z in points)


def choose_timestep(
    chain: SeriesChain, turning: TurningPoint, options: MujocoOptions, *, skip_checks: bool = False
) -> Timestep:
    """The default step (module docstring), or ``options.dt`` if it is within the stability limit.

    ``skip_checks=True`` accepts any ``dt`` (for showing that divergence is detected).
    """
    omega_j = fastest_frequency(chain, turning, mu=options.mu)
    integrator = options.integrator
    limit = STABILITY_LIMIT[integrator] / omega_j
    if options.dt is None:
        if len(chain.springs) == 1:
            return Timestep(1.0 / (BODY_STEPS_PER_RADIAN * omega_j), limit, omega_j, integrator)
        return Timestep(1.0 / omega_j, limit, omega_j, integrator)
    if options.dt > limit and not skip_checks:
        raise OptionError(
            f"dt must be in (0, {limit:.6g}] (tau units: {integrator.value} stability limit "
            f"{STABILITY_LIMIT[integrator]} / omega_j,max, omega_j,max = {omega_j:.6g} at mu = {options.mu:g}), "
            f"got {options.dt!r}",
            field="dt",
        )
    return Timestep(options.dt, limit, omega_j, integrator)


#: Memory a run holds per MuJoCo step, all told: the samples, the Hermite splines, every source
#: evaluated on the step grid and the errors. Measured: peak RSS 635 MB for a 6.2e5-step fig2b
#: run (`/usr/bin/time -v harness run oscillator --dt 9.07e-5`), about 700 B per step over the
#: 200 MB of the imports; twice that leaves room for the pendulum's larger state.
BYTES_PER_STEP = 1500


def steps_to(t_end: float, h: float) -> int:
    """The number of steps a run takes to reach tau = t_end with step h."""
    return math.ceil(t_end / h - 1e-9)


def check_cost(t_end: float, timestep: Timestep, options: MujocoOptions) -> int:
    """The run's step count, or `OptionError` with the estimate if it is over ``options.max_steps``."""
    steps = steps_to(t_end, timestep.h)
    if steps > options.max_steps:
        gigabytes = steps * BYTES_PER_STEP / 1e9
        raise OptionError(
            f"the run needs an estimated {steps:.3g} MuJoCo steps (about {gigabytes:.3g} GB; h = {timestep.h:.3g} "
            f"over tau = {t_end:.6g}), over max_steps = {options.max_steps:.3g}: raise max_steps, or use a "
            "larger dt or fewer periods",
            field="max_steps",
        )
    return steps
