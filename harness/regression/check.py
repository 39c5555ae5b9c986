"""`harness check`: re-run scenarios and compare each against its golden baseline.

Signals are held to tolerance tubes (`harness.regression.tube`); metrics to rules:

* an error metric (``errors``, ``first_period_errors``, ``energy_drift``) regresses when it
  exceeds ``metric_factor * baseline + metric_floor``, so an energy drift of 1e-15 doubling is
  no regression; it has improved when ``metric_factor * new + metric_floor`` is below the
  baseline, which is reported with a hint to re-baseline and still passes;
* any other metric (periods, amplitudes) regresses when it leaves ``abs + rel * max(|b|,
  nominal)`` of the baseline, as a signal would.

Several scenarios run on every core (a process pool; workers ignore SIGINT and the parent
cancels them on Ctrl-C). A scenario that fails to run is reported as such, never as a
regression.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import os
import signal
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from harness.regression.baseline import Baseline, BaselineError, baseline_path, read_baseline
from harness.regression.tube import TubeResult, check_signal, tube
from harness.runs.base import Prepared, Run
from harness.runs.scenario import Scenario, Tolerances

#: Metric names (the middle part of ``source/name[/signal]``) held to the error-metric rule.
ERROR_METRICS = ("errors", "first_period_errors", "energy_drift")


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
    """The outcome of one scenario against its baseline."""

    scenario: str
    status: CheckStatus
    signals: tuple[SignalFailure, ...] = ()
    regressions: tuple[MetricFinding, ...] = ()
    improvements: tuple[MetricFinding, ...] = ()
    baseline_versions: Mapping[str, str] = dataclasses.field(default_factory=dict)
    versions: Mapping[str, str] = dataclasses.field(default_factory=dict)
    error: str | None = None


def _execute(prepared: Prepared) -> Run:
    from harness.runs.api import execute

    return execute(prepared)


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_all(prepared: Sequence[Prepared], *, workers: int) -> list[Run | BaseException]:
    """Execute every prepared run, on up to ``workers`` processes; a failure is returned, not raised."""
    if workers <= 1 or len(prepared) <= 1:
        outcomes: list[Run | BaseException] = []
        for item in prepared:
            try:
                outcomes.append(_execute(item))
            except Exception as error:  # a crash of one scenario is its outcome
                outcomes.append(error)
        return outcomes
    executor = ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
    try:
        futures = [executor.submit(_execute, item) for item in prepared]
        outcomes = []
        for future in futures:
            try:
                outcomes.append(future.result())
            except Exception as error:
                outcomes.append(error)
        return outcomes
    except BaseException:
        executor.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        executor.shutdown(wait=True)


def new_signals(run: Run, tau: np.ndarray, keys) -> dict[str, np.ndarray]:
    """The run's signals at the baseline's times; NaN past the run's end (it got shorter)."""
    inside = tau <= run.prepared.t_end * (1 + 1e-12)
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
    failures = []
    for key in sorted(baseline.signals):
        result = check_signal(baseline.tau, baseline.signals[key], signals[key], scenario.tolerances)
        if not result.passed:
            failures.append(SignalFailure(key, result))
    regressions, improvements = compare_metrics(baseline.metrics, run.flat_metrics(), scenario.tolerances)
    status = CheckStatus.REGRESSED if failures or regressions else CheckStatus.PASSED
    return ScenarioCheck(
        scenario.name,
        status,
        tuple(failures),
        tuple(regressions),
        tuple(improvements),
        dict(baseline.versions),
        library_versions(),
    )


def load_baselines(scenarios: Sequence[Scenario], directory: Path) -> list[Baseline]:
    """Each scenario's baseline; `BaselineError` if one is missing, corrupt or stale."""
    baselines = []
    for scenario in scenarios:
        path = baseline_path(directory, scenario)
        baseline = read_baseline(path)
        if baseline.scenario_hash != scenario.hash:
            raise BaselineError(
                f"{path}: stale baseline: made from scenario hash {baseline.scenario_hash[:12]}, but "
                f"{scenario.source} now hashes to {scenario.hash[:12]}; re-baseline with "
                f"harness baseline {scenario.source} --out {directory}"
            )
        baselines.append(baseline)
    return baselines


def check_scenarios(
    scenarios: Sequence[Scenario],
    prepared: Sequence[Prepared],
    baselines: Sequence[Baseline],
    *,
    workers: int | None = None,
) -> list[tuple[ScenarioCheck, Run | None]]:
    """Run the prepared scenarios (on ``workers`` processes, default every core) and check each."""
    workers = workers or os.cpu_count() or 1
    outcomes = run_all(prepared, workers=min(workers, len(prepared)))
    results: list[tuple[ScenarioCheck, Run | None]] = []
    for scenario, baseline, outcome in zip(scenarios, baselines, outcomes):
        if isinstance(outcome, BaseException):
            message = f"{type(outcome).__name__}: {outcome}".splitlines()[0]
            results.append((ScenarioCheck(scenario.name, CheckStatus.FAILED_TO_RUN, error=message), None))
        else:
            results.append((compare_run(scenario, baseline, outcome), outcome))
    return results


def exit_status(checks: Sequence[ScenarioCheck]) -> int:
    """0 pass, 1 a regression, 3 a scenario failed to run (a crash never reads as a regression)."""
    if any(c.status is CheckStatus.FAILED_TO_RUN for c in checks):
        return 3
    return 1 if any(c.status is CheckStatus.REGRESSED for c in checks) else 0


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


def report_lines(checks: Sequence[ScenarioCheck]) -> list[str]:
    """A table of what failed, where (signal, tau) and by how much; improvements with a hint."""
    lines = []
    for check in checks:
        lines.append(f"{check.scenario}: {check.status.value}")
        if check.error:
            lines.append(f"  failed to run: {check.error}")
        if check.signals:
            lines.append(f"  {'signal':<20} {'outside':>8} {'worst tau':>12} {'excess':>12} {'new':>14} {'baseline':>14}")
        for failure in check.signals:
            r = failure.result
            lines.append(
                f"  {failure.key:<20} {r.outside:>8d} {r.worst_tau:>12.6g} {r.worst_excess:>12.4g} "
                f"{r.worst_value:>14.8g} {r.worst_baseline:>14.8g}"
            )
        for finding in check.regressions:
            lines.append(f"  metric {finding.key}: {finding.new:.6g} (baseline {finding.baseline:.6g}, limit {finding.limit:.6g})")
        for finding in check.improvements:
            lines.append(
                f"  improved {finding.key}: {finding.new:.6g} from {finding.baseline:.6g} (re-baseline with harness baseline)"
            )
        if check.versions and check.baseline_versions and dict(check.versions) != dict(check.baseline_versions):
            lines.append(f"  versions: baseline {dict(check.baseline_versions)}, now {dict(check.versions)}")
    return lines
