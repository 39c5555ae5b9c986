"""`harness check`: re-run scenarios and compare each against its golden baseline.

Signals are held to tolerance tubes (`harness.regression.tube`); metrics to rules:

* an error metric (``errors``, ``first_period_errors``, ``energy_drift``) regresses when it
  exceeds ``metric_factor * baseline + metric_floor``, so an energy drift of 1e-15 doubling is
  no regression; it has improved when ``metric_factor * new + metric_floor`` is below the
  baseline, which is reported with a hint to re-baseline and still passes;
* any other metric (periods, amplitudes) regresses when it leaves ``abs + rel * max(|b|,
  nominal)`` of the baseline, as a signal would.

A new run that ends before its baseline regresses, and says so once ("the new run ends at
τ = ..., the baseline at ..."); its signals are compared where both exist.

Several scenarios run on a process pool (`run_all`): workers ignore SIGINT, and on Ctrl-C or
SIGTERM the parent terminates them at once and lets the interrupt propagate. A scenario that
fails to run is reported as such, never as a regression; each scenario's outcome is one exit
status (`outcome_status`) and the worst wins (`exit_status`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import math
import multiprocessing
import signal
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from harness.core.validation import available_cores, require_process_count
from harness.regression.baseline import (
    Baseline,
    BaselineError,
    baseline_path,
    read_baseline,
)
from harness.regression.tube import TubeResult, check_signal, tube
from harness.runs.base import Prepared, Run
from harness.runs.scenario import Scenario, Tolerances, given_as

#: Metric names (the middle part of ``source/name[/signal]``) held to the error-metric rule.
ERROR_METRICS = ("errors", "first_period_errors", "energy_drift")
#: Exit statuses of one scenario's outcome; across scenarios the largest wins. (Status 2, bad
#: input or a bad baseline, is decided before any scenario runs.)
PASS, REGRESSION, COULD_NOT_COMPLETE = 0, 1, 3
#: Seconds to wait for a terminated worker before it is killed. SIGTERM ends a worker at once
#: (`_start_worker` restores its default action); only one forked a moment before, still
#: holding the parent's deferring handler, outlives it, and SIGKILL then ends it.
TERMINATE_TIMEOUT = 1.0


class CheckStatus(enum.Enum):
    PASSED = "passed"
    REGRESSED = "regressed"
    FAILED_TO_RUN = "failed_to_run"


@dataclasses.dataclass(frozen=True)
class SignalFailure:
    """A signal of a source that left its tube."""

    key: str
    result: TubeResult


@dataclasses.dataclass(frozen=True)
class MetricFinding:
    """A metric that regressed, or improved by more than the factor."""

    key: str
    baseline: float
    new: float
    limit: float


@dataclasses.dataclass(frozen=True)
class ScenarioCheck:
    """The outcome of one scenario against its baseline.

    Attributes
    ----------
    ends : (float, float) or None
        (the new run's end, the baseline's end) in τ when the new run ends first.
    recording : str or None
        The ``.check.rrd`` written for a regression.
    recording_error : str or None
        Why that recording could not be written (the scenario then could not complete).
    """

    scenario: str
    status: CheckStatus
    signals: tuple[SignalFailure, ...] = ()
    regressions: tuple[MetricFinding, ...] = ()
    improvements: tuple[MetricFinding, ...] = ()
    baseline_versions: Mapping[str, str] = dataclasses.field(default_factory=dict)
    versions: Mapping[str, str] = dataclasses.field(default_factory=dict)
    error: str | None = None
    ends: tuple[float, float] | None = None
    recording: str | None = None
    recording_error: str | None = None


def require_workers(workers: object) -> int:
    """``workers`` as a whole number >= 1 capped at the cores (more would only queue), None for
    every core; `OptionError` otherwise."""
    cores = available_cores()
    return cores if workers is None else min(require_process_count("workers", workers), cores)


def remake_command(scenario: Scenario, directory: Path) -> str:
    """The ``harness baseline`` command that makes ``scenario``'s baseline in ``directory``."""
    return f"harness baseline {given_as(scenario)} --out {directory}"


def _execute(prepared: Prepared) -> Run:
    from harness.runs.api import execute

    return execute(prepared)


#: The signals that interrupt a check; deferred while the pool forks its workers (`run_all`).
INTERRUPTS = (signal.SIGINT, signal.SIGTERM)


