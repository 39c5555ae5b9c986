"""A compiled DOP853 for the reference ODE of a chain of cubic springs (fast path of `harness.solvers.reference.oscillator`).

`harness.solvers.reference.oscillator.solve_reference` integrates, with the chain force F as coordinate,

    dF/dtau = v / X'(F),   dv/dtau = -F,   X'(F) = sum_i 1 / (c_i f_i'(z_i(F))),

for springs f_i(z) = z (1 + alpha_i z^2), by scipy's ``solve_ivp(method="DOP853")``; scipy's
per-step Python overhead makes that ~7.5 us per right-hand-side evaluation. This module is a
numba port of the same algorithm, specialised to that 2-state system:

* scipy's ``select_initial_step`` (``scipy/integrate/_ivp/common.py``), the ``RungeKutta`` step
  and controller (SAFETY = 0.9, MIN_FACTOR = 0.2, MAX_FACTOR = 10, no growth right after a
  rejection, the max_step cap, the 10-ulp minimum step) and the DOP853 error norm that blends
  the E5 and E3 estimates (``scipy/integrate/_ivp/rk.py``);
* the dense output of ``DOP853._dense_output_impl``: three extra stages, the D matrix, and the
  7 x 2 coefficient block F per step evaluated as in ``Dop853DenseOutput``;
* the segment lookup of ``OdeSolution.__call__`` (``np.searchsorted(ts, t, side="left")``,
  clipped to the first/last segment), by `harness.solvers.reference.driver.DenseDop853`, which
  scipy's runs share, so that it can stand in for ``result.sol``.

Round-off. The right-hand side repeats ``SeriesChain.elongations`` / ``compliance`` operation
by operation. The stage sums are plain left-to-right loops, while scipy forms them with
``np.dot``, i.e. BLAS, whose kernels (and their summation order and fused multiply-adds) depend
on the CPU. The two therefore agree to round-off, not bit for bit: ~1e-16 relative per step,
which the step-size controller passes on smoothly (step times agree to ~1e-14 over hundreds of
steps, tests/test_dop853.py). An accept/reject decision with an error norm within round-off of
1 can flip, so a run with many rejected steps may take a slightly different step sequence.
The kernels use ``error_model="numpy"`` so that division by zero gives inf/nan as in numpy
(an overflowing stage then leads to rejected steps and the step-size-underflow failure, as in
scipy) instead of raising ZeroDivisionError.
"""

from __future__ import annotations

import math
import warnings

import numba
import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _coef

from harness.solvers.reference.driver import DenseDop853

N_STAGES = _coef.N_STAGES  # 12
N_STAGES_EXTENDED = _coef.N_STAGES_EXTENDED  # 16
INTERPOLATOR_POWER = _coef.INTERPOLATOR_POWER  # 7
ERROR_ESTIMATOR_ORDER = 7
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
EPS = np.finfo(float).eps

#: Kernel status codes.
STATUS_FINISHED = 0
STATUS_TOO_SMALL_STEP = -1

_A = np.ascontiguousarray(_coef.A, dtype=float)  # (16, 16)
_B = np.ascontiguousarray(_coef.B, dtype=float)  # (12,)
_C = np.ascontiguousarray(_coef.C, dtype=float)  # (16,)
_E3 = np.ascontiguousarray(_coef.E3, dtype=float)  # (13,)
_E5 = np.ascontiguousarray(_coef.E5, dtype=float)  # (13,)
_D = np.ascontiguousarray(_coef.D, dtype=float)  # (4, 16)


@numba.njit(cache=True, error_model="numpy")
def _rhs(force, v, c, alpha, sq):
    """(dF/dtau, dv/dtau), in the operation order of SeriesChain.elongations / compliance."""
    compliance = 0.0
    for i in range(c.shape[0]):
        f = force / c[i]
        if alpha[i] == 0.0:
            z = f * 1.0
        else:
            s = sq[i]
            z = (2.0 / s) * math.sinh(math.asinh(1.5 * s * f) / 3.0)
        slope = 1.0 + 3.0 * alpha[i] * z * z
        compliance += 1.0 / (c[i] * slope)
    return v / compliance, -force


