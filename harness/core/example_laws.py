"""Example user spring laws, importable by path (``harness.core.example_laws:fene``), for tests and docs.

Each is a plain function of one float that numba compiles (nopython), with its derivative
beside it, as a user law must be given (`harness.core.laws.FunctionSpring.from_import_path`).
"""

from __future__ import annotations

#: The FENE law's largest extension, in the length unit: the law is increasing on (-2, 2).
FENE_EXTENSION = 2.0


def fene(z: float) -> float:
    """A finitely extensible spring (bead-spring polymer chains): f = z / (1 - (z/b)^2), b = 2."""
    return z / (1.0 - (z / FENE_EXTENSION) ** 2)


def fene_slope(z: float) -> float:
    """df/dz = (1 + (z/b)^2) / (1 - (z/b)^2)^2."""
    u = (z / FENE_EXTENSION) ** 2
    return (1.0 + u) / (1.0 - u) ** 2


def tanh_like(z: float) -> float:
    """A softening law that saturates: f = z / sqrt(1 + z^2) (f' > 0 everywhere, |f| < 1)."""
    return z / (1.0 + z * z) ** 0.5


def tanh_like_slope(z: float) -> float:
    """df/dz = (1 + z^2)^(-3/2)."""
    return (1.0 + z * z) ** -1.5
