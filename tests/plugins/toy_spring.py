"""A toy third system, outside the harness package: one body on one linear spring, x'' = -k x.

It is registered only through ``HARNESS_PLUGINS=toy_spring:PLUGIN`` (with this folder on the
path), one part per layer, to show that a system is its own code plus one registration per
layer. Its sources are the exact motion (the reference) and MuJoCo (a slide joint with the
joint's own stiffness, so no callback): the runner contract of `harness.runs.base`.

Units: the body's mass and the spring's rest length are 1, tau = t (unit stiffness), so the
case is its own physical form.
"""

from __future__ import annotations

import dataclasses
import math
import time
import types

import numpy as np

from harness.arguments import SystemArguments
from harness.compare.comparison import compare
from harness.compare.flags import divergence_flags
from harness.core.case import Case, Scales, ScaledCase
from harness.core.schema import CaseSchema, InitialGroup
from harness.core.trajectory import Trajectory
from harness.core.validation import require_positive
from harness.outputs.registry import SystemOutputs
from harness.outputs.summaries.common import Summary, number
from harness.report.systems import SystemReport
from harness.runs.base import Run, RunOptions
from harness.runs.data import ExternalData
from harness.runs.registry import Runner
from harness.solvers.mujoco.options import STABILITY_LIMIT, Timestep, steps_to
from harness.systems.base import SystemDefinition

NAME = "toy_spring"
#: The compared signal; z1 (= x, the one spring's elongation) is carried for the 3D scene.
SIGNALS = ("x",)
#: Steps per radian of the motion: RK4's error per period is then ~(h omega)^4 ~ 1e-7.
STEPS_PER_RADIAN = 20


@dataclasses.dataclass(frozen=True)
class ToyParams:
    """k: the spring's stiffness over the body's mass (omega = sqrt(k))."""

    k: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "k", require_positive("k", self.k))

    @property
    def rest_lengths(self) -> tuple[float, ...]:
        return (1.0,)

    def to_physical(self, scales: Scales) -> ToyParams:
        return self


@dataclasses.dataclass(frozen=True)
class ToyState:
    x0: float = 0.1
    v0: float = 0.0


SCHEMA = CaseSchema(
    system=NAME,
    presets={NAME: Case(ToyParams(), ToyState(), NAME)},
    default_preset=NAME,
    dimensionless_names=("k",),
    physical_names=(),
    initial_groups={"state": InitialGroup(("x0", "v0"), ToyState, {"x0": 0.1, "v0": 0.0})},
)

SYSTEM = SystemDefinition(
    name=NAME,
    schema=SCHEMA,
    signals=SIGNALS,
    position="x",
    length_unit="1",
    energy_of=lambda params, trajectory: 0.5 * trajectory["v"] ** 2 + 0.5 * params.k * trajectory["x"] ** 2,
)


@dataclasses.dataclass(frozen=True)
class PreparedToy:
    scaled: ScaledCase[ToyParams, ToyState]
    options: RunOptions
    timestep: Timestep
    data: ExternalData | None = None

    @property
    def omega(self) -> float:
        return math.sqrt(self.scaled.case.params.k)

    @property
    def shortest_period(self) -> float:
        return 2.0 * math.pi / self.omega

    @property
    def t_end(self) -> float:
        return self.options.periods * self.shortest_period

    @property
    def signals(self) -> tuple[str, ...]:
        return SIGNALS


@dataclasses.dataclass(frozen=True)
class ExactMotion:
    """x = x0 cos(omega t) + v0 / omega sin(omega t): the reference."""

    params: ToyParams
    state: ToyState
    t_end: float
    source: str = "reference"

    def evaluate(self, t: np.ndarray) -> Trajectory:
        omega = math.sqrt(self.params.k)
        t = np.asarray(t, dtype=float)
        x = self.state.x0 * np.cos(omega * t) + self.state.v0 / omega * np.sin(omega * t)
        v = -self.state.x0 * omega * np.sin(omega * t) + self.state.v0 * np.cos(omega * t)
        return Trajectory(self.source, t, {"z1": x, "x": x, "v": v, "energy": SYSTEM.massless_energy(self.params, {"x": x, "v": v})})


