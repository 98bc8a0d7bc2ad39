"""Error and warning types of the reference solver.

Every failure the solver can anticipate is one of these; anything else is a bug.
"""

from __future__ import annotations


class ReferenceError_(Exception):
    """Base class of the reference solver's own errors."""


class InputError(ReferenceError_, ValueError):
    """Bad input: names the file (when known), the field and what is allowed.

    Parameters
    ----------
    field : str
        Dotted path of the offending field, e.g. ``elements[2].constants``.
    allowed : str
        What the field may hold.
    got : object, optional
        The value found.
    source : str, optional
        The file the field came from.
    """

    def __init__(self, field: str, allowed: str, got=..., source: str | None = None):
        self.field = field
        self.allowed = allowed
        self.got = got
        self.source = source
        super().__init__(self._text())

    def _text(self) -> str:
        where = f"{self.source}: " if self.source else ""
        shown = self.got.item() if getattr(self.got, "ndim", None) == 0 and hasattr(self.got, "item") else self.got
        got = "" if self.got is ... else f"; got {shown!r}"  # a numpy scalar as its Python number
        return f"{where}field '{self.field}': expected {self.allowed}{got}"

    def in_file(self, source: str) -> InputError:
        """The same error, attributed to ``source``."""
        self.source = source
        self.args = (self._text(),)
        return self


class ConvergenceError(ReferenceError_, RuntimeError):
    """A load step did not converge.

    Attributes
    ----------
    step : int
        Index of the failing load step (row of the loads file, 0 = static state).
    t : float
        Its time.
    reason : str
        Why Newton's method (or the root finder) stopped.
    """

    def __init__(self, step: int, t: float, reason: str):
        self.step, self.t, self.reason = step, t, reason
        super().__init__(f"load step {step} (t = {t:.6g}) did not converge: {reason}")


class ModelRangeWarning(UserWarning):
    """The model left the range its constants or approximations were fitted for."""


class UnknownKeyWarning(UserWarning):
    """A key of the joint description that the schema does not know (ignored; often a typo)."""
