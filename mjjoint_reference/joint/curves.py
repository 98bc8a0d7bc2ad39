"""Facet curves ``y = f(x)`` in their own facet frame (MODEL.md §2, eq 2.15).

Each curve gives its value and first two derivatives. The arithmetic works on
Python floats and on complex numbers alike, so the residuals built from it can be
differentiated by the complex step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..formats.fields import finite_number


class FacetRangeError(ArithmeticError):
    """An iterate left the domain of a facet curve (e.g. beyond a circular arc's end)."""


@dataclass(frozen=True)
class Polynomial:
    """``f(x) = sum_{i=1..N} a_i x^(i-1)`` (the paper's a_{1i}, a_{2i}).

    Parameters
    ----------
    coeffs : tuple of float
        ``(a1, a2, ..., aN)``, at least one.
    """

    coeffs: tuple[float, ...]

    def derivatives(self, x):
        """``(f, f', f'')`` at ``x`` (a number or an array; Horner's scheme)."""
        f = df = d2f = 0.0
        for a in reversed(self.coeffs):
            d2f = d2f * x + 2.0 * df
            df = df * x + f
            f = f * x + a
        return f, df, d2f


@dataclass(frozen=True)
class CircleArc:
    """Circular arc ``y = yc ± sqrt(r² − (x − xc)²)``.

    Parameters
    ----------
    center : tuple of float
        ``(xc, yc)`` in the facet frame.
    radius : float
        ``r > 0``.
    branch : str
        ``"upper"`` (+) or ``"lower"`` (−).
    """

    center: tuple[float, float]
    radius: float
    branch: str

    def derivatives(self, x):
        """``(f, f', f'')`` at ``x`` (a number or an array).

        Raises
        ------
        FacetRangeError
            If ``|x − xc| >= r``.
        """
        xc, yc = self.center
        u = x - xc
        h = self.radius * self.radius - u * u
        if np.any(np.real(h) <= 0.0):
            raise FacetRangeError(f"x = {np.real(x)} is off the arc (|x - xc| >= r)")
        s = h**0.5
        sign = 1.0 if self.branch == "upper" else -1.0
        return yc + sign * s, -sign * u / s, -sign * self.radius * self.radius / (s * h)


def parse_curve(spec, field: str):
    """Build a curve from its joint-JSON description (MODEL.md §11 ``facets``).

    Raises
    ------
    InputError
        Naming ``field`` and what it may hold.
    """
    if not isinstance(spec, dict):
        raise InputError(field, "an object with a 'type'", spec)
    kind = spec.get("type")
    if kind == "polynomial":
        coeffs = spec.get("coeffs")
        if not isinstance(coeffs, list) or not coeffs:
            raise InputError(f"{field}.coeffs", "a non-empty list of numbers [a1, a2, ...]", coeffs)
        return Polynomial(tuple(finite_number(c, f"{field}.coeffs[{i}]") for i, c in enumerate(coeffs)))
    if kind == "circle":
        center = spec.get("center")
        if not isinstance(center, list) or len(center) != 2:
            raise InputError(f"{field}.center", "a list of two numbers [xc, yc]", center)
        center = tuple(finite_number(c, f"{field}.center[{i}]") for i, c in enumerate(center))
        radius = finite_number(spec.get("radius"), f"{field}.radius")
        if radius <= 0.0:
            raise InputError(f"{field}.radius", "a radius > 0", radius)
        branch = spec.get("branch")
        if branch not in ("upper", "lower"):
            raise InputError(f"{field}.branch", "'upper' or 'lower'", branch)
        return CircleArc(center, radius, branch)
    raise InputError(f"{field}.type", "'polynomial' or 'circle'", kind)
