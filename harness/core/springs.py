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
import functools
import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from harness.core.errors import ParameterError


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



@runtime_checkable
class MonotoneSpringLaw(SpringLaw, Protocol):
    """A `SpringLaw` that states where it is increasing, whether it is odd, and what it is.

    Every law of the harness satisfies it. A plain `SpringLaw` is taken as increasing on the
    whole line and not odd (`monotone_range`, `is_odd`): the asymmetric period is exact for odd
    laws too.
    """

    def monotone_range(self) -> tuple[float, float]:
        """(z_lo, z_hi), z_lo < 0 < z_hi: the interval around 0 where f' > 0 (ends may be infinite)."""
        ...

    def is_odd(self) -> bool:
        """True when f(-z) = -f(z): the motion is then symmetric."""
        ...

    def polynomial_coefficients(self) -> tuple[float, ...] | None:
        """(a_0, a_1, ..., a_d) of f(z) = sum_k a_k z^k for a polynomial law, else None."""
        ...

    def describe(self) -> str:
        """A short name with the parameters, e.g. ``cubic(alpha=0.8)``: used in messages and reports."""
        ...


def monotone_range(law: SpringLaw) -> tuple[float, float]:
    """``law.monotone_range()``, or the whole line for a plain `SpringLaw`."""
    return law.monotone_range() if isinstance(law, MonotoneSpringLaw) else (-math.inf, math.inf)


def is_odd(law: SpringLaw) -> bool:
    """``law.is_odd()``, or False for a plain `SpringLaw`."""
    return law.is_odd() if isinstance(law, MonotoneSpringLaw) else False


def describe(law: SpringLaw) -> str:
    """``law.describe()``, or the class name for a plain `SpringLaw`."""
    return law.describe() if isinstance(law, MonotoneSpringLaw) else type(law).__name__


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
    """The law of eq. (1) in dimensionless form: f(z) = z (1 + alpha z^2).

    alpha >= 0 hardens (the paper's springs, increasing for every z); alpha < 0 softens and is
    increasing only for |z| < 1/sqrt(3 |alpha|), where it carries |f| < 2/(3 sqrt(3 |alpha|)).
    """

    alpha: float

    def __post_init__(self) -> None:
        if not math.isfinite(self.alpha):
            raise ParameterError(f"alpha must be a finite real number, got {self.alpha!r}")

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
        """The inverse law z(f), in closed form (the root of alpha z^3 + z - f = 0 with f' > 0).

        Soft springs (alpha < 0) give NaN where |f| exceeds their largest force.
        """
        if self.alpha == 0.0:
            return f * 1.0
        scalar = isinstance(f, (float, int))
        if self.alpha > 0.0:
            # z = 2/sqrt(3 alpha) sinh(asinh(3 sqrt(3 alpha) f / 2) / 3): well conditioned for all f.
            # Scalars go through math: the reference right-hand side calls this in its inner loop.
            s = math.sqrt(3.0 * self.alpha)
            if scalar:
                return (2.0 / s) * math.sinh(math.asinh(1.5 * s * f) / 3.0)
            return (2.0 / s) * np.sinh(np.arcsinh(1.5 * s * np.asarray(f)) / 3.0)
        # The trigonometric root: with z = (2/s) sin(theta), s = sqrt(3 |alpha|), the law reads
        # f = (2/(3 s)) sin(3 theta); the increasing branch is |theta| <= pi/6.
        s = math.sqrt(-3.0 * self.alpha)
        if scalar:
            u = 1.5 * s * f
            return (2.0 / s) * math.sin(math.asin(u) / 3.0) if abs(u) <= 1.0 else math.nan
        with np.errstate(invalid="ignore"):
            return (2.0 / s) * np.sin(np.arcsin(1.5 * s * np.asarray(f)) / 3.0)

    def force_divided_difference(self, a, b):
        """(f(a) - f(b)) / (a - b), without cancellation."""
        return 1.0 + self.alpha * (a * a + a * b + b * b)

    def potential_divided_difference(self, a, b):
        """(P(a) - P(b)) / (a - b), without cancellation."""
        return 0.5 * (a + b) * (1.0 + 0.5 * self.alpha * (a * a + b * b))

    def monotone_range(self) -> tuple[float, float]:
        """(-inf, inf) for alpha >= 0, else |z| < 1/sqrt(3 |alpha|) (where f' = 0)."""
        if self.alpha >= 0.0:
            return (-math.inf, math.inf)
        bound = 1.0 / math.sqrt(-3.0 * self.alpha)
        return (-bound, bound)

    def is_odd(self) -> bool:
        return True

    def polynomial_coefficients(self) -> tuple[float, ...]:
        return (0.0, 1.0, 0.0, self.alpha)

    def describe(self) -> str:
        return f"cubic(alpha={self.alpha:g})"


