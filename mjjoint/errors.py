"""Error types, warning types and exit codes of mjjoint: the one place for all three.

Every failure the package anticipates in its input is an :class:`InputError`; its
message names the offending field and what the field may hold. Every warning the
package issues derives from :class:`MjjointWarning`. Every command's exit status is an
:class:`ExitCode`, chosen from the type of what went wrong (:func:`exit_code_of`).
"""

from __future__ import annotations

import enum

from mjjoint_reference.errors import ConvergenceError as ReferenceConvergenceError
from mjjoint_reference.errors import InputError as ReferenceInputError

__all__ = ["ConvergenceError", "ExitCode", "InputError", "MjjointError", "MjjointWarning", "exit_code_of",
           "from_reference"]


class ExitCode(enum.IntEnum):
    """Exit status of every ``mjjoint`` command."""

    OK = 0
    """Success: every check that the command makes holds."""
    MISMATCH = 1
    """A cross-check or a bound failed (the results are still written)."""
    INPUT = 2
    """Bad input or usage (nothing is computed or written)."""
    NO_CONVERGENCE = 3
    """A solver did not converge or a run diverged (what was computed is still written)."""


class MjjointError(Exception):
    """Base class of mjjoint's own errors."""


class MjjointWarning(UserWarning):
    """Base class of mjjoint's own warnings (the model leaves its range, a hazard, an ill-posed fit...)."""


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
        tail = "" if got is ... else f"; got {_shown(got)!r}"
        super().__init__(f"{where}field '{field}': expected {allowed}{tail}")


def from_reference(error: ReferenceInputError) -> InputError:
    """The reference's :class:`mjjoint_reference.InputError` (from a reader both sides share, DESIGN.md §2a) as
    mjjoint's: the same field, allowed values, value found and file.

    Examples
    --------
    >>> str(from_reference(ReferenceInputError("units", "one units line", "2 units lines", "p.csv")))
    "p.csv: field 'units': expected one units line; got '2 units lines'"
    """
    return InputError(error.field, error.allowed, error.got, source=error.source)


def _shown(value: object) -> object:
    """``value`` for a message: a numpy scalar as the Python number it holds (no ``np.float64(...)``)."""
    item = getattr(value, "item", None)
    return item() if callable(item) and getattr(value, "ndim", None) == 0 else value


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


def exit_code_of(error: BaseException) -> ExitCode:
    """The exit status for an error that reached the command line, chosen by its type.

    A solver that did not converge (this package's or the reference's ``ConvergenceError``) is
    :attr:`ExitCode.NO_CONVERGENCE`; every other anticipated error is bad input, :attr:`ExitCode.INPUT`.

    Examples
    --------
    >>> exit_code_of(ConvergenceError(3, "no convergence")).name
    'NO_CONVERGENCE'
    >>> exit_code_of(InputError("dt", "a positive number")).name
    'INPUT'
    """
    if isinstance(error, (ConvergenceError, ReferenceConvergenceError)):
        return ExitCode.NO_CONVERGENCE
    return ExitCode.INPUT
