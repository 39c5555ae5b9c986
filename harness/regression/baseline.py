"""Golden baselines: one NPZ file per scenario, readable with numpy alone.

A baseline file ``<name>.npz`` (``np.load(path)``) holds float64 arrays and one string:

* ``tau``: the run's display grid (`harness.runs.base.display_grid`);
* ``<source>/<signal>``: each source's compared signals on it (sources reference, msm, mujoco);
* ``metric_names`` (unicode) and ``metric_values`` (float64, NaN where a source has none):
  the metrics of `harness.runs.base.Run.export`, e.g. ``mujoco/errors/x``;
* ``metadata``: a JSON string: ``{"format": "harness-baseline", "format_version": 2,
  "scenario": name, "scenario_hash": ..., "hash_version": ..., "versions": {"harness": ...,
  "mujoco": ..., ...}, "manifest": {key: {"dtype": ..., "shape": [...], "sha256": ...}}}``.

The manifest lists every other array with its dtype, shape and the SHA-256 of its bytes. It
is a file-integrity check of this one file (a key deleted, an array edited by hand), not a
comparison across machines: the same run on another CPU differs in its last bits, and
`harness check` compares those through its tubes. Before any comparison `read_baseline` also
checks what the writer guarantees: every signal on the grid, a finite increasing grid, finite
signals, one value per metric name.

The file is a zip written with fixed timestamps, so regenerating it with the same versions on
the same machine gives the same bytes, and it is written atomically.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from harness.core.errors import HarnessInputError
from harness.outputs.files import write_atomically
from harness.runs.base import Run
from harness.runs.scenario import HASH_VERSION, Scenario

FORMAT = "harness-baseline"
FORMAT_VERSION = 2
#: Zip entries carry this date, not the time of writing: the same run gives the same bytes.
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)
#: The arrays beside the signals; a key of any other name is a signal ``source/name``.
_FIXED_KEYS = ("tau", "metric_names", "metric_values")


class BaselineError(HarnessInputError):
    """A baseline is missing, unreadable, corrupt, made by an older harness or from another scenario."""


class BaselineMissing(BaselineError):
    """No baseline file where one is looked for: it is made with ``harness baseline``."""


@dataclasses.dataclass(frozen=True)
class Baseline:
    """What a golden file holds (see the module docstring)."""

    tau: np.ndarray
    signals: Mapping[str, np.ndarray]
    metrics: Mapping[str, float]
    scenario: str
    scenario_hash: str
    versions: Mapping[str, str]
    hash_version: int = HASH_VERSION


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


def inconsistency(baseline: Baseline) -> str | None:
    """What in ``baseline`` breaks the writer's guarantees (module docstring), or None.

    A run whose signals are not finite makes no baseline (no new run could ever pass it), so a
    non-finite signal in a file was put there after writing.
    """
    tau = baseline.tau
    if tau.ndim != 1 or tau.size < 2:
        return f"tau must be a grid of 2 or more times, got shape {tau.shape}"
    if not np.all(np.isfinite(tau)) or not np.all(np.diff(tau) > 0.0):
        return "tau must be finite and increasing"
    if not baseline.signals:
        return "it holds no signal"
    for key, values in sorted(baseline.signals.items()):
        if values.shape != tau.shape:
            return f"signal {key} has shape {values.shape}, but tau has {tau.shape}"
        bad = ~np.isfinite(values)
        if bad.any():
            return f"signal {key} is not finite at {int(bad.sum())} points (first at tau = {tau[np.argmax(bad)]:.6g})"
    return None


def _npy(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, np.ascontiguousarray(array), allow_pickle=False)
    return buffer.getvalue()


def _entry(array: np.ndarray) -> dict[str, object]:
    """An array's manifest entry: dtype, shape and the SHA-256 of its C-ordered bytes."""
    digest = hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()
    return {"dtype": array.dtype.str, "shape": list(array.shape), "sha256": digest}


def encode(baseline: Baseline) -> bytes:
    """The bytes of a golden file (deterministic); `ValueError` for a baseline that breaks
    the guarantees `read_baseline` checks."""
    problem = inconsistency(baseline)
    if problem is not None:
        raise ValueError(f"baseline of {baseline.scenario} not written: {problem}")
    names = sorted(baseline.metrics)
    arrays = {
        "tau": np.asarray(baseline.tau, dtype=np.float64),
        **{key: np.asarray(baseline.signals[key], dtype=np.float64) for key in sorted(baseline.signals)},
        "metric_names": np.array(names, dtype=str),
        "metric_values": np.array([baseline.metrics[n] for n in names], dtype=np.float64),
    }
    metadata = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "scenario": baseline.scenario,
        "scenario_hash": baseline.scenario_hash,
        "hash_version": baseline.hash_version,
        "versions": dict(sorted(baseline.versions.items())),
        "manifest": {key: _entry(array) for key, array in arrays.items()},
    }
    arrays["metadata"] = np.array(json.dumps(metadata, sort_keys=True))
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


