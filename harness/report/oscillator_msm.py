"""Sections 2, 3 and 5 (oscillator): Fig. 3, Fig. 4 and where the MSM's (33) and (29)-(30) are valid.

The numbers come from `harness.studies.oscillator_msm`; this module draws them and formats
them into Markdown. Every map masks the points where b0 lies at or beyond the fold of
(31)-(32) (`harness.solvers.msm.oscillator.fold_amplitude`), drawn grey. Period errors are
signed, (T - T_exact) / T_exact, and drawn on a diverging scale centred at 0 (where the error
changes sign is what makes a "< 1 %" band); the waveform-only error is a max |difference|,
unsigned, and drawn on a sequential scale. On a quick grid the maps are indicative: no
contours, and no area inside them quoted.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.collections import QuadMesh
from matplotlib.colors import ListedColormap, LogNorm
from matplotlib.patches import Patch

from harness.report.figures import (
    error_contours,
    error_mesh,
    indicative,
    new_figure,
    save_figure,
    signed_colorbar,
    signed_levels,
)
from harness.report.section import Context, Figure, Section, Table
from harness.solvers.msm import oscillator as msm
from harness.studies import oscillator_msm as study

#: Grid sizes (quick, full): Fig. 3 points per alpha axis; Fig. 4 lam points; validity maps
#: (b0 points, other-axis points, reference periods per waveform comparison).
FIG3_POINTS = {True: 9, False: 31}
FIG4_POINTS = {True: 25, False: 121}
#: Values of lam at which Fig. 4 draws the closed forms (33) and (31): 0.46 % apart in lam.
FIG4_CURVE_POINTS = 1001
VALIDITY_GRID = {True: (6, 6, 5.0), False: (28, 28, 10.0)}
#: Reference periods of the waveform comparison at the presets (as `harness run` does).
PRESET_PERIODS = 10.0
#: The presets whose MSM errors the validity section states.
PRESETS = ("fig2a", "fig2b")
#: Floor of the drawn log colour scales of the validity maps: the signed scale is linear within
#: +-floor, the unsigned one draws errors below it at it (round-off of the quadrature is ~1e-14;
#: nothing below 1e-10 matters for validity).
COLOUR_FLOOR = 1e-10
#: Fig. 3's floor: its errors lie within a few decades of 1 % except along the line C = 0
#: where (33) turns from short to long, which a 1e-10 floor would stretch the scale for.
FIG3_COLOUR_FLOOR = 1e-5
#: Significant digits of the grids stored in report.json (keeps the file small; the quoted
#: numbers are stored in full).
GRID_DIGITS = 4
MASK_COLOUR = "0.8"
MASK_PATCH = Patch(facecolor=MASK_COLOUR, label="beyond the fold of (31)-(32): masked")
#: Off the diverging map (whose red means "long") and off the grey of the mask.
UNDEFINED_COLOUR = "gold"
UNDEFINED_PATCH = Patch(facecolor=UNDEFINED_COLOUR, label="1 + C b0^4 <= 0: no corrected period")


def _pct(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{100.0 * value:.3g} %"


def _g(value: float | None) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:.3g}"


def _rounded(values: np.ndarray) -> list:
    """A grid as nested lists of floats to `GRID_DIGITS` significant digits (NaN kept)."""
    return np.vectorize(lambda v: float(f"{v:.{GRID_DIGITS}g}") if math.isfinite(v) else float("nan"))(
        np.asarray(values, dtype=float)
    ).tolist()


def _levels_text() -> str:
    return " and ".join(_pct(level) for level in study.LEVELS)


def _signed_levels_text() -> str:
    return ", ".join(f"{100 * level:+g} %" for level in signed_levels(study.LEVELS))


def _quick_note(shape: str, full_shape: str) -> str:
    """What a quick grid leaves out, for report.json's ``indicative``."""
    return f"{indicative(shape)}: no contours and no areas inside them (within: null); the full run has {full_shape}"


def _compressed(points) -> tuple[np.ndarray, float, str]:
    """(where a spring would be compressed past zero length, the l1_fraction that assumes, the
    sentence that says so) for ``points`` (any array of `study.PointResult`)."""
    results = np.asarray(points, dtype=object)
    shortest = np.vectorize(lambda point: point.shortest_spring_length, otypes=[float])(results)
    compressed = shortest < 0.0  # NaN (folded) is not flagged: there is no motion
    l1 = float(results.flat[0].spec.params.l1_fraction)
    unmasked = np.isfinite(shortest)
    share = float(np.mean(compressed[unmasked])) if unmasked.any() else float("nan")
    text = (
        f"A spring is compressed past zero length (the `negative_spring_length` flag of `harness run`) at "
        f"{_pct(share)} of the unmasked points (x marks), with the natural lengths L10 = {l1:g} L and "
        f"L20 = {1.0 - l1:g} L assumed: the paper gives neither (scenario parameter `l1_fraction`)"
    )
    return compressed, l1, text


