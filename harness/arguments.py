"""Each system's own ``harness run SYSTEM`` options: its registration in the CLI layer (an
entry point of group ``harness.arguments``, or a ``HARNESS_PLUGINS`` object's ``arguments``:
`harness.core.plugins`). A module of its own, below `harness.cli`, so that the registrations
are the same objects however the CLI is started (``harness``, ``python -m harness.cli``)."""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Callable, Mapping

from harness.core.plugins import Registry
from harness.solvers.msm.oscillator import MsmOrder
from harness.solvers.msm.pendulum import Variant
from harness.systems.oscillator.system import OSCILLATOR
from harness.systems.pendulum.system import PENDULUM


def add_set(parser: argparse.ArgumentParser, help_: str) -> None:
    """``--set NAME=VALUE``, repeatable, into ``assignments``: a system's case parameters."""
    parser.add_argument("--set", dest="assignments", action="append", default=[], metavar="NAME=VALUE", help=help_)


def _oscillator_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", choices=sorted(OSCILLATOR.schema.presets), help="paper case (default fig2b)")
    parser.add_argument(
        "--spring",
        dest="springs",
        action="append",
        default=[],
        metavar="LAW:k=K,KEY=VALUE",
        help="a spring of the chain, wall side first (repeat for each): linear:k=8, cubic:k=1,Lambda=0.8, "
        "polynomial:k=1,a2=0.3,a3=1, expression:k=1,f=z+0.5*z**3, user:k=1,force=MOD:FN,slope=MOD:FN; "
        "k [N/m] and L0 [m] (default 1/N); replaces the preset's springs",
    )
    add_set(
        parser,
        "lam, alpha1, alpha2, l1_fraction, b0, psi0, z0, v0; or physical m, k1, k2, Lambda1, "
        "Lambda2, L10, L20, Z0, V0 (SI)",
    )
    parser.add_argument("--msm-order", dest="msm_order", choices=[o.value for o in MsmOrder], default=MsmOrder.SECOND.value)


def _pendulum_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--preset",
        choices=sorted(PENDULUM.schema.presets),
        help="paper case (default fig6, with w = 0.7: the paper does not state w)",
    )
    add_set(
        parser,
        "lam, alpha1, alpha2, w, l1_fraction, a10, a20, psi10, psi20, z0, v0, phi0, omega0 "
        "(unit L_s); or physical m, k1, k2, Lambda1, Lambda2, L10, L20, g (SI)",
    )
    parser.add_argument(
        "--variant",
        choices=[v.value for v in Variant],
        default=Variant.PRINTED.value,
        help="(41)-(43) as printed, or corrected (errata items 8-9, harness/errata.md)",
    )


@dataclasses.dataclass(frozen=True)
class SystemArguments:
    """One system's own ``harness run SYSTEM`` options.

    Attributes
    ----------
    name : str
        The system's name: the subcommand.
    help : str
        One line for ``harness run --help`` (the part before a ``;`` also under ``harness --help``).
    add_arguments : callable
        Adds the system's options to its subparser: ``--preset``, ``--set`` and its choices.
    choices : tuple of str
        The destinations of its choices (`harness.runs.registry.Runner.choices`).
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    choices: tuple[str, ...] = ()


OSCILLATOR_ARGUMENTS = SystemArguments(OSCILLATOR.name, "1-DoF oscillator, paper Section 2", _oscillator_arguments, ("msm_order",))
PENDULUM_ARGUMENTS = SystemArguments(
    PENDULUM.name,
    "spring pendulum, paper Section 3; --periods counts swing periods 2 pi/w",
    _pendulum_arguments,
    ("variant",),
)
#: Each system's own ``harness run`` options, by the system's name (`harness.core.plugins`).
SYSTEM_ARGUMENTS: Mapping[str, SystemArguments] = Registry(
    "harness.arguments", "arguments", SystemArguments, lambda arguments: arguments.name
)
