"""Issue 8, section 5 and part of section 3: the shipped errata, the user-facing command line
(--help, --version, negative numbers, bench units) and Markdown-safe summary tables. Issue 16,
parts 4 and 5: the top-level models/ installed as harness.models by every kind of install, and
every imported distribution declared."""

from __future__ import annotations

import ast
import importlib.metadata
import json
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import mujoco
import numpy as np
import pytest
from markdown_it import MarkdownIt

import harness
from harness import bench
from harness.cli import main
from harness.core.version import __version__
from harness.outputs.registry import summarize
from harness.core.toml import read_toml
from harness.outputs.summaries.common import markdown, markdown_cell, text_table
from harness.solvers.mujoco.engine import model_path

ROOT = Path(__file__).resolve().parent.parent
ERRATA = ROOT / "harness" / "errata.md"
#: A test named in the errata: a list item `tests/file.py::test_name`.
TEST_REFERENCE = re.compile(r"^- `(tests/[\w/]+\.py)::(\w+)`$", re.MULTILINE)
VERDICT = re.compile(r"\*\*Verdict: (confirmed|refuted|nuanced)\b")


# --- 1. the errata ----------------------------------------------------------------------------


def _errata_sections() -> dict[str, str]:
    """{"1": text, ..., "11": text, "variants": text}: each entry of harness/errata.md."""
    text = ERRATA.read_text(encoding="utf-8")
    sections = {}
    for heading in re.finditer(r"^### Item (\d+)\b.*$|^## The two variants\b.*$", text, flags=re.MULTILINE):
        following = re.compile(r"^##", re.MULTILINE).search(text, heading.end())
        body = text[heading.end() : following.start() if following else len(text)]
        sections[heading.group(1) or "variants"] = body
    return sections


def test_errata_has_one_entry_per_item_each_with_a_verdict_and_tests():
    sections = _errata_sections()
    assert sorted(sections) == sorted([str(i) for i in range(1, 12)] + ["variants"])
    for item, body in sections.items():
        assert "**Claim.**" in body, item
        assert len(VERDICT.findall(body)) == 1, item
        assert TEST_REFERENCE.search(body), item


def test_every_test_named_in_the_errata_exists():
    references = TEST_REFERENCE.findall(ERRATA.read_text(encoding="utf-8"))
    assert len(references) >= 11
    sources: dict[str, str] = {}
    for path, name in references:
        file = ROOT / path
        assert file.is_file(), path
        source = sources.setdefault(path, file.read_text(encoding="utf-8"))
        assert re.search(rf"^(async )?def {name}\(", source, flags=re.MULTILINE), f"{path}::{name}"


def test_harness_source_points_to_the_shipped_errata():
    stale = [p for p in (ROOT / "harness").rglob("*.py") if "shared/ERRATA" in p.read_text(encoding="utf-8")]
    assert stale == []


# --- 2, 3. --help and --version ---------------------------------------------------------------


