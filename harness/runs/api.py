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
    raise OptionError(f"system or preset must be one of {', '.join([*RUNNERS, *presets])}, got {target!r}")


def _choice(name: str, kind: type[enum.Enum], value: object) -> enum.Enum:
    if isinstance(value, kind):
        return value
    try:
        return kind(value)
    except ValueError:
        allowed = ", ".join(member.value for member in kind)
        raise OptionError(f"{name} must be one of {allowed}, got {value!r}") from None


#: The sources a run can have, in their order; "data" comes from ``compare_with``.
SOURCES = ("reference", "msm", "mujoco")
#: The sources every run has.
REQUIRED_SOURCES = ("reference", "mujoco")


def _with_msm(sources: Sequence[str]) -> bool:
    """Whether ``sources`` (checked) includes the MSM."""
    if isinstance(sources, str) or not all(isinstance(s, str) for s in sources):
        raise OptionError(f"sources must be a list of {', '.join(SOURCES)}, got {sources!r}")
    unknown = [s for s in sources if s not in SOURCES]
    if unknown:
        raise OptionError(f"sources must be among {', '.join(SOURCES)} (data comes from compare_with), got {unknown[0]!r}")
    missing = [s for s in REQUIRED_SOURCES if s not in sources]
    if missing:
        raise OptionError(
            f"sources must include {' and '.join(REQUIRED_SOURCES)} (the reference is what every source is measured "
            f"against; MuJoCo's steps are the comparison's grid), got {list(sources)}"
        )
    return "msm" in sources


def prepare(
    target: str,
    *,
    overrides: Mapping[str, float] | Iterable[str] = (),
    periods: float = 10.0,
    mu: float = 1e-4,
    integrator: Integrator | str = Integrator.RK4,
    dt: float | None = None,
    max_steps: int = MujocoOptions.max_steps,
    compare_with: str | os.PathLike[str] | None = None,
    sources: Sequence[str] = SOURCES,
    springs: Sequence[Spring | str] = (),
    **choices: object,
) -> Prepared:
    """Validate a case and its options without importing MuJoCo.

    Parameters
    ----------
    target : str
        A system ("oscillator", "pendulum": its default preset, outputs named after it) or a
        preset ("fig2a", "fig2b", "fig6").
    overrides : mapping or iterable of "NAME=VALUE"
        Parameter and initial-state overrides, with the names and rules of ``--set``.
    periods, mu, integrator, dt
        Run length (the system's periods), junction mass over body mass, MuJoCo integrator
        and timestep (tau units; None for the default rule).
    max_steps : int
        The most MuJoCo steps the run may take; a run estimated above it is refused.
    compare_with : path-like or None
        A trajectory file (CSV with a header, or NPZ) to compare as the source "data"
        (`harness.runs.data`). It is read and checked here, before anything is computed, and
        travels in ``prepared.data``; the case, its hash and the output name do not change.
    sources : sequence of str
        The sources to run: "reference" and "mujoco" always (the reference is what every source
        is measured against; MuJoCo's steps are the comparison's full-resolution grid), "msm"
        if listed (default: all three).
    springs : sequence of Spring or str
        The chain, wall side first, replacing the preset's: `harness.core.chain_spec.Spring`
        values or their ``--spring`` text ("cubic:k=1,Lambda=0.8", "linear:k=8"). Two cubic
        springs are the paper's chain; the oscillator takes any other list.
    **choices
        The system's own options: ``msm_order`` ("second", "first") for the oscillator,
        ``variant`` ("printed", "corrected") for the pendulum.

    Raises
    ------
    harness.core.errors.HarnessInputError
        Any input out of range, with the field and the allowed range in the message.
    """
    runner, preset = resolve(target)
    unknown = sorted(set(choices) - set(runner.choices))
    if unknown:
        raise OptionError(
            f"options of {runner.system.name} must be among {', '.join(runner.choices) or 'none'}, got {', '.join(unknown)}"
        )
    schema = runner.system.schema
    if isinstance(overrides, str):
        raise OptionError(f"overrides must be a mapping or a list of NAME=VALUE strings, got the string {overrides!r}")
    if isinstance(overrides, Mapping):
        values = parse_assignments([f"{name}={value}" for name, value in overrides.items()], schema)
    else:
        values = parse_assignments(list(overrides), schema)
    mujoco = MujocoOptions(mu=mu, integrator=_choice("integrator", Integrator, integrator), dt=dt, max_steps=max_steps)
    options = runner.make_options(
        periods,
        mujoco,
        msm=_with_msm(sources),
        **{name: _choice(name, runner.choices[name], value) for name, value in choices.items()},
    )
    if isinstance(springs, str):
        raise OptionError(f"springs must be a list of springs, got the string {springs!r}")
    chain = [spring if isinstance(spring, Spring) else parse_spring(spring) for spring in springs]
    prepared = runner.prepare(build_case(preset, values, schema, chain), options)
    check_cost(prepared.t_end, prepared.timestep, mujoco)
    if compare_with is not None:
        data = load_data(compare_with, system=runner.system, scales=prepared.scaled.scales, t_end=prepared.t_end)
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
    defaults = runner.make_options(10.0, MujocoOptions())
    if _identity(prepared.scaled, prepared.options) == _identity(default, defaults):
        return name
    return f"{name}-{case_hash(prepared)[:8]}"


def run(target: str, **options: object) -> Run:
    """`prepare` then `execute`: the Python form of ``harness run`` (same arguments as `prepare`)."""
    return execute(prepare(target, **options))  # type: ignore[arg-type]
