"""The pendulum's MSM periods (41)-(43) against the reference, over lam and w (Figs. 7, 8) and a validity map.

Every point (`solve_point`) starts the reference from the state that the chosen variant of
(41)-(43) gives the amplitudes (a10, a20) at tau = 0 (psi10 = psi20 = 0): the two variants
share their periods 2 pi / (Gamma1 + Gamma2) and 2 pi / (Gamma5 + Gamma6) (`Gammas.of`) but not
their start, so each variant's formula is compared with the reference run from its own start.
At each point:

- the formula periods T_z, T_phi;
- the reference's periods over `PERIODS` swings 2 pi / w, measured by the frequency estimator
  with their uncertainty (`harness.compare.metrics.longitudinal_and_swing_periods`);
- the waveform-only error: the variant's (41)-(43) with the reference's measured frequencies
  (`PendulumMsmSolution.with_frequencies`) against the reference, max |difference| of z1, z2
  and phi over the run, each relative to the reference's max |signal|;
- optionally MuJoCo's periods (default options: mu = 1e-4, RK4, the automatic timestep).

Near the internal resonance 4 w^2 = 1 the formulas are refused within
`harness.solvers.msm.pendulum.RESONANCE_MARGIN`; the points just outside it are kept, with
the estimator's uncertainty, which grows there (`harness.compare.frequency`).
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import numpy as np

from harness.compare.metrics import MeasuredPeriod, longitudinal_and_swing_periods
from harness.core.errors import ParameterError
from harness.solvers.msm.pendulum import (
    RESONANCE_MARGIN,
    Gammas,
    PendulumMsmSolution,
    Variant,
    initial_state,
)
from harness.solvers.reference.pendulum import solve_pendulum_reference
from harness.studies.sweep import sweep
from harness.systems.pendulum.equations import linear_periods
from harness.systems.pendulum.params import PRESETS, PendulumAmplitudes, PendulumParams, swing_frequency_bound

#: Figs. 7 and 8's caption: alpha1 = 0.35, alpha2 = 0.25, a10 = 0.07, a20 = 0.27, psi = 0.
ALPHA1, ALPHA2 = 0.35, 0.25
A10, A20 = 0.07, 0.27
#: Fig. 7 (T against lam) needs a w and Fig. 8 (T against w) a lam; the paper states neither:
#: we take Fig. 6's, w = 0.7 (our choice, ERRATA item 11) and lam = 2.5.
FIG6 = PRESETS["fig6"].params
FIG7_W, FIG8_LAM = FIG6.w, FIG6.lam
#: The paper gives no ranges: lam over 0.2..6 (log) around Fig. 6's 2.5; w from 0.3 (a run of 10 swings is 1/w long) to 0.98,
#: inside the bound where the natural length vanishes (1.04-1.07 over these lam).
LAM_RANGE = (0.2, 6.0)
W_RANGE = (0.3, 0.98)
#: The common amplitude scale s of the validity map, (a10, a20) = s (0.07, 0.27).
SCALE_RANGE = (0.125, 2.0)
#: Length of every run, in swing periods 2 pi / w (as `harness run pendulum`).
PERIODS = 10.0
#: Waveform comparison grid: points per unit of tau (the fastest line of (41)-(43), ~ 3 Omega,
#: then gets >= 6 samples per period; the sampled maximum falls short by ~ (pi / 6)^2 / 2 at worst
#: for that weak line, ~ (pi / 20)^2 / 2 = 1 % for the fundamentals).
WAVEFORM_POINTS_PER_UNIT_TIME = 20
#: Error levels of the contours: a period error of 1 % is a phase drift of 0.06 rad per period.
LEVELS = (0.01, 0.1)


@dataclasses.dataclass(frozen=True)
class PendulumPoint:
    """One case: parameters, amplitudes (psi10 = psi20 = 0), variant, and whether MuJoCo runs."""

    lam: float
    w: float
    a10: float
    a20: float
    variant: Variant
    mujoco: bool = False

    @property
    def params(self) -> PendulumParams:
        return PendulumParams(lam=self.lam, alpha1=ALPHA1, alpha2=ALPHA2, w=self.w)

    @property
    def amplitudes(self) -> PendulumAmplitudes:
        return PendulumAmplitudes(self.a10, self.a20)


@dataclasses.dataclass(frozen=True)
class PointResult:
    """What `solve_point` measured (module docstring).

    Attributes
    ----------
    point : PendulumPoint
    formula : dict
        {"z": T_z, "phi": T_phi} of (41)-(43).
    reference, mujoco : dict
        {"z": MeasuredPeriod, "phi": MeasuredPeriod}; ``mujoco`` is None unless asked for.
    waveform_errors : dict
        max |waveform-only - reference| / max |reference| per signal (z1, z2, phi).
    no_state : str or None
        Why there is no motion to measure (the variant maps the amplitudes to no valid state,
        e.g. phi0 beyond pi next to 4 w^2 = 1); the measured numbers are then NaN.
    """

    point: PendulumPoint
    formula: dict[str, float]
    reference: dict[str, MeasuredPeriod]
    mujoco: dict[str, MeasuredPeriod] | None
    waveform_errors: dict[str, float]
    no_state: str | None = None

    @property
    def signed_period_errors(self) -> dict[str, float]:
        """(formula - reference) / reference, per motion: > 0 where (41)-(43) give a longer period."""
        return {m: (self.formula[m] - self.reference[m].value) / self.reference[m].value for m in ("z", "phi")}

    @property
    def period_errors(self) -> dict[str, float]:
        """|formula - reference| / reference, per motion."""
        return {m: abs(error) for m, error in self.signed_period_errors.items()}

    @property
    def relative_uncertainties(self) -> dict[str, float]:
        """The reference periods' uncertainties, relative."""
        return {m: self.reference[m].uncertainty / self.reference[m].value for m in ("z", "phi")}

    @property
    def waveform_error(self) -> float:
        """The largest of `waveform_errors`."""
        return max(self.waveform_errors.values())

    @property
    def resolved(self) -> bool:
        return self.reference["z"].resolved


