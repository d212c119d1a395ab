"""Exception families. Each carries a one-line message naming the field/value/fix.

The CLI turns any :class:`SwashplateError` into ``error: <message>`` on stderr and exit code 2.
"""

from __future__ import annotations

__all__ = ["SwashplateError", "ConfigError", "DataError", "SolverError", "SwashplateWarning"]


class SwashplateError(Exception):
    """Base class of every error the tool reports to a user (one line, no traceback)."""


class ConfigError(SwashplateError):
    """A parameter file or option is invalid: names the field, the value and what is allowed."""


class DataError(SwashplateError):
    """Measured input data (CSV, MAT) is unusable: names the column/row and the problem."""


class SolverError(SwashplateError):
    """An integration failed or diverged: says what went wrong, at what time, and what to try."""


class SwashplateWarning(UserWarning):
    """Something a user should check, not an error (an unusual value, an unconverged fit): the CLI prints it as
    one ``warning: <message>`` line on stderr and the run goes on."""
