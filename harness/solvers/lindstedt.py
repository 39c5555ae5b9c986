"""The derived asymptotic solution as a source: a `harness.systems.derivation.Derivation` evaluated densely.

x(tau) = X(omega tau + psi0), z_i(tau) = h_i(X(omega tau + psi0)), v = omega X'(omega tau + psi0),
with omega = omega(A) the truncated Lindstedt-Poincare frequency. The start is either the
derivation's own (A, psi0), or a body state (x0, v0), for which (A, psi0) is found on the branch
of the map (A cos psi0, A sin psi0) -> (x0, v0) continuous from A = 0 (as for the MSM's
(31)-(32), `harness.solvers.msm.continuation`), so the source starts from the same state as the
reference.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from harness.core.errors import ParameterError
from harness.core.trajectory import Trajectory
from harness.solvers.msm.continuation import continue_from_zero
from harness.systems.derivation import Derivation
from harness.systems.oscillator.params import AmplitudePhase, PositionVelocity


def initial_state(derivation: Derivation, amplitude: AmplitudePhase) -> PositionVelocity:
    """(x0, v0) = (X(psi0), omega X'(psi0)) at the derivation's amplitude b0 = A."""
    state = derivation.state(amplitude.psi0, amplitude.b0)
    return PositionVelocity(float(state["x"]), float(state["v"]))


def _map_cartesian(derivation: Derivation, point: np.ndarray) -> np.ndarray:
    """(x0, v0) as a function of (A cos psi0, A sin psi0)."""
    amplitude = math.hypot(*point)
    if amplitude == 0.0:
        return np.zeros(2)
    state = derivation.state(math.atan2(point[1], point[0]), amplitude)
    return np.array([float(state["x"]), float(state["v"])])


def invert_initial_state(derivation: Derivation, state: PositionVelocity) -> AmplitudePhase:
    """(A, psi0) with `initial_state` = (x0, v0), on the branch continuous from A = 0.

    Raises
    ------
    ParameterError
        Where the map folds before reaching the state: no amplitude on that branch starts there.
    """
    result = continue_from_zero(lambda p: _map_cartesian(derivation, p), np.array([state.z0, state.v0]))
    if result.point is None:
        raise ParameterError(
            f"initial state must be reachable from A = 0 by the derived map (x0, v0)(A, psi0), got "
            f"x0 = {state.z0:.6g}, v0 = {state.v0:.6g}: the map folds at A = {math.hypot(*result.stopped_at):.4g}"
        )
    return AmplitudePhase(math.hypot(*result.point), math.atan2(result.point[1], result.point[0]))


@dataclasses.dataclass(frozen=True)
class LindstedtSolution:
    """The derived waveforms on [0, t_end]; satisfies `harness.core.trajectory.Solution`.

    Signals: "x", "z1" ... "zN", "v".

    Attributes
    ----------
    derivation : Derivation
        Numeric (no free parameters).
    amplitude : float
        A, in the derivation's `harness.systems.derivation.Amplitude`.
    psi0 : float
    frequency : float
        omega(A).
    t_end : float
    """

    derivation: Derivation
    amplitude: float
    psi0: float
    frequency: float
    t_end: float
    source: str = "derived"

    @classmethod
    def of(
        cls,
        derivation: Derivation,
        initial: AmplitudePhase | PositionVelocity,
        *,
        t_end: float,
        source: str = "derived",
    ) -> LindstedtSolution:
        """From the derivation's amplitude and phase, or from a body state (x0, v0) (`invert_initial_state`)."""
        if not (math.isfinite(t_end) and t_end > 0.0):
            raise ParameterError(f"t_end must be finite and > 0, got {t_end!r}")
        amplitude = invert_initial_state(derivation, initial) if isinstance(initial, PositionVelocity) else initial
        frequency = derivation.angular_frequency(amplitude.b0)
        if not frequency > 0.0:
            raise ParameterError(
                f"derived frequency must be > 0, got omega = {frequency!r} at A = {amplitude.b0!r}: the "
                f"truncated series has no meaning there"
            )
        return cls(derivation, amplitude.b0, amplitude.psi0, frequency, t_end, source)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.frequency

    def evaluate(self, t) -> Trajectory:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return Trajectory(self.source, t, self.derivation.state(self.frequency * t + self.psi0, self.amplitude))
