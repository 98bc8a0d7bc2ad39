"""The optional slack rule of the law: tension-only ligaments, compression-only disc (MODEL.md §5)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from numpy.typing import ArrayLike

from mjjoint.errors import InputError
from mjjoint.law.branch import RisingBranch, cubic_value, rising_branch
from mjjoint.law.checks import check_constants


@dataclass(frozen=True)
class SlackRule:
    """Where a law is active under MODEL.md §5's slack rule.

    Attributes
    ----------
    mode : {"root", "ramp"}
        ``"root"`` (ligament type, ``P(x_lo, 0) ≤ 0``): active for ``x ≥ x_off``
        (= ``x_s``, the root of ``P(·, 0)`` on the rising branch).
        ``"ramp"`` (disc type, ``P(x_lo, 0) > 0``): elastic part
        ``p_lo·x/x_lo`` on ``0 < x < x_lo``, the polynomial above, nothing for ``x ≤ 0``
        (``x_off`` = 0).
    x_off : float
        Slack threshold: the law carries nothing below it (root mode) or at and
        below it (ramp mode).
    x_lo : float
        Lower end of the rising branch (``-inf`` possible in root mode).
    p_lo : float
        ``P(x_lo, 0)`` (``-inf`` if ``x_lo = -inf``).
    """

    mode: Literal["root", "ramp"]
    x_off: float
    x_lo: float
    p_lo: float

    @property
    def ramp_slope(self) -> float:
        """Slope ``p_lo / x_lo`` of the ramp zone (ramp mode; ``nan`` otherwise)."""
        return self.p_lo / self.x_lo if self.mode == "ramp" else math.nan


def _root_monotone(a: Sequence[float], lo: float, hi: float) -> float:
    """Root of the increasing ``P(·, 0)`` in ``[lo, hi]`` with ``P(lo) ≤ 0 ≤ P(hi)``.

    Bisection to adjacent floats, then the endpoint with the smaller ``|P|``.
    """
    f_lo, f_hi = cubic_value(a, lo), cubic_value(a, hi)
    if f_lo == 0.0:
        return lo
    if f_hi == 0.0:
        return hi
    for _ in range(2000):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        f_mid = cubic_value(a, mid)
        if f_mid == 0.0:
            return mid
        if f_mid < 0.0:
            lo, f_lo = mid, f_mid
        else:
            hi, f_hi = mid, f_mid
    return lo if abs(f_lo) <= abs(f_hi) else hi


def finite_lower(a: Sequence[float], hi: float, target: float) -> float:
    """A finite ``x ≤ hi`` with ``P(x, 0) ≤ target`` on a branch unbounded below."""
    base = min(hi, 0.0) if math.isfinite(hi) else 0.0
    step = 1.0
    for _ in range(1100):
        x = base - step
        if cubic_value(a, x) <= target:
            return x
        step *= 2.0
    raise InputError("force", "a force the law reaches on its rising branch", target)


def finite_upper(a: Sequence[float], lo: float, target: float) -> float:
    """A finite ``x ≥ lo`` with ``P(x, 0) ≥ target`` on a branch unbounded above."""
    base = max(lo, 0.0) if math.isfinite(lo) else 0.0
    step = 1.0
    for _ in range(1100):
        x = base + step
        if cubic_value(a, x) >= target:
            return x
        step *= 2.0
    raise InputError("force", "a force the law reaches on its rising branch", target)


def slack_rule(constants: ArrayLike, field_name: str = "constants",
               branch: RisingBranch | None = None) -> SlackRule:
    """The slack rule of one law (MODEL.md §5).

    Parameters
    ----------
    constants : array_like, shape (5,)
        A1..A5.
    field_name : str
        Name used in error messages.
    branch : RisingBranch, optional
        The law's rising branch, if already known.

    Returns
    -------
    SlackRule

    Raises
    ------
    InputError
        If the law has no rising branch, never reaches zero force on it
        (``P(x_hi, 0) < 0``), or is positive at ``x_lo ≤ 0`` (the ramp of the disc
        rule needs ``x_lo > 0``).
    """
    a = check_constants(constants, field_name)
    br = branch if branch is not None else rising_branch(a, field_name)
    lo, hi = br.lo, br.hi
    p_lo = cubic_value(a, lo) if math.isfinite(lo) else -math.inf
    if p_lo <= 0.0:
        if math.isfinite(hi) and cubic_value(a, hi) < 0.0:
            raise InputError(field_name,
                             "a law that reaches zero force on its rising branch (P(x_hi, 0) ≥ 0)",
                             list(a))
        lo_f = lo if math.isfinite(lo) else finite_lower(a, hi, 0.0)
        hi_f = hi if math.isfinite(hi) else finite_upper(a, lo_f, 0.0)
        return SlackRule("root", _root_monotone(a, lo_f, hi_f), lo, p_lo)
    if lo <= 0.0:
        raise InputError(field_name,
                         "a law with P(x_lo, 0) > 0 only if x_lo > 0 (the slack ramp of MODEL.md §5)",
                         list(a))
    return SlackRule("ramp", 0.0, lo, p_lo)


def slack_threshold(constants: ArrayLike, field_name: str = "constants") -> float:
    """The deflection below which the law is slack: ``x_s`` (ligament type) or 0 (disc type)."""
    return slack_rule(constants, field_name).x_off
