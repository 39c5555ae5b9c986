"""Reading TOML files (the standard library's tomllib, or tomli on Python 3.10), and the
scenario files shipped in the package (``harness/scenarios/*.toml``)."""

from __future__ import annotations

import importlib.resources
import os
import sys
from pathlib import Path

from harness.core.errors import ScenarioError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def read_toml(path: str | os.PathLike[str]) -> dict:
    """The document of a TOML file; `ScenarioError` naming the file if it is missing or invalid."""
    path = Path(path)
    try:
        with path.open("rb") as file:
            return tomllib.load(file)
    except FileNotFoundError:
        raise ScenarioError(f"{path}: scenario file not found") from None
    except IsADirectoryError:
        raise ScenarioError(f"{path}: is a directory, not a scenario file") from None
    except OSError as error:
        raise ScenarioError(f"{path}: cannot read the scenario file ({error.strerror})") from None
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"{path}: invalid TOML: {error}") from None


def shipped_scenarios() -> dict[str, Path]:
    """Name -> path of every scenario file shipped in the package: the paper's presets."""
    folder = Path(str(importlib.resources.files("harness") / "scenarios"))
    return {path.stem: path for path in sorted(folder.glob("*.toml"))}
