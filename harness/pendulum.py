"""One spring-pendulum run: reference, MSM (41)-(43) and MuJoCo from one case, compared.

As for the oscillator, `prepare` refuses bad input without importing MuJoCo and `execute`
runs the solvers. A run lasts N periods of the linear swing, 2 pi / w. The MSM variant chosen
also fixes the initial state: the two variants map the same amplitudes to different states at
tau = 0, so the reference and MuJoCo start from the chosen variant's own state.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from harness.comparison import Comparison, compare
from harness.errors import ParameterError
from harness.flags import Flag, FlagKind, divergence_flags, negative_length_flags
from harness.mujoco_options import MujocoOptions, Timestep, choose_timestep
from harness.params import require_run_length
from harness.pendulum_msm import (
    PendulumInversion,
    PendulumMsmSolution,
    Variant,
    applicability,
    initial_state,
    invert_initial_state,
)
from harness.pendulum_params import PRESETS, PendulumAmplitudes, PendulumParams, PendulumState
from harness.pendulum_reference import PendulumReferenceSolution, solve_pendulum_reference
from harness.slow_manifold import PendulumManifold
from harness.scenario import CaseSchema, InitialGroup, ScaledCase
from harness.trajectory import Solution, Trajectory

SIGNALS = ("z1", "z2", "phi")

CASE_SCHEMA = CaseSchema(
    system="pendulum",
    presets=PRESETS,
    default_preset="fig6",
    dimensionless_names=("lam", "alpha1", "alpha2", "w", "l1_fraction"),
    physical_names=("m", "k1", "k2", "Lambda1", "Lambda2", "L10", "L20", "g"),
    initial_groups={
        "amplitudes": InitialGroup(
            ("a10", "a20", "psi10", "psi20"), PendulumAmplitudes, {"a10": 0.0, "a20": 0.0, "psi10": 0.0, "psi20": 0.0}
        ),
        "state": InitialGroup(
            ("z0", "v0", "phi0", "omega0"), PendulumState, {"z0": 0.0, "v0": 0.0, "phi0": 0.0, "omega0": 0.0}
        ),
    },
)

#: A poor MSM, as for the oscillator: a period (either motion) off by more than 1 %.
MSM_POOR_PERIOD_ERROR = 0.01


@dataclasses.dataclass(frozen=True)
class PendulumRunOptions:
    """How to run a pendulum case.

    Attributes
    ----------
    periods : float
        Length of the run in linear swing periods 2 pi / w, in (0, 10000].
    variant : Variant
        The reading of (41)-(43): printed (default) or corrected (ERRATA items 8-9).
    mujoco : MujocoOptions
    """

    periods: float = 10.0
    variant: Variant = Variant.PRINTED
    mujoco: MujocoOptions = MujocoOptions()

    def __post_init__(self) -> None:
        object.__setattr__(self, "periods", require_run_length(self.periods))


@dataclasses.dataclass(frozen=True)
class PreparedPendulum:
    scaled: ScaledCase
    options: PendulumRunOptions
    state: PendulumState
    inversion: PendulumInversion
    msm_reason: str
    timestep: Timestep

    @property
    def params(self) -> PendulumParams:
        return self.scaled.case.params

    @property
    def swing_period(self) -> float:
        """2 pi / w, the run's unit of length."""
        return 2.0 * math.pi / self.params.w

    @property
    def t_end(self) -> float:
        return self.options.periods * self.swing_period


@dataclasses.dataclass(frozen=True)
class PendulumRun:
    """Everything a pendulum run produced; outputs only read this."""

    prepared: PreparedPendulum
    reference: PendulumReferenceSolution
    msm_solution: PendulumMsmSolution | None
    mujoco: object
    comparison: Comparison
    periods: dict[str, dict[str, float]]
    junction_residual: float
    flags: tuple[Flag, ...]
    wall_seconds: float


def prepare(scaled: ScaledCase, options: PendulumRunOptions) -> PreparedPendulum:
    """Validate a case and its options; raises `harness.errors.HarnessInputError` subclasses."""
    params = scaled.case.params
    applicable, reason = applicability(params)
    initial = scaled.case.initial
    if isinstance(initial, PendulumAmplitudes):
        if not applicable:
            raise ParameterError(
                f"initial state must be (z0, v0, phi0, omega0) here: amplitudes need (41)-(43), and {reason}"
            )
        state = initial_state(params, initial, options.variant)
        inversion = PendulumInversion(initial, "given as (a10, a20, psi10, psi20)")
    else:
        state = initial
        inversion = invert_initial_state(params, state, options.variant)
    if not 1.0 + state.z0 > 0.0:
        raise ParameterError(f"z0 must be > -1 (the radius 1 + z0 must be > 0), got {state.z0!r}")
    timestep = choose_timestep(
        params.chain, PendulumManifold(params, options.mujoco.mu).turning_point(state), options.mujoco
    )
    return PreparedPendulum(scaled, options, state, inversion, reason, timestep)