def force_range(law: SpringLaw) -> tuple[float, float]:
    """(f(z_lo), f(z_hi)) at the ends of ``law.monotone_range()``: the forces its inverse covers.

    An infinite end carries an unbounded force (a law increasing on the whole line is unbounded
    or saturates; for the latter the inverse fails only where f rounds to its limit).
    """
    lo, hi = monotone_range(law)
    return (
        -math.inf if math.isinf(lo) else float(law.force(lo)),
        math.inf if math.isinf(hi) else float(law.force(hi)),
    )


@dataclasses.dataclass(frozen=True)
class RangeEnd:
    """One end of a chain's monotone range: where its first spring reaches the end of its own.

    Attributes
    ----------
    force : float
        The chain force there (+-inf when no spring's range ends on this side).
    spring : int or None
        Index (0-based) of the spring that reaches its bound there, None when unbounded.
    elongation : float
        That spring's bound z (+-inf when unbounded).
    displacement : float
        The body displacement x there, sum of the elongations (+-inf when unbounded).
    potential : float
        The chain energy U there (inf when unbounded).
    """

    force: float
    spring: int | None
    elongation: float
    displacement: float
    potential: float

    @property
    def bounded(self) -> bool:
        return self.spring is not None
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

    def is_odd(self) -> bool:
        """True when every law is odd: the motion is then symmetric, x_min = -x_max."""
        return all(is_odd(spring) for spring in self.springs)

    def describe(self) -> str:
        """e.g. ``2.25 cubic(alpha=1) + 1.8 linear``: each stiffness c_i and law."""
        return " + ".join(f"{c:g} {describe(spring)}" for c, spring in zip(self.stiffnesses, self.springs))

    def linear_stiffness(self) -> float:
        """The chain's stiffness at rest, 1 / sum_i 1/(c_i f_i'(0)), in units of k_e (1 for the paper)."""
        return 1.0 / sum(1.0 / (c * float(s.slope(0.0))) for c, s in zip(self.stiffnesses, self.springs))

    def range_ends(self) -> tuple[RangeEnd, RangeEnd]:
        """(lower, upper): the ends of the chain forces where every spring is increasing.

        The chain force F needs every spring within its monotone range, so each side ends where
        the first spring, the one with the smallest |c_i f_i(z_i bound)|, reaches its bound.
        The displacement there takes that spring's bound itself, not its inverse law at the bound
        (which may round to NaN just past it).
        """
        return self._range_ends

    @functools.cached_property
    def _range_ends(self) -> tuple[RangeEnd, RangeEnd]:
        return tuple(self._range_end(side) for side in (0, 1))

    def _range_end(self, side: int) -> RangeEnd:
        sign = 1.0 if side else -1.0
        forces = [c * force_range(spring)[side] for c, spring in zip(self.stiffnesses, self.springs)]
        index = min(range(len(forces)), key=lambda i: sign * forces[i])
        if math.isinf(forces[index]):
            return RangeEnd(sign * math.inf, None, sign * math.inf, sign * math.inf, math.inf)
        force = forces[index]
        bound = monotone_range(self.springs[index])[side]
        elongations = list(self.elongations(force))
        for i, f in enumerate(forces):
            if f == force:
                elongations[i] = monotone_range(self.springs[i])[side]
        return RangeEnd(force, index, bound, float(sum(elongations)), float(self.potential(elongations)))

    def require_within_range(self, name: str, value, *, bound: str) -> None:
        """Raise `ParameterError` unless ``value`` lies strictly inside the chain's range.

        ``bound`` names the signed `RangeEnd` field ``value`` is compared with (``"displacement"``
        or ``"force"``); the message names the spring that bounds it and its bound z.
        """
        value = np.asarray(value, dtype=float)
        for end in self.range_ends():
            limit = getattr(end, bound)
            if not end.bounded:
                continue
            upper = limit > 0.0
            if np.any(value >= limit if upper else value <= limit):
                worst = float(np.max(value) if upper else np.min(value))
                raise ParameterError(
                    f"{name} must be {'<' if upper else '>'} {limit:.17g}, where spring {end.spring + 1} "
                    f"({describe(self.springs[end.spring])}) reaches the end of its monotone range at z = {end.elongation:.17g}, "
                    f"got {worst!r}"
                )

    def force_at(self, x):
        """The chain force F with sum_i z_i(F) = x, elementwise for arrays.

        Newton on the monotone map F -> x(F), started from the linear guess
        F = x / sum(1/(c_i f_i'(0))), kept inside a bracket that shrinks every step (bisection where
        Newton would leave it). For hardening laws x(F) is concave for F > 0, so Newton
        converges monotonically from the linear guess and the bracket never acts. It stops
        where the residual is at the round-off of summing the elongations, or where the
        bracket has closed, or Newton's step shrunk, to a few ulp of F: then F is as exact as
        floats allow (stiff chains, e.g. lam = 1e4 or alpha = 1e8, never reach the first test).
        Laws with a bounded monotone range (soft cubics, user laws) keep the bracket inside it;
        an x beyond the chain's range raises `ParameterError` with the bound.
        """
        target = np.asarray(x, dtype=float)
        lower, upper = self.range_ends()
        force = target / sum(1.0 / (c * s.slope(0.0)) for c, s in zip(self.stiffnesses, self.springs))
        if lower.bounded or upper.bounded:
            self.require_within_range("x", target, bound="displacement")
            # Start inside the range even where the linear guess is not.
            force = np.clip(force, 0.5 * lower.force, 0.5 * upper.force)
        lo, hi = np.minimum(force, 0.0), np.maximum(force, 0.0)
        # Beyond a bounded end the displacement is NaN: the doubling stops at the end itself.
        while np.any(short := self.displacement(hi) < target):
            hi = np.where(short, np.minimum(2.0 * hi, upper.force), hi)
        while np.any(long := self.displacement(lo) > target):
            lo = np.where(long, np.maximum(2.0 * lo, lower.force), lo)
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


