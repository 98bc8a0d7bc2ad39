"""The rising branch of the static Eq 2.1 cubic, where its fitted constants are physical (MODEL.md §5c)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mjjoint.errors import InputError
from mjjoint.law.checks import check_constants


@dataclass(frozen=True)
class RisingBranch:
    """Interval ``[lo, hi]`` on which ``P(·, 0)`` is increasing (MODEL.md §5c).

    ``lo`` may be ``-inf`` and ``hi`` ``+inf`` for laws that rise without end.
    """

    lo: float
    hi: float

    def contains(self, x: ArrayLike) -> NDArray[np.bool_]:
        """Whether ``x`` lies on the branch (ends included)."""
        x = np.asarray(x, dtype=float)
        return (x >= self.lo) & (x <= self.hi)


def cubic_value(a: Sequence[float], x: float) -> float:
    return a[0] + x * (a[1] + x * (a[2] + x * a[3]))


def rising_branch(constants: ArrayLike, field_name: str = "constants") -> RisingBranch:
    """The rising branch of ``P(·, 0)``: where ``P' = A2 + 2 A3 x + 3 A4 x² ≥ 0``.

    For the paper's cubics (``A4 < 0``) it is the bounded interval between the two
    real roots of ``P'``. For ``A4 > 0`` with two real roots of ``P'`` the law rises on
    two pieces; the upper, unbounded one ``[r2, ∞)`` is returned (the stiffening
    branch). Roots are computed with the cancellation-free quadratic formula.

    Parameters
    ----------
    constants : array_like, shape (5,)
        A1..A5 (only A2..A4 matter).
    field_name : str
        Name used in error messages.

    Returns
    -------
    RisingBranch

    Raises
    ------
    InputError
        If the constants are not 5 finite numbers, or ``P(·, 0)`` rises nowhere
        (``A4 < 0`` with ``A3² ≤ 3 A2 A4``; ``A3 = A4 = 0`` with ``A2 ≤ 0``).
    """
    a = check_constants(constants, field_name)
    a2, a3, a4 = a[1], a[2], a[3]
    if a4 == 0.0:
        if a3 == 0.0:
            if a2 > 0.0:
                return RisingBranch(-math.inf, math.inf)
            raise InputError(field_name, "a law with a rising branch (A2 > 0 when A3 = A4 = 0)",
                             list(a))
        x0 = -a2 / (2.0 * a3)
        return RisingBranch(x0, math.inf) if a3 > 0.0 else RisingBranch(-math.inf, x0)
    # P'(x) = qa x² + qb x + qc
    qa, qb, qc = 3.0 * a4, 2.0 * a3, a2
    disc = qb * qb - 4.0 * qa * qc
    if disc <= 0.0:
        if a4 > 0.0:
            return RisingBranch(-math.inf, math.inf)
        raise InputError(
            field_name,
            "a law with a rising branch (A3² > 3·A2·A4 when A4 < 0; MODEL.md §5c)", list(a))
    q = -0.5 * (qb + math.copysign(math.sqrt(disc), qb))  # |q| > 0 since disc > 0
    r1, r2 = sorted((q / qa, qc / q))
    if a4 < 0.0:
        return RisingBranch(r1, r2)
    return RisingBranch(r2, math.inf)