def formula_periods(params: PendulumParams, amplitudes: PendulumAmplitudes) -> dict[str, float]:
    """{"z": T_z, "phi": T_phi} of (41)-(43): 2 pi / (Gamma1 + Gamma2) and 2 pi / (Gamma5 + Gamma6)
    (`Gammas.of`), the same for both variants."""
    gammas = Gammas.of(params, amplitudes.a10, amplitudes.a20)
    return {"z": 2.0 * math.pi / gammas.longitudinal, "phi": 2.0 * math.pi / gammas.swing}


def solve_point(point: PendulumPoint) -> PointResult:
    """The formula, the reference (and MuJoCo) at ``point`` (module docstring); picklable."""
    params, amplitudes = point.params, point.amplitudes
    formula = formula_periods(params, amplitudes)
    try:
        state = initial_state(params, amplitudes, point.variant)
        if not 1.0 + state.z0 > 0.0:
            raise ParameterError(f"z0 must be > -1 (the radius 1 + z0 must be > 0), got {state.z0!r}")
    except ParameterError as error:
        nan = float("nan")
        unmeasured = {m: MeasuredPeriod(nan, nan, nan, False) for m in ("z", "phi")}
        return PointResult(point, formula, unmeasured, None, dict.fromkeys(("z1", "z2", "phi"), nan), str(error))
    t_end = PERIODS * 2.0 * math.pi / point.w
    expected = linear_periods(params.chain, params.w)
    reference = solve_pendulum_reference(params, state, t_end=t_end)
    measured = longitudinal_and_swing_periods(reference, expected)
    msm = PendulumMsmSolution.of(params, amplitudes, t_end=t_end, variant=point.variant)
    waveform = msm.with_frequencies(
        2.0 * math.pi / measured["z"].value, 2.0 * math.pi / measured["phi"].value, source="msm_waveform"
    )
    grid = np.linspace(0.0, t_end, int(math.ceil(t_end * WAVEFORM_POINTS_PER_UNIT_TIME)) + 1)
    ours, theirs = waveform.evaluate(grid), reference.evaluate(grid)
    waveform_errors = {
        name: float(np.max(np.abs(ours[name] - theirs[name])) / np.max(np.abs(theirs[name]))) for name in ("z1", "z2", "phi")
    }
    mujoco = None
    if point.mujoco:
        from harness.solvers.mujoco.options import MujocoOptions
        from harness.solvers.mujoco.pendulum import pendulum_job

        solution = pendulum_job(params.to_physical(), state=state, t_end=t_end, options=MujocoOptions()).run()
        mujoco = longitudinal_and_swing_periods(solution, expected)
    return PointResult(point, formula, measured, mujoco, waveform_errors)


