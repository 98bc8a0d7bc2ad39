"""Range floors of the deviation table: the smallest scale a quantity's deviation is measured against.

DESIGN.md §5 divides a deviation by the quantity's range over the history (or its peak, where the range is
tiny). A history of one row, or one whose quantity stays at zero (γ under loads that do not turn C7), has no
range and no peak, and dividing by either makes rounding noise (1e-18 rad) look like a 100 % deviation. So the
normaliser is never below a floor of the quantity's kind, a scale well below what the model resolves:

====== ============ ==================================================
kind   floor (SI)    quantities
====== ============ ==================================================
angle  1e-6 rad      ``gamma``, a chain level's ``L{k}.gamma``, a vertebra's ``V{k}.theta``
length 1e-9 m        ``x23``, ``x32``, ``V{k}.x``, ``V{k}.y``
force  1e-6 N        ``F8``, ``f{j}_mag``
====== ============ ==================================================

The floor used is stated per quantity in ``compare --json`` (``range_floor``).
"""

from __future__ import annotations

__all__ = ["RANGE_FLOORS", "range_floor"]

RANGE_FLOORS: dict[str, float] = {"angle": 1e-6, "length": 1e-9, "force": 1e-6}
"""Floor of the deviation's normaliser per kind of quantity, in SI (rad, m, N)."""


def range_floor(name: str) -> float:
    """The floor (SI) for the quantity ``name`` of the deviation table (a chain's ``L{k}.``/``V{k}.`` prefix
    allowed).

    Examples
    --------
    >>> range_floor("L2.gamma"), range_floor("x23"), range_floor("f5_mag")
    (1e-06, 1e-09, 1e-06)
    """
    leaf = name.rsplit(".", 1)[-1]
    if leaf in ("gamma", "theta"):
        return RANGE_FLOORS["angle"]
    if leaf in ("x23", "x32", "x", "y"):
        return RANGE_FLOORS["length"]
    if leaf == "F8" or (leaf.startswith("f") and leaf.endswith("_mag")):
        return RANGE_FLOORS["force"]
    raise KeyError(f"no range floor for quantity {name!r}")
