"""The ``harness`` command: parse, call, print, map user errors to one line and exit 2."""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from harness.errors import HarnessInputError, OptionError
from harness.msm import MsmOrder
from harness.params import PRESETS
from harness.mujoco_options import Integrator, MujocoOptions

EXIT_INPUT_ERROR = 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error in one line (no usage dump) and exits 2."""

    def error(self, message: str):
        sys.stderr.write(f"harness: error: {message}\n")
        raise SystemExit(EXIT_INPUT_ERROR)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="harness", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = commands.add_parser("run", help="solve a system three ways, compare, record")
    run.add_argument("system", choices=["oscillator"])
    run.add_argument("--preset", choices=sorted(PRESETS), help="paper case (default fig2b)")
    run.add_argument(
        "--set",
        dest="assignments",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="lam, alpha1, alpha2, l1_fraction, b0, psi0, z0, v0; or physical m, k1, k2, Lambda1, "
        "Lambda2, L10, L20, Z0, V0 (SI)",
    )
    run.add_argument("--mu", type=float, default=1e-4, help="junction mass / body mass (default 1e-4)")
    run.add_argument("--periods", type=float, default=10.0, help="run length in exact periods (default 10)")
    run.add_argument("--integrator", choices=[i.value for i in Integrator], default=Integrator.RK4.value)
    run.add_argument("--dt", type=float, default=None, help="MuJoCo step in tau units (default 1/omega_j,max)")
    run.add_argument("--msm-order", choices=[o.value for o in MsmOrder], default=MsmOrder.SECOND.value)
    run.add_argument("--out", type=Path, default=Path("harness-out"), help="output directory (default ./harness-out)")
    run.add_argument("--json", action="store_true", help="JSON summary on stdout, table on stderr")

    view = commands.add_parser("view", help="open a recording in the rerun viewer")
    view.add_argument("recording", type=Path)
    view.add_argument("--web", action="store_true", help="serve the web viewer on 127.0.0.1")
    view.add_argument("--port", type=int, default=9090, help="web viewer HTTP port (default 9090)")

    bench = commands.add_parser("bench", help="measure speed ratios side by side")
    bench.add_argument("--json", action="store_true")
    return parser


def _check_output_directory(out: Path) -> None:
    """Refuse an --out that cannot be written, before any work and without creating anything."""
    existing = out
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise OptionError(f"--out must be a writable directory, got {str(out)!r} ({str(existing)!r} is a file)")
    # Probe by writing (os.access says yes to root even on read-only file systems).
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as error:
        raise OptionError(
            f"--out must be a writable directory, got {str(out)!r} ({str(existing)!r}: {error.strerror})"
        ) from None


def _run(args: argparse.Namespace) -> int:
    from harness.oscillator import RunOptions, execute, prepare
    from harness.scenario import build_case, parse_assignments

    scaled = build_case(args.preset, parse_assignments(args.assignments))
    options = RunOptions(
        periods=args.periods,
        msm_order=MsmOrder(args.msm_order),
        mujoco=MujocoOptions(mu=args.mu, integrator=Integrator(args.integrator), dt=args.dt),
    )
    prepared = prepare(scaled, options)
    _check_output_directory(args.out)

    from harness.recording import write_oscillator_recording
    from harness.summary import summary_dict, text_table, to_json

    run = execute(prepared)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"{scaled.case.name}.rrd"
    write_oscillator_recording(path, run)
    summary = summary_dict(run, recording=str(path))
    if args.json:
        print(text_table(summary), file=sys.stderr)
        print(to_json(summary))
    else:
        print(text_table(summary))
    return 0


def _view(args: argparse.Namespace) -> int:
    from harness.viewer import view

    return view(args.recording, web=args.web, port=args.port)


def _bench(args: argparse.Namespace) -> int:
    from harness.bench import main as bench_main

    return bench_main(as_json=args.json)


def main(argv: list[str] | None = None) -> int:
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exit_:  # usage errors (already reported in one line) and --help
        return int(exit_.code or 0)
    try:
        return {"run": _run, "view": _view, "bench": _bench}[args.command](args)
    except HarnessInputError as error:
        sys.stderr.write(f"harness: error: {error}\n")
        return EXIT_INPUT_ERROR


if __name__ == "__main__":
    raise SystemExit(main())