def test_top_level_help_is_for_users_and_names_the_commands(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "map user errors" not in out and "harness.runs.api" not in out
    for command in ("run", "view", "bench"):
        assert re.search(rf"^\s+{command}\s+\S", out, flags=re.MULTILINE), command
    for system in ("oscillator", "pendulum"):
        assert system in out
    assert "--version" in out


def test_version_prints_the_package_version(capsys):
    assert main(["--version"]) == 0
    captured = capsys.readouterr()
    assert captured.out == f"harness {__version__}\n"
    assert captured.err == ""
    assert __version__ == harness.__version__


# --- 4. bench: units and meanings -------------------------------------------------------------

FAKE_FIGURES = {
    "callback_over_native": 0.995,
    "python_callback_over_native": 0.27,
    "native_steps_per_s": 612345.0,
    "reference_speedup_vs_ida": 16.2,
    "reference_seconds": 0.0123,
    "ida_seconds": 0.199,
    "reference_x_error": 7.1e-15,
    "ida_x_error": 3.2e-9,
    "rerun_samples_per_s": 4.5e5,
    "check_speedup_2_over_1": 1.8,
}


def test_bench_table_gives_every_figure_a_value_unit_and_meaning():
    lines = bench.format_table(FAKE_FIGURES).splitlines()
    assert lines[0].split() == ["key", "value", "unit", "meaning"]
    assert len(lines) == 1 + len(FAKE_FIGURES)
    for line, (name, value) in zip(lines[1:], FAKE_FIGURES.items()):
        key, shown, unit, *meaning = line.split()
        unit_, meaning_ = bench.FIGURES[name]
        assert (key, float(shown), unit) == (name, pytest.approx(value, rel=1e-3), unit_)
        assert " ".join(meaning) == meaning_ and len(meaning_) > 10


def test_bench_json_keeps_the_flat_figures_and_adds_their_units():
    data = json.loads(bench.to_json(FAKE_FIGURES))
    assert {key: value for key, value in data.items() if key != "units"} == FAKE_FIGURES
    assert list(data) == [*FAKE_FIGURES, "units"]
    assert data["units"] == {name: bench.FIGURES[name][0] for name in FAKE_FIGURES}
    assert data["units"]["native_steps_per_s"] == "steps/s" and data["units"]["ida_seconds"] == "s"


def test_bench_refuses_a_figure_without_a_unit():
    with pytest.raises(ValueError, match="new_figure"):
        bench.format_table({**FAKE_FIGURES, "new_figure": 1.0})


def test_every_figure_measure_returns_is_documented(monkeypatch):
    """measure() with its timed parts faked: the keys it assembles are exactly FIGURES."""
    rates = {s.value: 100.0 + i for i, s in enumerate(bench.Stiffness)}
    solvers = {"reference_seconds": 0.5, "ida_seconds": 8.0, "reference_x_error": 1e-14, "ida_x_error": 1e-9}
    monkeypatch.setattr(bench, "step_rates", lambda: rates)
    monkeypatch.setattr(bench, "reference_versus_ida", lambda: solvers)
    monkeypatch.setattr(bench, "recording_throughput", lambda samples: 1e5)
    monkeypatch.setattr(bench, "parallel_ceiling", lambda: 1.9)
    monkeypatch.setattr(bench, "check_speedup", lambda ceiling: {"check_speedup_2_over_1": 1.8, "check_fixed_cost_seconds": 0.1})
    monkeypatch.setattr(bench, "user_law_ratio", lambda: 0.99)
    speedups = {
        "mujoco_batch_speedup_2_over_1": 1.8,
        "mujoco_batch_fixed_cost_seconds": 0.01,
        "reference_sweep_speedup_2_over_1": 1.85,
        "reference_sweep_fixed_cost_seconds": 0.02,
    }
    monkeypatch.setattr(bench, "sweep_speedups", lambda ceiling: dict(speedups))
    figures = bench.measure()
    assert list(figures) == list(bench.FIGURES)
    assert figures["reference_speedup_vs_ida"] == 16.0


def test_without_the_ida_extra_the_bench_skips_its_figures_with_the_install_hint(monkeypatch, capsys):
    import importlib.util

    real_find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "sksundae" else real_find_spec(name, *a))
    monkeypatch.setattr(bench, "reference_versus_ida", lambda: pytest.fail("IDA was run without its extra"))
    assert bench._ida_figures() == {}
    assert "pip install 'harness[ida]'" in capsys.readouterr().err


@pytest.mark.parametrize("as_json", [False, True])
def test_bench_command_prints_the_units(as_json, monkeypatch, capsys):
    monkeypatch.setattr(bench, "measure", lambda: dict(FAKE_FIGURES))
    assert main(["bench", *(["--json"] if as_json else [])]) == 0
    out = capsys.readouterr().out
    if as_json:
        assert json.loads(out)["units"]["rerun_samples_per_s"] == "samples/s"
    else:
        assert "samples/s" in out and "steps/s" in out and out.startswith("key")


