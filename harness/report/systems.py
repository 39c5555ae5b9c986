"""What the report draws of each system, keyed by the system's name, from its registration in
the report layer (an entry point of group ``harness.report``, or a ``HARNESS_PLUGINS`` object's
``report``: `harness.core.plugins`)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from harness.core.plugins import Registry


@dataclasses.dataclass(frozen=True)
class SystemReport:
    """One system's part of the report.

    Attributes
    ----------
    name : str
        The system's name.
    plotted : tuple of str
        The signals a time-history figure draws, one row each (`harness.report.time_histories`).
    also_drawn : tuple of mapping of str to str
        Other readings of each scenario the time histories draw besides its own: per mapping
        (the system's run choices, `harness.runs.registry.Runner.choices`, by value) one more
        run and figure, named after the scenario and the values (``fig6_corrected``). A reading
        the scenario already has is not run twice.
    """

    name: str
    plotted: tuple[str, ...]
    also_drawn: tuple[Mapping[str, str], ...] = ()


#: Both springs' elongations and the body's displacement, their sum: Fig. 2's three curves.
OSCILLATOR_REPORT = SystemReport(name="oscillator", plotted=("z1", "z2", "x"))
#: Both springs' elongations and the angle, in both readings of (41)-(43): the printed one
#: (the scenarios' default) is inconsistent (ERRATA items 8-9), so the corrected one is drawn too.
PENDULUM_REPORT = SystemReport(name="pendulum", plotted=("z1", "z2", "phi"), also_drawn=({"variant": "corrected"},))

REPORTS: Mapping[str, SystemReport] = Registry("harness.report", "report", SystemReport, lambda report: report.name)