def _error_numbers(summary: study.ErrorSummary, *, areas: bool) -> dict:
    return {
        "median": summary.median,
        "max": summary.max,
        "max_at": list(summary.max_at),
        # On a quick grid the area inside a contour is a count of a few cells: not stated.
        "within": dict(zip((str(level) for level in study.LEVELS), summary.within)) if areas else None,
        "negative_fraction": summary.negative_fraction,
    }


def _error_map(
    axes, period_map: study.PeriodMap, values: np.ndarray, *, signed: bool, floor: float, contours: bool
) -> QuadMesh:
    """One error field of ``period_map`` with the mask (`error_mesh`), contours at
    `study.LEVELS` (of both signs if signed) unless ``contours`` is False."""
    x, y = np.array(period_map.x), np.array(period_map.y)
    axes.set_facecolor(MASK_COLOUR)
    mesh = error_mesh(axes, x, y, values, signed=signed, floor=floor)
    # Points that are not masked but have no value (the corrected period where 1 + C b0^4 <= 0).
    undefined = ~period_map.folded & ~np.isfinite(values)
    if undefined.any():
        cells = np.ma.masked_where(~undefined, np.ones(values.shape))
        axes.pcolormesh(x, y, cells, cmap=ListedColormap([UNDEFINED_COLOUR]), shading="nearest")
    if contours:
        error_contours(axes, x, y, mesh, study.LEVELS)
    return mesh


# --- Fig. 3 -------------------------------------------------------------------------------


