"""Changes a sweep makes to one case: paths into the joint description and named operations.

A sweep parameter either names a leaf of the joint description (MODEL.md §11) by a
**path**, or applies a named **operation**:

* path ``elements.posterior_longitudinal_ligament.constants[4]``: dotted keys, ``[k]`` list
  indices; under ``elements`` the next key is an element's ``name`` (or ``[k]``, its index).
  The leaf must exist and the value must have its type (number, true/false or string);
* ``facet_angle`` (degrees): turns both facet frames about the initial contact point to the
  new α and re-expresses the C7-frame coordinates, so the anatomy (every inertial point at
  t = 0) is kept and only α changes physically (MODEL.md §12; this is how
  ``c7t1_paper_m35.json`` is made from ``c7t1_paper.json``). Setting ``alpha_deg`` alone
  would swing C7 about the facet origin;
* ``load_scale``: scales the load history's departure from its first row,
  ``row_k ← row_0 + s (row_k − row_0)`` (row 0, the section 5.1 state, is kept);
* ``table_4_1_constants``: the element constants of one §5.1 set (:mod:`mjjoint.law.constants`):
  ``"average"`` (the model's) or ``"AAA/PPP"`` with an A.L.L. test (184, 185) and a P.L.L.
  test (173, 175) of Table 4.1 — the test-to-test scatter.

Every function works on plain dicts and returns new ones; the input is not modified (the new
dict shares what did not change with it).
"""

from __future__ import annotations

import copy
import functools
import math
import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from mjjoint.errors import InputError
from mjjoint.law.constants import paper_constants
from mjjoint_reference.joint.curves import parse_curve
from mjjoint_reference.joint.joint import frame_matrix

__all__ = ["CONSTANT_SETS", "OPERATIONS", "apply_change", "base_value", "facet_angle", "load_scale",
           "resolve_path", "table_4_1_constants"]

#: Labels of :func:`table_4_1_constants`: the model's averages and the four single-test sets.
CONSTANT_SETS: tuple[str, ...] = ("average", *(f"{a}/{p}" for a in (184, 185) for p in (173, 175)))

_TOKEN = re.compile(r"\.?([A-Za-z_][A-Za-z0-9_]*)|\[(-?\d+)\]")


@functools.lru_cache(maxsize=256)
def _tokens(path: str) -> tuple[str | int, ...]:
    out: list[str | int] = []
    pos = 0
    while pos < len(path):
        match = _TOKEN.match(path, pos)
        if match is None or (pos == 0 and path.startswith(".")):
            raise InputError("path", "dotted keys and [index] parts, e.g. 'elements.NAME.constants[4]'", path)
        out.append(match.group(1) if match.group(1) is not None else int(match.group(2)))
        pos = match.end()
    if not out:
        raise InputError("path", "a non-empty path into the joint description", path)
    return tuple(out)


def resolve_path(joint: Mapping[str, Any], path: str) -> tuple[Any, str | int]:
    """The container holding the leaf ``path`` names, and the leaf's key in it.

    Raises
    ------
    InputError
        If a part of the path names nothing (the message lists what is there).
    """
    node: Any = joint
    tokens = _tokens(path)
    done = ""
    for i, token in enumerate(tokens):
        if i == 1 and tokens[0] == "elements" and isinstance(token, str):
            names = [e.get("name") for e in node if isinstance(e, Mapping)]
            if token not in names:
                raise InputError(path, f"an element name after 'elements' (one of {names})", token)
            token = names.index(token)
        if isinstance(token, int):
            if not isinstance(node, list) or not -len(node) <= token < len(node):
                size = len(node) if isinstance(node, list) else "no list"
                raise InputError(path, f"an index into a list at '{done}' (length {size})", token)
        elif not isinstance(node, Mapping) or token not in node:
            keys = sorted(node) if isinstance(node, Mapping) else "not an object"
            raise InputError(path, f"a key that exists at '{done or '(top level)'}' ({keys})", token)
        if i == len(tokens) - 1:
            return node, token
        node = node[token]
        done += f"[{token}]" if isinstance(token, int) else (f".{token}" if done else token)
    raise AssertionError("unreachable")


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "true or false"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    return type(value).__name__


def set_path(joint: Mapping[str, Any], path: str, value: Any) -> dict[str, Any]:
    """A copy of ``joint`` with the leaf ``path`` set to ``value`` (of the leaf's own type).

    Only the containers along the path are copied; the rest is shared with ``joint``.
    """
    container, key = resolve_path(joint, path)
    old = container[key]
    if _kind(old) != _kind(value) or isinstance(old, (dict, list)):
        raise InputError(path, f"{_kind(old)} (the type of the value it replaces)", value)
    out = dict(joint)
    node: Any = out
    tokens = _tokens(path)
    for i, token in enumerate(tokens[:-1]):
        if i == 1 and tokens[0] == "elements" and isinstance(token, str):
            token = [e.get("name") for e in node].index(token)
        node[token] = copy.copy(node[token])
        node = node[token]
    node[key] = value
    return out


def _alpha_deg(joint: Mapping[str, Any]) -> float:
    return float(joint["alpha_deg"]) if "alpha_deg" in joint else math.degrees(float(joint["alpha_rad"]))


