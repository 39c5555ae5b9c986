"""Tolerance tubes around a baseline signal, in the manner of Modelica's csv-compare.

At each time t the new value y(t) passes when it lies inside the tube of the baseline b:

    min_{|s - t| <= dt} b(s) - tol(t)  <=  y(t)  <=  max_{|s - t| <= dt} b(s) + tol(t),
    tol(t) = abs + rel * max(|b(t)|, nominal),

with ``dt`` the time tolerance (a tiny phase shift moves a steep curve sideways, not out of the
tube) and ``nominal`` a floor on the magnitude, so that a signal near zero is held to
``abs + rel * nominal`` rather than to nothing.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from harness.runs.scenario import Tolerances


@dataclasses.dataclass(frozen=True)
class TubeResult:
    """Where a signal leaves its tube.

    Attributes
    ----------
    passed : bool
    outside : int
        Points outside the tube.
    worst_tau : float or None
        The time of the largest excursion.
    worst_excess : float
        How far the signal is outside the tube there (0 when it passes).
    worst_value, worst_baseline : float or None
        The new and the baseline value there.
    """

    passed: bool
    outside: int
    worst_tau: float | None
    worst_excess: float
    worst_value: float | None
    worst_baseline: float | None


def tube(tau: np.ndarray, baseline: np.ndarray, tolerances: Tolerances) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) bounds of the tube on the uniform grid ``tau``."""
    step = float(tau[1] - tau[0]) if tau.size > 1 else 1.0
    half = int(np.floor(tolerances.time / step + 1e-9))
    size = 2 * half + 1
    low, high = minimum_filter1d(baseline, size, mode="nearest"), maximum_filter1d(baseline, size, mode="nearest")
    tolerance = tolerances.abs + tolerances.rel * np.maximum(np.abs(baseline), tolerances.nominal)
    return low - tolerance, high + tolerance


def check_signal(
    tau: np.ndarray,
    baseline: np.ndarray,
    new: np.ndarray,
    tolerances: Tolerances,
    *,
    compared: np.ndarray | None = None,
) -> TubeResult:
    """Whether ``new`` stays in the tube of ``baseline`` (both on ``tau``), and where it leaves.

    ``compared`` (boolean, on ``tau``) limits the check to where the new run has values, e.g.
    when it ends first; elsewhere a NaN in ``new`` is outside any tube.
    """
    low, high = tube(tau, baseline, tolerances)
    excess = np.maximum(low - new, new - high)
    excess = np.where(np.isnan(new), np.inf, excess)
    if compared is not None:
        excess = np.where(compared, excess, -np.inf)
    outside = excess > 0.0
    if not outside.any():
        return TubeResult(True, 0, None, 0.0, None, None)
    worst = int(np.argmax(excess))
    return TubeResult(False, int(outside.sum()), float(tau[worst]), float(excess[worst]), float(new[worst]), float(baseline[worst]))
