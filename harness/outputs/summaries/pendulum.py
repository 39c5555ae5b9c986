"""The spring pendulum's summary (keys documented in the README)."""

from __future__ import annotations

import dataclasses

from harness.outputs.summaries.common import (
    Summary,
    common_notes,
    error_blocks,
    error_rows,
    format_number,
    number,
    per_source_rows,
    run_fields,
    single_source_row,
    summary_sources,
)
from harness.runs.pendulum import SIGNALS, PendulumRun
from harness.systems.pendulum.params import PRESETS

PENDULUM_UNITS = {
    "time": "tau = omega t, omega = sqrt(k_e/m), k_e = k1 k2/(k1 + k2)",
    "length": "L_s = L10 + L20 + Z1r + Z2r (static length, ERRATA item 5)",
    "angle": "rad",
    "velocity": "L_s omega",
    "energy": "k_e L_s^2",
}

#: The paper omits w for Fig. 6 (ERRATA item 11).
FIG6_NOTE = "w = 0.7 is our choice for Fig. 6: the paper does not state w"


def pendulum_summary(run: PendulumRun, *, recording: str | None) -> Summary:
    prepared, metrics = run.prepared, run.comparison.metrics
    params = prepared.params
    amplitudes = prepared.inversion.amplitudes
    sources = summary_sources(run)
    errors, first_period_errors = error_blocks(run.comparison, SIGNALS, sources)
    measured = run.details.periods
    period = {
        motion: {
            "reference": number(measured["reference"][motion]),
            # The MSM's own periods, 2 pi/(Gamma1 + Gamma2) and 2 pi/(Gamma5 + Gamma6) ...
            "msm": number(measured["msm_formula"][motion]) if "msm_formula" in measured else None,
            # ... and the same measured on its waveform, as for the other sources.
            "msm_measured": number(measured["msm"][motion]) if "msm" in measured else None,
            "mujoco": number(measured["mujoco"][motion]),
            **{s: number(measured[s][motion]) for s in sources if s not in ("reference", "msm", "mujoco")},
        }
        for motion in ("z", "phi")
    }
    notes = [FIG6_NOTE] if params.w == PRESETS["fig6"].params.w else []
    data = {
        "system": "pendulum",
        "name": prepared.scaled.case.name,
        "params": dataclasses.asdict(params),
        "static_elongations": list(params.static_elongations),
        "physical_si": dataclasses.asdict(prepared.scaled.physical),
        "variant": prepared.options.variant.value,
        "initial": {
            **dataclasses.asdict(prepared.state),
            **(dataclasses.asdict(amplitudes) if amplitudes else {"a10": None, "a20": None, "psi10": None, "psi20": None}),
        },
        "period": period,
        "errors": errors,
        "first_period_errors": first_period_errors,
        "energy_drift": {source: number(m.energy_drift) for source, m in metrics.items()},
        "junction_residual": run.details.junction_residual,
        "msm_applicable": prepared.inversion.applicable,
        "msm_reason": (
            f"{prepared.inversion.reason}; {prepared.msm_reason}" if prepared.inversion.applicable else prepared.inversion.reason
        ),
        "notes": notes,
        **run_fields(
            run,
            recording=recording,
            units=PENDULUM_UNITS,
            variant=prepared.options.variant.value,
            reference="DOP853 on (F, v, phi, omega), rtol 1e-12, junction exact",
        ),
    }
    rows = [
        *((f"period {motion}", *(format_number(period[motion][s]) for s in sources)) for motion in ("z", "phi")),
        single_source_row(
            "period msm measured z, phi",
            sources,
            "msm",
            f"{format_number(period['z']['msm_measured'])}, {format_number(period['phi']['msm_measured'])}",
        ),
        *per_source_rows(data, (("energy drift", "energy_drift"),), sources),
        *error_rows(data, SIGNALS, sources),
    ]
    title = (
        f"{data['name']}: lam = {params.lam:g}, alpha1 = {params.alpha1:g}, alpha2 = {params.alpha2:g}, "
        f"w = {params.w:g}; variant {data['variant']}; {prepared.options.periods:g} swing periods 2 pi/w "
        "(time tau, lengths L_s)"
    )
    return Summary(data=data, sources=sources, rows=rows, notes=notes + common_notes(data), title=title)