def facet_angle(joint: Mapping[str, Any], alpha_deg: float) -> dict[str, Any]:
    """Turn the facets about the initial contact point to ``alpha_deg``, keeping the anatomy.

    The T1 facet frame and the C7 frame both turn by δ = ``alpha_deg`` − α about the contact
    point C at the initial state; the facet curves and the contact's facet coordinates
    (``initial.x23``, ``initial.x32``) are unchanged. The new facet origin is
    ``C − A(α + δ) c1`` and every C7-frame point (elements and load point) is re-expressed so
    that its inertial position at t = 0 stays where it was.

    Parameters
    ----------
    joint : mapping
        A joint description (MODEL.md §11), any units.
    alpha_deg : float
        The new facet angle, strictly between −90° and 90°.
    """
    if not (isinstance(alpha_deg, (int, float)) and math.isfinite(alpha_deg) and abs(alpha_deg) < 90.0):
        raise InputError("facet_angle", "a facet angle in degrees strictly between -90 and 90", alpha_deg)
    alpha = math.radians(_alpha_deg(joint))
    new = math.radians(alpha_deg)
    trig = joint.get("trig", "exact")
    init = joint["initial"]
    gamma = float(init.get("gamma", 0.0))
    c1 = np.array([init["x23"], parse_curve(joint["facets"]["t1"], "facets.t1").derivatives(init["x23"])[0]])
    c2 = np.array([init["x32"], parse_curve(joint["facets"]["c7"], "facets.c7").derivatives(init["x32"])[0]])
    contact = np.asarray(joint["t1_facet_origin"], dtype=float) + frame_matrix(alpha, 0.0, "exact") @ c1
    origin = contact - frame_matrix(new, 0.0, "exact") @ c1
    # inertial position at t = 0 is contact + M (p − c2): keep it with the new M
    turn = np.linalg.solve(frame_matrix(new, gamma, trig), frame_matrix(alpha, gamma, trig))

    def local(p):
        return [float(v) for v in c2 + turn @ (np.asarray(p, dtype=float) - c2)]

    out = {k: v for k, v in joint.items() if k != "alpha_rad"}
    out["alpha_deg"] = float(alpha_deg)
    out["t1_facet_origin"] = [float(v) for v in origin]
    if joint.get("c7_points_frame", "c7_facet") == "c7_facet":
        out["c7_load_point"] = local(joint["c7_load_point"])
        out["elements"] = [dict(e, c7_point=local(e["c7_point"])) for e in joint["elements"]]
    return out


def table_4_1_constants(joint: Mapping[str, Any], label: str) -> dict[str, Any]:
    """Replace the constants of elements 3..7 by a §5.1 set (:data:`CONSTANT_SETS`).

    Element ids 3, 4 (disc), 5 (A.L.L.), 6 (P.L.L.) and 7 (posterior arch) must all be
    present; the constants are converted to the joint's units.
    """
    if label not in CONSTANT_SETS:
        raise InputError("table_4_1_constants", f"one of {CONSTANT_SETS}", label)
    sources = ("average", "average") if label == "average" else tuple(int(s) for s in label.split("/"))
    form = joint.get("velocity", {}).get("form", "dissipative")
    sets = paper_constants(all_source=sources[0], pll_source=sources[1], units=joint["units"],
                           form=form).by_element_id()
    ids = [e.get("id") for e in joint["elements"]]
    if set(sets) - set(ids):
        raise InputError("table_4_1_constants", "a joint with the paper's element ids 3..7", ids)
    elements = [dict(e, constants=[float(c) for c in sets[e["id"]]]) if e["id"] in sets else e
                for e in joint["elements"]]
    return dict(joint, elements=elements)


def load_scale(loads: np.ndarray, scale: float) -> np.ndarray:
    """``row_0 + scale (row_k − row_0)`` of a loads table ``(m, 4)`` (times kept)."""
    if not (isinstance(scale, (int, float)) and math.isfinite(scale)):
        raise InputError("load_scale", "a finite number", scale)
    table = np.array(loads, dtype=float)
    table[:, 1:] = table[0, 1:] + scale * (table[:, 1:] - table[0, 1:])
    return table


#: Named operations on the joint description (``load_scale`` acts on the loads instead).
OPERATIONS = {"facet_angle": facet_angle, "table_4_1_constants": table_4_1_constants, "load_scale": load_scale}


def base_value(joint: Mapping[str, Any], *, path: str | None = None, op: str | None = None) -> Any:
    """The value a parameter has in the base joint (its base-case value)."""
    if path is not None:
        container, key = resolve_path(joint, path)
        return container[key]
    if op == "facet_angle":
        return _alpha_deg(joint)
    if op == "load_scale":
        return 1.0
    if op == "table_4_1_constants":
        return "average"
    raise InputError("op", f"one of {tuple(OPERATIONS)}", op)


def apply_change(joint: dict[str, Any], loads: np.ndarray, *, path: str | None, op: str | None,
                 value: Any) -> tuple[dict[str, Any], np.ndarray]:
    """The joint and loads of a case after one parameter takes ``value``."""
    if path is not None:
        return set_path(joint, path, value), loads
    if op == "load_scale":
        return joint, load_scale(loads, value)
    return OPERATIONS[op](joint, value), loads

