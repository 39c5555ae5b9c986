"""Frequencies of spectral lines: NAFF-style refined Fourier analysis, then a least-squares fit.

1. Refined Fourier: for a signal y on a uniform grid over a run of length T, the windowed
   transform S(omega) = sum_k w(t_k) (y_k - mean y) exp(-i omega t_k), with the window
   w(t) = (1 - cos(2 pi (t - t_0)/T))^2, peaks at each spectral line. A zero-padded FFT locates
   the strongest peak, and the root of d|S|^2/d omega beside it (Brent's method) refines it.
   The line is then removed by linear least squares and the next one found (NAFF), up to
   `MAX_LINES` lines or until the rest is below `MIN_RELATIVE_AMPLITUDE` of the first, or
   within `NOISE_FACTOR` of the spectrum's median (noise).
2. Least squares: the lines' frequencies are fitted together (variable projection: for given
   frequencies the amplitudes are linear), so one line's leakage no longer pulls another. The
   uncertainty is the fit's standard error, sigma^2 (J^T J)^-1 with sigma^2 the residual
   variance: round-off size for well separated lines, large where two lines lie closer than
   about 3 * 2 pi / T and the fit cannot tell them apart (the pendulum near 4 w^2 = 1).

Measured (`tests/test_frequency.py`): a two-line signal 3 bins apart over 10 periods gives the
stronger line to 1e-12 relative, and the reference's fig2a and fig2b trajectories give the
exact period to 1e-11.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import optimize

#: Zero padding of the locating FFT: the peak is found to 1/8 of a bin before refinement.
_PADDING = 8
#: Lines found and fitted at most, and the smallest one kept, relative to the strongest.
MAX_LINES = 6
MIN_RELATIVE_AMPLITUDE = 1e-6
#: A further line must stand this far above the spectrum's median: noise peaks are not lines.
NOISE_FACTOR = 30.0


@dataclasses.dataclass(frozen=True)
class FrequencyEstimate:
    """The strongest spectral line: its frequency (rad per unit time), uncertainty, amplitude.

    Attributes
    ----------
    frequency : float
    uncertainty : float
        The least-squares fit's standard error of the frequency.
    amplitude : float
        The line's amplitude (of A cos(omega t + phi)).
    resolution : float
        One bin, 2 pi / T: lines closer than about 3 of these are not resolved.
    lines : tuple of float
        Every fitted line's frequency, strongest first.
    """

    frequency: float
    uncertainty: float
    amplitude: float
    resolution: float
    lines: tuple[float, ...]

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.frequency

    @property
    def period_uncertainty(self) -> float:
        return self.period * self.uncertainty / self.frequency


def _window(t: np.ndarray) -> np.ndarray:
    return (1.0 - np.cos(2.0 * math.pi * (t - t[0]) / (t[-1] - t[0]))) ** 2


def _refine(t: np.ndarray, weighted: np.ndarray, guess: float, half_width: float) -> float:
    """The root of d|S|^2/d omega nearest ``guess`` within ``half_width`` (else the guess)."""

    def slope(omega: float) -> float:
        phase = np.exp(-1j * omega * t)
        return float(np.real(np.conj(np.sum(weighted * phase)) * np.sum(weighted * (-1j * t) * phase)))

    low, high = max(guess - half_width, 1e-12), guess + half_width
    if slope(low) <= 0.0 or slope(high) >= 0.0:
        return guess
    return optimize.brentq(slope, low, high, xtol=1e-15, rtol=4 * np.finfo(float).eps)


def _basis(t: np.ndarray, omegas) -> np.ndarray:
    return np.column_stack([np.ones_like(t), *(f(w * t) for w in omegas for f in (np.cos, np.sin))])


def _fit(t: np.ndarray, y: np.ndarray, omegas) -> tuple[np.ndarray, np.ndarray]:
    """(linear coefficients, residual) of y on the lines ``omegas``."""
    basis = _basis(t, omegas)
    coefficients, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return coefficients, y - basis @ coefficients


def estimate_frequency(t: np.ndarray, y: np.ndarray, *, minimum: float | None = None) -> FrequencyEstimate:
    """The strongest spectral line of ``y`` sampled on the uniform grid ``t`` (module docstring).

    Parameters
    ----------
    t, y : ndarray
        Uniform times and the signal.
    minimum : float, optional
        Ignore lines below this frequency (default: 3 bins, clear of the mean's line at 0).

    Raises
    ------
    ValueError
        A non-uniform or too short grid.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    steps = np.diff(t)
    if t.size < 16 or np.ptp(steps) > 1e-9 * steps.mean():
        raise ValueError("t must be a uniform grid of at least 16 points")
    resolution = 2.0 * math.pi / (t[-1] - t[0])
    lowest = 3.0 * resolution if minimum is None else minimum
    window = _window(t)
    size = _PADDING * t.size
    omegas_fft = 2.0 * math.pi * np.fft.rfftfreq(size, d=steps.mean())
    lines: list[float] = []
    rest = y - y.mean()
    first = None
    while len(lines) < MAX_LINES:
        spectrum = np.abs(np.fft.rfft(rest * window, n=size))
        spectrum[omegas_fft < lowest] = 0.0
        peak = int(np.argmax(spectrum))
        if first is None:
            first = spectrum[peak]
        elif spectrum[peak] < max(MIN_RELATIVE_AMPLITUDE * first, NOISE_FACTOR * float(np.median(spectrum))):
            break
        lines.append(_refine(t, rest * window, float(omegas_fft[peak]), 0.75 * resolution))
        _, rest = _fit(t, y, lines)

    def residual(omegas: np.ndarray) -> np.ndarray:
        return _fit(t, y, omegas)[1]

    fitted = optimize.least_squares(residual, np.array(lines), x_scale=resolution, xtol=1e-13, ftol=1e-13, gtol=1e-13, max_nfev=200)
    jacobian = fitted.jac
    dof = max(t.size - (1 + 3 * len(lines)), 1)
    variance = float(np.sum(fitted.fun**2)) / dof
    covariance = np.linalg.pinv(jacobian.T @ jacobian) * variance
    coefficients, _ = _fit(t, y, fitted.x)
    amplitudes = np.hypot(coefficients[1::2], coefficients[2::2])
    order = np.argsort(-amplitudes)
    strongest = int(order[0])
    return FrequencyEstimate(
        frequency=float(fitted.x[strongest]),
        uncertainty=float(math.sqrt(max(covariance[strongest, strongest], 0.0))),
        amplitude=float(amplitudes[strongest]),
        resolution=resolution,
        lines=tuple(float(fitted.x[k]) for k in order),
    )
