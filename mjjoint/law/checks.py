"""Checks of the law's inputs (constants, velocity form, element kind) and its vocabulary (MODEL.md §5)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from mjjoint.errors import InputError

VELOCITY_FORMS: tuple[str, ...] = ("dissipative", "x_xdot", "xdot", "off")
"""Velocity forms of the Eq 2.1 damping term (see the module docstring)."""
DEFAULT_FORM = "dissipative"
"""The project's default velocity form (MODEL.md §5, §9)."""
KINDS: tuple[str, ...] = ("tension", "compression")
"""Element kinds: tension (ligaments, κ = +1) and compression (disc, κ = −1)."""

Form = Literal["dissipative", "x_xdot", "xdot", "off"]
Kind = Literal["tension", "compression"]
FloatArray = NDArray[np.float64]





def check_form(form: object, field_name: str = "form") -> str:
    """Return ``form`` if it is one of :data:`VELOCITY_FORMS`, else raise :class:`InputError`."""
    if not isinstance(form, str) or form not in VELOCITY_FORMS:
        raise InputError(field_name, f"one of {VELOCITY_FORMS}", form)
    return form


def check_constants(constants: object, field_name: str = "constants"
                    ) -> tuple[float, float, float, float, float]:
    """Validate the five Eq 2.1 constants.

    Parameters
    ----------
    constants : object
        Must be 5 finite real numbers A1..A5.
    field_name : str
        Name of the field, for the error message.

    Returns
    -------
    tuple of 5 floats

    Raises
    ------
    InputError
        If ``constants`` is not a sequence of 5 finite real numbers.
    """
    allowed = "5 finite real numbers A1..A5 (Eq 2.1)"
    if isinstance(constants, (str, bytes)) or not isinstance(constants, (Sequence, np.ndarray)):
        raise InputError(field_name, allowed, constants)
    if any(isinstance(c, (bool, np.bool_, str, bytes, complex)) for c in np.ravel(
            np.asarray(constants, dtype=object))):
        raise InputError(field_name, allowed, constants)
    try:
        a = np.asarray(constants, dtype=float)
    except (TypeError, ValueError):
        raise InputError(field_name, allowed, constants) from None
    if a.shape != (5,) or not np.all(np.isfinite(a)):
        raise InputError(field_name, allowed, constants)
    return tuple(float(c) for c in a)  # type: ignore[return-value]


def check_kind(kind: object, field_name: str = "kind") -> str:
    if not isinstance(kind, str) or kind not in KINDS:
        raise InputError(field_name, f"one of {KINDS}", kind)
    return kind
