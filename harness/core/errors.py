"""One exception class per kind of user mistake; the CLI maps each to one line and exit 2.

Bugs raise ordinary exceptions and keep their tracebacks.
"""


class HarnessInputError(ValueError):
    """Base of all user-input errors: the message names the field and its allowed range."""


class ParameterError(HarnessInputError):
    """A physical or dimensionless parameter, or an initial state, is out of range."""


class OptionError(HarnessInputError):
    """A run option (timestep, integrator, periods, output directory, ...) is invalid."""


class RecordingError(HarnessInputError):
    """A recording file cannot be read or is not a harness recording."""


class ViewerError(HarnessInputError):
    """The viewer cannot be started here (no display, port in use, ...)."""


class ScenarioError(HarnessInputError):
    """A scenario file is missing, not TOML, or does not follow the schema: the message names
    the file and the key path."""


class DataError(HarnessInputError):
    """A trajectory file given as a source (``--compare-with``) is unreadable or malformed: the
    message names the file, and the row and column where that applies."""
