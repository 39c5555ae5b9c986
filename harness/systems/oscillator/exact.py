"""Exact results of the massless series-chain oscillator: energy, amplitude, period by quadrature.

The motion is conservative: E = v^2/2 + U(F), with U(F) = sum_i c_i P_i(z_i(F)) the energy of
the chain at force F (units of k_e L^2, time tau). For odd laws it is symmetric, so the period
is four times the quarter period from x = 0 to the amplitude. With F = F_max sin(theta),

    T = 4 int_0^{pi/2} X'(F) sqrt(F_max (1 + sin theta) / (2 G)) d theta,
    G = (U(F_max) - U(F)) / (F_max - F) = sum_i P_i[Z_i, z_i] / f_i[Z_i, z_i],

where X'(F) = dx/dF, Z_i = z_i(F_max) and [a, b] are divided differences. Both factors are
smooth on the closed interval, so the endpoint singularity of the usual energy integral is
gone and Gauss-Kronrod quadrature reaches machine precision. No difference of nearly equal
energies is ever formed.

A law that is not odd (e.g. f = z + 0.3 z^2 + z^3) gives an asymmetric motion between the
turning points F_min < 0 < F_max of equal energy, U(F_min) = U(F_max) = E (`TurningPoint.lower`).
With F = m + h sin(theta), m and h the midpoint and half width of [F_min, F_max], theta in
[-pi/2, pi/2], E - U(F) = (F_max - F)(F - F_min) H(F) has both zeros factored out:

    T = 2 int_{-pi/2}^{pi/2} X'(F) / sqrt(2 H) d theta,     H = (G_+ + G_-) / (F_max - F_min),
    G_+ = U[F_max, F] = sum_i P_i[Z_i^+, z_i] / f_i[Z_i^+, z_i],   G_- = -U[F_min, F] (the same at Z_i^-),

both G's >= 0, so H is free of cancellation. For odd laws it gives the quarter-period form's
period to round-off; the quarter-period form stays their path.

A law with a bounded monotone range (soft cubic, user laws) admits only motions whose turning
points keep every spring inside it; `turning_point` refuses others with the bound.

A junction of mass mu (fraction of the body's mass) that stays on the slow manifold adds the
kinetic energy mu s^2 xdot^2 / 2 with s = dz_1/dx (the displacement of the junction per unit
body displacement), so the slow motion has the effective mass 1 + mu s(x)^2 and the period

    T_mu = 4 int_0^{x_max} sqrt(1 + mu s^2) dx / sqrt(2 (E - U)) = T (1 + mu <s^2>/2 + O(mu^2)),

with <.> the time average over a period: the junction's inertia lowers the slow frequency by
mu <s^2> / 2 to first order. That is the modelling error of a tiny-mass junction.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
from scipy import integrate, optimize

from harness.core.errors import ParameterError
from harness.core.springs import RangeEnd, SeriesChain, TurningPoint, describe
from harness.systems.oscillator.equations import massless_energy


def chain_energy_at_force(chain: SeriesChain, force: float) -> float:
    return chain.potential(chain.elongations(force))


def _energy_root(chain: SeriesChain, total: float, end: RangeEnd) -> float:
    """The force F on the side of ``end`` (F > 0 for the upper end) with U(F) = ``total``.

    Raises `ParameterError` with the bound when the energy reaches beyond the chain's
    monotone range on that side.
    """
    sign = 1.0 if end.force > 0.0 else -1.0
    if end.bounded and not total < end.potential:
        raise ParameterError(
            f"the energy must be < {end.potential:.17g}, the energy at which spring {end.spring + 1} "
            f"({describe(chain.springs[end.spring])}) reaches the end of its monotone range at z = {end.elongation:.17g} "
            f"(x = {end.displacement:.17g}), got {total!r}"
        )
    hi = min(math.sqrt(2.0 * total), abs(end.force))
    while chain_energy_at_force(chain, sign * hi) < total:
        # A bounded end holds more energy than the motion (checked above): the doubling stops there.
        hi = min(2.0 * hi, abs(end.force))
    bracket = (0.0, hi) if sign > 0.0 else (-hi, 0.0)
    force = optimize.brentq(lambda f: chain_energy_at_force(chain, f) - total, *bracket, xtol=1e-300, rtol=1e-15)
    # One Newton polish: dU/dF = F X'(F).
    elongations = chain.elongations(force)
    return force - (chain.potential(elongations) - total) / (force * chain.compliance(elongations))


def turning_point(chain: SeriesChain, *, x0: float, v0: float) -> TurningPoint:
    """The turning point F_max > 0 with U(F_max) = E(x0, v0), and F_min < 0 for a law that is not odd.

    Raises
    ------
    ParameterError
        x0 or the motion's turning points beyond the chain's monotone range (a soft or user law):
        the message names the spring and the bound.
    """
    total = massless_energy(chain, x0, v0)
    if not total > 0.0:
        raise ValueError(f"energy must be > 0 (some motion), got {total!r}")
    lower, upper = chain.range_ends()
    force = _energy_root(chain, total, upper)
    point = TurningPoint(energy=total, force=force, elongations=chain.elongations(force))
    if chain.is_odd():
        return point
    low = _energy_root(chain, total, lower)
    return dataclasses.replace(point, lower=TurningPoint(energy=total, force=low, elongations=chain.elongations(low)))


def junction_kinetic_excess(chain: SeriesChain, elongations):
    """sum_k s_k^2, s_k = d(position of junction k)/dx on the slow manifold: the effective mass of
    the slow motion is 1 + mu times this. Elementwise when the elongations are arrays."""
    junction_positions_rate = np.cumsum(np.asarray(chain.junction_sensitivities(elongations))[:-1], axis=0)
    return np.sum(junction_positions_rate**2, axis=0)


def _quarter_period_density(chain: SeriesChain, turning: TurningPoint, theta: float) -> tuple[float, tuple]:
    """(dtau/dtheta of the massless motion, elongations) at F = F_max sin(theta)."""
    s = math.sin(theta)
    z = chain.elongations(turning.force * s)
    g = sum(
        spring.potential_divided_difference(zm, zi) / spring.force_divided_difference(zm, zi)
        for spring, zm, zi in zip(chain.springs, turning.elongations, z)
    )
    return chain.compliance(z) * math.sqrt(turning.force * (1.0 + s) / (2.0 * g)), z


def _half_period_density(chain: SeriesChain, turning: TurningPoint, theta: float) -> tuple[float, tuple]:
    """(dtau/dtheta, elongations) at F = m + h sin(theta) between the turning points of an asymmetric motion.

    m and h are the midpoint and half width of [F_min, F_max]. E - U(F) = (F_max - F)(F - F_min) H
    with H = (G_+ + G_-) / (F_max - F_min) smooth and positive, G_+ = U[F_max, F] and
    G_- = -U[F_min, F] (module docstring), so dtau/dtheta = X'(F) / sqrt(2 H).
    """
    upper, lower = turning, turning.lower
    middle, half = 0.5 * (upper.force + lower.force), 0.5 * (upper.force - lower.force)
    z = chain.elongations(middle + half * math.sin(theta))

    def divided(ends) -> float:
        return sum(
            spring.potential_divided_difference(ze, zi) / spring.force_divided_difference(ze, zi)
            for spring, ze, zi in zip(chain.springs, ends, z)
        )

    h = (divided(upper.elongations) - divided(lower.elongations)) / (upper.force - lower.force)
    return chain.compliance(z) / math.sqrt(2.0 * h), z


#: Breaks of the fallback quadrature in u (theta = start + width u^3): a half decade each down to 1e-8.
_FALLBACK_BREAKS = (0.0, *(10.0 ** (k / 2) for k in range(-16, 0)), 1.0)


def _layer_integral(function, start: float, end: float) -> float:
    """The integral of ``function`` over theta from ``start`` (a layer) to ``end``, to ~1e-14 relative.

    Far into the cubic regime (amplitudes ~1e3 L) the integrand has a layer of width
    ~F_lin/F_max at F = 0 (theta = start) where X'(F) switches from the linear compliance to
    ~F^(-2/3); plain Gauss-Kronrod then stalls at 1e-11 and warns. There the integral is taken
    in u with theta = start + (end - start) u^3, which turns the growth into a bounded
    integrand, over half-decade pieces of u (measured at z0 = 1e3, fig2b springs: 3e-16 from a
    finer split, where the plain form was off by 7.5e-12).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("error", integrate.IntegrationWarning)
        try:
            value, _ = integrate.quad(function, start, end, epsabs=0.0, epsrel=2e-14, limit=200)
            return value
        except integrate.IntegrationWarning:
            pass
    width = end - start

    def substituted(u: float) -> float:
        # 1.5 (2 width) = 3 width exactly; written so that [0, pi/2] repeats the quarter-period form.
        return function(start + width * u**3) * 1.5 * (2.0 * width) * u * u

    with warnings.catch_warnings():
        # Each piece is smooth; a piece that still reports round-off is at 1e-15 already.
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        return sum(
            integrate.quad(substituted, a, b, epsabs=0.0, epsrel=2e-14, limit=500)[0]
            for a, b in zip(_FALLBACK_BREAKS[:-1], _FALLBACK_BREAKS[1:])
        )


