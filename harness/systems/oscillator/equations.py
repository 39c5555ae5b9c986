"""The oscillator's equations, written once: energy, reduced right-hand side, slow manifold.

Units of `harness.systems.oscillator.params`: time tau = omega t, lengths in L, forces in k_e L,
energies in k_e L^2. The massless junction makes every spring carry the chain force F (the
balance (6), `harness.core.springs.SeriesChain`), so the state of the DAE (5)-(6) is the body's
(x, v) alone; the tiny-mass model of MuJoCo adds the junction's own (z1, z1').

Solvers call these definitions; the native copies (`harness.solvers.reference.dop853`, the
passive callback) are tested against them.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable

import numpy as np

from harness.core.springs import SeriesChain
from harness.systems.oscillator.params import OscillatorParams


def energy(chain: SeriesChain, elongations, v, *, mu: float = 0.0, junction_rate=0.0):
    """E = v^2/2 + mu z1'^2/2 + sum_i c_i P_i(z_i): body, junction of mass mu, springs.

    Elementwise. ``mu = 0`` is the massless DAE, whose junction has no kinetic energy.
    """
    return 0.5 * v * v + 0.5 * mu * junction_rate * junction_rate + chain.potential(elongations)


def massless_energy(chain: SeriesChain, x, v):
    """E(x, v) of the massless system, the elongations split from x by the balance (6)."""
    _, elongations = chain.split(x)
    return energy(chain, elongations, v)


def reduced_rhs(chain: SeriesChain) -> Callable[[float, np.ndarray], list[float]]:
    """d/dtau of (F, v): dF/dtau = v / X'(F), dv/dtau = -F (the DAE in the chain force).

    X(F) = sum_i z_i(F) is the body position; every state of this ODE satisfies (6).
    """

    def rhs(_tau: float, y: np.ndarray) -> list[float]:
        force = float(y[0])
        return [y[1] / chain.compliance(chain.elongations(force)), -force]

    return rhs


@dataclasses.dataclass(frozen=True)
class OscillatorManifold:
    """The slow manifold of a junction of mass mu: force balance plus its first-order shift.

    To first order in mu the junction sits off the balance by delta, the offset whose force
    imbalance gives it the acceleration the slow motion demands.
    """

    params: OscillatorParams
    mu: float

    @functools.cached_property
    def chain(self) -> SeriesChain:
        return self.params.chain

    def balance(self, x: float) -> tuple[float, float, float]:
        """(z1, r1, dr1/dx) on the massless manifold at x."""
        return self.chain.junction_balance(x)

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