def massless_energy(params: PendulumParams):
    """E = (v^2 + r^2 omega^2)/2 + U(chain) - w^2 r cos(phi), for trajectories without their own."""
    chain, static = params.chain, sum(params.static_elongations)

    def energy(trajectory: Trajectory) -> np.ndarray:
        z = trajectory["z1"] + trajectory["z2"]
        _, total = chain.split(static + z)
        radius = 1.0 + z
        return (
            0.5 * (trajectory["v"] ** 2 + (radius * trajectory["omega"]) ** 2)
            + chain.potential(total)
            - params.w**2 * radius * np.cos(trajectory["phi"])
        )

    return energy


def longitudinal_and_swing_periods(solution: Solution) -> dict[str, float]:
    """{"z": T_z, "phi": T_phi} measured on any pendulum solution (NaN where it cannot be)."""
    from harness.pendulum_reference import swing_and_longitudinal_periods

    try:
        t_z, t_phi = swing_and_longitudinal_periods(solution)
    except ValueError:
        return {"z": math.nan, "phi": math.nan}
    return {"z": t_z, "phi": t_phi}


def _flags(prepared: PreparedPendulum, reference_on_grid: Trajectory, periods, mujoco_solution) -> tuple[Flag, ...]:
    params = prepared.params
    least = [float(np.min(reference_on_grid[f"z{i}"])) + zr for i, zr in enumerate(params.static_elongations, start=1)]
    flags = negative_length_flags(params.rest_lengths, least, unit="L_s")
    if not prepared.inversion.applicable:
        flags.append(Flag(FlagKind.MSM_NOT_APPLICABLE, f"MSM not applicable: {prepared.inversion.reason}"))
    else:
        errors = {m: abs(periods["msm"][m] - periods["reference"][m]) / periods["reference"][m] for m in ("z", "phi")}
        if max(errors.values()) > MSM_POOR_PERIOD_ERROR:
            flags.append(
                Flag(
                    FlagKind.MSM_POOR,
                    f"MSM is poor here: period errors {errors['z']:.2%} (z), {errors['phi']:.2%} (phi)",
                )
            )
    return tuple(flags + divergence_flags(mujoco_solution.diverged_at))


def execute(prepared: PreparedPendulum) -> PendulumRun:
    """Run the reference, the MSM and MuJoCo on a prepared case and compare them."""
    from harness.pendulum_mujoco import simulate_pendulum

    started = time.perf_counter()
    params, state, t_end = prepared.params, prepared.state, prepared.t_end
    reference = solve_pendulum_reference(params, state, t_end=t_end)
    mujoco_solution = simulate_pendulum(
        prepared.scaled.physical, state=state, t_end=t_end, options=prepared.options.mujoco
    )
    sources: list[Solution] = [mujoco_solution]
    msm_solution = None
    if prepared.inversion.applicable:
        msm_solution = PendulumMsmSolution.of(
            params, prepared.inversion.amplitudes, t_end=t_end, variant=prepared.options.variant
        )
        sources.insert(0, msm_solution)
    grid = mujoco_solution.samples.t
    comparison = compare(
        reference,
        sources,
        grid=grid,
        first_period=prepared.swing_period,
        signals=SIGNALS,
        energy=massless_energy(params),
        position="phi",
    )
    periods = {s.source: longitudinal_and_swing_periods(s) for s in (reference, *sources)}
    if msm_solution is not None:
        periods["msm_formula"] = {"z": msm_solution.longitudinal_period, "phi": msm_solution.swing_period}
    return PendulumRun(
        prepared=prepared,
        reference=reference,
        msm_solution=msm_solution,
        mujoco=mujoco_solution,
        comparison=comparison,
        periods=periods,
        junction_residual=float(np.max(reference.junction_residual(grid))),
        flags=_flags(prepared, comparison.trajectories["reference"], periods, mujoco_solution),
        wall_seconds=time.perf_counter() - started,
    )