# --- 5. negative numbers are values -----------------------------------------------------------


@pytest.mark.parametrize(
    ("system", "arguments", "message"),
    [
        ("oscillator", ["--mu", "-1e-4"], "mu must be in (0, 1)"),
        ("pendulum", ["--mu", "-1E-4"], "mu must be in (0, 1)"),
        ("oscillator", ["--dt", "-1e-3"], "dt must be in (0, "),
        ("oscillator", ["--periods", "-5"], "periods must be in [1, 10000]"),
        ("oscillator", ["--periods", "-2.5e1"], "periods must be in [1, 10000]"),
        ("oscillator", ["--set", "lam=-1"], "lam must be > 0"),
    ],
)
def test_negative_numbers_reach_the_range_check(system, arguments, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", system, *arguments, "--out", str(out)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"harness: error: {message}"), lines[0]
    # The command line names the flag that set the field, after the message.
    flag = arguments[0] if arguments[0] != "--set" else f"--set {arguments[1].split('=')[0]}"
    assert lines[0].endswith(f" ({flag})"), lines[0]
    value = float(arguments[1].split("=")[-1])
    message_ = lines[0].removesuffix(f" ({flag})")
    assert message_.endswith(f", got {value}") or message_.endswith(f", got {value:g}"), lines[0]
    assert "expected one argument" not in captured.err and "Traceback" not in captured.err
    assert captured.out == "" and not out.exists()


def test_a_negative_number_does_not_swallow_the_next_option(tmp_path, capsys):
    """The value after an option that takes none is still refused, in one line."""
    assert main(["run", "oscillator", "--json", "-1e-4", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip().splitlines() == ["harness: error: unrecognized arguments: -1e-4"]


# --- 6. Markdown tables -----------------------------------------------------------------------


@pytest.fixture(scope="module", params=[("fig2b", 2.5), ("fig6", 1.5)], ids=["fig2b", "fig6"])
def summary(request):
    name, periods = request.param
    return summarize(harness.run(name, periods=periods))


def _tables(text: str) -> list[list[list[str]]]:
    """Each table of ``text`` as rendered by a real Markdown parser: rows of cell contents."""
    tables, row = [], None
    for token in MarkdownIt("commonmark").enable("table").parse(text):
        if token.type == "table_open":
            tables.append([])
        elif token.type == "tr_open":
            row = []
            tables[-1].append(row)
        elif token.type == "inline" and row is not None:
            row.append("".join(child.content for child in token.children))
        elif token.type == "tr_close":
            row = None
    return tables


def test_markdown_table_cells_survive_a_markdown_parser(summary):
    assert any("|" in cell for row in summary.rows for cell in row)  # so the test can fail
    (table,) = _tables(markdown(summary))
    header = ["quantity", *summary.sources]
    assert table[0] == header
    assert len(table) == 1 + len(summary.rows)
    for rendered, row in zip(table[1:], summary.rows):
        assert len(rendered) == len(header)
        assert rendered == [cell.strip() for cell in row]


def test_text_table_is_not_escaped(summary):
    table = text_table(summary)
    assert "\\|" not in table and "max |z1 - ref| (run)" in table


def test_markdown_cell_escapes_every_pipe():
    assert markdown_cell("max |x - ref|") == "max \\|x - ref\\|"
    assert markdown_cell("6.3, n/a") == "6.3, n/a"


# --- 7. the layout: models/ at the top level, installed as harness.models ---------------------

PYPROJECT = read_toml(ROOT / "pyproject.toml")
MODELS = sorted(path.name for path in (ROOT / "models").glob("*.xml"))
#: What an installed harness prints about its models: each one's path, and that it compiles.
_PROBE = """
import json, mujoco, harness.models
from harness.solvers.mujoco.engine import model_path
names = {names!r}
print(json.dumps({{"package": harness.models.__file__,
                   "models": {{n: str(model_path(n)) for n in names}},
                   "bodies": {{n: mujoco.MjModel.from_xml_path(str(model_path(n))).nbody for n in names}}}}))
"""


def test_the_models_live_at_the_top_level_and_nowhere_else():
    assert MODELS == ["oscillator.xml", "oscillator_eliminated.xml", "pendulum.xml", "pendulum_eliminated.xml"]
    assert (ROOT / "models" / "__init__.py").is_file()
    assert not (ROOT / "harness" / "models").exists()  # no copy beside the code


def test_the_listed_packages_are_every_package_folder_of_the_tree():
    # packages are listed by hand (packages.find drops a mapped package): a new subpackage
    # missing from the list would be missing from the wheel.
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "harness").rglob("__init__.py")}
    assert set(PYPROJECT["tool"]["setuptools"]["packages"]) == found | {"harness.models"}
    assert PYPROJECT["tool"]["setuptools"]["package-dir"] == {"harness.models": "models"}


def test_every_model_loads_through_the_package_and_compiles():
    # Whatever the install, model_path finds the files through importlib.resources.
    for name in MODELS:
        path = model_path(name)
        assert path.read_bytes() == (ROOT / "models" / name).read_bytes(), name
        assert mujoco.MjModel.from_xml_path(str(path)).nbody >= 2, name


def _declared() -> set[str]:
    """The distribution names of the dependencies and of every extra, normalised."""
    requirements = [*PYPROJECT["project"]["dependencies"]]
    for extra in PYPROJECT["project"]["optional-dependencies"].values():
        requirements += extra
    names = {re.match(r"[A-Za-z0-9._-]+", requirement).group(0) for requirement in requirements}
    return {re.sub(r"[-_.]+", "-", name).lower() for name in names}


def test_every_distribution_harness_imports_is_declared():
    modules = set()
    for path in (ROOT / "harness").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                modules |= {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                modules.add(node.module.split(".")[0])
    modules -= set(sys.stdlib_module_names) | {"harness"}
    assert {"PIL", "pyarrow", "sksundae"} <= modules  # the ones once left to other packages
    distributions = importlib.metadata.packages_distributions()
    declared = _declared()
    # A module not installed here (tomli, on Python >= 3.11) must be declared by its own name.
    missing = {m for m in modules if not declared & {d.lower() for d in distributions.get(m, [m])}}
    assert missing == set()


def test_ida_is_an_extra_that_the_test_extra_includes():
    dependencies = {re.match(r"[\w-]+", r).group(0) for r in PYPROJECT["project"]["dependencies"]}
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert "scikit-sundae" not in dependencies and any(r.startswith("scikit-sundae") for r in extras["ida"])
    assert any(r.startswith("harness[") and "ida" in r for r in extras["test"])


def test_the_license_file_is_the_declared_apache_license():
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert PYPROJECT["project"]["license"] == {"text": "Apache-2.0"}
    assert "Apache License\n                           Version 2.0, January 2004" in text
    assert "END OF TERMS AND CONDITIONS" in text and "Copyright 2026 the harness authors" in text


@pytest.fixture(scope="module")
def source_copy(tmp_path_factory) -> Path:
    """The source tree without its venv, git data, build output and tests: what a user builds."""
    target = tmp_path_factory.mktemp("source") / "harness-src"
    ignored = shutil.ignore_patterns(".venv", ".git", "build", "dist", "*.egg-info", "__pycache__", "tests", "harness-out")
    shutil.copytree(ROOT, target, ignore=ignored)
    return target


def _install(source: Path, where: Path, *, editable: bool = False) -> tuple[Path, Path]:
    """A fresh venv at ``where`` that sees this venv's dependencies (a .pth line, which runs no
    .pth of ours, so not this venv's harness) with ``source`` installed by pip: its python and
    its site-packages."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(where)], check=True)
    python = where / "bin" / "python"
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True, text=True, check=True,
    ).stdout.strip()
    site = Path(site)
    Path(site, "_dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n", encoding="utf-8")
    # No build isolation: the test extra brings setuptools; no download.
    pip = [sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps", "--no-build-isolation"]
    result = subprocess.run([*pip, *(["-e"] if editable else []), str(source)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return python, site


def _probe(python: Path, cwd: Path) -> dict:
    """What the harness installed for ``python`` says of its models (run outside the source)."""
    result = subprocess.run(
        [str(python), "-c", _PROBE.format(names=MODELS)], capture_output=True, text=True, cwd=cwd
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def _assert_installed_from(probe: dict, folder: Path) -> None:
    assert Path(probe["package"]) == folder / "__init__.py"
    assert probe["models"] == {name: str(folder / name) for name in MODELS}
    # The bodies of each model (world included): 2-3 links for the chain and the pendulum.
    assert all(count >= 2 for count in probe["bodies"].values()), probe["bodies"]


@pytest.fixture(scope="module")
def wheel(source_copy, tmp_path_factory) -> Path:
    """The wheel pip builds from `source_copy` (what `pip install .` installs)."""
    dist = tmp_path_factory.mktemp("dist")
    result = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(dist), str(source_copy)],
        capture_output=True, text=True,
    )
    assert result.returncode == 0, result.stderr
    (built,) = dist.glob("harness-*.whl")
    return built


def test_a_built_wheel_ships_the_models_as_harness_models(wheel):
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
    assert {f"harness/models/{name}" for name in [*MODELS, "__init__.py"]} <= names
    assert {"harness/scenarios/fig2b.toml", "harness/errata.md"} <= names
    assert not any(name.startswith("models/") for name in names)  # no top-level package "models"
    assert any(name.endswith(".dist-info/licenses/LICENSE") or name.endswith(".dist-info/LICENSE") for name in names)


@pytest.mark.slow  # the install tests take 15-20 s each on 2 busy cores; the wheel's contents above are their fast twin
def test_an_installed_wheel_loads_the_models_from_site_packages(wheel, tmp_path):
    python, site = _install(wheel, tmp_path / "venv")
    _assert_installed_from(_probe(python, tmp_path), site / "harness" / "models")


@pytest.mark.slow  # as above; `pip install .` builds and installs that wheel
def test_plain_pip_install_of_the_tree_loads_the_models_from_site_packages(source_copy, tmp_path):
    python, site = _install(source_copy, tmp_path / "venv")
    _assert_installed_from(_probe(python, tmp_path), site / "harness" / "models")
    version = subprocess.run([str(tmp_path / "venv" / "bin" / "harness"), "--version"], capture_output=True, text=True)
    assert version.stdout == f"harness {__version__}\n", version.stderr


@pytest.mark.slow  # as above; test_every_model_loads_through_the_package_and_compiles is its fast twin
def test_an_editable_install_loads_the_models_from_the_top_level_folder(source_copy, tmp_path):
    python, _ = _install(source_copy, tmp_path / "venv", editable=True)
    _assert_installed_from(_probe(python, tmp_path), source_copy / "models")


def test_a_missing_ida_says_how_to_install_the_extra(monkeypatch):
    from harness.solvers.reference.ida import solve_oscillator_ida
    from harness.systems.oscillator.params import PRESETS

    monkeypatch.setitem(sys.modules, "sksundae.ida", None)  # what an environment without it imports
    with pytest.raises(ModuleNotFoundError, match=r"pip install 'harness\[ida\]'"):
        solve_oscillator_ida(PRESETS["fig2a"].params, x0=0.1, v0=0.0, t_eval=np.linspace(0.0, 1.0, 3))


def test_a_speedup_and_its_fixed_cost_are_read_against_the_ceiling():
    # 4 s on one worker, 2.5 s on two, on a machine whose ceiling is 2: the ideal share is 2 s,
    # so 0.5 s is fixed cost (start, transport, imbalance), and the speed-up 1.6.
    speedup, fixed_cost = bench._speedup({"one": 4.0, "two": 2.5}, "one", "two", ceiling=2.0)
    assert (speedup, fixed_cost) == (1.6, 0.5)
