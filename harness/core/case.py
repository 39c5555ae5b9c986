"""What solvers get: a case (parameters, initial state, name) and the scales of its physical form."""

from __future__ import annotations

import dataclasses
import math
from typing import Generic, Protocol, TypeVar

from harness.core.validation import require_positive


@dataclasses.dataclass(frozen=True)
class Scales:
    """Reference scales that turn dimensionless quantities into SI ones.

    Attributes
    ----------
    mass : float
        m [kg], the body's mass.
    length : float
        L = L10 + L20 [m].
    stiffness : float
        k_e = k1 k2 / (k1 + k2) [N/m], the linear series stiffness.
    """

    mass: float = 1.0
    length: float = 1.0
    stiffness: float = 1.0

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            require_positive(f"scale {field.name}", getattr(self, field.name))

    @property
    def omega(self) -> float:
        """omega = sqrt(k_e/m) [rad/s]: tau = omega t."""
        return math.sqrt(self.stiffness / self.mass)


class Parameters(Protocol):
    """What a system's dimensionless parameters provide to the shared layers."""

    @property
    def rest_lengths(self) -> tuple[float, ...]:
        """Natural lengths of the springs, in the system's length unit."""
        ...

    def to_physical(self, scales: Scales) -> object:
        """The SI form of the parameters under ``scales``."""
        ...


ParamsT = TypeVar("ParamsT", bound=Parameters)
InitialT = TypeVar("InitialT")


@dataclasses.dataclass(frozen=True)
class Case(Generic[ParamsT, InitialT]):
    """A system's parameters and initial state, and the name of its outputs: what solvers get."""

    params: ParamsT
    initial: InitialT
    name: str


@dataclasses.dataclass(frozen=True)
class ScaledCase(Generic[ParamsT, InitialT]):
    """A case together with the scales that give its physical form."""

    case: Case[ParamsT, InitialT]
    scales: Scales

    @property
    def physical(self):
        return self.case.params.to_physical(self.scales)
