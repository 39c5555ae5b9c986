"""``--export csv|npz``: every source's signals and errors on the display grid, for users who plot
in their own tools.

One file per source, ``<name>.<source>.csv`` or ``.npz``, with the columns ``tau`` and the
compared signals (``z1``, ``z2``, ``x`` or ``phi``), plus ``<signal>_error`` (source - reference)
for every source but the reference. CSV numbers are written with ``%.17g``, so they read back
exactly; the NPZ holds one float64 array per column. A data file's source (``data``) is
written as it is recorded: on its own times, with the signals it has.
"""

from __future__ import annotations

import enum
import io
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from harness.core.trajectory import Trajectory
from harness.outputs.files import write_atomically


class ExportFormat(enum.Enum):
    CSV = "csv"
    NPZ = "npz"


def export_columns(trajectory: Trajectory, error: Trajectory | None, signals: Sequence[str]) -> dict[str, np.ndarray]:
    """The columns of one source's export: tau, the signals it has, and their errors if any."""
    present = [name for name in signals if name in trajectory.signals]
    columns = {"tau": trajectory.t, **{name: trajectory[name] for name in present}}
    if error is not None:
        columns.update({f"{name}_error": error[name] for name in present})
    return columns


def _encode(columns: Mapping[str, np.ndarray], fmt: ExportFormat) -> bytes:
    buffer = io.BytesIO()
    if fmt is ExportFormat.CSV:
        np.savetxt(buffer, np.column_stack(list(columns.values())), fmt="%.17g", delimiter=",", header=",".join(columns), comments="")
    else:
        np.savez(buffer, **columns)
    return buffer.getvalue()


def export_paths(directory: Path, name: str, sources: Sequence[str], fmt: ExportFormat) -> list[Path]:
    """Where `write_exports` writes, one file per source."""
    return [directory / f"{name}.{source}.{fmt.value}" for source in sources]


def write_exports(
    directory: Path,
    name: str,
    *,
    trajectories: Mapping[str, Trajectory],
    errors: Mapping[str, Trajectory],
    signals: Sequence[str],
    fmt: ExportFormat,
) -> list[Path]:
    """Write one file per source, each atomically and all or none; return their paths."""
    paths = export_paths(directory, name, list(trajectories), fmt)
    contents = [_encode(export_columns(t, errors.get(source), signals), fmt) for source, t in trajectories.items()]
    done = []
    try:
        for path, data in zip(paths, contents):
            write_atomically(path, data)
            done.append(path)
    except BaseException:
        for path in done:  # all of them or none
            path.unlink(missing_ok=True)
        raise
    return paths
