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

3. Fundamentals (`estimate_fundamentals`): a motion with two degrees of freedom (the
   pendulum) is quasi-periodic, every line at a combination m Omega_1 + n Omega_2 of two
   fundamentals. Fitting the fundamentals of the model sum_{m,n} (a cos + b sin)((m Omega_1 +
   n Omega_2) t), over every combination up to order |m| + |n| <= `COMBINATION_ORDER` and to
   several signals at once, leaves no line unmodelled: one free line per spectral peak (NAFF)
   lets the weaker, unfitted lines pull the stronger ones (measured at Fig. 6 over 10 swings:
   6e-6 in the swing period with 6 free lines; a fit of 12 or 24 free lines diverges, spurious
   lines crowding the real ones). The guesses come from step 1. The uncertainty is the larger of
   the standard error and the spread between fits on the first and last 2/3 of the run: the
   standard error alone missed the error 4-fold at Fig. 6 and 100-fold at w = 0.45.

Measured (`tests/test_frequency.py`): a two-line signal 3 bins apart over 10 periods gives the
stronger line to 1e-12 relative, and the reference's fig2a and fig2b trajectories give the
exact period to 1e-11 (1e-15 with the harmonics fitted). The pendulum over 10 swings, against a
320-swing fit: w = 0.3, T_z 2e-8 and T_phi 3.7e-7; Fig. 6 (w = 0.7), T_z 4.5e-7 and T_phi
2.6e-6, uncertainties 1.4e-5 and 2.3e-5. T_phi misses 1e-6 there although the lowest
resonance is 4.8 bins off: 2 Omega_z - 3 Omega_phi = 0.022 (order 5) puts the line
2 Omega_z - 2 Omega_phi 0.3 bins from Omega_phi. Next to 4 w^2 = 1 (w = 0.46-0.55) the errors
reach 1e-3-1e-2 and the lines are flagged unresolved.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence

import numpy as np
from scipy import optimize

#: Zero padding of the locating FFT: the peak is found to 1/8 of a bin before refinement.
_PADDING = 8
#: Lines found and fitted at most, and the smallest one kept, relative to the strongest.
MAX_LINES = 6
MIN_RELATIVE_AMPLITUDE = 1e-6
#: A further line must stand this far above the spectrum's median: noise peaks are not lines.
NOISE_FACTOR = 30.0
#: Largest order |m| + |n| of the combination lines m Omega_1 + n Omega_2 of `estimate_fundamentals`:
#: the pendulum's printed MSM has Omega_z -/+ 4 Omega_phi (order 5), and at the Fig. 6 amplitudes
#: a line of order 6 is ~ eps^6 ~ 1e-4 of the fundamental or less.
COMBINATION_ORDER = 5
#: Two lines closer than this many bins 2 pi / T are not resolved (the module docstring).
RESOLVED_BINS = 3.0
#: Internal resonances m Omega_1 + n Omega_2 ~ 0 up to this order |m| + |n| decide whether the
#: fundamentals' lowest lines are resolved (Omega_z = 2 Omega_phi is order 3).
RESONANCE_ORDER = 3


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


def _require_uniform(t: np.ndarray) -> None:
    steps = np.diff(t)
    if t.size < 16 or np.ptp(steps) > 1e-9 * steps.mean():
        raise ValueError("t must be a uniform grid of at least 16 points")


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


def _solve(basis: np.ndarray, data: np.ndarray) -> np.ndarray:
    """Least-squares coefficients of ``data`` on the columns of ``basis``.

    The normal equations, solved by the SVD of the small Gram matrix (rank-revealing: lines can
    nearly coincide). An SVD or QR of the tall basis itself was measured 20-60 times slower
    here, its LAPACK threads contending on the loaded 2-core machine (einsum, not BLAS, for
    the same reason); the frequencies agree with it to 1e-12 relative (fig6 reference, 10 swings).
    """
    coefficients, *_ = np.linalg.lstsq(np.einsum("ij,ik->jk", basis, basis), np.einsum("ij,i...->j...", basis, data), rcond=None)
    return coefficients


