"""Inverting an amplitude-to-initial-state map on the branch continuous from zero amplitude.

MSM solutions give the state at tau = 0 as a smooth map of amplitudes and phases. In the
Cartesian coordinates (a cos psi, a sin psi) of each amplitude-phase pair the map is smooth
through zero amplitude, with an invertible Jacobian there. Natural-parameter continuation in
s of the target s * y, s: 0 -> 1, with Newton correction, then follows the branch that starts
at zero; where the Jacobian's determinant changes sign the branch folds, and no solution on
it reaches the target.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

#: Smallest continuation step before the branch is declared folded.
MIN_STEP = 1e-9


@dataclasses.dataclass(frozen=True)
class Continued:
    """The solution point, or None with the point where the continuation stopped."""

    point: np.ndarray | None
    stopped_at: np.ndarray


def jacobian(forward: Callable[[np.ndarray], np.ndarray], point: np.ndarray) -> np.ndarray:
    """Central differences; the maps are polynomial-trigonometric, so this is accurate to ~1e-10."""
    step = 1e-7 * max(1e-3, float(np.linalg.norm(point)))
    columns = []
    for i in range(point.size):
        delta = np.zeros_like(point)
        delta[i] = step
        columns.append((forward(point + delta) - forward(point - delta)) / (2 * step))
    return np.column_stack(columns)


def continue_from_zero(forward: Callable[[np.ndarray], np.ndarray], target: np.ndarray) -> Continued:
    """Solve forward(p) = target along the branch with forward(0) = 0."""
    target = np.asarray(target, dtype=float)
    point = np.zeros_like(target)
    orientation = np.sign(np.linalg.det(jacobian(forward, point)))
    s, ds = 0.0, 0.05
    while s < 1.0:
        ds = min(ds, 1.0 - s)
        candidate = point.copy()
        converged = False
        for _ in range(30):
            jac = jacobian(forward, candidate)
            if np.sign(np.linalg.det(jac)) != orientation:
                break
            delta = np.linalg.solve(jac, forward(candidate) - (s + ds) * target)
            candidate = candidate - delta
            if np.linalg.norm(delta) <= 1e-15 * max(1.0, float(np.linalg.norm(candidate))):
                converged = True
                break
        if converged and np.sign(np.linalg.det(jacobian(forward, candidate))) == orientation:
            point, s = candidate, s + ds
            ds *= 1.5
            continue
        ds *= 0.5
        if ds < MIN_STEP:
            return Continued(None, point)
    return Continued(point, point)
