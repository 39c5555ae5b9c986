"""Where the systems come from: each layer's part of every system, found by the system's name.

A system is its package plus one registration per layer. A layer's registration is its part
of the system (the physics, the runner, the outputs, the CLI arguments, the study and report
hooks), registered in one of two ways:

1. an entry point in the layer's group (``harness.systems``, ``harness.runners``,
   ``harness.outputs``, ``harness.arguments``, ``harness.studies``, ``harness.report``), named
   after the system; pyproject.toml declares the built-in two this way;
2. for code outside an installed package, ``HARNESS_PLUGINS=module:object[,module:object]``:
   each object names a system's parts by attribute, one attribute per layer (``system``,
   ``runner``, ``outputs``, ``arguments``, ``study``, ``report``); a layer whose attribute
   the object lacks has no part of that system.

A `Registry` loads its layer's parts on its first lookup, in every process, so that worker
processes (which inherit the environment) find the same systems as their parent.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable, Iterator, Mapping
from importlib.metadata import entry_points
from typing import Generic, TypeVar

from harness.core.errors import PluginError

#: The environment variable naming plugin objects outside installed packages.
ENVIRONMENT = "HARNESS_PLUGINS"

PartT = TypeVar("PartT")


def environment_plugins() -> list[object]:
    """The objects named by `ENVIRONMENT` (``module:object`` items, comma-separated), imported."""
    text = os.environ.get(ENVIRONMENT, "")
    objects = []
    for item in (part.strip() for part in text.split(",")):
        if not item:
            continue
        module_name, sep, attribute = item.partition(":")
        if not sep or not module_name or not attribute:
            raise PluginError(f"{ENVIRONMENT} items must be module:object, got {item!r}", field=ENVIRONMENT)
        try:
            module = importlib.import_module(module_name)
        except ImportError as error:
            raise PluginError(f"{ENVIRONMENT} item {item!r} must name an importable module: {error}", field=ENVIRONMENT) from None
        if not hasattr(module, attribute):
            raise PluginError(f"{ENVIRONMENT} item {item!r} must name an object of {module_name}, got no {attribute!r}", field=ENVIRONMENT)
        objects.append(getattr(module, attribute))
    return objects


class Registry(Mapping[str, PartT], Generic[PartT]):
    """One layer's part of every system, by the system's name, loaded on first lookup.

    Parameters
    ----------
    group : str
        The layer's entry-point group (``harness.systems``, ``harness.runners``, ...); each
        entry point is named after its system.
    attribute : str
        The attribute of a `ENVIRONMENT` object that is its part of this layer (``system``,
        ``runner``, ...).
    kind : type
        What every part must be an instance of (a bug in a plugin otherwise: `TypeError`).
    name_of : callable
        Part -> the name of its system.
    """

    def __init__(self, group: str, attribute: str, kind: type, name_of: Callable[[PartT], str]) -> None:
        self.group = group
        self.attribute = attribute
        self.kind = kind
        self.name_of = name_of
        self._parts: dict[str, PartT] | None = None

    def _loaded(self) -> dict[str, PartT]:
        if self._parts is None:
            self._parts = self._load()
        return self._parts

    def _load(self) -> dict[str, PartT]:
        # Sorted by name, so that every process, and every listing, has the same order.
        found = [(point.name, point.load()) for point in sorted(entry_points(group=self.group), key=lambda p: p.name)]
        found += [(None, getattr(plugin, self.attribute)) for plugin in environment_plugins() if hasattr(plugin, self.attribute)]
        parts: dict[str, PartT] = {}
        for registered_as, part in found:
            if not isinstance(part, self.kind):
                raise TypeError(f"a part of group {self.group} must be a {self.kind.__name__}, got {type(part).__name__}")
            name = self.name_of(part)
            if registered_as is not None and registered_as != name:
                raise TypeError(f"entry point {registered_as} of group {self.group} must be named after its system, {name!r}")
            if name in parts:
                raise PluginError(f"system {name!r} must be registered once in group {self.group}, got it twice", field=ENVIRONMENT)
            parts[name] = part
        if not parts:
            # The built-in systems are entry points: none means the install's metadata is stale.
            raise RuntimeError(f"no system is registered in entry-point group {self.group}: reinstall harness (pip install -e .)")
        return parts

    def __getitem__(self, name: str) -> PartT:
        return self._loaded()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._loaded())

    def __len__(self) -> int:
        return len(self._loaded())

