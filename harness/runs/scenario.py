"""Scenario files: a run described in TOML, validated with errors that name the file and the key.

A scenario (``format_version = 1``)::

    format_version = 1
    system = "oscillator"            # or "pendulum"
    preset = "fig2b"                 # optional: the case the file edits (default: the system's)
    name = "stiff"                   # optional: the output name (default: the file's stem, made safe)

    [parameters]                     # the schema's parameter names, dimensionless (lam, alpha1,
    lam = 0.1                        # alpha2, l1_fraction; w) or physical (m, k1, ..., g), not both

    [[springs]]                      # or the physical form: the springs as a list, wall (pivot)
    law = "cubic"                    # side first, each with its law, k [N/m], its keys and L0 [m]
    k = 11.0                         # (default 1/N): harness.core.chain_spec. Two cubic springs are
    Lambda = 1.9                     # the paper's chain; the oscillator takes any list (linear,
    L0 = 0.5                         # cubic, polynomial a2.., expression f, user force/slope)
    [[springs]]
    law = "cubic"
    k = 1.1
    Lambda = 1.4
    L0 = 0.5
    [body]                           # with [[springs]]: the body's mass m [kg] (default 1);
    m = 1.0                          # the pendulum's gravity g [m/s^2]

    [initial]                        # one initial-state group: b0, psi0 | z0, v0 | Z0, V0
    b0 = 0.5                         # (pendulum: a10, a20, psi10, psi20 | z0, v0, phi0, omega0)

    [run]                            # all optional, as the command-line options
    periods = 10
    mu = 1e-4
    integrator = "rk4"
    dt = 0.001
    max_steps = 10000000
    msm_order = "second"             # oscillator; pendulum: variant = "printed"
    sources = ["reference", "msm", "mujoco"]   # the MSM may be left out
    compare_with = "rig.csv"         # a trajectory file, beside the scenario: the source "data"

    [tolerances]                     # for `harness check` (all optional)
    abs = 1e-9
    rel = 1e-6
    nominal = 1e-3
    time = 1e-6
    metric_factor = 2.0
    metric_floor = 1e-12

Output names: a file without ``name`` is named after its stem, made a plain file name by one rule
(`output_name_of`: accents folded to ASCII, any other character outside ``[A-Za-z0-9_.+-]``
replaced by ``_``), so ``my rig.toml`` runs as ``my_rig``. A ``name`` given in the file must
already be a plain file name.

User laws: a ``[[springs]]`` entry with ``law = "user"`` names Python code, imported when the
case is built. A scenario file is data, so such a file is refused (before anything is imported)
unless the caller opts in with ``allow_user_laws``.

Relative paths (``compare_with``) are found in the scenario file's folder, however the file is
loaded (`load_scenario`, `resolve_scenarios`, `prepare_scenario`, `harness.runs.api.prepare`).

`Scenario.hash` (version `HASH_VERSION` = 2) is a SHA-256 over the file's resolved, typed
values: the system and its preset (the default one where none is named); the parameter and
initial-state values as floats, less those equal to what the case has without them (the
preset's dimensionless parameters and initial state, a chain's unit mass); the springs, always,
with their typed keys and resolved rest lengths; and the ``[run]`` options as the run takes them
(numbers as floats, max_steps an integer, choices as their enum values, sources in their order,
compare_with as written), less those equal to their defaults. So ``periods = 2`` and ``2.0``,
or ``mu = 1e-4`` written out and left out, hash alike. Comments, formatting, the name and the
tolerances are not part of it, so loosening a tolerance needs no new baseline; nor are the
values a caller adds (``--set``): in `harness check` they are a model change, which reads as a
regression, not as a stale baseline.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import json
import math
import os
import re
import unicodedata
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from harness.core.chain_spec import LAWS, TEXT_KEYS, Spring, is_paper_chain, paper_overrides, rest_lengths, spring_of
from harness.core.errors import HarnessInputError, ScenarioError
from harness.core.schema import CaseSchema, build_case
from harness.core.toml import read_toml, shipped_scenarios
from harness.runs.api import RUN_DEFAULTS, SOURCES, choice, prepare_case, with_msm
from harness.runs.base import Prepared
from harness.runs.registry import RUNNERS, Runner
from harness.solvers.mujoco.options import Integrator

FORMAT_VERSION = 1
#: The definition of `Scenario.hash` (module docstring); baselines store it and refuse others.
HASH_VERSION = 2
#: An output name: a plain file name, never a path.
OUTPUT_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.+-]*$")
#: ``[run]`` keys shared by every system, with their types; each system adds its choices.
RUN_KEYS: Mapping[str, tuple[type, ...]] = {
    "periods": (int, float),
    "mu": (int, float),
    "integrator": (str,),
    "dt": (int, float),
    "max_steps": (int,),
    "sources": (list,),
    "compare_with": (str,),
}
#: How a message names the types a key takes.
TYPE_WORDS: Mapping[tuple[type, ...], str] = {(int, float): "a number", (int,): "an integer", (str,): "text", (list,): "a list"}
#: ``[tolerances]`` keys and their allowed ranges (lower bound, inclusive or not).
TOLERANCE_KEYS: Mapping[str, tuple[float, bool]] = {
    "abs": (0.0, True),
    "rel": (0.0, True),
    "nominal": (0.0, False),
    "time": (0.0, True),
    "metric_factor": (1.0, True),
    "metric_floor": (0.0, True),
}
TOP_KEYS = ("format_version", "system", "preset", "name", "parameters", "springs", "body", "initial", "run", "tolerances")
#: How to opt in to the user laws a scenario file names (`parse_scenario`), in every caller's words.
USER_LAW_OPT_IN = "pass allow_user_laws (the CLI's --allow-user-laws, the pytest ini option harness_allow_user_laws)"


@dataclasses.dataclass(frozen=True)
class Tolerances:
    """The tolerance tube and metric rules of `harness check` (see the README).

    Attributes
    ----------
    abs, rel : float
        A signal passes where |new - baseline| <= abs + rel * max(|baseline|, nominal).
    nominal : float
        The floor of the magnitude in the relative part, so near-zero signals don't fail falsely.
    time : float
        The tube's half-width in tau: the baseline's extremes over [t - time, t + time] bound
        the new signal, so a tiny phase shift doesn't flag a whole curve.
    metric_factor, metric_floor : float
        An error metric fails when it exceeds metric_factor * baseline + metric_floor.
    """

    abs: float = 1e-9
    rel: float = 1e-6
    nominal: float = 1e-3
    time: float = 0.0
    metric_factor: float = 2.0
    metric_floor: float = 1e-12


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A validated scenario file.

    Attributes
    ----------
    source : str
        The file (or the preset name) it came from, for messages.
    system : str
    name : str
        The output name.
    preset : str or None
        The case it edits (None: the system's default preset).
    overrides : mapping of str to float
        Parameter and initial-state values, by their schema names (`harness.core.schema`).
    springs : tuple of Spring
        The ``[[springs]]`` list, physical (empty: the preset's or ``[parameters]``' chain).
    options : mapping
        Keyword arguments of `harness.runs.api.prepare` (periods, mu, integrator, dt, max_steps,
        sources, compare_with resolved against the file's folder, and the system's choice).
    tolerances : Tolerances
    hash : str
        SHA-256 of the file's resolved, typed values (module docstring), version `HASH_VERSION`.
    """

    source: str
    system: str
    name: str
    preset: str | None
    overrides: Mapping[str, float]
    springs: tuple[Spring, ...]
    options: Mapping[str, object]
    tolerances: Tolerances
    hash: str

    def prepare(self, extra: Mapping[str, float] | None = None, **options: object) -> Prepared:
        """`harness.runs.api.prepare` of the scenario: ``extra`` (parameter and initial-state
        values, as ``--set``) edits its case, ``options`` (run options) replace its ``[run]``.

        ``extra`` edits the file's case as it edits a preset: an initial-state group replaces the
        file's group (names of the file's own group merge with it); physical names edit the
        physical form of a file given in dimensionless names, which is converted back. Errors
        about the file's values name the file and the key path (``error.field``).
        """
        runner = RUNNERS[self.system]
        extra = dict(extra or {})
        try:
            values, springs = self._edited(extra, runner.system.schema)
            scaled = build_case(self.preset, values, runner.system.schema, springs)
            prepared = prepare_case(runner, scaled, **{**self.options, **options})
        except ScenarioError:
            raise
        except HarnessInputError as error:
            # A value the caller gave is not the file's: it keeps its own field.
            path = None if error.field in extra or error.field in options else self._key_path(error.field)
            where = f"{path}: " if path else ""
            raise ScenarioError(f"{self.source}: {where}{error}", field=path or error.field) from None
        # The outputs are named after the scenario.
        case = dataclasses.replace(prepared.scaled.case, name=self.name)
        return dataclasses.replace(prepared, scaled=dataclasses.replace(prepared.scaled, case=case))

    def _edited(self, extra: Mapping[str, float], schema: CaseSchema) -> tuple[dict[str, float], tuple[Spring, ...]]:
        """The file's values and springs with ``extra`` applied (`prepare`)."""
        values, springs = dict(self.overrides), self.springs
        groups = [group.names for group in schema.initial_groups.values()]
        extra_groups = [names for names in groups if any(n in extra for n in names)]
        if extra_groups and extra_groups != [names for names in groups if any(n in values for n in names)]:
            # Another initial-state group replaces the file's, as it replaces a preset's.
            values = {n: v for n, v in values.items() if not any(n in names for names in groups)}
        dimensionless = [n for n in extra if n in schema.dimensionless_names]
        physical = [n for n in extra if n in schema.physical_names]
        given_physical = [n for n in values if n in schema.physical_names] + (["springs"] if springs else [])
        if dimensionless and given_physical:
            raise ScenarioError(
                f"{self.source}: {dimensionless[0]} must not edit a scenario given in physical terms "
                f"({', '.join(given_physical)}): a dimensionless value leaves its physical form undefined; give "
                f"physical names ({', '.join(schema.physical_names)})",
                field=dimensionless[0],
            )
        if physical and springs and is_paper_chain(springs):
            # The paper's two cubic springs are its physical names (k1, Lambda1, L10, ...).
            values, springs = {**paper_overrides(springs), **values}, ()
        given_dimensionless = {n: v for n, v in values.items() if n in schema.dimensionless_names}
        if physical and given_dimensionless:
            # The exact map: the physical form of the file's case, edited, is converted back.
            form = build_case(self.preset, given_dimensionless, schema).physical
            values = {n: v for n, v in values.items() if n not in given_dimensionless}
            values.update({n: float(getattr(form, n)) for n in schema.physical_names})
        return {**values, **extra}, springs

    def _key_path(self, field: str | None) -> str | None:
        """The key path (``section.key``) of a field the file gives, else None."""
        schema = RUNNERS[self.system].system.schema
        if field in self.overrides:
            if any(field in group.names for group in schema.initial_groups.values()):
                return f"initial.{field}"
            return f"{'body' if self.springs else 'parameters'}.{field}"
        if field in self.options:
            return f"run.{field}"
        return None


