"""The joint description (MODEL.md §11, ``eddy-c7t1-joint/1``) as a validated object.

:func:`parse_joint` turns a joint dict (any unit system; converted to SI through
:func:`mjjoint.units.joint_dict`) into a frozen :class:`Joint` in SI, which the scene
builder, the exporter and the engine share. :func:`initial_state` computes the
section 5.1 state (MODEL.md §8): contact, element forces and reference vectors.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjjoint import units
from mjjoint.errors import InputError, from_reference
from mjjoint.law.failure import FailureLaw
from mjjoint.law.tissue import DEFAULT_FORM, TissueLaw
from mjjoint.model.geometry import Curve, parse_curve, rot
from mjjoint_reference import InputError as ReferenceInputError
from mjjoint_reference.formats.fields import warn_unknown_keys
from mjjoint_reference.joint.joint import (
    CURVE_KEYS,
    ELEMENT_KEYS,
    FACET_CONTACTS,
    FACET_KEYS,
    INITIAL_KEYS,
    LIGAMENT_TESTED_RANGE,
    TOP_KEYS,
    VELOCITY_KEYS,
    check_failure_preload,
    check_law_where_tested,
)
from mjjoint_reference.law.ligament_law import JOINT_KEYS, parse_joint_law

__all__ = ["ELEMENT_MODELS", "VELOCITY_FORMS", "Element", "InitialState", "Joint", "initial_state",
           "parse_joint"]

ELEMENT_MODELS = ("component", "axial")
VELOCITY_FORMS = ("dissipative", "x_xdot")
"""Velocity forms the engine implements (``xdot`` is a reference-only diagnostic)."""


@dataclass(frozen=True)
class Element:
    """One soft-tissue element (MODEL.md §1, §5), SI units.

    ``initial_force`` is ``None`` for ``"static"`` (magnitude from C7 equilibrium) or
    the preload along the line; ``signs`` the optional ``component_signs`` override;
    ``tested_range`` the optional deflection range [m] its constants were fitted on
    (MODEL.md §11; the reference warns outside it, and defaults it for tension elements).
    ``law`` the element's law through failure (MODEL.md §18, the file's ``law`` object), or None: Eq 2.1 by its
    ``constants`` (all zero and unused where it has a law). ``element_model`` the element's own element model (the
    file's per-element ``element_model``, MODEL.md §11), or None: the joint's (or the run's).
    """

    id: int
    name: str
    kind: str
    t1_point: tuple[float, float]
    c7_point: tuple[float, float]
    constants: tuple[float, float, float, float, float]
    initial_force: float | None
    signs: tuple[int, int] | None
    tested_range: tuple[float, float] | None = None
    law: FailureLaw | None = None
    element_model: str | None = None

    @property
    def kappa(self) -> int:
        """+1 tension, −1 compression (MODEL.md §5)."""
        return 1 if self.kind == "tension" else -1


@dataclass(frozen=True, kw_only=True)
class Joint:
    """A C7–T1 joint in SI (N, m, s), points of C7 in the C7 facet frame."""

    alpha: float
    t1_facet_origin: tuple[float, float]
    c7_load_point: tuple[float, float]
    t1_facet: Curve
    c7_facet: Curve
    element_model: str
    velocity_enabled: bool
    velocity_form: str
    slack: bool
    x23: float
    x32: float
    gamma: float
    elements: tuple[Element, ...]

    @property
    def has_failure_laws(self) -> bool:
        """Whether an element follows the law through failure (MODEL.md §18) instead of Eq 2.1."""
        return any(e.law is not None for e in self.elements)

    @property
    def element_models(self) -> tuple[str, ...]:
        """Every element's element model: its own where it states one, else the joint's (MODEL.md §5, §11)."""
        return tuple(e.element_model or self.element_model for e in self.elements)

    @property
    def has_own_models(self) -> bool:
        """Whether an element states its own element model."""
        return any(e.element_model is not None for e in self.elements)

    def law(self, e: Element, *, form: str | None = None) -> TissueLaw:
        """The Eq 2.1 tissue law of element ``e`` (SI) with this joint's velocity form and slack (an element with a
        law through failure has none: its ``law``)."""
        f = form or (self.velocity_form if self.velocity_enabled else "off")
        return _law(e.constants, e.kind, f, self.slack, f"elements[{e.name}].constants")


@functools.lru_cache(maxsize=1024)
def _law(constants: tuple[float, ...], kind: str, form: str, slack: bool, name: str) -> TissueLaw:
    """A (cached) SI tissue law: the engine asks for each element's law on every recorded row."""
    return TissueLaw(constants, kind=kind, form=form, slack=slack, units=units.SI, name=name)