def _manifest_problem(arrays: Mapping[str, np.ndarray], manifest: Mapping[str, Mapping]) -> str | None:
    """How ``arrays`` differ from the manifest written with them, or None."""
    missing = sorted(set(manifest) - set(arrays))
    if missing:
        return f"{missing[0]} is in its manifest but not in the file (deleted)"
    extra = sorted(set(arrays) - set(manifest))
    if extra:
        return f"{extra[0]} is in the file but not in its manifest (added)"
    for key in sorted(manifest):
        expected, found = manifest[key], _entry(arrays[key])
        for part in ("dtype", "shape"):
            if found[part] != expected.get(part):
                return f"{key} has {part} {found[part]}, its manifest {expected.get(part)} (edited)"
        if found["sha256"] != expected.get("sha256"):
            return f"{key} does not match its SHA-256 in the manifest (edited after it was written)"
    return None


def read_baseline(path: Path, *, remake: str | None = None) -> Baseline:
    """Read and verify a golden file; `BaselineError` naming the file and what is wrong.

    Parameters
    ----------
    path : Path
    remake : str, optional
        The command that would make this baseline afresh, for the messages (default: a
        generic ``harness baseline SCENARIO --out <folder>``).
    """
    remake = remake or f"harness baseline SCENARIO --out {path.parent}"
    if not path.exists():
        raise BaselineMissing(f"{path}: baseline not found (make it with {remake})", field="baselines")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
        metadata = json.loads(arrays.pop("metadata").item())
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as error:
        raise BaselineError(
            f"{path}: not a readable harness baseline ({type(error).__name__}: {error})", field="baselines"
        ) from None
    if not isinstance(metadata, dict):
        raise BaselineError(
            f"{path}: not a readable harness baseline (metadata must be a JSON object, got {type(metadata).__name__})",
            field="baselines",
        )
    version = metadata.get("format_version")
    if metadata.get("format") != FORMAT or not isinstance(version, int) or version > FORMAT_VERSION:
        raise BaselineError(
            f"{path}: format must be {FORMAT} version {FORMAT_VERSION}, got {metadata.get('format')!r} "
            f"version {version!r}",
            field="baselines",
        )
    hash_version = metadata.get("hash_version", 1)
    if version < FORMAT_VERSION or hash_version != HASH_VERSION:
        age = "a newer" if isinstance(hash_version, int) and hash_version > HASH_VERSION else "an older"
        raise BaselineError(
            f"{path}: made by {age} harness (baseline format {version}, scenario hash version {hash_version}; "
            f"this harness writes {FORMAT_VERSION} and {HASH_VERSION}): re-run {remake}",
            field="baselines",
        )
    problem = _corruption(arrays, metadata)
    if problem is not None:
        raise BaselineError(f"{path}: corrupt baseline: {problem}; re-run {remake}", field="baselines")
    names = [str(n) for n in arrays.pop("metric_names")]
    values = arrays.pop("metric_values")
    return Baseline(
        tau=arrays.pop("tau"),
        signals=arrays,
        metrics=dict(zip(names, (float(v) for v in values))),
        scenario=metadata["scenario"],
        scenario_hash=metadata["scenario_hash"],
        versions=metadata["versions"],
        hash_version=metadata["hash_version"],
    )


def _corruption(arrays: Mapping[str, np.ndarray], metadata: Mapping) -> str | None:
    """What is wrong with the arrays and metadata of a file, or None: the internal
    consistency first (it names the fault most precisely), then the manifest."""
    for key in ("scenario", "scenario_hash"):
        if not isinstance(metadata.get(key), str):
            return f"metadata {key} must be a string, got {metadata.get(key)!r}"
    if not isinstance(metadata.get("versions"), dict):
        return f"metadata versions must be an object, got {metadata.get('versions')!r}"
    manifest = metadata.get("manifest")
    if not isinstance(manifest, dict) or not all(isinstance(entry, dict) for entry in manifest.values()):
        return "its manifest is missing (not written by harness baseline)"
    missing = [key for key in _FIXED_KEYS if key not in arrays]
    if missing:
        return f"{missing[0]} is missing"
    names, values = arrays["metric_names"], arrays["metric_values"]
    if names.ndim != 1 or values.ndim != 1 or names.shape != values.shape:
        return f"metric_names has shape {names.shape} and metric_values {values.shape}: one value per name"
    if names.dtype.kind != "U" or values.dtype != np.float64 or len(set(names.tolist())) != names.size:
        return "metric_names must be distinct strings and metric_values float64"
    signals = {key: array for key, array in arrays.items() if key not in _FIXED_KEYS}
    if any(array.dtype != np.float64 for array in (arrays["tau"], *signals.values())):
        return "tau and every signal must be float64"
    problem = inconsistency(
        Baseline(arrays["tau"], signals, {}, metadata["scenario"], metadata["scenario_hash"], metadata["versions"])
    )
    return problem if problem is not None else _manifest_problem(arrays, manifest)
