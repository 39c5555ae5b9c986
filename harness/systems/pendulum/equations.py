"""The spring pendulum's equations, written once: energy, equations of motion, slow manifold.

Units of `harness.systems.pendulum.params`: lengths in the static length L_s, tau = omega t,
w^2 = g / (L_s omega^2). The junction balance (36) makes every spring carry the chain force F,
c_i f_i(z_ir + z_i) = F, so the total elongations are explicit functions of F, and with
s = z1r + z2r the radius of the bob is r = 1 + z1 + z2 = 1 + X(F) - s. Eqs. (34)-(35), whose
radial force is F - w^2 cos phi by (38), read

    r'' = r phi'^2 + w^2 cos phi - F,        phi'' = -(2 r' phi' + w^2 sin phi) / r,

with the invariant (units k_e L_s^2)

    E = (r'^2 + r^2 phi'^2) / 2 + sum_i c_i P_i(z_ir + z_i) - w^2 r cos phi.

The tiny-mass model of MuJoCo adds a junction of mass mu at radius r_j = l1 + z1r + z1 and the
bodies' own rotational inertia i_h (`harness.solvers.mujoco.pendulum`): its hinge balance is
`tiny_mass_swing_acceleration`, and `energy` takes the same terms. Every function here works
elementwise on floats and on arrays.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable

import numpy as np
from scipy import optimize

from harness.core.springs import SeriesChain, TurningPoint
from harness.core.springs import junction_balance, junction_frequency
from harness.systems.pendulum.params import PendulumParams, PendulumState


def _cos(angle):
    # Scalars through math: the reference right-hand side calls this in its inner loop.
    return math.cos(angle) if isinstance(angle, float) else np.cos(angle)


def _sin(angle):
    return math.sin(angle) if isinstance(angle, float) else np.sin(angle)


def radial_acceleration(radius, omega, phi, force, w2):
    """r'' of the bob, eq. (34): r phi'^2 + w^2 cos phi - F (the spring force on the bob F)."""
    return radius * omega * omega + w2 * _cos(phi) - force


def swing_acceleration(radius, v, omega, phi, w2):
    """phi'' of the massless pendulum, eq. (35): -(2 r' phi' + w^2 sin phi) / r."""
    return -(2.0 * v * omega + w2 * _sin(phi)) / radius


def tiny_mass_swing_acceleration(radius, v, omega, phi, w2, *, mu, junction_radius, junction_rate, hinge):
    """phi'' of the tiny-mass model: d/dtau[(r^2 + mu r_j^2 + i_h) phi'] = -w^2 (r + mu r_j) sin phi.

    At mu = i_h = 0 it is `swing_acceleration` (tests/test_pendulum_mujoco.py).
    """
    angular_momentum_rate = 2.0 * (radius * v + mu * junction_radius * junction_rate) * omega
    return -(angular_momentum_rate + w2 * (radius + mu * junction_radius) * _sin(phi)) / (
        radius * radius + mu * junction_radius * junction_radius + hinge
    )


def energy(
    chain: SeriesChain,
    total_elongations,
    radius,
    v,
    omega,
    phi,
    w2: float,
    *,
    mu: float = 0.0,
    junction_radius=0.0,
    junction_rate=0.0,
    hinge: float = 0.0,
):
    """E of the pendulum (module docstring), plus the junction's and the bodies' own kinetic
    energy and the junction's weight in the tiny-mass model (mu, i_h > 0)."""
    kinetic = 0.5 * (v * v + (radius * omega) ** 2)
    junction = 0.5 * mu * (junction_rate * junction_rate + (junction_radius * omega) ** 2) + 0.5 * hinge * omega * omega
    return kinetic + junction + chain.potential(total_elongations) - w2 * (radius + mu * junction_radius) * _cos(phi)


def linear_periods(chain: SeriesChain, w: float) -> tuple[float, float]:
    """(longitudinal, swing) periods of small motions about the static point: 2 pi sqrt(X'(w^2))
    (at most 2 pi, hardening springs) and 2 pi / w."""
    return 2.0 * math.pi * math.sqrt(chain.compliance(chain.elongations(w * w))), 2.0 * math.pi / w


