"""Your own data as a source: a trajectory file (CSV with a header, or NPZ) read, checked and
converted to the run's units before anything is computed.

A file holds one time column and any of the system's signals, by name; the names carry the
units:

* ``tau`` (tau = omega t) with lengths in the system's unit (L for the oscillator, L_s for the
  pendulum): ``x``, ``z1``, ``z2`` / ``z1``, ``z2``, ``phi``;
* ``t_s`` (seconds) with lengths in metres: ``x_m``, ``z1_m``, ``z2_m`` / ``z1_m``, ``z2_m``,
  ``phi`` (rad either way). They are converted by tau = omega t_s and length / ``scales.length``.

A column ``<signal column>_error`` (as in the files of ``--export``) is ignored, so an export
reads back as it is; any other column is an error. The times must be finite, strictly
increasing and within the run [0, t_end] (to `TIME_TOLERANCE` relative, then clipped into it).
Every refusal is a `harness.core.errors.DataError` naming the file, and the row and column.

The data becomes the source `DATA_SOURCE`, compared against the reference on its own times
(`harness.compare.comparison.compare`).
"""

from __future__ import annotations

import csv
import dataclasses
import os
import warnings
import zipfile
from collections.abc import Iterable, Sequence

import numpy as np

from harness.core.case import Scales
from harness.core.errors import DataError
from harness.core.trajectory import Trajectory
from harness.systems.base import System

#: The source name of a data file: fixed, so that the JSON keys and the table's column do not
#: depend on the file's name (which could also clash with "reference", "msm" or "mujoco").
DATA_SOURCE = "data"
#: Times may lie this far (relative to t_end) outside [0, t_end]: the rounding of a time
#: written in other units or with fewer digits. They are then clipped into the run.
TIME_TOLERANCE = 1e-9
#: The signals that are angles (rad in either convention); every other compared signal is a length.
ANGLE_SIGNALS = frozenset({"phi"})
#: Suffix of the error columns the exports write, ignored on reading.
ERROR_SUFFIX = "_error"


@dataclasses.dataclass(frozen=True)
class Convention:
    """One naming of a file's columns: its time column and each signal's column."""

    time: str
    #: column name -> the system's signal
    columns: dict[str, str]
    lengths: str

    def describe(self) -> str:
        angles = "".join(f", {name} in rad" for name in self.columns if name in ANGLE_SIGNALS)
        return f"{', '.join(self.columns)} with time column {self.time} (lengths in {self.lengths}{angles})"


def conventions(system: System, signals: Sequence[str] | None = None) -> tuple[Convention, Convention]:
    """(the tau convention, the t_s convention) of a run's compared ``signals`` (default
    ``system.signals``; a chain of N springs compares z1 ... zN and x)."""
    signals = system.signals if signals is None else tuple(signals)
    dimensionless = Convention("tau", {s: s for s in signals}, system.length_unit)
    si = Convention("t_s", {(s if s in ANGLE_SIGNALS else f"{s}_m"): s for s in signals}, "m")
    return dimensionless, si


@dataclasses.dataclass(frozen=True)
class ExternalData:
    """A data file read as a source.

    Attributes
    ----------
    path : str
        The file as given.
    format : str
        "csv" or "npz".
    time_column : str
        "tau" or "t_s": the convention of the file's columns.
    samples : Trajectory
        The source `DATA_SOURCE` on its own times tau (clipped into [0, t_end]), with the
        signals the file holds, in the system's units.
    ignored : tuple of str
        The ``_error`` columns that were skipped.
    """

    path: str
    format: str
    time_column: str
    samples: Trajectory
    ignored: tuple[str, ...] = ()

    @property
    def source(self) -> str:
        return self.samples.source

    @property
    def signals(self) -> tuple[str, ...]:
        return tuple(self.samples.signals)


