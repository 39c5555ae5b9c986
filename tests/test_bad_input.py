"""Bad input: one line on stderr naming the field and its allowed range, exit 2, no traceback,
no file left behind, and no heavy import before the refusal."""

import subprocess
import sys

import pytest
from helpers import assert_refused_in_one_line

from harness.cli import main

# (arguments after "harness run oscillator", the field the message must name, a token of the range)
BAD_INPUTS = [
    (["--set", "k1=0"], "k1", "> 0"),
    (["--set", "k2=-1"], "k2", "> 0"),
    (["--set", "m=0"], "m", "> 0"),
    (["--set", "L10=-0.5"], "L10", "> 0"),
    (["--set", "Lambda1=-1"], "Lambda1", ">= 0"),
    (["--set", "lam=0"], "lam", "> 0"),
    (["--set", "lam=-2"], "lam", "> 0"),
    (["--set", "lam=nan"], "lam", "finite"),
    (["--set", "alpha1=inf"], "alpha1", "finite"),
    (["--set", "alpha2=-0.1"], "alpha2", ">= 0"),
    (["--set", "lam=abc"], "lam", "finite real number"),
    (["--set", "l1_fraction=1.5"], "l1_fraction", "(0, 1)"),
    (["--mu", "0"], "mu", "(0, 1)"),
    (["--mu", "1"], "mu", "(0, 1)"),
    (["--mu=-1e-4"], "mu", "(0, 1)"),
    (["--dt", "1.0"], "dt", "stability limit"),
    (["--dt", "-0.001"], "dt", "(0, "),
    (["--integrator", "euler", "--dt", "0.0075"], "dt", "euler stability limit"),
    (["--set", "foo=1"], "--set", "name must be one of"),
    (["--set", "lam"], "--set", "NAME=VALUE"),
    (["--set", "lam=2", "--set", "lam=3"], "--set lam", "once"),
    (["--set", "z0=0.5", "--set", "b0=0.1"], "initial state", "one group"),
    (["--set", "lam=8", "--set", "k1=2"], "--set", "not both"),
    (["--set", "z0=0", "--set", "v0=0"], "z0 and v0", "not both be 0"),
    (["--set", "b0=0"], "b0", "> 0"),
    (["--set", "b0=-0.1"], "b0", "> 0"),
    (["--periods", "0"], "periods", "[1, 10000]"),
    (["--periods", "-3"], "periods", "[1, 10000]"),
    (["--preset", "fig9"], "--preset", "choose from"),
    (["--integrator", "leapfrog"], "--integrator", "choose from"),
]


@pytest.mark.parametrize(("arguments", "field", "range_token"), BAD_INPUTS)
def test_bad_input_is_refused_in_one_line(arguments, field, range_token, tmp_path, capsys):
    assert_refused_in_one_line("oscillator", arguments, field, range_token, tmp_path / "out", capsys)


@pytest.mark.parametrize("make_out", [lambda tmp: tmp / "a-file" / "out", lambda tmp: "/proc/harness-out"])
def test_unwritable_out_is_refused(make_out, tmp_path, capsys):
    (tmp_path / "a-file").write_text("not a directory")
    out = make_out(tmp_path)
    assert main(["run", "oscillator", "--periods", "1", "--out", str(out)]) == 2
    line = capsys.readouterr().err.strip()
    assert line.startswith("harness: error: --out must be a folder you can write to"), line
    assert "\n" not in line


def test_refusal_happens_before_heavy_imports_and_without_traceback(tmp_path):
    script = (
        "import sys\n"
        "from harness.cli import main\n"
        f"status = main(['run', 'oscillator', '--dt', '5', '--out', {str(tmp_path / 'o')!r}])\n"
        "heavy = sorted(m for m in ('mujoco', 'numba', 'rerun') if m in sys.modules)\n"
        "print(status, heavy)\n"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert result.stdout.strip() == "2 []"
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