def _fit(t: np.ndarray, y: np.ndarray, omegas) -> tuple[np.ndarray, np.ndarray]:
    """(linear coefficients, residual) of y on the lines ``omegas``."""
    basis = _basis(t, omegas)
    coefficients = _solve(basis, y)
    return coefficients, y - basis @ coefficients


def naff_lines(t: np.ndarray, y: np.ndarray, *, minimum: float | None = None) -> list[float]:
    """The spectral lines of ``y`` on the uniform grid ``t`` by refined Fourier analysis, each
    removed before the next is sought (module docstring, 1), strongest first.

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
    _require_uniform(t)
    resolution = 2.0 * math.pi / (t[-1] - t[0])
    lowest = 3.0 * resolution if minimum is None else minimum
    window = _window(t)
    size = _PADDING * t.size
    omegas_fft = 2.0 * math.pi * np.fft.rfftfreq(size, d=float(np.mean(np.diff(t))))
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
    return lines


def estimate_frequency(t: np.ndarray, y: np.ndarray, *, minimum: float | None = None) -> FrequencyEstimate:
    """The strongest spectral line of ``y`` sampled on the uniform grid ``t`` (module docstring):
    the lines of `naff_lines`, then their joint least-squares fit.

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
    lines = naff_lines(t, y, minimum=minimum)
    resolution = 2.0 * math.pi / (t[-1] - t[0])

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


@dataclasses.dataclass(frozen=True)
class FundamentalsEstimate:
    """The fundamental frequencies of a quasi-periodic motion (`estimate_fundamentals`).

    Attributes
    ----------
    frequencies : tuple of float
        Omega_1, Omega_2, ... (rad per unit time), in the order of the guesses.
    uncertainties : tuple of float
        The larger of ``standard_errors`` and ``spreads``, per fundamental.
    standard_errors : tuple of float
        The fit's sigma^2 (J^T J)^-1 with sigma^2 the residual variance.
    spreads : tuple of float
        |fit on the first `SPLIT` of the run - fit on the last `SPLIT`|: what the standard
        error misses where a slow modulation (a near-resonance, an unresolved pair of lines)
        makes the frequency depend on the window.
    resolution : float
        One bin, 2 pi / T.
    closest_resonance : float
        min |m Omega_1 + n Omega_2| over m, n != 0, |m| + |n| <= `RESONANCE_ORDER`: how close
        the lowest lines come to each other (inf for one fundamental).
    """

    frequencies: tuple[float, ...]
    uncertainties: tuple[float, ...]
    standard_errors: tuple[float, ...]
    spreads: tuple[float, ...]
    resolution: float
    closest_resonance: float

    @property
    def periods(self) -> tuple[float, ...]:
        return tuple(2.0 * math.pi / f for f in self.frequencies)

    @property
    def period_uncertainties(self) -> tuple[float, ...]:
        return tuple(2.0 * math.pi * u / f**2 for f, u in zip(self.frequencies, self.uncertainties))

    @property
    def resolved(self) -> bool:
        """Whether the lowest internal resonance leaves its lines `RESOLVED_BINS` bins apart or more."""
        return bool(self.closest_resonance >= RESOLVED_BINS * self.resolution)


#: The two overlapping windows of `FundamentalsEstimate.spreads`: the first and the last 2/3.
SPLIT = 2.0 / 3.0


def combinations(count: int, order: int) -> np.ndarray:
    """Integer vectors k of ``count`` entries with 0 < |k|_1 <= ``order``, one of each pair +-k
    (the first nonzero entry positive): the lines k . Omega of a quasi-periodic motion."""
    rows = [
        k
        for k in itertools.product(range(-order, order + 1), repeat=count)
        if 0 < sum(map(abs, k)) <= order and next(x for x in k if x != 0) > 0
    ]
    return np.array(rows, dtype=float)


