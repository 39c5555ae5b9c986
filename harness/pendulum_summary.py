"""The spring pendulum's summary (keys documented in the README)."""

from __future__ import annotations

import dataclasses

from harness.pendulum import SIGNALS, PendulumRun
from harness.pendulum_params import PRESETS
from harness.summary import (
    SOURCES,
    Summary,
    common_notes,
    error_blocks,
    error_rows,
    format_number,
    number,
    per_source_rows,
    run_fields,
)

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
    errors, first_period_errors = error_blocks(run.comparison, SIGNALS)
    period = {
        motion: {
            "reference": number(run.periods["reference"][motion]),
            # The MSM's own periods, 2 pi/(Gamma1 + Gamma2) and 2 pi/(Gamma5 + Gamma6) ...
            "msm": number(run.periods["msm_formula"][motion]) if "msm_formula" in run.periods else None,
            # ... and the same measured on its waveform, as for the other sources.
            "msm_measured": number(run.periods["msm"][motion]) if "msm" in run.periods else None,
            "mujoco": number(run.periods["mujoco"][motion]),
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
        "junction_residual": run.junction_residual,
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
        *((f"period {motion}", *(format_number(period[motion][s]) for s in SOURCES)) for motion in ("z", "phi")),
        ("period msm measured z, phi", "", f"{format_number(period['z']['msm_measured'])}, "
         f"{format_number(period['phi']['msm_measured'])}", ""),
        *per_source_rows(data, (("energy drift", "energy_drift"),)),
        *error_rows(data, SIGNALS),
    ]
    title = (
        f"{data['name']}: lam = {params.lam:g}, alpha1 = {params.alpha1:g}, alpha2 = {params.alpha2:g}, "
        f"w = {params.w:g}; variant {data['variant']}; {prepared.options.periods:g} swing periods 2 pi/w "
        "(time tau, lengths L_s)"
    )
    return Summary(data=data, rows=rows, notes=notes + common_notes(data), title=title)

