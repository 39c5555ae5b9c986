"""Sections 4 and 5 (pendulum): Figs. 7 and 8, and where the pendulum's MSM (41)-(43) is valid.

The numbers come from `harness.studies.pendulum_msm`; this module draws them and formats the
Markdown from them.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure as MplFigure
from matplotlib.ticker import NullFormatter, ScalarFormatter

from harness.report.figures import error_contours, error_mesh, indicative, new_figure, save_figure, signed_colorbar
from harness.report.section import Context, Section, Table
from harness.solvers.msm.pendulum import Variant
from harness.studies import pendulum_msm as study

#: Figs. 7-8: grid points of each formula curve (microseconds each, so dense in both modes), the
#: reference's points along lam and along w (`fig7_8_study` adds Fig. 6's value and the resonance
#: edge: 3 + 3 quick, 17 + 18 full), and the points of each curve that also run MuJoCo. A point
#: costs 0.35 s on an idle core, 1.3 s at a load of 4 on the 2 cores, MuJoCo 0.5-1.1 s more
#: (measured): quick mode runs 2 x (3 + 3) points, 4 with MuJoCo.
FIG7_8_RESOLUTION = {True: (81, 2, 1, 1), False: (81, 16, 16, 3)}
#: Points of the validity map (w, amplitude scale; Fig. 6's point added), and its variant.
VALIDITY_RESOLUTION = {True: (2, 1), False: (12, 7)}
VALIDITY_VARIANT = Variant.PRINTED
#: Floor of the maps' colour scales: the signed one turns linear within it (SymLogNorm's
#: linthresh), the unsigned one draws errors below it at it. The map's errors lie between 4e-5
#: and 0.7 (a quick report, measured), so 1e-5 keeps them all on the logarithmic part.
VALIDITY_COLOUR_FLOOR = 1e-5
COLOURS = {Variant.PRINTED: "tab:orange", Variant.CORRECTED: "tab:green"}
MOTIONS = {"z": "T_z (longitudinal)", "phi": "T_phi (swing)"}


def _percent(value: float) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{100.0 * value:.3g} %"


def _number(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def _point_numbers(result: study.PointResult) -> dict:
    p = result.point
    return {
        "lam": p.lam,
        "w": p.w,
        "a10": p.a10,
        "a20": p.a20,
        "variant": p.variant.value,
        "formula": dict(result.formula),
        "reference": {m: _number(v.value) for m, v in result.reference.items()},
        "reference_uncertainty": {m: _number(v.uncertainty) for m, v in result.reference.items()},
        "reference_crossings": {m: _number(v.crossings) for m, v in result.reference.items()},
        "resolved": result.resolved,
        "period_error": {m: _number(v) for m, v in result.period_errors.items()},
        "waveform_error": {m: _number(v) for m, v in result.waveform_errors.items()},
        "mujoco": None if result.mujoco is None else {m: _number(v.value) for m, v in result.mujoco.items()},
        "mujoco_uncertainty": None if result.mujoco is None else {m: _number(v.uncertainty) for m, v in result.mujoco.items()},
    }


def _log_lam(axis) -> None:
    """A log lam axis labelled in plain numbers, without the crowded minor labels."""
    axis.set_xscale("log")
    axis.xaxis.set_major_formatter(ScalarFormatter())
    axis.xaxis.set_minor_formatter(NullFormatter())


def _mark_resonance(axis) -> None:
    low, high = study.RESONANCE_BAND
    axis.axvspan(low, high, color="grey", alpha=0.3, lw=0)
    axis.axvline(0.5, color="grey", lw=0.8, ls=":", label="4 w^2 = 1")


#: Figs. 7 and 8 by the axis they vary: the figure's number and the parameter it fixes.
FIGURES = {"lam": (7, f"w = {study.FIG7_W:g}"), "w": (8, f"lam = {study.FIG8_LAM:g}")}


def _broken_at_resonance(axis_name: str, x: np.ndarray, *ys: np.ndarray) -> tuple[np.ndarray, ...]:
    """``x`` and ``ys`` with a NaN point inserted at 2 w = 1 along w, so that no line is drawn
    across the band where (41)-(43) are refused; along lam unchanged."""
    if axis_name != "w":
        return (x, *ys)
    at = int(np.searchsorted(x, study.RESONANCE_W))
    return (np.insert(x, at, study.RESONANCE_W), *(np.insert(y, at, np.nan) for y in ys))


def _style_axis(ax, axis_name: str) -> None:
    if axis_name == "lam":
        _log_lam(ax)
    else:
        _mark_resonance(ax)


def _draw_periods(ax, curve: study.Curve, motion: str) -> None:
    """One panel: T_``motion`` of (41)-(43), the reference from each variant's start, MuJoCo."""
    ax.plot(curve.formula_x, curve.formula[motion], "k--", lw=1.2, label="(41)-(43), both variants")
    for variant in Variant:
        x, reference, uncertainty = _broken_at_resonance(
            curve.axis, curve.x(variant), curve.reference(variant, motion), curve.uncertainty(variant, motion)
        )
        ax.errorbar(
            x,
            reference,
            yerr=uncertainty,
            fmt="o-",
            ms=3,
            lw=0.8,
            color=COLOURS[variant],
            label=f"reference from the {variant.value} start",
        )
        with_mujoco = [r for r in curve.points[variant] if r.mujoco is not None]
        ax.plot(
            [getattr(r.point, curve.axis) for r in with_mujoco],
            [r.mujoco[motion].value for r in with_mujoco],
            "x",
            ms=8,
            color=COLOURS[variant],
            label=f"MuJoCo ({variant.value} start)",
        )
    number, fixed = FIGURES[curve.axis]
    _style_axis(ax, curve.axis)
    ax.set(xlabel=curve.axis, ylabel="period (tau)", title=f"Fig. {number} ({fixed}): {MOTIONS[motion]}")
    ax.legend(fontsize="x-small")