def _fit_fundamentals(t: np.ndarray, data: np.ndarray, guesses: np.ndarray, ks: np.ndarray):
    """(frequencies, standard errors) of the combination-line model of ``data`` (columns) on ``t``."""
    resolution = 2.0 * math.pi / (t[-1] - t[0])
    nyquist = math.pi / float(np.mean(np.diff(t)))
    # Centred time: the lines' phases then barely correlate with their frequencies.
    centred = t - 0.5 * (t[0] + t[-1])

    def basis(omegas: np.ndarray) -> np.ndarray:
        lines = np.abs(ks @ omegas)
        lines = lines[lines < nyquist]
        return np.column_stack([np.ones_like(t), np.cos(np.outer(centred, lines)), np.sin(np.outer(centred, lines))])

    def residual(omegas: np.ndarray) -> np.ndarray:
        b = basis(omegas)
        return (data - b @ _solve(b, data)).ravel(order="F")

    # Steps of 1e-10 bins: far below the 1e-6 relative the estimate is asked for.
    fitted = optimize.least_squares(
        residual, guesses, x_scale=resolution, xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=100
    )
    dof = max(fitted.fun.size - data.shape[1] * basis(fitted.x).shape[1] - guesses.size, 1)
    variance = float(np.sum(fitted.fun**2)) / dof
    covariance = np.linalg.pinv(fitted.jac.T @ fitted.jac) * variance
    return fitted.x, np.sqrt(np.maximum(np.diag(covariance), 0.0))


def estimate_fundamentals(
    t: np.ndarray,
    signals: Sequence[np.ndarray],
    guesses: Sequence[float],
    *,
    order: int = COMBINATION_ORDER,
) -> FundamentalsEstimate:
    """Fundamental frequencies fitted to every signal at once (module docstring, 3).

    Each signal gets its own constant and line amplitudes (linear, projected out); the
    fundamentals are shared. Lines above the grid's Nyquist frequency are left out. The fit is
    repeated on the first and the last `SPLIT` of the run, from the full fit, for the spread.

    Parameters
    ----------
    t : ndarray
        Uniform times.
    signals : sequence of ndarray
        Signals on ``t`` (e.g. z and phi of the pendulum).
    guesses : sequence of float
        Starting fundamentals, each within about half a bin (e.g. from `estimate_frequency`).
    order : int
        Largest |m| + |n| of the combination lines.

    Raises
    ------
    ValueError
        A non-uniform or too short grid, no signal, or no guess.
    """
    t = np.asarray(t, dtype=float)
    _require_uniform(t)
    if not len(signals) or not len(guesses):
        raise ValueError(f"estimate_fundamentals needs a signal and a guess, got {len(signals)} and {len(guesses)}")
    data = np.column_stack([np.asarray(y, dtype=float) for y in signals])
    ks = combinations(len(guesses), order)
    frequencies, errors = _fit_fundamentals(t, data, np.asarray(guesses, dtype=float), ks)
    part = int(SPLIT * t.size)
    first, _ = _fit_fundamentals(t[:part], data[:part], frequencies, ks)
    last, _ = _fit_fundamentals(t[-part:], data[-part:], frequencies, ks)
    spreads = np.abs(first - last)
    return FundamentalsEstimate(
        frequencies=tuple(float(f) for f in frequencies),
        uncertainties=tuple(float(u) for u in np.maximum(errors, spreads)),
        standard_errors=tuple(float(e) for e in errors),
        spreads=tuple(float(s) for s in spreads),
        resolution=2.0 * math.pi / (t[-1] - t[0]),
        closest_resonance=closest_resonance(frequencies),
    )


def closest_resonance(frequencies: Sequence[float], *, order: int = RESONANCE_ORDER) -> float:
    """min |k . Omega| over the combinations of order <= ``order`` that mix two or more
    fundamentals (a harmonic m Omega_1 alone is never near 0); inf for one fundamental."""
    ks = combinations(len(frequencies), order)
    mixed = ks[np.count_nonzero(ks, axis=1) > 1]
    return float(np.min(np.abs(mixed @ np.asarray(frequencies, dtype=float)))) if mixed.size else math.inf