def build_fig3(context: Context) -> Section:
    """Fig. 3: T against (alpha1, alpha2) from (33) and by quadrature, with their signed relative error."""
    period_map = study.fig3_map(points=FIG3_POINTS[context.quick], executor=context.executor)
    summary = study.error_summary(period_map, "period_error")
    masked = float(np.mean(period_map.folded))
    x, y = np.array(period_map.x), np.array(period_map.y)
    rows, cols = np.nonzero(period_map.folded)
    # Where the masked region lies, as the corner of the plane that holds it.
    masked_corner = [float(x[cols].min()), float(y[rows].max())] if rows.size else None
    eq33, exact = period_map.field("eq33_period"), period_map.field("exact_period")
    n = len(period_map.x)
    shape, full = f"{n} x {n}", FIG3_POINTS[False]
    full_shape = f"{full} x {full}"

    figure, axes = new_figure(3, 1, width=4.6, height=4.0)
    limits = (np.nanmin([eq33.min(), np.nanmin(exact)]), np.nanmax([eq33.max(), np.nanmax(exact)]))
    for ax, values, title in ((axes[0, 0], eq33, "T from (33)"), (axes[0, 1], exact, "T exact (quadrature)")):
        ax.set_facecolor(MASK_COLOUR)
        mesh = ax.pcolormesh(x, y, np.ma.masked_invalid(values), vmin=limits[0], vmax=limits[1], shading="nearest")
        ax.set(xlabel="alpha1", ylabel="alpha2", title=title)
    figure.colorbar(mesh, ax=axes[0, :2], label="T")
    # (33) is a formula in b0 and exists everywhere; only the comparison needs the MSM's state.
    axes[0, 0].contour(x, y, period_map.folded.astype(float), levels=[0.5], colors="red", linewidths=1.0)
    mesh = _error_map(
        axes[0, 2], period_map, period_map.field("period_error"), signed=True, floor=FIG3_COLOUR_FLOOR, contours=not context.quick
    )
    axes[0, 2].set(xlabel="alpha1", ylabel="alpha2", title="(T33 - T) / T")
    compressed, l1_fraction, compressed_text = _compressed(period_map.points)
    rows_c, cols_c = np.nonzero(compressed)
    axes[0, 2].plot(x[cols_c], y[rows_c], "kx", ms=3, lw=0)
    signed_colorbar(figure, mesh, axes[0, 2], "(T33 - T) / T  (> 0: (33) long)")
    figure.legend(handles=[MASK_PATCH], loc="outside lower center", fontsize="small")
    if context.quick:
        figure.suptitle(indicative(shape))
    scale = (
        f"no contours: {indicative(shape)}"
        if context.quick
        else f"contours at {_signed_levels_text()}, dashed at 1 %, solid at 10 %"
    )
    caption = (
        f"Fig. 3: T against alpha1, alpha2 at lam = {study.FIG3_LAM:g}, b0 = {study.FIG3_B0:g}, psi0 = 0 ({shape} grid), "
        f"from (33) and from the exact quadrature of the motion started from (31)-(32), and their signed relative "
        f"error (T33 - T) / T (red: (33) long, blue: short; symmetric log scale, linear within +-{FIG3_COLOUR_FLOOR:g}; "
        f"{scale}). Grey, and right of the red line in the first panel: beyond the fold of (31)-(32); x: a spring "
        f"compressed past zero length (L10 = {l1_fraction:g} L assumed)"
    )
    figures = (save_figure(figure, context, "fig3.png", caption),)

    masked_where = (
        "" if masked_corner is None else f", all at alpha1 >= {masked_corner[0]:.3g} and alpha2 <= {masked_corner[1]:.3g}"
    )
    areas = (
        f"- Quick grid: the map is {indicative(shape)}, drawn without contours and with no area inside them "
        f"stated; the full run has {full_shape}.\n"
        if context.quick
        else (
            f"- |T33 - T| / T is below 1 % on {_pct(summary.within[0])} and below 10 % on {_pct(summary.within[1])} "
            "of the whole plane (masked points count as outside).\n"
        )
    )
    body = (
        f"Grid: {shape} (alpha1, alpha2) over [0, {study.FIG3_ALPHA_MAX:g}] x [0, {study.FIG3_ALPHA_MAX:g}], "
        "evenly spaced (the paper gives no range).\n\n"
        f"The period of Fig. 3 (lam = {study.FIG3_LAM:g}, b0 = {study.FIG3_B0:g}, psi0 = 0) from (33) and from the "
        "exact quadrature of the motion started from the MSM's own initial state (31)-(32); the error map is signed, "
        "(T33 - T) / T, so the band where |T33 - T| / T < 1 % shows as the line where (33) turns from short to long.\n\n"
        f"- Masked: {_pct(masked)} of the plane, where b0 = {study.FIG3_B0:g} lies at or beyond the fold of "
        f"(31)-(32){masked_where}: there the MSM has no state to start from.\n"
        f"- Elsewhere |T33 - T| / T has median {_pct(summary.median)} and maximum {_pct(summary.max)} (at alpha1 = "
        f"{summary.max_at[0]:.3g}, alpha2 = {summary.max_at[1]:.3g}); (33) runs short at "
        f"{_pct(summary.negative_fraction)} of the unmasked points.\n"
        f"{areas}"
        f"- {compressed_text}.\n"
    )
    numbers = {
        "lam": study.FIG3_LAM,
        "b0": study.FIG3_B0,
        "alpha": list(period_map.x),
        "grid": {"alpha1": n, "alpha2": n},
        "assumed_l1_fraction": l1_fraction,
        "compressed_past_zero": compressed.tolist(),
        "indicative": _quick_note(shape, full_shape) if context.quick else None,
        "masked_fraction": masked,
        "masked_corner": masked_corner,
        "error": _error_numbers(summary, areas=not context.quick),
        "maps": {
            "axes": "[alpha2 index][alpha1 index]",
            "eq33_period": _rounded(eq33),
            "exact_period": _rounded(exact),
            "relative_error": _rounded(period_map.field("period_error")),
        },
    }
    return Section(key="fig3", title="Fig. 3: the period against alpha1 and alpha2", body=body, figures=figures, numbers=numbers)


# --- Fig. 4 -------------------------------------------------------------------------------


def _mark_fold(ax, fold_lam: float | None, lam_max: float) -> None:
    if fold_lam is not None:
        ax.axvspan(fold_lam, lam_max, color=MASK_COLOUR, zorder=0)
        ax.axvline(fold_lam, color="tab:red", ls=":", lw=0.8)


def _extremum_text(extremum: study.Extremum, fold_lam: float | None) -> str:
    name = {study.Fig4Quantity.PERIOD: "T33", study.Fig4Quantity.AMPLITUDE: "A"}[extremum.quantity]
    where = "" if fold_lam is None else f" (lam / fold lam = {extremum.lam / fold_lam:.3f})"
    return f"{name} has a {extremum.kind.value}imum {extremum.value:.5g} at lam = {extremum.lam:.4g}{where}"


def _extremum_numbers(extremum: study.Extremum) -> dict:
    return {"quantity": extremum.quantity.value, "kind": extremum.kind.value, "lam": extremum.lam, "value": extremum.value}