def _draw_errors(ax, curve: study.Curve) -> None:
    """One panel: |formula - reference| / reference of T_z and T_phi per variant, with the reference's uncertainty."""
    for variant in Variant:
        results = curve.points[variant]
        for motion, fmt in (("z", "o-"), ("phi", "s--")):
            x, error, uncertainty = _broken_at_resonance(
                curve.axis,
                curve.x(variant),
                np.array([r.period_errors[motion] for r in results]),
                np.array([r.relative_uncertainties[motion] for r in results]),
            )
            ax.errorbar(
                x, error, yerr=uncertainty, fmt=fmt, ms=3, color=COLOURS[variant], label=f"T_{motion}, {variant.value}"
            )
    number, fixed = FIGURES[curve.axis]
    ax.set(
        xlabel=curve.axis,
        ylabel="|formula - reference| / reference",
        yscale="log",
        title=f"Fig. {number} ({fixed}): period error",
    )
    _style_axis(ax, curve.axis)
    for level in study.LEVELS:
        ax.axhline(level, color="grey", lw=0.6, ls="--")
    ax.legend(fontsize="x-small")


def _draw_curves(curves: study.Curves) -> tuple[MplFigure, MplFigure]:
    """Figs. 7 and 8 as two matplotlib figures, not yet saved: the periods (rows Fig. 7, Fig. 8;
    columns T_z, T_phi) and the period errors (Fig. 7, Fig. 8)."""
    figure, axes = new_figure(2, 2, width=5.6, height=3.6)
    errors_figure, error_axes = new_figure(2, 1, width=5.6, height=3.6)
    for row, curve in enumerate((curves.lam, curves.w)):
        for column, motion in enumerate(MOTIONS):
            _draw_periods(axes[row][column], curve, motion)
        _draw_errors(error_axes[0][row], curve)
    fixed = f"alpha1 = {study.ALPHA1:g}, alpha2 = {study.ALPHA2:g}, a10 = {study.A10:g}, a20 = {study.A20:g}"
    suptitle = f"Fig. 7 at {FIGURES['lam'][1]}, Fig. 8 at {FIGURES['w'][1]}; {fixed}"
    figure.suptitle(suptitle)
    errors_figure.suptitle(suptitle)
    return figure, errors_figure


