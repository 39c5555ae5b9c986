"""Run summaries: the JSON-ready data, the table rows and notes, and their renderings.

Each system builds a `Summary` from its `Run` (`harness.outputs.summaries.oscillator`,
`.pendulum`); `text_table`, `markdown` and `to_json` render any of them. The columns are the
run's sources: the standard three, then any other source the run has. Every number is
dimensionless unless its key says otherwise (``_si`` suffix, ``wall_seconds``); the units are
in ``provenance.units``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import platform
from collections.abc import Mapping, Sequence

from typing import Any, Union

import numpy as np

from harness.compare.comparison import Comparison
from harness.core.case import Scales
from harness.core.version import library_versions
from harness.runs.base import Run
from harness.solvers.mujoco.options import MujocoOptions, Timestep

#: The sources every system's summary has a column (and JSON keys) for, present or not.
STANDARD_SOURCES = ("reference", "msm", "mujoco")

JsonValue = Union[None, bool, int, float, str, list["JsonValue"], dict[str, "JsonValue"]]


@dataclasses.dataclass(frozen=True)
class Summary:
    """What a run reports.

    Attributes
    ----------
    data : dict
        The JSON summary (keys documented in the README).
    sources : tuple of str
        The table's columns after the quantity: `STANDARD_SOURCES`, then the run's others.
    rows : list of tuple of str
        Table rows: the quantity, then one cell per source.
    notes : list of str
        Lines under the table: applicability, MuJoCo settings, flags.
    title : str
        One line naming the case.
    """

    data: dict[str, JsonValue]
    sources: tuple[str, ...]
    rows: list[tuple[str, ...]]
    notes: list[str]
    title: str


def summary_sources(run: Run) -> tuple[str, ...]:
    """`STANDARD_SOURCES`, then every other source of ``run`` in its order."""
    return STANDARD_SOURCES + tuple(s for s in run.sources if s not in STANDARD_SOURCES)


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


def error_blocks(comparison: Comparison, signals: Sequence[str], sources: Sequence[str]) -> tuple[dict, dict]:
    """(errors over the run, errors over the first period) per compared source and signal."""
    metrics = comparison.metrics
    run, first = {}, {}
    for source in sources[1:]:
        present = source in metrics
        run[source] = per_signal(metrics[source].errors if present else None, signals)
        first[source] = per_signal(metrics[source].first_period_errors if present else None, signals)
    return run, first


def provenance(*, timestep: Timestep, mujoco_options: MujocoOptions, scales: Scales, units: dict, **extra) -> dict:
    return {
        **library_versions(),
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


def run_fields(run: Run, *, recording: str | None, units: dict, **provenance_extra) -> dict:
    """The keys every system's summary shares: MuJoCo's diagnostics, flags, the run's extent
    and its provenance (``provenance_extra`` adds the system's own entries)."""
    prepared = run.prepared
    return {
        "sources": list(run.sources),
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


def data_fields(run: Run, signals: Sequence[str], length_unit: str) -> dict:
    """``{"compare_with": ...}``, what the run's data file was, or {} for a run without one (so
    that such a run's summary keeps exactly its keys)."""
    data = run.prepared.data
    if data is None:
        return {}
    t = data.samples.t
    return {
        "compare_with": {
            "path": data.path,
            "source": data.source,
            "format": data.format,
            "time_column": data.time_column,
            "units": (
                f"tau, lengths in {length_unit}" if data.time_column == "tau" else "t_s [s], lengths in m (converted)"
            ),
            "samples": int(t.size),
            "tau_first": float(t[0]),
            "tau_last": float(t[-1]),
            "signals": [name for name in signals if name in data.signals],
            "missing_signals": [name for name in signals if name not in data.signals],
            "ignored_columns": list(data.ignored),
        }
    }


def data_note(data: dict) -> list[str]:
    """What the data source is and what it cannot have (empty without one)."""
    block = data.get("compare_with")
    if not block:
        return []
    missing = block["missing_signals"]
    lacks = f"n/a for {', '.join(missing)} (not in the file) and" if missing else "n/a for"
    samples = f"{block['samples']} sample{'s' if block['samples'] != 1 else ''}"
    return [
        f"{block['source']}: {block['path']} ({block['format']}, {block['units']}), {samples} over "
        f"tau in [{block['tau_first']:.6g}, {block['tau_last']:.6g}], compared with the reference at its own times; "
        f"{lacks} the energy drift (no velocities); its periods are measured on its samples (the frequency "
        "estimator; the crossings, by linear interpolation, as the check)"
    ]


def sampled_or_common(comparison: Comparison, source: str):
    """A source's trajectory as the summaries read it: on the common grid, or a data file's
    own samples."""
    return comparison.samples[source] if source in comparison.samples else comparison.trajectories[source]


def reference_amplitudes(comparison: Comparison, signals: Sequence[str]) -> dict[str, float | None]:
    """max |signal| of the reference over the run, per signal (for phi: the swing amplitude):
    what the relative errors are relative to."""
    reference = comparison.trajectories["reference"]
    return {name: number(np.max(np.abs(reference[name]))) for name in signals}


def relative(value: float | None, scale: float | None) -> float | None:
    """``value / scale``; None where either is missing or the scale is 0 (no motion in it)."""
    if value is None or scale is None or scale == 0.0:
        return None
    return number(value / scale)


def relative_block(block: Mapping[str, Mapping[str, float | None]], amplitudes: Mapping[str, float | None]) -> dict:
    """``block`` (source -> signal -> absolute error) divided signal by signal by ``amplitudes``."""
    return {source: {name: relative(value, amplitudes[name]) for name, value in errors.items()} for source, errors in block.items()}


def error_cell(value: float | None, fraction: float | None) -> str:
    """An absolute error with its relative value beside it, e.g. ``0.245132 (43.1 %)``."""
    if value is None or fraction is None:
        return format_number(value)
    return f"{format_number(value)} ({100.0 * fraction:.3g} %)"


def error_rows(data: dict, signals: Sequence[str], sources: Sequence[str]) -> list[tuple[str, ...]]:
    """max |signal - ref| over the run and over the first period, each cell with the error
    relative to the reference's amplitude of that signal (``<key>_relative``) beside it."""
    rows = []
    for key, window in (("errors", "run"), ("first_period_errors", "1st period")):
        relative_ = data[f"{key}_relative"]
        for name in signals:
            rows.append(
                (
                    f"max |{name} - ref| ({window})",
                    "0",
                    *(error_cell(data[key][s][name], relative_[s][name]) for s in sources[1:]),
                )
            )
    return rows


def si_periods(period: Mapping[str, Any], omega: float) -> dict:
    """``period`` (dimensionless, possibly nested) in seconds: T_s = T_tau / omega."""
    return {
        key: si_periods(value, omega) if isinstance(value, Mapping) else (None if value is None else number(value / omega))
        for key, value in period.items()
    }


#: Integrators whose step is implicit only in the forces MuJoCo differentiates (damping,
#: actuators): the springs act through the passive callback, which those Jacobians leave out,
#: and the models have no damping, so the two take the same steps (measured: identical errors).
CALLBACK_BLIND_INTEGRATORS = ("euler", "implicitfast")


def integrator_note(integrator: str) -> list[str]:
    """Why euler and implicitfast give the same numbers here (empty for the others)."""
    if integrator not in CALLBACK_BLIND_INTEGRATORS:
        return []
    return [
        f"MuJoCo integrator {integrator}: MuJoCo's implicit integrators leave the passive callback's "
        "spring forces out of their Jacobian and the model has no damping, so euler and "
        "implicitfast give identical results here (both step the springs explicitly)"
    ]


def dominance_note(measured: float | None, predicted: float | None) -> list[str]:
    """Which error dominates MuJoCo's x error: the timestep's, or the junction mass mu's
    (``predicted``, first order in mu). Empty where either is missing."""
    if measured is None or predicted is None or not predicted > 0.0:
        return []
    ratio = measured / predicted
    if ratio > 2.0:
        return [
            f"MuJoCo's x error is {ratio:.3g}x the junction-mass prediction: timestep error dominates (reduce --dt)"
        ]
    if ratio >= 0.5:
        return [
            "MuJoCo's x error matches the junction-mass prediction (mu): modelling error dominates "
            f"(measured {ratio:.3g}x the prediction)"
        ]
    return [
        f"MuJoCo's x error is {ratio:.3g}x the junction-mass prediction (mu): below it, so neither "
        "the timestep nor the junction mass alone accounts for it"
    ]


def per_source_rows(data: dict, keys: Sequence[tuple[str, str]], sources: Sequence[str]) -> list[tuple[str, ...]]:
    return [(label, *(format_number(data[key].get(s)) for s in sources)) for label, key in keys]


def single_source_row(label: str, sources: Sequence[str], source: str, value: str) -> tuple[str, ...]:
    """A row with ``value`` under ``source`` and empty cells elsewhere."""
    return (label, *(value if s == source else "" for s in sources))


def common_notes(data: dict, *, msm_measured: str | None = None, mujoco_notes: Sequence[str] = ()) -> list[str]:
    """Applicability, MuJoCo's settings, flags, the recording. ``msm_measured`` (e.g. "period
    error 21.6 %") is added to the MSM line when the run is flagged ``msm_poor``, so that the
    line says what was measured, not only that (41)-(43) or (29)-(33) can be evaluated;
    ``mujoco_notes`` follow the MuJoCo line."""
    provenance_ = data["provenance"]
    msm_line = f"MSM: {'applicable' if data['msm_applicable'] else 'NOT applicable'} ({data['msm_reason']})"
    if data["msm_applicable"] and "msm" not in data["sources"]:
        msm_line = "MSM: not run (left out of the sources)"
    if msm_measured and any(flag["kind"] == "msm_poor" for flag in data["flags"]):
        msm_line += f"; measured poor: {msm_measured}"
    notes = [
        msm_line,
        f"MuJoCo: {provenance_['integrator']}, h = {provenance_['h']:.4g}, mu = {provenance_['mu']:g}, "
        f"fast-mode amplitude {format_number(data['fast_mode_amplitude'])}",
        *integrator_note(provenance_["integrator"]),
        *mujoco_notes,
    ]
    notes += data_note(data)
    notes += [f"FLAG {flag['kind']}: {flag['message']}" for flag in data["flags"]]
    if data["recording"]:
        notes.append(f"recording: {data['recording']}")
    return notes


def to_json(summary: Summary) -> str:
    return json.dumps(summary.data, indent=2, allow_nan=False)


def text_table(summary: Summary) -> str:
    rows = [("quantity", *summary.sources), *summary.rows]
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = [summary.title]
    lines += ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip() for row in rows]
    return "\n".join(lines + summary.notes)


def markdown_cell(text: str) -> str:
    """``text`` safe inside a Markdown table cell: a ``|`` (as in ``max |x - ref|``) would
    end the cell, so it is escaped as ``\\|``, which renders as ``|``."""
    return text.replace("|", "\\|")


def _markdown_row(cells: Sequence[str]) -> str:
    return f"| {' | '.join(markdown_cell(cell) for cell in cells)} |"


def markdown(summary: Summary) -> str:
    """The summary as Markdown (the recording's summary page): title, table, notes. The table's
    cells are escaped (`markdown_cell`); `text_table` prints them as they are."""
    header = ("quantity", *summary.sources)
    lines = [f"# {summary.data['name']}", "", summary.title, "", _markdown_row(header), "|" + "---|" * len(header)]
    lines += [_markdown_row(row) for row in summary.rows]
    return "\n".join(lines + [""] + [f"- {note}" for note in summary.notes])
