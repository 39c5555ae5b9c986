"""The ``harness`` command: parse, call `harness.runs.api`, print, map user errors to one line and exit 2."""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import signal
import sys
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from harness.core.errors import HarnessInputError, OptionError
from harness.core.validation import available_cores
from harness.core.version import __version__
from harness.solvers.mujoco.options import Integrator, MujocoOptions
from harness.arguments import SYSTEM_ARGUMENTS, add_set

if TYPE_CHECKING:
    from harness.outputs.summaries.common import Summary
    from harness.runs.base import Prepared

EXIT_FAILURE = 1
EXIT_INPUT_ERROR = 2
EXIT_FAILED_TO_RUN = 3
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE
EXIT_INTERRUPTED = 128 + signal.SIGINT
EXIT_TERMINATED = 128 + signal.SIGTERM


class Terminated(BaseException):
    """SIGTERM, raised where the process is, so that every ``finally`` cleans up as for Ctrl-C."""

#: What ``harness --help`` tells a user (the module docstring above is for developers).
DESCRIPTION = """\
Check the closed-form asymptotic (multiple scales, MSM) solutions of oscillators on two cubic
springs in series against a reference integrator and MuJoCo, and record the comparison for
the rerun viewer."""


#: A negative number, also in scientific notation or as -inf/-nan (argparse's own pattern
#: misses "-1e-4" and then reads it as an unknown option).
NEGATIVE_NUMBER = re.compile(r"^-(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf|infinity|nan)$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line (no usage dump) and exits 2, and reads
    every negative number (``--mu -1e-4``) as a value: no option of ours looks like one."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message: str):
        # "argument --jobs/-j: must be ..." (our argument types' words) reads "--jobs must be ...".
        found = _TYPE_ERROR.match(message)
        if found:
            message = f"{found.group(1)} {found.group(2)}"
        sys.stderr.write(f"harness: error: {message}\n")
        raise SystemExit(EXIT_INPUT_ERROR)


#: argparse's words for a value our argument type refused: "argument FLAG[/ALIAS]: must ...".
_TYPE_ERROR = re.compile(r"^argument ([^\s/:]+)(?:/[^\s:]+)?: (must .*)$", re.DOTALL)


def _whole_number(text: str) -> int:
    """An int, also written as a float that is one (``1e7``)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not value.is_integer():
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}")
    return int(value)


def _number(text: str) -> float:
    """A real number (its range is checked where it is used, in the parameter's words)."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None


def _count(flag: str) -> Callable[[str], int]:
    """The type of a count of processes (``--jobs``, ``--workers``): a whole number >= 1,
    capped at the cores with a one-line note (more processes than cores only queue for them)."""

    def count(text: str) -> int:
        value = _whole_number(text)
        if value < 1:
            raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}")
        cores = available_cores()
        if value > cores:
            sys.stderr.write(f"harness: note: {flag} {value} is more than the {cores} cores; using {cores}\n")
            return cores
        return value

    return count


def _folder(text: str) -> Path:
    """An output folder; an empty name would silently mean the current folder."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"must not be empty (a folder; . for the current one), got {text!r}")
    return Path(text)


def _epilog() -> str:
    """The systems of ``harness run`` and their presets, under the top-level help."""
    from harness.systems.registry import SYSTEMS

    lines = []
    for name, arguments in SYSTEM_ARGUMENTS.items():
        system = SYSTEMS[name]
        presets = sorted(system.schema.presets)
        what = arguments.help.split(";")[0]
        lines.append(f"  {system.name:12s} {what} (preset{'s' if len(presets) > 1 else ''} {', '.join(presets)})")
    return (
        "systems of `harness run`:\n" + "\n".join(lines) + "\n\n"
        "`harness <command> --help` lists a command's options, `harness run <system> --help` a system's."
    )


#: The options a scenario run takes (`_scenario_parser`): the rest are the file's ``[run]`` keys.
SCENARIO_RUN_OPTIONS = ("--set", "--out", "--force", "--export", "--json", "--allow-user-laws")


def _presets() -> list[str]:
    from harness.core.toml import shipped_scenarios

    return list(shipped_scenarios())


def _run_description() -> str:
    """``harness run --help``: its two forms, a system with options or scenario files."""
    return (
        "Solve a system three ways (reference, formula, MuJoCo), compare the sources and write a recording.\n\n"
        "harness run takes one of two forms:\n"
        f"  harness run SYSTEM [options]     a system ({', '.join(SYSTEM_ARGUMENTS)}) with its options, e.g.\n"
        "                                   harness run oscillator --preset fig2b --periods 3\n"
        "                                   (harness run SYSTEM --help lists them)\n"
        "  harness run SCENARIO... [opts]   presets or TOML scenario files (.toml), or folders of them:\n"
        "                                   the run's options are the file's [run] keys (periods, mu, ...);\n"
        f"                                   this form takes {', '.join(SCENARIO_RUN_OPTIONS)}\n"
        "                                   (harness run fig2b --help)\n"
        f"presets: {', '.join(_presets())}"
    )


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="harness", description=DESCRIPTION, epilog=_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--version", action="version", version=f"harness {__version__}", help="print the version and exit")
    commands = parser.add_subparsers(
        dest="command", required=True, parser_class=_Parser, title="commands", metavar="{validate,run,view,baseline,check,advise,bench}"
    )

    validate = commands.add_parser(
        "validate", help="reproduce the paper and map its formulas' validity: report.md, report.json, figures, recordings"
    )
    validate.add_argument("--out", type=_folder, default=Path("harness-report"), help="report folder (default ./harness-report)")
    validate.add_argument("--quick", action="store_true", help="every section at lower resolution (under a minute)")
    validate.add_argument(
        "--jobs", type=_count("--jobs"), default=2, help="worker processes and MuJoCo threads (default 2, at most the cores)"
    )
    validate.add_argument(
        "--no-snapshots", dest="snapshots", action="store_false", help="skip the viewer snapshots (about 20 s each)"
    )

    run = commands.add_parser(
        "run",
        help="solve a system three ways, compare, record",
        usage="harness run SYSTEM [options]\n       harness run SCENARIO... [options]",
        description=_run_description(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    systems = run.add_subparsers(dest="system", required=True, parser_class=_Parser)
    for name, arguments in SYSTEM_ARGUMENTS.items():
        parser_ = systems.add_parser(name, help=arguments.help, description=arguments.help)
        arguments.add_arguments(parser_)
        parser_.add_argument("--mu", type=_number, default=1e-4, help="junction mass / body mass (default 1e-4)")
        parser_.add_argument("--periods", type=_number, default=10.0, help="run length in periods (default 10)")
        parser_.add_argument(
            "--integrator",
            choices=[i.value for i in Integrator],
            default=Integrator.RK4.value,
            help="rk4 (default), euler or implicitfast. MuJoCo's implicit integrators leave the callback's "
            "spring forces out of their Jacobian, so euler and implicitfast give identical results here, and "
            "their x error is timestep error (first order in h: reduce --dt), not the junction-mass error",
        )
        parser_.add_argument("--dt", type=_number, default=None, help="MuJoCo step in tau units (default 1/omega_j,max)")
        parser_.add_argument(
            "--max-steps",
            dest="max_steps",
            type=_whole_number,
            default=MujocoOptions.max_steps,
            help=f"refuse a run estimated above this many MuJoCo steps (default {MujocoOptions.max_steps}, or 1e7)",
        )
        parser_.add_argument("--out", type=_folder, default=Path("harness-out"), help="output directory (default ./harness-out)")
        parser_.add_argument(
            "--name",
            default=None,
            help="output name (default: the preset's, plus a hash of the case where it differs from the preset)",
        )
        parser_.add_argument("--force", action="store_true", help="let --name replace the output of a different case")
        parser_.add_argument(
            "--export",
            action="append",
            default=[],
            choices=["csv", "npz"],
            help="also write each source's signals and errors on the recording's grid (repeatable)",
        )
        parser_.add_argument(
            "--compare-with",
            dest="compare_with",
            type=Path,
            default=None,
            metavar="FILE",
            help="also compare a trajectory file (CSV with a header, or NPZ) as the source 'data': columns tau "
            "and signals in the system's units, or t_s [s] and <length>_m [m] (phi in rad)",
        )
        parser_.add_argument("--json", action="store_true", help="JSON summary on stdout, table on stderr")

    view = commands.add_parser("view", help="open a recording in the rerun viewer")
    view.add_argument("recording", type=Path)
    view.add_argument("--web", action="store_true", help="serve the web viewer on 127.0.0.1")
    view.add_argument("--port", type=_whole_number, default=9090, help="web viewer HTTP port (default 9090)")

    baseline = commands.add_parser("baseline", help="write one golden file per scenario")
    baseline.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="a preset, a .toml file or a folder of them")
    baseline.add_argument("--out", type=_folder, required=True, help="folder of the golden files")
    baseline.add_argument("--workers", type=_count("--workers"), default=None, help="processes (default: every core; more than the cores are capped at them)")
    baseline.add_argument("--allow-user-laws", action="store_true", help="let scenario files' user laws be imported (they run code)")

    check = commands.add_parser("check", help="re-run scenarios and compare them with their golden files")
    check.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="a preset, a .toml file or a folder of them")
    check.add_argument("--baselines", type=Path, required=True, help="folder of the golden files")
    add_set(check, "override a parameter of every scenario that knows it, as a model change would")
    check.add_argument("--out", type=_folder, default=Path("harness-out"), help="where a failure's .check.rrd goes")
    check.add_argument("--workers", type=_count("--workers"), default=None, help="processes (default: every core; more than the cores are capped at them)")
    check.add_argument("--allow-user-laws", action="store_true", help="let scenario files' user laws be imported (they run code)")
    check.add_argument("--json", action="store_true", help="the report as JSON")

    advise = commands.add_parser(
        "advise", help="the mu and timestep MuJoCo needs for a given x error, with the cost in steps"
    )
    advise.add_argument("scenario", nargs="?", default="fig2b", metavar="SCENARIO",
                        help="a preset or a .toml scenario file (default fig2b)")
    advise.add_argument("--target", type=_number, required=True,
                        help="max error over the run, relative to the amplitude, in (0, 1)")
    advise.add_argument("--check", action="store_true",
                        help="run MuJoCo with the advice and report the measured error (exit 1 if it misses the target)")
    advise.add_argument("--max-steps", dest="max_steps", type=_whole_number, default=None,
                        help="the most MuJoCo steps a run of the advice may take (default: the scenario's, or 1e7)")
    advise.add_argument("--allow-user-laws", action="store_true", help="let the scenario file's user laws be imported (they run code)")

    bench = commands.add_parser("bench", help="measure speed ratios side by side, each with its unit")
    bench.add_argument("--json", action="store_true", help="the figures as JSON, with their units under \"units\"")
    return parser


def _check_output_directory(out: Path) -> None:
    """Refuse an --out that cannot be written, before any work and without creating anything."""
    from harness.outputs.files import require_writable_directory

    require_writable_directory(out, name="--out")


def _output_paths(out: Path, name: str, exports) -> list[Path]:
    """The recording and the export files a run named ``name`` writes into ``out``."""
    from harness.outputs.export import export_paths
    from harness.outputs.summaries.common import STANDARD_SOURCES

    sources = (*STANDARD_SOURCES, "data")
    return [out / f"{name}.rrd", *(p for fmt in exports for p in export_paths(out, name, sources, fmt))]


def _check_output_files(paths: list[Path]) -> None:
    for path in paths:
        if path.is_dir():
            raise OptionError(f"--out must not hold a directory where an output goes, got {str(path)!r} (a directory)")


def _check_name_is_free(path: Path, case_hash: str, *, force: bool) -> None:
    """Refuse to let --name replace the output of a different case, unless --force."""
    if force or not path.exists():
        return
    from harness.core.errors import RecordingError
    from harness.outputs.recording import read_recording

    try:
        held = read_recording(path).case_hash
    except RecordingError:
        held = None
    if held != case_hash:
        raise OptionError(
            f"--name must not name the output of a different case, got {path.stem!r} ({str(path)!r} holds "
            f"{'another case' if held else 'no harness case'}); choose another --name or pass --force"
        )


#: A stage of the run's progress appears only after this many seconds: short runs stay quiet.
PROGRESS_DELAY = 2.0
#: How often a stage without steps (comparing, recording) redraws its elapsed time.
PROGRESS_TICK = 0.5


class _RunProgress:
    """A run's stages on stderr, each its own line, shown on a terminal only and once the stage
    has lasted `PROGRESS_DELAY`: MuJoCo's steps (a bar that ends at 100 %), then comparing the
    sources, then writing the recording and exports (each with its elapsed time).

    `steps` is `harness.runs.api.execute`'s progress callback; `stage` starts the next stage.
    """

    def __init__(self, *, file=None, delay: float = PROGRESS_DELAY) -> None:
        self._file = file if file is not None else sys.stderr
        self._delay = delay
        self._disabled = not self._file.isatty()
        self._bar = None
        self._stop = None
        self._ticker = None

    def steps(self, done: int, total: int) -> None:
        from tqdm import tqdm

        if self._bar is None:
            self._bar = tqdm(
                total=total, desc="MuJoCo", unit="step", file=self._file, delay=self._delay, disable=self._disabled
            )
        elif self._stop is not None:  # already past MuJoCo
            return
        self._bar.total = total
        self._bar.update(done - self._bar.n)
        if done >= total:  # MuJoCo's last report: the comparison follows
            self.stage("comparing")

    def stage(self, name: str) -> None:
        """End the stage shown and start ``name``, drawn with its elapsed time."""
        import threading

        from tqdm import tqdm

        self.close()
        self._bar = tqdm(
            total=None, desc=name, bar_format="{desc}: {elapsed}", file=self._file, delay=self._delay, disable=self._disabled
        )
        stop = self._stop = threading.Event()
        bar = self._bar

        def tick() -> None:  # a stage without steps has no updates of its own to redraw it
            while not stop.wait(PROGRESS_TICK):
                bar.update(0)

        self._ticker = threading.Thread(target=tick, name=f"progress {name}", daemon=True)
        self._ticker.start()

    def close(self) -> None:
        if self._stop is not None:
            self._stop.set()
            self._ticker.join()
        if self._bar is not None:
            self._bar.close()
        self._bar = self._stop = self._ticker = None


class _ScenarioParser(_Parser):
    """The parser of ``harness run SCENARIO...``: an option it does not take is named, with the
    options it does take and where the others go (the scenario file's ``[run]`` keys)."""

    def parse_args(self, args=None, namespace=None):
        parsed, unknown = self.parse_known_args(args, namespace)
        if unknown:
            flags = [word for word in unknown if word.startswith("-")]
            given = flags[0] if flags else unknown[0]
            from harness.systems.registry import SYSTEMS

            systems = {preset: system.name for system in SYSTEMS.values() for preset in system.schema.presets}
            first = parsed.scenarios[0]
            command = f"harness run {systems.get(first, 'SYSTEM')} --preset {first if first in systems else 'PRESET'}"
            self.error(
                f"a scenario run (harness run SCENARIO...) takes only {', '.join(SCENARIO_RUN_OPTIONS)}, got {given!r}; "
                f"write the run's options in the file's [run] table, or run a system with its options: "
                f"{command} {' '.join(unknown)}"
            )
        return parsed


def _scenario_parser() -> argparse.ArgumentParser:
    parser = _ScenarioParser(
        prog="harness run",
        usage="harness run SCENARIO... [options]",
        description="Run scenarios: preset names (" + ", ".join(_presets()) + "), scenario files (.toml) or folders "
        "of them. The run's options (periods, mu, ...) are the file's [run] keys; a system with its options is "
        "harness run SYSTEM [options] (harness run --help).",
    )
    parser.add_argument("scenarios", nargs="+", metavar="SCENARIO")
    add_set(parser, "override a parameter or the initial state of every scenario, as for harness run <system>")
    parser.add_argument("--out", type=_folder, default=Path("harness-out"), help="output directory (default ./harness-out)")
    parser.add_argument("--force", action="store_true", help="replace the output of a different case of the same name")
    parser.add_argument("--export", action="append", default=[], choices=["csv", "npz"], help="as for harness run <system>")
    parser.add_argument(
        "--json", action="store_true", help="JSON on stdout (the summary, or a list of them for several), tables on stderr"
    )
    parser.add_argument(
        "--allow-user-laws",
        dest="allow_user_laws",
        action="store_true",
        help="let a scenario file's user laws (force = \"module:function\") be imported: they run code",
    )
    return parser


def _scenario_overrides(scenarios, assignments: list[str]) -> list[dict[str, float]]:
    """Each scenario's --set values: a name applies to every scenario that knows it; a name
    that none knows is refused."""
    from harness.core.schema import parse_assignments
    from harness.runs.registry import RUNNERS

    schemas = [RUNNERS[s.system].system.schema for s in scenarios]
    for item in assignments:
        if not any(item.partition("=")[0].strip() in schema.names for schema in schemas):
            raise OptionError(f"--set names must be known to some scenario, got {item!r}")
    return [parse_assignments([a for a in assignments if a.partition("=")[0].strip() in s.names], s) for s in schemas]


def _check_scenario_targets(targets: list[str]) -> None:
    """Refuse a word that is neither a system, a preset nor a path, naming all three kinds."""
    presets = _presets()
    for target in targets:
        if target not in presets and not target.endswith(".toml") and not Path(target).exists():
            raise OptionError(
                f"harness run takes a system ({', '.join(SYSTEM_ARGUMENTS)}: harness run SYSTEM --help), a preset "
                f"({', '.join(presets)}), a .toml scenario file or a folder of them, got {target!r}"
            )


def _run_scenarios(args: argparse.Namespace) -> int:
    from harness.runs.api import case_hash
    from harness.runs.scenario import require_distinct_names, resolve_scenarios

    _check_scenario_targets(args.scenarios)
    scenarios = resolve_scenarios(args.scenarios, allow_user_laws=args.allow_user_laws)
    _check_output_directory(args.out)
    from harness.outputs.export import ExportFormat

    exports = [ExportFormat(value) for value in dict.fromkeys(args.export)]
    require_distinct_names(scenarios)
    prepared_runs = []
    for scenario, extra in zip(scenarios, _scenario_overrides(scenarios, args.assignments)):
        # every scenario is validated before any is computed
        prepared = scenario.prepare(extra)
        paths = _output_paths(args.out, scenario.name, exports)
        _check_output_files(paths)
        _check_name_is_free(paths[0], case_hash(prepared), force=args.force)
        prepared_runs.append((scenario, prepared, paths[0]))
    from harness.outputs.summaries.common import to_json

    summaries = [_execute_and_write(prepared, args, name=s.name, path=path) for s, prepared, path in prepared_runs]
    if args.json:
        print(to_json(summaries[0]) if len(summaries) == 1 else json.dumps([s.data for s in summaries], indent=2, allow_nan=False))
    sys.stdout.flush()
    return 0


def _scenario_bar(total: int, label: str):
    """A tqdm bar on stderr over ``total`` scenarios, shown only on a terminal and after 2 s."""
    from tqdm import tqdm

    return tqdm(total=total, desc=label, unit="scenario", file=sys.stderr, delay=2.0, leave=False,
                disable=not sys.stderr.isatty())


def _baseline(args: argparse.Namespace) -> int:
    """Each scenario's golden file; a scenario that fails to run is named and the others are
    still written (exit 3, the worst outcome)."""
    from harness.regression.baseline import baseline_of, baseline_path, inconsistency, write_baseline
    from harness.regression.check import failure_line, require_workers, run_all
    from harness.runs.scenario import require_distinct_names
    from harness.runs.scenario import resolve_scenarios

    workers = require_workers(args.workers)
    scenarios = resolve_scenarios(args.scenarios, allow_user_laws=args.allow_user_laws)
    require_distinct_names(scenarios)
    _check_output_directory(args.out)
    prepared = [scenario.prepare() for scenario in scenarios]
    with _scenario_bar(len(prepared), "baseline") as bar:
        outcomes = run_all(prepared, workers=min(workers, len(prepared)), progress=bar.update)
    status = 0
    for scenario, outcome in zip(scenarios, outcomes):
        if isinstance(outcome, BaseException):
            _one_line(f"error: {scenario.source} failed to run: {failure_line(outcome)}")
            status = EXIT_FAILED_TO_RUN
            continue
        baseline = baseline_of(outcome, scenario, outcome.signals)
        problem = inconsistency(baseline)
        if problem is not None:  # e.g. a diverged engine: no new run could ever pass it
            _one_line(f"error: {scenario.source}: no baseline written: {problem}")
            status = EXIT_FAILED_TO_RUN
            continue
        path = baseline_path(args.out, scenario)
        try:
            args.out.mkdir(parents=True, exist_ok=True)
            write_baseline(path, baseline)
        except OSError as error:
            _one_line(f"error: cannot write {path}: {error.strerror or error}")
            status = EXIT_FAILED_TO_RUN
            continue
        print(f"baseline: {path}", flush=True)
    return status


def _check(args: argparse.Namespace) -> int:
    """The report on stdout, whatever happened to each scenario; the worst outcome's status."""
    from harness.regression.check import (
        CheckStatus,
        check_scenarios,
        exit_status,
        load_baselines,
        record_regression,
        report_lines,
        require_workers,
        to_json,
    )
    from harness.runs.scenario import require_distinct_names, resolve_scenarios

    workers = require_workers(args.workers)
    scenarios = resolve_scenarios(args.scenarios, allow_user_laws=args.allow_user_laws)
    require_distinct_names(scenarios)
    overrides = _scenario_overrides(scenarios, args.assignments)
    baselines = load_baselines(scenarios, args.baselines)
    prepared = [scenario.prepare(extra) for scenario, extra in zip(scenarios, overrides)]
    _check_output_directory(args.out)
    with _scenario_bar(len(prepared), "check") as bar:
        results = check_scenarios(scenarios, prepared, baselines, workers=workers, progress=bar.update)
    checks = [
        record_regression(scenario, baseline, check, run, args.out)
        if run is not None and check.status is CheckStatus.REGRESSED
        else check
        for scenario, baseline, (check, run) in zip(scenarios, baselines, results)
    ]
    if args.json:
        print(json.dumps(to_json(checks), indent=2, allow_nan=False))
    else:
        print("\n".join(report_lines(checks)))
    sys.stdout.flush()
    return exit_status(checks)


def _execute_and_write(prepared: Prepared, args: argparse.Namespace, *, name: str, path: Path) -> Summary:
    """Run, write the outputs and print the table (on stderr under --json); return the summary."""
    from harness.outputs.export import ExportFormat
    from harness.outputs.registry import write_outputs
    from harness.outputs.summaries.common import text_table
    from harness.runs.api import case_hash, execute

    progress = _RunProgress()
    try:
        run = execute(prepared, progress=progress.steps)
        progress.stage("recording")
        args.out.mkdir(parents=True, exist_ok=True)
        exports = [ExportFormat(value) for value in dict.fromkeys(args.export)]
        summary = write_outputs(run, path, title=name, case_hash=case_hash(prepared), exports=exports)
    finally:
        progress.close()
    print(text_table(summary), file=sys.stderr if args.json else sys.stdout)
    return summary


def _import_from_current_folder() -> None:
    """Let a ``module:function`` law given on the command line name a module in the current
    folder, as ``python -m`` would find it (the ``harness`` script's own folder is on the path
    instead)."""
    here = os.getcwd()
    if here not in sys.path:
        sys.path.insert(0, here)


def _run(args: argparse.Namespace) -> int:
    from harness.outputs.export import ExportFormat
    from harness.runs.api import case_hash, output_name, prepare

    from harness.runs.scenario import OUTPUT_NAME

    if args.name is not None and not OUTPUT_NAME.match(args.name):
        raise OptionError(f"--name must be a plain file name (letters, digits, _ . + -), got {args.name!r}")
    choices = {name: getattr(args, name) for name in SYSTEM_ARGUMENTS[args.system].choices}
    target = args.preset or args.system
    if any(spring.partition(":")[0].strip() == "user" for spring in getattr(args, "springs", ())):
        _import_from_current_folder()
    prepared = prepare(
        target,
        overrides=args.assignments,
        periods=args.periods,
        mu=args.mu,
        integrator=args.integrator,
        dt=args.dt,
        max_steps=args.max_steps,
        compare_with=args.compare_with,
        springs=getattr(args, "springs", ()),
        **choices,
    )
    _check_output_directory(args.out)
    name = args.name or output_name(prepared)
    path = args.out / f"{name}.rrd"
    exports = [ExportFormat(value) for value in dict.fromkeys(args.export)]
    _check_output_files(_output_paths(args.out, name, exports))
    identity = case_hash(prepared)
    if args.name is not None:
        _check_name_is_free(path, identity, force=args.force)
    from harness.outputs.summaries.common import to_json

    summary = _execute_and_write(prepared, args, name=name, path=path)
    if args.json:
        print(to_json(summary))
    sys.stdout.flush()
    return 0


def _validate(args: argparse.Namespace) -> int:
    from harness.report.validate import validate

    _check_output_directory(args.out)
    report = validate(args.out, quick=args.quick, jobs=args.jobs, snapshots=args.snapshots)
    missed = [goal for goal in report.goals if not goal.met]
    print(f"{report.out / 'report.md'}: {len(report.sections)} sections, {len(report.goals) - len(missed)} of "
          f"{len(report.goals)} goals met; {report.snapshot_note}")
    for goal in missed:
        print(f"  goal missed: {goal.name}: {goal.value:.3g} > {goal.target:.3g}")
    return 0


def _advise(args: argparse.Namespace) -> int:
    from harness.runs.scenario import prepare_scenario
    from harness.studies import advise as advising

    target = advising.require_target(args.target)
    prepared = prepare_scenario(args.scenario, allow_user_laws=args.allow_user_laws)
    advice = advising.require_reachable(advising.advise(prepared, target=target, max_steps=args.max_steps))
    if args.check:
        advising.require_within_max_steps(advice)  # before printing: a refused check prints nothing
    print("\n".join(advising.advise_lines(advice)), flush=True)
    if not args.check:
        return 0
    check = advising.check_advice(advice)
    print("\n".join(advising.check_lines(check)))
    return 0 if check.met else EXIT_FAILURE


def _view(args: argparse.Namespace) -> int:
    from harness.outputs.viewer import view

    return view(args.recording, web=args.web, port=args.port)


def _bench(args: argparse.Namespace) -> int:
    from harness.bench import main as bench_main

    return bench_main(as_json=args.json)


def _one_line(message: str) -> None:
    sys.stderr.write(f"harness: {message}\n")


#: The command-line flag of each option field an error may name (`HarnessInputError.field`);
#: a parameter of a system's case is given with ``--set NAME=VALUE``.
FLAGS: dict[str, str] = {
    "preset": "--preset",
    "overrides": "--set",
    "parameters": "--set",
    "initial": "--set",
    "mu": "--mu",
    "periods": "--periods",
    "integrator": "--integrator",
    "dt": "--dt",
    "max_steps": "--max-steps",
    "out": "--out",
    "name": "--name",
    "springs": "--spring",
    "msm_order": "--msm-order",
    "variant": "--variant",
    "compare_with": "--compare-with",
    "jobs": "--jobs",
    "workers": "--workers",
    "baselines": "--baselines",
    "target": "--target",
    "port": "--port",
}

#: The status of a bug or of a file that cannot be written: for the commands whose status 1 means
#: "a regression" or "a missed target", a failure to complete must not read as one.
FAILED_TO_COMPLETE: dict[str, int] = {"check": EXIT_FAILED_TO_RUN, "baseline": EXIT_FAILED_TO_RUN, "advise": EXIT_FAILED_TO_RUN}


def _flag_of(field: str | None) -> str | None:
    """The flag a user typed for ``field``: an option's own, or ``--set NAME`` for a case parameter."""
    if field is None:
        return None
    if field in FLAGS:
        return FLAGS[field]
    from harness.systems.registry import SYSTEMS

    if any(field in system.schema.names for system in SYSTEMS.values()):
        return f"--set {field}"
    return None


def _input_error_line(error: HarnessInputError) -> str:
    """The error in the command line's words: the flag that set the field, where one did."""
    from harness.core.errors import PluginError, ScenarioError

    message = str(error)
    # A scenario file's key, or the environment's HARNESS_PLUGINS (whose systems may not load): no flag.
    flag = None if isinstance(error, (ScenarioError, PluginError)) else _flag_of(error.field)
    if flag is None or flag in message:
        return f"error: {message}"
    return f"error: {message} ({flag})"


class _Signals:
    """SIGINT and SIGTERM as they arrived, even where their exception was swallowed or turned
    into another one on the way up (an import whose module initialisation was interrupted
    fails with ``ImportError: initialization failed``)."""

    status: int | None = None

    @classmethod
    def raise_terminated(cls, signum, frame):
        cls.status = EXIT_TERMINATED
        raise Terminated

    @classmethod
    def raise_interrupted(cls, signum, frame):
        cls.status = EXIT_INTERRUPTED
        raise KeyboardInterrupt

    @classmethod
    def install(cls) -> list[tuple[int, object]]:
        """Our handlers, on the main thread only; the previous ones to put back."""
        cls.status = None
        previous = []
        try:
            previous.append((signal.SIGTERM, signal.signal(signal.SIGTERM, cls.raise_terminated)))
            if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
                previous.append((signal.SIGINT, signal.signal(signal.SIGINT, cls.raise_interrupted)))
        except ValueError:  # not the main thread: leave the process's handlers alone
            pass
        return previous


def _interruption(error: BaseException) -> int | None:
    """The exit status of a signal behind ``error``, or None where no signal came."""
    seen: set[int] = set()
    cause: BaseException | None = error
    while cause is not None and id(cause) not in seen:
        seen.add(id(cause))
        if isinstance(cause, KeyboardInterrupt):
            return EXIT_INTERRUPTED
        if isinstance(cause, Terminated):
            return EXIT_TERMINATED
        cause = cause.__cause__ or cause.__context__
    return _Signals.status


def main(argv: list[str] | None = None) -> int:
    """Run the command; every failure is an exit status, and every input error one line on stderr.

    0 success; 1 for ``run`` and ``validate`` a bug or a file that cannot be written, for
    ``check`` a regression and for ``advise --check`` a missed target; 2 bad input, refused
    before computing wherever it can be known then (for ``check`` also a missing, corrupt or
    stale baseline); 3 (``check``, ``baseline``, ``advise``) a bug, a scenario that could not
    complete or a file that cannot be written; 130 SIGINT; 143 SIGTERM; 141 a closed stdout,
    quietly. A bug prints its traceback.
    """
    previous = _Signals.install()
    try:
        return _dispatch(argv)
    finally:
        for signum, handler in previous:
            signal.signal(signum, handler)


def _is_scenario_run(argv: list[str]) -> bool:
    """``harness run SCENARIO ...``: a preset name, a .toml file or a folder, not a system."""
    return len(argv) > 1 and argv[0] == "run" and argv[1] not in SYSTEM_ARGUMENTS and not argv[1].startswith("-")


def _parse(argv: list[str]) -> argparse.Namespace:
    if _is_scenario_run(argv):
        args = _scenario_parser().parse_args(argv[1:])
        args.command = "run-scenarios"
        return args
    return _parser().parse_args(argv)


COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "run": _run,
    "run-scenarios": _run_scenarios,
    "baseline": _baseline,
    "check": _check,
    "validate": _validate,
    "advise": _advise,
    "view": _view,
    "bench": _bench,
}


def _dispatch(argv: list[str] | None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    command = argv[0] if argv else None
    try:
        try:
            args = _parse(argv)
        except SystemExit as exit_:  # usage errors (already reported in one line) and --help
            return int(exit_.code or 0)
        return COMMANDS[args.command](args)
    except HarnessInputError as error:
        _one_line(_input_error_line(error))
        return EXIT_INPUT_ERROR
    except BrokenPipeError:
        # The reader went away: say nothing more, and let no later flush fail at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return EXIT_BROKEN_PIPE
    except BaseException as error:  # noqa: BLE001 - every way out gets its status
        status = _interruption(error)
        if status is not None:
            _one_line("interrupted" if status == EXIT_INTERRUPTED else "terminated")
            return status
        if isinstance(error, SystemExit):
            raise
        failed = FAILED_TO_COMPLETE.get(command, EXIT_FAILURE)
        if isinstance(error, OSError):
            where = f" {error.filename}" if error.filename else ""
            _one_line(f"error: cannot write{where}: {error.strerror or error}")
            return failed
        if not isinstance(error, Exception):
            raise
        # A bug: its traceback, for the report, then the one line every failure ends with.
        traceback.print_exc(file=sys.stderr)
        _one_line(f"error: internal error (a bug in harness, please report it): {type(error).__name__}")
        return failed


if __name__ == "__main__":
    raise SystemExit(main())
