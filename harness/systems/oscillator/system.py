"""The oscillator's physics as a `System`: its registration in the systems layer (an entry
point of group ``harness.systems``)."""

from __future__ import annotations

from harness.systems.base import SystemDefinition
from harness.systems.oscillator import equations, params

OSCILLATOR = SystemDefinition(
    name="oscillator",
    schema=params.SCHEMA,
    signals=("z1", "z2", "x"),
    position="x",
    length_unit="L",
    energy_of=lambda params, trajectory: equations.massless_energy(params.chain, trajectory["x"], trajectory["v"]),
)