@numba.njit(cache=True, error_model="numpy")
def _kdot(K, a, n, col):
    """sum_{j<n} K[j, col] a[j], left to right."""
    q = 0.0
    for j in range(n):
        q += K[j, col] * a[j]
    return q


@numba.njit(cache=True, error_model="numpy")
def _norm2(x0, x1):
    """The Euclidean norm of (x0, x1), as np.linalg.norm defines it (sqrt of the sum of squares)."""
    return math.sqrt(x0 * x0 + x1 * x1)


@numba.njit(cache=True, error_model="numpy")
def _integrate(c, alpha, sq, F0, v0, t_end, rtol, atol0, atol1, max_step, A, B, E3, E5, D, capacity):
    """DOP853 from t = 0 to t_end; returns (status, n_steps, ts, y_old, F, nfev)."""
    K = np.empty((N_STAGES_EXTENDED, 2))
    ts = np.empty(capacity + 1)
    y_olds = np.empty((capacity, 2))
    Fs = np.empty((capacity, INTERPOLATOR_POWER, 2))
    nfev = 0
    n = 0

    t = 0.0
    y0 = F0
    y1 = v0
    f0, f1 = _rhs(y0, y1, c, alpha, sq)
    nfev += 1
    ts[0] = t

    # select_initial_step (direction = +1).
    interval_length = abs(t_end - t)
    sc0 = atol0 + abs(y0) * rtol
    sc1 = atol1 + abs(y1) * rtol
    sqrt2 = 2.0**0.5
    d0 = _norm2(y0 / sc0, y1 / sc1) / sqrt2
    d1 = _norm2(f0 / sc0, f1 / sc1) / sqrt2
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval_length)
    g0, g1 = _rhs(y0 + h0 * f0, y1 + h0 * f1, c, alpha, sq)
    nfev += 1
    d2 = _norm2((g0 - f0) / sc0, (g1 - f1) / sc1) / sqrt2 / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (ERROR_ESTIMATOR_ORDER + 1))
    h_abs_next = min(100.0 * h0, h1, interval_length, max_step)

    exponent = -1.0 / (ERROR_ESTIMATOR_ORDER + 1)
    status = STATUS_FINISHED
    while True:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs_next > max_step:
            h_abs = max_step
        elif h_abs_next < min_step:
            h_abs = min_step
        else:
            h_abs = h_abs_next

        accepted = False
        rejected = False
        h = 0.0
        t_new = t
        yn0 = y0
        yn1 = y1
        fn0 = f0
        fn1 = f1
        while not accepted:
            if h_abs < min_step:
                status = STATUS_TOO_SMALL_STEP
                break
            t_new = t + h_abs
            if t_new - t_end > 0.0:
                t_new = t_end
            h = t_new - t
            h_abs = abs(h)

            # rk_step
            K[0, 0] = f0
            K[0, 1] = f1
            for s in range(1, N_STAGES):
                dy0 = _kdot(K, A[s], s, 0) * h
                dy1 = _kdot(K, A[s], s, 1) * h
                K[s, 0], K[s, 1] = _rhs(y0 + dy0, y1 + dy1, c, alpha, sq)
            nfev += N_STAGES - 1
            yn0 = y0 + h * _kdot(K, B, N_STAGES, 0)
            yn1 = y1 + h * _kdot(K, B, N_STAGES, 1)
            fn0, fn1 = _rhs(yn0, yn1, c, alpha, sq)
            nfev += 1
            K[N_STAGES, 0] = fn0
            K[N_STAGES, 1] = fn1

            # DOP853._estimate_error_norm
            s0 = atol0 + max(abs(y0), abs(yn0)) * rtol
            s1 = atol1 + max(abs(y1), abs(yn1)) * rtol
            e50 = _kdot(K, E5, N_STAGES + 1, 0) / s0
            e51 = _kdot(K, E5, N_STAGES + 1, 1) / s1
            e30 = _kdot(K, E3, N_STAGES + 1, 0) / s0
            e31 = _kdot(K, E3, N_STAGES + 1, 1) / s1
            err5_norm_2 = _norm2(e50, e51) ** 2
            err3_norm_2 = _norm2(e30, e31) ** 2
            if err5_norm_2 == 0.0 and err3_norm_2 == 0.0:
                error_norm = 0.0
            else:
                denom = err5_norm_2 + 0.01 * err3_norm_2
                error_norm = abs(h) * err5_norm_2 / math.sqrt(denom * 2.0)

            # Controller; Python's min/max semantics spelled out (NaN-safe as in scipy).
            if error_norm < 1.0:
                if error_norm == 0.0:
                    factor = MAX_FACTOR
                else:
                    factor = SAFETY * error_norm**exponent
                    if not factor < MAX_FACTOR:
                        factor = MAX_FACTOR
                if rejected and not factor < 1.0:
                    factor = 1.0
                h_abs *= factor
                accepted = True
            else:
                factor = SAFETY * error_norm**exponent
                if not factor > MIN_FACTOR:
                    factor = MIN_FACTOR
                h_abs *= factor
                rejected = True
        if status != STATUS_FINISHED:
            break

        # DOP853._dense_output_impl over [t, t_new].
        for s in range(N_STAGES + 1, N_STAGES_EXTENDED):
            dy0 = _kdot(K, A[s], s, 0) * h
            dy1 = _kdot(K, A[s], s, 1) * h
            K[s, 0], K[s, 1] = _rhs(y0 + dy0, y1 + dy1, c, alpha, sq)
        nfev += N_STAGES_EXTENDED - N_STAGES - 1

        if n == capacity:
            capacity *= 2
            ts_new = np.empty(capacity + 1)
            ts_new[: n + 1] = ts[: n + 1]
            ts = ts_new
            y_new = np.empty((capacity, 2))
            y_new[:n] = y_olds[:n]
            y_olds = y_new
            F_new = np.empty((capacity, INTERPOLATOR_POWER, 2))
            F_new[:n] = Fs[:n]
            Fs = F_new

        delta0 = yn0 - y0
        delta1 = yn1 - y1
        Fs[n, 0, 0] = delta0
        Fs[n, 0, 1] = delta1
        Fs[n, 1, 0] = h * K[0, 0] - delta0
        Fs[n, 1, 1] = h * K[0, 1] - delta1
        Fs[n, 2, 0] = 2.0 * delta0 - h * (fn0 + K[0, 0])
        Fs[n, 2, 1] = 2.0 * delta1 - h * (fn1 + K[0, 1])
        for r in range(4):
            Fs[n, 3 + r, 0] = h * _kdot(K, D[r], N_STAGES_EXTENDED, 0)
            Fs[n, 3 + r, 1] = h * _kdot(K, D[r], N_STAGES_EXTENDED, 1)
        y_olds[n, 0] = y0
        y_olds[n, 1] = y1
        n += 1
        ts[n] = t_new

        t = t_new
        y0 = yn0
        y1 = yn1
        f0 = fn0
        f1 = fn1
        h_abs_next = h_abs
        if t - t_end >= 0.0:
            break

    return status, n, ts[: n + 1].copy(), y_olds[:n].copy(), Fs[:n].copy(), nfev, t


