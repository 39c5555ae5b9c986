"""Many MuJoCo runs at once: `mujoco.rollout` on several threads, one MjData per thread.

A batch is a list of `StepJob` (`harness.solvers.mujoco.oscillator.oscillator_job`,
`.pendulum.pendulum_job`); each keeps its own model, so runs at different mu or timesteps share
a batch. ``rollout`` steps a list of models with one ``nstep``: jobs of different lengths are
stepped in rounds, every unfinished job advancing by the same count, each round starting from
the full physics state the last one ended on (time, qpos, qvel: nothing else carries over
between steps here, so the continuation is exact). The native callback releases the GIL, so
threads run in parallel (2 threads measured 1.8x one here: 4 rollouts of 5e4 steps of Fig. 2(a),
1.19 s against 0.65 s). The samples equal `StepJob.run` bit for bit (`tests/test_tiny_mass.py`).

Divergence: ``rollout`` stops a trajectory at a MuJoCo warning and repeats its last state to the
end; a repeated time therefore marks a warning, and the samples are cut as `run_steps` cuts
them (`harness.solvers.mujoco.engine.cut_at_divergence`). `run_steps` checks only every 1024
steps, so the two may place a divergence up to that many steps apart; a run that stays bounded
is identical.
"""

from __future__ import annotations

import collections
import time
from collections.abc import Sequence

import mujoco
import numpy as np
from mujoco import rollout

from harness.core.errors import OptionError
from harness.solvers.mujoco import callback
from harness.solvers.mujoco.engine import (
    STEP_PROGRESS,
    MujocoSolution,
    StepJob,
    StepRun,
    cut_at_divergence,
    installed,
)
from harness.solvers.mujoco.options import Stiffness

#: The most steps of one round: bounds the round's state buffer (jobs x steps x nstate doubles)
#: and sets how often the progress callback hears of it.
ROUND_STEPS = 1 << 15

_FULL_PHYSICS = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
#: Stiffness a batch can step: the Python callback needs the GIL on every step.
_BATCHABLE = (Stiffness.CALLBACK, Stiffness.NATIVE_POLYNOMIAL)


def _require_threads(threads: object) -> int:
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise OptionError(f"threads must be a whole number >= 1, got {threads!r}")
    return threads


def _layout(model: mujoco.MjModel) -> tuple[int, int, int]:
    """(nstate, qpos start, qvel start) of the full physics state: time, qpos, qvel, act, ..."""
    return mujoco.mj_stateSize(model, _FULL_PHYSICS), 1, 1 + model.nq


def _initial_state(job: StepJob, data: mujoco.MjData) -> np.ndarray:
    mujoco.mj_resetData(job.model, data)
    data.qpos[:] = job.qpos0
    data.qvel[:] = job.qvel0
    state = np.empty(_layout(job.model)[0])
    mujoco.mj_getState(job.model, data, state, _FULL_PHYSICS)
    return state


def _step_run(job: StepJob, states: np.ndarray, done: int, warned: bool, wall: float) -> StepRun:
    model = job.model
    _, qpos_at, qvel_at = _layout(model)
    times = states[: done + 1, 0]
    qpos = states[: done + 1, qpos_at : qpos_at + model.nq]
    qvel = states[: done + 1, qvel_at : qvel_at + model.nv]
    return cut_at_divergence(
        times, qpos, qvel, done=done, warned=warned, bound=np.asarray(job.bound, float), omega=job.omega, wall=wall
    )


def _roll(jobs: Sequence[StepJob], threads: int) -> list[StepRun]:
    """Step jobs whose models share one state size, in rounds (module docstring)."""
    steps = [job.steps for job in jobs]
    states = [np.empty((n + 1, _layout(job.model)[0])) for job, n in zip(jobs, steps)]
    done = [0] * len(jobs)
    warned = [False] * len(jobs)
    walls = [0.0] * len(jobs)
    report = STEP_PROGRESS.get()
    total = sum(steps)
    nthread = min(threads, len(jobs))
    with installed(jobs[0].stiffness, [job.model for job in jobs]), callback.captured_warnings():
        datas = [mujoco.MjData(jobs[0].model) for _ in range(nthread)]
        for i, job in enumerate(jobs):
            states[i][0] = _initial_state(job, datas[0])
        # nthread 0: rollout steps on this thread, without a pool.
        with rollout.Rollout(nthread=nthread if nthread > 1 else 0) as pool:
            while True:
                active = [i for i in range(len(jobs)) if done[i] < steps[i]]
                if not active:
                    break
                count = min(ROUND_STEPS, *(steps[i] - done[i] for i in active))
                start = np.stack([states[i][done[i]] for i in active])
                started = time.perf_counter()
                # Every thread of the pool needs its MjData, busy or not.
                out, _ = pool.rollout([jobs[i].model for i in active], datas, start, nstep=count)
                share = (time.perf_counter() - started) * min(nthread, len(active)) / len(active)
                for row, i in enumerate(active):
                    block = states[i][done[i] + 1 : done[i] + 1 + count]
                    block[:] = out[row]
                    walls[i] += share
                    # A repeated time: rollout stopped at a warning and copied the state on.
                    times = states[i][done[i] : done[i] + 1 + count, 0]
                    stalled = np.flatnonzero(np.diff(times) <= 0.0)
                    if stalled.size:
                        done[i] += int(stalled[0])
                        warned[i] = True
                        steps[i] = done[i]
                        continue
                    done[i] += count
                    model = jobs[i].model
                    qpos_at = _layout(model)[1]
                    if not np.all(np.abs(block[:, qpos_at : qpos_at + model.nq]) < jobs[i].bound):
                        steps[i] = done[i]  # diverged: the cut finds where
                if report is not None:
                    report(sum(done), total)
    return [_step_run(job, states[i], done[i], warned[i], walls[i]) for i, job in enumerate(jobs)]


def run_batch(jobs: Sequence[StepJob], *, threads: int = 1) -> list[MujocoSolution]:
    """Step every job and finish it, on ``threads`` threads; results in the order of ``jobs``.

    Jobs are grouped by stiffness (one passive callback at a time) and state size (``rollout``
    needs models of one size); each group is one batch of rounds.

    Parameters
    ----------
    jobs : sequence of StepJob
        Their models compiled (MjSpec.compile) before this call installs the callback.
    threads : int
        Rollout threads, each with its own MjData; 1 steps on the calling thread.

    Returns
    -------
    list of MujocoSolution
        Bitwise what ``[job.run() for job in jobs]`` returns, except ``wall_seconds``: a job's
        share of the batch's thread time.

    Raises
    ------
    OptionError
        ``threads`` not a whole number >= 1, or a job with the Python callback.
    """
    threads = _require_threads(threads)
    jobs = list(jobs)
    for job in jobs:
        if job.stiffness not in _BATCHABLE:
            allowed = ", ".join(s.value for s in _BATCHABLE)
            raise OptionError(f"stiffness of a batched run must be one of {allowed}, got {job.stiffness.value!r}")
    groups: dict[tuple, list[int]] = collections.defaultdict(list)
    for index, job in enumerate(jobs):
        groups[(job.stiffness, _layout(job.model), job.model.nv)].append(index)  # nstate, nq + 1, nv
    runs: list[StepRun | None] = [None] * len(jobs)
    for indices in groups.values():
        for index, run in zip(indices, _roll([jobs[i] for i in indices], threads)):
            runs[index] = run
    return [job.finish(run) for job, run in zip(jobs, runs)]
