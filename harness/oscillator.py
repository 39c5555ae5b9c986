"""One oscillator run: the three sources solved from one case and compared.

`prepare` does everything that can refuse the input (parameters, initial state, timestep)
without importing MuJoCo, so that a refusal is fast; `execute` then runs the solvers.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from harness import exact, msm
from harness.comparison import Comparison, compare
from harness.flags import Flag, FlagKind, divergence_flags, negative_length_flags
from harness.metrics import max_abs_difference
from harness.mujoco_options import MujocoOptions, Timestep, choose_timestep
from harness.params import AmplitudePhase, PositionVelocity, require_run_length
from harness.reference import ReferenceSolution, oscillator_chain, solve_reference
from harness.scenario import ScaledCase
from harness.springs import SeriesChain
from harness.trajectory import Trajectory

SIGNALS = ("z1", "z2", "x")

#: What we call a poor MSM, judged on measurement, not on the size of its small parameter:
#: a period error over 1 % (a phase drift of 0.06 rad per period) or a waveform-only error over
#: 5 % of the amplitude. Measured (`harness run oscillator --preset ...`): Fig. 2(a) has a
#: period error of 8.5 %, Fig. 2(b) 0.73 % with waveform error 0.3 %.
MSM_POOR_PERIOD_ERROR = 0.01
MSM_POOR_WAVEFORM_ERROR = 0.05


@dataclasses.dataclass(frozen=True)
class RunOptions:
    """How to run a case.

    Attributes
    ----------
    periods : float
        Length of the run in exact (quadrature) periods, in (0, 10000].
    msm_order : msm.MsmOrder
        Second order (29)-(30) as printed, or the first-order truncation.
    mujoco : MujocoOptions
        Junction mass, integrator and timestep of the MuJoCo run.
    """

    periods: float = 10.0
    msm_order: msm.MsmOrder = msm.MsmOrder.SECOND
    mujoco: MujocoOptions = MujocoOptions()

    def __post_init__(self) -> None:
        object.__setattr__(self, "periods", require_run_length(self.periods))


@dataclasses.dataclass(frozen=True)
class PreparedRun:
    """A validated case: initial state in both forms, the exact motion and the timestep."""

    scaled: ScaledCase
    options: RunOptions
    chain: SeriesChain
    state: PositionVelocity
    inversion: msm.Inversion
    turning: exact.Amplitude
    exact_period: float
    timestep: Timestep

    @property
    def t_end(self) -> float:
        return self.options.periods * self.exact_period


@dataclasses.dataclass(frozen=True)
class OscillatorRun:
    """Everything a run produced; the outputs (summary, recording) only read this."""

    prepared: PreparedRun
    reference: ReferenceSolution
    msm_solution: msm.MsmSolution | None
    mujoco: object
    comparison: Comparison
    waveform_errors: dict[str, float] | None
    msm_period_eq33: float | None
    mujoco_predicted_period: float
    mujoco_predicted_x_error: float
    junction_residual: float
    flags: tuple[Flag, ...]
    wall_seconds: float


def prepare(scaled: ScaledCase, options: RunOptions) -> PreparedRun:
    """Validate a case and its options; raises `harness.errors.HarnessInputError` subclasses."""
    params = scaled.case.params
    chain = oscillator_chain(params)
    initial = scaled.case.initial
    if isinstance(initial, AmplitudePhase):
        state = msm.initial_state(params, initial)
        inversion = msm.Inversion(initial, "given as (b0, psi0)")
    else:
        state = initial
        inversion = msm.invert_initial_state(params, state)
    turning = exact.amplitude(chain, x0=state.z0, v0=state.v0)
    timestep = choose_timestep(chain, turning, options.mujoco)
    return PreparedRun(
        scaled=scaled,
        options=options,
        chain=chain,
        state=state,
        inversion=inversion,
        turning=turning,
        exact_period=exact.period(chain, turning),
        timestep=timestep,
    )


def massless_energy(chain: SeriesChain):
    """E(x, v) = v^2/2 + U(x) of the massless system, for trajectories without their own."""

    def energy(trajectory: Trajectory) -> np.ndarray:
        _, z = chain.split(trajectory["x"])
        return 0.5 * trajectory["v"] ** 2 + chain.potential(z)

    return energy


def _flags(prepared: PreparedRun, mujoco_solution, msm_solution, waveform_errors) -> tuple[Flag, ...]:
    # The motion is symmetric: each spring's least elongation is minus its amplitude.
    flags = negative_length_flags(
        prepared.scaled.case.params.rest_lengths, [-z for z in prepared.turning.elongations], unit="L"
    )
    if not prepared.inversion.applicable:
        flags.append(Flag(FlagKind.MSM_NOT_APPLICABLE, f"MSM not applicable: {prepared.inversion.reason}"))
    else:
        period_error = abs(msm_solution.period - prepared.exact_period) / prepared.exact_period
        waveform_error = waveform_errors["x"] / prepared.turning.x
        if period_error > MSM_POOR_PERIOD_ERROR or waveform_error > MSM_POOR_WAVEFORM_ERROR:
            epsilon = msm.small_parameter(prepared.scaled.case.params, prepared.inversion.amplitude.b0)
            flags.append(
                Flag(
                    FlagKind.MSM_POOR,
                    f"MSM is poor here: period error {period_error:.2%}, waveform-only x error "
                    f"{waveform_error:.2%} of the amplitude; its small parameter max alpha_i A_i^2 = "
                    f"{epsilon:.3g} is not small (eq. (10))",
                )
            )
    return tuple(flags + divergence_flags(mujoco_solution.diverged_at))


def predicted_junction_inertia_error(reference: ReferenceSolution, grid: np.ndarray, time_scale: float) -> float:
    """max |x_ref(t) - x_ref(t / time_scale)|: the x error of a motion slowed by ``time_scale``."""
    slowed = np.clip(grid / time_scale, 0.0, reference.t_end)
    return float(np.max(np.abs(reference.evaluate(grid)["x"] - reference.evaluate(slowed)["x"])))


def execute(prepared: PreparedRun) -> OscillatorRun:
    """Run the reference, the MSM and MuJoCo on a prepared case and compare them."""
    from harness.mujoco_sim import simulate_oscillator

    started = time.perf_counter()
    options, state = prepared.options, prepared.state
    params = prepared.scaled.case.params
    reference = solve_reference(prepared.chain, x0=state.z0, v0=state.v0, t_end=prepared.t_end)
    mujoco_solution = simulate_oscillator(
        prepared.scaled.physical,
        x0=state.z0,
        v0=state.v0,
        t_end=prepared.t_end,
        options=options.mujoco,
    )
    sources = [mujoco_solution]
    msm_solution = waveform = None
    if prepared.inversion.applicable:
        msm_solution = msm.MsmSolution.of(
            params, prepared.inversion.amplitude, t_end=prepared.t_end, order=options.msm_order
        )
        waveform = msm_solution.with_frequency(2.0 * math.pi / prepared.exact_period, source="msm_waveform")
        sources = [msm_solution, mujoco_solution]
    grid = mujoco_solution.samples.t
    comparison = compare(
        reference,
        sources,
        grid=grid,
        first_period=prepared.exact_period,
        signals=SIGNALS,
        energy=massless_energy(prepared.chain),
    )
    waveform_errors = None
    if waveform is not None:
        waveform_errors = max_abs_difference(waveform.evaluate(grid), comparison.trajectories["reference"], SIGNALS)
    time_scale = exact.junction_inertia_time_scale(prepared.chain, prepared.turning, mu=options.mujoco.mu)
    return OscillatorRun(
        prepared=prepared,
        reference=reference,
        msm_solution=msm_solution,
        mujoco=mujoco_solution,
        comparison=comparison,
        waveform_errors=waveform_errors,
        msm_period_eq33=msm.msm_period(params, prepared.inversion.amplitude.b0) if msm_solution else None,
        mujoco_predicted_period=prepared.exact_period * time_scale,
        mujoco_predicted_x_error=predicted_junction_inertia_error(reference, grid, time_scale),
        junction_residual=float(np.max(reference.junction_residual(grid))),
        flags=_flags(prepared, mujoco_solution, msm_solution, waveform_errors),
        wall_seconds=time.perf_counter() - started,
    )
