"""``harness bench``: speed ratios measured side by side in one run.

The machines are noisy (2 shared cores), so every figure is a ratio of runs interleaved in
the same process, each side timed several times and the median taken.
"""

from __future__ import annotations

import concurrent.futures
import importlib.util
import json
import math
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import numba
import numpy as np

from harness.core.trajectory import Trajectory
from harness.solvers.msm import oscillator as msm
from harness.solvers.mujoco.options import MujocoOptions, Stiffness
from harness.solvers.reference.oscillator import solve_reference
from harness.systems.oscillator import exact
from harness.systems.oscillator.params import PRESETS
from harness.systems.oscillator.system import OSCILLATOR

ROUNDS = 5

#: Every figure `measure` returns: (unit, meaning), in the order printed. Ratios have the unit
#: "ratio"; seconds and rates are wall clock; errors are dimensionless (unit L = L10 + L20).
FIGURES: dict[str, tuple[str, str]] = {
    "callback_over_native": (
        "ratio",
        "MuJoCo steps/s with the numba cfunc spring callback over native polynomial stiffness (Fig. 2(a))",
    ),
    "python_callback_over_native": ("ratio", "the same spring law as a Python callback, steps/s over native"),
    "user_law_callback_over_cubic": (
        "ratio",
        "MuJoCo steps/s with Fig. 2(a)'s springs as user laws (sympy expressions, numba) in the native callback "
        "over the built-in cubic",
    ),
    "native_steps_per_s": ("steps/s", "MuJoCo steps per wall-clock second, native polynomial stiffness, Fig. 2(a)"),
    "reference_speedup_vs_ida": ("ratio", "IDA wall time over the reference's, 10 periods of Fig. 2(a) (a lower bound)"),
    "reference_seconds": ("s", "wall time of the reference (DOP853), 10 periods of Fig. 2(a), 2001 points"),
    "ida_seconds": ("s", "wall time of SUNDIALS IDA at rtol 1e-11 on the same run"),
    "reference_x_error": ("L", "max |x - truth| of the reference (truth: the reference at rtol 1e-13)"),
    "ida_x_error": ("L", "max |x - truth| of IDA at rtol 1e-11"),
    "rerun_samples_per_s": ("samples/s", "time samples (15 scalars + 3D scene) written to a recording per second"),
    "parallel_ceiling_2_over_1": (
        "ratio",
        "what this machine gives 2 workers at best: two equal CPU-bound loops that share nothing (numba, no GIL), "
        "one after the other over side by side on 2 threads",
    ),
    "check_speedup_2_over_1": ("ratio", "harness check of 6 scenarios: wall time on 1 worker over 2 workers"),
    "check_fixed_cost_seconds": (
        "s",
        "the check on 2 workers minus its ideal share (1-worker time / ceiling): starting the workers, "
        "returning the runs (pickled, ~21 MB) and the uneven last scenario",
    ),
    "mujoco_batch_speedup_2_over_1": (
        "ratio",
        "a MuJoCo batch (4 runs of Fig. 2(a), 10 periods, mu = 1e-4; rollout and finish) on 1 thread over 2 threads",
    ),
    "mujoco_batch_fixed_cost_seconds": ("s", "the batch on 2 threads minus its ideal share (1-thread time / ceiling)"),
    "reference_sweep_speedup_2_over_1": (
        "ratio",
        "a reference sweep (Figs. 2(a), 2(b), 6 twice, 10 periods) in-process over a warm 2-process pool",
    ),
    "reference_sweep_fixed_cost_seconds": (
        "s",
        "the sweep on the pool minus its ideal share (in-process time / ceiling): pickling, and the 6 points' "
        "uneven costs on 2 workers",
    ),
}


def _interleaved_medians(runs: dict[str, Callable[[], float]], rounds: int = ROUNDS) -> dict[str, float]:
    """Median of each run's returned figure, the runs alternated ``rounds`` times."""
    figures: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(rounds):
        for name, run in runs.items():
            figures[name].append(run())
    return {name: statistics.median(values) for name, values in figures.items()}


def _timed(function: Callable[[], object]) -> float:
    started = time.perf_counter()
    function()
    return time.perf_counter() - started


