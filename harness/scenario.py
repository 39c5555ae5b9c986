"""Building an oscillator case from a preset and NAME=VALUE overrides.

The same rules serve the CLI's ``--set`` and, later, scenario files:

- dimensionless names: lam, alpha1, alpha2, l1_fraction;
- physical names (SI): m, k1, k2, Lambda1, Lambda2, L10, L20; they edit the physical form of
  the preset (with m = L = k_e = 1 for a dimensionless preset), which is then converted back;
- initial state, one group only: (b0, psi0), or (z0, v0), or physical (Z0 [m], V0 [m/s]).

Mixing dimensionless and physical parameter names, or two initial-state groups, is refused:
there would be no single meaning for the result.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from harness.errors import ParameterError
from harness.params import (
    PRESETS,
    AmplitudePhase,
    OscillatorCase,
    PhysicalOscillatorParams,
    PositionVelocity,
    Scales,
    require_finite,
)

DIMENSIONLESS_NAMES = ("lam", "alpha1", "alpha2", "l1_fraction")
PHYSICAL_NAMES = ("m", "k1", "k2", "Lambda1", "Lambda2", "L10", "L20")
INITIAL_GROUPS = {"amplitude": ("b0", "psi0"), "state": ("z0", "v0"), "physical state": ("Z0", "V0")}
ALL_NAMES = DIMENSIONLESS_NAMES + PHYSICAL_NAMES + sum(INITIAL_GROUPS.values(), ())

#: The case when no preset is named: Fig. 2(b), the one the MSM describes well.
DEFAULT_PRESET = "fig2b"


@dataclasses.dataclass(frozen=True)
class ScaledCase:
    """A case together with the scales that give its physical form."""

    case: OscillatorCase
    scales: Scales

    @property
    def physical(self) -> PhysicalOscillatorParams:
        return self.case.params.to_physical(self.scales)


def parse_assignments(assignments: list[str]) -> dict[str, float]:
    """``["lam=8", ...]`` -> ``{"lam": 8.0}``, refusing unknown names, repeats and non-numbers."""
    values: dict[str, float] = {}
    for item in assignments:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep:
            raise ParameterError(f"--set must be NAME=VALUE, got {item!r}")
        if name not in ALL_NAMES:
            raise ParameterError(f"--set name must be one of {', '.join(ALL_NAMES)}, got {name!r}")
        if name in values:
            raise ParameterError(f"--set {name} must be given once, got it twice")
        values[name] = require_finite(name, text.strip())
    return values


def build_case(preset: str | None, overrides: Mapping[str, float]) -> ScaledCase:
    """The preset's case (default `DEFAULT_PRESET`) with ``overrides`` applied; validated."""
    if preset is not None and preset not in PRESETS:
        raise ParameterError(f"--preset must be one of {', '.join(PRESETS)}, got {preset!r}")
    base = PRESETS[preset or DEFAULT_PRESET]
    dimensionless = [n for n in DIMENSIONLESS_NAMES if n in overrides]
    physical = [n for n in PHYSICAL_NAMES if n in overrides]
    if dimensionless and physical:
        raise ParameterError(
            f"--set must use dimensionless ({', '.join(dimensionless)}) or physical "
            f"({', '.join(physical)}) parameter names, not both"
        )
    if physical:
        edited = dataclasses.replace(base.params.to_physical(), **{n: overrides[n] for n in physical})
        params, scales = edited.to_dimensionless(), edited.scales
    else:
        params = dataclasses.replace(base.params, **{n: overrides[n] for n in dimensionless})
        scales = Scales()
    initial = _initial_state(base.initial, overrides, scales)
    name = preset if preset and not overrides else (f"{preset}-custom" if preset else "oscillator")
    return ScaledCase(OscillatorCase(params, initial, name), scales)


def _initial_state(base, overrides: Mapping[str, float], scales: Scales):
    given = [group for group, names in INITIAL_GROUPS.items() if any(n in overrides for n in names)]
    if len(given) > 1:
        raise ParameterError(
            "initial state must be one group of " + " or ".join(f"({', '.join(n)})" for n in INITIAL_GROUPS.values())
            + f", got names from {' and '.join(given)}"
        )
    if not given:
        return base
    group = given[0]
    if group == "amplitude":
        start = base if isinstance(base, AmplitudePhase) else AmplitudePhase(b0=overrides.get("b0", 0.0))
        return dataclasses.replace(start, **{n: overrides[n] for n in INITIAL_GROUPS[group] if n in overrides})
    if group == "state":
        return PositionVelocity(overrides.get("z0", 0.0), overrides.get("v0", 0.0))
    return PositionVelocity(
        overrides.get("Z0", 0.0) / scales.length,
        overrides.get("V0", 0.0) / (scales.length * scales.omega),
    )

