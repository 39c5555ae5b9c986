"""The oscillator's MSM period (33) and waveform (29)-(30) against the exact motion, over parameter planes.

Every point is the motion started from the MSM's own initial state (31)-(32) at psi0 = 0
(v0 = 0), so every source has the same amplitude and only the period and the waveform are
compared. At each point (`solve_point`):

- the fold of (31)-(32) along psi0 = 0 (`msm.fold_amplitude`); at or beyond it the MSM has no
  state to start from and the point is masked;
- T_33 (`msm.msm_period`), the exact period by quadrature (`exact.period`) and the next-order
  corrected period T_33 / (1 + C b0^4) (`asymptotics.improved_period`);
- optionally the waveform-only error: max |x_msm - x_ref| / A over some periods, the MSM's
  phase advanced at the exact frequency (`MsmSolution.with_frequency`, as `harness run` does),
  against a reference solve (`solve_reference`): the expensive part, so points go through
  `harness.studies.sweep.sweep`.

The planes are Fig. 3 (alpha1, alpha2), Fig. 4 (lam) and two slices of (alpha, lam, b0) for
the validity maps (`Slice`); `column_summary` and `improvement_summary` reduce a map to where
each error crosses 1 % and 10 %, and how well C b0^4 predicts the error of (33). Fig. 4's
extrema and its fold in lam are root-solved on the closed forms (33) and (31) (`fig4_extrema`),
not read off the grid.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import enum
import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy import optimize

from harness.solvers.msm import oscillator as msm
from harness.solvers.reference.oscillator import solve_reference
from harness.studies.sweep import sweep
from harness.systems.oscillator import asymptotics, exact
from harness.systems.oscillator.params import (
    PRESETS,
    AmplitudePhase,
    OscillatorParams,
    PositionVelocity,
)

#: Fig. 3's caption: lam = 1.0, b0 = 0.8 (psi0 = 0 as in Fig. 4). The paper gives no alpha
#: range; 0..2 each covers both presets' alphas.
FIG3_LAM, FIG3_B0, FIG3_ALPHA_MAX = 1.0, 0.8, 2.0
#: Fig. 4's caption: alpha1 = 0.8, alpha2 = 1.4, b0 = 0.1, psi0 = 0. The paper gives no lam
#: range; 0.1..10 (log) spans both presets' lam (0.1 and 8).
FIG4_ALPHA1, FIG4_ALPHA2, FIG4_B0, FIG4_LAM_RANGE = 0.8, 1.4, 0.1, (0.1, 10.0)
#: The b0 axis of the validity maps: from where (33) is exact to 1e-8 to where alpha b0^2 ~ 1.
VALIDITY_B0_RANGE = (0.01, 1.0)
#: The error levels of every contour and crossing: a period error of 1 % is a phase drift of
#: 0.06 rad per period (`harness.runs.oscillator.MSM_POOR_PERIOD_ERROR`).
LEVELS = (0.01, 0.1)
#: |e / (C b0^4) - 1| beyond which C b0^4 is said to stop predicting the error of (33).
PREDICTION_TOLERANCE = 0.1
#: Samples per period of the waveform comparison; the sampled maximum of a smooth periodic
#: difference then falls short of the true one by ~(pi / 128)^2 / 2 = 3e-4 of itself at most.
WAVEFORM_SAMPLES_PER_PERIOD = 128
#: Phase samples over which the MSM's own amplitude max |x(theta)| is taken (same bound).
AMPLITUDE_SAMPLES = 1024


@dataclasses.dataclass(frozen=True)
class PointSpec:
    """One point: the springs, the MSM amplitude b0 (psi0 = 0) and how many exact periods of
    reference to compare the waveform over (0: no reference solve)."""

    params: OscillatorParams
    b0: float
    waveform_periods: float = 0.0

    def __post_init__(self) -> None:
        if not self.waveform_periods >= 0.0:
            raise ValueError(f"waveform_periods must be >= 0, got {self.waveform_periods!r}")


@dataclasses.dataclass(frozen=True)
class PointResult:
    """What `solve_point` measures at one point; NaN where a quantity does not exist.

    Attributes
    ----------
    spec : PointSpec
    fold : float or None
        The b where (31)-(32) fold along psi0 = 0, if at or below b0 (the point is masked).
    eq33_period : float
        T_33, defined everywhere.
    exact_period : float
        The exact period of the motion from (31)-(32); NaN when folded.
    improved_period : float
        T_33 / (1 + C b0^4); NaN when folded or where 1 + C b0^4 <= 0.
    amplitude : float
        The exact amplitude of x, which is z0 of (31) as v0 = 0; NaN when folded.
    msm_amplitude : float
        max |x| of (29) + (30) over a period: the MSM's own amplitude (Fig. 4's A).
    waveform_error : float
        max |x_msm - x_ref| / amplitude, the MSM's phase at the exact frequency; NaN when
        folded or not asked for.
    shortest_spring_length : float
        The least length, natural length plus least elongation, of either spring over the motion,
        unit L, with the natural lengths of ``spec.params`` (L10 = l1_fraction L; the paper gives
        neither length): < 0 where the spring would be compressed past zero length (`harness run`
        flags it, `negative_spring_length`). NaN when folded.
    """

    spec: PointSpec
    fold: float | None
    eq33_period: float
    exact_period: float
    improved_period: float
    amplitude: float
    msm_amplitude: float
    waveform_error: float
    shortest_spring_length: float = float("nan")

    @property
    def folded(self) -> bool:
        return self.fold is not None

    @property
    def period_error(self) -> float:
        """(T_33 - T) / T."""
        return self.eq33_period / self.exact_period - 1.0

    @property
    def improved_error(self) -> float:
        """(T_improved - T) / T."""
        return self.improved_period / self.exact_period - 1.0

    @property
    def predicted_error(self) -> float:
        """C b0^4, the leading term of `period_error`."""
        return asymptotics.period_error_coefficient(self.spec.params) * self.spec.b0**4


def _msm_amplitude(params: OscillatorParams, b0: float) -> float:
    theta = np.linspace(0.0, 2.0 * math.pi, AMPLITUDE_SAMPLES, endpoint=False)
    z1, z2, _, _ = msm.MsmCoefficients.of(params, b0).state(theta, 1.0)
    return float(np.max(np.abs(z1 + z2)))


def _waveform_error(
    params: OscillatorParams, amplitude: AmplitudePhase, state: PositionVelocity, period: float, periods: float
) -> float:
    t_end = periods * period
    reference = solve_reference(params.chain, x0=state.z0, v0=state.v0, t_end=t_end)
    waveform = msm.MsmSolution.of(params, amplitude, t_end=t_end).with_frequency(2.0 * math.pi / period, source="msm_waveform")
    grid = np.linspace(0.0, t_end, math.ceil(periods * WAVEFORM_SAMPLES_PER_PERIOD) + 1)
    difference = np.abs(waveform.evaluate(grid)["x"] - reference.evaluate(grid)["x"])
    return float(np.max(difference)) / reference.turning.x


def solve_point(spec: PointSpec) -> PointResult:
    """Measure one point (module docstring); module-level so that `sweep` can ship it to workers."""
    params, b0 = spec.params, spec.b0
    amplitude = AmplitudePhase(b0, 0.0)
    eq33 = msm.msm_period(params, b0)
    fold = msm.fold_amplitude(params, amplitude)
    nan = float("nan")
    if fold is not None:
        return PointResult(spec, fold, eq33, nan, nan, nan, _msm_amplitude(params, b0), nan)
    state = msm.initial_state(params, amplitude)
    turning = exact.turning_point(params.chain, x0=state.z0, v0=state.v0)
    period = exact.period(params.chain, turning)
    improved = (
        asymptotics.improved_period(params, b0, eq33_period=eq33)
        if asymptotics.next_order_frequency_factor(params, b0) > 0.0
        else nan
    )
    waveform = _waveform_error(params, amplitude, state, period, spec.waveform_periods) if spec.waveform_periods else nan
    # As `harness run` flags a spring compressed past zero length (`harness.runs.oscillator`).
    shortest = min(rest + z for rest, z in zip(params.rest_lengths, turning.least_elongations))
    return PointResult(spec, None, eq33, period, improved, turning.x, _msm_amplitude(params, b0), waveform, shortest)


@dataclasses.dataclass(frozen=True)
class PeriodMap:
    """Points on a grid of two axes, ``points[iy][ix]`` at (``x[ix]``, ``y[iy]``).

    Attributes
    ----------
    x_name, y_name : str
        What the axes are ("alpha1", "lam", "b0", ...).
    x, y : tuple of float
    points : tuple of tuple of PointResult
    """

    x_name: str
    y_name: str
    x: tuple[float, ...]
    y: tuple[float, ...]
    points: tuple[tuple[PointResult, ...], ...]

    def field(self, name: str) -> np.ndarray:
        """The attribute or property ``name`` of every point, shape (len(y), len(x))."""
        return np.array([[getattr(point, name) for point in row] for row in self.points], dtype=float)

    @property
    def folded(self) -> np.ndarray:
        return np.array([[point.folded for point in row] for row in self.points])


def _map(
    x_name: str,
    x: Sequence[float],
    y_name: str,
    y: Sequence[float],
    spec_at,
    *,
    executor: concurrent.futures.Executor | None,
    label: str,
) -> PeriodMap:
    specs = [spec_at(xi, yi) for yi in y for xi in x]
    results = sweep(solve_point, specs, executor=executor, label=label)
    rows = tuple(tuple(results[i * len(x) : (i + 1) * len(x)]) for i in range(len(y)))
    return PeriodMap(x_name, y_name, tuple(map(float, x)), tuple(map(float, y)), rows)


def fig3_map(*, points: int, executor: concurrent.futures.Executor | None = None) -> PeriodMap:
    """Fig. 3: T against (alpha1, alpha2) on a ``points`` x ``points`` grid over [0, 2]^2."""
    if points < 2:
        raise ValueError(f"points must be >= 2, got {points!r}")
    alphas = np.linspace(0.0, FIG3_ALPHA_MAX, points)

    def spec(alpha1: float, alpha2: float) -> PointSpec:
        return PointSpec(OscillatorParams(lam=FIG3_LAM, alpha1=float(alpha1), alpha2=float(alpha2)), FIG3_B0)

    return _map("alpha1", alphas, "alpha2", alphas, spec, executor=executor, label="fig3")


def _fig4_params(lam: float) -> OscillatorParams:
    return OscillatorParams(lam=lam, alpha1=FIG4_ALPHA1, alpha2=FIG4_ALPHA2)


def fig4_curve(*, points: int, executor: concurrent.futures.Executor | None = None) -> tuple[PointResult, ...]:
    """Fig. 4: T and A against lam, ``points`` values log-spaced over `FIG4_LAM_RANGE`."""
    if points < 2:
        raise ValueError(f"points must be >= 2, got {points!r}")
    specs = [PointSpec(_fig4_params(float(lam)), FIG4_B0) for lam in np.geomspace(*FIG4_LAM_RANGE, points)]
    return tuple(sweep(solve_point, specs, executor=executor, label="fig4"))


#: Log-spaced points over `FIG4_LAM_RANGE` on which the signs of dT/dlam, dA/dlam and of the
#: fold's distance are scanned before each change is refined by `brentq`. (33) and (31) are
#: rational in lam of low degree (dT33/dlam has the sign of alpha2 - alpha1 lam^2 (2 lam + 3),
#: dz0/dlam is quadratic in lam): each derivative has one zero in lam > 0, so no two zeros lie
#: within the scan's spacing of 0.23 % in lam, where they would cancel unseen.
FIG4_SCAN = 2001
#: Relative step h / lam of the central difference (f(lam + h) - f(lam - h)) / 2h by which the
#: derivatives are taken. Its error h^2 |f'''| / 6 + eps |f| / h moves a located zero by that
#: over |f''|: measured against the closed-form zeros (tests/test_fig4_extrema.py), 1.6e-9
#: relative for T, whose f'' carries a factor b0^2, and 1.2e-11 for A. No step from 1e-6 to
#: 1e-3 does better than 3e-10 for T (rounding below 1e-5, truncation above).
FIG4_DIFFERENCE_STEP = 1e-5


class Fig4Quantity(enum.Enum):
    """A curve of Fig. 4 at alpha1 = `FIG4_ALPHA1`, alpha2 = `FIG4_ALPHA2`, b0 = `FIG4_B0`, psi0 = 0.

    PERIOD: T of (33). AMPLITUDE: A = z0 of (31), which is x(0) of (29)-(30) and the MSM's
    max |x| wherever theta = 0 is the largest |x| of the period (`CurveSummary`'s
    ``amplitude_mismatch`` measures how far the sampled max |x| lies from it).
    """

    PERIOD = "T"
    AMPLITUDE = "A"

    def at(self, lam: float) -> float:
        """The quantity at ``lam``."""
        params = _fig4_params(lam)
        if self is Fig4Quantity.PERIOD:
            return msm.msm_period(params, FIG4_B0)
        return msm.initial_state(params, AmplitudePhase(FIG4_B0, 0.0)).z0

    def derivative(self, lam: float) -> float:
        """d/dlam by a central difference of step `FIG4_DIFFERENCE_STEP` lam."""
        h = FIG4_DIFFERENCE_STEP * lam
        return (self.at(lam + h) - self.at(lam - h)) / (2.0 * h)


class ExtremumKind(enum.Enum):
    MAX = "max"
    MIN = "min"


@dataclasses.dataclass(frozen=True)
class Extremum:
    """Where d(quantity)/dlam = 0 along Fig. 4, and the quantity there."""

    quantity: Fig4Quantity
    kind: ExtremumKind
    lam: float
    value: float


@dataclasses.dataclass(frozen=True)
class Fig4Extrema:
    """The extrema of Fig. 4's curves and its fold, each located by a root solve (`fig4_extrema`).

    Attributes
    ----------
    fold_lam : float or None
        The smallest lam of `FIG4_LAM_RANGE` at which b0 reaches the fold of (31) along
        psi0 = 0; beyond it the MSM has no state to start from and the curves are masked.
        None if b0 lies below the fold over the whole range.
    extrema : tuple of Extremum
        The zeros of a derivative below ``fold_lam``, in increasing lam: the extrema of the curves.
    beyond_fold : tuple of Extremum
        The zeros at or beyond ``fold_lam``. (33) and (31) still give numbers there, but no
        motion of the MSM does: these are not extrema of Fig. 4's curves.
    """

    fold_lam: float | None
    extrema: tuple[Extremum, ...]
    beyond_fold: tuple[Extremum, ...]


def _sign_changes(function: Callable[[float], float], grid: np.ndarray, *, rtol: float = 1e-13) -> list[tuple[float, float]]:
    """(zero, ``function`` at the grid point below it) for each sign change of ``function`` on
    ``grid``, the zero refined by `brentq` (xtol 1e-14, ``rtol``)."""
    values = np.array([function(float(x)) for x in grid])
    changes = np.flatnonzero(np.sign(values[:-1]) != np.sign(values[1:]))
    return [(float(optimize.brentq(function, grid[i], grid[i + 1], xtol=1e-14, rtol=rtol)), float(values[i])) for i in changes]


def _fold_distance(lam: float) -> float:
    """1 / b_fold^2 - 1 / b0^2 with b_fold of `msm.fold_of_first_equation`: >= 0 exactly where b0
    is at or beyond the fold. Where (31) does not fold, 1 / b_fold^2 is taken as 0, its limit as
    the fold recedes, so that the function is continuous in lam (b_fold itself jumps to infinity)."""
    fold = msm.fold_of_first_equation(_fig4_params(lam))
    return (0.0 if fold is None else fold[0] ** -2) - FIG4_B0**-2


def fig4_extrema() -> Fig4Extrema:
    """Fig. 4's extrema of T and A, and its fold in lam, by `brentq` over `FIG4_LAM_RANGE`.

    Each sign change of `Fig4Quantity.derivative` on `FIG4_SCAN` log-spaced lam brackets a zero
    (a maximum where the derivative falls through it). The fold is the first sign change of
    `_fold_distance`, where b0 = b_fold of (31): the lam from which `msm.fold_amplitude`, and so
    the report, masks the curve (tests/test_fig4_extrema.py checks that the two agree).
    """
    grid = np.geomspace(*FIG4_LAM_RANGE, FIG4_SCAN)
    folds = _sign_changes(_fold_distance, grid)
    fold_lam = folds[0][0] if folds else None
    zeros = sorted(
        (
            Extremum(quantity, ExtremumKind.MAX if below > 0.0 else ExtremumKind.MIN, lam, quantity.at(lam))
            for quantity in Fig4Quantity
            for lam, below in _sign_changes(quantity.derivative, grid)
        ),
        key=lambda extremum: extremum.lam,
    )
    before = tuple(e for e in zeros if fold_lam is None or e.lam < fold_lam)
    return Fig4Extrema(fold_lam, before, tuple(zeros[len(before) :]))


class Slice(enum.Enum):
    """A plane through (alpha1, alpha2, lam, b0) for the validity maps; b0 is always one axis.

    LAMBDA: (b0, lam) at Fig. 2(a)'s and Fig. 4's alpha1 = 0.8, alpha2 = 1.4, lam in [0.1, 10].
    ALPHA: (b0, alpha) with alpha1 = alpha2 = alpha at Fig. 3's lam = 1, alpha in [0.1, 10].
    """

    LAMBDA = "lam"
    ALPHA = "alpha"

    @property
    def axis(self) -> str:
        return self.value

    def params(self, value: float) -> OscillatorParams:
        if self is Slice.LAMBDA:
            return OscillatorParams(lam=value, alpha1=FIG4_ALPHA1, alpha2=FIG4_ALPHA2)
        return OscillatorParams(lam=FIG3_LAM, alpha1=value, alpha2=value)

    @property
    def description(self) -> str:
        if self is Slice.LAMBDA:
            return f"(b0, lam) at alpha1 = {FIG4_ALPHA1:g}, alpha2 = {FIG4_ALPHA2:g}"
        return f"(b0, alpha) with alpha1 = alpha2 = alpha at lam = {FIG3_LAM:g}"


#: The range of each slice's other axis (log-spaced).
SLICE_RANGES = {Slice.LAMBDA: (0.1, 10.0), Slice.ALPHA: (0.1, 10.0)}
#: Log-spaced points on which C's sign is scanned along a slice before each change is refined;
#: C is a rational function of low degree, so its zeros are far further apart than this.
_ZERO_SCAN = 2001


def coefficient_zeros(plane: Slice) -> tuple[float, ...]:
    """Where C (`asymptotics.period_error_coefficient`) vanishes along the slice's other axis: there
    the error of (33) is O(b0^6) and e / (C b0^4) is no measure of the b0^4 term."""

    def coefficient(value: float) -> float:
        return asymptotics.period_error_coefficient(plane.params(value))

    return tuple(zero for zero, _ in _sign_changes(coefficient, np.geomspace(*SLICE_RANGES[plane], _ZERO_SCAN), rtol=1e-12))


def validity_map(
    plane: Slice,
    *,
    b0_points: int,
    other_points: int,
    periods: float,
    executor: concurrent.futures.Executor | None = None,
) -> PeriodMap:
    """Period and waveform errors over a `Slice`: x is b0 (log), y the slice's other axis (log)."""
    if b0_points < 2 or other_points < 2:
        raise ValueError(f"b0_points and other_points must be >= 2, got {b0_points!r}, {other_points!r}")
    if not periods > 0.0:
        raise ValueError(f"periods must be > 0, got {periods!r}")

    def spec(b0: float, value: float) -> PointSpec:
        return PointSpec(plane.params(float(value)), float(b0), periods)

    return _map(
        "b0",
        np.geomspace(*VALIDITY_B0_RANGE, b0_points),
        plane.axis,
        np.geomspace(*SLICE_RANGES[plane], other_points),
        spec,
        executor=executor,
        label=f"MSM validity {plane.axis}",
    )


