"""Inputs of scenario files and the Python API (issue 15 rows 20-22 and its bullets on words,
names, the API and user laws; issue 16's scenario hash v2)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

import harness
from harness.cli import main
from harness.core.errors import HarnessInputError, ParameterError, ScenarioError
from harness.core.schema import build_case
from harness.core.toml import shipped_scenarios
from harness.runs import api
from harness.runs.scenario import (
    HASH_VERSION,
    OUTPUT_NAME,
    load_scenario,
    output_name_of,
    parse_scenario,
    prepare_scenario,
    resolve_scenarios,
)
from harness.systems.oscillator.params import SCHEMA, AmplitudePhase, PositionVelocity

HEADER = 'format_version = 1\nsystem = "oscillator"\n'


def _write(folder: Path, text: str, name: str = "case.toml") -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def _refused(path: Path, tmp_path: Path, capsys, *arguments: str) -> str:
    """The one stderr line of ``harness run FILE ...`` refused with exit 2 and nothing written."""
    out = tmp_path / "out"
    assert main(["run", str(path), *arguments, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert not out.exists()
    return lines[0]


# --- rows 20 and 21 -------------------------------------------------------------------------


def test_an_empty_springs_list_is_no_chain_and_is_refused(tmp_path, capsys):
    line = _refused(_write(tmp_path, HEADER + "springs = []\n[run]\nperiods = 1\n"), tmp_path, capsys)
    assert "springs must list at least one spring ([[springs]] tables), got an empty list" in line


@pytest.mark.parametrize("version", ["true", "1.0", '"1"'])
def test_format_version_must_be_the_integer_one(version, tmp_path, capsys):
    text = f'format_version = {version}\nsystem = "oscillator"\n[run]\nperiods = 1\n'
    line = _refused(_write(tmp_path, text), tmp_path, capsys)
    assert "format_version must be the integer 1, got" in line


# --- row 22: --set edits the file's case as it edits a preset -------------------------------


def test_an_initial_state_group_given_with_set_replaces_the_files_group():
    fig2b = resolve_scenarios(["fig2b"])[0]  # its file gives b0, psi0
    edited = fig2b.prepare({"z0": 0.3, "v0": 0.0})
    as_preset = api.prepare("oscillator", overrides={"z0": 0.3, "v0": 0.0})  # harness run oscillator --set ...
    assert edited.scaled.case.initial == as_preset.scaled.case.initial == PositionVelocity(0.3, 0.0)
    assert edited.scaled.case.params == as_preset.scaled.case.params
    # Names of the file's own group merge with it: psi0 stays the file's.
    assert fig2b.prepare({"b0": 0.3}).scaled.case.initial == AmplitudePhase(0.3, 0.0)


def test_physical_names_edit_a_dimensionless_file_through_the_exact_map(tmp_path):
    fig2b = resolve_scenarios(["fig2b"])[0]
    # Same arithmetic as harness run oscillator --preset fig2b --set k1=5, so bit for bit the same.
    assert fig2b.prepare({"k1": 5.0}).scaled == api.prepare("fig2b", overrides={"k1": 5.0}).scaled
    # A file whose values are not the preset's: its own physical form is edited.
    scenario = load_scenario(_write(tmp_path, HEADER + "[parameters]\nlam = 0.3\nalpha1 = 2.0\n[initial]\nb0 = 0.4\n"))
    form = build_case(None, {"lam": 0.3, "alpha1": 2.0}, SCHEMA).physical
    edited = scenario.prepare({"k1": 5.0}).scaled
    # One map there and back: a few ulp (rel 1e-15), as test_params' round trip.
    assert edited.physical.k1 == pytest.approx(5.0, rel=1e-15)
    assert edited.physical.k2 == pytest.approx(form.k2, rel=1e-15)
    assert edited.physical.Lambda1 == pytest.approx(form.Lambda1, rel=1e-15)
    assert edited.case.params.lam == pytest.approx(form.k2 / 5.0, rel=1e-15)
    assert edited.case.initial == AmplitudePhase(0.4, 0.0)


def test_dimensionless_names_on_a_physical_file_are_refused_with_the_reason(tmp_path, capsys):
    text = HEADER + "[parameters]\nk1 = 2.0\nk2 = 3.0\n[run]\nperiods = 1\n"
    line = _refused(_write(tmp_path, text), tmp_path, capsys, "--set", "lam=2")
    assert "lam must not edit a scenario given in physical terms (k1, k2)" in line
    assert "give physical names (m, k1, k2, Lambda1, Lambda2, L10, L20)" in line


def test_harness_run_of_a_file_takes_another_initial_group_and_physical_names(tmp_path, capsys):
    path = _write(tmp_path, HEADER + 'preset = "fig2a"\n[initial]\nb0 = 0.5\n[run]\nperiods = 1\n', "rig.toml")
    assert main(["run", str(path), "--set", "z0=0.3", "--set", "v0=0", "--set", "k1=5", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["physical_si"]["k1"] == pytest.approx(5.0, rel=1e-15)  # one map there and back
    assert (summary["initial"]["z0"], summary["initial"]["v0"]) == (0.3, 0.0)


def test_check_set_of_another_initial_group_is_a_regression_not_an_input_error(tmp_path, capsys):
    path = _write(tmp_path, HEADER + "[initial]\nb0 = 0.5\n[run]\nperiods = 1\n", "rig.toml")
    golden = tmp_path / "golden"
    assert main(["baseline", str(path), "--out", str(golden), "--workers", "1"]) == 0
    arguments = ["check", str(path), "--baselines", str(golden), "--workers", "1", "--out", str(tmp_path / "check")]
    assert main(arguments) == 0
    capsys.readouterr()
    # Another start is a model change: exit 1 (a regression), not 2, nor a stale baseline.
    assert main([*arguments, "--set", "z0=0.3", "--set", "v0=0"]) == 1
    assert "stale" not in capsys.readouterr().out


# --- words: parameters and keys, the field as data, no internal names -----------------------

API_ERRORS = [
    (dict(target="fig2a", overrides={"lam": 1.0, "k1": 2.0}), "parameters",
     "parameters must be dimensionless (lam, alpha1, alpha2, l1_fraction) or physical (m, k1, k2, Lambda1, Lambda2, "
     "L10, L20), not both, got lam and k1"),
    (dict(target="fig2a", overrides={"b0": 0.5, "z0": 0.3}), "initial",
     "initial state must be one group of (b0, psi0) or (z0, v0) or (Z0, V0), got b0, z0"),
    (dict(target="five_cubic", overrides={"lam": 1.0}), "lam", "lam must not edit the chain preset 'five_cubic'"),
    (dict(target="five_cubic", overrides={"b0": 0.5}), "initial", "must be z0, v0 or Z0, V0 (the MSM's amplitudes need "
     "its two cubic springs), got b0 for the chain preset 'five_cubic'"),
    (dict(target="oscillator", springs=["linear:k=2", "linear:k=3"]), "initial", "got the preset's b0, psi0 for"),
    (dict(target="fig2a", overrides=["lam"]), "overrides", "an override must be NAME=VALUE, got 'lam'"),
    (dict(target="fig2a", overrides={"lamda": 1}), "overrides", "parameter or initial-state name must be one of lam,"),
    (dict(target="fig2a", overrides={"k1": 1}, springs=["linear:k=2", "linear:k=3"]), "springs",
     "springs and parameter k1 must not both be given"),
    (dict(target="fig2a", sources=["msm"]), "sources", "sources must include reference and mujoco"),
    (dict(target="fig2a", integrator="rk5"), "integrator", "integrator must be one of rk4, euler, implicitfast"),
]


@pytest.mark.parametrize("call, field, message", API_ERRORS, ids=[row[1] + "-" + str(i) for i, row in enumerate(API_ERRORS)])
def test_api_errors_name_parameters_and_carry_the_field(call, field, message):
    call = dict(call)
    with pytest.raises(HarnessInputError) as caught:
        api.prepare(call.pop("target"), **call)
    text = str(caught.value)
    assert message in text and caught.value.field == field
    for internal in ("--set", "--spring", "--preset", "AmplitudePhase", "PositionVelocity", "got only nothing"):
        assert internal not in text


def test_an_unknown_keyword_lists_every_valid_keyword():
    with pytest.raises(HarnessInputError) as caught:
        harness.run("fig2a", variant="printed")
    assert caught.value.field == "variant"
    valid = "overrides, periods, mu, integrator, dt, max_steps, compare_with, sources, springs, allow_user_laws, msm_order"
    assert f"must be among {valid}, got variant" in str(caught.value)


FILE_ERRORS = [
    ('[[springs]]\nlaw = "cubic"\n', "springs[1].k must be given (the stiffness at rest, N/m)"),
    ('[[springs]]\nlaw = "cubic"\nk = 1\nLambda = 1\n[[springs]]\nlaw = "linear"\nk = -1\n', "springs[2]: "),
    ("[run]\nmax_steps = 1.5\n", "run.max_steps must be an integer, got 1.5 (float)"),
    ('[run]\nperiods = "ten"\n', "run.periods must be a number, got 'ten' (str)"),
    ('[run]\nsources = ["msm"]\n', "run.sources: sources must include reference and mujoco"),
    ("[run]\nmu = 2\n", "run.mu: mu must be in (0, 1)"),
    ("[run]\nmax_steps = 10\n", "run.max_steps: the run needs an estimated"),
    ("[parameters]\nlam = 1.0\nk1 = 2.0\n", "parameters must be dimensionless"),
    ("[initial]\nb0 = 0.5\nz0 = 0.3\n", "initial state must be one group of (b0, psi0) or (z0, v0) or (Z0, V0), got b0, z0"),
    ('name = "../x"\n', "name must be a plain file name (letters, digits, _ . + -), got '../x'"),
]


@pytest.mark.parametrize("text, message", FILE_ERRORS, ids=[str(i) for i in range(len(FILE_ERRORS))])
def test_scenario_file_errors_name_keys_never_flags_or_internal_names(text, message, tmp_path):
    path = _write(tmp_path, HEADER + text)
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path).prepare()
    line = str(caught.value)
    assert line.startswith(f"{path}: ") and message in line, line
    for internal in ("--", "springs[1]: springs[1]", "springs[2]: springs[2]", "a int", "got only nothing", "AmplitudePhase"):
        assert internal not in line, line


def test_a_file_error_is_placed_by_its_field_not_by_the_messages_first_word(tmp_path):
    scenario = load_scenario(_write(tmp_path, HEADER + "[parameters]\nlam = 1.0\n[run]\nperiods = 2\n"))
    # A message whose first word is a key the file gives, but whose field is another.
    error = ParameterError("lam must be checked elsewhere", field="periods")
    assert scenario._key_path(error.field) == "run.periods"
    assert scenario._key_path("lam") == "parameters.lam" and scenario._key_path(None) is None
    # A value given by the caller (as --set) is not the file's: no key path of the file.
    with pytest.raises(ScenarioError) as caught:
        scenario.prepare({"lam": -1.0})
    assert str(caught.value) == f"{scenario.source}: lam must be > 0, got -1.0" and caught.value.field == "lam"
    with pytest.raises(ScenarioError) as caught:
        load_scenario(_write(tmp_path, HEADER + "[parameters]\nlam = -1.0\n", "bad.toml")).prepare()
    assert "bad.toml: parameters.lam: lam must be > 0, got -1.0" in str(caught.value)
    assert caught.value.field == "parameters.lam"


# --- file names -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "stem, name", [("my rig", "my_rig"), ("späß", "spa_"), ("Ĉu ĉi", "Cu_ci"), (".hidden", "_.hidden"), ("-x", "_-x"), ("", "scenario")]
)
def test_a_files_stem_becomes_a_safe_output_name(stem, name):
    assert output_name_of(stem) == name and OUTPUT_NAME.match(name)


def test_files_named_with_spaces_or_accents_run_under_a_derived_name(tmp_path, capsys):
    for stem, name in (("my rig", "my_rig"), ("späß", "spa_")):
        path = _write(tmp_path, HEADER + "[run]\nperiods = 1\n", f"{stem}.toml")
        assert load_scenario(path).name == name
    # An explicit name is the user's: a bad one is refused, not rewritten.
    with pytest.raises(ScenarioError, match="name must be a plain file name"):
        load_scenario(_write(tmp_path, HEADER + 'name = "my rig"\n', "named.toml"))
    out = tmp_path / "out"
    assert main(["run", str(tmp_path / "my rig.toml"), "--out", str(out)]) == 0
    capsys.readouterr()
    assert (out / "my_rig.rrd").is_file()


# --- the Python API takes scenario files ----------------------------------------------------


def test_the_api_takes_a_scenario_file_as_harness_run_does(tmp_path):
    path = _write(tmp_path, HEADER + 'preset = "fig2a"\n[parameters]\nlam = 6.0\n[run]\nperiods = 2\nmu = 2e-4\n', "rig.toml")
    from_cli_path = resolve_scenarios([str(path)])[0].prepare()
    for target in (str(path), path):
        prepared = api.prepare(target)
        assert prepared.scaled == from_cli_path.scaled and prepared.options == from_cli_path.options
        assert prepared.scaled.case.name == "rig"
    # Keywords override the file's [run]; overrides edit its values as --set does.
    edited = api.prepare(path, periods=3, overrides={"alpha2": 1.0})
    assert edited.options.periods == 3.0 and edited.options.mujoco.mu == 2e-4
    assert (edited.scaled.case.params.lam, edited.scaled.case.params.alpha2) == (6.0, 1.0)
    with pytest.raises(HarnessInputError, match="springs must not be given with a scenario file"):
        api.prepare(path, springs=["linear:k=1"])
    with pytest.raises(HarnessInputError, match="must be among overrides, periods, .*, msm_order, got variant"):
        api.prepare(path, variant="printed")
    with pytest.raises(ScenarioError, match="scenario file not found"):
        api.prepare(tmp_path / "nowhere.toml")


# --- user laws: a file is data ---------------------------------------------------------------

MARKER_LAW = '''
import pathlib
pathlib.Path(__file__).with_name("imported.marker").write_text("imported")


def force(z):
    return z


def slope(z):
    return 1.0 + 0.0 * z
'''


@pytest.fixture
def user_law_file(tmp_path, monkeypatch):
    """A scenario naming a user law in a module that leaves a marker file when imported."""
    module = f"h3a_marker_law_{tmp_path.name.replace('-', '_')}"
    (tmp_path / f"{module}.py").write_text(MARKER_LAW)
    monkeypatch.syspath_prepend(str(tmp_path))
    text = HEADER + (
        '[[springs]]\nlaw = "linear"\nk = 2.0\n'
        f'[[springs]]\nlaw = "user"\nk = 2.0\nforce = "{module}:force"\nslope = "{module}:slope"\n'
        "[initial]\nz0 = 0.5\n[run]\nperiods = 1\n"
    )
    yield _write(tmp_path, text, "user.toml"), tmp_path / "imported.marker", module
    sys.modules.pop(module, None)


def test_a_user_law_in_a_file_is_refused_before_anything_is_imported(user_law_file, tmp_path, capsys):
    path, marker, module = user_law_file
    hint = "pass allow_user_laws (the CLI's --allow-user-laws, the pytest ini option harness_allow_user_laws)"
    for load in (
        lambda: load_scenario(path),
        lambda: resolve_scenarios([str(tmp_path)]),
        lambda: prepare_scenario(str(path)),
        lambda: api.prepare(path),
        lambda: harness.run(str(path)),
    ):
        with pytest.raises(ScenarioError) as caught:
            load()
        assert f"{path}: springs[2].force names Python code to import (a user law)" in str(caught.value)
        assert hint in str(caught.value) and caught.value.field == "springs[2].force"
    line = _refused(path, tmp_path, capsys)
    assert "springs[2].force" in line and "allow_user_laws" in line
    assert not marker.exists() and module not in sys.modules


def test_an_opted_in_user_law_is_imported_when_the_case_is_built(user_law_file):
    path, marker, module = user_law_file
    scenario = load_scenario(path, allow_user_laws=True)
    assert not marker.exists()  # parsing reads text only
    prepared = scenario.prepare()
    assert marker.exists() and module in sys.modules
    assert api.prepare(path, allow_user_laws=True).scaled == prepared.scaled
    assert prepare_scenario(str(path), allow_user_laws=True).scaled == prepared.scaled


# --- compare_with is found beside the scenario, however the file is loaded --------------------


def test_compare_with_resolves_in_the_scenario_files_folder(tmp_path, monkeypatch):
    folder = tmp_path / "rig"
    folder.mkdir()
    # A data file of the run's own kind: tau and x, within the run.
    (folder / "rig.csv").write_text("tau,x\n0,0.5\n1,0.4\n")
    text = HEADER + '[run]\nperiods = 1\nsources = ["reference", "mujoco"]\ncompare_with = "rig.csv"\n'
    _write(folder, text, "a.toml")
    _write(folder, text, "no_suffix")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the data file is not in the current folder
    expected = str(Path("..") / "rig" / "rig.csv")
    ways = {
        "load_scenario": lambda: load_scenario("../rig/a.toml").prepare(),
        "folder": lambda: resolve_scenarios(["../rig"])[0].prepare(),
        "a file without .toml": lambda: resolve_scenarios(["../rig/no_suffix"])[0].prepare(),
        "prepare_scenario": lambda: prepare_scenario("../rig/a.toml"),
        "api": lambda: api.prepare("../rig/a.toml"),
        "api, a path": lambda: api.prepare(Path("../rig/a.toml")),
        "parse_scenario": lambda: parse_scenario(
            {"format_version": 1, "system": "oscillator", "run": {"periods": 1, "compare_with": "rig.csv"}},
            "doc", default_name="doc", folder=folder,
        ).prepare(),
    }
    for way, prepare in ways.items():
        prepared = prepare()
        assert prepared.data is not None and Path(prepared.data.path).resolve() == (folder / "rig.csv").resolve(), way
    assert load_scenario("../rig/a.toml").options["compare_with"] == expected
    # An absolute path stays as it is.
    absolute = _write(tmp_path, HEADER + f'[run]\ncompare_with = "{folder / "rig.csv"}"\n', "absolute.toml")
    assert load_scenario(absolute).options["compare_with"] == str(folder / "rig.csv")


# --- the scenario hash, version 2 -----------------------------------------------------------


def _hash(tmp_path: Path, text: str, name: str = "h.toml") -> str:
    return load_scenario(_write(tmp_path, HEADER + text, name)).hash


def test_the_hash_is_over_typed_values_with_defaults_dropped(tmp_path):
    assert HASH_VERSION == 2
    alike = [
        ("[run]\nperiods = 2\n", "[run]\nperiods = 2.0\n"),
        ("", "[run]\nmu = 1e-4\nperiods = 10\nintegrator = \"rk4\"\nmsm_order = \"second\"\n"),
        ("", '[run]\nsources = ["reference", "msm", "mujoco"]\nmax_steps = 10000000\n'),
        ('[run]\nsources = ["reference", "mujoco"]\n', '[run]\nsources = ["mujoco", "reference"]\n'),
        ("", 'preset = "fig2b"\n[parameters]\nlam = 0.1\nalpha1 = 1.9\n[initial]\nb0 = 0.5\n'),
        ("[parameters]\nlam = 0.2\n", "[parameters]\nlam = 2e-1\n"),
        ("[parameters]\nlam = 2\n", "[parameters]\nlam = 2.0\n"),
        ('[[springs]]\nlaw = "linear"\nk = 1\n[[springs]]\nlaw = "linear"\nk = 2\n',
         '[[springs]]\nlaw = "linear"\nk = 1.0\nL0 = 0.5\n[[springs]]\nlaw = "linear"\nk = 2.0\nL0 = 0.5\n[body]\nm = 1.0\n'),
    ]
    for i, (a, b) in enumerate(alike):
        assert _hash(tmp_path, a, f"a{i}.toml") == _hash(tmp_path, b, f"b{i}.toml"), (a, b)
    differ = [
        ("[run]\nperiods = 2\n", "[run]\nperiods = 3\n"),
        ("", "[run]\nmu = 2e-4\n"),
        ("", '[run]\nintegrator = "euler"\n'),
        ("", "[run]\nmax_steps = 1000\n"),
        ("", '[run]\nsources = ["reference", "mujoco"]\n'),
        ("", "[parameters]\nlam = 0.2\n"),
        ("", 'preset = "fig2a"\n'),
        ("[initial]\nb0 = 0.5\n", "[initial]\nz0 = 0.5\n"),
        ('[[springs]]\nlaw = "linear"\nk = 1\n', '[[springs]]\nlaw = "linear"\nk = 1\nL0 = 0.5\n'),
        ('[[springs]]\nlaw = "linear"\nk = 1\n[[springs]]\nlaw = "linear"\nk = 2\n',
         '[[springs]]\nlaw = "linear"\nk = 2\n[[springs]]\nlaw = "linear"\nk = 1\n'),
    ]
    for i, (a, b) in enumerate(differ):
        assert _hash(tmp_path, a, f"c{i}.toml") != _hash(tmp_path, b, f"d{i}.toml"), (a, b)


def test_the_hash_leaves_out_the_name_tolerances_and_caller_values(tmp_path):
    base = _hash(tmp_path, "[parameters]\nlam = 0.2\n")
    assert _hash(tmp_path, '# a comment\nname = "other"\n[parameters]\nlam   = 0.2\n[tolerances]\nrel = 1e-3\n', "o.toml") == base
    scenario = load_scenario(tmp_path / "h.toml")
    # --set edits the case, never the hash (check reads it as a model change).
    assert scenario.prepare({"lam": 0.3}).scaled.case.params.lam == 0.3 and scenario.hash == base


def test_a_shipped_scenario_hashes_as_its_preset_written_out(tmp_path):
    # fig2b.toml writes out the default preset's values: they are dropped as defaults, so the
    # file hashes as a scenario that names nothing but its system.
    assert load_scenario(shipped_scenarios()["fig2b"]).hash == _hash(tmp_path, "")
