"""Section 6: the tiny junction mass. MuJoCo's error against mu and the timestep, and MuJoCo corrected.

The numbers come from `harness.studies.tiny_mass`; this module draws them, formats the tables
and the goals, and writes one recording (Fig. 2(a): the reference, MuJoCo and every corrected
source, on one timeline).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from matplotlib.ticker import NullFormatter

from harness.report.figures import new_figure, save_figure
from harness.report.section import Context, Figure, Goal, GoalSource, Section, Table
from harness.solvers.mujoco.options import STABILITY_LIMIT
from harness.studies import tiny_mass as study
from harness.studies.registry import STUDIES
from harness.studies.tiny_mass import Correction, MassSweep, StepSweep, TinyMassStudy
from harness.systems.registry import SYSTEMS

KEY = "tiny_mass"
#: The corrections' recording: Fig. 2(a), every source.
RECORDED = "fig2a"
RECORDING = f"{KEY}_{RECORDED}.rrd"
LABELS = {
    study.MUJOCO: "MuJoCo",
    study.RICHARDSON2: "Richardson, 2 runs",
    study.RICHARDSON3: "Richardson, 3 runs",
    study.RESCALED: "rescaled by T_mu/T",
    study.WARPED: "warped clock",
}
INTEGRATOR_STYLES = {
    "rk4": ("tab:blue", "o", "-"),
    "euler": ("tab:red", "s", "-"),
    "implicitfast": ("tab:green", "x", ":"),
}
PRESET_COLOURS = {"fig2a": "tab:blue", "fig2b": "tab:orange", "fig6": "tab:green"}


def _g(value: float | None, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    return f"{value:.{digits}g}"


def _sources(correction: Correction) -> list[str]:
    return [s for s in (study.MUJOCO, *study.CORRECTED) if s in correction.errors]


# -- numbers ---------------------------------------------------------------------------------------


def _mass_numbers(sweep: MassSweep) -> dict:
    return {
        "system": sweep.system,
        "periods": sweep.periods,
        "slope": sweep.slope,
        "coefficient": sweep.coefficient,
        "predicted_slope": sweep.predicted_slope,
        "points": [
            {
                "mu": p.mu,
                "h": p.h,
                "steps": p.steps,
                "error": p.error,
                "signal_errors": dict(p.signal_errors),
                "predicted": p.predicted,
                "measured_over_law": p.error / p.predicted,
                "error_over_mu": p.error / p.mu,
            }
            for p in sweep.points
        ],
    }


def _step_numbers(sweep: StepSweep) -> dict:
    rk4 = sorted((p for p in sweep.points if p.integrator == "rk4" and math.isfinite(p.error)), key=lambda p: p.h)
    least = min(rk4, key=lambda p: p.error)
    euler = [p for p in sweep.points if p.integrator == "euler"]
    implicit = [p for p in sweep.points if p.integrator == "implicitfast"]
    beyond = {p.integrator: p.diverged_at for p in sweep.points if p.fraction > 1.0}
    largest_euler = max((p for p in euler if p.fraction <= 1.0), key=lambda p: p.fraction)
    return {
        "preset": sweep.preset,
        "mu": sweep.mu,
        "periods": sweep.periods,
        "limits": dict(sweep.limits),
        "orders": dict(sweep.orders),
        "fine_h": sweep.fine_h,
        "modelling_error": sweep.modelling_error,
        "order_fractions": list(study.ORDER_FRACTIONS),
        "stability_limits_h_omega_j": {i.value: limit for i, limit in STABILITY_LIMIT.items()},
        "rk4_least": {"fraction": least.fraction, "error": least.error},
        "rk4_smallest_step": {"fraction": rk4[0].fraction, "error": rk4[0].error},
        "implicitfast_equals_euler": [(p.fraction, p.error, p.total_error) for p in euler]
        == [(p.fraction, p.error, p.total_error) for p in implicit],
        "diverged_beyond_limit": beyond,
        "euler_largest_step": {"fraction": largest_euler.fraction, "total_error": largest_euler.total_error},
        "points": [
            {
                "integrator": p.integrator,
                "fraction": p.fraction,
                "h": p.h,
                "steps": p.steps,
                "error": p.error,
                "total_error": p.total_error,
                "diverged_at": p.diverged_at,
            }
            for p in sweep.points
        ],
    }


def _correction_numbers(correction: Correction) -> dict:
    return {
        "system": correction.system,
        "mu": correction.mu,
        "periods": correction.periods,
        "h": correction.h,
        "h_omega_j": list(correction.h_omega_j),
        "steps": correction.steps,
        "time_scale": correction.time_scale,
        "errors": dict(correction.errors),
        "signal_errors": {s: dict(e) for s, e in correction.signal_errors.items()},
        "first_period_errors": dict(correction.first_period_errors),
        "timestep_errors": dict(correction.timestep_errors),
        "largest_timestep_error": max(correction.timestep_errors.values()),
    }


def _goals(corrections: tuple[Correction, ...]) -> tuple[Goal, ...]:
    goals = []
    for correction in corrections:
        if correction.preset not in study.OSCILLATOR_PRESETS:
            continue
        for source in (study.RICHARDSON3, study.RESCALED, study.WARPED):
            goals.append(
                Goal(
                    name=(
                        f"MuJoCo corrected ({LABELS[source]}): max |x error| / amplitude over {correction.periods:g} periods at "
                        f"mu = {correction.mu:g}, {correction.preset}"
                    ),
                    value=correction.errors[source],
                    target=study.GOAL,
                    source=GoalSource.USER,
                    why="issue 10: corrected MuJoCo within 1e-5 of the amplitude at mu = 1e-3, 100 times under the uncorrected error",
                )
            )
    return tuple(goals)


# -- figures ---------------------------------------------------------------------------------------


def _draw_mass(mass: tuple[MassSweep, ...], context: Context) -> Figure:
    figure, axes = new_figure(1, 1, width=6.4, height=4.4)
    ax = axes[0, 0]
    for sweep in mass:
        colour = PRESET_COLOURS.get(sweep.preset)
        mus = np.array([p.mu for p in sweep.points])
        measured = ", ".join(STUDIES[sweep.system].measured)
        ax.loglog(mus, [p.error for p in sweep.points], "o", color=colour, label=f"{sweep.preset} ({measured}): MuJoCo")
        fine = np.geomspace(mus.min(), mus.max(), 50)
        ax.loglog(
            fine,
            sweep.coefficient * fine**sweep.slope,
            "-",
            color=colour,
            lw=0.8,
            label=f"fit, slope {sweep.slope:.4f}",
        )
        if not math.isnan(sweep.predicted_slope):
            ax.loglog(mus, [p.predicted for p in sweep.points], "+", ms=12, color=colour, label="first-order law")
    ax.set(
        xlabel="mu (junction mass / body mass)",
        ylabel="max |error| / amplitude",
        title=f"MuJoCo's modelling error against mu ({mass[0].periods:g} periods)",
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return save_figure(
        figure, context, f"{KEY}_mass.png", "MuJoCo's error against the junction mass, log-log, with the fitted slope"
    )


def _draw_steps(sweep: StepSweep, context: Context) -> Figure:
    figure, axes = new_figure(1, 1, width=6.4, height=4.4)
    ax = axes[0, 0]
    finite = [p.error for p in sweep.points if math.isfinite(p.error)]
    top = 3.0 * max(finite + [sweep.modelling_error])
    for integrator, limit in sweep.limits.items():
        colour, marker, line = INTEGRATOR_STYLES[integrator]
        stable = [p for p in sweep.points if p.integrator == integrator and math.isfinite(p.error)]
        diverged = [p for p in sweep.points if p.integrator == integrator and not math.isfinite(p.error)]
        ax.loglog(
            [p.h for p in stable],
            [p.error for p in stable],
            marker=marker,
            ls=line,
            color=colour,
            mfc="none",
            label=f"{integrator} (order {sweep.orders[integrator]:.2f})",
        )
        if diverged:
            ax.loglog([p.h for p in diverged], [top] * len(diverged), marker="v", ls="none", color=colour, ms=9)
        ax.axvline(limit, color=colour, ls="--", lw=0.8)
    ax.axhline(sweep.modelling_error, color="black", lw=0.8, ls="-.", label=f"modelling error at mu = {sweep.mu:g}")
    ax.set(
        xlabel="timestep h (tau units); dashed: stability limits; triangles: diverged",
        ylabel="max |x - x_fine| / amplitude",
        title=f"{sweep.preset}: timestep error at mu = {sweep.mu:g} ({sweep.periods:g} periods)",
    )
    ax.grid(True, alpha=0.3)
    ax.xaxis.set_minor_formatter(NullFormatter())  # the minor labels of a short decade overlap
    ax.legend(fontsize="small", loc="center left")
    return save_figure(
        figure,
        context,
        f"{KEY}_timestep.png",
        "Timestep error against h per integrator (against a fine RK4 run at the same mu), stability limits dashed",
    )


def _draw_corrections(corrections: tuple[Correction, ...], context: Context) -> Figure:
    figure, axes = new_figure(2, 1, width=6.4, height=4.4)
    bars, history = axes[0]
    sources = [study.MUJOCO, *study.CORRECTED]
    width = 0.8 / len(corrections)
    for k, correction in enumerate(corrections):
        x = np.arange(len(sources)) + (k - (len(corrections) - 1) / 2) * width
        values = [correction.errors.get(s, np.nan) for s in sources]
        bars.bar(x, values, width, color=PRESET_COLOURS.get(correction.preset), label=correction.preset)
        timestep = [correction.timestep_errors.get(s, np.nan) for s in sources]
        bars.plot(x, timestep, "k_", ms=8)
    bars.axhline(study.GOAL, color="red", lw=1.0, ls="--", label=f"goal {study.GOAL:g}")
    bars.set_xticks(np.arange(len(sources)), [LABELS[s] for s in sources], rotation=20, fontsize="small")
    bars.set(
        yscale="log", ylabel="max |error| / amplitude (black ticks: timestep part)", title="MuJoCo and its corrections"
    )
    bars.legend(fontsize="small")
    recorded = next(c for c in corrections if c.preset == RECORDED)
    signal = STUDIES[recorded.system].measured[0]
    display = recorded.display
    amplitude = float(np.max(np.abs(display.trajectories["reference"][signal])))
    for source in _sources(recorded):
        log_error = display.log_errors[source]
        history.semilogy(log_error.t, 10.0 ** log_error[signal] / amplitude, lw=0.8, label=LABELS[source])
    history.axhline(study.GOAL, color="red", lw=1.0, ls="--")
    history.set(
        xlabel="tau",
        ylabel=f"|{signal} - reference| / amplitude",
        title=f"{RECORDED}, mu = {recorded.mu:g}: error along the run",
    )
    history.legend(fontsize="small", loc="lower right")
    return save_figure(
        figure,
        context,
        f"{KEY}_corrections.png",
        f"Corrected MuJoCo at mu = {recorded.mu:g} over {recorded.periods:g} periods against the goal; "
        f"{RECORDED}'s errors along the run",
    )


# -- recording -------------------------------------------------------------------------------------


def _write_recording(correction: Correction, context: Context, summary: str) -> str:
    from harness.outputs.recording import write_recording
    from harness.outputs.scenes import OscillatorScene

    signals = SYSTEMS[correction.system].signals
    display = correction.display
    write_recording(
        context.out / RECORDING,
        title=f"{correction.preset}: MuJoCo corrected for the junction mass",
        trajectories=display.trajectories,
        errors=display.log_errors,
        scene=OscillatorScene(rest_lengths=correction.rest_lengths),
        summary_markdown=summary,
        signals=signals,
    )
    return RECORDING


# -- body ------------------------------------------------------------------------------------------


def _mass_table(mass: tuple[MassSweep, ...]) -> Table:
    rows = []
    for sweep in mass:
        for p in sweep.points:
            ratio = p.error / p.predicted if math.isfinite(p.predicted) else math.nan
            rows.append(
                (
                    sweep.preset,
                    _g(p.mu),
                    str(p.steps),
                    _g(p.error, 4),
                    _g(p.error / p.mu, 4),
                    _g(p.predicted, 4),
                    _g(ratio, 6),
                )
            )
    return Table(
        ("preset", "mu", "steps", "error / amplitude", "error / (mu amplitude)", "first-order law", "measured / law"),
        tuple(rows),
    )


def _step_table(sweep: StepSweep) -> Table:
    rows = tuple(
        (
            p.integrator,
            _g(p.fraction),
            _g(p.h, 4),
            str(p.steps),
            _g(p.error),
            _g(p.total_error, 4),
            "no" if p.diverged_at is None else f"at tau = {p.diverged_at:.3g}",
        )
        for p in sweep.points
    )
    return Table(("integrator", "h / limit", "h", "steps", "timestep error", "error vs reference", "diverged"), rows)


def _correction_table(corrections: tuple[Correction, ...]) -> Table:
    header = ("preset", "signals", *(LABELS[s] for s in (study.MUJOCO, *study.CORRECTED)))
    rows = []
    for c in corrections:
        cells = [
            f"{_g(c.errors[s])} (first period {_g(c.first_period_errors[s])}; step {_g(c.timestep_errors[s], 2)})"
            if s in c.errors
            else "no law"
            for s in (study.MUJOCO, *study.CORRECTED)
        ]
        rows.append((c.preset, ", ".join(STUDIES[c.system].measured), *cells))
    return Table(header, tuple(rows))


def _steps_text(steps: StepSweep, numbers: Mapping) -> str:
    text = (
        f"At {steps.preset}, mu = {steps.mu:g}, over {steps.periods:g} periods, the timestep error is measured against "
        f"a fine RK4 run at the same mu (h = {steps.fine_h:.3g}): against the reference, the modelling error "
        f"{steps.modelling_error:.3g} would swamp it. Stability limits on h (h omega_j,max = "
        + ", ".join(f"{i} {v:g}" for i, v in numbers["stability_limits_h_omega_j"].items())
        + "): "
        + ", ".join(f"{i} {limit:.4g}" for i, limit in steps.limits.items())
        + f". Observed orders (slope between {numbers['order_fractions'][0]:g} and {numbers['order_fractions'][1]:g} "
        "of each limit): " + ", ".join(f"{i} {order:.2f}" for i, order in steps.orders.items()) + ". "
    )
    beyond = numbers["diverged_beyond_limit"]
    diverged = [i for i, at in beyond.items() if at is not None]
    held = [i for i, at in beyond.items() if at is None]
    text += (
        f"At {numbers['beyond']:g} times its limit "
        + (
            ", ".join(f"{i} diverges at tau = {beyond[i]:.3g}" for i in diverged)
            if diverged
            else "no integrator diverges"
        )
        + (f"; {', '.join(held)} stays bounded" if held else "")
        + ". "
    )
    least, smallest = numbers["rk4_least"], numbers["rk4_smallest_step"]
    if least["fraction"] != smallest["fraction"]:
        text += (
            f"RK4's error is least, {least['error']:.2g}, at {least['fraction']:g} of its limit and grows again at "
            f"smaller steps ({smallest['error']:.2g} at {smallest['fraction']:g}): the imprint on x of the O(mu^2) "
            "fast mode, which RK4 damps at large steps and keeps at small ones, not RK4's truncation error. "
        )
    if numbers["implicitfast_equals_euler"]:
        text += (
            "implicitfast gives Euler's numbers to the last bit: the model has no damping for it to treat implicitly "
            "(the springs are a passive callback). "
        )
    largest = numbers["euler_largest_step"]
    if largest["total_error"] < steps.modelling_error:
        text += (
            f"Against the reference Euler's error at {largest['fraction']:g} of its limit, {largest['total_error']:.3g}, "
            f"is below the modelling error {steps.modelling_error:.3g}: its phase error has the opposite sign to the "
            "junction's slowing and cancels part of it."
        )
    return text


def _body(result: TinyMassStudy, goals: tuple[Goal, ...], numbers: Mapping) -> str:
    by_preset = {c.preset: c for c in result.corrections}
    parts = [
        "MuJoCo models the massless junction as a body of mass mu m. On the slow manifold the slow motion then has "
        "the effective mass 1 + mu S(x), S = (dz1/dx)^2, and its period is T_mu = T (1 + mu <S>/2 + O(mu^2)): an "
        "error in x proportional to mu, modelling error, not timestep error. Errors are max |s - s_ref| over every "
        "MuJoCo step of the run, relative to the reference's amplitude max |s_ref|, for x (oscillator) and for "
        "z = z1 + z2 and phi (pendulum; the larger of the two).",
        "### Error against mu",
        "Each run takes the default step (h omega_j,max = 1). Fitted slopes of log error against log mu: "
        + "; ".join(
            f"{s.preset} {s.slope:.4f} (error = {s.coefficient:.4g} mu^slope over {s.periods:g} periods"
            + (
                f"; the first-order law's own slope {s.predicted_slope:.4f}"
                if math.isfinite(s.predicted_slope)
                else "; no law"
            )
            + ")"
            for s in result.mass
        )
        + ". The coefficient grows with the run's length: the phase error is mu <S> t / 2. The pendulum has no law "
        "yet: only the fit is shown.",
        _mass_table(result.mass).markdown(),
        "### Error against the timestep",
        _steps_text(result.steps, {**numbers["step_sweep"], "beyond": numbers["config"]["beyond"]}),
        _step_table(result.steps).markdown(),
        "### Corrected MuJoCo",
        f"Each corrected source is a source in its own right, measured against the reference with the comparison's "
        f"metrics over every step, over {study.GOAL_PERIODS:g} periods at mu = {study.GOAL_MU:g}. Richardson "
        "combines runs at mu and mu/2 (2 runs: 2 x(mu/2) - x(mu), leaves O(mu^2)) and mu/4 (3 runs: (x(mu) - "
        "6 x(mu/2) + 8 x(mu/4)) / 3, leaves O(mu^3)). For the oscillator, 'rescaled' reads MuJoCo at t T_mu/T with "
        "the exact T_mu/T; 'warped' (added here to the issue's two) applies the same law along the motion: the path is unchanged and only the clock "
        "runs slower, dt_mu = sqrt(1 + mu S) dt, so MuJoCo's own samples give the massless time. The three runs of a "
        "case share one step, the default step of the smallest mass (h omega_j,max = "
        + ", ".join(f"{c.preset} " + " / ".join(f"{v:.3g}" for v in c.h_omega_j) for c in result.corrections)
        + " at mu, mu/2, mu/4), and every source is evaluated through the runs' Hermite splines. 'step' is how much "
        "a source changes when that step is halved: at most "
        + "; ".join(
            f"{numbers['corrections'][c.preset]['largest_timestep_error']:.2g} at {c.preset}"
            for c in result.corrections
        )
        + f", against the goal {study.GOAL:g}.",
        _correction_table(result.corrections).markdown(),
    ]
    fig2a = by_preset.get("fig2a")
    if fig2a is not None:
        parts.append(
            f"At fig2a two runs leave {fig2a.errors[study.RICHARDSON2]:.3g} of the amplitude (the issue: about 1e-4) and "
            f"three {fig2a.errors[study.RICHARDSON3]:.3g}. The uniform rescaling leaves {fig2a.errors[study.RESCALED]:.3g}, "
            f"{fig2a.first_period_errors[study.RESCALED]:.3g} already in the first period: the junction's inertia "
            "depends on x, so besides the period it changes the waveform, which no uniform rescaling of time removes. "
            f"The warped clock leaves {fig2a.errors[study.WARPED]:.3g}."
        )
    missed = [g for g in goals if not g.met]
    parts.append(
        f"Goal (<= {study.GOAL:g} of the amplitude, oscillator presets, full duration, mu = {study.GOAL_MU:g}): "
        f"{len(goals) - len(missed)} of {len(goals)} met."
        + (" Missed: " + "; ".join(f"{g.name}: {g.value:.3g}" for g in missed) + "." if missed else "")
    )
    for c in result.corrections:
        if math.isnan(c.time_scale):  # a system without a first-order law (the pendulum)
            parts.append(
                f"The {c.system} ({c.preset}, no law yet): Richardson with 3 runs reaches {c.errors[study.RICHARDSON3]:.3g} "
                f"({', '.join(f'{s} {e:.3g}' for s, e in c.signal_errors[study.RICHARDSON3].items())}), with 2 runs "
                f"{c.errors[study.RICHARDSON2]:.3g}, from {c.errors[study.MUJOCO]:.3g} uncorrected."
            )
    parts.append(
        f"The recording `{RECORDING}` overlays the reference, MuJoCo and every corrected source at {RECORDED}."
    )
    return "\n\n".join(parts)


def build_tiny_mass(context: Context) -> Section:
    """Section 6: run `harness.studies.tiny_mass` (quick or full), draw it, state the goals."""
    config = study.QUICK if context.quick else study.FULL
    result = study.tiny_mass_study(config, executor=context.executor, threads=context.threads)
    goals = _goals(result.corrections)
    numbers = {
        "config": {
            "mus": list(config.mus),
            "sweep_periods": config.sweep_periods,
            "fractions": list(config.fractions),
            "beyond": config.beyond,
        },
        "goal": {"target": study.GOAL, "mu": study.GOAL_MU, "periods": study.GOAL_PERIODS},
        "mass_sweeps": {s.preset: _mass_numbers(s) for s in result.mass},
        "step_sweep": _step_numbers(result.steps),
        "corrections": {c.preset: _correction_numbers(c) for c in result.corrections},
        "wall_seconds": dict(result.wall_seconds),
        "grid": {"mu": len(config.mus), "timestep": len(config.fractions) + 1},
    }
    grid = (
        f"Grid: {len(config.mus)} values of mu ({', '.join(f'{mu:g}' for mu in config.mus)}) per preset; "
        f"{len(config.fractions) + 1} timesteps per integrator, at {', '.join(f'{f:g}' for f in config.fractions)} "
        f"of its stability limit and {config.beyond:g} beyond it."
    )
    figures = (
        _draw_mass(result.mass, context),
        _draw_steps(result.steps, context),
        _draw_corrections(result.corrections, context),
    )
    recorded = next(c for c in result.corrections if c.preset == RECORDED)
    summary = f"# {RECORDED}: MuJoCo corrected for the junction mass\n\n" + _correction_table((recorded,)).markdown()
    recordings = (_write_recording(recorded, context, summary),)
    return Section(
        key=KEY,
        title="The tiny junction mass",
        body=grid + "\n\n" + _body(result, goals, numbers),
        figures=figures,
        numbers=numbers,
        goals=goals,
        recordings=recordings,
    )
