"""The spring pendulum's physics as a `System`: its registration in the systems layer (an entry
point of group ``harness.systems``)."""

from __future__ import annotations

from harness.systems.base import SystemDefinition
from harness.systems.pendulum import equations, params

PENDULUM = SystemDefinition(
    name="pendulum",
    schema=params.SCHEMA,
    signals=("z1", "z2", "phi"),
    position="phi",
    length_unit="L_s",
    energy_of=lambda params, trajectory: equations.massless_energy(
        params, trajectory["z1"] + trajectory["z2"], trajectory["v"], trajectory["phi"], trajectory["omega"]
    ),
)