def _pair(value: Any, field: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InputError(field, "a pair of numbers [x, y]", value) from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise InputError(field, "a pair of finite numbers", value)
    return a, b


def _choice(obj: Mapping[str, Any], key: str, allowed: tuple[str, ...], default: str, field: str) -> str:
    value = obj.get(key, default)
    if value not in allowed:
        raise InputError(field, f"one of {allowed}", value)
    return value


def _number(value: Any, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(field, "a finite number", value)
    return float(value)


def _flag(obj: Mapping[str, Any], key: str, default: bool, field: str) -> bool:
    value = obj.get(key, default)
    if not isinstance(value, bool):
        raise InputError(field, "true or false", value)
    return value


def parse_joint(joint: Mapping[str, Any]) -> Joint:
    """Validate a joint dict (MODEL.md §11) and return it as a :class:`Joint` in SI.

    The schema is the reference's (:mod:`mjjoint_reference.joint.joint`, DESIGN.md §2a): the same keys are
    known (an unknown one is warned about with the nearest known key) and the same ranges hold.

    Raises
    ------
    InputError
        Naming the field: missing or malformed entries, constants of the wrong length,
        a facet angle outside (−90°, 90°), an unsupported option (``trig`` other than
        ``exact``, ``initial.reference`` other than ``section_5_1``, velocity form ``xdot``),
        an initial contact that violates the tangency condition (eq 2.4).
    """
    if not isinstance(joint, Mapping):
        raise InputError("joint", "a JSON object (MODEL.md §11)", type(joint).__name__)
    for key in ("t1_facet_origin", "c7_load_point", "facets", "initial", "elements"):
        if key not in joint:
            raise InputError(key, "present (MODEL.md §11)")
    _warn_unknown(joint)
    _check_element_laws(joint)
    si = units.joint_dict(joint, units.SI)
    alpha = _alpha(si)
    if _choice(si, "trig", ("exact", "small_angle"), "exact", "trig") != "exact":
        raise InputError("trig", "'exact' (the engine has no small-angle mode)", si["trig"])
    frame = _choice(si, "c7_points_frame", ("c7_facet", "inertial_initial"), "c7_facet", "c7_points_frame")
    enabled, form = _velocity(si)
    # the reference's facet option (the engine's counterpart is its run-time facet mode): checked, not kept
    if _choice(si, "facet_contact", FACET_CONTACTS, "bilateral", "facet_contact") == "unilateral" and enabled:
        raise InputError("facet_contact", "'bilateral' with the velocity term on (unilateral facets are quasi-static "
                         "only: set velocity.enabled false)", "unilateral")
    t1, c7 = _facets(si)
    x23, x32, gamma = _initial(si, t1, c7)
    p12 = _pair(si["t1_facet_origin"], "t1_facet_origin")
    p22 = _pair(si["c7_load_point"], "c7_load_point")
    m0 = rot(alpha + gamma)
    o3 = np.array(p12) + rot(alpha) @ np.array([x23, t1.f(x23)]) - m0 @ np.array([x32, c7.f(x32)])

    def to_c7_frame(point: tuple[float, float]) -> tuple[float, float]:
        return tuple(m0.T @ (np.array(point) - o3)) if frame == "inertial_initial" else point

    j = Joint(alpha=alpha, t1_facet_origin=p12, c7_load_point=to_c7_frame(p22), t1_facet=t1, c7_facet=c7,
              element_model=_choice(si, "element_model", ELEMENT_MODELS, "component", "element_model"),
              velocity_enabled=enabled, velocity_form=form, slack=_flag(si, "slack", False, "slack"),
              x23=x23, x32=x32, gamma=gamma, elements=_elements(si["elements"], to_c7_frame))
    for el in j.elements:
        if el.law is None:
            j.law(el)  # validates the constants (rising branch, slack rule)
    for i, (el, model) in enumerate(zip(j.elements, j.element_models, strict=True)):
        if el.law is not None and model != "axial":
            raise InputError("element_model" if el.element_model is None else f"elements[{i}].element_model",
                             "'axial' for an element with a law through failure, the joint's or the element's own "
                             "(the law is one of a ligament's elongation, MODEL.md §18)", model)
    _check_laws_where_tested(joint, j)
    return j


def _check_element_laws(joint: Mapping[str, Any]) -> None:
    """The reference's schema of an element's ``law`` (shared, docs/DESIGN.md §2a) on the file's own numbers and
    units, so the message quotes them: the kind, every field, the regions' joins, the preload it can carry."""
    fu = joint.get("units", units.US)
    names = ("in", "lb") if fu == units.US else ("m", "N")
    elements = joint.get("elements")
    for i, raw in enumerate(elements if isinstance(elements, list) else []):
        if not isinstance(raw, Mapping) or "law" not in raw:
            continue
        where = f"elements[{i}]"
        if "constants" in raw:
            raise InputError(f"{where}.constants", "no Eq 2.1 constants beside a 'law' object (one law per element)",
                             raw["constants"])
        if raw.get("kind") != "tension":
            raise InputError(f"{where}.law", "a law through failure on a tension element only (a ligament)",
                             raw["law"])
        try:
            law = parse_joint_law(raw["law"], f"{where}.law", names)
            check_failure_preload(law, raw.get("initial_force", "static"), f"{where}.initial_force", fu)
        except ReferenceInputError as exc:
            raise from_reference(exc) from None


def _check_laws_where_tested(joint: Mapping[str, Any], j: Joint) -> None:
    """The reference's rule for a law on its tested range (schema, shared: docs/DESIGN.md §2a), on the file's own
    numbers and units so the message quotes them (``joint``: as given; ``j``: parsed, so its elements are sound)."""
    fu = joint.get("units", units.US)
    for i, (raw, el) in enumerate(zip(joint["elements"], j.elements, strict=True)):
        if el.law is not None:
            continue
        tested = raw.get("tested_range") or (LIGAMENT_TESTED_RANGE.get(fu) if el.kind == "tension" else None)
        try:
            check_law_where_tested(raw["constants"], el.kind, tested, f"elements[{i}].constants", el.name, fu)
        except ReferenceInputError as exc:
            raise InputError(exc.field, exc.allowed, exc.got) from None


def _warn_unknown(joint: Mapping[str, Any]) -> None:
    """Unknown keys of every section, warned about as the reference does (its key tables)."""
    warn_unknown_keys(joint, TOP_KEYS, "")
    for section, known in (("velocity", VELOCITY_KEYS), ("initial", INITIAL_KEYS), ("facets", FACET_KEYS)):
        if isinstance(joint.get(section), Mapping):
            warn_unknown_keys(joint[section], known, f"{section}.")
    facets = joint["facets"] if isinstance(joint["facets"], Mapping) else {}
    for side in FACET_KEYS:
        curve = facets.get(side)
        if isinstance(curve, Mapping) and curve.get("type") in CURVE_KEYS:
            warn_unknown_keys(curve, CURVE_KEYS[curve["type"]], f"facets.{side}.")
    for i, e in enumerate(joint["elements"] if isinstance(joint["elements"], list) else []):
        if isinstance(e, Mapping):
            warn_unknown_keys(e, ELEMENT_KEYS, f"elements[{i}].")


def _alpha(si: Mapping[str, Any]) -> float:
    """α [rad] (MODEL.md §2), from ``alpha_rad`` or ``alpha_deg``; within (−90°, 90°) as in the reference."""
    if "alpha_rad" in si:
        alpha = _number(si["alpha_rad"], "alpha_rad")
    elif "alpha_deg" in si:
        alpha = math.radians(_number(si["alpha_deg"], "alpha_deg"))
    else:
        raise InputError("alpha_deg", "the facet angle (alpha_deg or alpha_rad)")
    if not abs(alpha) < math.pi / 2:
        raise InputError("alpha_deg", "a facet angle between -90 and 90 degrees", math.degrees(alpha))
    return alpha


def _velocity(si: Mapping[str, Any]) -> tuple[bool, str]:
    """The ``velocity`` section: (enabled, form); the engine's scheme is the implicit one only."""
    vel = si.get("velocity", {})
    if not isinstance(vel, Mapping):
        raise InputError("velocity", "an object", vel)
    enabled = _flag(vel, "enabled", True, "velocity.enabled")
    form = _choice(vel, "form", VELOCITY_FORMS, DEFAULT_FORM, "velocity.form")
    _choice(vel, "scheme", ("implicit",), "implicit", "velocity.scheme")
    return enabled, form


def _facets(si: Mapping[str, Any]) -> tuple[Curve, Curve]:
    """The ``facets`` section: the T1 and C7 facet curves f1, f2 (eq 2.2, 2.3)."""
    facets = si["facets"]
    if not isinstance(facets, Mapping) or "t1" not in facets or "c7" not in facets:
        raise InputError("facets", "an object with 't1' and 'c7' curves", facets)
    return parse_curve(facets["t1"], "facets.t1"), parse_curve(facets["c7"], "facets.c7")


def _initial(si: Mapping[str, Any], t1: Curve, c7: Curve) -> tuple[float, float, float]:
    """The ``initial`` section: the §5.1 contact (x23, x32, γ), checked against the tangency of eq 2.4."""
    init = si["initial"]
    if not isinstance(init, Mapping):
        raise InputError("initial", "an object {x23, x32, gamma, reference}", init)
    if _choice(init, "reference", ("section_5_1",), "section_5_1", "initial.reference") != "section_5_1":
        raise InputError("initial.reference", "'section_5_1'")
    x23, x32 = _number(init.get("x23"), "initial.x23"), _number(init.get("x32"), "initial.x32")
    gamma = _number(init.get("gamma", 0.0), "initial.gamma")
    tangency = math.atan(t1.f(x23, 1)) - math.atan(c7.f(x32, 1))
    if abs(tangency - gamma) > 1e-9:
        raise InputError("initial", "a contact with parallel tangents (eq 2.4: gamma = atan f1' − atan f2')",
                         {"gamma": gamma, "atan f1' - atan f2'": tangency})
    return x23, x32, gamma


def _elements(elems_in: Any, to_c7_frame) -> tuple[Element, ...]:
    """The ``elements`` list (MODEL.md §11): unique ids, exactly two with a ``static`` initial force."""
    if not isinstance(elems_in, list) or not elems_in:
        raise InputError("elements", "a non-empty list", elems_in)
    elements: list[Element] = []
    for i, e in enumerate(elems_in):
        elements.append(_element(e, f"elements[{i}]", to_c7_frame))
        if elements[-1].id in {el.id for el in elements[:-1]}:
            raise InputError(f"elements[{i}].id", "a positive integer, unique", elements[-1].id)
    if sum(el.initial_force is None for el in elements) != 2:
        raise InputError("elements[].initial_force", "exactly two elements with 'static' (MODEL.md §8)")
    return tuple(elements)


def _element(e: Any, where: str, to_c7_frame) -> Element:
    """One element: kind, attachment points (C7's in the C7 facet frame), A1..A5, initial force, signs, range."""
    if not isinstance(e, Mapping):
        raise InputError(where, "an object", e)
    try:
        eid = int(e["id"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{where}.id", "a positive integer", e.get("id")) from None
    if eid <= 0:
        raise InputError(f"{where}.id", "a positive integer, unique", eid)
    kind = _choice(e, "kind", ("tension", "compression"), "", f"{where}.kind")
    law = None
    if "law" in e:  # checked in the file's units (_check_element_laws); here its SI values
        law = FailureLaw.from_fields({si: e["law"].get(key) for si, key in JOINT_KEYS.items() if key in e["law"]},
                                     f"{where}.law.")
    consts = e.get("constants", [0.0] * 5 if law is not None else None)
    if not isinstance(consts, (list, tuple)) or len(consts) != 5:
        raise InputError(f"{where}.constants", "5 numbers A1..A5 (Eq 2.1)", consts)
    f0 = e.get("initial_force", "static")
    if f0 == "static":
        init_force = None
    elif isinstance(f0, (int, float)) and not isinstance(f0, bool):
        init_force = float(f0)
    else:
        raise InputError(f"{where}.initial_force", "'static' or a preload force", f0)
    signs = e.get("component_signs")
    if signs is not None:
        if not isinstance(signs, (list, tuple)) or len(signs) != 2 or any(s not in (-1, 1) for s in signs):
            raise InputError(f"{where}.component_signs", "two signs, each -1 or 1", signs)
        signs = (int(signs[0]), int(signs[1]))
    tested = e.get("tested_range")
    if tested is not None:
        tested = _pair(tested, f"{where}.tested_range")
        if not tested[0] < tested[1]:
            raise InputError(f"{where}.tested_range", "[lo, hi] with lo < hi", list(tested))
    own = _choice(e, "element_model", ELEMENT_MODELS, "", f"{where}.element_model") if "element_model" in e else None
    return Element(eid, str(e.get("name", f"element_{eid}")), kind, _pair(e.get("t1_point"), f"{where}.t1_point"),
                   to_c7_frame(_pair(e.get("c7_point"), f"{where}.c7_point")), tuple(float(c) for c in consts),
                   init_force, signs, tested, law, own)


@dataclass(frozen=True)
class InitialState:
    """The section 5.1 state (MODEL.md §8), inertial (x2, y2) components, SI.

    Attributes
    ----------
    o3 : ndarray (2,)
        C7 frame origin.
    contact : ndarray (2,)
        Contact point C.
    r : ndarray (n, 2)
        Element vectors R_j = r(2,j) − p(1,j).
    forces : ndarray (n, 2)
        Element forces on C7.
    f8 : float
        Facet force F8 (compression positive).
    reference : ndarray (n, 2)
        Component model: reference vectors I_j.
    signs : ndarray (n, 2)
        Component model: u_j = κ_j σ_j.
    rest_length : ndarray (n,)
        Axial model: L0_j.
    """

    o3: np.ndarray
    contact: np.ndarray
    r: np.ndarray
    forces: np.ndarray
    f8: float
    reference: np.ndarray
    signs: np.ndarray
    rest_length: np.ndarray


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def initial_state(joint: Joint, loads0: tuple[float, float, float], element_model: str | None = None,
                  ) -> InitialState:
    """Section 5.1 initialisation (MODEL.md §8) under the loads of row 0.

    Tension elements carry their preload along their lines, the two ``static``
    elements and the facet force F8 (along the T1 normal) follow from C7's
    equilibrium (a 3×3 linear solve), and the reference vectors are chosen so that
    the law at zero velocity gives exactly these forces.

    Parameters
    ----------
    joint : Joint
    loads0 : (F13, F23, M3)
        Loads of row 0, SI.
    element_model : {"component", "axial"}, optional
        Default ``joint.element_model``; an element that states its own keeps it.
    """
    model = element_model or joint.element_model
    a = rot(joint.alpha)
    c1 = np.array([joint.x23, joint.t1_facet.f(joint.x23)])
    c2 = np.array([joint.x32, joint.c7_facet.f(joint.x32)])
    contact = np.array(joint.t1_facet_origin) + a @ c1
    m0 = rot(joint.alpha + joint.gamma)
    o3 = contact - m0 @ c2
    s1 = joint.t1_facet.f(joint.x23, 1)
    normal = a @ np.array([-s1, 1.0]) / math.hypot(1.0, s1)
    p1 = np.array([e.t1_point for e in joint.elements])
    p2 = o3 + np.array([m0 @ np.array(e.c7_point) for e in joint.elements])
    r = p2 - p1
    lengths = np.linalg.norm(r, axis=1)
    unit = r / lengths[:, None]
    r22 = o3 + m0 @ np.array(joint.c7_load_point)
    f13, f23, m3 = loads0
    forces = np.zeros_like(r)
    static = [i for i, e in enumerate(joint.elements) if e.initial_force is None]
    for i, e in enumerate(joint.elements):
        if e.initial_force is not None:
            forces[i] = -e.kappa * e.initial_force * unit[i]
    # unknown magnitudes of the two static elements (along kappa-natural sense) and F8
    cols = [-joint.elements[i].kappa * unit[i] for i in static] + [normal]
    arms = [p2[i] - r22 for i in static] + [contact - r22]
    mat = np.array([[c[0] for c in cols], [c[1] for c in cols],
                    [_cross(arm, c) for arm, c in zip(arms, cols, strict=True)]])
    known = forces.sum(axis=0) + np.array([f13, f23])
    known_m = m3 + sum(_cross(p2[i] - r22, forces[i]) for i in range(len(forces)))
    mags = np.linalg.solve(mat, -np.array([known[0], known[1], known_m]))
    for k, i in enumerate(static):
        forces[i] = mags[k] * cols[k]
    f8 = float(mags[2])
    n = len(joint.elements)
    signs = np.zeros((n, 2))
    reference = np.zeros((n, 2))
    rest = np.zeros(n)
    for i, e in enumerate(joint.elements):
        law = joint.law(e, form="off") if e.law is None else None
        sigma = np.array(e.signs) if e.signs else np.sign(r[i])
        if np.any(sigma == 0):
            raise InputError(f"elements[{e.name}]", "an element vector with non-zero components "
                             "(or component_signs)", r[i].tolist())
        u = e.kappa * sigma
        signs[i] = u
        if e.law is not None:  # axial only (parse_joint): the intact envelope carries the preload
            x0 = e.law.invert_intact(-e.kappa * float(forces[i] @ unit[i]))
            rest[i] = lengths[i] - e.kappa * x0
            reference[i] = r[i] * rest[i] / lengths[i]
        elif (e.element_model or model) == "component":
            p = -u * forces[i]
            x0 = np.array([float(law.invert_static(p[0])), float(law.invert_static(p[1]))])
            reference[i] = r[i] - u * x0
        else:
            mag = -e.kappa * float(forces[i] @ unit[i])
            x0 = float(law.invert_static(mag))
            rest[i] = lengths[i] - e.kappa * x0
            reference[i] = r[i] * rest[i] / lengths[i]
    return InitialState(o3, contact, r, forces, f8, reference, signs, rest)
