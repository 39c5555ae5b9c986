"""The oscillator's equations, written once: energy, reduced right-hand side, slow manifold.

Units of `harness.systems.oscillator.params`: time tau = omega t, lengths in L, forces in k_e L,
energies in k_e L^2. The massless junction makes every spring carry the chain force F (the
balance (6), `harness.core.springs.SeriesChain`), so the state of the DAE (5)-(6) is the body's
(x, v) alone; the tiny-mass model of MuJoCo adds the junctions' own positions and velocities.

Solvers call these definitions; the native copies (`harness.solvers.reference.dop853`, the
passive callback) are tested against them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from harness.core.springs import JunctionBalance, SeriesChain, junction_balance, junction_stiffnesses


def energy(chain: SeriesChain, elongations, v, *, mu: float = 0.0, junction_rates=()):
    """E = v^2/2 + sum_k mu y_k'^2/2 + sum_i c_i P_i(z_i): body, junctions of mass mu each, springs.

    ``junction_rates`` are the junctions' velocities y_k' (y_k = z_1 + ... + z_k, k = 1..N-1).
    Elementwise. ``mu = 0`` is the massless DAE, whose junctions have no kinetic energy.
    """
    kinetic = 0.5 * v * v
    for rate in junction_rates:
        kinetic = kinetic + 0.5 * mu * rate * rate
    return kinetic + chain.potential(elongations)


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


def _solve_tridiagonal(diagonal: list, off: list, rhs: list) -> list:
    """x with T x = rhs, T symmetric tridiagonal (``off`` its sub/super-diagonal); elementwise over
    arrays. Thomas' elimination: stable without pivoting for the junctions' K (diagonally dominant)."""
    n = len(diagonal)
    pivots, solution = [diagonal[0]], [rhs[0]]
    for k in range(1, n):
        factor = off[k - 1] / pivots[k - 1]
        pivots.append(diagonal[k] - factor * off[k - 1])
        solution.append(rhs[k] - factor * solution[k - 1])
    solution[-1] = solution[-1] / pivots[-1]
    for k in range(n - 2, -1, -1):
        solution[k] = (solution[k] - off[k] * solution[k + 1]) / pivots[k]
    return solution


@dataclasses.dataclass(frozen=True)
class OscillatorManifold:
    """The slow manifold of junctions of mass mu each: force balance plus its first-order shift.

    To first order in mu each junction k sits off the balance by delta_k, the offsets whose force
    imbalance gives the junctions the accelerations a_k = d^2 y_k/dtau^2 the slow motion demands:
    mu a = -K delta with K the junctions' stiffness matrix (`junction_frequency`), x held fixed.

    Attributes
    ----------
    chain : SeriesChain
    mu : float
        Junction mass over body mass.
    """

    chain: SeriesChain
    mu: float

    def balance(self, x) -> JunctionBalance:
        """The massless manifold at x (`junction_balance`)."""
        return junction_balance(self.chain, x)

    def acceleration(self, x):
        """x'' = -F on the manifold."""
        return -self.chain.force_at(x)

    def shift(self, x, v) -> tuple:
        """delta_k: the junction offsets (x fixed) whose force imbalance gives the junctions a_k."""
        balance = self.balance(x)
        accelerations = [
            s * -balance.force + ds * v * v for s, ds in zip(balance.sensitivities, balance.curvatures)
        ]
        if not accelerations:
            return ()
        kappa = junction_stiffnesses(self.chain, balance.elongations)
        diagonal = [kappa[k] + kappa[k + 1] for k in range(len(kappa) - 1)]
        off = [-kappa[k + 1] for k in range(len(kappa) - 2)]
        return tuple(_solve_tridiagonal(diagonal, off, [-self.mu * a for a in accelerations]))

    def junctions(self, x, v) -> tuple:
        """y_k on the slow manifold to first order in mu."""
        return tuple(y + d for y, d in zip(self.balance(x).positions, self.shift(x, v)))

    def start(self, x0: float, v0: float, correct: bool) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(y, y'): the junctions' positions and velocities at tau = 0 (first order when ``correct``)."""
        balance = self.balance(x0)
        positions = list(balance.positions)
        rates = [s * v0 for s in balance.sensitivities]
        if correct:
            # d(delta)/dtau along the massless flow (x' = v, v' = x''); delta is O(mu), so a
            # central difference with this step is accurate to O(mu eps^2).
            eps = 1e-5
            a0 = self.acceleration(x0)
            ahead = self.shift(x0 + eps * v0, v0 + eps * a0)
            behind = self.shift(x0 - eps * v0, v0 - eps * a0)
            rates = [rate + (p - m) / (2 * eps) for rate, p, m in zip(rates, ahead, behind)]
            positions = [y + d for y, d in zip(positions, self.shift(x0, v0))]
        return tuple(positions), tuple(rates)
