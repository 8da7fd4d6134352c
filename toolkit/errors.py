"""Project exception hierarchy (docs/design.md).

The library raises these; only the command-line interface turns them into a
one-line message and an exit code.
"""


class CdmeltError(Exception):
    """Base class of every error cdmelt raises on purpose."""


class ConfigError(CdmeltError, ValueError):
    """A scene or an argument is invalid: names the key, the value and the allowed range."""


class ModelRangeError(CdmeltError, ValueError):
    """A closure or property was asked for outside the range where it is defined."""


class SolverDivergedError(CdmeltError, RuntimeError):
    """A run diverged: the message says at which step, which quantity and where."""


class ModelNotAvailableError(CdmeltError):
    """The scene asks for a model this version of cdmelt does not provide."""
