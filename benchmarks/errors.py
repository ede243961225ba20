"""The typed errors drivebench raises.

Every message names the value received, what was expected, and what to do about it.
Each class also derives from the closest built-in exception, so ``except ValueError``
keeps working for callers that do not know drivebench.
"""

from __future__ import annotations


class DrivebenchError(Exception):
    """Base class of every error drivebench raises on purpose."""


class InvalidActionError(DrivebenchError, ValueError):
    """An action was NaN, infinite, of the wrong shape, or addressed to an unknown agent."""


class ConfigError(DrivebenchError, ValueError):
    """A config key does not exist, or its value has the wrong type or range."""


class DataFileError(ConfigError):
    """A data file (a track, a scenario, a suite) cannot be read, or one of its fields holds a bad value.

    The message names the file, the field, the value received and what was expected.
    """


class UsageError(ConfigError):
    """A command-line flag has a malformed or out-of-range value; the message names the flag."""


class UnknownAgentError(DrivebenchError, KeyError):
    """No agent of that name is registered for that environment."""

    def __str__(self) -> str:  # KeyError would quote the whole message.
        return str(self.args[0]) if self.args else ""


class UnknownEnvError(DrivebenchError, KeyError):
    """No environment of that ID is registered."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class UnknownSuiteError(DrivebenchError, KeyError):
    """No suite of that name is registered."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class ModelFileError(DrivebenchError, ValueError):
    """A model file is missing, corrupt, foreign, or would need unpickling to load."""


class MissingExtraError(DrivebenchError, ImportError):
    """An optional dependency is not installed; the message names the extra."""


def brief(value: object, limit: int = 80) -> str:
    """``repr(value)`` on one line, cut to about ``limit`` characters, for error messages.

    A message quotes the value received; a whole centreline or a YAML block would bury
    the rest of the line.
    """
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[: limit - 4] + " ..."


def missing_extra(package: str, extra: str) -> MissingExtraError:
    """Build the error for a missing optional dependency.

    Args:
        package: the importable package that is missing, e.g. ``"ray"``.
        extra: the drivebench extra that installs it, e.g. ``"ray"``.
    """
    return MissingExtraError(
        f"{package!r} is not installed, and this feature needs it. Install it with: pip install 'drivebench[{extra}]'"
    )