def _start_worker() -> None:
    """Ctrl-C is the parent's to handle; SIGTERM ends a worker at once, even inside compiled
    code (a forked worker would otherwise inherit the parent's handlers, which act only in Python)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


@contextlib.contextmanager
def _deferred_interrupts() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back while the block runs, then deliver the first that came.

    A handler that raises during a fork raises inside an at-fork hook, where Python prints
    the exception and drops it: the check would run on. Only the main thread sets handlers;
    elsewhere (a caller's thread) the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    previous = {sig: signal.signal(sig, lambda signum, frame: caught.append(signum)) for sig in INTERRUPTS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if caught:
            signal.raise_signal(caught[0])


def _pool(workers: int) -> ProcessPoolExecutor:
    """A pool whose workers ignore SIGINT (Ctrl-C reaches the parent, which ends them).

    The platform's default start method: on Linux ``fork``, which starts the workers at once
    with the parent's imports done. That is safe here, unlike for the studies' `local_pool`:
    the parent has only prepared the runs, so no MuJoCo or numba thread holds state to copy.
    """
    return ProcessPoolExecutor(max_workers=workers, initializer=_start_worker)


def _terminate(workers: set[multiprocessing.process.BaseProcess]) -> None:
    """End ``workers`` now (SIGTERM, SIGKILL after `TERMINATE_TIMEOUT` s) and reap them."""
    for process in workers:
        process.terminate()
    deadline = time.monotonic() + TERMINATE_TIMEOUT
    for process in workers:
        process.join(max(deadline - time.monotonic(), 0.0))
        if process.exitcode is None:
            process.kill()
            process.join()


def run_all(
    prepared: Sequence[Prepared], *, workers: int, progress: Callable[[], None] | None = None
) -> list[Run | BaseException]:
    """Execute every prepared run, on up to ``workers`` processes; a failure is returned, not raised.

    ``progress()`` is called as each run ends. On an interrupt (KeyboardInterrupt, or SIGTERM
    raised as an exception) the workers are terminated, not waited for, and it propagates.
    """
    advance = progress or (lambda: None)
    outcomes: list[Run | BaseException] = []
    if workers <= 1 or len(prepared) <= 1:
        for item in prepared:
            try:
                outcomes.append(_execute(item))
            except Exception as error:  # a crash of one scenario is its outcome
                outcomes.append(error)
            advance()
        return outcomes
    before = set(multiprocessing.active_children())
    executor = _pool(min(workers, len(prepared)))
    try:
        with _deferred_interrupts():  # the first submit forks the workers
            futures = [executor.submit(_execute, item) for item in prepared]
        for future in futures:
            future.add_done_callback(lambda done: None if done.cancelled() else advance())
        for future in futures:
            try:
                outcomes.append(future.result())
            except Exception as error:
                outcomes.append(error)
    except BaseException:
        executor.shutdown(wait=False, cancel_futures=True)
        # The pool's own shutdown waits for the running scenarios (a minute, for a long one).
        _terminate(set(multiprocessing.active_children()) - before)
        raise
    executor.shutdown(wait=True)
    return outcomes


def covered(run: Run, tau: np.ndarray) -> np.ndarray:
    """Where on the baseline's times ``tau`` the new run has values (it may end first)."""
    return tau <= run.prepared.t_end * (1 + 1e-12)


def new_signals(run: Run, tau: np.ndarray, keys) -> dict[str, np.ndarray]:
    """The run's signals at the baseline's times; NaN past the run's end (it got shorter)."""
    inside = covered(run, tau)
    values = {}
    evaluated = {source: solution.evaluate(tau[inside]) for source, solution in run.solutions.items()}
    for key in keys:
        source, name = key.split("/", 1)
        column = np.full(tau.shape, np.nan)
        if source in evaluated and name in evaluated[source].signals:
            column[inside] = evaluated[source][name]
        values[key] = column
    return values


def _is_error_metric(key: str) -> bool:
    return key.split("/")[1] in ERROR_METRICS


