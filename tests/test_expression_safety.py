"""Issue 15 row 1 and its acceptance test: a spring law expression is data, never code.

Each hostile string below, given as ``--spring "expression:k=1,f=..."`` or as ``f = "..."`` in a
TOML ``[[springs]]`` table, is refused with exit 2 and one stderr line naming the token, runs
nothing (the canary ``touch PWNED`` never appears) and writes nothing (the --out folder is never
made). Most cases run the CLI in-process (`harness.cli.main`); two run it as a real subprocess.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness.cli import main

CANARY = "PWNED"
#: Strings a hostile or careless scenario file could hold, and a word the refusal must contain.
HOSTILE = {
    "os.system": (f"__import__('os').system('touch {CANARY}')+z", "attribute access"),
    "dunder class": ("z.__class__", "attribute access"),
    "subclasses": ("().__class__.__bases__[0].__subclasses__()", "attribute access"),
    "builtins": ("__builtins__", "the name '__builtins__'"),
    "import name": ("__import__", "the name '__import__'"),
    "lambda": ("(lambda: __import__('os'))()", "a lambda"),
    "list comprehension": ("[__import__('os') for _ in (1,)]", "a comprehension"),
    "set comprehension": ("{1 for _ in ()}", "a comprehension"),
    "generator": ("sum(x for x in (z,))", "the function 'sum'"),
    "eval": ("eval('1')+z", "the function 'eval'"),
    "exec": ("exec('import os')", "the function 'exec'"),
    "open": (f"open('{CANARY}','w')", "the function 'open'"),
    "getattr": ("getattr(z,'real')", "the function 'getattr'"),
    "globals": ("globals()", "the function 'globals'"),
    "breakpoint": ("breakpoint()", "the function 'breakpoint'"),
    "call of the variable": ("z(1)", "the function 'z'"),
    "subscript": ("z[0]", "a subscript"),
    "walrus": ("(w := 1) + z", "':='"),
    "keyword argument": ("sin(x=z)", "takes one argument"),
    "two arguments": ("atan(z, 1)", "takes one argument"),
    "conditional": ("z if z else z", "a conditional"),
    "comparison": ("z == z", "a comparison"),
    "boolean": ("z and z", "'and'/'or'"),
    "not": ("not z", "'not'"),
    "string": ("'z'", "the literal"),
    "bytes": ("b'z'", "the literal"),
    "f-string": ("f'{z}'", "an f-string"),
    "statement": ("import os", "a syntax error"),
    "two statements": (f"z; __import__('os').system('touch {CANARY}')", "a syntax error"),
    "caret": ("z + z^3", "use ** for powers"),
    "tower of exponents": ("z**9**9**9", "|exponent| <= 64"),
    "huge exponent": ("z**(10**100)", "|exponent| <= 64"),
    "combined exponent": ("((z**64)**64)**64", "|exponent| <= 64"),
    "long literal": ("1" * 60 + "*z", "numbers have at most 40 characters"),
    "huge literal": ("1e400*z", "|value| <= 1e+15"),
    "exponential tower": ("z*exp(exp(exp(99)))", "not a finite real number"),
    "imaginary unit": ("z + I*z**3", "it must be real"),
    "complex literal": ("z + 1j*z**3", "it must be real"),
    "square root of -1": ("z + sqrt(-1)*z**3", "not a finite real number"),
    "Abs": ("z + Abs(z)*z", "it must be smooth at 0"),
    "hidden Abs": ("z + sqrt(z**2)*z", "must be smooth at 0"),
    "division by zero": ("z + 1/0", "division by zero"),
    "very long": ("z" + "+z" * 5000, "more than 2000 characters"),
    "deep parentheses": ("(" * 300 + "z" + ")" * 300, "too many nested parentheses"),
    "deep calls": ("sin(" * 60 + "z" + ")" * 60, "nesting deeper than 50"),
    "many unary signs": ("-" * 1500 + "z", "more than 1000 terms"),
    "newline": ("z\n+z", "a syntax error"),
}
#: The chain around the hostile spring: a linear spring and a state, so nothing else is missing.
REST = ["--spring", "linear:k=1", "--set", "z0=0.1", "--set", "v0=0", "--periods", "1"]


def _scenario(path: Path, law: str) -> Path:
    # JSON string escapes are TOML basic-string escapes.
    path.write_text(
        'format_version = 1\nsystem = "oscillator"\n'
        f'[[springs]]\nlaw = "expression"\nk = 1.0\nf = {json.dumps(law)}\n'
        '[[springs]]\nlaw = "linear"\nk = 1.0\n[initial]\nz0 = 0.1\nv0 = 0.0\n[run]\nperiods = 1\n'
    )
    return path


def _assert_refused(status: int, stderr: str, word: str, folder: Path, out: Path) -> None:
    assert status == 2, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("harness: error: "), stderr
    assert word in lines[0], lines[0]
    assert not (folder / CANARY).exists()
    assert not out.exists()


@pytest.mark.parametrize("case", HOSTILE)
def test_a_hostile_expression_on_the_command_line_is_refused_and_runs_nothing(case, tmp_path, monkeypatch, capsys):
    law, word = HOSTILE[case]
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    status = main(["run", "oscillator", "--spring", f"expression:k=1,f={law}", *REST, "--out", str(out)])
    captured = capsys.readouterr()
    _assert_refused(status, captured.err, word, tmp_path, out)
    assert captured.out == ""


@pytest.mark.parametrize("case", HOSTILE)
def test_a_hostile_expression_in_a_scenario_file_is_refused_and_runs_nothing(case, tmp_path, monkeypatch, capsys):
    law, word = HOSTILE[case]
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    status = main(["run", str(_scenario(tmp_path / "hostile.toml", law)), "--out", str(out)])
    _assert_refused(status, capsys.readouterr().err, word, tmp_path, out)


def test_every_hostile_expression_is_refused_fast(tmp_path, monkeypatch, capsys):
    # The walker bounds the work before sympy sees the text: all cases together, CLI included,
    # well under a second each (measured ~5 ms each; the bound is for a loaded machine).
    monkeypatch.chdir(tmp_path)
    for case, (law, _) in HOSTILE.items():
        started = time.perf_counter()
        assert main(["run", "oscillator", "--spring", f"expression:k=1,f={law}", *REST, "--out", str(tmp_path / "o")]) == 2
        assert time.perf_counter() - started < 1.0, case
    capsys.readouterr()


def _harness() -> str:
    return str(Path(sys.executable).with_name("harness"))


#: A bound on waiting for a child that refuses its input (measured ~3 s: the imports).
TIMEOUT = 120


@pytest.mark.parametrize("given", ["spring", "scenario"])
def test_the_os_system_expression_runs_nothing_in_a_real_process(given, tmp_path):
    law, word = HOSTILE["os.system"]
    out = tmp_path / "out"
    if given == "spring":
        arguments = ["run", "oscillator", "--spring", f"expression:k=1,f={law}", *REST]
    else:
        arguments = ["run", str(_scenario(tmp_path / "hostile.toml", law))]
    result = subprocess.run(
        [_harness(), *arguments, "--out", str(out)], capture_output=True, text=True, cwd=tmp_path, timeout=TIMEOUT
    )
    _assert_refused(result.returncode, result.stderr, word, tmp_path, out)
    assert sorted(p.name for p in tmp_path.iterdir()) == (["hostile.toml"] if given == "scenario" else [])


def test_a_comma_inside_an_expression_stays_in_it_and_the_law_runs(tmp_path, capsys):
    out = tmp_path / "out"
    # L0 after the formula: the comma before it starts a new entry, the one in atan(...) does not.
    spring = "expression:k=1,f=z+0.1*z**3+atan(z)**3,L0=0.5"
    assert main(["run", "oscillator", "--spring", spring, *REST[:2], "--set", "Z0=0.1", "--set", "V0=0",
                 "--periods", "1", "--out", str(out), "--json"]) == 0, capsys.readouterr().err
    summary = json.loads(capsys.readouterr().out)
    assert "derived" in summary["sources"]