def build_fig4(context: Context) -> Section:
    """Fig. 4: T and the MSM's amplitude A against lam, (33) against exact, the linear case dashed,
    the extrema and the fold root-solved (`study.fig4_extrema`)."""
    points = study.fig4_curve(points=FIG4_POINTS[context.quick], executor=context.executor)
    summary = study.curve_summary(points)
    found = study.fig4_extrema()
    fold_lam = found.fold_lam
    lam = np.array([point.spec.params.lam for point in points])
    eq33 = np.array([point.eq33_period for point in points])
    exact = np.array([point.exact_period for point in points])
    errors = np.array([point.period_error for point in points])
    amplitude = np.array([point.msm_amplitude for point in points])
    b0 = study.FIG4_B0
    # (33) and (31) are closed forms: drawn finely, so that the extrema lie on the drawn curves.
    fine = np.geomspace(*study.FIG4_LAM_RANGE, FIG4_CURVE_POINTS)
    beyond = np.zeros(fine.shape, dtype=bool) if fold_lam is None else fine >= fold_lam
    curves = {quantity: np.array([quantity.at(float(value)) for value in fine]) for quantity in study.Fig4Quantity}
    fine_eq33, fine_amplitude = curves[study.Fig4Quantity.PERIOD], curves[study.Fig4Quantity.AMPLITUDE]

    figure, axes = new_figure(1, 3, width=6.4, height=2.8)
    period_ax, error_ax, amplitude_ax = axes[:, 0]
    period_ax.plot(fine, np.where(beyond, np.nan, fine_eq33), "-", color="tab:orange", label="MSM (33)")
    period_ax.plot(fine, np.where(beyond, fine_eq33, np.nan), ":", color="tab:orange", lw=0.8, label="(33) beyond the fold")
    period_ax.plot(lam, exact, "-", color="black", lw=1.0, label="exact (quadrature)")
    compressed, l1_fraction, compressed_text = _compressed(points)
    if compressed.any():
        period_ax.plot(lam[compressed], exact[compressed], "kx", ms=4, lw=0, label=f"a spring past zero length (L10 = {l1_fraction:g} L)")
    period_ax.axhline(2.0 * math.pi, ls="--", color="0.3", label="linear, T = 2 pi")
    period_ax.set(ylabel="T", title=f"Fig. 4: alpha1 = {study.FIG4_ALPHA1:g}, alpha2 = {study.FIG4_ALPHA2:g}, b0 = {b0:g}, psi0 = 0")
    error_ax.plot(lam, np.abs(errors), color="tab:orange")
    for level, style in zip(study.LEVELS, ("--", "-")):
        error_ax.axhline(level, ls=style, color="0.4", lw=0.8)
    error_ax.set(ylabel="|T33 - T| / T", yscale="log")
    amplitude_ax.plot(fine, np.where(beyond, np.nan, fine_amplitude), color="tab:orange", label="A = z0 of (31)")
    amplitude_ax.plot(fine, (1.0 + fine) * b0, "--", color="0.3", label="linear, A = (1 + lam) b0")
    amplitude_ax.set(ylabel="A", xlabel="lam")
    extremum_axes = {study.Fig4Quantity.PERIOD: period_ax, study.Fig4Quantity.AMPLITUDE: amplitude_ax}
    for extremum in found.extrema:
        ax = extremum_axes[extremum.quantity]
        ax.plot(extremum.lam, extremum.value, "o", color="tab:red", ms=4)
        ax.annotate(
            f"{extremum.kind.value} at lam = {extremum.lam:.4g}",
            (extremum.lam, extremum.value),
            textcoords="offset points",
            xytext=(-4, -16),
            ha="right",
            fontsize="x-small",
        )
    for ax in axes[:, 0]:
        _mark_fold(ax, fold_lam, float(fine[-1]))
        ax.set_xscale("log")
    period_ax.legend(handles=[*period_ax.get_legend_handles_labels()[0], MASK_PATCH], fontsize="x-small")
    amplitude_ax.legend(fontsize="x-small")
    fold_caption = "" if fold_lam is None else f"; red dotted line: the fold, lam = {fold_lam:.4g}"
    caption = (
        "Fig. 4: the period against lam from (33) and exact, its relative error, and the MSM's amplitude A; "
        "dashed: the linear case alpha1 = alpha2 = 0; grey: b0 beyond the fold of (31)-(32); red dots: the extrema, "
        f"root-solved{fold_caption}"
    )
    figures = (save_figure(figure, context, "fig4.png", caption),)

    lam_range = f"[{study.FIG4_LAM_RANGE[0]:g}, {study.FIG4_LAM_RANGE[1]:g}]"
    if fold_lam is None:
        fold_text = f"b0 = {b0:g} lies below the fold of (31)-(32) at every lam of {lam_range}"
    else:
        masked_from = f" (its points from lam = {summary.first_folded_lam:.3g} on)" if math.isfinite(summary.first_folded_lam) else ""
        fold_text = (
            f"b0 = {b0:g} reaches the fold of (31)-(32) at lam = {fold_lam:.4g} and lies beyond it above: "
            f"{_pct(summary.masked_fraction)} of the lam grid{masked_from} is masked"
        )
    extrema_text = "; ".join(_extremum_text(extremum, fold_lam) for extremum in found.extrema) or "none"
    beyond_text = (
        "; ".join(_extremum_text(extremum, None) for extremum in found.beyond_fold)
        + ": (33) and (31) give numbers there but the MSM has no motion, so these are not extrema of the curves"
        if found.beyond_fold
        else "none"
    )
    body = (
        f"Grid: the exact period by quadrature at {len(points)} values of lam, log-spaced over {lam_range} (the paper "
        f"gives no range); (33) and A = z0 of (31), closed forms, drawn at {FIG4_CURVE_POINTS} values over the same "
        "range.\n\n"
        f"The period and amplitude of Fig. 4 (alpha1 = {study.FIG4_ALPHA1:g}, alpha2 = {study.FIG4_ALPHA2:g}, b0 = "
        f"{b0:g}, psi0 = 0).\n\n"
        f"- {fold_text}.\n"
        f"- Extrema of the curves (zeros of dT33/dlam and dA/dlam by brentq, bracketed on {study.FIG4_SCAN} "
        f"log-spaced lam; the fold likewise): {extrema_text}. Zeros beyond the fold: {beyond_text}.\n"
        f"- |T33 - T| / T reaches 1 % at lam = {_g(summary.crossings[0])} and 10 % at lam = {_g(summary.crossings[1])} "
        f"(n/a: not reached below the fold); its largest value on the grid is {_pct(summary.max_error)} at lam = "
        f"{summary.max_error_lam:.3g}.\n"
        "- The amplitude A is the MSM's own curve, not a comparison: every source starts from the same state "
        f"(31)-(32) with v0 = 0, so each one's amplitude is that z0. The MSM's max |x| over a period differs from z0 by "
        f"at most {summary.amplitude_mismatch:.3g} (relative) on the unmasked grid.\n"
        f"- {compressed_text}.\n"
    )
    numbers = {
        "alpha1": study.FIG4_ALPHA1,
        "alpha2": study.FIG4_ALPHA2,
        "b0": b0,
        "lam_range": list(study.FIG4_LAM_RANGE),
        "grid": {"lam": len(points), "closed_form_lam": FIG4_CURVE_POINTS},
        "lam": lam.tolist(),
        "eq33_period": eq33.tolist(),
        "exact_period": exact.tolist(),
        "msm_amplitude": amplitude.tolist(),
        "folded": [point.folded for point in points],
        "first_folded_lam": summary.first_folded_lam,
        "fold_there": summary.fold_there,
        "masked_fraction": summary.masked_fraction,
        "fold_lam": fold_lam,
        "extrema": [_extremum_numbers(extremum) for extremum in found.extrema],
        "beyond_fold": [_extremum_numbers(extremum) for extremum in found.beyond_fold],
        "max_error": summary.max_error,
        "max_error_lam": summary.max_error_lam,
        "error_crossings_lam": dict(zip((str(level) for level in study.LEVELS), summary.crossings)),
        "amplitude_mismatch": summary.amplitude_mismatch,
        "assumed_l1_fraction": l1_fraction,
        "compressed_past_zero": compressed.tolist(),
    }
    return Section(key="fig4", title="Fig. 4: the period and amplitude against lam", body=body, figures=figures, numbers=numbers)


