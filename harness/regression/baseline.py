"""Golden baselines: one NPZ file per scenario, readable with numpy alone.

A baseline file ``<name>.npz`` (``np.load(path)``) holds float64 arrays and one string:

* ``tau``: the run's display grid (`harness.runs.base.display_grid`);
* ``<source>/<signal>``: each source's compared signals on it (sources reference, msm, mujoco);
* ``metric_names`` (unicode) and ``metric_values`` (float64, NaN where a source has none):
  the metrics of `harness.runs.base.Run.export`, e.g. ``mujoco/errors/x``;
* ``metadata``: a JSON string: ``{"format": "harness-baseline", "format_version": 1,
  "scenario": name, "scenario_hash": ..., "versions": {"harness": ..., "mujoco": ..., ...}}``.

The file is a zip written with fixed timestamps, so regenerating it with the same versions
gives the same bytes, and it is written atomically.
"""

from __future__ import annotations

import dataclasses
import io
import json
import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from harness.core.errors import HarnessInputError
from harness.outputs.files import write_atomically
from harness.runs.base import Run
from harness.runs.scenario import Scenario

FORMAT = "harness-baseline"
FORMAT_VERSION = 1
#: Zip entries carry this date, not the time of writing: the same run gives the same bytes.
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


class BaselineError(HarnessInputError):
    """A baseline is missing, unreadable, of another format, or stale (made from another scenario)."""


@dataclasses.dataclass(frozen=True)
class Baseline:
    """What a golden file holds (see the module docstring)."""

    tau: np.ndarray
    signals: Mapping[str, np.ndarray]
    metrics: Mapping[str, float]
    scenario: str
    scenario_hash: str
    versions: Mapping[str, str]


def baseline_path(directory: Path, scenario: Scenario) -> Path:
    return directory / f"{scenario.name}.npz"


def baseline_of(run: Run, scenario: Scenario, signals) -> Baseline:
    """The golden data of a run of ``scenario``: its display grid, signals, metrics, versions."""
    display = run.display(signals)
    exported = run.export(signals, display.grid)
    return Baseline(
        tau=display.grid,
        signals=dict(exported.signals),
        metrics=dict(exported.metrics),
        scenario=scenario.name,
        scenario_hash=scenario.hash,
        versions=dict(exported.versions),
    )


def _npy(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, np.ascontiguousarray(array), allow_pickle=False)
    return buffer.getvalue()


def encode(baseline: Baseline) -> bytes:
    """The bytes of a golden file (deterministic)."""
    metadata = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "scenario": baseline.scenario,
        "scenario_hash": baseline.scenario_hash,
        "versions": dict(sorted(baseline.versions.items())),
    }
    names = sorted(baseline.metrics)
    arrays = {
        "tau": np.asarray(baseline.tau, dtype=np.float64),
        **{key: np.asarray(baseline.signals[key], dtype=np.float64) for key in sorted(baseline.signals)},
        "metric_names": np.array(names, dtype=str),
        "metric_values": np.array([baseline.metrics[n] for n in names], dtype=np.float64),
        "metadata": np.array(json.dumps(metadata, sort_keys=True)),
    }
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for key, array in arrays.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, _npy(array))
    return buffer.getvalue()


def write_baseline(path: Path, baseline: Baseline) -> Path:
    write_atomically(path, encode(baseline))
    return path


def read_baseline(path: Path) -> Baseline:
    """Read a golden file; `BaselineError` naming the file when it is missing or not one."""
    if not path.exists():
        raise BaselineError(f"{path}: baseline not found (make it with harness baseline SCENARIO --out {path.parent})")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
        metadata = json.loads(arrays.pop("metadata").item())
        names = [str(n) for n in arrays.pop("metric_names")]
        values = arrays.pop("metric_values")
        tau = arrays.pop("tau")
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as error:
        raise BaselineError(f"{path}: not a readable harness baseline ({type(error).__name__}: {error})") from None
    if metadata.get("format") != FORMAT or metadata.get("format_version") != FORMAT_VERSION:
        raise BaselineError(f"{path}: format must be {FORMAT} version {FORMAT_VERSION}, got {metadata.get('format')!r}")
    return Baseline(
        tau=tau,
        signals=arrays,
        metrics=dict(zip(names, (float(v) for v in values))),
        scenario=metadata["scenario"],
        scenario_hash=metadata["scenario_hash"],
        versions=metadata["versions"],
    )
