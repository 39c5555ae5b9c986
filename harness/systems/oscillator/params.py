"""Parameters of the 1-DoF oscillator (paper Section 2), physical and dimensionless.

The dimensionless form is the one of eqs. (5)-(7), with the corrected time scale of
ERRATA item 1::

    k_e = k1 k2 / (k1 + k2),   omega = sqrt(k_e / m),   tau = omega t,
    L = L10 + L20,   z_i = Z_i / L,   alpha_i = Lambda_i L**2,   lam = k2 / k1,
    z0 = Z0 / L,   v0 = V0 / (L omega).

The map is exact in both directions: a dimensionless set together with its `Scales`
(m, L, k_e) gives back the physical set.
"""

from __future__ import annotations

import dataclasses

from harness.core.case import Case, Scales
from harness.core.errors import ParameterError
from harness.core.schema import CaseSchema, InitialGroup, preset_cases
from harness.core.springs import series_stiffness, spring_constants
from harness.core.validation import require_finite_fields, require_open_unit
from harness.systems.oscillator.chain import ChainParams, PhysicalChain
from harness.systems.two_springs import PhysicalTwoCubicSprings, TwoCubicSprings


@dataclasses.dataclass(frozen=True)
class OscillatorParams(TwoCubicSprings):
    """Dimensionless parameters of eqs. (5)-(6).

    Attributes
    ----------
    lam : float
        lambda = k2/k1 > 0.
    alpha1, alpha2 : float
        alpha_i = Lambda_i L**2 >= 0.
    l1_fraction : float
        L10 / L, in (0, 1). Only the geometry (3D view, spring lengths) sees it.
    """

    l1_fraction: float = 0.5

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "l1_fraction", require_open_unit("l1_fraction", self.l1_fraction))

    @property
    def rest_lengths(self) -> tuple[float, float]:
        """L10/L and L20/L."""
        return (self.l1_fraction, 1.0 - self.l1_fraction)

    def to_physical(self, scales: Scales = Scales()) -> PhysicalOscillatorParams:
        k1, k2 = spring_constants(self.lam, scales.stiffness)
        return PhysicalOscillatorParams(
            m=scales.mass,
            k1=k1,
            k2=k2,
            Lambda1=self.alpha1 / scales.length**2,
            Lambda2=self.alpha2 / scales.length**2,
            L10=self.l1_fraction * scales.length,
            L20=(1.0 - self.l1_fraction) * scales.length,
        )


@dataclasses.dataclass(frozen=True)
class PhysicalOscillatorParams(PhysicalTwoCubicSprings):
    """Physical parameters of eqs. (1)-(3), SI units (`PhysicalTwoCubicSprings`)."""

    @property
    def scales(self) -> Scales:
        return Scales(
            mass=self.m,
            length=self.L10 + self.L20,
            stiffness=series_stiffness(self.k1, self.k2),
        )

    def to_dimensionless(self) -> OscillatorParams:
        length = self.L10 + self.L20
        return OscillatorParams(
            lam=self.k2 / self.k1,
            alpha1=self.Lambda1 * length**2,
            alpha2=self.Lambda2 * length**2,
            l1_fraction=self.L10 / length,
        )


@dataclasses.dataclass(frozen=True)
class AmplitudePhase:
    """Initial state as the MSM amplitude and phase (b0, psi0) of eq. (27)."""

    b0: float
    psi0: float = 0.0

    def __post_init__(self) -> None:
        require_finite_fields(self, ("b0", "psi0"))
        if self.b0 <= 0.0:
            raise ParameterError(f"b0 must be > 0 (b0 = 0 is no motion), got {self.b0!r}", field="b0")


@dataclasses.dataclass(frozen=True)
class PositionVelocity:
    """Initial state (z0, v0) of eq. (7): body displacement and velocity, dimensionless."""

    z0: float
    v0: float = 0.0

    def __post_init__(self) -> None:
        require_finite_fields(self, ("z0", "v0"))
        if self.z0 == 0.0 and self.v0 == 0.0:
            raise ParameterError("z0 and v0 must not both be 0 (that is no motion), got z0 = v0 = 0", field="z0")



INITIAL_GROUPS = {
    "amplitude": InitialGroup(("b0", "psi0"), AmplitudePhase, {"b0": 0.0, "psi0": 0.0}),
    "state": InitialGroup(("z0", "v0"), PositionVelocity, {"z0": 0.0, "v0": 0.0}),
    "physical state": InitialGroup(
        ("Z0", "V0"),
        PositionVelocity,
        {"Z0": 0.0, "V0": 0.0},
        lambda v, scales: {"z0": v["Z0"] / scales.length, "v0": v["V0"] / (scales.length * scales.omega)},
    ),
}

def chain_case(springs, m: float) -> tuple[ChainParams, Scales]:
    """The dimensionless chain and its scales of physical ``springs`` holding a body of mass m."""
    physical = PhysicalChain(m=m, springs=tuple(springs))
    return physical.to_dimensionless(), physical.scales


#: Fig. 2(a) and 2(b) (caption values) and the chain presets: ``harness/scenarios/*.toml``.
PRESETS: dict[str, Case] = preset_cases("oscillator", OscillatorParams, INITIAL_GROUPS, chain_case)

#: What ``--set`` and scenario files may say about an oscillator case.
SCHEMA = CaseSchema(
    system="oscillator",
    presets=PRESETS,
    # Fig. 2(b): the case the MSM describes well.
    default_preset="fig2b",
    dimensionless_names=("lam", "alpha1", "alpha2", "l1_fraction"),
    physical_names=("m", "k1", "k2", "Lambda1", "Lambda2", "L10", "L20"),
    initial_groups=INITIAL_GROUPS,
    chain=chain_case,
    chain_initial_groups=("state", "physical state"),
)
