"""The oscillator's summary (keys documented in the README)."""

from __future__ import annotations

import dataclasses

from harness.outputs.summaries.common import (
    Summary,
    common_notes,
    error_blocks,
    error_rows,
    format_number,
    number,
    per_signal,
    per_source_rows,
    run_fields,
    single_source_row,
    summary_sources,
)
from harness.runs.oscillator import SIGNALS, OscillatorRun

OSCILLATOR_UNITS = {
    "time": "tau = omega t, omega = sqrt(k_e/m), k_e = k1 k2/(k1 + k2)",
    "length": "L = L10 + L20",
    "velocity": "L omega",
    "energy": "k_e L^2",
}


def oscillator_summary(run: OscillatorRun, *, recording: str | None) -> Summary:
    """The oscillator's summary (keys documented in the README)."""
    prepared, metrics = run.prepared, run.comparison.metrics
    params = prepared.scaled.case.params
    amplitude = prepared.inversion.amplitude
    sources = summary_sources(run)
    errors, first_period_errors = error_blocks(run.comparison, SIGNALS, sources)
    data = {
        "system": "oscillator",
        "name": prepared.scaled.case.name,
        "params": dataclasses.asdict(params),
        "physical_si": dataclasses.asdict(prepared.scaled.physical),
        "initial": {
            "z0": prepared.state.z0,
            "v0": prepared.state.v0,
            "b0": amplitude.b0 if amplitude else None,
            "psi0": amplitude.psi0 if amplitude else None,
        },
        "amplitude_x": prepared.turning.x,
        "energy": prepared.turning.energy,
        "period": {
            "exact": prepared.exact_period,
            "reference": number(metrics["reference"].period),
            "msm": number(metrics["msm"].period) if "msm" in metrics else None,
            "msm_eq33": run.details.msm_period_eq33,
            "mujoco": number(metrics["mujoco"].period),
            "mujoco_predicted": run.details.mujoco_predicted_period,
        },
        "errors": errors,
        "first_period_errors": first_period_errors,
        "waveform_errors": {"msm": per_signal(run.details.waveform_errors, SIGNALS)},
        "mujoco_predicted_x_error": run.details.mujoco_predicted_x_error,
        "amplitude": {source: number(m.amplitude) for source, m in metrics.items()},
        "energy_drift": {source: number(m.energy_drift) for source, m in metrics.items()},
        "junction_residual": run.details.junction_residual,
        "msm_applicable": prepared.inversion.applicable,
        "msm_reason": prepared.inversion.reason,
        **run_fields(
            run,
            recording=recording,
            units=OSCILLATOR_UNITS,
            msm_order=prepared.options.msm_order.value,
            reference="DOP853 on (F, v), rtol 1e-12, junction exact",
        ),
    }
    period = data["period"]
    rows = [
        (f"period (exact {period['exact']:.10g})", *(format_number(period.get(s)) for s in sources)),
        *per_source_rows(data, (("amplitude max|x|", "amplitude"), ("energy drift", "energy_drift")), sources),
        *error_rows(data, SIGNALS, sources),
        single_source_row("max |x - ref| waveform only", sources, "msm", format_number(data["waveform_errors"]["msm"]["x"])),
        single_source_row(
            "max |x - ref| predicted (mu)", sources, "mujoco", format_number(data["mujoco_predicted_x_error"])
        ),
    ]
    title = (
        f"{data['name']}: lam = {params.lam:g}, alpha1 = {params.alpha1:g}, alpha2 = {params.alpha2:g}; "
        f"z0 = {prepared.state.z0:.6g}, v0 = {prepared.state.v0:.6g}; {prepared.options.periods:g} periods "
        "(time tau, lengths L)"
    )
    return Summary(data=data, sources=sources, rows=rows, notes=common_notes(data), title=title)
