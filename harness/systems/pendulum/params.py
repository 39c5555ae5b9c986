"""Parameters of the spring pendulum (paper Section 3), physical and dimensionless.

The length unit is the static length L_s = L10 + L20 + Z1r + Z2r (ERRATA item 5): only then
are eqs. (34)-(36) the exact Lagrangian equations. With tau = omega t, omega = sqrt(k_e/m),

    lam = k2/k1,  alpha_i = Lambda_i L_s^2,  w^2 = g / (L_s omega^2),
    z_i = (Z_i - Z_ir) / L_s   (deviation of spring i from its static elongation),

and the static elongations z_ir = Z_ir / L_s solve (38), item 4 corrected:

    z2r (1 + alpha2 z2r^2) = w^2 / (1 + lam),   z1r (1 + alpha1 z1r^2) = lam w^2 / (1 + lam),

i.e. the chain carries the force w^2 (the weight, units of k_e L_s). The radius of the bob is
1 + z1 + z2 and the natural length of the chain 1 - z1r - z2r, which must be > 0: that bounds w.

`natural_length_unit` gives the same motion in the unit L = L10 + L20 of the paper's text.
"""

from __future__ import annotations

import dataclasses
import math

from harness.core.case import Case, Scales
from harness.core.errors import ParameterError
from harness.core.schema import CaseSchema, InitialGroup, preset_cases
from harness.core.springs import CubicSpring, SeriesChain, series_stiffness, spring_constants
from harness.core.validation import require_finite, require_finite_fields, require_open_unit, require_positive
from harness.systems.two_springs import PhysicalTwoCubicSprings, TwoCubicSprings


def swing_frequency_bound(lam: float, alpha1: float, alpha2: float) -> float:
    """The largest w with a positive natural length: the chain force that stretches it to L_s."""
    return math.sqrt(SeriesChain.paper(lam, alpha1, alpha2).force_at(1.0))


@dataclasses.dataclass(frozen=True)
class PendulumParams(TwoCubicSprings):
    """Dimensionless parameters of eqs. (34)-(36), unit L_s.

    Attributes
    ----------
    lam : float
        k2/k1 > 0.
    alpha1, alpha2 : float
        Lambda_i L_s^2 >= 0.
    w : float
        sqrt(g / (L_s omega^2)) > 0, below `swing_frequency_bound`.
    l1_fraction : float
        L10 / (L10 + L20), in (0, 1); only the geometry sees it.
    """

    w: float
    l1_fraction: float = 0.5

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "l1_fraction", require_open_unit("l1_fraction", self.l1_fraction))
        w = require_finite("w", self.w)
        bound = swing_frequency_bound(self.lam, self.alpha1, self.alpha2)
        if not 0.0 < w < bound:
            raise ParameterError(
                f"w must be in (0, {bound:.6g}) (the natural length 1 - z1r - z2r must be > 0 at "
                f"lam = {self.lam:g}, alpha1 = {self.alpha1:g}, alpha2 = {self.alpha2:g}), got {self.w!r}",
                field="w",
            )
        object.__setattr__(self, "w", w)

    @property
    def static_force(self) -> float:
        """w^2: the weight carried by the chain at rest."""
        return self.w**2

    @property
    def static_elongations(self) -> tuple[float, float]:
        """(z1r, z2r) from (38), item 4 corrected."""
        return self.chain.elongations(self.static_force)

    @property
    def natural_length(self) -> float:
        """(L10 + L20) / L_s = 1 - z1r - z2r."""
        return 1.0 - sum(self.static_elongations)

    @property
    def rest_lengths(self) -> tuple[float, float]:
        """L10 / L_s and L20 / L_s."""
        return (self.l1_fraction * self.natural_length, (1.0 - self.l1_fraction) * self.natural_length)

    def to_physical(self, scales: Scales = Scales()) -> PhysicalPendulumParams:
        """The SI form; ``scales.length`` is L_s here."""
        k1, k2 = spring_constants(self.lam, scales.stiffness)
        natural = self.natural_length * scales.length
        return PhysicalPendulumParams(
            m=scales.mass,
            k1=k1,
            k2=k2,
            Lambda1=self.alpha1 / scales.length**2,
            Lambda2=self.alpha2 / scales.length**2,
            L10=self.l1_fraction * natural,
            L20=(1.0 - self.l1_fraction) * natural,
            g=self.w**2 * scales.length * scales.omega**2,
        )