# --- Where the MSM is valid ---------------------------------------------------------------


def _draw_slice(context: Context, plane: study.Slice, period_map: study.PeriodMap) -> Figure:
    figure, axes = new_figure(3, 1, width=4.4, height=3.8)
    meshes = {}
    for ax, name, title in zip(
        axes[0],
        ("period_error", "improved_error", "waveform_error"),
        ("(T33 - T) / T", "(T_improved - T) / T", "waveform-only error / A"),
    ):
        signed = name != "waveform_error"  # a max |difference| has no sign
        meshes[signed] = _error_map(
            ax, period_map, period_map.field(name), signed=signed, floor=COLOUR_FLOOR, contours=not context.quick
        )
        ax.set(xscale="log", yscale="log", xlabel=period_map.x_name, ylabel=period_map.y_name, title=title)
    signed_colorbar(figure, meshes[True], axes[0, :2], "(T - T_exact) / T_exact  (> 0: long)")
    figure.colorbar(meshes[False], ax=axes[0, 2], label="max |x_msm - x_ref| / A", extend="min")
    undefined = ~period_map.folded & ~np.isfinite(period_map.field("improved_error"))
    figure.legend(
        handles=[MASK_PATCH, *([UNDEFINED_PATCH] if undefined.any() else [])], loc="outside lower center", ncols=2, fontsize="small"
    )
    shape = _slice_shape(period_map)
    if context.quick:
        figure.suptitle(indicative(shape))
    contours = (
        f"no contours: {indicative(shape)}"
        if context.quick
        else f"contours at {_signed_levels_text()} and {_levels_text()} (dashed at 1 %, solid at 10 %)"
    )
    caption = (
        f"MSM validity over {plane.description} ({shape} grid): the signed period error (T - T_exact) / T_exact of "
        f"(33) and of the corrected T33 / (1 + C b0^4) (red: long, blue: short; symmetric log scale, linear within "
        f"+-{COLOUR_FLOOR:g}), and the waveform-only error (max |x_msm - x_ref| / A, the MSM's phase at the exact "
        f"frequency; unsigned, so on a sequential log scale, below {COLOUR_FLOOR:g} drawn at it); {contours}; grey: "
        "beyond the fold of (31)-(32); gold, if any: no corrected period (1 + C b0^4 <= 0)"
    )
    return save_figure(figure, context, f"msm_validity_{plane.axis}.png", caption)


