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
    """

    name: str
    plotted: tuple[str, ...]


#: The body's displacement.
OSCILLATOR_REPORT = SystemReport(name="oscillator", plotted=("x",))
#: The pendulum's stretch and angle.
PENDULUM_REPORT = SystemReport(name="pendulum", plotted=("z1", "phi"))

REPORTS: Mapping[str, SystemReport] = Registry("harness.report", "report", SystemReport, lambda report: report.name)
