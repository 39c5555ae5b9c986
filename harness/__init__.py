"""harness: validation of springs-in-series oscillators three ways (reference DAE, MSM, MuJoCo).

Heavy dependencies (mujoco, numba, rerun) are imported only by the modules that need them, so
that validating a user's input costs well under a second. ``harness.run`` is the Python API
(`harness.runs.api.run`); it is imported on first use for the same reason.
"""

from harness.core.version import __version__

__all__ = ["__version__", "run"]


def __getattr__(name: str):
    if name == "run":
        from harness.runs.api import run

        return run
    raise AttributeError(f"module 'harness' has no attribute {name!r}")