@dataclasses.dataclass(frozen=True)
class TurningPoint:
    """Turning point of a motion: its energy, the chain force there, the elongations and x.

    Attributes
    ----------
    energy, force : float
        E of the motion and the chain force F_max > 0 at its upper turning point.
    elongations : tuple of float
        z_i(F_max).
    lower : TurningPoint or None
        The turning point at F_min < 0 of an asymmetric motion (a law that is not odd), of the
        same energy; None when the motion is symmetric, x_min = -x_max.
    """

    energy: float
    force: float
    elongations: tuple[float, ...]
    lower: TurningPoint | None = None

    @property
    def x(self) -> float:
        return sum(self.elongations)

    @property
    def x_min(self) -> float:
        """The lower turning point's x, -x for a symmetric motion."""
        return -self.x if self.lower is None else self.lower.x

    @property
    def least_elongations(self) -> tuple[float, ...]:
        """Each spring's least elongation over the motion: the lower turning point's, minus its
        amplitude for a symmetric motion."""
        return tuple(-z for z in self.elongations) if self.lower is None else self.lower.elongations


# --- the massless junctions of a chain ---------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class JunctionBalance:
    """The massless junctions at body displacement x (elementwise for arrays of x).

    Junction k (k = 1..N-1) sits between springs k and k+1, at y_k = z_1 + ... + z_k from its rest
    position, where every spring carries the chain force F.

    Attributes
    ----------
    force : float or ndarray
        F.
    elongations : tuple
        z_i, i = 1..N.
    positions : tuple
        y_k.
    sensitivities : tuple
        s_k = dy_k/dx = G_k / (G_k + H_k), with the compliances g_i = 1/(c_i f_i'(z_i)) summed on
        either side of the junction, G_k = g_1 + ... + g_k and H_k = g_(k+1) + ... + g_N.
    curvatures : tuple
        ds_k/dx = (G_k' H_k - G_k H_k') / (G_k + H_k)^2 (' = d/dx).
    """

    force: object
    elongations: tuple
    positions: tuple
    sensitivities: tuple
    curvatures: tuple


