"""Reading a description's fields: the unknown-key warning and the plain field types (MODEL.md §11)."""

from __future__ import annotations

import contextlib
import contextvars
import difflib
import warnings
from collections.abc import Iterator

from ..errors import InputError, UnknownKeyWarning

__all__ = ["INFORMATIONAL_KEYS", "finite_number", "key_prefix", "point", "warn_unknown_keys"]

#: Free-form keys a description may hold anywhere; never warned about.
INFORMATIONAL_KEYS = ("description", "conventions", "calibration", "notes", "comment", "source")

def finite_number(value, field: str) -> float:
    """``value`` as a float: a number, not a flag, and finite; else an :class:`InputError` naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(field, "a number", value)
    value = float(value)
    if value != value or value in (float("inf"), float("-inf")):
        raise InputError(field, "a finite number", value)
    return value


_PREFIX: contextvars.ContextVar[str] = contextvars.ContextVar("mjjoint_reference_key_prefix", default="")


@contextlib.contextmanager
def key_prefix(prefix: str) -> Iterator[None]:
    """Within the block, the fields that :func:`warn_unknown_keys` names get ``prefix`` in front (a chain's level
    parsed as a joint: ``"levels[0]."``), as its errors do."""
    token = _PREFIX.set(_PREFIX.get() + prefix)
    try:
        yield
    finally:
        _PREFIX.reset(token)


def warn_unknown_keys(obj: dict, known, where: str) -> None:
    """Warn about each key of ``obj`` outside ``known`` (and the informational keys), with the
    nearest known key: the description is still read, but a typo would silently fall back to a
    default. ``where`` prefixes the key (``"elements[2]."``), after any :func:`key_prefix`."""
    for key in obj:
        if key in known or key in INFORMATIONAL_KEYS:
            continue
        close = difflib.get_close_matches(str(key), known, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        warnings.warn(f"field '{_PREFIX.get()}{where}{key}': unknown key, ignored{hint}", UnknownKeyWarning,
                      stacklevel=4)


def point(value, field: str) -> tuple[float, float]:
    """A point ``[x, y]`` of two finite numbers."""
    if not isinstance(value, list) or len(value) != 2:
        raise InputError(field, "a list of two numbers [x, y]", value)
    return (finite_number(value[0], f"{field}[0]"), finite_number(value[1], f"{field}[1]"))
