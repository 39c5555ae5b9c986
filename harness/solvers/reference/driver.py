"""What every reference solve shares: the tolerance, the step cap, scipy's DOP853 driver and the
dense output of a DOP853 run (`DenseDop853`, scipy's or the native kernel's,
`harness.solvers.reference.dop853`)."""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import integrate
from scipy.integrate._ivp.rk import Dop853DenseOutput

#: Default relative tolerance; DOP853 then holds energy to ~1e-13 over 10 periods (test_reference).
REFERENCE_RTOL = 1e-12
#: Steps per exact period at least (the step cap): 64 left energy errors of 1e-10 at x0 = 3,
#: Fig. 2(a) springs; 128 gives 8e-12 (tests/test_reference.py).
MIN_STEPS_PER_PERIOD = 128
#: Times evaluated per pass of `DenseDop853`: its (times, 7, states) coefficient gather stays
#: under ~15 MB for 4 states.
DENSE_CHUNK = 65_536


@dataclasses.dataclass(frozen=True, eq=False)
class DenseDop853:
    """Piecewise DOP853 interpolant on [ts[0], ts[-1]]; callable like scipy's ``OdeSolution``.

    It evaluates every time in one pass of numpy (in chunks of `DENSE_CHUNK`), with the segment
    lookup of ``OdeSolution`` and the operations of ``Dop853DenseOutput._call_impl`` in their
    order, elementwise: the same bits as scipy's (tests/test_pendulum_reference.py).
    ``OdeSolution.__call__`` instead calls one Python interpolant per segment that holds a time:
    ~20 us a step on a grid as dense as the steps (251 598 calls in one ``harness validate --quick``).

    Attributes
    ----------
    ts : ndarray, shape (n + 1,)
        Step boundaries (accepted step times), increasing.
    y_old : ndarray, shape (n, states)
        The state at the start of each step.
    h : ndarray, shape (n,)
        Step sizes, ``ts[1:] - ts[:-1]`` (the ``h`` of ``Dop853DenseOutput``).
    F : ndarray, shape (n, 7, states)
        Interpolation coefficients of each step (``Dop853DenseOutput.F``).
    nfev : int
        Right-hand-side evaluations, counted as scipy counts them.
    """

    ts: np.ndarray
    y_old: np.ndarray
    h: np.ndarray
    F: np.ndarray
    nfev: int

    @classmethod
    def of_scipy(cls, solution: integrate.OdeSolution, nfev: int) -> DenseDop853:
        """The dense output of ``solve_ivp(..., method="DOP853", dense_output=True)``."""
        interpolants = solution.interpolants
        if not solution.ascending or not all(isinstance(i, Dop853DenseOutput) for i in interpolants):
            raise ValueError("solution must be an ascending DOP853 dense output")
        return cls(
            ts=solution.ts,
            y_old=np.array([i.y_old for i in interpolants]),
            h=np.array([i.h for i in interpolants]),
            F=np.array([i.F for i in interpolants]),
            nfev=int(nfev),
        )

    @property
    def n_steps(self) -> int:
        return len(self.h)

    @property
    def t_min(self) -> float:
        return float(self.ts[0])

    @property
    def t_max(self) -> float:
        return float(self.ts[-1])

    def __call__(self, t) -> np.ndarray:
        """The state at the times ``t``: shape (states,) for a scalar, (states, len(t)) for a 1-D array."""
        t = np.asarray(t, dtype=float)
        if t.ndim > 1:
            raise ValueError(f"t must be a float or 1-D, got shape {t.shape}")
        tt = np.atleast_1d(t)
        y = np.empty((tt.size, self.y_old.shape[1]))
        for start in range(0, tt.size, DENSE_CHUNK):
            y[start : start + DENSE_CHUNK] = self._evaluate(tt[start : start + DENSE_CHUNK])
        return y[0] if t.ndim == 0 else y.T

    def _evaluate(self, t: np.ndarray) -> np.ndarray:
        # OdeSolution (ascending, alt_segment=False): side="left", so a step boundary belongs to
        # the earlier segment; points outside [t_min, t_max] extrapolate the end segments.
        segment = np.searchsorted(self.ts, t, side="left") - 1
        np.clip(segment, 0, self.n_steps - 1, out=segment)
        x = ((t - self.ts[segment]) / self.h[segment])[:, None]
        coefficients = self.F[segment]  # (m, 7, states)
        power = coefficients.shape[1]
        y = np.zeros((len(t), self.y_old.shape[1]))
        one_minus_x = 1.0 - x
        for i in range(power):
            y += coefficients[:, power - 1 - i, :]
            if i % 2 == 0:
                y *= x
            else:
                y *= one_minus_x
        y += self.y_old[segment]
        return y


def integrate_dop853(rhs, y0, t_end: float, *, rtol: float, atol: float, max_step: float) -> DenseDop853:
    """scipy's DOP853 from tau = 0 with dense output (`DenseDop853`); raises on failure."""
    result = integrate.solve_ivp(
        rhs, (0.0, t_end), y0, method="DOP853", rtol=rtol, atol=atol, max_step=max_step, dense_output=True
    )
    if not result.success:
        raise RuntimeError(f"reference integration failed: {result.message}")
    return DenseDop853.of_scipy(result.sol, result.nfev)