def step_rates() -> dict[str, float]:
    """MuJoCo steps/s (stepping loop, Fig. 2(a), 2 periods) per source of spring force."""
    from harness.solvers.mujoco.oscillator import oscillator_job

    case = PRESETS["fig2a"]
    state = msm.initial_state(case.params, case.initial)
    physical = case.params.to_physical()

    def rate(stiffness: Stiffness) -> Callable[[], float]:
        def run() -> float:
            solution = oscillator_job(
                physical, x0=state.z0, v0=state.v0, t_end=12.0, options=MujocoOptions(stiffness=stiffness)
            ).run()
            return solution.steps / solution.wall_seconds

        return run

    rate(Stiffness.CALLBACK)()  # compile the cfunc outside the timing
    return _interleaved_medians({s.value: rate(s) for s in Stiffness})


def user_law_ratio() -> float:
    """Steps/s of Fig. 2(a) (2 periods) with both cubic laws given as user laws, z*(1 + alpha*z**2)
    compiled by numba, over the same chain with the built-in cubic: both the native callback."""
    from harness.core.case import Scales
    from harness.core.laws import FunctionSpring
    from harness.core.springs import SeriesChain
    from harness.solvers.mujoco.oscillator import MujocoChain, oscillator_job

    case = PRESETS["fig2a"]
    state = msm.initial_state(case.params, case.initial)
    cubic = case.params.chain
    user = SeriesChain(
        cubic.stiffnesses, tuple(FunctionSpring.from_expression(f"z*(1 + {s.alpha!r}*z**2)") for s in cubic.springs)
    )

    def rate(chain: SeriesChain) -> Callable[[], float]:
        system = MujocoChain.of_chain(chain, scales=Scales(), rest_fractions=case.params.rest_lengths)

        def run() -> float:
            solution = oscillator_job(system, x0=state.z0, v0=state.v0, t_end=12.0, options=MujocoOptions()).run()
            return solution.steps / solution.wall_seconds

        return run

    runs = {"cubic": rate(cubic), "user": rate(user)}
    runs["user"]()  # compile the user laws' cfunc outside the timing
    rates = _interleaved_medians(runs)
    return rates["user"] / rates["cubic"]


def reference_versus_ida() -> dict[str, float]:
    """Wall time of the reference and of IDA over 10 periods of Fig. 2(a), and their errors.

    Equal accuracy: IDA runs at rtol 1e-11, where its x error (~2e-9) is already above the
    reference's at its default tolerance (~1e-14), so the ratio is a lower bound.
    """
    from harness.solvers.reference.ida import solve_oscillator_ida

    case = PRESETS["fig2a"]
    state = msm.initial_state(case.params, case.initial)
    chain = case.params.chain
    t_end = 10 * exact.period(chain, exact.turning_point(chain, x0=state.z0, v0=state.v0))
    t = np.linspace(0.0, t_end, 2001)
    truth = solve_reference(chain, x0=state.z0, v0=state.v0, t_end=t_end, rtol=1e-13).evaluate(t)["x"]

    def reference() -> object:
        return solve_reference(chain, x0=state.z0, v0=state.v0, t_end=t_end).evaluate(t)

    def ida() -> object:
        return solve_oscillator_ida(case.params, x0=state.z0, v0=state.v0, t_eval=t, rtol=1e-11, atol=1e-13).trajectory

    reference()  # warm caches (numba, imports) outside the timing
    times = _interleaved_medians({"reference": lambda: _timed(reference), "ida": lambda: _timed(ida)})
    return {
        "reference_seconds": times["reference"],
        "ida_seconds": times["ida"],
        "reference_x_error": float(np.max(np.abs(reference()["x"] - truth))),
        "ida_x_error": float(np.max(np.abs(ida()["x"] - truth))),
    }