def reduced_rhs(chain: SeriesChain, w: float, rest_radius: float) -> Callable[[float, np.ndarray], list[float]]:
    """The right-hand side of (34)-(36) in the state (F, v, phi, omega), for `scipy.integrate.solve_ivp`.

    Parameters
    ----------
    chain : SeriesChain
        The springs; their elongations are total ones, in the length unit of the equations.
    w : float
        Swing frequency: w^2 is the weight in units of k_e times the length unit.
    rest_radius : float
        The radius at the static point: 1 in the unit L_s (the paper's equations); in the unit L
        the true one is 1 + z1r + z2r, and 1 is the paper's misreading (ERRATA item 5).
    """
    w2 = w * w
    static_sum = chain.displacement(w2)

    def rhs(_tau: float, y: np.ndarray) -> list[float]:
        force, v, phi, omega = (float(value) for value in y)
        elongations = chain.elongations(force)
        radius = rest_radius + sum(elongations) - static_sum
        return [
            v / chain.compliance(elongations),
            radial_acceleration(radius, omega, phi, force, w2),
            omega,
            swing_acceleration(radius, v, omega, phi, w2),
        ]

    return rhs


@dataclasses.dataclass(frozen=True)
class PendulumManifold:
    """The massless pendulum and the first-order slow manifold of a junction of mass mu.

    The derivation of the shift delta is in `harness.solvers.mujoco.pendulum`.
    """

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
        return v, radial_acceleration(r, omega, phi, force, w2), omega, swing_acceleration(r, v, omega, phi, w2)

    def balance(self, u: float) -> tuple[float, float, float]:
        """(z1b, r1, dr1/du): the junction deviation by force balance and its sensitivities."""
        balance = junction_balance(self.chain, sum(self.static) + u)
        return balance.positions[0] - self.static[0], balance.sensitivities[0], balance.curvatures[0]

    def shift(self, u: float, v: float, phi: float, omega: float) -> float:
        """delta, the O(mu) junction offset at fixed u."""
        w2 = self.params.w**2
        z1, r1, dr1 = self.balance(u)
        total1 = self.static[0] + z1
        total2 = sum(self.static) + u - total1
        (c1, c2), (spring1, spring2) = self.chain.stiffnesses, self.chain.springs
        junction_radius = self.params.rest_lengths[0] + total1
        accel = self.flow(u, v, phi, omega)[1]
        a1 = r1 * accel + dr1 * v * v
        stiffness = c1 * spring1.slope(total1) + c2 * spring2.slope(total2)
        return self.mu * (w2 * _cos(phi) + junction_radius * omega * omega - a1) / stiffness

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


def massless_energy(params: PendulumParams, z, v, phi, omega):
    """E of the massless pendulum at the deviation z = z1 + z2 (split by the balance (36))."""
    _, total = params.chain.split(sum(params.static_elongations) + z)
    return energy(params.chain, total, 1.0 + z, v, omega, phi, params.w**2)


def turning_point(params: PendulumParams, state: PendulumState, *, mu: float) -> TurningPoint:
    """A conservative turning point for the timestep rule: the stiffest chain energy allows.

    With E the massless energy and X(F) the chain's total elongation at force F, energy
    conservation gives G(F) - G(w^2) <= E - E_min, G(F) = U(F) - w^2 X(F),
    E_min = U(w^2) - w^2 (the static minimum): all the energy above the static minimum goes
    into the chain with the rod vertical, which no motion exceeds. Of the two roots, the one
    with the stiffer chain (the faster junction of mass mu) is returned.
    """
    w2 = params.w**2
    chain = params.chain

    def excess_at(force: float) -> float:
        # G(F) - G(w^2), G = U - w^2 X.
        return (chain.potential(chain.elongations(force)) - w2 * chain.displacement(force)) - static_g

    static_g = chain.potential(chain.elongations(w2)) - w2 * chain.displacement(w2)
    total = massless_energy(params, state.z0, state.v0, state.phi0, state.omega0)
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
    candidates = [TurningPoint(energy=total, force=f, elongations=chain.elongations(f)) for f in roots]
    return max(candidates, key=lambda point: junction_frequency(chain, point.elongations, mu=mu))


def deviation_bound(params: PendulumParams, turning: TurningPoint) -> float:
    """Largest |z1 + z2| the motion reaches under the bound of `turning_point`."""
    return abs(turning.x - sum(params.static_elongations))
