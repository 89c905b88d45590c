"""Errors that jitterlab raises for bad user input.

`InputError` is the one exception type the CLI turns into a one-line message and exit code 2.
Library code raises it (or a subclass) whenever the cause is the user's data, file, option or
scenario value, and its message names the field/row/option and what was expected.
"""

from __future__ import annotations

__all__ = ["InputError", "ConvergenceError"]


class InputError(ValueError):
    """Bad user input: a file, option, scenario key or data value that cannot be used.

    The message must name the offending item and what was expected, e.g.
    ``"scenario.toml: [orbit] altitude: expected a length, got '3 s'"``.
    """


class ConvergenceError(RuntimeError):
    """A numerical method did not converge (e.g. a thermal time step).

    The message names the step, the time and the residual. The CLI reports it like an
    `InputError` (exit code 2) because its usual cause is an unusable parameter choice.
    """