def resonance_excluded(w: float) -> bool:
    """Whether (41)-(43) are refused at ``w`` (`applicability`: within the guard of 4 w^2 = 1)."""
    return abs(4.0 * w * w - 1.0) < RESONANCE_MARGIN


#: The guard's edges in w: 4 w^2 - 1 = -+ RESONANCE_MARGIN.
RESONANCE_BAND = (0.5 * math.sqrt(1.0 - RESONANCE_MARGIN), 0.5 * math.sqrt(1.0 + RESONANCE_MARGIN))


def w_axis(count: int) -> np.ndarray:
    """``count`` values of w over `W_RANGE`, Fig. 6's w and the upper edge of the resonance guard
    (where the estimator's uncertainty is largest); values inside the guard move to just outside
    it, on their side."""
    low, high = RESONANCE_BAND
    values = [v if not resonance_excluded(v) else (low * 0.999 if v < 0.5 else high * 1.001) for v in np.linspace(*W_RANGE, count)]
    return np.unique(np.array([*values, FIG7_W, high * 1.001]))


def lam_axis(count: int) -> np.ndarray:
    """``count`` values of lam log-spaced over `LAM_RANGE`, and Fig. 6's lam."""
    return np.unique(np.array([*np.geomspace(*LAM_RANGE, count), FIG8_LAM]))


def scale_axis(count: int) -> np.ndarray:
    """``count`` amplitude scales log-spaced over `SCALE_RANGE`, and 1 (Fig. 6's amplitudes)."""
    return np.unique(np.array([*np.geomspace(*SCALE_RANGE, count), 1.0]))


#: The internal resonance 2 w = 1 (4 w^2 = 1), the middle of `RESONANCE_BAND`.
RESONANCE_W = 0.5


@dataclasses.dataclass(frozen=True)
class Curve:
    """One of Figs. 7 and 8: the periods along ``axis``, the other parameter fixed.

    Attributes
    ----------
    axis : str
        The `PendulumPoint` field that varies: "lam" (Fig. 7, at w = `FIG7_W`) or "w" (Fig. 8,
        at lam = `FIG8_LAM`).
    formula_x : np.ndarray
        Where the formula is evaluated, increasing: a dense grid, every point's value and, along
        w, `RESONANCE_W` itself (so that the curve has a gap there whatever the grid).
    formula : dict
        {"z": T_z, "phi": T_phi} of (41)-(43) at ``formula_x`` (`formula_periods`, the same for
        both variants); NaN where they are refused (`resonance_excluded`).
    points : dict
        Per variant, the solved points in increasing ``axis``, each run from the variant's start.
    """

    axis: str
    formula_x: np.ndarray
    formula: dict[str, np.ndarray]
    points: dict[Variant, tuple[PointResult, ...]]

    def x(self, variant: Variant) -> np.ndarray:
        """The values of ``axis`` at the variant's points."""
        return np.array([getattr(r.point, self.axis) for r in self.points[variant]])

    def reference(self, variant: Variant, motion: str) -> np.ndarray:
        """The reference's period of ``motion`` ("z" or "phi") at the variant's points."""
        return np.array([r.reference[motion].value for r in self.points[variant]])

    def uncertainty(self, variant: Variant, motion: str) -> np.ndarray:
        """The estimator's uncertainty of `reference`, absolute."""
        return np.array([r.reference[motion].uncertainty for r in self.points[variant]])


