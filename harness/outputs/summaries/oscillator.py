"""The oscillator's summary (keys documented in the README)."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

from harness.outputs.registry import SystemOutputs
from harness.outputs.summaries.common import (
    STANDARD_SOURCES,
    Summary,
    common_notes,
    data_fields,
    dominance_note,
    error_blocks,
    error_cell,
    error_rows,
    format_number,
    number,
    per_signal,
    per_source_rows,
    reference_amplitudes,
    relative,
    relative_block,
    run_fields,
    si_periods,
    single_source_row,
    summary_sources,
)
from harness.runs.oscillator import OscillatorRun
from harness.systems.oscillator.system import OSCILLATOR

if TYPE_CHECKING:
    from harness.outputs.scenes import OscillatorScene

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
    errors, first_period_errors = error_blocks(run.comparison, run.signals, sources)
    scales = prepared.scaled.scales
    amplitudes = reference_amplitudes(run.comparison, run.signals)
    waveform_errors = {"msm": per_signal(run.details.waveform_errors, run.signals)}
    # One spring has no junction: nothing for a junction mass mu to predict.
    junction = len(prepared.chain.springs) > 1
    predicted_x_error = run.details.mujoco_predicted_x_error if junction else None
    data = {
        "system": OSCILLATOR.name,
        "name": prepared.scaled.case.name,
        "params": dataclasses.asdict(params),
        "physical_si": {
            **dataclasses.asdict(prepared.scaled.physical),
            # The initial state in SI: Z0 [m], V0 [m/s].
            "Z0": prepared.state.z0 * scales.length,
            "V0": prepared.state.v0 * scales.length * scales.omega,
        },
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
            "mujoco_predicted": run.details.mujoco_predicted_period if junction else None,
            # A data file's, measured on its samples.
            **{s: number(metrics[s].period) for s in sources if s not in STANDARD_SOURCES},
        },
        # The estimator's uncertainty of each measured period, and the crossings' cross-check
        # (`harness.compare.metrics.MeasuredPeriod`).
        "period_uncertainty": {source: number(m.period_uncertainty) for source, m in metrics.items()},
        "period_crossings": {source: number(m.period_crossings) for source, m in metrics.items()},
        "errors": errors,
        "first_period_errors": first_period_errors,
        "reference_amplitudes": amplitudes,
        "errors_relative": relative_block(errors, amplitudes),
        "first_period_errors_relative": relative_block(first_period_errors, amplitudes),
        "waveform_errors": waveform_errors,
        "waveform_errors_relative": relative_block(waveform_errors, amplitudes),
        "mujoco_predicted_x_error": predicted_x_error,
        "amplitude": {source: number(m.amplitude) for source, m in metrics.items()},
        "energy_drift": {source: number(m.energy_drift) for source, m in metrics.items()},
        "junction_residual": run.details.junction_residual,
        "msm_applicable": prepared.inversion.applicable,
        "msm_reason": run.details.msm_reason or prepared.inversion.reason,
        **data_fields(run, run.signals, "L"),
        **run_fields(
            run,
            recording=recording,
            units=OSCILLATOR_UNITS,
            msm_order=prepared.options.msm_order.value,
            reference="DOP853 on (F, v), rtol 1e-12, junction exact",
        ),
    }
    period = data["period"]
    # Every period in seconds, T_s = T_tau / omega (for a dimensionless case omega = 1: the
    # same numbers, in the default physical form m = L = k_e = 1).
    data["period_si"] = si_periods(period, scales.omega)
    rows = [
        (f"period (exact {period['exact']:.10g})", *(format_number(period.get(s)) for s in sources)),
        *per_source_rows(
            data,
            (("period uncertainty", "period_uncertainty"), ("period by crossings (check)", "period_crossings")),
            sources,
        ),
        *per_source_rows(data, (("amplitude max|x|", "amplitude"), ("energy drift", "energy_drift")), sources),
        *error_rows(data, run.signals, sources),
        single_source_row(
            "max |x - ref| waveform only",
            sources,
            "msm",
            error_cell(waveform_errors["msm"]["x"], data["waveform_errors_relative"]["msm"]["x"]),
        ),
    ]
    if junction:
        rows.append(
            single_source_row(
                "max |x - ref| predicted (mu)",
                sources,
                "mujoco",
                error_cell(predicted_x_error, relative(predicted_x_error, amplitudes["x"])),
            )
        )
    msm_measured = None
    if period["msm_eq33"] is not None:
        # What the msm_poor flag measures: the MSM's period 2 pi / Gamma = (33) against the exact
        # one, and the waveform-only x error against the amplitude.
        msm_measured = f"period error {100.0 * abs(period['msm_eq33'] - period['exact']) / period['exact']:.3g} %"
        waveform_x = relative(waveform_errors["msm"]["x"], prepared.turning.x)
        if waveform_x is not None:
            msm_measured += f", waveform-only x error {100.0 * waveform_x:.3g} % of the amplitude"
    notes = common_notes(
        data,
        msm_measured=msm_measured,
        mujoco_notes=dominance_note(errors["mujoco"]["x"], number(predicted_x_error)) if junction else (),
    )
    if hasattr(params, "springs"):
        springs = " + ".join(_spring_words(spring) for spring in params.springs)
        units = "time tau, lengths L, stiffnesses in k_e = 1 / (1/k1 + ... + 1/kN)"
    else:
        springs = f"lam = {params.lam:g}, alpha1 = {params.alpha1:g}, alpha2 = {params.alpha2:g}"
        units = "time tau, lengths L"
    title = (
        f"{data['name']}: {springs}; "
        f"z0 = {prepared.state.z0:.6g}, v0 = {prepared.state.v0:.6g}; {prepared.options.periods:g} periods "
        f"({units})"
    )
    return Summary(data=data, sources=sources, rows=rows, notes=notes, title=title)


#: The dimensionless name of a law's key in the title (``Lambda`` scaled by L^2 is alpha).
_DIMENSIONLESS_KEYS = {"Lambda": "alpha"}


def _spring_words(spring) -> str:
    """A dimensionless spring of the chain as the title shows it: ``cubic(stiffness 1.12 k_e,
    alpha=0.8)``, its stiffness in units of the chain's effective one."""
    values = "".join(
        f", {_DIMENSIONLESS_KEYS.get(key, key)}={value if isinstance(value, str) else format(value, 'g')}"
        for key, value in spring.values
    )
    return f"{spring.law}(stiffness {spring.k:.4g} k_e{values})"


def _scene(run: OscillatorRun) -> OscillatorScene:
    from harness.outputs.scenes import OscillatorScene

    return OscillatorScene(rest_lengths=run.prepared.scaled.case.params.rest_lengths)


#: The oscillator's registration in the outputs layer (an entry point of group ``harness.outputs``).
OUTPUTS = SystemOutputs(
    name=OSCILLATOR.name, summarize=lambda run, recording: oscillator_summary(run, recording=recording), scene=_scene
)
