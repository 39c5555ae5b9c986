"""One oscillator run: the three sources solved from one case and compared (`harness.runs.base`)."""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import numpy as np

from harness.compare.comparison import compare
from harness.compare.flags import Flag, FlagKind, divergence_flags, negative_length_flags
from harness.compare.metrics import max_abs_difference
from harness.core.case import ScaledCase
from harness.core.errors import OptionError, ParameterError
from harness.core.laws import FunctionSpring
from harness.core.springs import SeriesChain, TurningPoint
from harness.core.trajectory import Solution
from harness.runs.base import Run, RunOptions
from harness.runs.data import ExternalData
from harness.runs.registry import Runner
from harness.solvers.msm import oscillator as msm
from harness.solvers.mujoco.options import Timestep, choose_timestep
from harness.solvers.reference.oscillator import ReferenceSolution, solve_reference
from harness.systems.oscillator import exact
from harness.solvers.lindstedt import LindstedtSolution
from harness.systems.derivation import derive
from harness.systems.oscillator.chain import ChainParams
from harness.systems.oscillator.params import AmplitudePhase, OscillatorParams, PositionVelocity
from harness.systems.oscillator.system import OSCILLATOR

def signals_of(chain: SeriesChain) -> tuple[str, ...]:
    """The compared signals of a chain: each spring's elongation z1 ... zN, and x
    (``OSCILLATOR.signals`` for the paper's two springs)."""
    return (*(f"z{i}" for i in range(1, len(chain.springs) + 1)), "x")

#: Why a chain other than the paper's has no MSM source.
CHAIN_HAS_NO_MSM = "the MSM (29)-(33) is for the paper's two cubic springs"
#: ... and what stands in.
CHAIN_MSM_REASON = (
    f"{CHAIN_HAS_NO_MSM}; the Lindstedt-Poincare solution derived for these springs is the formula source ('derived')"
)
#: The order of the derived source: the frequency to A^2, the waveforms to A^3, as the MSM's second order.
DERIVED_ORDER = 2

#: What we call a poor MSM, judged on measurement, not on the size of its small parameter:
#: a period error over 1 % (a phase drift of 0.06 rad per period) or a waveform-only error over
#: 5 % of the amplitude. Measured (`harness run oscillator --preset ...`): Fig. 2(a) has a
#: period error of 8.5 %, Fig. 2(b) 0.73 % with waveform error 0.3 %.
MSM_POOR_PERIOD_ERROR = 0.01
MSM_POOR_WAVEFORM_ERROR = 0.05


@dataclasses.dataclass(frozen=True)
class OscillatorOptions(RunOptions):
    """How to run an oscillator case: `RunOptions` (``periods`` counts exact, quadrature,
    periods) and the MSM's order.

    Attributes
    ----------
    msm_order : msm.MsmOrder
        Second order (29)-(30) as printed, or the first-order truncation.
    """

    msm_order: msm.MsmOrder = msm.MsmOrder.SECOND


@dataclasses.dataclass(frozen=True)
class PreparedOscillator:
    """A validated case: initial state in both forms, the exact motion and the timestep, and the
    data file to compare with, if any (`harness.runs.data`)."""

    scaled: ScaledCase[OscillatorParams | ChainParams, AmplitudePhase | PositionVelocity]
    options: OscillatorOptions
    chain: SeriesChain
    state: PositionVelocity
    inversion: msm.Inversion
    turning: TurningPoint
    exact_period: float
    timestep: Timestep
    data: ExternalData | None = None

    @property
    def t_end(self) -> float:
        return self.options.periods * self.exact_period

    @property
    def shortest_period(self) -> float:
        """The exact period: the motion has one mode."""
        return self.exact_period

    @property
    def signals(self) -> tuple[str, ...]:
        """The compared signals of the chain (`signals_of`)."""
        return signals_of(self.chain)


