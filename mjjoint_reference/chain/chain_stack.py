"""Chains built by stacking copies of one joint (docs/CHAIN.md §6): the default cervical chain, benchmarks.

Level k is the joint scaled by ``scales[k]`` (lengths only; the law constants are kept).
Its level frame is placed in vertebra k − 1's frame (the level below's C7 facet frame,
paper §2.3) so that, at the x-ray state, the level frames of all levels are parallel
and every load point (2,2) lies on the vertical (y2) line through the one below, with
the new level's contact at the height of the load point below. A vertical load and a
couple on the top vertebra then give every level the same wrench at its own load point:
every level starts in the single joint's section 5.1 state (docs/CHAIN.md §6).
"""

from __future__ import annotations

import copy
import math

import numpy as np

from ..joint.curves import parse_curve
from ..joint.joint import frame_matrix
from .chain_description import SCHEMA

_NOT_LEVEL = ("schema", "units", "description", "conventions", "calibration")


def scaled_joint(obj: dict, s: float) -> dict:
    """A joint object (MODEL.md §11) with every length scaled by ``s`` (facets: a_i by s^(2−i))."""
    out = copy.deepcopy(obj)
    for key in ("t1_facet_origin", "c7_load_point"):
        out[key] = [s * v for v in obj[key]]
    for side, curve in obj["facets"].items():
        if curve["type"] == "polynomial":
            out["facets"][side]["coeffs"] = [a * s ** (1 - i) for i, a in enumerate(curve["coeffs"])]
        else:
            out["facets"][side]["center"] = [s * v for v in curve["center"]]
            out["facets"][side]["radius"] = s * curve["radius"]
    for key in ("x23", "x32"):
        out["initial"][key] = s * obj["initial"][key]
    for e in out["elements"]:
        e["t1_point"] = [s * v for v in e["t1_point"]]
        e["c7_point"] = [s * v for v in e["c7_point"]]
        ref = e.get("reference")
        if isinstance(ref, dict):
            e["reference"] = {k: ([s * v for v in val] if isinstance(val, list) else s * val) for k, val in ref.items()}
    return out


def turned_facets(obj: dict, delta: float) -> dict:
    """A joint object whose two facet frames are turned by ``delta`` [rad] about the initial contact point.

    The facet curves, the contact's curve coordinates (x23, x32, γ) and every body point stay where they are
    in the inertial frame (T1 points, and the C7 points and load point re-expressed in the turned C7 facet
    frame), so only the facets' inclination changes physically: by ``delta`` counter-clockwise (MODEL.md §12
    built the −35° joint this way, by −13°). Needs the C7 points in the C7 facet frame.
    """
    if obj.get("c7_points_frame", "c7_facet") != "c7_facet":
        raise ValueError("turned_facets needs the C7 points in the C7 facet frame")
    out = copy.deepcopy(obj)
    alpha, gamma = math.radians(obj["alpha_deg"]), obj["initial"].get("gamma", 0.0)
    x32 = obj["initial"]["x32"]
    y32 = parse_curve(obj["facets"]["c7"], "facets.c7").derivatives(x32)[0]
    contact, _ = _contact_and_load_point(obj)
    turn = frame_matrix(delta, 0.0, "exact")
    c7_origin = contact - frame_matrix(alpha, gamma, "exact") @ np.array([x32, y32])
    new_origin = contact + turn @ (c7_origin - contact)
    to_new = frame_matrix(alpha + delta, gamma, "exact").T

    def c7_point(p) -> list[float]:
        inertial = c7_origin + frame_matrix(alpha, gamma, "exact") @ np.asarray(p, dtype=float)
        return (to_new @ (inertial - new_origin)).tolist()

    out["alpha_deg"] = math.degrees(alpha + delta)
    out["t1_facet_origin"] = (contact + turn @ (np.asarray(obj["t1_facet_origin"], dtype=float) - contact)).tolist()
    out["c7_load_point"] = c7_point(obj["c7_load_point"])
    for e in out["elements"]:
        e["c7_point"] = c7_point(e["c7_point"])
        if isinstance(e.get("reference"), dict):
            raise ValueError(f"turned_facets: element {e.get('name')!r} has explicit reference vectors")
    return out


def _contact_and_load_point(obj: dict) -> tuple[np.ndarray, np.ndarray]:
    """The initial contact point and load point (2,2) of a joint object, in its (x2, y2) frame."""
    initial = obj["initial"]
    x23, x32 = initial["x23"], initial["x32"]
    y23 = parse_curve(obj["facets"]["t1"], "facets.t1").derivatives(x23)[0]
    y32 = parse_curve(obj["facets"]["c7"], "facets.c7").derivatives(x32)[0]
    alpha = math.radians(obj["alpha_deg"])
    contact = np.array(obj["t1_facet_origin"]) + frame_matrix(alpha, 0.0, "exact") @ np.array([x23, y23])
    m = frame_matrix(alpha + initial.get("gamma", 0.0), 0.0, "exact")
    return contact, contact + m @ (np.array(obj["c7_load_point"]) - np.array([x32, y32]))


