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

A junction of mass mu (fraction of the body's mass) that stays on the slow manifold adds the
kinetic energy mu s^2 xdot^2 / 2 with s = dz_1/dx (the displacement of the junction per unit
body displacement), so the slow motion has the effective mass 1 + mu s(x)^2 and the period

    T_mu = 4 int_0^{x_max} sqrt(1 + mu s^2) dx / sqrt(2 (E - U)) = T (1 + mu <s^2>/2 + O(mu^2)),

with <.> the time average over a period: the junction's inertia lowers the slow frequency by
mu <s^2> / 2 to first order. That is the modelling error of a tiny-mass junction.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy import integrate, optimize

from harness.core.springs import SeriesChain, TurningPoint
from harness.systems.oscillator.equations import massless_energy


def chain_energy_at_force(chain: SeriesChain, force: float) -> float:
    return chain.potential(chain.elongations(force))


def turning_point(chain: SeriesChain, *, x0: float, v0: float) -> TurningPoint:
    """The turning point F_max > 0 with U(F_max) = E(x0, v0)."""
    total = massless_energy(chain, x0, v0)
    if not total > 0.0:
        raise ValueError(f"energy must be > 0 (some motion), got {total!r}")
    hi = math.sqrt(2.0 * total)
    while chain_energy_at_force(chain, hi) < total:
        hi *= 2.0
    force = optimize.brentq(lambda f: chain_energy_at_force(chain, f) - total, 0.0, hi, xtol=1e-300, rtol=1e-15)
    # One Newton polish: dU/dF = F X'(F).
    elongations = chain.elongations(force)
    force -= (chain.potential(elongations) - total) / (force * chain.compliance(elongations))
    return TurningPoint(energy=total, force=force, elongations=chain.elongations(force))


def _junction_kinetic_excess(chain: SeriesChain, elongations) -> float:
    """sum_k s_k^2, s_k = d(position of junction k)/dx on the slow manifold."""
    junction_positions_rate = np.cumsum(chain.junction_sensitivities(elongations)[:-1])
    return float(np.sum(junction_positions_rate**2))


def _quarter_period_density(chain: SeriesChain, turning: TurningPoint, theta: float) -> tuple[float, tuple]:
    """(dtau/dtheta of the massless motion, elongations) at F = F_max sin(theta)."""
    s = math.sin(theta)
    z = chain.elongations(turning.force * s)
    g = sum(
        spring.potential_divided_difference(zm, zi) / spring.force_divided_difference(zm, zi)
        for spring, zm, zi in zip(chain.springs, turning.elongations, z)
    )
    return chain.compliance(z) * math.sqrt(turning.force * (1.0 + s) / (2.0 * g)), z


#: Breaks of the fallback quadrature in u (theta = pi/2 u^3): a half decade each down to 1e-8.
_FALLBACK_BREAKS = (0.0, *(10.0 ** (k / 2) for k in range(-16, 0)), 1.0)


def _quarter_integral(function) -> float:
    """The integral of ``function`` over theta in [0, pi/2], to ~1e-14 relative.

    Far into the cubic regime (amplitudes ~1e3 L) the integrand has a layer of width
    ~F_lin/F_max at theta = 0 where X'(F) switches from the linear compliance to ~F^(-2/3); plain
    Gauss-Kronrod then stalls at 1e-11 and warns. There the integral is taken in u with
    theta = (pi/2) u^3, which turns the theta^(-2/3) growth into a bounded integrand, over
    half-decade pieces of u (measured at z0 = 1e3, fig2b springs: 3e-16 from a finer split,
    where the plain form was off by 7.5e-12).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("error", integrate.IntegrationWarning)
        try:
            value, _ = integrate.quad(function, 0.0, 0.5 * math.pi, epsabs=0.0, epsrel=2e-14, limit=200)
            return value
        except integrate.IntegrationWarning:
            pass

    def substituted(u: float) -> float:
        return function(0.5 * math.pi * u**3) * 1.5 * math.pi * u * u

    with warnings.catch_warnings():
        # Each piece is smooth; a piece that still reports round-off is at 1e-15 already.
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        return sum(
            integrate.quad(substituted, a, b, epsabs=0.0, epsrel=2e-14, limit=500)[0]
            for a, b in zip(_FALLBACK_BREAKS[:-1], _FALLBACK_BREAKS[1:])
        )


def period(chain: SeriesChain, turning: TurningPoint, *, junction_mass: float = 0.0) -> float:
    """Period of the free motion through the turning point ``turning`` (see module docstring).

    Parameters
    ----------
    chain : SeriesChain
        The springs; their laws must be odd (the motion is then symmetric).
    turning : TurningPoint
        From `turning_point`.
    junction_mass : float
        mu >= 0; 0 gives the exact period of the massless DAE, mu > 0 the adiabatic period of
        junctions of mass mu each on the slow manifold.
    """

    def integrand(theta: float) -> float:
        density, z = _quarter_period_density(chain, turning, theta)
        if junction_mass == 0.0:
            return density
        return density * math.sqrt(1.0 + junction_mass * _junction_kinetic_excess(chain, z))

    return 4.0 * _quarter_integral(integrand)


def mean_junction_rate_squared(chain: SeriesChain, turning: TurningPoint) -> float:
    """<s^2>, the time average over a period; T_mu / T = 1 + mu <s^2> / 2 + O(mu^2)."""

    def weighted(theta: float) -> float:
        density, z = _quarter_period_density(chain, turning, theta)
        return density * _junction_kinetic_excess(chain, z)

    return _quarter_integral(weighted) / _quarter_integral(lambda theta: _quarter_period_density(chain, turning, theta)[0])


def junction_inertia_time_scale(chain: SeriesChain, turning: TurningPoint, *, mu: float) -> float:
    """T_mu / T: how much slower the slow motion runs with junctions of mass mu."""
    return period(chain, turning, junction_mass=mu) / period(chain, turning)
