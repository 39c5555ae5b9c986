"""The pytest plugin (issue 9, part 5), tried from a user's project with pytester.

The user's pytest runs in this process (``runpytest_inprocess``: 1-2 s a run against 4-8 s in a
subprocess, which imports harness afresh), except where the test is about a fresh process (what
the plugin imports) or changes the plugin module (a stand-in for `check_scenario`).
"""

from __future__ import annotations

USER_TEST = """
def test_fig2b_has_not_regressed(harness_check):
    harness_check("case.toml")
"""
SCENARIO = 'format_version = 1\nsystem = "oscillator"\npreset = "fig2b"\n[run]\nperiods = 2\n'


def test_the_fixture_checks_a_scenario_against_a_baseline_beside_the_test(pytester):
    pytester.makepyfile(test_user=USER_TEST)
    pytester.path.joinpath("case.toml").write_text(SCENARIO)
    first = pytester.runpytest_inprocess("--harness-regen")
    first.assert_outcomes(failed=1)  # a regeneration never passes
    first.stdout.fnmatch_lines(["*baseline regenerated*"])
    assert (pytester.path / "baselines" / "case.npz").exists()
    pytester.runpytest_inprocess().assert_outcomes(passed=1)
    # A model change, as a user's edit would make it, fails with the report.
    pytester.path.joinpath("case.toml").write_text(SCENARIO.replace("[run]", "[parameters]\nalpha1 = 2.0\n[run]"))
    changed = pytester.runpytest_inprocess()
    changed.assert_outcomes(failed=1)
    changed.stdout.fnmatch_lines(["*baseline made from another scenario*"])


def test_a_folder_of_scenarios_is_collected_by_the_ini_option_and_no_other_toml(pytester):
    pytester.makepyprojecttoml('[tool.pytest.ini_options]\nharness_scenarios = ["scenarios"]\n')
    folder = pytester.mkdir("scenarios")
    folder.joinpath("one.toml").write_text(SCENARIO)
    folder.joinpath("two.toml").write_text(SCENARIO.replace("periods = 2", "periods = 1"))
    pytester.path.joinpath("other.toml").write_text("not = 'a scenario'\n")
    collected = pytester.runpytest_inprocess("--collect-only", "-q")
    collected.stdout.fnmatch_lines(["*one.toml::one*", "*two.toml::two*"])
    assert "pyproject" not in collected.stdout.str() and "other.toml" not in collected.stdout.str()
    pytester.runpytest_inprocess("--harness-regen").assert_outcomes(failed=2)
    pytester.runpytest_inprocess().assert_outcomes(passed=2)


def test_the_plugin_imports_nothing_heavy_until_a_check_runs(pytester):
    pytester.makepyfile(
        test_light="""
import sys

def test_nothing_heavy_is_loaded():
    assert "harness.pytest_plugin" in sys.modules  # registered through the pytest11 entry point
    assert not {"mujoco", "numba", "rerun"} & set(sys.modules)
"""
    )
    pytester.runpytest_subprocess("-p", "no:cacheprovider").assert_outcomes(passed=1)


def _failures_section(result) -> str:
    """The FAILURES section of a pytest run's output, without the short summary after it, which
    repeats its first line (whole under CI=true, where pytest does not cut it to the terminal)."""
    text = result.stdout.str()
    section = text[text.index("= FAILURES =") :]
    end = section.find("short test summary info")
    return section if end < 0 else section[:end]


def test_a_missing_baseline_fails_once_with_the_hint_to_regenerate(pytester):
    pytester.makepyfile(test_user=USER_TEST)
    pytester.path.joinpath("case.toml").write_text(SCENARIO)
    result = pytester.runpytest_inprocess("-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    failures = _failures_section(result)
    assert failures.count("baseline not found") == 1 and "--harness-regen" in failures
    assert "During handling" not in result.stdout.str() and "Traceback" not in failures


def test_a_scenario_error_fails_without_the_regenerate_hint(pytester):
    pytester.makepyfile(test_user=USER_TEST)
    pytester.path.joinpath("case.toml").write_text("format_version = 1\nsystem = [\n")  # invalid TOML
    result = pytester.runpytest_inprocess("-p", "no:cacheprovider")
    result.assert_outcomes(failed=1)
    failures = _failures_section(result)
    assert "case.toml" in failures and "--harness-regen" not in failures
    assert "During handling" not in result.stdout.str()


def test_a_scenarios_folder_that_does_not_exist_is_a_usage_error_naming_it(pytester):
    import pytest

    pytester.makepyprojecttoml('[tool.pytest.ini_options]\nharness_scenarios = ["no_such_folder"]\n')
    result = pytester.runpytest_inprocess("-p", "no:cacheprovider")
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    assert "harness_scenarios" in result.stderr.str() and "no_such_folder" in result.stderr.str()


def test_the_user_laws_ini_option_is_passed_on_to_the_scenario_loading(pytester):
    # The opt-in reaches check_scenario (which hands it to the loading); a stand-in records it.
    pytester.makeconftest(
        """
import harness.pytest_plugin as plugin

def record(target, baselines, *, regen, overrides=None, allow_user_laws=False):
    (baselines.parent / "seen.txt").write_text(repr(allow_user_laws))

plugin.check_scenario = record
"""
    )
    pytester.makepyfile(test_user=USER_TEST)
    for value, seen in (("true", "True"), ("false", "False")):
        pytester.makepyprojecttoml(f"[tool.pytest.ini_options]\nharness_allow_user_laws = {value}\n")
        pytester.runpytest_subprocess("-p", "no:cacheprovider").assert_outcomes(passed=1)
        assert pytester.path.joinpath("seen.txt").read_text() == seen