@dataclasses.dataclass(frozen=True)
class PhysicalPendulumParams(PhysicalTwoCubicSprings):
    """Physical parameters, SI units: the springs and body (`PhysicalTwoCubicSprings`) and
    gravity g [m/s^2]."""

    g: float

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "g", require_positive("g", self.g))

    @property
    def static_elongations(self) -> tuple[float, float]:
        """(Z1r, Z2r) [m]: each spring carries the weight m g."""
        weight = self.m * self.g
        return (
            CubicSpring(self.Lambda1).elongation(weight / self.k1),
            CubicSpring(self.Lambda2).elongation(weight / self.k2),
        )

    @property
    def static_length(self) -> float:
        """L_s = L10 + L20 + Z1r + Z2r [m]."""
        return self.L10 + self.L20 + sum(self.static_elongations)

    @property
    def scales(self) -> Scales:
        """m, L_s and k_e."""
        return Scales(mass=self.m, length=self.static_length, stiffness=series_stiffness(self.k1, self.k2))

    def to_dimensionless(self) -> PendulumParams:
        scales = self.scales
        return PendulumParams(
            lam=self.k2 / self.k1,
            alpha1=self.Lambda1 * scales.length**2,
            alpha2=self.Lambda2 * scales.length**2,
            w=math.sqrt(self.g / (scales.length * scales.omega**2)),
            l1_fraction=self.L10 / (self.L10 + self.L20),
        )


@dataclasses.dataclass(frozen=True)
class NaturalLengthUnit:
    """The same system in the unit L = L10 + L20 (the unit the paper's text claims).

    With q = L_s / L = 1 / (1 - z1r - z2r): alpha_i^L = alpha_i / q^2, w_L^2 = q w^2, lengths
    times q. The radius is then 1 + z1r^L + z2r^L + z1^L + z2^L, not 1 + z1^L + z2^L.
    """

    ratio: float
    alpha1: float
    alpha2: float
    w: float
    static_elongations: tuple[float, float]


def natural_length_unit(params: PendulumParams) -> NaturalLengthUnit:
    ratio = 1.0 / params.natural_length
    return NaturalLengthUnit(
        ratio=ratio,
        alpha1=params.alpha1 / ratio**2,
        alpha2=params.alpha2 / ratio**2,
        w=params.w * math.sqrt(ratio),
        static_elongations=tuple(z * ratio for z in params.static_elongations),
    )


@dataclasses.dataclass(frozen=True)
class PendulumAmplitudes:
    """Initial state as the MSM amplitudes and phases of (41)-(43): a10, a20, psi10, psi20."""

    a10: float
    a20: float
    psi10: float = 0.0
    psi20: float = 0.0

    def __post_init__(self) -> None:
        require_finite_fields(self, ("a10", "a20", "psi10", "psi20"))
        if self.a10 < 0.0 or self.a20 < 0.0:
            raise ParameterError(f"a10 and a20 must be >= 0, got a10 = {self.a10!r}, a20 = {self.a20!r}", field="a10" if self.a10 < 0.0 else "a20")
        if self.a10 == 0.0 and self.a20 == 0.0:
            raise ParameterError("a10 and a20 must not both be 0 (that is no motion), got a10 = a20 = 0", field="a10")


@dataclasses.dataclass(frozen=True)
class PendulumState:
    """Initial state (37): z0 = z1 + z2, v0 = its rate (deviation from static), phi0, omega0."""

    z0: float
    v0: float
    phi0: float
    omega0: float

    def __post_init__(self) -> None:
        require_finite_fields(self, ("z0", "v0", "phi0", "omega0"))
        if self.z0 == self.v0 == self.phi0 == self.omega0 == 0.0:
            raise ParameterError("z0, v0, phi0, omega0 must not all be 0 (that is rest), got all 0", field="z0")
        if not abs(self.phi0) < math.pi:
            raise ParameterError(f"phi0 must be in (-pi, pi), got {self.phi0!r}", field="phi0")




INITIAL_GROUPS = {
    "amplitudes": InitialGroup(
        ("a10", "a20", "psi10", "psi20"), PendulumAmplitudes, {"a10": 0.0, "a20": 0.0, "psi10": 0.0, "psi20": 0.0}
    ),
    "state": InitialGroup(
        ("z0", "v0", "phi0", "omega0"), PendulumState, {"z0": 0.0, "v0": 0.0, "phi0": 0.0, "omega0": 0.0}
    ),
}

#: Fig. 6: ``harness/scenarios/fig6.toml``; the paper omits w, 0.7 is our choice (ERRATA item 11).
PRESETS: dict[str, Case] = preset_cases("pendulum", PendulumParams, INITIAL_GROUPS)

#: What ``--set`` and scenario files may say about a pendulum case.
SCHEMA = CaseSchema(
    system="pendulum",
    presets=PRESETS,
    default_preset="fig6",
    dimensionless_names=("lam", "alpha1", "alpha2", "w", "l1_fraction"),
    physical_names=("m", "k1", "k2", "Lambda1", "Lambda2", "L10", "L20", "g"),
    initial_groups=INITIAL_GROUPS,
)
