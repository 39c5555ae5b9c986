"""The Python API: ``harness.run("fig2a", overrides={"lam": 4})`` returns the `Run`.

The CLI calls the same functions (`prepare`, then `execute`), so a notebook gets exactly what
``harness run`` computes.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import json
import os
from collections.abc import Callable, Iterable, Mapping, Sequence

from harness.core.case import Case, Scales, ScaledCase
from harness.core.chain_spec import Spring, parse_spring
from harness.core.errors import OptionError
from harness.core.schema import build_case, parse_assignments
from harness.runs.base import Prepared, Run
from harness.runs.data import load_data
from harness.runs.registry import RUNNERS, Runner, runner_of
from harness.solvers.mujoco.options import Integrator, MujocoOptions, check_cost


def resolve(target: str) -> tuple[Runner, str | None]:
    """(runner, preset) of a system name (its default preset) or a preset name."""
    if target in RUNNERS:
        return RUNNERS[target], None
    for runner in RUNNERS.values():
        if target in runner.system.schema.presets:
            return runner, target
    presets = [name for runner in RUNNERS.values() for name in runner.system.schema.presets]
    raise OptionError(
        f"target must be a system or a preset ({', '.join([*RUNNERS, *presets])}) or a scenario file (.toml), "
        f"got {target!r}",
        field="target",
    )


def choice(name: str, kind: type[enum.Enum], value: object) -> enum.Enum:
    """``value`` as a member of ``kind`` (a member, or its value); `OptionError` naming ``name``."""
    if isinstance(value, kind):
        return value
    try:
        return kind(value)
    except ValueError:
        allowed = ", ".join(member.value for member in kind)
        raise OptionError(f"{name} must be one of {allowed}, got {value!r}", field=name) from None


#: The sources a run can have, in their order; "data" comes from ``compare_with``.
SOURCES = ("reference", "msm", "mujoco")
#: The sources every run has.
REQUIRED_SOURCES = ("reference", "mujoco")
#: The run options of `prepare` shared by every system, with their defaults (a scenario's
#: ``[run]`` keys; each system adds its choices, `Runner.choices`).
RUN_DEFAULTS: Mapping[str, object] = {
    "periods": 10.0,
    "mu": MujocoOptions.mu,
    "integrator": MujocoOptions.integrator,
    "dt": MujocoOptions.dt,
    "max_steps": MujocoOptions.max_steps,
    "compare_with": None,
    "sources": SOURCES,
}


def with_msm(sources: Sequence[str]) -> bool:
    """Whether ``sources`` includes the MSM; `OptionError` unless they are valid sources."""
    if isinstance(sources, str) or not all(isinstance(s, str) for s in sources):
        raise OptionError(f"sources must be a list of {', '.join(SOURCES)}, got {sources!r}", field="sources")
    unknown = [s for s in sources if s not in SOURCES]
    if unknown:
        raise OptionError(
            f"sources must be among {', '.join(SOURCES)} (data comes from compare_with), got {unknown[0]!r}",
            field="sources",
        )
    missing = [s for s in REQUIRED_SOURCES if s not in sources]
    if missing:
        raise OptionError(
            f"sources must include {' and '.join(REQUIRED_SOURCES)} (the reference is what every source is measured "
            f"against; MuJoCo's steps are the comparison's grid), got {list(sources)}",
            field="sources",
        )
    return "msm" in sources


def is_scenario_file(target: str | os.PathLike[str]) -> bool:
    """Whether ``target`` names a scenario file: a path object, or text ending in .toml or naming
    an existing file, that is not a system's or a preset's name."""
    if not isinstance(target, str):
        return isinstance(target, os.PathLike)
    names = {*RUNNERS, *(name for runner in RUNNERS.values() for name in runner.system.schema.presets)}
    return target not in names and (target.endswith(".toml") or os.path.isfile(target))


def check_keywords(runner: Runner, keywords: Iterable[str]) -> None:
    """Refuse a keyword that is neither a run option (`RUN_DEFAULTS`) nor one of the system's
    choices; the message lists every keyword of `prepare`."""
    unknown = [key for key in keywords if key not in RUN_DEFAULTS and key not in runner.choices]
    if unknown:
        valid = ("overrides", *RUN_DEFAULTS, "springs", "allow_user_laws", *runner.choices)
        raise OptionError(
            f"keywords of a run of the {runner.system.name} must be among {', '.join(valid)}, got {', '.join(unknown)}",
            field=unknown[0],
        )


def prepare(
    target: str | os.PathLike[str],
    *,
    overrides: Mapping[str, float] | Iterable[str] = (),
    periods: float | None = None,
    mu: float | None = None,
    integrator: Integrator | str | None = None,
    dt: float | None = None,
    max_steps: int | None = None,
    compare_with: str | os.PathLike[str] | None = None,
    sources: Sequence[str] | None = None,
    springs: Sequence[Spring | str] = (),
    allow_user_laws: bool = False,
    **choices: object,
) -> Prepared:
    """Validate a case and its options without importing MuJoCo.

    Parameters
    ----------
    target : str or path-like
        A system ("oscillator", "pendulum": its default preset, outputs named after it), a
        preset ("fig2a", "fig2b", "fig6", ...), or a scenario file: a path object, or text
        ending in .toml or naming an existing file (`harness.runs.scenario`), run as
        ``harness run FILE`` runs it.
    overrides : mapping or iterable of "NAME=VALUE"
        Parameter and initial-state overrides, by the schema's names (`harness.core.schema`).
        On a scenario file they edit its values as ``harness run FILE --set`` does.
    periods, mu, integrator, dt
        Run length (the system's periods; default 10), junction mass over body mass (default
        1e-4), MuJoCo integrator (default "rk4") and timestep (tau units; None for the default
        rule). None, the default of every option here, means the scenario file's value, else
        the default.
    max_steps : int or None
        The most MuJoCo steps the run may take (default 1e7); a run estimated above it is refused.
    compare_with : path-like or None
        A trajectory file (CSV with a header, or NPZ) to compare as the source "data"
        (`harness.runs.data`). It is read and checked here, before anything is computed, and
        travels in ``prepared.data``; the case, its hash and the output name do not change.
    sources : sequence of str or None
        The sources to run: "reference" and "mujoco" always (the reference is what every source
        is measured against; MuJoCo's steps are the comparison's full-resolution grid), "msm"
        if listed (default: all three).
    springs : sequence of Spring or str
        The chain, wall side first, replacing the preset's: `harness.core.chain_spec.Spring`
        values or their text form ("cubic:k=1,Lambda=0.8", "linear:k=8"). Two cubic springs are
        the paper's chain; the oscillator takes any other list. Laws given here are code the
        caller chose, so user laws among them need no ``allow_user_laws``.
    allow_user_laws : bool
        For a scenario file: import the user laws (``law = "user"``) it names. A scenario file
        is data, so without this such a file is refused before anything is imported.
    **choices
        The system's own options: ``msm_order`` ("second", "first") for the oscillator,
        ``variant`` ("printed", "corrected") for the pendulum.

    Raises
    ------
    harness.core.errors.HarnessInputError
        Any input out of range, with the field and the allowed range in the message.
    """
    given = {
        key: value
        for key, value in dict(periods=periods, mu=mu, integrator=integrator, dt=dt, max_steps=max_steps,
                               compare_with=compare_with, sources=sources, **choices).items()
        if value is not None
    }
    if isinstance(overrides, str):
        raise OptionError(
            f"overrides must be a mapping or a list of NAME=VALUE strings, got the string {overrides!r}", field="overrides"
        )
    if is_scenario_file(target):
        # Deferred: scenario files build on this module.
        from harness.runs.scenario import load_scenario

        if springs:
            raise OptionError("springs must not be given with a scenario file: it lists its own chain", field="springs")
        scenario = load_scenario(target, allow_user_laws=allow_user_laws)
        check_keywords(RUNNERS[scenario.system], choices)
        return scenario.prepare(_assignments(overrides, RUNNERS[scenario.system]), **given)
    runner, preset = resolve(str(target))
    check_keywords(runner, choices)
    if isinstance(springs, str):
        raise OptionError(f"springs must be a list of springs, got the string {springs!r}", field="springs")
    chain = [spring if isinstance(spring, Spring) else parse_spring(spring) for spring in springs]
    scaled = build_case(preset, _assignments(overrides, runner), runner.system.schema, chain)
    return prepare_case(runner, scaled, **given)


def _assignments(overrides: Mapping[str, float] | Iterable[str], runner: Runner) -> dict[str, float]:
    if isinstance(overrides, Mapping):
        return parse_assignments([f"{name}={value}" for name, value in overrides.items()], runner.system.schema)
    return parse_assignments(list(overrides), runner.system.schema)


def prepare_case(runner: Runner, scaled: ScaledCase, **options: object) -> Prepared:
    """``runner``'s prepared run of a built case, under ``options`` (keywords of `prepare`: the run
    options, `RUN_DEFAULTS` where not given, and the system's choices)."""
    check_keywords(runner, options)
    run = {**RUN_DEFAULTS, **options}
    mujoco = MujocoOptions(
        mu=run["mu"], integrator=choice("integrator", Integrator, run["integrator"]), dt=run["dt"], max_steps=run["max_steps"]
    )
    choices = {name: choice(name, type(default), run.get(name, default)) for name, default in runner.choices.items()}
    prepared = runner.prepare(scaled, runner.make_options(run["periods"], mujoco, msm=with_msm(run["sources"]), **choices))
    check_cost(prepared.t_end, prepared.timestep, mujoco)
    if run["compare_with"] is not None:
        data = load_data(
            run["compare_with"],
            system=runner.system,
            scales=prepared.scaled.scales,
            t_end=prepared.t_end,
            signals=prepared.signals,
        )
        prepared = dataclasses.replace(prepared, data=data)
    return prepared


