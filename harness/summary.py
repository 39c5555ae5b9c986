"""The run summary: one JSON-ready dict, and the table and Markdown views of it.

Every number is dimensionless (tau = omega t, lengths in L = L10 + L20, energies in
k_e L^2) unless its key says otherwise (``_si`` suffix, ``wall_seconds``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import platform

from harness import __version__
from harness.oscillator import SIGNALS, OscillatorRun

UNITS = {
    "time": "tau = omega t, omega = sqrt(k_e/m), k_e = k1 k2/(k1 + k2)",
    "length": "L = L10 + L20",
    "velocity": "L omega",
    "energy": "k_e L^2",
}


def _number(value):
    """JSON has no NaN or inf: map them to None."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _per_signal(errors: dict[str, float] | None) -> dict[str, float | None]:
    return {name: _number(errors[name]) if errors else None for name in SIGNALS}


def provenance(run: OscillatorRun) -> dict:
    import mujoco
    import numpy
    import scipy

    step = run.prepared.timestep
    return {
        "harness": __version__,
        "mujoco": mujoco.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "python": platform.python_version(),
        "integrator": step.integrator.value,
        "h": step.h,
        "h_si": step.h / run.prepared.scaled.scales.omega,
        "h_limit": step.limit,
        "omega_j_max": step.omega_j_max,
        "mu": run.prepared.options.mujoco.mu,
        "msm_order": run.prepared.options.msm_order.value,
        "reference": "DOP853 on (F, v), rtol 1e-12, junction exact",
        "units": UNITS,
    }


def summary_dict(run: OscillatorRun, *, recording: str | None) -> dict:
    """The JSON summary of a run (keys documented in the README)."""
    prepared, metrics = run.prepared, run.comparison.metrics
    params = prepared.scaled.case.params
    amplitude = prepared.inversion.amplitude
    msm_metrics = metrics.get("msm")
    return {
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
            "reference": _number(metrics["reference"].period),
            "msm": _number(msm_metrics.period) if msm_metrics else None,
            "msm_eq33": run.msm_period_eq33,
            "mujoco": _number(metrics["mujoco"].period),
            "mujoco_predicted": run.mujoco_predicted_period,
        },
        "errors": {source: _per_signal(metrics[source].errors if source in metrics else None) for source in ("msm", "mujoco")},
        "first_period_errors": {
            source: _per_signal(metrics[source].first_period_errors if source in metrics else None)
            for source in ("msm", "mujoco")
        },
        "waveform_errors": {"msm": _per_signal(run.waveform_errors)},
        "mujoco_predicted_x_error": run.mujoco_predicted_x_error,
        "amplitude": {source: _number(m.amplitude) for source, m in metrics.items()},
        "energy_drift": {source: _number(m.energy_drift) for source, m in metrics.items()},
        "junction_residual": run.junction_residual,
        "msm_applicable": prepared.inversion.applicable,
        "msm_reason": prepared.inversion.reason,
        "fast_mode_amplitude": _number(run.mujoco.fast_mode_amplitude),
        "mujoco_diverged_at": run.mujoco.diverged_at,
        "flags": [{"kind": f.kind.value, "message": f.message} for f in run.flags],
        "recording": recording,
        "periods": prepared.options.periods,
        "t_end": prepared.t_end,
        "samples": int(run.comparison.grid.size),
        "wall_seconds": run.wall_seconds,
        "provenance": provenance(run),
    }


def to_json(summary: dict) -> str:
    return json.dumps(summary, indent=2, allow_nan=False)


def _format(value) -> str:
    return "n/a" if value is None else f"{value:.6g}"


def table_rows(summary: dict) -> list[tuple[str, ...]]:
    """Rows (quantity, reference, msm, mujoco) shared by the text table and the Markdown."""
    period, errors = summary["period"], summary["errors"]
    rows = [
        ("period (exact {:.10g})".format(period["exact"]), _format(period["reference"]), _format(period["msm"]), _format(period["mujoco"])),
        ("amplitude max|x|", *(_format(summary["amplitude"].get(s)) for s in ("reference", "msm", "mujoco"))),
        ("energy drift", *(_format(summary["energy_drift"].get(s)) for s in ("reference", "msm", "mujoco"))),
    ]
    for name in SIGNALS:
        rows.append((f"max |{name} - ref| (run)", "0", _format(errors["msm"][name]), _format(errors["mujoco"][name])))
    for name in SIGNALS:
        rows.append(
            (
                f"max |{name} - ref| (1st period)",
                "0",
                _format(summary["first_period_errors"]["msm"][name]),
                _format(summary["first_period_errors"]["mujoco"][name]),
            )
        )
    rows.append(("max |x - ref| waveform only", "", _format(summary["waveform_errors"]["msm"]["x"]), ""))
    rows.append(("max |x - ref| predicted (mu)", "", "", _format(summary["mujoco_predicted_x_error"])))
    return rows


def _notes(summary: dict) -> list[str]:
    notes = [
        f"MSM: {'applicable' if summary['msm_applicable'] else 'NOT applicable'} ({summary['msm_reason']})",
        f"MuJoCo: {summary['provenance']['integrator']}, h = {summary['provenance']['h']:.4g}, "
        f"mu = {summary['provenance']['mu']:g}, fast-mode amplitude {_format(summary['fast_mode_amplitude'])}",
    ]
    notes += [f"FLAG {flag['kind']}: {flag['message']}" for flag in summary["flags"]]
    return notes


def text_table(summary: dict) -> str:
    header = ("quantity", "reference", "msm", "mujoco")
    rows = [header, *table_rows(summary)]
    widths = [max(len(row[i]) for row in rows) for i in range(4)]
    lines = [f"{summary['name']}: lam={summary['params']['lam']:g} alpha1={summary['params']['alpha1']:g} "
             f"alpha2={summary['params']['alpha2']:g} z0={summary['initial']['z0']:.6g} v0={summary['initial']['v0']:.6g}"]
    lines += ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in rows]
    lines += _notes(summary)
    if summary["recording"]:
        lines.append(f"recording: {summary['recording']}")
    return "\n".join(lines)


def markdown(summary: dict) -> str:
    rows = table_rows(summary)
    lines = [
        f"# {summary['name']}",
        "",
        f"lam = {summary['params']['lam']:g}, alpha1 = {summary['params']['alpha1']:g}, "
        f"alpha2 = {summary['params']['alpha2']:g}; z0 = {summary['initial']['z0']:.6g}, "
        f"v0 = {summary['initial']['v0']:.6g}; {summary['periods']:g} periods. Units: time tau, lengths L.",
        "",
        "| quantity | reference | msm | mujoco |",
        "|---|---|---|---|",
    ]
    lines += [f"| {' | '.join(row)} |" for row in rows]
    lines += ["", *[f"- {note}" for note in _notes(summary)]]
    return "\n".join(lines)