def prepare(scaled: ScaledCase, options: RunOptions) -> PreparedToy:
    omega = math.sqrt(scaled.case.params.k)
    mujoco = options.mujoco
    limit = STABILITY_LIMIT[mujoco.integrator] / omega
    h = mujoco.dt if mujoco.dt is not None else 1.0 / (STEPS_PER_RADIAN * omega)
    return PreparedToy(scaled, options, Timestep(h, limit, omega, mujoco.integrator))


MODEL = """<mujoco><option gravity="0 0 0"/><worldbody><body>
<joint name="x" type="slide" axis="1 0 0" stiffness="{k!r}"/>
<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
</body></worldbody></mujoco>"""


def execute(prepared: PreparedToy) -> Run:
    import mujoco

    from harness.solvers.mujoco.engine import MujocoSolution, configure

    started = time.perf_counter()
    params, state, h = prepared.scaled.case.params, prepared.scaled.case.initial, prepared.timestep.h
    spec = mujoco.MjSpec.from_string(MODEL.format(k=params.k))
    configure(spec, prepared.options.mujoco, h, 1.0)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[0], data.qvel[0] = state.x0, state.v0
    steps = steps_to(prepared.t_end, h)
    x, v = np.empty(steps + 1), np.empty(steps + 1)
    x[0], v[0] = state.x0, state.v0
    for step in range(1, steps + 1):
        mujoco.mj_step(model, data)
        x[step], v[step] = data.qpos[0], data.qvel[0]
    t = np.arange(steps + 1) * h
    energy = SYSTEM.massless_energy(params, {"x": x, "v": v})
    solution = MujocoSolution(
        source="mujoco",
        t_end=float(t[-1]),
        samples=Trajectory("mujoco", t, {"z1": x, "x": x, "v": v, "energy": energy}),
        rates={"z1": v, "x": v, "v": -params.k * x},
        h=h,
        omega_j_max=prepared.timestep.omega_j_max,
        stability_limit=prepared.timestep.limit,
        integrator=prepared.options.mujoco.integrator,
        mu=prepared.options.mujoco.mu,
        fast_mode_amplitude=0.0,
        diverged_at=None,
        steps=steps,
        wall_seconds=time.perf_counter() - started,
    )
    reference = ExactMotion(params, state, prepared.t_end)
    comparison = compare(
        reference,
        [solution],
        grid=t,
        first_period=prepared.shortest_period,
        signals=SIGNALS,
        energy=lambda trajectory: SYSTEM.massless_energy(params, trajectory),
    )
    return Run(
        system=NAME,
        prepared=prepared,
        solutions={"reference": reference, "mujoco": solution},
        comparison=comparison,
        flags=tuple(divergence_flags(solution.diverged_at)),
        details=None,
        wall_seconds=time.perf_counter() - started,
    )


def summarize(run: Run, recording: str | None) -> Summary:
    error = number(run.comparison.metrics["mujoco"].errors["x"])
    data = {"system": NAME, "name": run.prepared.scaled.case.name, "errors": {"mujoco": {"x": error}}, "recording": recording}
    return Summary(data=data, sources=("mujoco",), rows=[("max |x error|", f"{error:.3g}")], notes=[], title=f"{NAME}: one linear spring")


def scene(run: Run):
    from harness.outputs.scenes import OscillatorScene

    return OscillatorScene(rest_lengths=run.prepared.scaled.case.params.rest_lengths)


def add_arguments(parser) -> None:
    parser.add_argument("--preset", choices=sorted(SCHEMA.presets), help="the one case")
    parser.add_argument("--set", dest="assignments", action="append", default=[], metavar="NAME=VALUE", help="k, x0, v0")


#: The registration of every layer, found through HARNESS_PLUGINS.
PLUGIN = types.SimpleNamespace(
    system=SYSTEM,
    runner=Runner(
        system=SYSTEM,
        choices={},
        make_options=lambda periods, mujoco, *, msm: RunOptions(periods=periods, mujoco=mujoco, msm=msm),
        prepare=prepare,
        execute=execute,
        prepared_type=PreparedToy,
    ),
    outputs=SystemOutputs(name=NAME, summarize=summarize, scene=scene),
    arguments=SystemArguments(name=NAME, help="a toy: one body on one linear spring", add_arguments=add_arguments),
    report=SystemReport(name=NAME, plotted=("x",)),
)
