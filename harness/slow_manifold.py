"""Slow manifolds of the tiny-mass junction models: where a junction of mass mu must start.

Pure numerics (no MuJoCo): the massless chain fixes the junction by force balance; to first
order in mu the junction sits off the balance by delta, the offset whose force imbalance gives
it the acceleration the slow motion demands. The pendulum's turning point for the timestep
rule lives here too, so that a run is refused before MuJoCo is imported.
"""

from __future__ import annotations

import dataclasses
import functools
import math

from scipy import optimize

from harness import exact
from harness.mujoco_options import junction_frequency_max
from harness.params import OscillatorParams
from harness.pendulum_params import PendulumParams, PendulumState
from harness.springs import SeriesChain


def junction_balance(chain: SeriesChain, x: float) -> tuple[float, float, float]:
    """(z1, r1, dr1/dx) of a two-spring chain with total elongation x, junction massless.

    r1 = dz1/dx = g1/(g1+g2) with the compliances g_i = 1/(c_i f_i'(z_i)).
    """
    _, z = chain.split(x)
    r = chain.junction_sensitivities(z)
    parts = list(zip(chain.stiffnesses, chain.springs, z, r))
    g = [1.0 / (c * s.slope(zi)) for c, s, zi, _ in parts]
    dg = [-s.curvature(zi) * ri / (c * s.slope(zi) ** 2) for c, s, zi, ri in parts]
    dr1 = (dg[0] * g[1] - g[0] * dg[1]) / (g[0] + g[1]) ** 2
    return z[0], r[0], dr1


@dataclasses.dataclass(frozen=True)
class OscillatorManifold:
    """The massless chain and its first-order correction for a junction of mass mu."""

    params: OscillatorParams
    mu: float

    @functools.cached_property
    def chain(self) -> SeriesChain:
        return SeriesChain.cubic(self.params.stiffnesses, self.params.alphas)

    def balance(self, x: float) -> tuple[float, float, float]:
        """(z1, r1, dr1/dx) on the massless manifold at x."""
        return junction_balance(self.chain, x)

    def acceleration(self, x: float) -> float:
        """x'' = -(1 + lam) f2(z2) = -F on the manifold."""
        return -self.chain.force_at(x)

    def shift(self, x: float, v: float) -> float:
        """delta: the z1 offset (x fixed) whose force imbalance gives the junction a1 = d2 z1/dtau2."""
        lam = self.params.lam
        z1, r1, dr1 = self.balance(x)
        z2 = x - z1
        a1 = r1 * self.acceleration(x) + dr1 * v * v
        spring1, spring2 = self.chain.springs
        stiffness = spring1.slope(z1) + lam * spring2.slope(z2)
        return -self.mu * lam * a1 / ((1.0 + lam) * stiffness)

    def z1(self, x: float, v: float) -> float:
        """z1 on the slow manifold to first order in mu."""
        return self.balance(x)[0] + self.shift(x, v)

    def start(self, x0: float, v0: float, correct: bool) -> tuple[float, float]:
        """(z1, z1') of the junction at tau = 0."""
        z1, r1, _ = self.balance(x0)
        rate = r1 * v0
        if correct:
            # d(delta)/dtau along the massless flow (x' = v, v' = x''); delta is O(mu), so a
            # central difference with this step is accurate to O(mu eps^2).
            eps = 1e-5
            a0 = self.acceleration(x0)
            rate += (self.shift(x0 + eps * v0, v0 + eps * a0) - self.shift(x0 - eps * v0, v0 - eps * a0)) / (2 * eps)
            z1 += self.shift(x0, v0)
        return z1, rate


