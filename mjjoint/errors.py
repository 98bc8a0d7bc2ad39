"""Error types of mjjoint.

Every failure the package anticipates in its input is an :class:`InputError`; its
message names the offending field and what the field may hold.
"""

from __future__ import annotations

__all__ = ["ConvergenceError", "InputError", "MjjointError"]


class MjjointError(Exception):
    """Base class of mjjoint's own errors."""


class InputError(MjjointError, ValueError):
    """Bad input: names the field, what it may hold and (optionally) what was found.

    Parameters
    ----------
    field : str
        Dotted path or name of the offending field, e.g. ``elements[2].constants``.
    allowed : str
        What the field may hold (the allowed values or range).
    got : object, optional
        The value found.
    source : str, optional
        The file the field came from (put first, as the reference's errors do).

    Examples
    --------
    >>> str(InputError("form", "one of ('off', 'x_xdot')", "xx"))
    "field 'form': expected one of ('off', 'x_xdot'); got 'xx'"
    """

    def __init__(self, field: str, allowed: str, got: object = ..., source: str | None = None):
        self.field = field
        self.allowed = allowed
        self.got = got
        self.source = source
        where = f"{source}: " if source else ""
        tail = "" if got is ... else f"; got {got!r}"
        super().__init__(f"{where}field '{field}': expected {allowed}{tail}")


class ConvergenceError(MjjointError, RuntimeError):
    """A solver did not converge at a load step (the command line's exit status 3).

    Attributes
    ----------
    step : int
        Index of the failing load row.
    """

    def __init__(self, step: int, message: str):
        self.step = step
        super().__init__(message)
