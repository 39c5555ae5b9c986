"""The paper's multiple-scales (MSM) solution of the spring pendulum, eqs. (41)-(43).

With D = 4 w^2 - 1, Omega_z = Gamma1 + Gamma2, Omega_phi = Gamma5 + Gamma6 and the mixed
frequency Omega_m = Gamma2 + Gamma3 (which the paper writes in the a10 a20^2 and a20 a10^2 terms),

    z2 = a10 cos(Omega_z tau + psi10) + a20^2 w^2 (D + 3 cos(2 Omega_phi tau + 2 psi20)) / (4 D (1 + lam))
         - 3 a10 a20^2 w ((1 + w - 2 w^2) cos((Omega_m + k Gamma4) tau + psi10 - 2 psi20)
                          + (-1 + w + 2 w^2) cos((Omega_m - k Gamma4) tau + psi10 + 2 psi20)) / (16 D),      (42)
    z1 = a10 lam (1 - 3 (z1r^2 alpha1 - z2r^2 alpha2)) cos(Omega_z tau + psi10) + lam (z2 - a10 cos(...)),  (41)
    phi = a20 cos(Omega_phi tau + psi20)
          + a10 a20 w (1 + lam) ((-2 - 3 w + 2 w^2) cos((Omega_phi - Omega_z) tau - psi10 + psi20)
                                 + (2 - 3 w - 2 w^2) cos((Omega_z + Omega_phi) tau + psi10 + psi20)) / (2 D)
          + a20 a10^2 w (6 - 5 w + w^2) (1 + lam)^2 cos((-2 Omega_m - Gamma4/2) tau - 2 psi10 + psi20) / (16 (2 w - 1))
          + a20 a10^2 w (-6 + 7 w + 9 w^2 + 2 w^3) (1 + lam)^2 cos((2 Omega_m - Gamma4/2) tau + 2 psi10 + psi20) / (d D)
          + a20^3 (1 - 49 w^2) cos(3 Omega_phi tau + 3 psi20) / (192 D),                                   (43)

    Gamma1 = 1 + 3 (z2r^2 alpha2 + z1r^2 alpha1 lam) / (2 (1 + lam)),   Gamma2 = 3 a20^2 w^2 (w^2 - 1) / (4 D),
    Gamma3 = (2 + 3 z2r^2 alpha2 + 2 lam + 3 z1r^2 alpha1 lam) / (2 (1 + lam)),
    Gamma4 = (12 a10^2 (1 + lam)^2 (w - w^3) + w (8 a20^2 w^4 + (16 - a20^2) - w^2 (64 + 7 a20^2))) / (8 D),
    Gamma5 = 12 w a10^2 (1 + lam)^2 (w^2 - 1) / (16 D),
    Gamma6 = (-8 a20^2 w^5 - w (16 - a20^2) + w^3 (64 + 7 a20^2)) / (16 D).

The paper prints k = 2 and d = 192 (`Variant.PRINTED`). Since Gamma3 = Gamma1 and
Gamma4 = -2 Omega_phi identically (ERRATA items 7-8), the printed a10 a20^2 frequencies are
Omega_z -/+ 4 Omega_phi while their phases are psi10 -/+ 2 psi20; `Variant.CORRECTED` takes k = 1
(Omega_z -/+ 2 Omega_phi) and d = 16 (item 9), which makes the (2 Omega_z + Omega_phi) term the
mirror w -> -w of the (2 Omega_z - Omega_phi) one: -6 + 7 w + 9 w^2 + 2 w^3 = (2 w - 1)(w + 2)(w + 3)
and 6 - 5 w + w^2 = (w - 2)(w - 3).

Reading of the typesetting: the inline divisions "/ 4(4w^2 - 1)(1 + lam)" in (41), "/ 16(2w - 1)" and
"/ 192(4w^2 - 1)" in (43) divide by the whole product, as the typeset fraction of the same term in
(42) does; read left to right they would multiply by (2 w - 1) etc., which would remove the
1:2 resonance 2 w = 1 that the a10 a20 terms of (43) share. "Gamma4/2" is Gamma4 divided by 2.

Lengths are in the static length L_s (`harness.systems.pendulum.params`). The formulas are singular at
the internal resonance 4 w^2 = 1 (`applicability`).
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from harness.solvers.msm.continuation import continue_from_zero, jacobian
from harness.systems.pendulum.params import PendulumAmplitudes, PendulumParams, PendulumState
from harness.core.trajectory import Trajectory

#: |4 w^2 - 1| below which the 1 / (4 w^2 - 1) terms are taken as singular.
RESONANCE_MARGIN = 0.05

#: w above which the expansion is outside its expected range (ERRATA item 10).
SWING_FREQUENCY_LIMIT = 1.0


class Variant(enum.Enum):
    """Which reading of (41)-(43): as published, or with ERRATA items 8-9 applied."""

    PRINTED = "printed"
    CORRECTED = "corrected"

    @property
    def gamma4_multiple(self) -> float:
        """k in the a10 a20^2 frequencies Gamma2 + Gamma3 +/- k Gamma4 of (41)-(42)."""
        return 2.0 if self is Variant.PRINTED else 1.0

    @property
    def sum_term_denominator(self) -> float:
        """d in the d (4 w^2 - 1) denominator of the (2 (Gamma2 + Gamma3) - Gamma4 / 2) term of (43)."""
        return 192.0 if self is Variant.PRINTED else 16.0


@dataclasses.dataclass(frozen=True)
class Gammas:
    """Gamma1 ... Gamma6 of (41)-(43) for one (params, a10, a20)."""

    g1: float
    g2: float
    g3: float
    g4: float
    g5: float
    g6: float

    @classmethod
    def of(cls, params: PendulumParams, a10: float, a20: float) -> Gammas:
        lam, al1, al2, w = params.lam, params.alpha1, params.alpha2, params.w
        z1r, z2r = params.static_elongations
        d = 4.0 * w**2 - 1.0
        return cls(
            g1=1.0 + 3.0 * (z2r**2 * al2 + z1r**2 * al1 * lam) / (2.0 * (1.0 + lam)),
            g2=3.0 * a20**2 * w**2 * (w**2 - 1.0) / (4.0 * d),
            g3=(2.0 + 3.0 * z2r**2 * al2 + 2.0 * lam + 3.0 * z1r**2 * al1 * lam) / (2.0 * (1.0 + lam)),
            g4=(
                12.0 * a10**2 * (1.0 + lam) ** 2 * (w - w**3)
                + w * (8.0 * a20**2 * w**4 + (16.0 - a20**2) - w**2 * (64.0 + 7.0 * a20**2))
            )
            / (8.0 * d),
            g5=12.0 * w * a10**2 * (1.0 + lam) ** 2 * (w**2 - 1.0) / (64.0 * w**2 - 16.0),
            g6=(-8.0 * a20**2 * w**5 - w * (16.0 - a20**2) + w**3 * (64.0 + 7.0 * a20**2)) / (64.0 * w**2 - 16.0),
        )

    @property
    def longitudinal(self) -> float:
        """Omega_z = Gamma1 + Gamma2, the frequency of the a10 terms."""
        return self.g1 + self.g2

    @property
    def swing(self) -> float:
        """Omega_phi = Gamma5 + Gamma6, the frequency of the a20 terms."""
        return self.g5 + self.g6

    @property
    def mixed(self) -> float:
        """Gamma2 + Gamma3, as the paper writes the longitudinal frequency in its mixed terms."""
        return self.g2 + self.g3

    @classmethod
    def at(cls, omega_z: float, omega_phi: float) -> Gammas:
        """Gammas whose fundamentals are ``omega_z`` and ``omega_phi``, with the identities of the
        MSM's own (ERRATA items 7-8): Gamma1 + Gamma2 = Gamma2 + Gamma3 = omega_z,
        Gamma5 + Gamma6 = omega_phi and Gamma4 = -2 omega_phi. Fed to (41)-(43) in place of
        `Gammas.of`, every combination frequency becomes the same integer combination of
        omega_z and omega_phi as the variant makes of its own."""
        return cls(g1=omega_z, g2=0.0, g3=omega_z, g4=-2.0 * omega_phi, g5=0.0, g6=omega_phi)


@dataclasses.dataclass(frozen=True)
class HarmonicSum:
    """constant + sum_j amplitude_j cos(frequency_j tau + phase_j); each term a (A, f, p) triple."""

    constant: float
    terms: tuple[tuple[float, float, float], ...]

    def value(self, t: np.ndarray) -> np.ndarray:
        return self.constant + sum(a * np.cos(f * t + p) for a, f, p in self.terms)

    def rate(self, t: np.ndarray) -> np.ndarray:
        """d/dtau, exact: the frequencies do not depend on tau."""
        return sum(-a * f * np.sin(f * t + p) for a, f, p in self.terms)

    def scaled(self, factor: float) -> HarmonicSum:
        return HarmonicSum(factor * self.constant, tuple((factor * a, f, p) for a, f, p in self.terms))

    def plus(self, *terms: tuple[float, float, float]) -> HarmonicSum:
        return HarmonicSum(self.constant, terms + self.terms)


def _signals(
    params: PendulumParams,
    a10: float,
    a20: float,
    psi10: float,
    psi20: float,
    variant: Variant,
    gammas: Gammas | None = None,
) -> tuple[HarmonicSum, HarmonicSum, HarmonicSum, Gammas]:
    """z1, z2, phi of (41)-(43) in ``variant``'s reading, and the Gammas they use: ``gammas``
    if given (the frequencies only: no amplitude depends on them), else `Gammas.of`."""
    lam, w = params.lam, params.w
    z1r, z2r = params.static_elongations
    g = Gammas.of(params, a10, a20) if gammas is None else gammas
    d = 4.0 * w**2 - 1.0
    k = variant.gamma4_multiple
    swing_square = a20**2 * w**2 / (4.0 * d * (1.0 + lam))
    mixed = -3.0 * a10 * a20**2 * w / (16.0 * d)
    # z1 repeats every z2 term but the fundamental, times lam: at first order in alpha_i (36)
    # makes z1 = lam z2 except for the stiffening of the fundamental by the static elongations.
    driven = HarmonicSum(
        swing_square * d,
        (
            (3.0 * swing_square, 2.0 * g.swing, 2.0 * psi20),
            (mixed * (1.0 + w - 2.0 * w**2), g.mixed + k * g.g4, psi10 - 2.0 * psi20),
            (mixed * (-1.0 + w + 2.0 * w**2), g.mixed - k * g.g4, psi10 + 2.0 * psi20),
        ),
    )
    stiffening = 1.0 - 3.0 * (z1r**2 * params.alpha1 - z2r**2 * params.alpha2)
    z1 = driven.scaled(lam).plus((a10 * lam * stiffening, g.longitudinal, psi10))
    z2 = driven.plus((a10, g.longitudinal, psi10))
    beat = a10 * a20 * w * (1.0 + lam) / (2.0 * d)
    cubic = a20 * a10**2 * w * (1.0 + lam) ** 2
    phi = HarmonicSum(
        0.0,
        (
            (a20, g.swing, psi20),
            (beat * (-2.0 - 3.0 * w + 2.0 * w**2), -g.g1 - g.g2 + g.g5 + g.g6, -psi10 + psi20),
            (beat * (2.0 - 3.0 * w - 2.0 * w**2), g.g1 + g.g2 + g.g5 + g.g6, psi10 + psi20),
            (
                cubic * (6.0 - 5.0 * w + w**2) / (16.0 * (2.0 * w - 1.0)),
                -2.0 * g.mixed - g.g4 / 2.0,
                -2.0 * psi10 + psi20,
            ),
            (
                cubic * (-6.0 + 7.0 * w + 9.0 * w**2 + 2.0 * w**3) / (variant.sum_term_denominator * d),
                2.0 * g.mixed - g.g4 / 2.0,
                2.0 * psi10 + psi20,
            ),
            (a20**3 * (1.0 - 49.0 * w**2) / (192.0 * d), 3.0 * g.swing, 3.0 * psi20),
        ),
    )
    return z1, z2, phi, g


@dataclasses.dataclass(frozen=True)
class PendulumMsmSolution:
    """Eqs. (41)-(43) on [0, t_end]; satisfies `harness.core.trajectory.Solution`.

    Signals: z1, z2, z = z1 + z2, phi, v = dz/dtau and omega = dphi/dtau. ``params`` and
    ``amplitudes`` are what it was built from (`with_frequencies` rebuilds from them).
    """

    z1: HarmonicSum
    z2: HarmonicSum
    phi: HarmonicSum
    gammas: Gammas
    t_end: float
    variant: Variant
    source: str
    params: PendulumParams | None = None
    amplitudes: PendulumAmplitudes | None = None

    @classmethod
    def of(
        cls,
        params: PendulumParams,
        amplitudes: PendulumAmplitudes,
        *,
        t_end: float,
        variant: Variant = Variant.PRINTED,
    ) -> PendulumMsmSolution:
        """(41)-(43) for ``amplitudes`` in the reading ``variant``.

        Parameters
        ----------
        params : PendulumParams
            Unit L_s; should satisfy `applicability`.
        amplitudes : PendulumAmplitudes
            a10, a20, psi10, psi20 of (41)-(43) (e.g. from `invert_initial_state`).
        t_end : float
            End of the interval the solution is used on.
        variant : Variant
            PRINTED or CORRECTED (a run uses one: the source is "msm" either way).
        """
        a = amplitudes
        z1, z2, phi, gammas = _signals(params, a.a10, a.a20, a.psi10, a.psi20, variant)
        return cls(z1, z2, phi, gammas, t_end, variant, "msm", params, amplitudes)

    def with_frequencies(self, omega_z: float, omega_phi: float, *, source: str) -> PendulumMsmSolution:
        """The same amplitudes and phases with the phases advanced at ``omega_z`` (in place of
        Gamma1 + Gamma2) and ``omega_phi`` (in place of Gamma5 + Gamma6), every combination
        frequency built from these two as the variant builds it from its own (`Gammas.at`).

        At the reference's measured frequencies this is the waveform-only solution: the MSM's
        shape without its phase drift (as `harness.solvers.msm.oscillator.MsmSolution.with_frequency`).
        """
        if self.params is None or self.amplitudes is None:
            raise ValueError("with_frequencies needs the params and amplitudes the solution was built from")
        a = self.amplitudes
        gammas = Gammas.at(omega_z, omega_phi)
        z1, z2, phi, _ = _signals(self.params, a.a10, a.a20, a.psi10, a.psi20, self.variant, gammas)
        return dataclasses.replace(self, z1=z1, z2=z2, phi=phi, gammas=gammas, source=source)

    @property
    def longitudinal_period(self) -> float:
        """T_z = 2 pi / (Gamma1 + Gamma2)."""
        return 2.0 * math.pi / self.gammas.longitudinal

    @property
    def swing_period(self) -> float:
        """T_phi = 2 pi / (Gamma5 + Gamma6)."""
        return 2.0 * math.pi / self.gammas.swing

    def evaluate(self, t) -> Trajectory:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return Trajectory(
            self.source,
            t,
            {
                "z1": self.z1.value(t),
                "z2": self.z2.value(t),
                "z": self.z1.value(t) + self.z2.value(t),
                "phi": self.phi.value(t),
                "v": self.z1.rate(t) + self.z2.rate(t),
                "omega": self.phi.rate(t),
            },
        )


def cartesian_state_map(params: PendulumParams, point: np.ndarray, variant: Variant) -> np.ndarray:
    """(z0, v0, phi0, omega0) of (41)-(43) at tau = 0 as a function of
    (a10 cos psi10, a10 sin psi10, a20 cos psi20, a20 sin psi20): polynomial there, since every
    term is the real part of a product of the complex amplitudes a e^{i psi}."""
    a10, a20 = math.hypot(point[0], point[1]), math.hypot(point[2], point[3])
    z1, z2, phi, _ = _signals(
        params, a10, a20, math.atan2(point[1], point[0]), math.atan2(point[3], point[2]), variant
    )
    zero = np.zeros(1)
    return np.concatenate(
        [z1.value(zero) + z2.value(zero), z1.rate(zero) + z2.rate(zero), phi.value(zero), phi.rate(zero)]
    )


def initial_state(
    params: PendulumParams, amplitudes: PendulumAmplitudes, variant: Variant = Variant.PRINTED
) -> PendulumState:
    """The state (37) of (41)-(43) at tau = 0: z0 = z1 + z2, v0 = its rate, phi0, omega0."""
    a = amplitudes
    point = np.array(
        [a.a10 * math.cos(a.psi10), a.a10 * math.sin(a.psi10), a.a20 * math.cos(a.psi20), a.a20 * math.sin(a.psi20)]
    )
    return PendulumState(*(float(x) for x in cartesian_state_map(params, point, variant)))


def applicability(params: PendulumParams) -> tuple[bool, str]:
    """Whether (41)-(43) can be evaluated: not within `RESONANCE_MARGIN` of 4 w^2 = 1, where
    every 1 / (4 w^2 - 1) term blows up. Above `SWING_FREQUENCY_LIMIT` it says so, without refusing.

    Returns
    -------
    applicable : bool
    reason : str
        The distance |4 w^2 - 1| from the resonance and the guard `RESONANCE_MARGIN` (no claim
        about accuracy), or the ERRATA item 10 caveat when w >= 1.
    """
    detuning = 4.0 * params.w**2 - 1.0
    if abs(detuning) < RESONANCE_MARGIN:
        return False, (
            f"w = {params.w:g} is at the internal resonance 4 w^2 = 1 (4 w^2 - 1 = {detuning:.3g}, "
            f"|.| < {RESONANCE_MARGIN:g}): (41)-(43) are singular there"
        )
    if params.w >= SWING_FREQUENCY_LIMIT:
        return True, (
            f"applicable, but w = {params.w:g} >= {SWING_FREQUENCY_LIMIT:g} is outside the range where "
            "the first-order expansion is expected to hold (errata item 10, harness/errata.md)"
        )
    # Only the distance from the singularity: being outside the guard says that (41)-(43) can be
    # evaluated, not that they are accurate (measured: at w = 0.53, |4 w^2 - 1| = 0.124, the
    # periods are off by 14-27 %); the run's flags and summary say how good they are.
    return True, f"|4 w^2 - 1| = {abs(detuning):.3g} (the singular guard is {RESONANCE_MARGIN:g})"


@dataclasses.dataclass(frozen=True)
class PendulumInversion:
    """Outcome of inverting (41)-(43) at tau = 0: the amplitudes, or why there are none."""

    amplitudes: PendulumAmplitudes | None
    reason: str

    @property
    def applicable(self) -> bool:
        return self.amplitudes is not None


def invert_initial_state(
    params: PendulumParams, state: PendulumState, variant: Variant = Variant.PRINTED
) -> PendulumInversion:
    """(a10, a20, psi10, psi20) whose tau = 0 state of (41)-(43) is ``state``, on the branch
    continuous from zero amplitude (`harness.solvers.msm.continuation`).

    At zero amplitude only the fundamentals count: z0 = c x1, v0 = -Gamma1 c y1, phi0 = x2,
    omega0 = -w y2 with c = 1 + lam (1 - 3 (z1r^2 alpha1 - z2r^2 alpha2)), so the Jacobian has
    determinant Gamma1 w c^2, zero only if c = 0.

    Returns
    -------
    PendulumInversion
        None with the reason when `applicability` refuses, the Jacobian at zero is singular, or
        the map folds before reaching ``state``.
    """
    applicable, reason = applicability(params)
    if not applicable:
        return PendulumInversion(None, reason)

    def forward(point: np.ndarray) -> np.ndarray:
        return cartesian_state_map(params, point, variant)

    if abs(np.linalg.det(jacobian(forward, np.zeros(4)))) < 1e-12:
        return PendulumInversion(None, "the Jacobian of (41)-(43) at tau = 0 is singular at zero amplitude")
    target = np.array([state.z0, state.v0, state.phi0, state.omega0])
    result = continue_from_zero(forward, target)
    if result.point is None:
        stop = result.stopped_at
        return PendulumInversion(
            None,
            f"(41)-(43) at tau = 0 fold at a10 = {math.hypot(stop[0], stop[1]):.4g}, "
            f"a20 = {math.hypot(stop[2], stop[3]):.4g}: no amplitudes on the branch continuous from zero "
            f"give z0 = {state.z0:.6g}, v0 = {state.v0:.6g}, phi0 = {state.phi0:.6g}, omega0 = {state.omega0:.6g}",
        )
    x1, y1, x2, y2 = result.point
    return PendulumInversion(
        PendulumAmplitudes(math.hypot(x1, y1), math.hypot(x2, y2), math.atan2(y1, x1), math.atan2(y2, x2)),
        f"inverted (41)-(43) at tau = 0 ({variant.value})",
    )