def _slice_shape(period_map: study.PeriodMap) -> str:
    return f"{len(period_map.x)} x {len(period_map.y)}"


def _draw_coefficient(context: Context, maps: dict, columns: dict) -> Figure:
    figure, axes = new_figure(3, 1, width=4.6, height=3.8)
    scatter = axes[0, 0]
    for plane, marker in zip(maps, ("o", "s")):
        period_map = maps[plane]
        predicted, measured = np.abs(period_map.field("predicted_error")), np.abs(period_map.field("period_error"))
        b0 = np.broadcast_to(np.array(period_map.x), predicted.shape)
        points = scatter.scatter(
            predicted, measured, c=b0, norm=LogNorm(*study.VALIDITY_B0_RANGE), marker=marker, s=10, label=plane.description
        )
    figure.colorbar(points, ax=scatter, label="b0")
    lo, hi = COLOUR_FLOOR, 10.0
    scatter.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="e = C b0^4")
    scatter.set(xscale="log", yscale="log", xlim=(lo, hi), ylim=(lo, hi), xlabel="|C b0^4|", ylabel="|T33 - T| / T")
    scatter.set_title("the b0^4 coefficient against the map", fontsize="medium")
    scatter.legend(fontsize="xx-small", loc="upper left")
    for ax, plane in zip(axes[0, 1:], maps):
        rows = columns[plane]
        value = [row.value for row in rows]
        ax.plot(value, [row.fold for row in rows], "k-", lw=2, label="fold of (31)-(32)")
        ax.plot(value, [row.prediction_stops for row in rows], "k:", label=f"|e / C b0^4 - 1| = {study.PREDICTION_TOLERANCE:g}")
        for field, colour, name in (
            ("eq33_crossings", "tab:orange", "(33)"),
            ("improved_crossings", "tab:green", "corrected"),
            ("waveform_crossings", "tab:blue", "waveform"),
        ):
            ax.plot(value, [getattr(row, field)[0] for row in rows], "-", color=colour, label=f"{name} reaches 1 %")
        ax.set(xscale="log", yscale="log", xlabel=plane.axis, ylabel="b0", ylim=study.VALIDITY_B0_RANGE)
        ax.set_title(plane.description, fontsize="small")
        ax.legend(fontsize="xx-small", loc="lower left")
    caption = (
        "Left: the measured period error of (33) against its derived leading term C b0^4 over both validity maps. "
        "Middle, right: along each slice, the b0 where C b0^4 stops predicting the error (to "
        f"{100 * study.PREDICTION_TOLERANCE:g} %), where each error reaches 1 %, and the fold"
    )
    return save_figure(figure, context, "msm_validity_coefficient.png", caption)


def _column_table(rows: Sequence[study.ColumnSummary], axis: str, shown: int) -> str:
    step = max(1, math.ceil(len(rows) / shown))
    picked = list(rows[::step]) + ([rows[-1]] if (len(rows) - 1) % step else [])
    return Table(
        header=(axis, "C", "e / C b0^4 at b0 min", "C b0^4 stops (b0)", "(33) 1 % / 10 % (b0)", "corrected 1 % / 10 %", "waveform 1 % / 10 %", "fold (b0)"),
        rows=tuple(
            (
                f"{row.value:.3g}",
                f"{row.coefficient:.4g}",
                f"{row.ratio_at_smallest_b0:.5f}",
                _g(row.prediction_stops),
                " / ".join(_g(v) for v in row.eq33_crossings),
                " / ".join(_g(v) for v in row.improved_crossings),
                " / ".join(_g(v) for v in row.waveform_crossings),
                _g(row.fold),
            )
            for row in picked
        ),
    ).markdown()