def compare_metrics(
    baseline: Mapping[str, float], new: Mapping[str, float], tolerances: Tolerances
) -> tuple[list[MetricFinding], list[MetricFinding]]:
    """(regressions, improvements) of ``new`` against ``baseline`` (module docstring)."""
    regressions, improvements = [], []
    for key, old in baseline.items():
        value = new.get(key, math.nan)
        if math.isnan(old) and math.isnan(value):
            continue
        if math.isnan(old) != math.isnan(value):
            regressions.append(MetricFinding(key, old, value, math.nan))
            continue
        if _is_error_metric(key):
            limit = tolerances.metric_factor * old + tolerances.metric_floor
            if value > limit:
                regressions.append(MetricFinding(key, old, value, limit))
            elif tolerances.metric_factor * value + tolerances.metric_floor < old:
                improvements.append(MetricFinding(key, old, value, limit))
        else:
            limit = tolerances.abs + tolerances.rel * max(abs(old), tolerances.nominal)
            if abs(value - old) > limit:
                regressions.append(MetricFinding(key, old, value, limit))
    return regressions, improvements


def compare_run(scenario: Scenario, baseline: Baseline, run: Run) -> ScenarioCheck:
    """The check of one run against its baseline."""
    from harness.core.version import library_versions

    signals = new_signals(run, baseline.tau, baseline.signals)
    compared = covered(run, baseline.tau)
    ends = None if compared.all() else (float(run.prepared.t_end), float(baseline.tau[-1]))
    failures = []
    for key in sorted(baseline.signals):
        result = check_signal(baseline.tau, baseline.signals[key], signals[key], scenario.tolerances, compared=compared)
        if not result.passed:
            failures.append(SignalFailure(key, result))
    regressions, improvements = compare_metrics(baseline.metrics, run.flat_metrics(), scenario.tolerances)
    status = CheckStatus.REGRESSED if failures or regressions or ends else CheckStatus.PASSED
    return ScenarioCheck(
        scenario.name,
        status,
        tuple(failures),
        tuple(regressions),
        tuple(improvements),
        dict(baseline.versions),
        library_versions(),
        ends=ends,
    )


def load_baselines(scenarios: Sequence[Scenario], directory: Path) -> list[Baseline]:
    """Each scenario's verified baseline in the folder ``directory``; `BaselineError` if one is
    missing, corrupt, made by an older harness or made from another scenario."""
    if directory.is_file():
        raise BaselineError(
            f"baselines must be the folder of the golden files (<scenario name>.npz), got the file {directory}: "
            f"give its folder {directory.parent}",
            field="baselines",
        )
    baselines = []
    for scenario in scenarios:
        path = baseline_path(directory, scenario)
        remake = remake_command(scenario, directory)
        baseline = read_baseline(path, remake=remake)
        if baseline.scenario_hash != scenario.hash:
            raise BaselineError(
                f"{path}: baseline made from another scenario: its scenario hashes to {baseline.scenario_hash[:12]}, "
                f"{given_as(scenario)} to {scenario.hash[:12]} (the scenario changed since, or another one has its "
                f"name); re-run {remake}",
                field="baselines",
            )
        baselines.append(baseline)
    return baselines


def check_scenarios(
    scenarios: Sequence[Scenario],
    prepared: Sequence[Prepared],
    baselines: Sequence[Baseline],
    *,
    workers: int | None = None,
    progress: Callable[[], None] | None = None,
) -> list[tuple[ScenarioCheck, Run | None]]:
    """Run the prepared scenarios (on ``workers`` processes, default every core) and check each."""
    workers = require_workers(workers)
    outcomes = run_all(prepared, workers=min(workers, len(prepared)), progress=progress)
    results: list[tuple[ScenarioCheck, Run | None]] = []
    for scenario, baseline, outcome in zip(scenarios, baselines, outcomes):
        if isinstance(outcome, BaseException):
            results.append((ScenarioCheck(scenario.name, CheckStatus.FAILED_TO_RUN, error=failure_line(outcome)), None))
        else:
            results.append((compare_run(scenario, baseline, outcome), outcome))
    return results


def failure_line(error: BaseException) -> str:
    """An exception as one line: its type and the first line of its message."""
    text = str(error)
    return f"{type(error).__name__}: {text.splitlines()[0] if text else ''}".rstrip(": ")


def outcome_status(check: ScenarioCheck) -> int:
    """One scenario's exit status: 3 it could not complete (its run, or its recording), 1 it
    regressed, 0 it passed. A crash never reads as a regression."""
    if check.status is CheckStatus.FAILED_TO_RUN or check.recording_error:
        return COULD_NOT_COMPLETE
    return REGRESSION if check.status is CheckStatus.REGRESSED else PASS


