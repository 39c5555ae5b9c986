"""What a system's physics provides to the layers above (the `System` Protocol)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, Protocol, runtime_checkable

import numpy as np

from harness.core.schema import CaseSchema
from harness.core.trajectory import Trajectory


@runtime_checkable
class System(Protocol):
    """One system's physics, defined once.

    1. ``name``: the key in every registry (runs, outputs, CLI) and in the JSON summary;
    2. ``schema``: its parameters, presets and initial-state groups (`CaseSchema`);
    3. ``signals``: the signals compared between sources; ``position``: the one whose zero
       crossings and extremes give the period and the amplitude;
    4. ``length_unit``: the unit of every length it reports;
    5. ``massless_energy(params, trajectory)``: the energy of the massless model along a
       trajectory, for sources that do not carry their own.
    """

    @property
    def name(self) -> str: ...

    @property
    def schema(self) -> CaseSchema: ...

    @property
    def signals(self) -> tuple[str, ...]: ...

    @property
    def position(self) -> str: ...

    @property
    def length_unit(self) -> str: ...

    def massless_energy(self, params: Any, trajectory: Trajectory) -> np.ndarray: ...


@dataclasses.dataclass(frozen=True)
class SystemDefinition:
    """A `System` assembled from a system's modules (e.g. `harness.systems.oscillator.system`)."""

    name: str
    schema: CaseSchema
    signals: tuple[str, ...]
    position: str
    length_unit: str
    energy_of: Callable[[Any, Trajectory], np.ndarray]

    def massless_energy(self, params: Any, trajectory: Trajectory) -> np.ndarray:
        return self.energy_of(params, trajectory)
