"""The systems the harness knows. Adding one is adding its package and one entry here; each
higher layer keeps its own registry (runs, outputs, CLI) keyed by the same name."""

from __future__ import annotations

from collections.abc import Mapping

from harness.systems.base import System, SystemDefinition
from harness.systems.oscillator import equations as oscillator_equations
from harness.systems.oscillator import params as oscillator_params
from harness.systems.pendulum import equations as pendulum_equations
from harness.systems.pendulum import params as pendulum_params

OSCILLATOR = SystemDefinition(
    name="oscillator",
    schema=oscillator_params.SCHEMA,
    signals=("z1", "z2", "x"),
    position="x",
    length_unit="L",
    energy_of=lambda params, trajectory: oscillator_equations.massless_energy(params.chain, trajectory["x"], trajectory["v"]),
)

PENDULUM = SystemDefinition(
    name="pendulum",
    schema=pendulum_params.SCHEMA,
    signals=("z1", "z2", "phi"),
    position="phi",
    length_unit="L_s",
    energy_of=lambda params, trajectory: pendulum_equations.massless_energy(
        params, trajectory["z1"] + trajectory["z2"], trajectory["v"], trajectory["phi"], trajectory["omega"]
    ),
)

SYSTEMS: Mapping[str, System] = {system.name: system for system in (OSCILLATOR, PENDULUM)}