def solve_cubic_chain(
    c: np.ndarray,
    alpha: np.ndarray,
    y0,
    t_end: float,
    rtol: float = 1e-3,
    atol=1e-6,
    max_step: float = np.inf,
) -> DenseDop853:
    """Integrate dF/dtau = v / X'(F), dv/dtau = -F from tau = 0 to ``t_end`` by DOP853.

    Same algorithm, tolerances and step control as ``scipy.integrate.solve_ivp(rhs, (0, t_end),
    y0, method="DOP853", rtol=rtol, atol=atol, max_step=max_step, dense_output=True)`` with the
    right-hand side of `harness.solvers.reference.oscillator.solve_reference`.

    Parameters
    ----------
    c, alpha : array_like, shape (N,)
        Stiffnesses c_i > 0 (units of k_e) and cubic coefficients alpha_i >= 0.
    y0 : (F0, v0)
        Initial chain force and body velocity.
    t_end : float
        End time, > 0.
    rtol : float
        Relative tolerance; raised to 100 eps with a warning if smaller, as scipy does.
    atol : float or array_like, shape (2,)
        Absolute tolerance, >= 0.
    max_step : float
        Largest step, > 0 (may be inf).

    Raises
    ------
    RuntimeError
        If the step size falls below 10 ulp of t (scipy's "Required step size is less than
        spacing between numbers.").
    """
    c = np.ascontiguousarray(c, dtype=float)
    alpha = np.ascontiguousarray(alpha, dtype=float)
    if c.ndim != 1 or c.shape != alpha.shape or c.size == 0:
        raise ValueError(f"c and alpha must be non-empty 1-D arrays of equal length, got {c.shape} and {alpha.shape}")
    if not (np.all(np.isfinite(c)) and np.all(c > 0.0)):
        raise ValueError(f"stiffnesses must be finite and > 0, got {c!r}")
    if not (np.all(np.isfinite(alpha)) and np.all(alpha >= 0.0)):
        raise ValueError(f"alphas must be finite and >= 0, got {alpha!r}")
    y0 = np.asarray(y0, dtype=float)
    if y0.shape != (2,) or not np.all(np.isfinite(y0)):
        raise ValueError(f"y0 must be two finite numbers (F0, v0), got {y0!r}")
    t_end = float(t_end)
    if not (np.isfinite(t_end) and t_end > 0.0):
        raise ValueError(f"t_end must be finite and > 0, got {t_end!r}")
    rtol = float(rtol)
    if rtol < 100 * EPS:
        warnings.warn(f"rtol = {rtol!r} is too small; using 100 eps = {100 * EPS!r} as scipy does.", stacklevel=2)
        rtol = 100 * EPS
    atol = np.broadcast_to(np.asarray(atol, dtype=float), (2,))
    if np.any(atol < 0.0) or not np.all(np.isfinite(atol)):
        raise ValueError(f"atol must be finite and >= 0, got {atol!r}")
    max_step = float(max_step)
    if not max_step > 0.0:
        raise ValueError(f"max_step must be > 0, got {max_step!r}")

    sq = np.array([math.sqrt(3.0 * a) for a in alpha])  # s = sqrt(3 alpha), as CubicSpring.elongation
    guess = min(1 << 20, max(64, int(2 * t_end / max_step) + 16) if np.isfinite(max_step) else 256)
    status, n, ts, y_old, F, nfev, t_fail = _integrate(
        c, alpha, sq, y0[0], y0[1], t_end, rtol, atol[0], atol[1], max_step, _A, _B, _E3, _E5, _D, guess
    )
    if status == STATUS_TOO_SMALL_STEP:
        raise RuntimeError(
            f"DOP853 failed at tau = {t_fail!r} after {n} steps: required step size is less than "
            f"10 x the spacing between numbers (step-size underflow); nfev = {nfev}"
        )
    if status != STATUS_FINISHED:  # pragma: no cover - the kernel has no other codes
        raise RuntimeError(f"DOP853 failed with status {status}")
    return DenseDop853(ts=ts, y_old=y_old, h=np.diff(ts), F=F, nfev=int(nfev))


def solve_chain(chain, y0, t_end: float, *, rtol: float, atol, max_step: float) -> DenseDop853:
    """`solve_cubic_chain` for a `harness.core.springs.SeriesChain` of `CubicSpring` laws."""
    alphas = [spring.alpha for spring in chain.springs]  # AttributeError for non-cubic laws
    return solve_cubic_chain(
        np.array(chain.stiffnesses), np.array(alphas), y0, t_end, rtol=rtol, atol=atol, max_step=max_step
    )