def junction_balance(chain: SeriesChain, x) -> JunctionBalance:
    """Where the massless junctions of ``chain`` sit at body displacement x, and how they move with it.

    For two springs: z_1, r_1 = dz_1/dx and dr_1/dx of the paper's junction.
    """
    force, z = chain.split(x)
    r = chain.junction_sensitivities(z)
    parts = list(zip(chain.stiffnesses, chain.springs, z, r))
    g = [1.0 / (c * s.slope(zi)) for c, s, zi, _ in parts]
    dg = [-s.curvature(zi) * ri / (c * s.slope(zi) ** 2) for c, s, zi, ri in parts]
    positions, sensitivities, curvatures = [], [], []
    for k in range(1, len(z)):
        wall_side, body_side = sum(g[:k]), sum(g[k:])
        wall_rate, body_rate = sum(dg[:k]), sum(dg[k:])
        positions.append(sum(z[:k]))
        sensitivities.append(wall_side / (wall_side + body_side))
        curvatures.append((wall_rate * body_side - wall_side * body_rate) / (wall_side + body_side) ** 2)
    return JunctionBalance(force, tuple(z), tuple(positions), tuple(sensitivities), tuple(curvatures))


def junction_stiffnesses(chain: SeriesChain, elongations) -> tuple:
    """kappa_i = c_i f_i'(z_i): spring i's stiffness at its elongation (units of k_e)."""
    return tuple(c * s.slope(z) for c, s, z in zip(chain.stiffnesses, chain.springs, elongations))


def junction_frequency(chain: SeriesChain, elongations, *, mu: float) -> float:
    """omega_j / omega of the fastest junction mode, junctions of mass mu (body masses) held at
    these elongations, the body fixed: sqrt(largest eigenvalue of K / mu).

    K is the junctions' stiffness matrix, tridiagonal: K_kk = kappa_k + kappa_(k+1), K_k,k+1 =
    -kappa_(k+1) (`junction_stiffnesses`). One junction (N = 2): omega_j^2 = (kappa_1 + kappa_2)/mu,
    the entry itself.
    """
    kappa = junction_stiffnesses(chain, elongations)
    if len(kappa) < 2:
        raise ValueError(f"a chain of {len(kappa)} spring has no junction")
    if len(kappa) == 2:
        largest = kappa[0] + kappa[1]
    else:
        from scipy.linalg import eigvalsh_tridiagonal  # scipy only where a chain has two junctions or more

        diagonal = np.add(kappa[:-1], kappa[1:])
        largest = float(eigvalsh_tridiagonal(diagonal, -np.asarray(kappa[1:-1]))[-1])
    return math.sqrt(largest / mu)