def _nearest(results, axis_name: str, value: float) -> study.PointResult:
    return min(results, key=lambda r: abs(getattr(r.point, axis_name) - value))


def build_fig7_8(context: Context) -> Section:
    """Figs. 7 and 8: the periods against lam and against w, both variants, with MuJoCo on a subset."""
    formula_count, lam_count, w_count, mujoco_points = FIG7_8_RESOLUTION[context.quick]
    curves = study.fig7_8_study(
        formula_count=formula_count,
        lam_count=lam_count,
        w_count=w_count,
        mujoco_points=mujoco_points,
        executor=context.executor,
    )
    periods_figure, errors_figure = _draw_curves(curves)
    figures = (
        save_figure(
            periods_figure,
            context,
            "fig7_8_periods.png",
            "Figs. 7 and 8: T_z and T_phi of (41)-(43) (dashed, the same for both variants) against the reference "
            "run from each variant's start (error bars: the estimator's uncertainty) and MuJoCo (x); "
            "grey: the band where (41)-(43) are refused around 4 w^2 = 1, dotted: 2 w = 1",
        ),
        save_figure(
            errors_figure,
            context,
            "fig7_8_errors.png",
            "Figs. 7 and 8: relative period error of (41)-(43) against the reference, with the reference's uncertainty",
        ),
    )
    grid = {
        "formula_lam_points": int(curves.lam.formula_x.size),
        "formula_w_points": int(curves.w.formula_x.size),
        "formula_w_refused": int(np.count_nonzero(np.isnan(curves.w.formula["z"]))),
        "reference_lam_points": len(curves.lam.points[Variant.PRINTED]),
        "reference_w_points": len(curves.w.points[Variant.PRINTED]),
    }
    numbers: dict = {
        "w_fig7": study.FIG7_W,
        "lam_fig8": study.FIG8_LAM,
        "amplitudes": {"a10": study.A10, "a20": study.A20},
        "periods_per_run": study.PERIODS,
        "resonance_band_w": list(study.RESONANCE_BAND),
        "grid": grid,
        # One formula curve per axis: 2 pi / (Gamma1 + Gamma2) and 2 pi / (Gamma5 + Gamma6) take no
        # variant; NaN (null) where (41)-(43) are refused.
        "formula_curve": {
            curve.axis: {
                curve.axis: curve.formula_x.tolist(),
                **{m: [_number(v) for v in curve.formula[m]] for m in MOTIONS},
                "variants": [v.value for v in Variant],
            }
            for curve in (curves.lam, curves.w)
        },
        "lam_curve": {v.value: [_point_numbers(r) for r in rs] for v, rs in curves.lam.points.items()},
        "w_curve": {v.value: [_point_numbers(r) for r in rs] for v, rs in curves.w.points.items()},
    }
    rows, summary = [], {}
    for variant in Variant:
        fig6 = _nearest(curves.w.points[variant], "w", study.FIG7_W)
        edge = min(curves.w.points[variant], key=lambda r: abs(4.0 * r.point.w**2 - 1.0))
        worst_lam = max(curves.lam.points[variant], key=lambda r: max(r.period_errors.values()))
        worst_w = max(curves.w.points[variant], key=lambda r: max(r.period_errors.values()))
        summary[variant.value] = {
            "fig6_period_error": dict(fig6.period_errors),
            "fig6_uncertainty": dict(fig6.relative_uncertainties),
            "resonance_edge_w": edge.point.w,
            "resonance_edge_period_error": dict(edge.period_errors),
            "resonance_edge_uncertainty": dict(edge.relative_uncertainties),
            "resonance_edge_resolved": edge.resolved,
            "worst_lam": {"lam": worst_lam.point.lam, "period_error": dict(worst_lam.period_errors)},
            "worst_w": {"w": worst_w.point.w, "period_error": dict(worst_w.period_errors)},
        }
        rows.append(
            (
                variant.value,
                f"{_percent(fig6.period_errors['z'])}, {_percent(fig6.period_errors['phi'])}",
                f"{fig6.relative_uncertainties['z']:.2g}, {fig6.relative_uncertainties['phi']:.2g}",
                f"{_percent(max(worst_lam.period_errors.values()))} at lam = {worst_lam.point.lam:.3g}",
                f"{_percent(max(worst_w.period_errors.values()))} at w = {worst_w.point.w:.3g}",
                f"w = {edge.point.w:.4g}: {_percent(edge.period_errors['z'])}, {_percent(edge.period_errors['phi'])} "
                f"(uncertainty {edge.relative_uncertainties['z']:.2g}, {edge.relative_uncertainties['phi']:.2g}; "
                f"{'resolved' if edge.resolved else 'lines unresolved'})",
            )
        )
    numbers["summary"] = summary
    mujoco_gaps = [
        abs(r.mujoco[m].value - r.reference[m].value) / r.reference[m].value
        for curve in (curves.lam, curves.w)
        for rs in curve.points.values()
        for r in rs
        if r.mujoco is not None
        for m in ("z", "phi")
    ]
    numbers["mujoco_largest_relative_gap"] = max(mujoco_gaps)
    numbers["mujoco_runs"] = len(mujoco_gaps) // 2
    table = Table(
        (
            "variant (start)",
            "period error at Fig. 6 (z, phi)",
            "reference uncertainty there (rel.)",
            "worst along lam",
            "worst along w",
            "next to 4 w^2 = 1",
        ),
        tuple(rows),
    )
    body = (
        f"Fig. 7 is T against lam at w = {study.FIG7_W:g}, Fig. 8 T against w at lam = {study.FIG8_LAM:g} (the paper "
        f"states neither: Fig. 6's, ours), alpha1 = {study.ALPHA1:g}, alpha2 = {study.ALPHA2:g}, a10 = {study.A10:g}, "
        f"a20 = {study.A20:g}, psi10 = psi20 = 0. The formula periods 2 pi/(Gamma1 + Gamma2) and 2 pi/(Gamma5 + Gamma6) "
        "are the same for both variants; each variant's amplitudes map to its own state at tau = 0, and the reference "
        f"runs {study.PERIODS:g} swings 2 pi / w from it. Its periods come from the frequency estimator (the two "
        "fundamentals fitted to z and phi with their combination lines), with the estimator's uncertainty; MuJoCo "
        f"(mu = 1e-4, RK4) ran on {numbers['mujoco_runs']} of the points and differs from the reference by at most "
        f"{numbers['mujoco_largest_relative_gap']:.2g} relative. (41)-(43) are refused within |4 w^2 - 1| < "
        f"{study.RESONANCE_MARGIN:g} (w in [{study.RESONANCE_BAND[0]:.4g}, {study.RESONANCE_BAND[1]:.4g}]), where "
        "the curves break.\n\nGrid: the formula at "
        f"{grid['formula_lam_points']} lam and {grid['formula_w_points']} w values ({grid['formula_w_refused']} of "
        "them refused, left blank), the reference (per variant) at "
        f"{grid['reference_lam_points']} lam and {grid['reference_w_points']} w values.\n\n"
        + table.markdown()
    )
    return Section(
        key="fig7_8",
        title="Figs. 7 and 8: the pendulum's periods against lam and against w",
        body=body,
        figures=figures,
        numbers=numbers,
    )


