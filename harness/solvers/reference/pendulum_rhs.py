"""The pendulum's reference right-hand side compiled by numba, for chains of cubic springs.

`harness.systems.pendulum.equations.reduced_rhs` is the definition: plain Python, any spring
law, ~13.6 us a call, which is 40 % of a Fig. 6 reference solve (28 622 calls in 1.0 s). This
module repeats it operation by operation for `CubicSpring` chains (the same libm calls, the same
order of every sum and product, no fast-math), so that it returns the same bits; scipy's DOP853
still drives it. tests/test_pendulum_reference.py checks the two bit for bit, in one process.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numba
import numpy as np

from harness.core.springs import CubicSpring, SeriesChain


@numba.njit(cache=True, error_model="numpy")
def _cubic_rhs(y, stiffnesses, alphas, roots, rest_radius, static_sum, w2):
    """(dF, dv, dphi, domega) of `reduced_rhs` for cubic springs; roots[i] = sqrt(3 |alpha_i|)."""
    force, v, phi, omega = y[0], y[1], y[2], y[3]
    # sum() in Python starts from the integer 0, and 0 + z is z exactly: start from the first term.
    elongation_sum = 0.0
    compliance = 0.0
    for i in range(stiffnesses.shape[0]):
        f = force / stiffnesses[i]
        alpha, s = alphas[i], roots[i]
        if alpha == 0.0:
            z = f * 1.0
        elif alpha > 0.0:
            z = (2.0 / s) * math.sinh(math.asinh(1.5 * s * f) / 3.0)
        else:
            u = 1.5 * s * f
            z = (2.0 / s) * math.sin(math.asin(u) / 3.0) if abs(u) <= 1.0 else math.nan
        elongation_sum = z if i == 0 else elongation_sum + z
        term = 1.0 / (stiffnesses[i] * (1.0 + 3.0 * alpha * z * z))
        compliance = term if i == 0 else compliance + term
    radius = rest_radius + elongation_sum - static_sum
    return (
        v / compliance,
        radius * omega * omega + w2 * math.cos(phi) - force,
        omega,
        -(2.0 * v * omega + w2 * math.sin(phi)) / radius,
    )


def compiled_rhs(chain: SeriesChain, w: float, rest_radius: float) -> Callable[[float, np.ndarray], tuple] | None:
    """The compiled twin of ``reduced_rhs(chain, w, rest_radius)``, or None when a spring of
    ``chain`` is not a `CubicSpring` (its law then runs in Python)."""
    if not all(type(spring) is CubicSpring for spring in chain.springs):
        return None
    stiffnesses = np.array(chain.stiffnesses, dtype=float)
    alphas = np.array([spring.alpha for spring in chain.springs], dtype=float)
    roots = np.sqrt(3.0 * np.abs(alphas))
    w2 = w * w
    static_sum = chain.displacement(w2)

    def rhs(_tau: float, y: np.ndarray) -> tuple:
        return _cubic_rhs(y, stiffnesses, alphas, roots, rest_radius, static_sum, w2)

    return rhs