def execute(prepared: Prepared, *, progress: Callable[[int, int], None] | None = None) -> Run:
    """Solve every source of a prepared case and compare them (imports MuJoCo).

    ``progress(steps_done, steps_total)`` is called while MuJoCo steps.
    """
    from harness.solvers.mujoco.engine import STEP_PROGRESS

    token = STEP_PROGRESS.set(progress)
    try:
        return runner_of(prepared).execute(prepared)
    finally:
        STEP_PROGRESS.reset(token)


def _identity(scaled: ScaledCase, options: object) -> dict:
    """The resolved case and options as plain values; the output name ignores only the name."""

    def plain(value: object) -> object:
        if isinstance(value, enum.Enum):
            return value.value
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            return {"type": type(value).__name__, **{f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}}
        if isinstance(value, (tuple, list)):
            return [plain(item) for item in value]
        return value

    case = scaled.case
    resolved = plain(options)
    # The step limit guards the cost; it changes no number, so it is not part of the case.
    resolved["mujoco"].pop("max_steps", None)
    return {"params": plain(case.params), "initial": plain(case.initial), "scales": plain(scaled.scales), "options": resolved}


def case_hash(prepared: Prepared) -> str:
    """SHA-256 of the resolved case and options (floats by their exact repr: 8e-1 is 0.8)."""
    canonical = json.dumps(_identity(prepared.scaled, prepared.options), sort_keys=True)
    return hashlib.sha256(canonical.encode()).hexdigest()


def output_name(prepared: Prepared) -> str:
    """The preset's name (or the system's), plus 8 hex digits of `case_hash` when the case or
    its options differ from the preset's: a run never takes the name of another case."""
    runner = runner_of(prepared)
    schema, name = runner.system.schema, prepared.scaled.case.name
    preset = schema.presets[name if name in schema.presets else schema.default_preset]
    default = ScaledCase(Case(preset.params, preset.initial, name), Scales())
    defaults = runner.make_options(RUN_DEFAULTS["periods"], MujocoOptions(), msm=True, **runner.choices)
    if _identity(prepared.scaled, prepared.options) == _identity(default, defaults):
        return name
    return f"{name}-{case_hash(prepared)[:8]}"


def run(target: str | os.PathLike[str], **options: object) -> Run:
    """`prepare` then `execute`: the Python form of ``harness run`` (same arguments as `prepare`)."""
    return execute(prepare(target, **options))  # type: ignore[arg-type]
