"""One spring-pendulum run: reference, MSM (41)-(43) and MuJoCo from one case, compared.

As for the oscillator (`harness.runs.base`), `prepare` refuses bad input without importing
MuJoCo and `execute` runs the solvers. A run lasts N periods of the linear swing, 2 pi / w. The MSM variant chosen
also fixes the initial state: the two variants map the same amplitudes to different states at
tau = 0, so the reference and MuJoCo start from the chosen variant's own state.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import numpy as np

from harness.compare.comparison import compare
from harness.compare.flags import Flag, FlagKind, divergence_flags, negative_length_flags
from harness.compare.metrics import (
    PENDULUM_ORDER,
    MeasuredPeriod,
    longitudinal_and_swing_periods,
    max_abs_difference,
    sampled_periods,
)
from harness.core.case import ScaledCase
from harness.core.errors import ParameterError
from harness.core.springs import TurningPoint
from harness.core.trajectory import Solution, Trajectory
from harness.runs.base import Run, RunOptions
from harness.runs.data import ExternalData
from harness.runs.registry import Runner
from harness.solvers.msm.pendulum import (
    PendulumInversion,
    PendulumMsmSolution,
    Variant,
    applicability,
    initial_state,
    invert_initial_state,
)
from harness.solvers.mujoco.options import Timestep, choose_timestep
from harness.solvers.reference.pendulum import solve_pendulum_reference
from harness.systems.pendulum.equations import linear_periods, turning_point
from harness.systems.pendulum.params import PendulumAmplitudes, PendulumParams, PendulumState
from harness.systems.pendulum.system import PENDULUM

SIGNALS = PENDULUM.signals

#: A poor MSM, as for the oscillator: a period (either motion) off by more than 1 %.
MSM_POOR_PERIOD_ERROR = 0.01


@dataclasses.dataclass(frozen=True)
class PendulumOptions(RunOptions):
    """How to run a pendulum case: `RunOptions` (``periods`` counts linear swing periods
    2 pi / w) and the reading of (41)-(43).

    Attributes
    ----------
    variant : Variant
        Printed (default) or corrected (ERRATA items 8-9).
    """

    variant: Variant = Variant.PRINTED


@dataclasses.dataclass(frozen=True)
class PreparedPendulum:
    """A validated pendulum case: its initial state, the MSM's inversion and the timestep, and
    the data file to compare with, if any (`harness.runs.data`)."""

    scaled: ScaledCase[PendulumParams, PendulumAmplitudes | PendulumState]
    options: PendulumOptions
    state: PendulumState
    inversion: PendulumInversion
    msm_reason: str
    turning: TurningPoint
    timestep: Timestep
    data: ExternalData | None = None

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

    @property
    def shortest_period(self) -> float:
        """The shorter linear period, longitudinal or swing (`linear_periods`)."""
        return min(linear_periods(self.params.chain, self.params.w))

    @property
    def signals(self) -> tuple[str, ...]:
        """The compared signals: z1, z2, phi."""
        return SIGNALS


@dataclasses.dataclass(frozen=True)
class PendulumDetails:
    """The pendulum's own figures of a run.

    Attributes
    ----------
    measured_periods : dict
        source -> {"z": T_z, "phi": T_phi} measured on each source by the frequency estimator,
        with uncertainty and the crossings' cross-check (`harness.compare.metrics.MeasuredPeriod`;
        a data file's on its samples, NaN where it lacks the signal).
    junction_residual : float
        The reference's largest violation of the balance (36) on the grid.
    waveform_errors : dict or None
        max |source - reference| per signal of the MSM with its phases advanced at the
        reference's measured frequencies 2 pi / T_z and 2 pi / T_phi
        (`PendulumMsmSolution.with_frequencies`): its shape error without phase drift. None
        where the MSM does not apply or a reference period could not be measured.
    formula_periods : dict or None
        The MSM's own 2 pi/(Gamma1 + Gamma2) and 2 pi/(Gamma5 + Gamma6), {"z": ..., "phi": ...}.
    """

    measured_periods: dict[str, dict[str, MeasuredPeriod]]
    junction_residual: float
    waveform_errors: dict[str, float] | None = None
    formula_periods: dict[str, float] | None = None

    @property
    def periods(self) -> dict[str, dict[str, float]]:
        """source -> {"z": T_z, "phi": T_phi}: the measured values, plus "msm_formula"."""
        values = {s: {m: p.value for m, p in motions.items()} for s, motions in self.measured_periods.items()}
        return values | ({"msm_formula": dict(self.formula_periods)} if self.formula_periods else {})


PendulumRun = Run[PreparedPendulum, PendulumDetails]


def prepare(scaled: ScaledCase, options: PendulumOptions) -> PreparedPendulum:
    """Validate a case and its options; raises `harness.core.errors.HarnessInputError` subclasses."""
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
    turning = turning_point(params, state, mu=options.mujoco.mu)
    timestep = choose_timestep(params.chain, turning, options.mujoco)
    return PreparedPendulum(scaled, options, state, inversion, reason, turning, timestep)


def _flags(
    prepared: PreparedPendulum, reference_on_grid: Trajectory, details: PendulumDetails, mujoco_solution
) -> tuple[Flag, ...]:
    params, periods = prepared.params, details.periods
    least = [float(np.min(reference_on_grid[f"z{i}"])) + zr for i, zr in enumerate(params.static_elongations, start=1)]
    flags = negative_length_flags(params.rest_lengths, least, unit="L_s")
    swing = float(np.max(np.abs(reference_on_grid["phi"])))
    if not prepared.inversion.applicable:
        flags.append(Flag(FlagKind.MSM_NOT_APPLICABLE, f"MSM not applicable: {prepared.inversion.reason}"))
    elif "msm" not in periods:  # not among the sources
        pass
    elif swing >= math.pi:
        flags.append(
            Flag(
                FlagKind.MSM_OUT_OF_VALIDITY,
                f"MSM outside its validity: the pendulum goes over the top (|phi| reaches {swing:.3g} rad > pi), "
                "and (41)-(43) describe swings about the static point",
            )
        )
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


def with_total(samples: Trajectory) -> Trajectory:
    """``samples`` with z = z1 + z2 (its definition) where both are present: a data file's z, for
    its longitudinal period and amplitude (z is not a compared signal)."""
    if "z" in samples.signals or not {"z1", "z2"} <= set(samples.signals):
        return samples
    return Trajectory(samples.source, samples.t, {**samples.signals, "z": samples["z1"] + samples["z2"]})


def execute(prepared: PreparedPendulum) -> PendulumRun:
    """Run the reference, the MSM and MuJoCo on a prepared case and compare them."""
    from harness.solvers.mujoco.pendulum import pendulum_job

    started = time.perf_counter()
    params, state, t_end = prepared.params, prepared.state, prepared.t_end
    reference = solve_pendulum_reference(params, state, t_end=t_end)
    mujoco_solution = pendulum_job(
        prepared.scaled.physical,
        state=state,
        t_end=t_end,
        options=prepared.options.mujoco,
        turning=prepared.turning,
        timestep=prepared.timestep,
    ).run()
    sources: list[Solution] = [mujoco_solution]
    msm_solution = None
    if prepared.inversion.applicable and prepared.options.msm:
        msm_solution = PendulumMsmSolution.of(
            params, prepared.inversion.amplitudes, t_end=t_end, variant=prepared.options.variant
        )
        sources.insert(0, msm_solution)
    grid = mujoco_solution.samples.t
    data = (with_total(prepared.data.samples),) if prepared.data else ()
    comparison = compare(
        reference,
        sources,
        grid=grid,
        first_period=prepared.swing_period,
        signals=SIGNALS,
        energy=functools.partial(PENDULUM.massless_energy, params),
        position=PENDULUM.position,
        data=data,
    )
    expected = linear_periods(params.chain, params.w)
    measured_periods = {s.source: longitudinal_and_swing_periods(s, expected) for s in (reference, *sources)}
    measured_periods.update(
        {
            samples.source: sampled_periods(samples, dict(zip(("z", "phi"), expected)), order=PENDULUM_ORDER)
            for samples in data
        }
    )
    waveform_errors = formula_periods = None
    if msm_solution is not None:
        formula_periods = {"z": msm_solution.longitudinal_period, "phi": msm_solution.swing_period}
        measured = measured_periods["reference"]
        if all(math.isfinite(measured[m].value) and measured[m].value > 0.0 for m in ("z", "phi")):
            waveform = msm_solution.with_frequencies(
                2.0 * math.pi / measured["z"].value, 2.0 * math.pi / measured["phi"].value, source="msm_waveform"
            )
            waveform_errors = max_abs_difference(waveform.evaluate(grid), comparison.trajectories["reference"], SIGNALS)
    details = PendulumDetails(
        measured_periods=measured_periods,
        junction_residual=float(np.max(reference.junction_residual(grid))),
        waveform_errors=waveform_errors,
        formula_periods=formula_periods,
    )
    return Run(
        system=PENDULUM.name,
        prepared=prepared,
        solutions={solution.source: solution for solution in (reference, *sources)},
        comparison=comparison,
        flags=_flags(prepared, comparison.trajectories["reference"], details, mujoco_solution),
        details=details,
        wall_seconds=time.perf_counter() - started,
    )


#: The pendulum's registration in the runs layer (an entry point of group ``harness.runners``).
RUNNER = Runner(
    system=PENDULUM,
    choices={"variant": Variant.PRINTED},
    make_options=lambda periods, mujoco, *, msm, variant: PendulumOptions(periods=periods, variant=variant, mujoco=mujoco, msm=msm),
    prepare=prepare,
    execute=execute,
    prepared_type=PreparedPendulum,
)