def exit_status(checks: Sequence[ScenarioCheck]) -> int:
    """The worst of the scenarios' `outcome_status` (3 > 1 > 0; 0 for none)."""
    return max((outcome_status(check) for check in checks), default=PASS)


def record_regression(
    scenario: Scenario, baseline: Baseline, check: ScenarioCheck, run: Run, out: Path
) -> ScenarioCheck:
    """Write ``<out>/<name>.check.rrd`` of a regressed check and return the check with its
    path, or with why it could not be written (a full disk, a read-only folder).

    The failing signals are drawn in their tubes; a regression in metrics alone draws every
    signal (each inside its tube), with the report beside them. The file is written through a
    unique temporary file and renamed: of two checks writing it at once, the last rename wins
    and neither leaves a half-written file.
    """
    from harness.outputs.recording import write_tube_recording

    path = out / f"{scenario.name}.check.rrd"
    keys = [failure.key for failure in check.signals] or sorted(baseline.signals)
    series = {key: tube_series(scenario, baseline, run, key) for key in keys}
    report = "\n".join(["# check", "", *(f"    {line}" for line in report_lines([check]))])
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_tube_recording(path, title=f"check {scenario.name}", tau=baseline.tau, series=series, summary_markdown=report)
    except OSError as error:
        return dataclasses.replace(check, recording_error=f"cannot write {path}: {error.strerror or error}")
    return dataclasses.replace(check, recording=str(path))


def tube_series(scenario: Scenario, baseline: Baseline, run: Run, key: str) -> dict[str, np.ndarray]:
    """The baseline, the new signal and the tube's bounds of one failing signal, on the baseline's grid."""
    low, high = tube(baseline.tau, baseline.signals[key], scenario.tolerances)
    new = new_signals(run, baseline.tau, [key])[key]
    return {"baseline": baseline.signals[key], "new": new, "tube_low": low, "tube_high": high}


def to_json(checks: Sequence[ScenarioCheck]) -> list[dict]:
    """The checks as JSON-ready data (NaN as None)."""

    def plain(value):
        if isinstance(value, float):
            return value if math.isfinite(value) else None
        if isinstance(value, enum.Enum):
            return value.value
        if dataclasses.is_dataclass(value):
            return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        if isinstance(value, Mapping):
            return {k: plain(v) for k, v in value.items()}
        return value

    return [plain(check) for check in checks]


def _metric_change(finding: MetricFinding) -> str:
    """A regressed metric's new value against the baseline's; NaN is a metric not measured."""

    def value(number: float) -> str:
        return "not measured" if math.isnan(number) else f"{number:.6g}"

    limit = "" if math.isnan(finding.limit) else f", limit {finding.limit:.6g}"
    return f"{value(finding.new)} (baseline {value(finding.baseline)}{limit})"


def report_lines(checks: Sequence[ScenarioCheck]) -> list[str]:
    """A table of what failed, where (signal, tau) and by how much; improvements with a hint;
    where each regression's recording went."""
    lines = []
    for check in checks:
        lines.append(f"{check.scenario}: {check.status.value}")
        if check.error:
            lines.append(f"  failed to run: {check.error}")
        if check.ends:
            lines.append(f"  the new run ends at τ = {check.ends[0]:.6g}, the baseline at {check.ends[1]:.6g}")
        if check.signals:
            lines.append(f"  {'signal':<20} {'outside':>8} {'worst tau':>12} {'excess':>12} {'new':>14} {'baseline':>14}")
        for failure in check.signals:
            r = failure.result
            lines.append(
                f"  {failure.key:<20} {r.outside:>8d} {r.worst_tau:>12.6g} {r.worst_excess:>12.4g} "
                f"{r.worst_value:>14.8g} {r.worst_baseline:>14.8g}"
            )
        for finding in check.regressions:
            lines.append(f"  metric {finding.key}: {_metric_change(finding)}")
        for finding in check.improvements:
            lines.append(
                f"  improved {finding.key}: {finding.new:.6g} from {finding.baseline:.6g} (re-baseline with harness baseline)"
            )
        if check.versions and check.baseline_versions and dict(check.versions) != dict(check.baseline_versions):
            lines.append(f"  versions: baseline {dict(check.baseline_versions)}, now {dict(check.versions)}")
        if check.recording:
            lines.append(f"  recording: {check.recording} (harness view {check.recording})")
        if check.recording_error:
            lines.append(f"  recording not written: {check.recording_error}")
    return lines
