"""What the studies (advice, the tiny-mass study) need of each system, keyed by the system's
name, from its registration in the studies layer (an entry point of group ``harness.studies``,
or a ``HARNESS_PLUGINS`` object's ``study``: `harness.core.plugins`). A system without one is
run, checked and reported, but not advised on or studied."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Protocol

import numpy as np

from harness.core.errors import OptionError
from harness.core.plugins import Registry
from harness.core.trajectory import Solution
from harness.runs.base import Prepared
from harness.runs.registry import runner_of
from harness.solvers.mujoco.engine import MujocoSolution, StepJob
from harness.solvers.mujoco.options import MujocoOptions

if TYPE_CHECKING:
    from harness.studies.advise import Motion


class JobOf(Protocol):
    """(prepared, MuJoCo options, t_end, skip_checks=) -> the system's MuJoCo run, ready to step."""

    def __call__(self, prepared: Prepared, options: MujocoOptions, t_end: float, *, skip_checks: bool = False) -> StepJob: ...


@dataclasses.dataclass(frozen=True)
class JunctionLaw:
    """A system's first-order law of the junction mass's error (the oscillator's, `harness.systems.oscillator.exact`).

    Attributes
    ----------
    time_scale : callable
        (prepared, mu) -> T_mu / T: how much a junction of mass mu slows the motion.
    predicted_error : callable
        (prepared, reference, grid, mu) -> the law's max error on ``grid``, relative to the amplitude.
    corrections : callable
        (prepared, run at mu, T_mu / T) -> the law's corrected sources of the run (rescaled and warped clocks).
    """

    time_scale: Callable[[Prepared, float], float]
    predicted_error: Callable[[Prepared, Solution, np.ndarray, float], float]
    corrections: Callable[[Prepared, MujocoSolution, float], list[Solution]]


@dataclasses.dataclass(frozen=True)
class SystemStudy:
    """One system's part of the studies.

    Attributes
    ----------
    name : str
        The system's name.
    measured : tuple of str
        The signals whose error a study reports, each relative to its reference amplitude.
    reference : callable
        Prepared -> its reference solution, to ``prepared.t_end``.
    job : JobOf
        The MuJoCo run of a prepared case under other options.
    motion : callable
        Prepared -> its `harness.studies.advise.Motion` (solves the reference).
    modelling : callable
        (prepared, motion) -> (mu -> the predicted modelling error relative to the amplitude,
        where that prediction comes from, its relative O(mu) remainder held back).
    law : JunctionLaw or None
        The first-order law of the junction's error; None where there is none yet.
    """

    name: str
    measured: tuple[str, ...]
    reference: Callable[[Prepared], Solution]
    job: JobOf
    motion: Callable[[Prepared], Motion]
    modelling: Callable[[Prepared, Motion], tuple[Callable[[float], float], str, float]]
    law: JunctionLaw | None = None


STUDIES: Mapping[str, SystemStudy] = Registry("harness.studies", "study", SystemStudy, lambda study: study.name)


def study_of(prepared: Prepared) -> SystemStudy:
    """The study part of the system that prepared ``prepared``; `OptionError` if it has none."""
    name = runner_of(prepared).system.name
    if name not in STUDIES:
        raise OptionError(f"system must be one with a study ({', '.join(STUDIES)}), got {name!r}", field="system")
    return STUDIES[name]
