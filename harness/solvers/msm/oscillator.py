"""The paper's multiple-scales (MSM) solution of the oscillator, eqs. (29)-(33), as printed.

With theta = Gamma tau + psi0 and Gamma = 1 + 3 b0^2 (alpha2 + alpha1 lam^3) / (8 (1 + lam)):

    z1 = b0 lam cos(theta) + b0^3 lam (3 alpha2 (5 + 8 lam) - alpha1 lam^2 (16 + 25 lam)) / (32 (1 + lam)) cos(theta)
         + 2 b0^3 lam (9 alpha2 + alpha1 (lam - 8) lam^2) / (32 (1 + lam)) cos(theta) cos(2 theta),      (29)
    z2 = b0 cos(theta) + b0^3 (alpha2 - 8 alpha2 lam + 9 alpha1 lam^3) / (32 (1 + lam)) cos(3 theta),     (30)
    T  = 16 pi (lam + 1) / (3 alpha1 b0^2 lam^3 + 3 alpha2 b0^2 + 8 (lam + 1)).                          (33)

Eqs. (31)-(32) map (b0, psi0) to (z0, v0); b10, psi10 in (31) are read as b0, psi0 (ERRATA
item 2). The first-order truncation keeps Gamma and the same (b0, psi0) and drops the b0^3
terms. The inverse map follows the branch continuous from b0 = 0 and reports a fold of (31)
(e.g. at Fig. 2(a) near b0 = 0.102, beyond which no b0 gives z0 > 0.6145 with v0 = 0).
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from harness.solvers.msm.continuation import continue_from_zero, jacobian
from harness.systems.oscillator.params import AmplitudePhase, OscillatorParams, PositionVelocity
from harness.core.trajectory import Trajectory


class MsmOrder(enum.Enum):
    FIRST = "first"
    SECOND = "second"


@dataclasses.dataclass(frozen=True)
class MsmCoefficients:
    """The amplitude-dependent constants of (29)-(30) for one (params, b0)."""

    gamma: float
    z1_fundamental: float
    z1_modulated: float
    z2_fundamental: float
    z2_third_harmonic: float

    @classmethod
    def of(cls, params: OscillatorParams, b0: float, order: MsmOrder = MsmOrder.SECOND) -> MsmCoefficients:
        lam, a1, a2 = params.lam, params.alpha1, params.alpha2
        gamma = 1.0 + 3.0 * b0**2 * (a2 + a1 * lam**3) / (8.0 * (1.0 + lam))
        cubic = 0.0 if order is MsmOrder.FIRST else b0**3 / (32.0 * (1.0 + lam))
        return cls(
            gamma=gamma,
            z1_fundamental=b0 * lam + cubic * lam * (3.0 * a2 * (5.0 + 8.0 * lam) - a1 * lam**2 * (16.0 + 25.0 * lam)),
            z1_modulated=2.0 * cubic * lam * (9.0 * a2 + a1 * (lam - 8.0) * lam**2),
            z2_fundamental=b0,
            z2_third_harmonic=cubic * (a2 - 8.0 * a2 * lam + 9.0 * a1 * lam**3),
        )

    def state(self, theta, frequency: float):
        """(z1, z2, dz1/dtau, dz2/dtau) at phase theta, the phase advancing at ``frequency``."""
        c, s = np.cos(theta), np.sin(theta)
        c2, s2 = np.cos(2 * theta), np.sin(2 * theta)
        z1 = self.z1_fundamental * c + self.z1_modulated * c * c2
        z2 = self.z2_fundamental * c + self.z2_third_harmonic * np.cos(3 * theta)
        z1_rate = -frequency * (self.z1_fundamental * s + self.z1_modulated * (s * c2 + 2.0 * c * s2))
        z2_rate = -frequency * (self.z2_fundamental * s + 3.0 * self.z2_third_harmonic * np.sin(3 * theta))
        return z1, z2, z1_rate, z2_rate


def msm_period(params: OscillatorParams, b0: float) -> float:
    """Eq. (33) as printed."""
    lam, a1, a2 = params.lam, params.alpha1, params.alpha2
    return 16.0 * math.pi * (lam + 1.0) / (3.0 * a1 * b0**2 * lam**3 + 3.0 * a2 * b0**2 + 8.0 * (lam + 1.0))


def initial_state(params: OscillatorParams, amplitude: AmplitudePhase) -> PositionVelocity:
    """(z0, v0) from (b0, psi0): eqs. (31)-(32) as printed, with b10, psi10 read as b0, psi0."""
    lam, a1, a2 = params.lam, params.alpha1, params.alpha2
    b0, psi0 = amplitude.b0, amplitude.psi0
    z0 = (b0 / 32.0) * math.cos(psi0) * (
        32.0 * (1.0 + lam)
        - b0**2 * (a2 - 24.0 * a2 * lam + 25.0 * a1 * lam**3)
        + 2.0 * b0**2 * (a2 + a1 * lam**3) * math.cos(2.0 * psi0)
    )
    v0 = (
        -b0
        * (
            32.0 * (1.0 + lam)
            + 3.0 * b0**2 * (a2 + 8.0 * a2 * lam - 7.0 * a1 * lam**3)
            + 6.0 * b0**2 * (a2 + a1 * lam**3) * math.cos(2.0 * psi0)
        )
        * (8.0 * (1.0 + lam) + 3.0 * b0**2 * (a2 + a1 * lam**3))
        * math.sin(psi0)
        / (256.0 * (1.0 + lam))
    )
    return PositionVelocity(z0, v0)


@dataclasses.dataclass(frozen=True)
class Inversion:
    """Outcome of inverting (31)-(32): the amplitude, or why there is none on the branch."""

    amplitude: AmplitudePhase | None
    reason: str

    @property
    def applicable(self) -> bool:
        return self.amplitude is not None


def _map_cartesian(params: OscillatorParams, point: np.ndarray) -> np.ndarray:
    """(z0, v0) as a function of (b0 cos psi0, b0 sin psi0)."""
    b0 = math.hypot(*point)
    if b0 == 0.0:
        return np.zeros(2)
    state = initial_state(params, AmplitudePhase(b0, math.atan2(point[1], point[0])))
    return np.array([state.z0, state.v0])


def invert_initial_state(params: OscillatorParams, state: PositionVelocity) -> Inversion:
    """(b0, psi0) with (31)-(32) = (z0, v0), on the branch continuous from b0 = 0
    (`harness.solvers.msm.continuation`); the Jacobian there has determinant -(1 + lam)^2."""
    result = continue_from_zero(lambda p: _map_cartesian(params, p), np.array([state.z0, state.v0]))
    if result.point is None:
        return Inversion(
            None,
            f"eq. (31)-(32) folds at b0 = {math.hypot(*result.stopped_at):.4g}: no amplitude on the branch "
            f"continuous from b0 = 0 gives z0 = {state.z0:.6g}, v0 = {state.v0:.6g}",
        )
    point = result.point
    return Inversion(AmplitudePhase(math.hypot(*point), math.atan2(point[1], point[0])), "inverted (31)-(32)")


#: Points along the ray b -> (b cos psi0, b sin psi0) at which the map's Jacobian is tested,
#: geometrically spaced from 1e-6 b0 to b0: the determinant, a polynomial in b, may change sign
#: twice between evenly spaced points when the fold lies far below b0 (alpha1 = 1e8: fold at
#: 2.3e-3 for b0 = 0.5).
_FOLD_SCAN = 256


def fold_amplitude(params: OscillatorParams, amplitude: AmplitudePhase) -> float | None:
    """The b where (31)-(32) fold along the ray of phase psi0, if that is at or below b0.

    The map (b cos psi, b sin psi) -> (z0, v0) starts with Jacobian determinant -(1 + lam)^2
    at b = 0; where the determinant changes sign the branch folds, and no amplitude beyond it
    is the MSM's image of a state on the branch. Scanned at `_FOLD_SCAN` points up to b0 and
    located by bisection to 1e-9 relative.
    """
    direction = np.array([math.cos(amplitude.psi0), math.sin(amplitude.psi0)])

    def sign(b: float) -> float:
        return float(np.sign(np.linalg.det(jacobian(lambda p: _map_cartesian(params, p), b * direction))))

    orientation = sign(0.0)
    previous = 0.0
    for b in np.geomspace(1e-6 * amplitude.b0, amplitude.b0, _FOLD_SCAN):
        if sign(float(b)) != orientation:
            lo, hi = previous, float(b)
            while hi - lo > 1e-9 * hi:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if sign(mid) == orientation else (lo, mid)
            return hi
        previous = float(b)
    return None


def fold_of_first_equation(params: OscillatorParams) -> tuple[float, float] | None:
    """(b0, z0) where (31) at psi0 = 0 turns, or None if z0(b0) increases for every b0.

    At psi0 = 0, z0 = b0 (1 + lam) - kappa b0^3 / 32 with
    kappa = 23 alpha1 lam^3 - alpha2 (1 + 24 lam); it folds iff kappa > 0.
    """
    lam = params.lam
    kappa = 23.0 * params.alpha1 * lam**3 - params.alpha2 * (1.0 + 24.0 * lam)
    if kappa <= 0.0:
        return None
    b_fold = math.sqrt(32.0 * (1.0 + lam) / (3.0 * kappa))
    return b_fold, b_fold * (1.0 + lam) - kappa * b_fold**3 / 32.0


def small_parameter(params: OscillatorParams, b0: float) -> float:
    """max_i alpha_i A_i^2 with A_1 = lam b0, A_2 = b0: the size of the cubic terms that the
    MSM's expansion (10) assumes small (ERRATA item 3: about 0.5 at Fig. 2(a))."""
    return max(params.alpha1 * (params.lam * b0) ** 2, params.alpha2 * b0**2)


