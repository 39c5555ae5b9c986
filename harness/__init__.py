"""harness: validation of springs-in-series oscillators three ways (reference DAE, MSM, MuJoCo).

Heavy dependencies (mujoco, numba, rerun) are imported only by the modules that need them, so
that validating a user's input costs well under a second.
"""

__version__ = "0.1.0"