def recording_throughput(samples: int) -> float:
    """Time samples per second when writing a full recording of three sources.

    A time sample is one tau with every source's z1, z2, x and each error (15 scalars), plus
    the scene frames (decimated to at most `harness.outputs.scenes.MAX_SCENE_FRAMES`).

    Parameters
    ----------
    samples : int
        Length of the synthetic time grid.

    Returns
    -------
    float
        ``samples`` divided by the wall time of `write_recording` (time.perf_counter).
    """
    from harness.outputs.recording import REFERENCE, write_recording
    from harness.outputs.scenes import OscillatorScene

    signals = OSCILLATOR.signals
    t = np.linspace(0.0, 20.0 * np.pi, samples)
    sum_ = np.sin(t) + np.cos(t)
    trajectories = {
        source: Trajectory(source, t, {"z1": a * np.sin(t), "z2": a * np.cos(t), "x": a * sum_})
        for source, a in ((REFERENCE, 0.1), ("msm", 0.1 + 1e-6), ("mujoco", 0.1 - 1e-6))
    }
    reference = trajectories[REFERENCE]
    errors = {
        source: Trajectory(source, t, {s: trajectory[s] - reference[s] for s in signals})
        for source, trajectory in trajectories.items()
        if source != REFERENCE
    }
    with tempfile.TemporaryDirectory() as directory:
        start = time.perf_counter()
        write_recording(
            Path(directory) / "throughput.rrd",
            title="throughput",
            trajectories=trajectories,
            errors=errors,
            scene=OscillatorScene(rest_lengths=(0.5, 0.5)),
            summary_markdown="# throughput",
            signals=signals,
        )
        elapsed = time.perf_counter() - start
    return samples / elapsed


@numba.njit(nogil=True, cache=True)
def _spin(count: int) -> float:
    # A dependent chain of square roots: all arithmetic, no memory traffic, no shared data.
    x = 0.0
    for i in range(count):
        x = math.sqrt(x + i)
    return x


def parallel_ceiling(rounds: int = ROUNDS) -> float:
    """The 2-over-1 speed-up of two equal `_spin` loops (~0.3 s each) on 2 threads against one
    after the other: what the machine itself allows 2 workers (shared cores, clock, neighbours)."""
    count = 30_000_000
    _spin(1)  # compile outside the timing

    def serial() -> float:
        return _timed(lambda: (_spin(count), _spin(count)))

    def side_by_side() -> float:
        with concurrent.futures.ThreadPoolExecutor(2) as pool:
            return _timed(lambda: list(pool.map(_spin, (count, count))))

    times = _interleaved_medians({"one": serial, "two": side_by_side}, rounds=rounds)
    return times["one"] / times["two"]


def _speedup(times: Mapping[str, float], one: str, two: str, ceiling: float) -> tuple[float, float]:
    """(1-worker time over 2-worker time, 2-worker time minus 1-worker time / ``ceiling``)."""
    return times[one] / times[two], times[two] - times[one] / ceiling


def check_speedup(ceiling: float, rounds: int = 3) -> dict[str, float]:
    """Checking 6 scenarios (fig2b with six lam, 5 periods each) on 1 process and on 2,
    interleaved, medians: the speed-up and the fixed cost (`_speedup`); the baselines are made
    once before the timing."""
    from harness.regression.baseline import baseline_of, baseline_path, write_baseline
    from harness.regression.check import check_scenarios, load_baselines, run_all
    from harness.runs.scenario import load_scenario
    from harness.systems.oscillator.system import OSCILLATOR

    with tempfile.TemporaryDirectory() as directory:
        folder = Path(directory)
        for lam in (0.1, 0.15, 0.2, 0.25, 0.3, 0.35):
            (folder / f"lam{lam}.toml").write_text(
                f'format_version = 1\nsystem = "oscillator"\npreset = "fig2b"\n[parameters]\nlam = {lam}\n[run]\nperiods = 5\n'
            )
        scenarios = [load_scenario(path) for path in sorted(folder.glob("*.toml"))]
        prepared = [scenario.prepare() for scenario in scenarios]
        for scenario, run in zip(scenarios, run_all(prepared, workers=1)):
            write_baseline(baseline_path(folder, scenario), baseline_of(run, scenario, OSCILLATOR.signals))
        baselines = load_baselines(scenarios, folder)

        def timed(workers: int) -> Callable[[], float]:
            return lambda: _timed(lambda: check_scenarios(scenarios, prepared, baselines, workers=workers))

        times = _interleaved_medians({"one": timed(1), "two": timed(2)}, rounds=rounds)
    speedup, fixed_cost = _speedup(times, "one", "two", ceiling)
    return {"check_speedup_2_over_1": speedup, "check_fixed_cost_seconds": fixed_cost}