def _time_integral(chain: SeriesChain, turning: TurningPoint, weight=None) -> float:
    """int of weight(z(tau)) over one period of the massless motion (the period when ``weight`` is None).

    A symmetric motion integrates four quarter periods (F = F_max sin theta); an asymmetric one
    twice the passage from F_min to F_max, split at F = 0, where the layer of X'(F) sits.
    """
    if turning.lower is None:
        density_at = _quarter_period_density
    else:
        density_at = _half_period_density

    def integrand(theta: float) -> float:
        density, z = density_at(chain, turning, theta)
        return density if weight is None else density * weight(z)

    if turning.lower is None:
        return 4.0 * _layer_integral(integrand, 0.0, 0.5 * math.pi)
    layer = math.asin(-(turning.force + turning.lower.force) / (turning.force - turning.lower.force))
    return 2.0 * (_layer_integral(integrand, layer, 0.5 * math.pi) - _layer_integral(integrand, layer, -0.5 * math.pi))


def period(chain: SeriesChain, turning: TurningPoint, *, junction_mass: float = 0.0) -> float:
    """Period of the free motion through the turning point ``turning`` (see module docstring).

    Parameters
    ----------
    chain : SeriesChain
        The springs; odd laws give a symmetric motion, others one between two turning points.
    turning : TurningPoint
        From `turning_point` (with ``lower`` set for an asymmetric motion).
    junction_mass : float
        mu >= 0; 0 gives the exact period of the massless DAE, mu > 0 the adiabatic period of
        junctions of mass mu each on the slow manifold.
    """
    if junction_mass == 0.0:
        return _time_integral(chain, turning)
    return _time_integral(chain, turning, lambda z: math.sqrt(1.0 + junction_mass * junction_kinetic_excess(chain, z)))


def mean_junction_rate_squared(chain: SeriesChain, turning: TurningPoint) -> float:
    """<s^2>, the time average over a period; T_mu / T = 1 + mu <s^2> / 2 + O(mu^2)."""
    return _time_integral(chain, turning, lambda z: junction_kinetic_excess(chain, z)) / _time_integral(chain, turning)


def junction_inertia_time_scale(chain: SeriesChain, turning: TurningPoint, *, mu: float) -> float:
    """T_mu / T: how much slower the slow motion runs with junctions of mass mu."""
    return period(chain, turning, junction_mass=mu) / period(chain, turning)
