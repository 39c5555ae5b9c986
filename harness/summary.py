"""Run summaries: a JSON-ready dict, with its table rows and notes, and their renderings.

Each system builds a `Summary` from its run (`oscillator_summary` here); `text_table`,
`markdown` and `to_json` render any of them. Every number is dimensionless unless its key
says otherwise (``_si`` suffix, ``wall_seconds``); the units are in ``provenance.units``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import platform
from collections.abc import Mapping, Sequence

from harness import __version__
from harness.comparison import Comparison
from harness.mujoco_options import MujocoOptions, Timestep
from harness.oscillator import SIGNALS, OscillatorRun
from harness.params import Scales

SOURCES = ("reference", "msm", "mujoco")


@dataclasses.dataclass(frozen=True)
class Summary:
    """What a run reports.

    Attributes
    ----------
    data : dict
        The JSON summary.
    rows : list of tuple of str
        Table rows (quantity, reference, msm, mujoco).
    notes : list of str
        Lines under the table: applicability, MuJoCo settings, flags.
    title : str
        One line naming the case.
    """

    data: dict
    rows: list[tuple[str, ...]]
    notes: list[str]
    title: str


def number(value):
    """JSON has no NaN or inf: map them to None."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def format_number(value) -> str:
    return "n/a" if value is None else f"{value:.6g}"


def per_signal(errors: Mapping[str, float] | None, signals: Sequence[str]) -> dict[str, float | None]:
    return {name: number(errors[name]) if errors else None for name in signals}


def error_blocks(comparison: Comparison, signals: Sequence[str]) -> tuple[dict, dict]:
    """(errors over the run, errors over the first period) per compared source and signal."""
    metrics = comparison.metrics
    run, first = {}, {}
    for source in SOURCES[1:]:
        present = source in metrics
        run[source] = per_signal(metrics[source].errors if present else None, signals)
        first[source] = per_signal(metrics[source].first_period_errors if present else None, signals)
    return run, first


def provenance(*, timestep: Timestep, mujoco_options: MujocoOptions, scales: Scales, units: dict, **extra) -> dict:
    import mujoco
    import numpy
    import scipy

    return {
        "harness": __version__,
        "mujoco": mujoco.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "python": platform.python_version(),
        "integrator": timestep.integrator.value,
        "h": timestep.h,
        "h_si": timestep.h / scales.omega,
        "h_limit": timestep.limit,
        "omega_j_max": timestep.omega_j_max,
        "mu": mujoco_options.mu,
        "units": units,
        **extra,
    }


def run_fields(run, *, recording: str | None, units: dict, **provenance_extra) -> dict:
    """The keys every system's summary shares: MuJoCo's diagnostics, flags, the run's extent
    and its provenance (``provenance_extra`` adds the system's own entries)."""
    prepared = run.prepared
    return {
        "fast_mode_amplitude": number(run.mujoco.fast_mode_amplitude),
        "mujoco_diverged_at": run.mujoco.diverged_at,
        "flags": [{"kind": f.kind.value, "message": f.message} for f in run.flags],
        "recording": recording,
        "periods": prepared.options.periods,
        "t_end": prepared.t_end,
        "samples": int(run.comparison.grid.size),
        "wall_seconds": run.wall_seconds,
        "provenance": provenance(
            timestep=prepared.timestep,
            mujoco_options=prepared.options.mujoco,
            scales=prepared.scaled.scales,
            units=units,
            **provenance_extra,
        ),
    }


def error_rows(data: dict, signals: Sequence[str]) -> list[tuple[str, ...]]:
    rows = []
    for key, window in (("errors", "run"), ("first_period_errors", "1st period")):
        for name in signals:
            rows.append(
                (f"max |{name} - ref| ({window})", "0", *(format_number(data[key][s][name]) for s in SOURCES[1:]))
            )
    return rows


def per_source_rows(data: dict, keys: Sequence[tuple[str, str]]) -> list[tuple[str, ...]]:
    return [(label, *(format_number(data[key].get(s)) for s in SOURCES)) for label, key in keys]


def common_notes(data: dict) -> list[str]:
    provenance_ = data["provenance"]
    notes = [
        f"MSM: {'applicable' if data['msm_applicable'] else 'NOT applicable'} ({data['msm_reason']})",
        f"MuJoCo: {provenance_['integrator']}, h = {provenance_['h']:.4g}, mu = {provenance_['mu']:g}, "
        f"fast-mode amplitude {format_number(data['fast_mode_amplitude'])}",
    ]
    notes += [f"FLAG {flag['kind']}: {flag['message']}" for flag in data["flags"]]
    if data["recording"]:
        notes.append(f"recording: {data['recording']}")
    return notes


def to_json(summary: Summary) -> str:
    return json.dumps(summary.data, indent=2, allow_nan=False)


def text_table(summary: Summary) -> str:
    rows = [("quantity", *SOURCES), *summary.rows]
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = [summary.title]
    lines += ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in rows]
    return "\n".join(lines + summary.notes)


def markdown(summary: Summary) -> str:
    lines = [f"# {summary.data['name']}", "", summary.title, "", f"| quantity | {' | '.join(SOURCES)} |", "|---|---|---|---|"]
    lines += [f"| {' | '.join(row)} |" for row in summary.rows]
    return "\n".join(lines + [""] + [f"- {note}" for note in summary.notes])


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
    errors, first_period_errors = error_blocks(run.comparison, SIGNALS)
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
            "msm_eq33": run.msm_period_eq33,
            "mujoco": number(metrics["mujoco"].period),
            "mujoco_predicted": run.mujoco_predicted_period,
        },
        "errors": errors,
        "first_period_errors": first_period_errors,
        "waveform_errors": {"msm": per_signal(run.waveform_errors, SIGNALS)},
        "mujoco_predicted_x_error": run.mujoco_predicted_x_error,
        "amplitude": {source: number(m.amplitude) for source, m in metrics.items()},
        "energy_drift": {source: number(m.energy_drift) for source, m in metrics.items()},
        "junction_residual": run.junction_residual,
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
        (f"period (exact {period['exact']:.10g})", *(format_number(period[s]) for s in SOURCES)),
        *per_source_rows(data, (("amplitude max|x|", "amplitude"), ("energy drift", "energy_drift"))),
        *error_rows(data, SIGNALS),
        ("max |x - ref| waveform only", "", format_number(data["waveform_errors"]["msm"]["x"]), ""),
        ("max |x - ref| predicted (mu)", "", "", format_number(data["mujoco_predicted_x_error"])),
    ]
    title = (
        f"{data['name']}: lam = {params.lam:g}, alpha1 = {params.alpha1:g}, alpha2 = {params.alpha2:g}; "
        f"z0 = {prepared.state.z0:.6g}, v0 = {prepared.state.v0:.6g}; {prepared.options.periods:g} periods "
        "(time tau, lengths L)"
    )
    return Summary(data=data, rows=rows, notes=common_notes(data), title=title)
