"""What every reference solve shares: the tolerance, the step cap and scipy's DOP853 driver."""

from __future__ import annotations

import numpy as np
from scipy import integrate
from scipy.integrate._ivp.rk import Dop853DenseOutput

#: Default relative tolerance; DOP853 then holds energy to ~1e-13 over 10 periods (test_reference).
REFERENCE_RTOL = 1e-12
#: Times evaluated per pass of `Dop853Dense`: its (times, 7, states) coefficient gather stays
#: under ~15 MB for 4 states.
DENSE_CHUNK = 65_536
#: Steps per exact period at least (the step cap): 64 left energy errors of 1e-10 at x0 = 3,
#: Fig. 2(a) springs; 128 gives 8e-12 (tests/test_reference.py).
MIN_STEPS_PER_PERIOD = 128


class Dop853Dense:
    """scipy's DOP853 dense output (``solve_ivp(...).sol``) evaluated for all times at once.

    ``OdeSolution.__call__`` calls one Python interpolant per segment that holds a time: for a
    grid as dense as the steps, ~20 us a step (251 598 calls in one ``harness validate
    --quick``). This evaluates every time in one pass of numpy, with the segment lookup of
    ``OdeSolution`` (``searchsorted(side="left")``, clipped to the first and last segment) and
    the operations of ``Dop853DenseOutput._call_impl`` in their order, elementwise: the same
    bits (tests/test_pendulum_reference.py).
    """

    def __init__(self, solution: integrate.OdeSolution) -> None:
        interpolants = solution.interpolants
        if not solution.ascending or not all(isinstance(i, Dop853DenseOutput) for i in interpolants):
            raise ValueError("solution must be an ascending DOP853 dense output")
        self._ts = solution.ts
        self._t_old = np.array([i.t_old for i in interpolants])
        self._h = np.array([i.h for i in interpolants])
        self._y_old = np.array([i.y_old for i in interpolants])
        self._coefficients = np.array([i.F for i in interpolants])  # (segments, 7, states)

    def __call__(self, t) -> np.ndarray:
        """The states at the times ``t`` (1-D), shape (states, len(t))."""
        t = np.asarray(t, dtype=float)
        if t.ndim != 1:
            raise ValueError(f"t must be 1-D, got shape {t.shape}")
        y = np.empty((self._y_old.shape[1], t.size))
        for start in range(0, t.size, DENSE_CHUNK):
            y[:, start : start + DENSE_CHUNK] = self._evaluate(t[start : start + DENSE_CHUNK])
        return y

    def _evaluate(self, t: np.ndarray) -> np.ndarray:
        segments = np.clip(np.searchsorted(self._ts, t, side="left") - 1, 0, len(self._t_old) - 1)
        x = ((t - self._t_old[segments]) / self._h[segments])[:, None]
        y = np.zeros((t.size, self._y_old.shape[1]))
        coefficients = self._coefficients[segments]
        for i in range(coefficients.shape[1]):
            y += coefficients[:, -1 - i, :]
            if i % 2 == 0:
                y *= x
            else:
                y *= 1 - x
        y += self._y_old[segments]
        return y.T


def integrate_dop853(rhs, y0, t_end: float, *, rtol: float, atol: float, max_step: float) -> tuple[Dop853Dense, int]:
    """scipy's DOP853 from tau = 0 with dense output: (`Dop853Dense`, nfev); raises on failure."""
    result = integrate.solve_ivp(
        rhs, (0.0, t_end), y0, method="DOP853", rtol=rtol, atol=atol, max_step=max_step, dense_output=True
    )
    if not result.success:
        raise RuntimeError(f"reference integration failed: {result.message}")
    return Dop853Dense(result.sol), result.nfev