class _Table:
    """A file's columns as float arrays, with the words that locate a row or a column in it."""

    def __init__(self, path: str, kind: str, names: list[str], columns: list[np.ndarray]):
        self.path, self.kind, self.names, self.columns = path, kind, names, columns

    def error(self, message: str) -> DataError:
        return DataError(f"data file {self.path}: {message}")

    def column(self, index: int) -> str:
        if self.kind == "csv":
            return f"header (line 1), column {index + 1} {self.names[index]!r}"
        return f"array {self.names[index]!r}"

    def row(self, index: int) -> str:
        """Row ``index`` (0-based) as a user finds it: 1-based, with its line or its index."""
        where = f"line {index + 2}" if self.kind == "csv" else f"index {index}"
        return f"row {index + 1} ({where})"


def _read_csv(path: str) -> _Table:
    """The header by the csv module, the rows by numpy in one pass (a file of millions of rows
    is held once, as floats); a file numpy cannot read goes through `_read_csv_rows`, which
    finds the row and column at fault."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as file:
            first = file.readline()
            names = _header(path, first)
            try:
                with warnings.catch_warnings():  # no rows: refused below, in our words
                    warnings.simplefilter("ignore", UserWarning)
                    values = np.loadtxt(file, delimiter=",", dtype=float, ndmin=2, comments=None)
            except ValueError:
                values = None
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise _unreadable(path, error) from None
    table = _Table(path, "csv", names, [])
    if values is None or (values.size and values.shape[1] != len(names)):
        values = _read_csv_rows(table)
    if values.shape[0] == 0:
        raise table.error("must hold at least one row after the header, got none")
    table.columns = list(values.T)
    return table


#: Delimiters a CSV may have been written with instead of the comma.
OTHER_DELIMITERS = {";": "semicolon", "\t": "tab", "|": "vertical bar"}


def _header(path: str, line: str) -> list[str]:
    """The column names of the header line (line 1), checked."""
    if not line.strip("\r\n"):
        if not line:
            raise DataError(f"data file {path} must hold a header line and at least one row, got an empty file")
        raise DataError(f"data file {path}: line 1 must be the header, got an empty line")
    names = [name.strip() for name in next(csv.reader([line]))]
    if names and names[0].startswith("#"):  # np.savetxt's default header: "# tau,x"
        names[0] = names[0].lstrip("#").strip()
    where = f"data file {path}: header (line 1)"
    if len(names) == 1:
        found = [(d, word) for d, word in OTHER_DELIMITERS.items() if d in names[0]]
        if found:
            delimiter, word = found[0]
            raise DataError(
                f"{where} must be comma-separated (tau,x,...), got one column {names[0]!r} separated by "
                f"{word}s ({delimiter!r}); write the file with commas"
            )
    if all(_is_number(name) for name in names):
        raise DataError(
            f"{where} must name the columns (a time column, then signals), got the numbers {','.join(names)}"
        )
    for index, name in enumerate(names):
        if index == 0 and (not name or name.startswith("Unnamed:")) and len(names) > 1:
            raise DataError(
                f"{where}, column 1 must name a time column or a signal, got {name!r}: it looks like a pandas index "
                "(write the file with index=False)"
            )
        if not name and index == len(names) - 1:
            raise DataError(f"{where} must not end with a comma (column {index + 1} has no name): remove the trailing comma from every line")
        if not name:
            raise DataError(f"{where}, column {index + 1} must have a name, got an empty one")
    return names


def _read_csv_rows(table: _Table) -> np.ndarray:
    """The rows of a CSV that numpy could not read, cell by cell: the first field count or cell
    that is wrong, in reading order, is refused with its row and column."""
    try:
        with open(table.path, newline="", encoding="utf-8-sig") as file:
            rows = list(csv.reader(file))[1:]
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise _unreadable(table.path, error) from None
    while rows and not rows[-1]:
        rows.pop()
    names = table.names
    for i, row in enumerate(rows):
        if len(row) != len(names):
            trailing = " (a trailing comma?)" if len(row) == len(names) + 1 and not row[-1].strip() else ""
            raise table.error(f"{table.row(i)} must have {len(names)} fields like the header, got {len(row)}{trailing}")
    values = np.empty((len(rows), len(names)))
    for i, row in enumerate(rows):
        for j, cell in enumerate(row):
            try:
                values[i, j] = float(cell)
            except ValueError:
                raise table.error(f"{table.row(i)}, column {names[j]} must be a number, got {cell!r}") from None
    return values


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _read_npz(path: str) -> _Table:
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as error:
        raise _unreadable(path, error) from None
    table = _Table(path, "npz", list(arrays), list(arrays.values()))
    if not arrays:
        raise DataError(f"data file {path} must hold a time array and signals, got an empty NPZ")
    for index, array in enumerate(arrays.values()):
        if array.ndim != 1:
            raise table.error(f"{table.column(index)} must be one-dimensional (one value per row), got shape {array.shape}")
        if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
            raise table.error(f"{table.column(index)} must hold real numbers, got dtype {array.dtype}")
    return table


def _unreadable(path: str, error: BaseException) -> DataError:
    reason = getattr(error, "strerror", None) or (str(error).splitlines()[0] if str(error) else type(error).__name__)
    return DataError(f"data file {path} must be a readable CSV file with a header, or an NPZ file, got: {reason}")


def _read(path: str) -> _Table:
    """The file's columns, NPZ by its content (a zip archive), CSV otherwise; a file named
    ``.npz`` that is not an archive is refused as such (not read as a CSV)."""
    try:
        with open(path, "rb") as file:
            start = file.read(200)
    except OSError as error:
        raise _unreadable(path, error) from None
    if start.startswith(b"PK"):
        return _read_npz(path)
    if path.lower().endswith(".npz"):
        raise DataError(f"data file {path} is not an NPZ archive ({_looks_like(start)}); an NPZ is written by numpy.savez")
    return _read_csv(path)


def _looks_like(start: bytes) -> str:
    """What the first bytes of a file look like, for a user who gave it the wrong name."""
    try:
        text = start.decode("utf-8")
    except UnicodeDecodeError:
        text = None
    if text is None or not text.replace("\t", " ").replace("\r", "").replace("\n", "").isprintable():
        return f"it starts with the bytes {start[:8]!r}"
    line = text.splitlines()[0] if text.strip() else ""
    if not line:
        return "it is empty" if not start else "it holds blank lines only"
    return f"it looks like text: {line[:60]!r}" + ("; name a CSV file .csv" if "," in line else "")


def _case_hint(name: str, expected: Iterable[str]) -> str:
    """A hint for a column name that is right but for its case (``TAU`` for ``tau``)."""
    for wanted in expected:
        if name != wanted and name.lower() == wanted.lower():
            return f" (names are case-sensitive: {name!r} must be written {wanted!r})"
    return ""


def _convention(table: _Table, system: System, signals: Sequence[str] | None) -> tuple[Convention, int]:
    """The convention of the file's time column and that column's index."""
    found = [(c, table.names.index(c.time)) for c in conventions(system, signals) if c.time in table.names]
    if not found:
        where = "header (line 1)" if table.kind == "csv" else "the arrays"
        hint = next((h for h in (_case_hint(n, ("tau", "t_s")) for n in table.names) if h), "")
        raise table.error(
            f"{where} must name a time column, tau (lengths in {system.length_unit}) or t_s (seconds, lengths in m), "
            f"got {', '.join(table.names)}{hint}"
        )
    if len(found) > 1:
        second = max(index for _, index in found)
        raise table.error(f"{table.column(second)} must be the only time column, tau or t_s, got both")
    return found[0]


def _signal_columns(
    table: _Table, convention: Convention, time_index: int, system: System, signals: Sequence[str] | None
) -> tuple[dict[str, int], list[str]]:
    """signal -> column index, and the ``_error`` columns ignored; unknown or repeated columns refused."""
    every_name = {name for c in conventions(system, signals) for name in c.columns}
    used: dict[str, int] = {}
    ignored: list[str] = []
    seen: dict[str, int] = {}
    for index, name in enumerate(table.names):
        if name in seen:
            raise table.error(f"{table.column(index)} must not repeat column {seen[name] + 1}")
        seen[name] = index
        if index == time_index:
            continue
        if name in convention.columns:
            used[convention.columns[name]] = index
        elif name.endswith(ERROR_SUFFIX) and name[: -len(ERROR_SUFFIX)] in every_name:
            ignored.append(name)
        else:
            owners = [c for c in conventions(system, signals) if name in c.columns]
            other = f" ({name} goes with time column {owners[0].time}, lengths in {owners[0].lengths})" if owners else ""
            raise table.error(
                f"{table.column(index)} must be one of {convention.describe()}, or a <signal>_error column "
                f"(ignored){other}, got {name!r}{_case_hint(name, convention.columns)}"
            )
    if not used:
        where = "header (line 1)" if table.kind == "csv" else "the arrays"
        raise table.error(
            f"{where} must name at least one signal, {convention.describe()}, got {', '.join(table.names)}"
        )
    return used, ignored


def _check_rows(table: _Table, indices: Sequence[int]) -> None:
    length = table.columns[indices[0]].size
    if length == 0:
        raise table.error("must hold at least one row, got none")
    for index in indices:
        column = table.columns[index]
        if column.size != length:
            raise table.error(
                f"{table.column(index)} must have as many rows as {table.names[indices[0]]!r} ({length}), got {column.size}"
            )
    # The first bad cell in reading order: the lowest row, then the leftmost column.
    bad = [(int(np.argmin(np.isfinite(table.columns[i]))), i) for i in indices if not np.all(np.isfinite(table.columns[i]))]
    if bad:
        row, index = min(bad)
        value = float(table.columns[index][row])
        raise table.error(f"{table.row(row)}, column {table.names[index]} must be finite, got {value!r}")


def load_data(
    path: str | os.PathLike[str],
    *,
    system: System,
    scales: Scales,
    t_end: float,
    signals: Sequence[str] | None = None,
) -> ExternalData:
    """Read a data file as the source `DATA_SOURCE` of a run of ``system`` lasting ``t_end``.

    Parameters
    ----------
    path : path-like
        CSV (comma-separated, a header line naming the columns) or NPZ (one 1-D array per column).
    system : System
        Whose signals the file may hold.
    scales : Scales
        The case's scales: omega and the length for a file in seconds and metres.
    t_end : float
        The end of the run (tau).
    signals : sequence of str, optional
        The run's compared signals, which the file may hold (default ``system.signals``; a
        chain of N springs: z1 ... zN and x, `harness.runs.base.Prepared.signals`).

    Raises
    ------
    harness.core.errors.DataError
        The file cannot be read, or a column or a row is wrong (named in the message).
    """
    path = os.fspath(path)
    table = _read(path)
    convention, time_index = _convention(table, system, signals)
    used, ignored = _signal_columns(table, convention, time_index, system, signals)
    _check_rows(table, [time_index, *used.values()])
    in_seconds = convention.time == "t_s"
    time = np.asarray(table.columns[time_index], dtype=float)
    steps = np.flatnonzero(~(np.diff(time) > 0.0))
    if steps.size:
        row = int(steps[0]) + 1
        raise table.error(
            f"{table.row(row)}, column {convention.time} must increase from row to row, "
            f"got {float(time[row])!r} after {float(time[row - 1])!r}"
        )
    tau = time * scales.omega if in_seconds else time
    tolerance = TIME_TOLERANCE * t_end
    outside = np.flatnonzero((tau < -tolerance) | (tau > t_end + tolerance))
    if outside.size:
        row = int(outside[0])
        end = f"{t_end / scales.omega:.10g} s" if in_seconds else f"{t_end:.10g}"
        raise table.error(
            f"{table.row(row)}, column {convention.time} must be in [0, {end}] (the run, within {TIME_TOLERANCE:g} "
            f"relative), got {float(time[row])!r}"
        )
    signals = {}
    order = list(convention.columns.values())
    for signal, index in sorted(used.items(), key=lambda item: order.index(item[0])):
        values = np.asarray(table.columns[index], dtype=float)
        signals[signal] = values / scales.length if in_seconds and signal not in ANGLE_SIGNALS else values
    samples = Trajectory(DATA_SOURCE, np.clip(tau, 0.0, t_end), signals)
    return ExternalData(
        path=path, format=table.kind, time_column=convention.time, samples=samples, ignored=tuple(ignored)
    )