def first_crossing(axis: Sequence[float], values: Sequence[float], level: float) -> float:
    """The smallest ``axis`` value (increasing) at which |value| reaches ``level``, interpolated
    linearly in log axis between the grid points around it; axis[0] if already there at the
    first point, NaN if never (NaN values, masked points, are skipped)."""
    axis, values = np.asarray(axis, dtype=float), np.abs(np.asarray(values, dtype=float))
    valid = np.isfinite(values)
    axis, values = axis[valid], values[valid]
    above = np.flatnonzero(values >= level)
    if above.size == 0:
        return float("nan")
    i = int(above[0])
    if i == 0:
        return float(axis[0])
    fraction = (level - values[i - 1]) / (values[i] - values[i - 1])
    return float(math.exp(math.log(axis[i - 1]) + fraction * (math.log(axis[i]) - math.log(axis[i - 1]))))


@dataclasses.dataclass(frozen=True)
class ColumnSummary:
    """Along b0 at one value of a slice's other axis: where each error crosses `LEVELS`.

    Attributes
    ----------
    value : float
        lam or alpha.
    coefficient : float
        C of `asymptotics.period_error_coefficient`.
    fold : float
        Where (31)-(32) fold (`msm.fold_amplitude` at the first masked b0), NaN if no b0 of
        the grid is masked.
    ratio_at_smallest_b0 : float
        e / (C b0^4) at the smallest b0 of the grid.
    prediction_stops : float
        The b0 (`first_crossing`) where |e / (C b0^4) - 1| reaches `PREDICTION_TOLERANCE`.
    eq33_crossings, improved_crossings, waveform_crossings : tuple of float
        The b0 where |e_33|, |e_improved| and the waveform-only error reach each of `LEVELS`.
    """

    value: float
    coefficient: float
    fold: float
    ratio_at_smallest_b0: float
    prediction_stops: float
    eq33_crossings: tuple[float, ...]
    improved_crossings: tuple[float, ...]
    waveform_crossings: tuple[float, ...]


