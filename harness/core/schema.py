"""Building a case from a preset and NAME=VALUE overrides, by one `CaseSchema` per system.

The same rules serve the CLI's ``--set``, the API's ``overrides`` and scenario files'
``[parameters]`` and ``[initial]`` (oscillator names shown):

- dimensionless names: lam, alpha1, alpha2, l1_fraction;
- physical names (SI): m, k1, k2, Lambda1, Lambda2, L10, L20; they edit the physical form of
  the preset (with m = L = k_e = 1 for a dimensionless preset), which is then converted back;
- initial state, one group only: (b0, psi0), or (z0, v0), or physical (Z0 [m], V0 [m/s]);
  names of the group left out keep the preset's value if its state is of that kind.

Mixing dimensionless and physical parameter names, or two initial-state groups, is refused:
there would be no single meaning for the result. Errors name the parameters (``field`` is the
name, or ``"parameters"``, ``"initial"``, ``"springs"`` for a group), never a command-line flag.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence

from harness.core.case import Case, Parameters, Scales, ScaledCase
from harness.core.chain_spec import Spring, is_paper_chain, paper_overrides
from harness.core.errors import ParameterError
from harness.core.validation import require_finite

#: (springs, body mass) -> (dimensionless parameters, scales) of a system's general chain.
ChainBuilder = Callable[[Sequence[Spring], float], tuple[Parameters, Scales]]

@dataclasses.dataclass(frozen=True)
class InitialGroup:
    """One way of giving the initial state.

    Attributes
    ----------
    names : tuple of str
        The parameter names of the group.
    kind : type
        The initial-state dataclass it builds.
    defaults : mapping
        Values of names not given (when the preset's state is of another kind).
    to_fields : callable or None
        (values, scales) -> the fields of ``kind``, for groups in physical units.
    """

    names: tuple[str, ...]
    kind: type
    defaults: Mapping[str, float]
    to_fields: Callable[[Mapping[str, float], Scales], dict] | None = None


@dataclasses.dataclass(frozen=True)
class CaseSchema:
    """What overrides (``--set``, ``[parameters]``, ``[initial]``) may say about one system's case."""

    system: str
    presets: Mapping[str, Case]
    default_preset: str
    dimensionless_names: tuple[str, ...]
    physical_names: tuple[str, ...]
    initial_groups: Mapping[str, InitialGroup]
    #: (springs, body mass) -> (dimensionless params, scales) of a general chain; None where the
    #: system takes only the paper's two cubic springs.
    chain: ChainBuilder | None = None
    #: The initial-state groups a general chain accepts (the others are the MSM's amplitudes).
    chain_initial_groups: tuple[str, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        groups = sum((g.names for g in self.initial_groups.values()), ())
        return self.dimensionless_names + self.physical_names + groups


def parse_assignments(assignments: list[str], schema: CaseSchema) -> dict[str, float]:
    """``["lam=8", ...]`` -> ``{"lam": 8.0}``, refusing unknown names, repeats and non-numbers."""
    values: dict[str, float] = {}
    for item in assignments:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep:
            raise ParameterError(f"an override must be NAME=VALUE, got {item!r}", field="overrides")
        if name not in schema.names:
            raise ParameterError(
                f"parameter or initial-state name must be one of {', '.join(schema.names)}, got {name!r}", field="overrides"
            )
        if name in values:
            raise ParameterError(f"{name} must be given once, got it twice", field=name)
        values[name] = require_finite(name, text.strip())
    return values


def build_case(
    preset: str | None, overrides: Mapping[str, float], schema: CaseSchema, springs: Sequence[Spring] = ()
) -> ScaledCase:
    """The preset's case (default ``schema.default_preset``) with ``overrides`` applied; validated.

    ``springs`` (physical, wall side first) replace the preset's chain: two cubic springs as the
    physical names k1, Lambda1, L10, k2, ... (the paper's chain), any other list as the
    system's general chain (`CaseSchema.chain`); only the body's names (m, g) may join them.
    """
    if preset is not None and preset not in schema.presets:
        raise ParameterError(f"preset must be one of {', '.join(schema.presets)}, got {preset!r}", field="preset")
    base = schema.presets[preset or schema.default_preset]
    if springs:
        chain_names = [n for n in (*schema.dimensionless_names, *schema.physical_names) if n in overrides and n not in ("m", "g")]
        if chain_names:
            raise ParameterError(
                f"springs and parameter {chain_names[0]} must not both be given: both describe the chain (only the "
                "body's m may join the springs)",
                field="springs",
            )
        if is_paper_chain(springs):
            return build_case(preset, {**overrides, **paper_overrides(springs)}, schema)
        return _chain_case(base, preset, overrides, schema, springs)
    dimensionless = [n for n in schema.dimensionless_names if n in overrides]
    physical = [n for n in schema.physical_names if n in overrides]
    if dimensionless and physical:
        raise ParameterError(
            f"parameters must be dimensionless ({', '.join(schema.dimensionless_names)}) or physical "
            f"({', '.join(schema.physical_names)}), not both, got {', '.join(dimensionless)} and {', '.join(physical)}",
            field="parameters",
        )
    chain_edits = [n for n in dimensionless + physical if n != "m"]
    if hasattr(base.params, "springs") and chain_edits:
        raise ParameterError(
            f"{chain_edits[0]} must not edit the chain preset {base.name!r}, whose springs are a list: give the "
            "springs instead (only the body's m may be set)",
            field=chain_edits[0],
        )
    if physical:
        edited = dataclasses.replace(base.params.to_physical(), **{n: overrides[n] for n in physical})
        params, scales = edited.to_dimensionless(), edited.scales
    else:
        params = dataclasses.replace(base.params, **{n: overrides[n] for n in dimensionless})
        scales = Scales()
    if hasattr(base.params, "springs"):
        initial = _chain_initial_state(schema, base.initial, overrides, scales, f"the chain preset {base.name!r}")
    else:
        initial = _initial_state(schema, base.initial, overrides, scales)
    # The outputs are named after the preset asked for, else after the system.
    name = preset or schema.system
    return ScaledCase(dataclasses.replace(base, params=params, initial=initial, name=name), scales)


def _chain_case(base: Case, preset: str | None, overrides: Mapping[str, float], schema: CaseSchema, springs) -> ScaledCase:
    descriptions = ", ".join(spring.describe() for spring in springs)
    if schema.chain is None:
        raise ParameterError(
            f"springs of {schema.system} must be two cubic springs (the paper's chain; other laws and N springs "
            f"are for the oscillator), got {descriptions}",
            field="springs",
        )
    params, scales = schema.chain(springs, overrides.get("m", 1.0))
    initial = _chain_initial_state(schema, base.initial, overrides, scales, descriptions)
    name = preset or schema.system
    return ScaledCase(Case(params, initial, name), scales)


def _chain_initial_state(schema: CaseSchema, base, overrides: Mapping[str, float], scales: Scales, chain: str):
    """`_initial_state` of a general chain (``chain`` describes it), which takes only the
    schema's `CaseSchema.chain_initial_groups`."""
    initial = _initial_state(schema, base, overrides, scales)
    allowed = [schema.initial_groups[key] for key in schema.chain_initial_groups]
    if not any(isinstance(initial, group.kind) for group in allowed):
        names = " or ".join(", ".join(group.names) for group in allowed)
        given = [n for n in schema.names if n in overrides and n not in schema.dimensionless_names + schema.physical_names]
        got = ", ".join(given) if given else f"the preset's {', '.join(dataclasses.asdict(base))}"
        raise ParameterError(
            f"initial state of a chain other than the paper's must be {names} (the MSM's amplitudes need its two "
            f"cubic springs), got {got} for {chain}",
            field="initial",
        )
    return initial


def _initial_state(schema: CaseSchema, base, overrides: Mapping[str, float], scales: Scales):
    given = [key for key, group in schema.initial_groups.items() if any(n in overrides for n in group.names)]
    if len(given) > 1:
        names = [n for key in given for n in schema.initial_groups[key].names if n in overrides]
        raise ParameterError(
            "initial state must be one group of "
            + " or ".join(f"({', '.join(g.names)})" for g in schema.initial_groups.values())
            + f", got {', '.join(names)}",
            field="initial",
        )
    if not given:
        return base
    group = schema.initial_groups[given[0]]
    values = {n: overrides.get(n, group.defaults[n]) for n in group.names}
    if group.to_fields is not None:
        return group.kind(**group.to_fields(values, scales))
    if isinstance(base, group.kind):
        values = {n: overrides.get(n, getattr(base, n)) for n in group.names}
    return group.kind(**values)


def preset_cases(
    system: str,
    params_type: type,
    initial_groups: Mapping[str, InitialGroup],
    chain: ChainBuilder | None = None,
) -> dict[str, Case]:
    """The presets of ``system``: the shipped scenario files (`harness.core.toml.shipped_scenarios`)
    whose ``system`` it is, each read as its dimensionless ``[parameters]`` (or, for a general
    chain, its ``[[springs]]`` and ``[body]``, by ``chain``) and one dimensionless ``[initial]``
    group. They are the one definition of the paper's cases and of the chain presets."""
    from harness.core.chain_spec import spring_of
    from harness.core.toml import read_toml, shipped_scenarios

    presets = {}
    for name, path in shipped_scenarios().items():
        document = read_toml(path)
        if document.get("system") != system:
            continue
        initial = document.get("initial", {})
        group = next(g for g in initial_groups.values() if set(initial) <= set(g.names) and g.to_fields is None)
        if "springs" in document and chain is not None:
            springs = [
                spring_of(table["law"], {k: v for k, v in table.items() if k != "law"}, where=f"{path.name}: springs[{i}]")
                for i, table in enumerate(document["springs"], start=1)
            ]
            params, _ = chain(springs, document.get("body", {}).get("m", 1.0))
        else:
            params = params_type(**document["parameters"])
        presets[name] = Case(params, group.kind(**initial), name)
    return presets