def _column_numbers(rows: Sequence[study.ColumnSummary]) -> dict:
    levels = [str(level) for level in study.LEVELS]
    return {
        "value": [row.value for row in rows],
        "coefficient": [row.coefficient for row in rows],
        "fold": [row.fold for row in rows],
        "ratio_at_smallest_b0": [row.ratio_at_smallest_b0 for row in rows],
        "prediction_stops": [row.prediction_stops for row in rows],
        **{
            f"{field}_b0": {level: [getattr(row, f"{field}_crossings")[k] for row in rows] for k, level in enumerate(levels)}
            for field in ("eq33", "improved", "waveform")
        },
    }


def _preset_numbers(point: study.PointResult) -> dict:
    params = point.spec.params
    return {
        "lam": params.lam,
        "alpha1": params.alpha1,
        "alpha2": params.alpha2,
        "b0": point.spec.b0,
        "small_parameter": msm.small_parameter(params, point.spec.b0),
        "eq33_period": point.eq33_period,
        "exact_period": point.exact_period,
        "period_error": point.period_error,
        "predicted_error": point.predicted_error,
        "prediction_ratio": point.period_error / point.predicted_error,
        "improved_period": point.improved_period,
        "improved_error": point.improved_error,
        "waveform_error": point.waveform_error,
        "waveform_periods": point.spec.waveform_periods,
    }


def _presets_table(presets: dict[str, study.PointResult]) -> str:
    rows = []
    for name, point in presets.items():
        params, b0 = point.spec.params, point.spec.b0
        rows.append(
            (
                f"{name} (lam = {params.lam:g}, alpha1 = {params.alpha1:g}, alpha2 = {params.alpha2:g}, b0 = {b0:g})",
                f"{msm.small_parameter(params, b0):.3g}",
                _pct(point.period_error),
                _pct(point.predicted_error),
                f"{point.period_error / point.predicted_error:.4f}",
                _pct(point.improved_error),
                _pct(point.waveform_error),
            )
        )
    header = ("case", "max alpha_i A_i^2", "(33) error", "C b0^4", "e / C b0^4", "corrected error", "waveform-only error")
    return Table(header=header, rows=tuple(rows)).markdown()


def _slice_text(
    plane: study.Slice,
    period_map: study.PeriodMap,
    errors: dict[str, study.ErrorSummary],
    gain: study.ImprovementSummary,
    columns: Sequence[study.ColumnSummary],
    *,
    quick: bool,
) -> str:
    e33, improved, waveform = errors["period_error"], errors["improved_error"], errors["waveform_error"]

    def where(summary: study.ErrorSummary) -> str:
        return f"{_pct(summary.max)} at b0 = {summary.max_at[0]:.3g}, {plane.axis} = {summary.max_at[1]:.3g}"

    def area(summary: study.ErrorSummary) -> str:
        return " / ".join(_pct(value) for value in summary.within)

    zeros = study.coefficient_zeros(plane)
    sign = (
        f"C = 0 at {plane.axis} = {', '.join(f'{z:.4g}' for z in zeros)}: near there e / C b0^4 is not informative"
        if zeros
        else f"C has one sign, {'negative' if columns[0].coefficient < 0 else 'positive'}, over the whole slice"
    )
    shape, (b0_lo, b0_hi), (lo, hi) = _slice_shape(period_map), study.VALIDITY_B0_RANGE, study.SLICE_RANGES[plane]
    areas = (
        f"- Quick grid: the maps are {indicative(shape)}, drawn without contours and with no area inside them stated."
        if quick
        else (
            f"- Area inside the 1 % / 10 % contours of |error| (share of the whole plane): (33) {area(e33)}; corrected "
            f"{area(improved)}; waveform-only {area(waveform)}."
        )
    )
    lines = [
        f"### {plane.description}",
        "",
        f"Grid: {shape} (b0, {plane.axis}) over [{b0_lo:g}, {b0_hi:g}] x [{lo:g}, {hi:g}], both log-spaced.",
        "",
        f"- Masked (beyond the fold): {_pct(gain.masked_fraction)} of the plane. {sign}.",
        areas,
        (
            f"- Largest errors: (33) {where(e33)}; corrected {where(improved)}; waveform-only {where(waveform)}. "
            f"(33) runs short at {_pct(e33.negative_fraction)} of the unmasked points."
        ),
        (
            f"- Gain of the corrected period: |e_corrected| / |e_33| has median {gain.median_ratio:.3g} and maximum "
            f"{gain.max_ratio:.3g} (at b0 = {gain.max_ratio_at[0]:.3g}, {plane.axis} = {gain.max_ratio_at[1]:.3g}; "
            f"above 1 it is worse than (33)); 1 + C b0^4 <= 0, no corrected period, at {gain.undefined} unmasked points."
        ),
        "",
        (
            "The b0^4 coefficient against the map, and where each error reaches 1 % / 10 % along b0 (n/a: not "
            "reached below the fold or b0 = 1; the smallest b0 of the grid means at or below it):"
        ),
        "",
        _column_table(columns, plane.axis, shown=8),
    ]
    return "\n".join(lines)