def column_summaries(period_map: PeriodMap) -> tuple[ColumnSummary, ...]:
    """A `ColumnSummary` for each row of a validity map (its x axis is b0)."""
    if period_map.x_name != "b0":
        raise ValueError(f"the map's x axis must be b0, got {period_map.x_name!r}")
    b0 = np.array(period_map.x)
    errors, improved, waveform = (period_map.field(n) for n in ("period_error", "improved_error", "waveform_error"))
    ratios = errors / period_map.field("predicted_error")
    summaries = []
    for row, value in enumerate(period_map.y):
        folds = [point.fold for point in period_map.points[row] if point.fold is not None]
        summaries.append(
            ColumnSummary(
                value=value,
                coefficient=asymptotics.period_error_coefficient(period_map.points[row][0].spec.params),
                fold=folds[0] if folds else float("nan"),
                ratio_at_smallest_b0=float(ratios[row, 0]),
                prediction_stops=first_crossing(b0, ratios[row] - 1.0, PREDICTION_TOLERANCE),
                eq33_crossings=tuple(first_crossing(b0, errors[row], level) for level in LEVELS),
                improved_crossings=tuple(first_crossing(b0, improved[row], level) for level in LEVELS),
                waveform_crossings=tuple(first_crossing(b0, waveform[row], level) for level in LEVELS),
            )
        )
    return tuple(summaries)