@dataclasses.dataclass(frozen=True)
class Curves:
    """Figs. 7 and 8: the periods along lam (w = `FIG7_W`) and along w (lam = `FIG8_LAM`)."""

    lam: Curve
    w: Curve


def _mujoco_subset(count: int, every: int) -> list[bool]:
    """MuJoCo on ``every`` points spread along a curve of ``count`` (first, middle, last, ...)."""
    chosen = set(np.round(np.linspace(0, count - 1, every)).astype(int)) if every > 1 else {count // 2}
    return [i in chosen for i in range(count)]


def _fig7_lams(values: np.ndarray) -> np.ndarray:
    """The lam of ``values`` at which w = `FIG7_W` leaves the natural length positive."""
    return np.array([lam for lam in values if FIG7_W < swing_frequency_bound(lam, ALPHA1, ALPHA2)])


def fig7_8_axes(lam_count: int, w_count: int) -> tuple[np.ndarray, np.ndarray]:
    """The reference's lam (`lam_axis`, at w = `FIG7_W`) and w (`w_axis`) of Figs. 7 and 8."""
    return _fig7_lams(lam_axis(lam_count)), w_axis(w_count)


def formula_curve(axis: str, values: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(41)-(43)'s T_z and T_phi along ``axis`` ("lam" at w = `FIG7_W`, "w" at lam = `FIG8_LAM`)
    at ``values`` (sorted, duplicates dropped), NaN where they are refused (`resonance_excluded`)."""
    if axis not in ("lam", "w"):
        raise ValueError(f"axis must be 'lam' or 'w', got {axis!r}")
    x = np.unique(np.asarray(values, dtype=float))
    amplitudes = PendulumAmplitudes(A10, A20)
    periods: dict[str, list[float]] = {"z": [], "phi": []}
    for value in x:
        lam, w = (float(value), FIG7_W) if axis == "lam" else (FIG8_LAM, float(value))
        if resonance_excluded(w):
            at = dict.fromkeys(periods, math.nan)
        else:
            at = formula_periods(PendulumParams(lam=lam, alpha1=ALPHA1, alpha2=ALPHA2, w=w), amplitudes)
        for motion, period in at.items():
            periods[motion].append(period)
    return x, {motion: np.array(p) for motion, p in periods.items()}


def fig7_8_study(
    *,
    formula_count: int,
    lam_count: int,
    w_count: int,
    mujoco_points: int,
    executor: concurrent.futures.Executor | None = None,
) -> Curves:
    """The periods along lam and along w: the formula densely, both variants' points by
    `solve_point` on ``executor``.

    Parameters
    ----------
    formula_count : int
        Grid points of each formula curve over `LAM_RANGE` (log) and `W_RANGE`; the points'
        values and, along w, `RESONANCE_W` are added (`Curve.formula_x`).
    lam_count, w_count : int
        Points along each curve (`lam_axis`, `w_axis`; each adds Fig. 6's value).
    mujoco_points : int
        Points of each curve that also run MuJoCo.
    """
    if formula_count < 2:
        raise ValueError(f"formula_count must be >= 2, got {formula_count!r}")
    lams, ws = fig7_8_axes(lam_count, w_count)
    along: dict[str, dict[Variant, list[PendulumPoint]]] = {"lam": {}, "w": {}}
    for variant in Variant:
        along["lam"][variant] = [
            PendulumPoint(float(lam), FIG7_W, A10, A20, variant, mujoco)
            for lam, mujoco in zip(lams, _mujoco_subset(lams.size, mujoco_points))
        ]
        along["w"][variant] = [
            PendulumPoint(FIG8_LAM, float(w), A10, A20, variant, mujoco)
            for w, mujoco in zip(ws, _mujoco_subset(ws.size, mujoco_points))
        ]
    points = [p for by in along.values() for of_variant in by.values() for p in of_variant]
    results = iter(sweep(solve_point, points, executor=executor, label="Figs. 7-8"))
    solved = {axis: {v: tuple(next(results) for _ in ps) for v, ps in by.items()} for axis, by in along.items()}
    grids = {
        "lam": np.concatenate([_fig7_lams(np.geomspace(*LAM_RANGE, formula_count)), lams]),
        "w": np.concatenate([np.linspace(*W_RANGE, formula_count), ws, [RESONANCE_W]]),
    }
    curves = {axis: Curve(axis, *formula_curve(axis, grids[axis]), solved[axis]) for axis in along}
    return Curves(lam=curves["lam"], w=curves["w"])


@dataclasses.dataclass(frozen=True)
class ValidityMap:
    """Errors over (w, s) at lam = `FIG8_LAM`, amplitudes s (`A10`, `A20`), one variant.

    Arrays are indexed [scale, w]; the period errors are signed, (formula - reference) / reference
    (`PointResult.signed_period_errors`), and their magnitudes are `period_error_z`, `period_error_phi`.
    """

    variant: Variant
    ws: np.ndarray
    scales: np.ndarray
    signed_period_error_z: np.ndarray
    signed_period_error_phi: np.ndarray
    uncertainty_z: np.ndarray
    uncertainty_phi: np.ndarray
    waveform_error: np.ndarray
    resolved: np.ndarray

    @property
    def period_error_z(self) -> np.ndarray:
        """|formula - reference| / reference of T_z (`PointResult.period_errors`)."""
        return np.abs(self.signed_period_error_z)

    @property
    def period_error_phi(self) -> np.ndarray:
        """|formula - reference| / reference of T_phi."""
        return np.abs(self.signed_period_error_phi)

    @property
    def has_state(self) -> np.ndarray:
        """Where the variant maps the amplitudes to a valid state (elsewhere the errors are NaN)."""
        return np.isfinite(self.period_error_z)


def validity_study(
    *, w_count: int, scale_count: int, variant: Variant, executor: concurrent.futures.Executor | None = None
) -> ValidityMap:
    """The period and waveform-only errors over (w, s) (`solve_point` on ``executor``)."""
    ws = w_axis(w_count)
    scales = scale_axis(scale_count)
    points = [PendulumPoint(FIG8_LAM, float(w), A10 * s, A20 * s, variant) for s in scales for w in ws]
    results = sweep(solve_point, points, executor=executor, label="pendulum validity")
    shape = (scales.size, ws.size)

    def grid(value) -> np.ndarray:
        return np.array([value(r) for r in results], dtype=float).reshape(shape)

    return ValidityMap(
        variant=variant,
        ws=ws,
        scales=scales,
        signed_period_error_z=grid(lambda r: r.signed_period_errors["z"]),
        signed_period_error_phi=grid(lambda r: r.signed_period_errors["phi"]),
        uncertainty_z=grid(lambda r: r.relative_uncertainties["z"]),
        uncertainty_phi=grid(lambda r: r.relative_uncertainties["phi"]),
        waveform_error=grid(lambda r: r.waveform_error),
        resolved=grid(lambda r: r.resolved).astype(bool),
    )


def largest_valid_scale(values: np.ndarray, scales: np.ndarray, level: float) -> list[float | None]:
    """Per w column, the largest scale below which every error stays under ``level`` (None if the
    smallest already exceeds it); a point without a state (NaN) ends the column as a failure."""
    out: list[float | None] = []
    for column in values.T:
        above = np.flatnonzero(~(column < level))
        if above.size == 0:
            out.append(float(scales[-1]))
        elif above[0] == 0:
            out.append(None)
        else:
            out.append(float(scales[above[0] - 1]))
    return out