def _fail(source: str, path: str, message: str) -> ScenarioError:
    return ScenarioError(f"{source}: {path} {message}", field=path)


def _check_keys(source: str, section: str, table: Mapping, allowed: Sequence[str]) -> None:
    for key in table:
        if key not in allowed:
            near = difflib.get_close_matches(key, list(allowed), n=1)
            hint = f" (did you mean {section + '.' if section else ''}{near[0]}?)" if near else ""
            where = f"{section}.{key}" if section else key
            raise ScenarioError(
                f"{source}: {where} is not a key of a scenario{hint}; the keys are {', '.join(allowed)}", field=where
            )


def _table(source: str, document: Mapping, key: str) -> Mapping:
    value = document.get(key, {})
    if not isinstance(value, dict):
        raise _fail(source, key, f"must be a table, got {type(value).__name__}")
    return value


def _number(source: str, path: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(source, path, f"must be a number, got {value!r} ({type(value).__name__})")
    if not math.isfinite(value):
        raise _fail(source, path, f"must be a finite number, got {value!r}")
    return float(value)


def _springs(source: str, document: Mapping, *, allow_user_laws: bool) -> tuple[Spring, ...]:
    if "springs" not in document:
        return ()
    springs = document["springs"]
    if not isinstance(springs, list) or not all(isinstance(s, dict) for s in springs):
        raise _fail(source, "springs", "must be an array of tables ([[springs]])")
    if not springs:
        raise _fail(source, "springs", "must list at least one spring ([[springs]] tables), got an empty list")
    parsed = []
    for index, spring in enumerate(springs, start=1):
        where = f"springs[{index}]"
        law = spring.get("law")
        if law not in LAWS:
            raise _fail(source, f"{where}.law", f"must be one of {', '.join(LAWS)}, got {law!r}")
        _check_keys(source, where, spring, ("law", "k", "L0", *LAWS[law]))
        if law == "user" and not allow_user_laws:
            # A file is data: the code it names is imported only on request, and nothing before.
            key = next((key for key in ("force", "slope") if key in spring), "law")
            raise _fail(
                source,
                f"{where}.{key}",
                f"names Python code to import (a user law), and a scenario file is data: to import it, {USER_LAW_OPT_IN}",
            )
        if "k" not in spring:
            raise _fail(source, f"{where}.k", "must be given (the stiffness at rest, N/m)")
        fields = {
            key: value if key in TEXT_KEYS else _number(source, f"{where}.{key}", value)
            for key, value in spring.items()
            if key != "law"
        }
        try:
            parsed.append(spring_of(law, fields, where=where))
        except HarnessInputError as error:
            raise ScenarioError(f"{source}: {where}: {error}", field=where) from None
    return tuple(parsed)


def output_name_of(stem: str) -> str:
    """A safe output name for a file's stem (the default name of a scenario without ``name``).

    The rule: accents are folded to ASCII (NFKD, combining marks dropped), every other
    character outside ``[A-Za-z0-9_.+-]`` becomes ``_``, a leading ``.``, ``+`` or ``-`` gets a
    ``_`` before it, and an empty result is ``scenario``: ``my rig`` -> ``my_rig``,
    ``späß`` -> ``spa_``.
    """
    folded = "".join(c for c in unicodedata.normalize("NFKD", stem) if not unicodedata.combining(c))
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", folded)
    if not name:
        return "scenario"
    return name if OUTPUT_NAME.match(name) else f"_{name}"


def _run_options(source: str, run: Mapping, runner: Runner, folder: Path | None) -> tuple[dict, dict]:
    """(``prepare`` keywords, their typed values for the hash) of a ``[run]`` table."""
    options: dict[str, object] = {}
    typed: dict[str, object] = {}
    for key, value in run.items():
        types = RUN_KEYS.get(key, (str,))
        if isinstance(value, bool) or not isinstance(value, types):
            raise _fail(source, f"run.{key}", f"must be {TYPE_WORDS[types]}, got {value!r} ({type(value).__name__})")
        try:
            typed_value = _typed(runner, key, value)
        except HarnessInputError as error:
            raise ScenarioError(f"{source}: run.{key}: {error}", field=f"run.{key}") from None
        options[key] = value
        if typed_value != _typed(runner, key, RUN_DEFAULTS.get(key, runner.choices.get(key))):
            typed[key] = typed_value
    if "compare_with" in options and folder is not None:
        # A data file named in a scenario is found beside the scenario (an absolute path stays).
        options["compare_with"] = str(folder / str(options["compare_with"]))
    return options, typed


def _typed(runner: Runner, key: str, value: object) -> object:
    """A ``[run]`` value as the run takes it: choices as their enum values, sources in their
    order, numbers as floats (max_steps an integer); compare_with as written."""
    if key == "integrator":
        return choice(key, Integrator, value).value
    if key in runner.choices:
        return choice(key, type(runner.choices[key]), value).value
    if key == "sources":
        with_msm(value)
        return [source for source in SOURCES if source in value]
    if key == "max_steps":
        return int(value)
    if value is None or key == "compare_with":
        return value
    return float(value)


def _hash(system: str, preset: str, values: Mapping[str, float], springs: Sequence[Spring], run: Mapping) -> str:
    """SHA-256 (version `HASH_VERSION`) of a scenario's resolved, typed values (module docstring)."""
    resolved = [
        {**dataclasses.asdict(spring), "L0": length} for spring, length in zip(springs, rest_lengths(springs) if springs else ())
    ]
    canonical = {"hash_version": HASH_VERSION, "system": system, "preset": preset, "values": values, "springs": resolved, "run": run}
    return hashlib.sha256(json.dumps(canonical, sort_keys=True).encode()).hexdigest()


def _without_defaults(schema: CaseSchema, preset: str, values: Mapping[str, float], springs: Sequence[Spring]) -> dict:
    """``values`` less those that equal what the case has without them: the preset's
    dimensionless parameters and its initial state's own names, and a chain's unit mass."""
    base = schema.presets[preset]
    defaults: dict[str, float] = {}
    if springs:
        defaults["m"] = 1.0
    elif not hasattr(base.params, "springs"):
        defaults.update({n: getattr(base.params, n) for n in schema.dimensionless_names if hasattr(base.params, n)})
    for group in schema.initial_groups.values():
        if group.to_fields is None and isinstance(base.initial, group.kind):
            defaults.update({n: getattr(base.initial, n) for n in group.names})
    return {n: v for n, v in values.items() if n not in defaults or defaults[n] != v}


def parse_scenario(
    document: Mapping, source: str, *, default_name: str, folder: Path | None = None, allow_user_laws: bool = False
) -> Scenario:
    """A `Scenario` from a TOML document; `ScenarioError` naming ``source`` and the key path.

    Parameters
    ----------
    document : mapping
        The TOML document.
    source : str
        The file it came from, for messages.
    default_name : str
        The file's stem: the output name, made safe (`output_name_of`), where the file sets no
        ``name``.
    folder : Path or None
        The folder relative paths in the file (``compare_with``) are found in: the file's.
        None leaves them relative to the current folder.
    allow_user_laws : bool
        Whether a ``[[springs]]`` entry may name a user law (``law = "user"``): Python code,
        imported when the case is built. Without it such a file is refused here, before
        anything is imported.
    """
    _check_keys(source, "", document, TOP_KEYS)
    version = document.get("format_version")
    # An integer: TOML's true is no version (though True == 1 in Python), nor is 1.0.
    if isinstance(version, bool) or not isinstance(version, int) or version != FORMAT_VERSION:
        raise _fail(source, "format_version", f"must be the integer {FORMAT_VERSION}, got {version!r}")
    system = document.get("system")
    if system not in RUNNERS:
        raise _fail(source, "system", f"must be one of {', '.join(RUNNERS)}, got {system!r}")
    runner = RUNNERS[system]
    schema = runner.system.schema
    preset = document.get("preset")
    if preset is not None and preset not in schema.presets:
        raise _fail(source, "preset", f"must be one of {', '.join(schema.presets)}, got {preset!r}")
    if "name" in document:
        name = document["name"]
        if not isinstance(name, str) or not OUTPUT_NAME.match(name):
            raise _fail(source, "name", f"must be a plain file name (letters, digits, _ . + -), got {name!r}")
    else:
        name = output_name_of(default_name)

    parameters = _table(source, document, "parameters")
    body = _table(source, document, "body")
    initial = _table(source, document, "initial")
    parameter_names = schema.dimensionless_names + schema.physical_names
    _check_keys(source, "parameters", parameters, parameter_names)
    body_names = tuple(n for n in ("m", "g") if n in schema.physical_names)
    _check_keys(source, "body", body, body_names)
    initial_names = sum((g.names for g in schema.initial_groups.values()), ())
    _check_keys(source, "initial", initial, initial_names)
    springs = _springs(source, document, allow_user_laws=allow_user_laws)
    if springs and parameters:
        raise _fail(source, "springs", "and [parameters] must not both be given: one form of the chain")
    if body and not springs:
        raise _fail(source, "body", "goes with [[springs]], the physical form")
    sections = {"parameters": parameters, "body": body, "initial": initial}
    values = {key: _number(source, f"{section}.{key}", value) for section, table in sections.items() for key, value in table.items()}

    run = _table(source, document, "run")
    _check_keys(source, "run", run, (*RUN_KEYS, *runner.choices))
    options, typed = _run_options(source, run, runner, folder)

    tolerances_table = _table(source, document, "tolerances")
    _check_keys(source, "tolerances", tolerances_table, tuple(TOLERANCE_KEYS))
    tolerances = {}
    for key, value in tolerances_table.items():
        number = _number(source, f"tolerances.{key}", value)
        bound, inclusive = TOLERANCE_KEYS[key]
        if not (number >= bound if inclusive else number > bound):
            raise _fail(source, f"tolerances.{key}", f"must be {'>=' if inclusive else '>'} {bound:g}, got {value!r}")
        tolerances[key] = number

    resolved_preset = preset or schema.default_preset
    digest = _hash(system, resolved_preset, _without_defaults(schema, resolved_preset, values, springs), springs, typed)
    return Scenario(source, system, name, preset, values, springs, options, Tolerances(**tolerances), digest)


def load_scenario(path: str | os.PathLike[str], *, allow_user_laws: bool = False) -> Scenario:
    """Read and validate one scenario file (`parse_scenario`); relative paths in it are found in its folder."""
    path = Path(path)
    document = read_toml(path)
    return parse_scenario(document, str(path), default_name=path.stem, folder=path.parent, allow_user_laws=allow_user_laws)


def resolve_scenarios(targets: Iterable[str], *, allow_user_laws: bool = False) -> list[Scenario]:
    """Scenarios from preset names, TOML paths or folders of them (their ``*.toml``, sorted);
    ``allow_user_laws`` as for `parse_scenario`."""
    shipped = shipped_scenarios()
    scenarios = []
    for target in targets:
        path = Path(target)
        if path.is_dir():
            files = sorted(path.glob("*.toml"))
            if not files:
                raise ScenarioError(f"{path}: folder holds no scenario (*.toml) file", field="scenarios")
            scenarios.extend(load_scenario(file, allow_user_laws=allow_user_laws) for file in files)
        elif path.suffix == ".toml" or path.exists():
            scenarios.append(load_scenario(path, allow_user_laws=allow_user_laws))
        elif target in shipped:
            scenarios.append(load_scenario(shipped[target], allow_user_laws=allow_user_laws))
        else:
            raise ScenarioError(
                f"{target}: scenario must be a preset ({', '.join(shipped)}), a .toml file or a folder of them",
                field="scenarios",
            )
    return scenarios


def require_distinct_names(scenarios: Sequence[Scenario]) -> None:
    """Refuse two scenarios of one name: they would share a baseline file and a recording."""
    seen: dict[str, str] = {}
    for scenario in scenarios:
        if scenario.name in seen:
            raise ScenarioError(
                f"scenarios must have different names (their outputs and baseline files), got {scenario.name!r} from both "
                f"{seen[scenario.name]} and {given_as(scenario)}"
            )  # no field: the fault is in two files at once, not in one option
        seen[scenario.name] = given_as(scenario)


def given_as(scenario: Scenario) -> str:
    """How a user names ``scenario``: a shipped preset by its name, never by its path inside
    the package; a file by its path."""
    shipped = {path.resolve(): name for name, path in shipped_scenarios().items()}
    return shipped.get(Path(scenario.source).resolve(), scenario.source)


def prepare_scenario(target: str, *, allow_user_laws: bool = False, **options: object) -> Prepared:
    """The one scenario ``target`` (a preset name or a .toml file) prepared as ``harness run``
    prepares it, its ``[run]`` options replaced by ``options`` (run keywords of
    `harness.runs.api.prepare`); ``allow_user_laws`` as for `parse_scenario`."""
    scenarios = resolve_scenarios([target], allow_user_laws=allow_user_laws)
    if len(scenarios) != 1:
        raise ScenarioError(f"{target}: must be one scenario, got a folder of {len(scenarios)}", field="scenarios")
    return scenarios[0].prepare(**options)
