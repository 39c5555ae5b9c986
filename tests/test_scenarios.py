"""Scenario files (issue 9, part 1): the schema, its errors, and runs from files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from harness.cli import main
from harness.core.toml import shipped_scenarios
from harness.runs.scenario import load_scenario, resolve_scenarios
from harness.systems.oscillator.params import PRESETS as OSCILLATOR_PRESETS
from harness.systems.pendulum.params import PRESETS as PENDULUM_PRESETS

HEADER = 'format_version = 1\nsystem = "oscillator"\n'


def _write(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _run_json(argv, capsys) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_every_preset_is_a_scenario_file_shipped_in_the_package():
    shipped = shipped_scenarios()
    assert set(shipped) == set(OSCILLATOR_PRESETS) | set(PENDULUM_PRESETS)
    for name, path in shipped.items():
        scenario = load_scenario(path)
        preset = {**OSCILLATOR_PRESETS, **PENDULUM_PRESETS}[name]
        prepared = scenario.prepare()
        assert prepared.scaled.case == preset  # the files are the presets' one definition


def test_a_scenario_and_the_equivalent_set_command_give_identical_summaries(tmp_path, capsys):
    path = _write(tmp_path, HEADER + 'preset = "fig2a"\n[parameters]\nlam = 6.0\n[initial]\nz0 = 0.3\nv0 = 0.1\n[run]\nperiods = 2\nmu = 2e-4\n')
    from_file = _run_json(["run", str(path), "--out", str(tmp_path / "a"), "--json"], capsys)
    argv = ["run", "oscillator", "--preset", "fig2a", "--set", "lam=6", "--set", "z0=0.3", "--set", "v0=0.1"]
    from_flags = _run_json([*argv, "--periods", "2", "--mu", "2e-4", "--out", str(tmp_path / "b"), "--json"], capsys)
    # The name (the file's stem here, the preset plus a case hash there), its path and the wall time differ.
    assert from_file["name"] == "case" and Path(from_file["recording"]).name == "case.rrd"
    for summary in (from_file, from_flags):
        for key in ("name", "recording", "wall_seconds"):
            summary.pop(key)
    assert from_file == from_flags


def test_the_physical_form_lists_the_springs(tmp_path, capsys):
    springs = "".join(f'[[springs]]\nlaw = "cubic"\nk = {k}\nLambda = {L}\nL0 = 0.5\n' for k, L in ((2.0, 0.8), (3.0, 1.4)))
    path = _write(tmp_path, HEADER + springs + "[body]\nm = 2.0\n[initial]\nZ0 = 0.2\n[run]\nperiods = 1\n")
    from_file = _run_json(["run", str(path), "--out", str(tmp_path), "--json"], capsys)
    argv = ["run", "oscillator", *sum((["--set", a] for a in ("m=2", "k1=2", "k2=3", "Lambda1=0.8", "Lambda2=1.4", "L10=0.5", "L20=0.5", "Z0=0.2")), [])]
    from_flags = _run_json([*argv, "--periods", "1", "--out", str(tmp_path / "b"), "--json"], capsys)
    assert from_file["physical_si"] == from_flags["physical_si"] and from_file["params"] == from_flags["params"]


def test_set_overrides_every_scenario_that_knows_the_name(tmp_path, capsys):
    _write(tmp_path, HEADER + "[run]\nperiods = 1\n", "one.toml")
    _write(tmp_path, HEADER + '[parameters]\nlam = 0.3\n[run]\nperiods = 1\n', "two.toml")
    summaries = _run_json(["run", str(tmp_path), "--set", "alpha2=1.0", "--out", str(tmp_path / "out"), "--json"], capsys)
    assert [s["name"] for s in summaries] == ["one", "two"]
    assert [s["params"]["alpha2"] for s in summaries] == [1.0, 1.0] and summaries[1]["params"]["lam"] == 0.3
    assert sorted(p.name for p in (tmp_path / "out").glob("*.rrd")) == ["one.rrd", "two.rrd"]
    # A name that no scenario knows is refused before anything runs.
    assert main(["run", str(tmp_path), "--set", "w=0.5", "--out", str(tmp_path / "w")]) == 2
    assert "--set names must be known to some scenario, got 'w=0.5'" in capsys.readouterr().err
    assert not (tmp_path / "w").exists()


def test_the_hash_covers_the_physics_and_options_not_the_comments_name_or_tolerances(tmp_path):
    base = HEADER + "[parameters]\nlam = 0.2\n[run]\nperiods = 3\n"
    same = [
        base,
        "# a comment\n" + base.replace("lam = 0.2", "lam   =   2e-1"),
        base + 'name = "x"\n'.replace('name = "x"\n', "") + "[tolerances]\nrel = 1e-3\n",
    ]
    hashes = {load_scenario(_write(tmp_path, text, f"s{i}.toml")).hash for i, text in enumerate(same)}
    assert len(hashes) == 1
    assert load_scenario(_write(tmp_path, base.replace("periods = 3", "periods = 4"), "d.toml")).hash not in hashes


BAD = [
    ("unknown key", HEADER + "[run]\nperods = 3\n", "run.perods is not a key of a scenario (did you mean run.periods?)"),
    ("unknown top key", HEADER + "[paramters]\nlam = 1\n", "paramters is not a key of a scenario (did you mean parameters?)"),
    ("unknown parameter", HEADER + "[parameters]\nlamda = 1\n", "parameters.lamda is not a key of a scenario (did you mean parameters.lam?)"),
    ("wrong type", HEADER + '[parameters]\nlam = "big"\n', "parameters.lam must be a number, got 'big' (str)"),
    ("wrong type of option", HEADER + "[run]\nintegrator = 4\n", "run.integrator must be text, got 4 (int)"),
    ("out of range", HEADER + "[parameters]\nlam = -1.0\n", "parameters.lam: lam must be > 0, got -1.0"),
    ("out of range option", HEADER + "[run]\nperiods = 0.5\n", "run.periods: periods must be in [1, 10000]"),
    ("bad choice", HEADER + '[run]\nintegrator = "rk5"\n', "run.integrator: integrator must be one of rk4, euler, implicitfast"),
    ("tolerance range", HEADER + "[tolerances]\nrel = -1.0\n", "tolerances.rel must be >= 0, got -1.0"),
    ("format version", 'format_version = 2\nsystem = "oscillator"\n', "format_version must be the integer 1, got 2"),
    ("system", 'format_version = 1\nsystem = "rotor"\n', "system must be one of oscillator, pendulum, got 'rotor'"),
    ("spring law", HEADER + '[[springs]]\nlaw = "elastic"\nk = 1\n', "springs[1].law must be one of linear, cubic, polynomial, expression, user, got 'elastic'"),
    ("spring key", HEADER + '[[springs]]\nlaw = "linear"\nk = 1\nLambda = 0\n', "springs[1].Lambda is not a key of a scenario; the keys are law, k, L0"),
    ("spring missing k", HEADER + '[[springs]]\nlaw = "cubic"\nLambda = 1\n', "springs[1].k must be given (the stiffness at rest, N/m)"),
    ("pendulum chain", 'format_version = 1\nsystem = "pendulum"\n[[springs]]\nlaw = "linear"\nk = 1\n', "springs of pendulum must be two cubic springs"),
    ("both forms", HEADER + '[parameters]\nlam = 1\n[[springs]]\nlaw = "cubic"\nk = 1\nLambda = 0\nL0 = 1\n[[springs]]\nlaw = "cubic"\nk = 1\nLambda = 0\nL0 = 1\n', "springs and [parameters] must not both be given"),
    ("invalid TOML", HEADER + "[run\nperiods = 3\n", "invalid TOML"),
]


@pytest.mark.parametrize("case, text, message", BAD, ids=[row[0] for row in BAD])
def test_bad_scenarios_are_refused_in_one_line_naming_the_file_and_key(case, text, message, tmp_path, capsys):
    path = _write(tmp_path, text)
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"harness: error: {path}: ") and message in lines[0], lines[0]
    assert not (tmp_path / "out").exists()


def test_a_missing_scenario_file_or_an_empty_folder_is_refused(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nowhere.toml")]) == 2
    assert "scenario file not found" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["run", str(tmp_path / "empty")]) == 2
    assert "holds no scenario" in capsys.readouterr().err
    assert main(["run", "fig9"]) == 2
    # (The command line lists the systems too.)
    assert "a preset (fig2a, fig2b, fig6, five_cubic, soft_spring, telli_kopmaz)" in capsys.readouterr().err


def test_a_scenario_names_a_preset_a_file_or_a_folder(tmp_path):
    _write(tmp_path, HEADER, "a.toml")
    _write(tmp_path, HEADER, "b.toml")
    names = [s.name for s in resolve_scenarios(["fig6", str(tmp_path), str(tmp_path / "a.toml")])]
    assert names == ["fig6", "a", "b", "a"]


def test_a_scenario_names_its_sources_and_a_data_file_beside_it(tmp_path, capsys):
    exported = tmp_path / "exported"
    assert main(["run", "oscillator", "--periods", "2", "--export", "csv", "--out", str(exported)]) == 0
    capsys.readouterr()
    reference = next(exported.glob("*.reference.csv"))
    (tmp_path / "rig.csv").write_bytes(reference.read_bytes())
    text = HEADER + '[run]\nperiods = 2\nsources = ["reference", "mujoco"]\ncompare_with = "rig.csv"\n'
    summary = _run_json(["run", str(_write(tmp_path, text)), "--out", str(tmp_path / "out"), "--json"], capsys)
    assert summary["sources"] == ["reference", "mujoco", "data"]
    assert summary["errors"]["msm"]["x"] is None and summary["errors"]["data"]["x"] == 0.0
    bad = _write(tmp_path, HEADER + '[run]\nsources = ["msm"]\n', "bad.toml")
    assert main(["run", str(bad), "--out", str(tmp_path / "bad")]) == 2
    assert "run.sources: sources must include reference and mujoco" in capsys.readouterr().err
