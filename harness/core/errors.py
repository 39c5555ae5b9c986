"""One exception class per kind of user mistake; the CLI maps each to one line and exit 2.

Bugs raise ordinary exceptions and keep their tracebacks.
"""


class HarnessInputError(ValueError):
    """Base of all user-input errors: the message names the field and its allowed range.

    Parameters
    ----------
    message : str
        What is wrong, in the words of the layer that raises it: parameter and key names
        (``max_steps``), never a command-line flag.
    field : str, optional
        The parameter or key the error is about, as data (``"max_steps"``, ``"lam"``,
        ``"springs"``), so that callers can name it in their own terms: the CLI maps it to its
        flag, a scenario file to its key path. None where no single field is at fault.
    """

    def __init__(self, message: str, *, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field

    def __reduce__(self):
        # Errors cross process boundaries (worker pools): keep the field through pickling.
        return (_rebuild, (type(self), str(self), self.field))


def _rebuild(kind: type[HarnessInputError], message: str, field: str | None) -> HarnessInputError:
    return kind(message, field=field)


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


class PluginError(HarnessInputError):
    """A plugin named in ``HARNESS_PLUGINS`` cannot be imported, or registers a system twice."""