def sweep_speedups(ceiling: float, rounds: int = 3) -> dict[str, float]:
    """The sweeps' speed-up on 2 workers against 1, each pair interleaved, medians.

    A MuJoCo batch (`harness.solvers.mujoco.batch.run_batch`) on 2 threads against 1, and the
    tiny-mass reference sweep (`harness.studies.sweep.sweep`) on a 2-process pool against
    in-process. The pool is started and warmed (imports, numba) before the timing.
    """
    from harness.solvers.mujoco.batch import run_batch
    from harness.solvers.mujoco.oscillator import oscillator_job
    from harness.studies import tiny_mass
    from harness.studies.sweep import local_pool, sweep

    prepared = tiny_mass.prepare_case("fig2a", periods=10.0, mu=1e-4)
    job = oscillator_job(
        prepared.scaled.physical,
        x0=prepared.state.z0,
        v0=prepared.state.v0,
        t_end=prepared.t_end,
        options=prepared.options.mujoco,
    )
    jobs = [job] * 4
    run_batch(jobs[:1])  # compile the cfunc outside the timing
    batch = _interleaved_medians(
        {threads: (lambda threads=threads: _timed(lambda: run_batch(jobs, threads=threads))) for threads in (1, 2)},
        rounds=rounds,
    )
    points = tiny_mass.PRESETS * 2
    with local_pool(2) as pool:
        sweep(tiny_mass.solve_case_reference, points, executor=pool)  # warm both workers
        references = _interleaved_medians(
            {
                "in_process": lambda: _timed(lambda: sweep(tiny_mass.solve_case_reference, points)),
                "pool": lambda: _timed(lambda: sweep(tiny_mass.solve_case_reference, points, executor=pool)),
            },
            rounds=rounds,
        )
    batch_speedup, batch_cost = _speedup(batch, 1, 2, ceiling)
    sweep_speedup, sweep_cost = _speedup(references, "in_process", "pool", ceiling)
    return {
        "mujoco_batch_speedup_2_over_1": batch_speedup,
        "mujoco_batch_fixed_cost_seconds": batch_cost,
        "reference_sweep_speedup_2_over_1": sweep_speedup,
        "reference_sweep_fixed_cost_seconds": sweep_cost,
    }


def _ida_figures() -> dict[str, float]:
    """The reference against IDA, or nothing and a note where the ``ida`` extra is missing."""
    if importlib.util.find_spec("sksundae") is None:
        print("harness bench: IDA figures skipped: scikit-sundae is not installed (pip install 'harness[ida]')", file=sys.stderr)
        return {}
    solvers = reference_versus_ida()
    return {"reference_speedup_vs_ida": solvers["ida_seconds"] / solvers["reference_seconds"], **solvers}


def measure() -> dict[str, float]:
    rates = step_rates()
    native = rates[Stiffness.NATIVE_POLYNOMIAL.value]
    return {
        "callback_over_native": rates[Stiffness.CALLBACK.value] / native,
        "python_callback_over_native": rates[Stiffness.PYTHON_CALLBACK.value] / native,
        "user_law_callback_over_cubic": user_law_ratio(),
        "native_steps_per_s": native,
        **_ida_figures(),
        "rerun_samples_per_s": statistics.median(recording_throughput(20_000) for _ in range(3)),
        "parallel_ceiling_2_over_1": (ceiling := parallel_ceiling()),
        **check_speedup(ceiling),
        **sweep_speedups(ceiling),
    }


def _documented(figures: Mapping[str, float]) -> None:
    undocumented = [name for name in figures if name not in FIGURES]
    if undocumented:
        raise ValueError(f"bench figures without a unit and meaning in FIGURES: {undocumented}")


def format_table(figures: Mapping[str, float]) -> str:
    """The figures as a text table: key, value, unit, meaning (`FIGURES`), one line each."""
    _documented(figures)
    rows = [("key", "value", "unit", "meaning")]
    rows += [(name, f"{value:.4g}", *FIGURES[name]) for name, value in figures.items()]
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    return "\n".join(
        "  ".join((*(cell.ljust(w) for cell, w in zip(row[:3], widths)), row[3])).rstrip() for row in rows
    )


def to_json(figures: Mapping[str, float]) -> str:
    """The figures as flat JSON numbers, as always, plus ``"units"``: each figure's unit."""
    _documented(figures)
    return json.dumps({**figures, "units": {name: FIGURES[name][0] for name in figures}}, indent=2)


def main(*, as_json: bool) -> int:
    figures = measure()
    print(to_json(figures) if as_json else format_table(figures))
    return 0
