"""Flags: what a run reports about itself that is not a number (unphysical states, breakdowns)."""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Sequence


class FlagKind(enum.Enum):
    NEGATIVE_SPRING_LENGTH = "negative_spring_length"
    MSM_NOT_APPLICABLE = "msm_not_applicable"
    MSM_POOR = "msm_poor"
    MSM_OUT_OF_VALIDITY = "msm_out_of_validity"
    MUJOCO_DIVERGED = "mujoco_diverged"


@dataclasses.dataclass(frozen=True)
class Flag:
    kind: FlagKind
    message: str


def negative_length_flags(
    rest_lengths: Sequence[float], min_elongations: Sequence[float], *, unit: str
) -> list[Flag]:
    """A flag for every spring whose length rest + elongation goes below 0 (refused nowhere)."""
    flags = []
    for i, (rest, elongation) in enumerate(zip(rest_lengths, min_elongations), start=1):
        if rest + elongation < 0.0:
            flags.append(
                Flag(
                    FlagKind.NEGATIVE_SPRING_LENGTH,
                    f"spring {i} is compressed to length {rest + elongation:.4g} {unit} < 0 (unphysical; "
                    f"natural length {rest:.4g} {unit}, elongation {elongation:.4g} {unit})",
                )
            )
    return flags


def divergence_flags(diverged_at: float | None) -> list[Flag]:
    if diverged_at is None:
        return []
    return [Flag(FlagKind.MUJOCO_DIVERGED, f"MuJoCo diverged at tau = {diverged_at:.6g}")]