def _grid_text(result: study.ValidityMap) -> str:
    return f"{result.scales.size} x {result.ws.size}"


def _full_grid_text() -> str:
    w_count, scale_count = VALIDITY_RESOLUTION[False]
    return f"{study.scale_axis(scale_count).size} x {study.w_axis(w_count).size}"


def _draw_maps(result: study.ValidityMap, context: Context):
    """The signed period errors of T_z and T_phi (diverging, symmetric-log) and the waveform-only
    error (unsigned by nature: a largest |difference|; sequential, log); contours at +-1 % and
    +-10 % only on the full grid: a quick grid is `indicative`."""
    maps = (
        (result.signed_period_error_z, "T_z error of (41)-(43)", True),
        (result.signed_period_error_phi, "T_phi error of (41)-(43)", True),
        (result.waveform_error, "waveform-only error / amplitude", False),
    )
    quick = context.quick
    shown_as = f", {indicative(_grid_text(result))}" if quick else ""
    figure, axes = new_figure(3, 1, width=4.6, height=3.8)
    for column, (values, title, signed) in enumerate(maps):
        ax = axes[0][column]
        mesh = error_mesh(ax, result.ws, result.scales, values, signed=signed, floor=VALIDITY_COLOUR_FLOOR)
        if signed:
            signed_colorbar(figure, mesh, ax, "(formula - reference) / reference  (> 0: (41)-(43) long)")
        else:
            figure.colorbar(mesh, ax=ax, label="max |difference| / max |reference|", extend="min")
        if not quick:
            error_contours(ax, result.ws, result.scales, mesh, study.LEVELS)
        unresolved = ~result.resolved & result.has_state
        w_grid, s_grid = np.meshgrid(result.ws, result.scales)
        ax.plot(w_grid[unresolved], s_grid[unresolved], "k.", ms=3, label="lines unresolved")
        _mark_resonance(ax)
        ax.plot([study.FIG7_W], [1.0], "r*", ms=10, label="Fig. 6")
        ax.set(xlabel="w", ylabel="amplitude scale s: (a10, a20) = s (0.07, 0.27)", yscale="log", title=title + shown_as)
        ax.legend(fontsize="x-small", loc="lower left")
    contours_text = (
        "no contours (a quick grid)"
        if quick
        else "contours at -10, -1, +1, +10 % on the signed maps and 1, 10 % on the waveform map (dashed at 1 %, solid at 10 %)"
    )
    return save_figure(
        figure,
        context,
        "msm_validity_pendulum.png",
        f"Where (41)-(43) hold ({result.variant.value} variant, lam = {study.FIG8_LAM:g}, grid {_grid_text(result)} "
        f"(s, w){shown_as}): the signed period errors on a diverging scale (red: the formula's period long, blue: "
        f"short; linear within +-{VALIDITY_COLOUR_FLOOR:g}) and the waveform-only error, unsigned by nature, on a log "
        f"scale; {contours_text}; grey: the refused band around 4 w^2 = 1; dots: lines under 3 bins apart; white: no "
        "valid start state",
    )


