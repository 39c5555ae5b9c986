"""The one trajectory type every source produces, and the `Solution` contract behind it.

All times are dimensionless (tau = omega t); lengths are in the system's unit (L = L10 + L20 for
the oscillator, the static length L_s for the pendulum).
A source (reference integrator, MSM formula, MuJoCo run) returns a `Solution`: something that
can be evaluated at any time in [0, t_end]. Sampled sources (MuJoCo) are interpolated by cubic
Hermite splines through their positions and velocities, so every source has a dense form.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Protocol

import numpy as np


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """Samples of named signals of one source on a time grid.

    Attributes
    ----------
    source : str
        "reference", "msm", "mujoco", ...
    t : ndarray, shape (n,)
        Dimensionless time tau, increasing.
    signals : mapping of str to ndarray, shape (n,)
        Oscillator: "z1", "z2", "x" (= z1 + z2), "v" (= dx/dtau); pendulum: "z1", "z2", "z",
        "phi", "v" (= dz/dtau), "omega" (= dphi/dtau). Sources may add more (e.g. "energy").
    """

    source: str
    t: np.ndarray
    signals: Mapping[str, np.ndarray]

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        for name, values in self.signals.items():
            if np.shape(values) != t.shape:
                raise ValueError(f"signal {name} must have shape {t.shape}, got {np.shape(values)}")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "signals", {k: np.asarray(v, dtype=float) for k, v in self.signals.items()})

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]


class Solution(Protocol):
    """What a solver returns.

    Implementations provide

    1. ``source``: the name of the source, used as the key in every output;
    2. ``t_end``: the end of the interval on which the solution is valid;
    3. ``evaluate(t)``: a `Trajectory` on the times ``t`` (each in [0, t_end]) with at least
       the signals of the system (oscillator: z1, z2, x, v).
    """

    source: str
    t_end: float

    def evaluate(self, t: np.ndarray) -> Trajectory: ...
