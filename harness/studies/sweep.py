"""Running a function over many points on an executor, with a progress bar and a clean Ctrl-C.

A study is a pure function of one point mapped over a list of points. `sweep` runs it on any
`concurrent.futures.Executor`: in-process when none is given, on `local_pool` (processes that
ignore SIGINT, so that Ctrl-C reaches only the parent, which cancels what is queued and lets
the interrupt propagate), or on a Dask cluster through ``distributed.Client.get_executor()``,
without the study knowing which. Results come back in the order of the points.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import multiprocessing
import signal
from collections.abc import Callable, Iterator, Sequence
from typing import TypeVar

from tqdm import tqdm

from harness.core.validation import require_process_count

Point = TypeVar("Point")
Result = TypeVar("Result")

#: A sweep shows a progress bar once it has run this long (seconds), on stderr.
PROGRESS_DELAY = 2.0


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def local_pool(jobs: int) -> Iterator[concurrent.futures.Executor]:
    """A process pool of ``jobs`` workers that ignore SIGINT; shut down, cancelling what is
    queued, on exit (also on Ctrl-C). Workers start by ``forkserver``: MuJoCo and numba hold
    threads, which ``fork`` would copy in an undefined state."""
    pool = concurrent.futures.ProcessPoolExecutor(
        max_workers=require_process_count("jobs", jobs),
        mp_context=multiprocessing.get_context("forkserver"),
        initializer=_ignore_sigint,
    )
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def sweep(
    function: Callable[[Point], Result],
    points: Sequence[Point],
    *,
    executor: concurrent.futures.Executor | None = None,
    label: str = "sweep",
) -> list[Result]:
    """``[function(p) for p in points]``, on ``executor`` if given, in the order of ``points``.

    ``function`` and the points must pickle when an executor is given (a module-level function
    and frozen dataclasses do). A progress bar appears on stderr after `PROGRESS_DELAY`
    seconds. On an exception or Ctrl-C the futures not yet started are cancelled and the
    exception propagates.
    """
    # disable=None: no bar when stderr is not a terminal (logs, CI).
    bar = tqdm(total=len(points), desc=label, delay=PROGRESS_DELAY, leave=False, unit="pt", disable=None)
    try:
        if executor is None:
            results = []
            for point in points:
                results.append(function(point))
                bar.update()
            return results
        futures = [executor.submit(function, point) for point in points]
        try:
            for future in concurrent.futures.as_completed(futures):
                future.result()
                bar.update()
        except BaseException:
            for future in futures:
                future.cancel()
            raise
        return [future.result() for future in futures]
    finally:
        bar.close()