def stacked_chain(joint: dict, vertebrae: list[str], *, scales=None, description: str = "") -> dict:
    """A chain description (``eddy-chain/1``) of ``len(vertebrae) − 1`` copies of ``joint``.

    Parameters
    ----------
    joint : dict
        A joint object (MODEL.md §11) with ``alpha_deg``, C7 points in the C7 facet frame.
    vertebrae : list of str
        Names, bottom-up.
    scales : list of float, optional
        Length scale of every level (default 1).
    description : str
        Stored in the file.
    """
    n = len(vertebrae) - 1
    scales = list(scales) if scales is not None else [1.0] * n
    if len(scales) != n:
        raise ValueError(f"{n} scales expected, got {len(scales)}")
    return stacked_levels([scaled_joint(joint, s) for s in scales], vertebrae, units=joint["units"],
                          description=description)


def stacked_levels(joints: list[dict], vertebrae: list[str], *, units: str, description: str = "") -> dict:
    """A chain description (``eddy-chain/1``) of one joint object per level, bottom-up, placed as
    :func:`stacked_chain` places its copies (module docstring): the general form behind it, for levels
    that differ (per-level anatomy and constants, docs/CHAIN.md §9)."""
    n = len(vertebrae) - 1
    if len(joints) != n:
        raise ValueError(f"{n} joints expected, got {len(joints)}")
    if any(j.get("c7_points_frame", "c7_facet") != "c7_facet" for j in joints):
        raise ValueError("stacked_chain needs the C7 points in the C7 facet frame")
    levels = []
    for k in range(n):
        this = {key: v for key, v in joints[k].items() if key not in _NOT_LEVEL}
        entry = {"name": f"{vertebrae[k + 1]}-{vertebrae[k]}", "inferior": vertebrae[k], "superior": vertebrae[k + 1]}
        if k:
            below = levels[-1]
            eta = -math.radians(below["alpha_deg"]) - below["initial"].get("gamma", 0.0)
            contact, load_point = _contact_and_load_point(this)
            offset = np.array([contact[0] - load_point[0], 0.0])  # from the load point below to the contact
            origin = np.array(below["c7_load_point"]) + frame_matrix(eta, 0.0, "exact") @ (offset - contact)
            entry["frame"] = {"origin": origin.tolist(), "angle_deg": math.degrees(eta)}
        levels.append({**entry, **this})
    return {"schema": SCHEMA, "description": description, "units": units,
            "vertebrae": [{"name": v} for v in vertebrae], "levels": levels}


#: Vertebrae of the default cervical chain, bottom-up.
CERVICAL_VERTEBRAE = ("T1", "C7", "C6", "C5", "C4", "C3", "C2")
#: Length scale of each level against C7–T1 (C7–T1, C6–C7, ..., C2–C3): an assumption, not a
#: measurement. It only follows the qualitative finding that the mid-sagittal depth of the
#: cervical vertebral bodies is largest at C7 and smallest at C3 ("Mid-sagittal dimensions of
#: cervical vertebral bodies", American Journal of Physical Anthropology; lateral radiographs of
#: 61 adults aged 18–24).
CERVICAL_SCALES = (1.0, 0.96, 0.93, 0.91, 0.90, 0.90)
CERVICAL_DESCRIPTION = (
    "Default cervical chain C2-T1 (six levels), generated by mjjoint_reference.chain.chain_stack.cervical_chain "
    "from the reconstructed C7-T1 joint (mjjoint/data/c7t1_paper.json, MODEL.md section 12). Level geometry: "
    "NOT from published vertebral dimensions; the C7-T1 default scaled per level by 1.00, 0.96, 0.93, 0.91, "
    "0.90, 0.90 (C7-T1 ... C2-C3; lengths only, law constants kept), an assumption that follows only the "
    "qualitative finding that cervical body depth is largest at C7 and smallest at C3 (Mid-sagittal "
    "dimensions of cervical vertebral bodies, Am. J. Phys. Anthropol.). Levels stacked with parallel level "
    "frames and every load point on the vertical through the one below (docs/CHAIN.md section 6): no "
    "lordosis; a vertical load and a couple at C2 give every level the single joint's section 5.1 wrench."
)


def cervical_chain(joint: dict) -> dict:
    """The default cervical chain C2–T1 (``assets/c2t1.json``) from the default C7–T1 joint object."""
    return stacked_chain(joint, list(CERVICAL_VERTEBRAE), scales=CERVICAL_SCALES, description=CERVICAL_DESCRIPTION)