@dataclasses.dataclass(frozen=True)
class MsmSolution:
    """Eqs. (29)-(30) on [0, t_end]; satisfies `harness.core.trajectory.Solution`.

    ``frequency`` is Gamma for the MSM as printed. Setting it to the exact frequency 2 pi / T
    gives the waveform-only solution: the MSM's shape without its phase drift.
    """

    coefficients: MsmCoefficients
    psi0: float
    t_end: float
    frequency: float
    source: str = "msm"

    @classmethod
    def of(
        cls,
        params: OscillatorParams,
        amplitude: AmplitudePhase,
        *,
        t_end: float,
        order: MsmOrder = MsmOrder.SECOND,
    ) -> MsmSolution:
        coefficients = MsmCoefficients.of(params, amplitude.b0, order)
        return cls(coefficients, amplitude.psi0, t_end, coefficients.gamma)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.frequency

    def with_frequency(self, frequency: float, *, source: str) -> MsmSolution:
        return dataclasses.replace(self, frequency=frequency, source=source)

    def evaluate(self, t) -> Trajectory:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        z1, z2, z1_rate, z2_rate = self.coefficients.state(self.frequency * t + self.psi0, self.frequency)
        return Trajectory(self.source, t, {"z1": z1, "z2": z2, "x": z1 + z2, "v": z1_rate + z2_rate})
