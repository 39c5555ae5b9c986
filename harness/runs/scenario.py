"""Scenario files: a run described in TOML, validated with errors that name the file and the key.

A scenario (``format_version = 1``)::

    format_version = 1
    system = "oscillator"            # or "pendulum"
    preset = "fig2b"                 # optional: the case the file edits (default: the system's)
    name = "stiff"                   # optional: the output name (default: the file's stem)

    [parameters]                     # the --set parameter names, dimensionless (lam, alpha1,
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

    [initial]                        # one initial-state group of --set: b0, psi0 | z0, v0 | Z0, V0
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

`Scenario.hash` covers the canonical physics and run options as written (not the comments,
the formatting, the name or the tolerances), so loosening a tolerance needs no new baseline.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from harness.core.chain_spec import LAWS, TEXT_KEYS, Spring, spring_of
from harness.core.errors import HarnessInputError, ScenarioError
from harness.core.toml import read_toml, shipped_scenarios
from harness.runs.base import Prepared
from harness.runs.registry import RUNNERS

FORMAT_VERSION = 1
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
        Parameter and initial-state values, by their --set names.
    springs : tuple of Spring
        The ``[[springs]]`` list, physical (empty: the preset's or ``[parameters]``' chain).
    options : mapping
        Keyword arguments of `harness.runs.api.prepare` (periods, mu, integrator, dt, max_steps,
        and the system's choice).
    tolerances : Tolerances
    hash : str
        SHA-256 of the canonical physics and run options as written.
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

    def prepare(self, extra: Mapping[str, float] | None = None) -> Prepared:
        """`harness.runs.api.prepare` of the scenario, ``extra`` overriding its values (as --set).

        Range errors raised there are reported with the file and the key path.
        """
        from harness.runs.api import prepare

        overrides = {**self.overrides, **(extra or {})}
        try:
            prepared = prepare(self.preset or self.system, overrides=overrides, springs=self.springs, **self.options)
        except ScenarioError:
            raise
        except HarnessInputError as error:
            raise ScenarioError(f"{self.source}: {self._key_path(str(error))}{error}") from None
        # The outputs are named after the scenario.
        case = dataclasses.replace(prepared.scaled.case, name=self.name)
        return dataclasses.replace(prepared, scaled=dataclasses.replace(prepared.scaled, case=case))

    def _key_path(self, message: str) -> str:
        field = message.split(" ", 1)[0].replace("-", "_")
        for section, keys in (("parameters", self.overrides), ("run", self.options)):
            if field in keys:
                return f"{section}.{field}: "
        return ""


def _fail(source: str, path: str, message: str) -> ScenarioError:
    return ScenarioError(f"{source}: {path} {message}")


def _check_keys(source: str, section: str, table: Mapping, allowed: Sequence[str]) -> None:
    for key in table:
        if key not in allowed:
            near = difflib.get_close_matches(key, list(allowed), n=1)
            hint = f" (did you mean {section + '.' if section else ''}{near[0]}?)" if near else ""
            where = f"{section}.{key}" if section else key
            raise ScenarioError(f"{source}: {where} is not a key of a scenario{hint}; the keys are {', '.join(allowed)}")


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


def _springs(source: str, document: Mapping) -> tuple[Spring, ...]:
    springs = document.get("springs", [])
    if not isinstance(springs, list) or not all(isinstance(s, dict) for s in springs):
        raise _fail(source, "springs", "must be an array of tables ([[springs]])")
    parsed = []
    for index, spring in enumerate(springs, start=1):
        where = f"springs[{index}]"
        law = spring.get("law")
        if law not in LAWS:
            raise _fail(source, f"{where}.law", f"must be one of {', '.join(LAWS)}, got {law!r}")
        _check_keys(source, where, spring, ("law", "k", "L0", *LAWS[law]))
        fields = {
            key: value if key in TEXT_KEYS else _number(source, f"{where}.{key}", value)
            for key, value in spring.items()
            if key != "law"
        }
        try:
            parsed.append(spring_of(law, fields, where=where))
        except HarnessInputError as error:
            raise ScenarioError(f"{source}: {where}: {error}") from None
    return tuple(parsed)


def parse_scenario(document: Mapping, source: str, *, default_name: str) -> Scenario:
    """A `Scenario` from a TOML document; `ScenarioError` naming ``source`` and the key path."""
    _check_keys(source, "", document, TOP_KEYS)
    version = document.get("format_version")
    if version != FORMAT_VERSION:
        raise _fail(source, "format_version", f"must be {FORMAT_VERSION}, got {version!r}")
    system = document.get("system")
    if system not in RUNNERS:
        raise _fail(source, "system", f"must be one of {', '.join(RUNNERS)}, got {system!r}")
    runner = RUNNERS[system]
    schema = runner.system.schema
    preset = document.get("preset")
    if preset is not None and preset not in schema.presets:
        raise _fail(source, "preset", f"must be one of {', '.join(schema.presets)}, got {preset!r}")
    name = document.get("name", default_name)
    if not isinstance(name, str) or not OUTPUT_NAME.match(name):
        raise _fail(source, "name", f"must be a plain file name (letters, digits, _ . + -), got {name!r}")

    parameters = _table(source, document, "parameters")
    body = _table(source, document, "body")
    initial = _table(source, document, "initial")
    parameter_names = schema.dimensionless_names + schema.physical_names
    _check_keys(source, "parameters", parameters, parameter_names)
    body_names = tuple(n for n in ("m", "g") if n in schema.physical_names)
    _check_keys(source, "body", body, body_names)
    initial_names = sum((g.names for g in schema.initial_groups.values()), ())
    _check_keys(source, "initial", initial, initial_names)
    springs = _springs(source, document)
    if springs and parameters:
        raise _fail(source, "springs", "and [parameters] must not both be given: one form of the chain")
    if body and not springs:
        raise _fail(source, "body", "goes with [[springs]], the physical form")
    overrides = {f"parameters.{k}": v for k, v in parameters.items()}
    overrides.update({f"body.{k}": v for k, v in body.items()})
    overrides.update({f"initial.{k}": v for k, v in initial.items()})
    values = {path.split(".", 1)[1]: _number(source, path, value) for path, value in overrides.items()}

    run = _table(source, document, "run")
    choices = {name: kind for name, kind in runner.choices.items()}
    _check_keys(source, "run", run, (*RUN_KEYS, *choices))
    options: dict[str, object] = {}
    for key, value in run.items():
        types = RUN_KEYS.get(key, (str,))
        if isinstance(value, bool) or not isinstance(value, types):
            expected = " or ".join(t.__name__ for t in types)
            raise _fail(source, f"run.{key}", f"must be a {expected}, got {value!r} ({type(value).__name__})")
        options[key] = value
    if "compare_with" in options and source.endswith(".toml"):
        # A data file named in a scenario is found beside the scenario.
        options["compare_with"] = str(Path(source).parent / options["compare_with"])

    tolerances_table = _table(source, document, "tolerances")
    _check_keys(source, "tolerances", tolerances_table, tuple(TOLERANCE_KEYS))
    tolerances = {}
    for key, value in tolerances_table.items():
        number = _number(source, f"tolerances.{key}", value)
        bound, inclusive = TOLERANCE_KEYS[key]
        if not (number >= bound if inclusive else number > bound):
            raise _fail(source, f"tolerances.{key}", f"must be {'>=' if inclusive else '>'} {bound:g}, got {value!r}")
        tolerances[key] = number

    canonical = {"system": system, "preset": preset, "values": values, "run": options}
    if springs:
        # Only a scenario that lists springs hashes them: the others keep their hashes.
        canonical["springs"] = [dataclasses.asdict(spring) for spring in springs]
    digest = hashlib.sha256(json.dumps(canonical, sort_keys=True).encode()).hexdigest()
    return Scenario(source, system, name, preset, values, springs, options, Tolerances(**tolerances), digest)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate one scenario file."""
    path = Path(path)
    return parse_scenario(read_toml(path), str(path), default_name=path.stem)