@dataclasses.dataclass(frozen=True)
class OscillatorDetails:
    """The oscillator's own figures of a run.

    Attributes
    ----------
    waveform_errors : dict or None
        max |source - reference| of the MSM with its phase advanced at the exact frequency.
    msm_period_eq33 : float or None
        T of eq. (33).
    mujoco_predicted_period, mujoco_predicted_x_error : float
        What a junction of mass mu should cause, to first order (`exact.junction_inertia_time_scale`).
    junction_residual : float
        The reference's largest violation of the balance (6) on the grid.
    msm_reason : str
        Why the MSM applies or not, and what formula source stands in: the one text of the
        summary's MSM line and of the ``msm_not_applicable`` flag (`msm_reason`).
    """

    waveform_errors: dict[str, float] | None
    msm_period_eq33: float | None
    mujoco_predicted_period: float
    mujoco_predicted_x_error: float
    junction_residual: float
    msm_reason: str = ""


OscillatorRun = Run[PreparedOscillator, OscillatorDetails]


def prepare(scaled: ScaledCase, options: OscillatorOptions) -> PreparedOscillator:
    """Validate a case and its options; raises `harness.core.errors.HarnessInputError` subclasses."""
    params = scaled.case.params
    chain = params.chain
    initial = scaled.case.initial
    if isinstance(params, ChainParams):
        if options.msm_order is not msm.MsmOrder.SECOND:
            raise OptionError(
                f"msm_order must be left out for a chain other than the paper's two cubic springs ({CHAIN_HAS_NO_MSM}; "
                f"the formula source is the Lindstedt-Poincare solution derived to order {DERIVED_ORDER}), "
                f"got {options.msm_order.value!r}",
                field="msm_order",
            )
        # The schema gives a general chain a body state only.
        state = initial
        inversion = msm.Inversion(None, CHAIN_MSM_REASON)
    elif isinstance(initial, AmplitudePhase):
        fold = msm.fold_amplitude(params, initial)
        if fold is not None:
            raise ParameterError(
                f"b0 must be < {fold:.4g} at psi0 = {initial.psi0:g}, the fold of eqs. (31)-(32) at lam = "
                f"{params.lam:g}, alpha1 = {params.alpha1:g}, alpha2 = {params.alpha2:g} (beyond it the MSM "
                f"amplitude is the image of no state on its branch; give z0, v0 instead), got {initial.b0!r}",
                field="b0",
            )
        state = msm.initial_state(params, initial)
        inversion = msm.Inversion(initial, "given as (b0, psi0)")
    else:
        state = initial
        inversion = msm.invert_initial_state(params, state)
    turning = exact.turning_point(chain, x0=state.z0, v0=state.v0)
    _check_user_slopes(chain, turning)
    timestep = choose_timestep(chain, turning, options.mujoco)
    return PreparedOscillator(
        scaled=scaled,
        options=options,
        chain=chain,
        state=state,
        inversion=inversion,
        turning=turning,
        exact_period=exact.period(chain, turning),
        timestep=timestep,
    )


#: Where along each spring's elongation range a user law's slope is checked against its force
#: (`harness.core.laws.FunctionSpring.check_slope`), as fractions from the least to the greatest
#: elongation of the motion: its ends and points between, beyond the fixed points checked when
#: the law is made.
SLOPE_CHECK_POINTS = (0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0)


def _check_user_slopes(chain: SeriesChain, turning: TurningPoint) -> None:
    """Refuse a user law whose slope is not its force's derivative where this motion takes it."""
    for law, low, high in zip(chain.springs, turning.least_elongations, turning.elongations):
        if isinstance(law, FunctionSpring):
            law.check_slope([low + fraction * (high - low) for fraction in SLOPE_CHECK_POINTS])


def derived_source(prepared: PreparedOscillator) -> tuple[LindstedtSolution | None, str | None]:
    """(the Lindstedt-Poincare solution of a general chain (`harness.systems.derivation`, order
    `DERIVED_ORDER`) from the run's start, None), or (None, why there is none: a user law has no
    symbolic form; the truncated initial map may fold)."""
    springs = prepared.scaled.case.params.springs
    expressions = [spring.expression() for spring in springs]
    if None in expressions:
        return None, "a user law given by import path has no symbolic form to derive from"
    derivation = derive(expressions, [spring.k for spring in springs], order=DERIVED_ORDER)
    try:
        return LindstedtSolution.of(derivation, prepared.state, t_end=prepared.t_end), None
    except ParameterError as error:
        return None, str(error)


