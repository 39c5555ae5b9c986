"""The systems the harness knows: each one's `System`, by name, from its registration in the
systems layer (`harness.core.plugins`: an entry point of group ``harness.systems``, or a
``HARNESS_PLUGINS`` object's ``system``). Each higher layer keeps its own registry of its part
of the system (runs, outputs, CLI, studies, report), keyed by the same name."""

from __future__ import annotations

from collections.abc import Mapping

from harness.core.plugins import Registry
from harness.systems.base import System

SYSTEMS: Mapping[str, System] = Registry("harness.systems", "system", System, lambda system: system.name)