@dataclasses.dataclass(frozen=True)
class PendulumManifold:
    """The massless pendulum and the first-order slow manifold of a junction of mass mu."""

    params: PendulumParams
    mu: float

    @functools.cached_property
    def chain(self) -> SeriesChain:
        return self.params.chain

    @functools.cached_property
    def static(self) -> tuple[float, float]:
        return self.params.static_elongations

    def flow(self, u: float, v: float, phi: float, omega: float) -> tuple[float, float, float, float]:
        """d/dtau of (u, u', phi, phi') of the massless pendulum."""
        w2 = self.params.w**2
        r = 1.0 + u
        force = self.chain.force_at(sum(self.static) + u)
        return v, r * omega * omega + w2 * math.cos(phi) - force, omega, -(2.0 * v * omega + w2 * math.sin(phi)) / r

    def balance(self, u: float) -> tuple[float, float, float]:
        """(z1b, r1, dr1/du): the junction deviation by force balance and its sensitivities."""
        total1, r1, dr1 = junction_balance(self.chain, sum(self.static) + u)
        return total1 - self.static[0], r1, dr1

    def shift(self, u: float, v: float, phi: float, omega: float) -> float:
        """delta, the O(mu) junction offset at fixed u (module docstring)."""
        w2 = self.params.w**2
        z1, r1, dr1 = self.balance(u)
        total1 = self.static[0] + z1
        total2 = sum(self.static) + u - total1
        (c1, c2), (spring1, spring2) = self.chain.stiffnesses, self.chain.springs
        junction_radius = self.params.rest_lengths[0] + total1
        accel = self.flow(u, v, phi, omega)[1]
        a1 = r1 * accel + dr1 * v * v
        stiffness = c1 * spring1.slope(total1) + c2 * spring2.slope(total2)
        return self.mu * (w2 * math.cos(phi) + junction_radius * omega * omega - a1) / stiffness

    def z1(self, u: float, v: float, phi: float, omega: float) -> float:
        """z1 on the slow manifold to first order in mu."""
        return self.balance(u)[0] + self.shift(u, v, phi, omega)

    def start(self, state: PendulumState, correct: bool) -> tuple[float, float]:
        """(z1, z1') of the junction at tau = 0."""
        y = (state.z0, state.v0, state.phi0, state.omega0)
        z1, r1, _ = self.balance(state.z0)
        rate = r1 * state.v0
        if correct:
            # delta is O(mu): a central difference of step eps along the flow is accurate to
            # O(mu eps^2).
            eps = 1e-5
            dy = self.flow(*y)
            ahead = [a + eps * b for a, b in zip(y, dy)]
            behind = [a - eps * b for a, b in zip(y, dy)]
            rate += (self.shift(*ahead) - self.shift(*behind)) / (2.0 * eps)
            z1 += self.shift(*y)
        return z1, rate

    def energy(self, state: PendulumState) -> float:
        """E of the massless pendulum (mu = 0) in this state."""
        w2 = self.params.w**2
        r = 1.0 + state.z0
        _, z = self.chain.split(sum(self.static) + state.z0)
        kinetic = 0.5 * (state.v0**2 + (r * state.omega0) ** 2)
        return kinetic + self.chain.potential(z) - w2 * r * math.cos(state.phi0)

    def turning_point(self, state: PendulumState) -> exact.Amplitude:
        """A conservative turning point: the stiffest chain energy conservation allows."""
        w2 = self.params.w**2
        chain = self.chain

        def excess_at(force: float) -> float:
            # G(F) - G(w^2), G = U - w^2 X.
            return (chain.potential(chain.elongations(force)) - w2 * chain.displacement(force)) - static_g

        static_g = chain.potential(chain.elongations(w2)) - w2 * chain.displacement(w2)
        total = self.energy(state)
        excess = max(total - (chain.potential(chain.elongations(w2)) - w2), 0.0)
        roots = []
        for direction in (1.0, -1.0):
            if excess == 0.0:
                roots.append(w2)
                continue
            step = math.sqrt(2.0 * excess) + 1e-3
            while excess_at(w2 + direction * step) < excess:
                step *= 2.0
            ends = sorted((w2, w2 + direction * step))
            roots.append(optimize.brentq(lambda f: excess_at(f) - excess, *ends, xtol=1e-14, rtol=1e-12))
        amplitudes = [exact.Amplitude(energy=total, force=f, elongations=chain.elongations(f)) for f in roots]
        return max(amplitudes, key=lambda a: junction_frequency_max(chain, a, mu=self.mu))

    def deviation_bound(self, turning: exact.Amplitude) -> float:
        """Largest |z1 + z2| the motion reaches under the same bound (both roots)."""
        return abs(turning.x - sum(self.static))
