"""The spring pendulum's summary (keys documented in the README)."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from harness.outputs.registry import SystemOutputs
from harness.outputs.summaries.common import (
    Summary,
    common_notes,
    data_fields,
    error_blocks,
    error_cell,
    error_rows,
    format_number,
    number,
    per_signal,
    per_source_rows,
    reference_amplitudes,
    relative_block,
    run_fields,
    sampled_or_common,
    si_periods,
    single_source_row,
    summary_sources,
)
from harness.runs.pendulum import SIGNALS, PendulumRun
from harness.systems.pendulum.params import PRESETS, PendulumAmplitudes
from harness.systems.pendulum.system import PENDULUM

if TYPE_CHECKING:
    from harness.outputs.scenes import PendulumScene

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
    measured_periods = run.details.measured_periods

    def per_motion(field: str) -> dict:
        # A measured period's uncertainty or crossings, per motion, under the period's keys
        # (the MSM's measured on its waveform as "msm_measured").
        return {
            motion: {
                ("msm_measured" if s == "msm" else s): number(getattr(measured_periods[s][motion], field))
                for s in measured_periods
            }
            for motion in ("z", "phi")
        }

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
    if not measured_periods["reference"]["z"].resolved:
        notes.append(
            "the reference's periods are near the internal resonance Omega_z = 2 Omega_phi (lines under 3 bins "
            "2 pi / T_run apart): read each with its uncertainty"
        )
    scales, state = prepared.scaled.scales, prepared.state
    amplitudes_ref = reference_amplitudes(run.comparison, SIGNALS)
    waveform_errors = {"msm": per_signal(run.details.waveform_errors, SIGNALS)}

    def amplitude(source: str, motion: str) -> float | None:
        # max |z| or |phi|; None for a data file without the signal.
        trajectory = sampled_or_common(run.comparison, source)
        return number(np.max(np.abs(trajectory[motion]))) if motion in trajectory.signals else None

    data = {
        "system": PENDULUM.name,
        "name": prepared.scaled.case.name,
        "params": dataclasses.asdict(params),
        "static_elongations": list(params.static_elongations),
        "physical_si": {
            **dataclasses.asdict(prepared.scaled.physical),
            # The initial state in SI (lengths in L_s): Z0 [m], V0 [m/s] (the chain's elongation
            # from static and its rate), phi0 [rad], omega0_si [rad/s].
            "Z0": state.z0 * scales.length,
            "V0": state.v0 * scales.length * scales.omega,
            "phi0": state.phi0,
            "omega0_si": state.omega0 * scales.omega,
        },
        "variant": prepared.options.variant.value,
        "initial": {
            **dataclasses.asdict(prepared.state),
            **(dataclasses.asdict(amplitudes) if amplitudes else {"a10": None, "a20": None, "psi10": None, "psi20": None}),
        },
        "period": period,
        # Every period in seconds, T_s = T_tau / omega (1 for a dimensionless case).
        "period_si": si_periods(period, scales.omega),
        # The frequency estimator's uncertainty of each measured period, the crossings'
        # cross-check, and whether the lowest internal resonance (Omega_z = 2 Omega_phi) leaves
        # the lines 3 bins 2 pi / T apart (`harness.compare.metrics.MeasuredPeriod`).
        "period_uncertainty": per_motion("uncertainty"),
        "period_crossings": per_motion("crossings"),
        "period_resolved": {
            ("msm_measured" if s == "msm" else s): bool(measured_periods[s]["z"].resolved) for s in measured_periods
        },
        "amplitude": {
            "z": {source: amplitude(source, "z") for source in metrics},
            "phi": {source: amplitude(source, "phi") for source in metrics},
        },
        "errors": errors,
        "first_period_errors": first_period_errors,
        "reference_amplitudes": amplitudes_ref,
        "errors_relative": relative_block(errors, amplitudes_ref),
        "first_period_errors_relative": relative_block(first_period_errors, amplitudes_ref),
        "waveform_errors": waveform_errors,
        "waveform_errors_relative": relative_block(waveform_errors, amplitudes_ref),
        "energy_drift": {source: number(m.energy_drift) for source, m in metrics.items()},
        "junction_residual": run.details.junction_residual,
        "msm_applicable": prepared.inversion.applicable,
        "msm_reason": (
            f"{prepared.inversion.reason}; {prepared.msm_reason}" if prepared.inversion.applicable else prepared.inversion.reason
        ),
        "notes": notes,
        **data_fields(run, SIGNALS, "L_s"),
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
        *(
            (
                f"period {motion} uncertainty",
                *(format_number(data["period_uncertainty"][motion].get("msm_measured" if s == "msm" else s)) for s in sources),
            )
            for motion in ("z", "phi")
        ),
        single_source_row(
            "period msm measured z, phi",
            sources,
            "msm",
            f"{format_number(period['z']['msm_measured'])}, {format_number(period['phi']['msm_measured'])}",
        ),
        *(
            (f"amplitude max|{motion}|", *(format_number(data["amplitude"][motion].get(s)) for s in sources))
            for motion in ("z", "phi")
        ),
        *per_source_rows(data, (("energy drift", "energy_drift"),), sources),
        *error_rows(data, SIGNALS, sources),
        *(
            single_source_row(
                f"max |{name} - ref| waveform only",
                sources,
                "msm",
                error_cell(waveform_errors["msm"][name], data["waveform_errors_relative"]["msm"][name]),
            )
            for name in SIGNALS
        ),
        # The oscillator's junction-mass law (`mujoco_predicted_x_error`) has no pendulum form.
        single_source_row("max |phi - ref| predicted (mu)", sources, "mujoco", "n/a"),
    ]
    initial = data["initial"]
    given = "given" if isinstance(prepared.scaled.case.initial, PendulumAmplitudes) else "inverted"
    amplitude_text = (
        f"a10 = {initial['a10']:.6g}, a20 = {initial['a20']:.6g}, psi10 = {initial['psi10']:.6g}, "
        f"psi20 = {initial['psi20']:.6g} ({given})"
        if amplitudes
        else "no MSM amplitudes"
    )
    state_text = f"z0 = {state.z0:.6g}, v0 = {state.v0:.6g}, phi0 = {state.phi0:.6g}, omega0 = {state.omega0:.6g}"
    title = (
        f"{data['name']}: lam = {params.lam:g}, alpha1 = {params.alpha1:g}, alpha2 = {params.alpha2:g}, "
        f"w = {params.w:g}; variant {data['variant']}; {state_text}; {amplitude_text}; "
        f"{prepared.options.periods:g} swing periods 2 pi/w (time tau, lengths L_s)"
    )
    # The variants map the same amplitudes to different states at tau = 0, and the reference
    # and MuJoCo start from the chosen variant's: say which state that is.
    start = f"start (variant {data['variant']}): {state_text}"
    if given == "given":
        start += " (the given amplitudes' state in this variant, where the reference and MuJoCo start)"
    msm_measured = None
    period_errors = [
        f"{100.0 * abs(period[m]['msm_measured'] - period[m]['reference']) / period[m]['reference']:.3g} % ({m})"
        for m in ("z", "phi")
        if period[m]["msm_measured"] is not None and period[m]["reference"]
    ]
    if period_errors:
        # What the msm_poor flag measures: the MSM waveform's measured periods against the reference's.
        msm_measured = "period error " + ", ".join(period_errors)
    return Summary(
        data=data,
        sources=sources,
        rows=rows,
        notes=notes + [start] + common_notes(data, msm_measured=msm_measured),
        title=title,
    )



def _scene(run: PendulumRun) -> PendulumScene:
    from harness.outputs.scenes import PendulumScene

    params = run.prepared.scaled.case.params
    return PendulumScene(rest_lengths=params.rest_lengths, static_elongations=params.static_elongations)


#: The pendulum's registration in the outputs layer (an entry point of group ``harness.outputs``).
OUTPUTS = SystemOutputs(
    name=PENDULUM.name, summarize=lambda run, recording: pendulum_summary(run, recording=recording), scene=_scene
)