def build_msm_validity(context: Context) -> Section:
    """Where the oscillator's MSM is valid: period and waveform error maps, the b0^4 coefficient
    against them, and the next-order corrected period."""
    b0_points, other_points, periods = VALIDITY_GRID[context.quick]
    shape, full_shape = f"{b0_points} x {other_points}", "{} x {}".format(*VALIDITY_GRID[False][:2])
    maps = {
        plane: study.validity_map(
            plane, b0_points=b0_points, other_points=other_points, periods=periods, executor=context.executor
        )
        for plane in study.Slice
    }
    columns = {plane: study.column_summaries(period_map) for plane, period_map in maps.items()}
    fields = ("period_error", "improved_error", "waveform_error")
    errors = {plane: {name: study.error_summary(period_map, name) for name in fields} for plane, period_map in maps.items()}
    gains = {plane: study.improvement_summary(period_map) for plane, period_map in maps.items()}
    presets = study.preset_points(PRESETS, periods=PRESET_PERIODS)

    figures = tuple(_draw_slice(context, plane, maps[plane]) for plane in maps) + (_draw_coefficient(context, maps, columns),)

    ratios = np.array([row.ratio_at_smallest_b0 for rows in columns.values() for row in rows])
    quick_note = f"; {indicative(shape)}, the full run has {full_shape}" if context.quick else ""
    intro = (
        f"The motion starts from (31)-(32) at psi0 = 0 everywhere. Each map has {shape} points, "
        f"b0 log-spaced over [{study.VALIDITY_B0_RANGE[0]:g}, {study.VALIDITY_B0_RANGE[1]:g}]{quick_note}. The period "
        "error is signed, (T - T_exact) / T_exact against the exact quadrature (> 0: long), drawn on a diverging "
        "scale centred at 0. The waveform-only error, unsigned, is max |x_msm - x_ref| / A over "
        f"{periods:g} exact periods of a reference solve, the MSM's phase advanced at the exact frequency (its shape "
        "without its phase drift). The corrected period is T33 / (1 + C b0^4), with C the derived b0^4 coefficient "
        "(`harness.systems.oscillator.asymptotics`): (33) with the next-order frequency term, its error O(b0^6)."
    )
    coefficient = (
        f"At the smallest b0 of the maps ({study.VALIDITY_B0_RANGE[0]:g}), the measured error of (33) over C b0^4 lies "
        f"in [{ratios.min():.5f}, {ratios.max():.5f}] over every row of both maps: the derived coefficient is the "
        f"leading term. It stops predicting (|e / C b0^4 - 1| > {study.PREDICTION_TOLERANCE:g}) at the b0 given per row "
        "below."
    )
    parts = [
        intro,
        coefficient,
        f"**Where the MSM fails, in numbers (the presets, {PRESET_PERIODS:g} periods):**",
        _presets_table(presets),
        *(
            _slice_text(plane, maps[plane], errors[plane], gains[plane], columns[plane], quick=context.quick)
            for plane in maps
        ),
    ]

    numbers = {
        "levels": list(study.LEVELS),
        "prediction_tolerance": study.PREDICTION_TOLERANCE,
        "b0_range": list(study.VALIDITY_B0_RANGE),
        "waveform_periods": periods,
        "grid": {plane.axis: {"b0": len(period_map.x), plane.axis: len(period_map.y)} for plane, period_map in maps.items()},
        "indicative": _quick_note(shape, full_shape) if context.quick else None,
        "ratio_at_smallest_b0_range": [float(ratios.min()), float(ratios.max())],
        "presets": {name: _preset_numbers(point) for name, point in presets.items()},
        "slices": {
            plane.axis: {
                "description": plane.description,
                "b0": list(period_map.x),
                plane.axis: list(period_map.y),
                "masked_fraction": gains[plane].masked_fraction,
                "errors": {name: _error_numbers(errors[plane][name], areas=not context.quick) for name in fields},
                "improvement": {
                    "median_ratio": gains[plane].median_ratio,
                    "max_ratio": gains[plane].max_ratio,
                    "max_ratio_at": list(gains[plane].max_ratio_at),
                    "undefined": gains[plane].undefined,
                },
                "columns": _column_numbers(columns[plane]),
                "coefficient_zeros": list(study.coefficient_zeros(plane)),
                "maps": {
                    "axes": f"[{plane.axis} index][b0 index]",
                    **{name: _rounded(period_map.field(name)) for name in fields},
                },
            }
            for plane, period_map in maps.items()
        },
    }
    return Section(
        key="msm_validity_oscillator",
        title="Where the oscillator's MSM is valid",
        body="\n\n".join(parts),
        figures=figures,
        numbers=numbers,
    )
