"""The harness's pytest plugin (entry point ``pytest11``): regression checks as tests.

* The fixture ``harness_check`` checks a scenario (a preset name or a TOML path) against its
  golden baseline: ``harness_check("fig2b")``. Baselines live beside the test file, in
  ``baselines/``, unless ``baselines=`` says otherwise.
* The ini option ``harness_scenarios`` names folders whose ``*.toml`` scenario files are
  collected as tests, one each, with their baselines in ``<folder>/baselines``; no other TOML
  file (``pyproject.toml``, ...) is ever collected. A folder that does not exist is a usage
  error.
* The ini option ``harness_allow_user_laws`` (bool, default false) lets scenario files name
  user laws (``force = "module:function"``): those are imported, so they run code.
* ``--harness-regen`` rewrites the baselines. As with pytest-regressions' ``--force-regen``,
  a regenerating test fails, so a regeneration is never mistaken for a pass.

Each failure is reported once, as the check's report or the input error's one line; only a
missing baseline comes with the hint to make it with ``--harness-regen``.

Nothing heavy is imported until a check runs, so the plugin costs unrelated tests nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

import pytest

REGEN_OPTION = "--harness-regen"
SCENARIOS_INI = "harness_scenarios"
USER_LAWS_INI = "harness_allow_user_laws"


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("harness")
    group.addoption(REGEN_OPTION, action="store_true", default=False, help="rewrite harness baselines (those tests fail)")
    parser.addini(SCENARIOS_INI, type="paths", default=[], help="folders of harness scenario files to collect")
    parser.addini(
        USER_LAWS_INI, type="bool", default=False, help="import user laws named in scenario files (they run code)"
    )


def pytest_configure(config: pytest.Config) -> None:
    for folder in config.getini(SCENARIOS_INI):
        if not Path(folder).is_dir():
            raise pytest.UsageError(f"{SCENARIOS_INI}: {folder} must be a folder of scenario files (*.toml); it does not exist")


class HarnessCheckFailure(Exception):
    """A scenario regressed, failed to run, or had its baseline regenerated."""


def check_scenario(
    target: str | Path,
    baselines: Path,
    *,
    regen: bool,
    overrides: Mapping[str, float] | None = None,
    allow_user_laws: bool = False,
) -> None:
    """Check one scenario against ``baselines``; `HarnessCheckFailure` with the report otherwise."""
    from harness.core.errors import HarnessInputError
    from harness.regression.baseline import (
        BaselineMissing,
        baseline_of,
        baseline_path,
        write_baseline,
    )
    from harness.regression.check import (
        check_scenarios,
        exit_status,
        failure_line,
        load_baselines,
        report_lines,
        run_all,
    )
    from harness.runs.scenario import resolve_scenarios

    try:
        scenarios = resolve_scenarios([str(target)], allow_user_laws=allow_user_laws)
        if regen:
            baselines.mkdir(parents=True, exist_ok=True)
            prepared = [scenario.prepare() for scenario in scenarios]
            written = []
            for scenario, run in zip(scenarios, run_all(prepared, workers=1)):
                if isinstance(run, BaseException):
                    raise HarnessCheckFailure(f"{scenario.source} failed to run: {failure_line(run)}")
                baseline = baseline_of(run, scenario, run.signals)
                written.append(str(write_baseline(baseline_path(baselines, scenario), baseline)))
            raise HarnessCheckFailure(f"baseline regenerated ({', '.join(written)}); run again without {REGEN_OPTION}")
        stored = load_baselines(scenarios, baselines)
        prepared = [scenario.prepare(overrides) for scenario in scenarios]
        results = check_scenarios(scenarios, prepared, stored, workers=1)
    except BaselineMissing as error:
        raise HarnessCheckFailure(f"{error}; or make it with pytest {REGEN_OPTION}") from None
    except HarnessInputError as error:
        raise HarnessCheckFailure(str(error)) from None
    checks = [check for check, _ in results]
    if exit_status(checks) != 0:
        raise HarnessCheckFailure("\n".join(report_lines(checks)))


@pytest.fixture
def harness_check(request: pytest.FixtureRequest) -> Callable[..., None]:
    """``harness_check(scenario, *, baselines=None, overrides=None)`` checks a scenario (a preset
    name or a TOML path) against its baseline, by default in ``baselines/`` beside the test file."""
    regen = request.config.getoption(REGEN_OPTION)
    allow_user_laws = request.config.getini(USER_LAWS_INI)
    folder = Path(request.path).parent

    def check(scenario: str | Path, *, baselines: str | Path | None = None, overrides: Mapping[str, float] | None = None) -> None:
        target = Path(scenario) if str(scenario).endswith(".toml") else scenario
        if isinstance(target, Path) and not target.is_absolute():
            target = folder / target
        report = None
        try:
            check_scenario(
                target,
                Path(baselines) if baselines else folder / "baselines",
                regen=regen,
                overrides=overrides,
                allow_user_laws=allow_user_laws,
            )
        except HarnessCheckFailure as failure:
            report = str(failure)
        if report is not None:  # failed outside the except: no "During handling of ..." chain
            pytest.fail(report, pytrace=False)

    return check


def pytest_collect_file(file_path: Path, parent: pytest.Collector):
    if file_path.suffix != ".toml":
        return None
    folders = [Path(f).resolve() for f in parent.config.getini(SCENARIOS_INI)]
    if file_path.resolve().parent in folders:
        return ScenarioFile.from_parent(parent, path=file_path)
    return None


class ScenarioFile(pytest.File):
    """A scenario file collected through ``harness_scenarios``: one test."""

    def collect(self):
        yield ScenarioItem.from_parent(self, name=self.path.stem)


class ScenarioItem(pytest.Item):
    def runtest(self) -> None:
        check_scenario(
            self.path,
            self.path.parent / "baselines",
            regen=self.config.getoption(REGEN_OPTION),
            allow_user_laws=self.config.getini(USER_LAWS_INI),
        )

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, HarnessCheckFailure):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style)

    def reportinfo(self):
        return self.path, None, f"harness scenario {self.name}"
