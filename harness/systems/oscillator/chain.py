"""The oscillator on any springs in series (`harness.core.chain_spec`): physical and dimensionless.

The dimensionless form (`ChainParams`) has the stiffnesses c_i = k_i / k_e in units of the
linear series stiffness k_e = 1 / sum 1 / (k_i f_i'(0)), the laws in z = Z / L with
L = sum L_i0, and the rest lengths in L; the time unit is 1/omega, omega = sqrt(k_e / m).
The map is exact both ways, like the paper's (`harness.systems.oscillator.params`).
"""

from __future__ import annotations

import dataclasses
import functools
import math

from harness.core.case import Scales
from harness.core.chain_spec import Spring, rest_lengths
from harness.core.errors import ParameterError
from harness.core.springs import SeriesChain
from harness.core.validation import require_positive


@dataclasses.dataclass(frozen=True)
class ChainParams:
    """Dimensionless springs in series (module docstring): c_i, laws in z, rest lengths in L.

    Attributes
    ----------
    springs : tuple of Spring
        Dimensionless: ``k`` is c_i = k_i / k_e; ``L0`` is L_i0 / L (they sum to 1).
    """

    springs: tuple[Spring, ...]

    def __post_init__(self) -> None:
        springs = tuple(self.springs)
        if not springs or not all(isinstance(spring, Spring) for spring in springs):
            raise ParameterError(f"springs must be a non-empty list of springs, got {self.springs!r}")
        lengths = rest_lengths(springs)
        if not math.isclose(sum(lengths), 1.0, rel_tol=1e-12):
            raise ParameterError(f"dimensionless rest lengths must sum to 1 (the unit L), got {sum(lengths)!r}")
        object.__setattr__(self, "springs", springs)
        linear = self.chain.linear_stiffness()
        if not math.isclose(linear, 1.0, rel_tol=1e-9):
            raise ParameterError(f"dimensionless stiffnesses must make a series stiffness of 1 (the unit k_e), got {linear!r}")

    @functools.cached_property
    def chain(self) -> SeriesChain:
        return SeriesChain(tuple(spring.k for spring in self.springs), tuple(s.dimensionless_law() for s in self.springs))

    @property
    def rest_lengths(self) -> tuple[float, ...]:
        return rest_lengths(self.springs)

    def to_physical(self, scales: Scales = Scales()) -> PhysicalChain:
        springs = tuple(
            dataclasses.replace(spring, L0=length).scaled(stiffness=1.0 / scales.stiffness, length=1.0 / scales.length)
            for spring, length in zip(self.springs, self.rest_lengths)
        )
        return PhysicalChain(m=scales.mass, springs=springs)

    def describe(self) -> str:
        return " + ".join(spring.describe(dimensionless=True) for spring in self.springs)


@dataclasses.dataclass(frozen=True)
class PhysicalChain:
    """A body of mass m [kg] on physical springs in series, wall side first."""

    m: float
    springs: tuple[Spring, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "m", require_positive("m", self.m))
        if not self.springs:
            raise ParameterError("springs must list at least one spring, got none")
        object.__setattr__(self, "springs", tuple(self.springs))

    @functools.cached_property
    def scales(self) -> Scales:
        laws = [spring.scaled(stiffness=1.0, length=self.length).dimensionless_law() for spring in self.springs]
        compliance = sum(1.0 / (spring.k * law.slope(0.0)) for spring, law in zip(self.springs, laws))
        return Scales(mass=self.m, length=self.length, stiffness=1.0 / compliance)

    @property
    def length(self) -> float:
        return sum(rest_lengths(self.springs))

    def to_dimensionless(self) -> ChainParams:
        scales = self.scales
        springs = tuple(
            dataclasses.replace(spring, L0=length).scaled(stiffness=scales.stiffness, length=scales.length)
            for spring, length in zip(self.springs, rest_lengths(self.springs))
        )
        return ChainParams(springs)