@dataclasses.dataclass(frozen=True)
class ErrorSummary:
    """One error field of a map (NaN where masked or undefined).

    Attributes
    ----------
    median, max : float
        Of |error| over the points where it exists.
    max_at : tuple of float
        (x, y) of the largest.
    within : tuple of float
        Share of the whole grid (masked points count as outside) where |error| < each of
        `LEVELS`: the area inside each contour, in the map's coordinates.
    negative_fraction : float
        Share of the points where it exists at which the error is < 0 (a period: too short).
    """

    median: float
    max: float
    max_at: tuple[float, float]
    within: tuple[float, ...]
    negative_fraction: float


def error_summary(period_map: PeriodMap, name: str) -> ErrorSummary:
    """`ErrorSummary` of the field ``name`` ("period_error", "improved_error", "waveform_error")."""
    values = period_map.field(name)
    exists = np.isfinite(values)
    if not exists.any():
        raise ValueError(f"the map has no point where {name} exists")
    iy, ix = np.unravel_index(int(np.nanargmax(np.abs(values))), values.shape)
    return ErrorSummary(
        median=float(np.nanmedian(np.abs(values))),
        max=float(abs(values[iy, ix])),
        max_at=(period_map.x[ix], period_map.y[iy]),
        # NaN compares False: outside every contour.
        within=tuple(float(np.mean(np.abs(values) < level)) for level in LEVELS),
        negative_fraction=float(np.mean(values[exists] < 0.0)),
    )