def resolve_scenarios(targets: Iterable[str]) -> list[Scenario]:
    """Scenarios from preset names, TOML paths or folders of them (their ``*.toml``, sorted)."""
    shipped = shipped_scenarios()
    scenarios = []
    for target in targets:
        path = Path(target)
        if path.is_dir():
            files = sorted(path.glob("*.toml"))
            if not files:
                raise ScenarioError(f"{path}: folder holds no scenario (*.toml) file")
            scenarios.extend(load_scenario(file) for file in files)
        elif path.suffix == ".toml" or path.exists():
            scenarios.append(load_scenario(path))
        elif target in shipped:
            scenarios.append(load_scenario(shipped[target]))
        else:
            raise ScenarioError(
                f"{target}: scenario must be a preset ({', '.join(shipped)}), a .toml file or a folder of them"
            )
    return scenarios


def prepare_scenario(target: str, **options: object) -> Prepared:
    """The one scenario ``target`` (a preset name or a .toml file) prepared as ``harness run``
    prepares it, its ``[run]`` options overridden by ``options`` (keywords of
    `harness.runs.api.prepare`)."""
    scenarios = resolve_scenarios([target])
    if len(scenarios) != 1:
        raise ScenarioError(f"{target}: must be one scenario, got a folder of {len(scenarios)}")
    scenario = scenarios[0]
    if options:
        scenario = dataclasses.replace(scenario, options={**scenario.options, **options})
    return scenario.prepare()
