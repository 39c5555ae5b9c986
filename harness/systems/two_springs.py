"""The paper's two cubic springs in series, shared by both systems' parameters.

Dimensionless: lam = k2/k1 > 0 and alpha_i = Lambda_i l^2 >= 0 in the system's length unit l;
physical: the body's mass and each spring's k_i, Lambda_i and natural length L_i0 (SI).
"""

from __future__ import annotations

import dataclasses

from harness.core.springs import SeriesChain, series_stiffnesses
from harness.core.validation import require_nonnegative, require_positive


@dataclasses.dataclass(frozen=True)
class TwoCubicSprings:
    """lam = k2/k1 > 0 and alpha_i = Lambda_i l^2 >= 0 (hard springs, paper Sections 2-3)."""

    lam: float
    alpha1: float
    alpha2: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "lam", require_positive("lam", self.lam))
        object.__setattr__(self, "alpha1", require_nonnegative("alpha1", self.alpha1))
        object.__setattr__(self, "alpha2", require_nonnegative("alpha2", self.alpha2))

    @property
    def stiffnesses(self) -> tuple[float, float]:
        """Spring stiffnesses in units of k_e (`harness.core.springs.series_stiffnesses`)."""
        return series_stiffnesses(self.lam)

    @property
    def alphas(self) -> tuple[float, float]:
        return (self.alpha1, self.alpha2)

    @property
    def chain(self) -> SeriesChain:
        """The two springs in units of k_e and of the length unit, elongations total ones."""
        return SeriesChain.paper(self.lam, self.alpha1, self.alpha2)


@dataclasses.dataclass(frozen=True)
class PhysicalTwoCubicSprings:
    """The body and its two springs, SI units.

    Attributes
    ----------
    m : float
        Body mass [kg].
    k1, k2 : float
        Linear stiffnesses [N/m] of the wall-side (or pivot-side) and body-side springs.
    Lambda1, Lambda2 : float
        Cubic coefficients [1/m^2]: F_i = k_i (Z_i + Lambda_i Z_i^3).
    L10, L20 : float
        Natural lengths [m].
    """

    m: float
    k1: float
    k2: float
    Lambda1: float
    Lambda2: float
    L10: float
    L20: float

    def __post_init__(self) -> None:
        for name in ("m", "k1", "k2", "L10", "L20"):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        for name in ("Lambda1", "Lambda2"):
            object.__setattr__(self, name, require_nonnegative(name, getattr(self, name)))
