"""The package version (core, so that nothing imports the package root upward)."""

__version__ = "0.1.0"

#: The distributions whose versions decide a run's numbers.
_NUMERIC_LIBRARIES = ("mujoco", "numpy", "scipy", "numba")


def library_versions() -> dict[str, str]:
    """{"harness": ..., "mujoco": ..., "numpy": ..., ...} without importing the libraries."""
    from importlib import metadata

    return {"harness": __version__, **{name: metadata.version(name) for name in _NUMERIC_LIBRARIES}}