@dataclasses.dataclass(frozen=True)
class ImprovementSummary:
    """How much the corrected period gains over (33) on a map.

    Attributes
    ----------
    median_ratio, max_ratio : float
        Of |e_improved| / |e_33| over the points where both exist.
    max_ratio_at : tuple of float
        (x, y) of the largest ratio.
    undefined : int
        Unmasked points where 1 + C b0^4 <= 0 (no corrected period).
    masked_fraction : float
        Share of the grid beyond the fold.
    """

    median_ratio: float
    max_ratio: float
    max_ratio_at: tuple[float, float]
    undefined: int
    masked_fraction: float


def improvement_summary(period_map: PeriodMap) -> ImprovementSummary:
    errors = np.abs(period_map.field("period_error"))
    improved = np.abs(period_map.field("improved_error"))
    folded = period_map.folded
    both = np.isfinite(errors) & np.isfinite(improved) & (errors > 0.0)
    if not both.any():
        raise ValueError("the map has no point where both period errors exist")
    ratios = np.where(both, improved / np.where(both, errors, 1.0), np.nan)
    iy, ix = np.unravel_index(int(np.nanargmax(ratios)), ratios.shape)
    return ImprovementSummary(
        median_ratio=float(np.nanmedian(ratios)),
        max_ratio=float(ratios[iy, ix]),
        max_ratio_at=(period_map.x[ix], period_map.y[iy]),
        undefined=int(np.sum(~folded & ~np.isfinite(improved))),
        masked_fraction=float(np.mean(folded)),
    )


