"""Spring laws and the massless series chain they form.

A chain of N springs in series with massless junctions carries one force F in every spring
(the algebraic part of the DAE, eq. (6) for N = 2)::

    c_i f_i(z_i) = F   for every i,        x = sum_i z_i,

with c_i the stiffness of spring i in units of k_e and f_i its law. Given the body
displacement x, `SeriesChain.split` finds F (hence every z_i) by a safeguarded Newton
iteration on the monotone map F -> x(F). A law is anything that satisfies `SpringLaw`; the
cubic law of the paper is `CubicSpring`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class SpringLaw(Protocol):
    """A dimensionless force law f(z) of one spring, strictly increasing, with f(0) = 0.

    Every method works elementwise on floats and on arrays. The divided differences must be
    computed without cancellation: the exact period (`harness.systems.oscillator.exact`)
    relies on them near the turning point.
    """

    def force(self, z):
        """f(z)."""
        ...

    def slope(self, z):
        """df/dz > 0."""
        ...

    def curvature(self, z):
        """d2f/dz2."""
        ...

    def potential(self, z):
        """P(z), the integral of f from 0 to z."""
        ...

    def elongation(self, f):
        """The inverse law z(f)."""
        ...

    def force_divided_difference(self, a, b):
        """(f(a) - f(b)) / (a - b)."""
        ...

    def potential_divided_difference(self, a, b):
        """(P(a) - P(b)) / (a - b)."""
        ...


def series_stiffnesses(lam: float) -> tuple[float, float]:
    """k1/k_e and k2/k_e of two springs in series with k2/k1 = lam: (1 + lam)/lam and 1 + lam.

    k_e = k1 k2/(k1 + k2) is the series stiffness, the paper's unit of stiffness.
    """
    return ((1.0 + lam) / lam, 1.0 + lam)


def spring_constants(lam: float, series_stiffness: float) -> tuple[float, float]:
    """The SI form of `series_stiffnesses`: (k1, k2) [N/m] with k2/k1 = lam and series stiffness k_e."""
    k1 = series_stiffness * (1.0 + lam) / lam
    return (k1, lam * k1)


def series_stiffness(k1: float, k2: float) -> float:
    """k_e = k1 k2 / (k1 + k2) [N/m]."""
    return k1 * k2 / (k1 + k2)


@dataclasses.dataclass(frozen=True)
class CubicSpring:
    """The law of eq. (1) in dimensionless form: f(z) = z (1 + alpha z^2), alpha >= 0."""

    alpha: float

    def force(self, z):
        return z * (1.0 + self.alpha * z * z)

    def slope(self, z):
        """df/dz."""
        return 1.0 + 3.0 * self.alpha * z * z

    def curvature(self, z):
        """d2f/dz2."""
        return 6.0 * self.alpha * z

    def potential(self, z):
        """P(z) = integral of f: z^2/2 + alpha z^4/4."""
        z2 = z * z
        return z2 * (0.5 + 0.25 * self.alpha * z2)

    def elongation(self, f):
        """The inverse law z(f), in closed form (real root of alpha z^3 + z - f = 0)."""
        if self.alpha == 0.0:
            return f * 1.0
        # z = 2/sqrt(3 alpha) sinh(asinh(3 sqrt(3 alpha) f / 2) / 3): well conditioned for all f.
        # Scalars go through math: the reference right-hand side calls this in its inner loop.
        s = math.sqrt(3.0 * self.alpha)
        if isinstance(f, (float, int)):
            return (2.0 / s) * math.sinh(math.asinh(1.5 * s * f) / 3.0)
        return (2.0 / s) * np.sinh(np.arcsinh(1.5 * s * np.asarray(f)) / 3.0)

    def force_divided_difference(self, a, b):
        """(f(a) - f(b)) / (a - b), without cancellation."""
        return 1.0 + self.alpha * (a * a + a * b + b * b)

    def potential_divided_difference(self, a, b):
        """(P(a) - P(b)) / (a - b), without cancellation."""
        return 0.5 * (a + b) * (1.0 + 0.5 * self.alpha * (a * a + b * b))


@dataclasses.dataclass(frozen=True)
class SeriesChain:
    """Springs in series between a wall and a body; junctions massless.

    Attributes
    ----------
    stiffnesses : tuple of float
        c_i = k_i / k_e.
    springs : tuple
        The laws f_i, e.g. `CubicSpring`.
    """

    stiffnesses: tuple[float, ...]
    springs: tuple[SpringLaw, ...]

    def __post_init__(self) -> None:
        if len(self.stiffnesses) != len(self.springs) or not self.springs:
            raise ValueError(
                f"stiffnesses and springs must be non-empty and of equal length, got "
                f"{len(self.stiffnesses)} and {len(self.springs)}"
            )

    @classmethod
    def cubic(cls, stiffnesses: Sequence[float], alphas: Sequence[float]) -> SeriesChain:
        return cls(tuple(float(c) for c in stiffnesses), tuple(CubicSpring(float(a)) for a in alphas))

    @classmethod
    def paper(cls, lam: float, alpha1: float, alpha2: float) -> SeriesChain:
        """The paper's two cubic springs, stiffness ratio lam = k2/k1, in units of k_e."""
        return cls.cubic(series_stiffnesses(lam), (alpha1, alpha2))

    def elongations(self, force):
        """z_i(F) for every spring, as a tuple."""
        return tuple(s.elongation(force / c) for c, s in zip(self.stiffnesses, self.springs))

    def compliance(self, elongations) -> float:
        """dx/dF = sum_i 1 / (c_i f_i'(z_i))."""
        return sum(1.0 / (c * s.slope(z)) for c, s, z in zip(self.stiffnesses, self.springs, elongations))

    def displacement(self, force):
        return sum(self.elongations(force))

    def force_at(self, x):
        """The chain force F with sum_i z_i(F) = x, elementwise for arrays.

        Newton on the monotone map F -> x(F), started from the linear guess
        F = x / sum(1/c_i), kept inside a bracket that shrinks every step (bisection where
        Newton would leave it). For hardening laws x(F) is concave for F > 0, so Newton
        converges monotonically from the linear guess and the bracket never acts. It stops
        where the residual is at the round-off of summing the elongations, or where the
        bracket has closed, or Newton's step shrunk, to a few ulp of F: then F is as exact as
        floats allow (stiff chains, e.g. lam = 1e4 or alpha = 1e8, never reach the first test).
        """
        target = np.asarray(x, dtype=float)
        force = target / sum(1.0 / c for c in self.stiffnesses)
        lo, hi = np.minimum(force, 0.0), np.maximum(force, 0.0)
        while np.any(short := self.displacement(hi) < target):
            hi = np.where(short, 2.0 * hi, hi)
        while np.any(long := self.displacement(lo) > target):
            lo = np.where(long, 2.0 * lo, lo)
        # Bisection alone halves the bracket: 2200 halvings span every float64 exponent.
        for _ in range(2200):
            z = self.elongations(force)
            residual = sum(z) - target
            hi = np.where(residual > 0.0, force, hi)
            lo = np.where(residual > 0.0, lo, force)
            step = residual / self.compliance(z)
            candidate = force - step
            candidate = np.where((candidate < lo) | (candidate > hi), 0.5 * (lo + hi), candidate)
            closed = hi - lo <= 4.0 * np.spacing(np.maximum(np.abs(lo), np.abs(hi)))
            # Newton's step below a few ulp of F: F is as exact as the elongations' round-off allows.
            settled = np.abs(step) <= 4.0 * np.spacing(np.abs(force))
            done = (np.abs(residual) <= 8.0 * np.finfo(float).eps * np.abs(target)) | closed | settled
            force = np.where(done, force, candidate)
            if np.all(done):
                return force if force.ndim else float(force)
        raise RuntimeError(f"series-chain split did not converge for x = {x!r}")

    def split(self, x):
        """(F, (z_1, ..., z_N)) for the body displacement x (scalar or array)."""
        force = self.force_at(x)
        return force, self.elongations(force)

    def potential(self, elongations) -> float:
        """U = sum_i c_i P_i(z_i), the energy stored in the chain."""
        return sum(c * s.potential(z) for c, s, z in zip(self.stiffnesses, self.springs, elongations))

    def residual(self, elongations):
        """Largest violation of the junction balance, max_i |c_i f_i(z_i) - c_N f_N(z_N)|, elementwise."""
        forces = [c * s.force(z) for c, s, z in zip(self.stiffnesses, self.springs, elongations)]
        return np.max(np.abs(np.array(forces) - forces[-1]), axis=0)

    def junction_sensitivities(self, elongations) -> tuple[float, ...]:
        """r_i = dz_i/dx along the chain: r_i = (1/(c_i f_i')) / (dx/dF)."""
        parts = [1.0 / (c * s.slope(z)) for c, s, z in zip(self.stiffnesses, self.springs, elongations)]
        total = sum(parts)
        return tuple(p / total for p in parts)

    def junction_balance(self, x: float) -> tuple[float, float, float]:
        """(z1, r1, dr1/dx) at total elongation x with massless junctions.

        r1 = dz1/dx = g1/(g1 + g2) with the compliances g_i = 1/(c_i f_i'(z_i)); written for
        the first junction of a two-spring chain.
        """
        _, z = self.split(x)
        r = self.junction_sensitivities(z)
        parts = list(zip(self.stiffnesses, self.springs, z, r))
        g = [1.0 / (c * s.slope(zi)) for c, s, zi, _ in parts]
        dg = [-s.curvature(zi) * ri / (c * s.slope(zi) ** 2) for c, s, zi, ri in parts]
        dr1 = (dg[0] * g[1] - g[0] * dg[1]) / (g[0] + g[1]) ** 2
        return z[0], r[0], dr1

    def junction_frequency(self, elongations, *, mu: float) -> float:
        """omega_j / omega of a junction of mass mu (body masses) between the first two springs.

        omega_j^2 = (c1 f1'(z1) + c2 f2'(z2)) / mu: the stiffness that holds the junction in
        place, over its mass. Largest at the turning point, where the elongations are largest.
        """
        stiffness = sum(c * s.slope(z) for c, s, z in zip(self.stiffnesses[:2], self.springs[:2], elongations[:2]))
        return math.sqrt(stiffness / mu)


@dataclasses.dataclass(frozen=True)
class TurningPoint:
    """Turning point of a motion: its energy, the chain force there, the elongations and x."""

    energy: float
    force: float
    elongations: tuple[float, ...]

    @property
    def x(self) -> float:
        return sum(self.elongations)