def build_pendulum_validity(context: Context) -> Section:
    """Maps of the pendulum's MSM period and waveform-only errors over (w, amplitude)."""
    w_count, scale_count = VALIDITY_RESOLUTION[context.quick]
    result = study.validity_study(
        w_count=w_count, scale_count=scale_count, variant=VALIDITY_VARIANT, executor=context.executor
    )
    figure = _draw_maps(result, context)
    fig6_w = int(np.argmin(np.abs(result.ws - study.FIG7_W)))
    fig6_s = int(np.argmin(np.abs(result.scales - 1.0)))
    at_fig6 = {
        "period_error_z": float(result.period_error_z[fig6_s, fig6_w]),
        "period_error_phi": float(result.period_error_phi[fig6_s, fig6_w]),
        "waveform_error": float(result.waveform_error[fig6_s, fig6_w]),
        "uncertainty_z": float(result.uncertainty_z[fig6_s, fig6_w]),
        "uncertainty_phi": float(result.uncertainty_phi[fig6_s, fig6_w]),
    }
    worst_period = np.maximum(result.period_error_z, result.period_error_phi)
    limits = {
        name: {
            f"{level:g}": study.largest_valid_scale(values, result.scales, level) for level in study.LEVELS
        }
        for name, values in (("period", worst_period), ("waveform", result.waveform_error))
    }
    has_state = result.has_state
    fractions = {
        name: {f"{level:g}": float(np.mean(values[has_state] > level)) for level in study.LEVELS}
        for name, values in (("period", worst_period), ("waveform", result.waveform_error))
    }
    numbers = {
        "variant": result.variant.value,
        "lam": study.FIG8_LAM,
        "ws": result.ws.tolist(),
        "scales": result.scales.tolist(),
        "period_error_z": result.period_error_z.tolist(),
        "period_error_phi": result.period_error_phi.tolist(),
        "uncertainty_z": result.uncertainty_z.tolist(),
        "uncertainty_phi": result.uncertainty_phi.tolist(),
        "waveform_error": result.waveform_error.tolist(),
        "signed_period_error_z": result.signed_period_error_z.tolist(),
        "signed_period_error_phi": result.signed_period_error_phi.tolist(),
        "resolved": result.resolved.tolist(),
        "at_fig6": at_fig6,
        "points_without_state": int(np.count_nonzero(~has_state)),
        "largest_scale_below": limits,
        "fraction_above": fractions,
        "grid": {"scale": int(result.scales.size), "w": int(result.ws.size)},
        # On a quick grid the fractions are counts of a few points, kept for the claims' "exceeded
        # anywhere" and not quoted as areas (the body leaves them out).
        "indicative": indicative(_grid_text(result)) if context.quick else None,
    }
    rows = tuple(
        (
            f"{w:.3g}",
            *(
                "none" if limits[name][f"{level:g}"][i] is None else f"{limits[name][f'{level:g}'][i]:.3g}"
                for name in ("period", "waveform")
                for level in study.LEVELS
            ),
            "yes" if result.resolved[:, i].all() else "no",
        )
        for i, w in enumerate(result.ws)
    )
    table = Table(
        (
            "w",
            "largest s, period error < 1 %",
            "< 10 %",
            "largest s, waveform error < 1 %",
            "< 10 %",
            "lines resolved",
        ),
        rows,
    )
    body = (
        f"The {result.variant.value} variant at lam = {study.FIG8_LAM:g} (alpha1 = {study.ALPHA1:g}, alpha2 = "
        f"{study.ALPHA2:g}), amplitudes (a10, a20) = s ({study.A10:g}, {study.A20:g}), each point run "
        f"{study.PERIODS:g} swings from its own start. The period error is |formula - reference| / reference of "
        "T_z and T_phi (the worse of the two below); the waveform-only error is (41)-(43) advanced at the reference's "
        "measured frequencies against the reference, the largest of max |difference| / max |reference| over z1, z2 "
        "and phi.\n\n"
        f"Where the MSM fails, in numbers: at Fig. 6 (w = {study.FIG7_W:g}, s = 1) the period errors are "
        f"{_percent(at_fig6['period_error_z'])} (T_z) and {_percent(at_fig6['period_error_phi'])} (T_phi), with "
        f"reference uncertainties {at_fig6['uncertainty_z']:.2g} and {at_fig6['uncertainty_phi']:.2g} relative, and "
        f"the waveform-only error is {_percent(at_fig6['waveform_error'])} of the amplitude. "
        + (
            f"The map is {indicative(_grid_text(result))}: it quotes no shares of the plane and draws no contours "
            f"(the full run's grid is {_full_grid_text()}). "
            if context.quick
            else f"Over the map the period error exceeds 1 % at {_percent(fractions['period']['0.01'])} and 10 % at "
            f"{_percent(fractions['period']['0.1'])} of the points; the waveform-only error exceeds 1 % at "
            f"{_percent(fractions['waveform']['0.01'])} and 10 % at {_percent(fractions['waveform']['0.1'])} (of the "
            "points with a state). "
        )
        + f"At {numbers['points_without_state']} points the variant maps the amplitudes to no valid state (e.g. "
        "phi0 beyond pi), and the MSM cannot even be started. Near 4 w^2 = 1 the reference's own periods carry a large "
        "uncertainty (the lines are not resolved over 10 swings): read those points with it.\n\n"
        f"Grid: {result.scales.size} x {result.ws.size} (amplitude scale s, log-spaced over "
        f"[{study.SCALE_RANGE[0]:g}, {study.SCALE_RANGE[1]:g}] and 1; w over [{study.W_RANGE[0]:g}, "
        f"{study.W_RANGE[1]:g}] with Fig. 6's w and the resonance edge).\n\n" + table.markdown()
    )
    return Section(
        key="msm_validity_pendulum",
        title="Where the pendulum's MSM (41)-(43) is valid",
        body=body,
        figures=(figure,),
        numbers=numbers,
    )