def msm_reason(prepared: PreparedOscillator, no_derived: str | None) -> str:
    """Why the MSM applies or not (``prepared.inversion.reason``), for a chain whose formula
    source could not be derived (``no_derived`` says why) without claiming that it was."""
    if no_derived is None:
        return prepared.inversion.reason
    return f"{CHAIN_HAS_NO_MSM}; no derived source either: {no_derived}"


def _flags(
    prepared: PreparedOscillator, mujoco_solution, msm_solution, waveform_errors, *, reason: str
) -> tuple[Flag, ...]:
    turning = prepared.turning
    flags = negative_length_flags(prepared.scaled.case.params.rest_lengths, turning.least_elongations, unit="L")
    if not prepared.inversion.applicable:
        flags.append(Flag(FlagKind.MSM_NOT_APPLICABLE, f"MSM not applicable: {reason}"))
    elif msm_solution is not None:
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


def execute(prepared: PreparedOscillator) -> OscillatorRun:
    """Run the reference, the MSM and MuJoCo on a prepared case and compare them."""
    from harness.solvers.mujoco.oscillator import oscillator_job

    started = time.perf_counter()
    options, state = prepared.options, prepared.state
    params = prepared.scaled.case.params
    reference = solve_reference(prepared.chain, x0=state.z0, v0=state.v0, t_end=prepared.t_end)
    mujoco_solution = oscillator_job(
        prepared.scaled.physical,
        x0=state.z0,
        v0=state.v0,
        t_end=prepared.t_end,
        options=options.mujoco,
        turning=prepared.turning,
        timestep=prepared.timestep,
    ).run()
    sources: list[Solution] = [mujoco_solution]
    msm_solution = waveform = no_derived = None
    if isinstance(params, ChainParams) and options.msm:
        derived, no_derived = derived_source(prepared)
        sources = [derived, mujoco_solution] if derived is not None else sources
    if prepared.inversion.applicable and options.msm:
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
        signals=signals_of(prepared.chain),
        energy=functools.partial(OSCILLATOR.massless_energy, params),
        data=(prepared.data.samples,) if prepared.data else (),
    )
    waveform_errors = None
    if waveform is not None:
        waveform_errors = max_abs_difference(waveform.evaluate(grid), comparison.trajectories["reference"], comparison.signals)
    time_scale = exact.junction_inertia_time_scale(prepared.chain, prepared.turning, mu=options.mujoco.mu)
    details = OscillatorDetails(
        waveform_errors=waveform_errors,
        msm_period_eq33=msm.msm_period(params, prepared.inversion.amplitude.b0) if msm_solution else None,
        mujoco_predicted_period=prepared.exact_period * time_scale,
        mujoco_predicted_x_error=predicted_junction_inertia_error(reference, grid, time_scale),
        junction_residual=float(np.max(reference.junction_residual(grid))),
        msm_reason=msm_reason(prepared, no_derived),
    )
    return Run(
        system=OSCILLATOR.name,
        prepared=prepared,
        solutions={solution.source: solution for solution in (reference, *sources)},
        comparison=comparison,
        flags=_flags(prepared, mujoco_solution, msm_solution, waveform_errors, reason=details.msm_reason),
        details=details,
        wall_seconds=time.perf_counter() - started,
    )


#: The oscillator's registration in the runs layer (an entry point of group ``harness.runners``).
RUNNER = Runner(
    system=OSCILLATOR,
    choices={"msm_order": msm.MsmOrder.SECOND},
    make_options=lambda periods, mujoco, *, msm, msm_order: OscillatorOptions(
        periods=periods, msm_order=msm_order, mujoco=mujoco, msm=msm
    ),
    prepare=prepare,
    execute=execute,
    prepared_type=PreparedOscillator,
)
