"""The project's exceptions: what the CLI reports as the user's fault (exit 3) and what not.

:class:`InputError` is raised for a bad argument, file or value; its message names the
argument and what was expected.  It subclasses ``ValueError`` so library callers can catch
either.  :class:`InputTypeError` is the same for a value of the wrong type.  Every other
exception escaping a command is an internal error (exit 4, "please report").
"""


class InputError(ValueError):
    """A bad input: the message names the argument and what was expected (CLI exit 3)."""


class InputTypeError(InputError, TypeError):
    """A bad input of the wrong type (CLI exit 3)."""


class BudgetTooSmall(InputError):
    """A time budget that ended before any bound could be given — a certification's first cell
    grid, the coarsest partition of D, was not finished — so there is nothing sound to report
    (CLI exit 3); the message says what was done and about what budget would do it."""