@dataclasses.dataclass(frozen=True)
class CurveSummary:
    """Fig. 4's curves against lam, reduced.

    Attributes
    ----------
    first_folded_lam, fold_there : float
        The smallest lam of the grid at which b0 lies beyond the fold, and the fold's b there
        (NaN, NaN if none).
    masked_fraction : float
        Share of the lam grid beyond the fold.
    max_error, max_error_lam : float
        The largest |T_33 - T| / T and its lam.
    crossings : tuple of float
        The lam (`first_crossing`) where |T_33 - T| / T first reaches each of `LEVELS`.
    amplitude_mismatch : float
        max |A_msm / z0 - 1| over the unmasked lam: how far the MSM's own amplitude is from the
        shared initial displacement z0 of (31), the amplitude of every source.
    """

    first_folded_lam: float
    fold_there: float
    masked_fraction: float
    max_error: float
    max_error_lam: float
    crossings: tuple[float, ...]
    amplitude_mismatch: float


def curve_summary(points: Sequence[PointResult]) -> CurveSummary:
    """`CurveSummary` of `fig4_curve`'s points (in increasing lam)."""
    lam = np.array([point.spec.params.lam for point in points])
    errors = np.array([point.period_error for point in points])
    folded = [point for point in points if point.folded]
    exact_period = np.array([point.exact_period for point in points])
    unmasked = np.isfinite(exact_period)
    if not unmasked.any():
        raise ValueError("the curve must have a point below the fold, got none")
    msm_amplitude = np.array([point.msm_amplitude for point in points])
    i = int(np.nanargmax(np.abs(errors)))
    return CurveSummary(
        first_folded_lam=folded[0].spec.params.lam if folded else float("nan"),
        fold_there=folded[0].fold if folded else float("nan"),
        masked_fraction=len(folded) / len(points),
        max_error=float(abs(errors[i])),
        max_error_lam=float(lam[i]),
        crossings=tuple(first_crossing(lam, errors, level) for level in LEVELS),
        amplitude_mismatch=float(np.max(np.abs(msm_amplitude[unmasked] / np.array([p.amplitude for p in points])[unmasked] - 1.0))),
    )


def preset_points(names: Sequence[str], *, periods: float) -> dict[str, PointResult]:
    """`solve_point` at the presets ``names`` (their scenario files' b0, psi0 = 0 required)."""
    results = {}
    for name in names:
        case = PRESETS[name]
        if not isinstance(case.initial, AmplitudePhase) or case.initial.psi0 != 0.0:
            raise ValueError(f"preset {name} must start from (b0, psi0 = 0), got {case.initial!r}")
        results[name] = solve_point(PointSpec(case.params, case.initial.b0, periods))
    return results
