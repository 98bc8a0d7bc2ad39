"""The joint description (MODEL.md §11, schema ``eddy-c7t1-joint/1``), validated.

:func:`parse_joint` turns the JSON object into an immutable :class:`Joint`; every
problem is an :class:`~.errors.InputError` naming the field and what it may hold.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..formats.fields import finite_number, point, warn_unknown_keys
from ..formats.io import load_description
from ..law.law import VELOCITY_FORMS, rising_branch
from ..law.ligament_law import LigamentLaw, parse_joint_law
from .curves import CircleArc, FacetRangeError, Polynomial, parse_curve
from .inertial import Inertial, parse_inertial

SCHEMA = "eddy-c7t1-joint/1"
ELEMENT_MODELS = ("component", "axial")
TRIGS = ("exact", "small_angle")
SCHEMES = ("implicit", "lagged")
REFERENCE_MODES = ("section_5_1", "explicit")
#: The facet constraint: the paper's bilateral one (eqs 2.2-2.4, F8 may pull) or one-sided contact
#: (contact lost where F8 would turn negative, regained where the facets would overlap; :mod:`.unilateral`).
FACET_CONTACTS = ("bilateral", "unilateral")
KINDS = ("tension", "compression")

#: The keys of each object of the schema; any other key is ignored with an UnknownKeyWarning.
TOP_KEYS = ("schema", "units", "alpha_deg", "alpha_rad", "t1_facet_origin", "c7_load_point", "c7_points_frame",
            "facets", "facet_contact", "element_model", "trig", "velocity", "slack", "initial", "elements", "inertial")
#: Free-form keys that describe the file and are ignored silently.
ELEMENT_KEYS = ("id", "name", "kind", "t1_point", "c7_point", "constants", "initial_force", "component_signs",
                "reference", "tested_range", "law", "element_model")
VELOCITY_KEYS = ("enabled", "scheme", "form")
INITIAL_KEYS = ("x23", "x32", "gamma", "reference")
FACET_KEYS = ("t1", "c7")
CURVE_KEYS = {"polynomial": ("type", "coeffs"), "circle": ("type", "center", "radius", "branch")}

#: Tested deflection range of the Table 4.1 ligament constants (MODEL.md §5c), per unit system.
#: (0.05 in = 1.27 mm; the reference keeps no unit conversion — elements may state their own.)
LIGAMENT_TESTED_RANGE = {"lb-in-s": (0.0, 0.05), "N-m-s": (0.0, 1.27e-3)}


@dataclass(frozen=True)
class Element:
    """One deformable element j (disc point load or ligament group).

    Attributes
    ----------
    t1_point : (float, float)
        Point (1, j) in (x2, y2).
    c7_point : (float, float)
        Point (2, j) in the C7 frame (x32, y32).
    constants : tuple of 5 float
        A1..A5 of Eq 2.1.
    kappa : int
        +1 for tension elements (deflection = elongation), −1 for compression.
    initial_force : "static" or float or None
        Section 5.1 role: one of the two unknown static forces, or a preload.
    component_signs : (int, int) or None
        Override of sigma = sign(R_j at the initial state) (component model).
    reference : object or None
        Explicit reference (``"zero_deflection"``, ``{"I": ..}``, ``{"d0": ..}``, ``{"L0": ..}``).
    tested_range : (float, float) or None
        Deflections the constants were fitted on; None: the rising branch only.
    law : LigamentLaw or None
        The element's law through failure (MODEL.md §18; ``"law"`` in the file), or None: Eq 2.1 with
        ``constants``. An element with a law has no Eq 2.1 constants (``constants`` all zero, unused).
    element_model : {"component", "axial"} or None
        The element's own element model (MODEL.md §5a, §5b; ``"element_model"`` in the file), or None: the joint's.
    """

    id: int
    name: str
    kind: str
    t1_point: tuple[float, float]
    c7_point: tuple[float, float]
    constants: tuple[float, ...]
    initial_force: object
    component_signs: tuple[int, int] | None
    reference: object
    tested_range: tuple[float, float] | None
    law: LigamentLaw | None = None
    element_model: str | None = None

    @property
    def kappa(self) -> int:
        return 1 if self.kind == "tension" else -1


@dataclass(frozen=True)
class Joint:
    """A validated C7–T1 joint (MODEL.md §1–§5, §11). Angles in radians."""

    units: str
    alpha: float
    t1_facet_origin: tuple[float, float]
    c7_load_point: tuple[float, float]
    t1_facet: Polynomial | CircleArc
    c7_facet: Polynomial | CircleArc
    element_model: str
    trig: str
    velocity_enabled: bool
    velocity_scheme: str
    velocity_form: str
    slack: bool
    x23_0: float
    x32_0: float
    gamma_0: float
    reference_mode: str
    elements: tuple[Element, ...]
    inertial: Inertial | None = None
    """C7's mass properties (MODEL.md §11.1); None: massless (quasi-static only)."""
    facet_contact: str = "bilateral"

    @property
    def law_form(self) -> str:
        """The velocity form in force: ``"off"`` when the velocity term is disabled."""
        return self.velocity_form if self.velocity_enabled else "off"

    @property
    def element_models(self) -> tuple[str, ...]:
        """Every element's element model: its own where it states one, else the joint's (MODEL.md §5, §11)."""
        return tuple(e.element_model or self.element_model for e in self.elements)

    def with_options(self, **changes) -> Joint:
        """A copy with physics options replaced (the CLI's overrides), validated.

        Keys: ``element_model``, ``trig``, ``velocity_enabled``, ``velocity_scheme``,
        ``velocity_form``, ``slack``, ``facet_contact``.
        """
        allowed = {"element_model": ELEMENT_MODELS, "trig": TRIGS, "velocity_scheme": SCHEMES,
                   "velocity_form": VELOCITY_FORMS, "facet_contact": FACET_CONTACTS}
        for key, value in changes.items():
            if key in allowed and value not in allowed[key]:
                raise InputError(key, f"one of {allowed[key]}", value)
            if key not in allowed and key not in ("velocity_enabled", "slack"):
                raise InputError(key, "a physics option of the joint", value)
        return dataclasses.replace(self, **changes)






def _choice(obj: dict, key: str, options, default, field: str | None = None):
    value = obj.get(key, default)
    if value not in options:
        raise InputError(field or key, f"one of {tuple(options)}", value)
    return value


def _bool(obj: dict, key: str, default: bool, field: str) -> bool:
    value = obj.get(key, default)
    if not isinstance(value, bool):
        raise InputError(field, "true or false", value)
    return value


def _element(spec, i: int, units: str, reference_mode: str) -> Element:
    f = f"elements[{i}]"
    if not isinstance(spec, dict):
        raise InputError(f, "an object describing one element", spec)
    warn_unknown_keys(spec, ELEMENT_KEYS, f"{f}.")
    eid = spec.get("id")
    if isinstance(eid, bool) or not isinstance(eid, int):
        raise InputError(f"{f}.id", "an integer element id", eid)
    name = spec.get("name", f"element_{eid}")
    if not isinstance(name, str) or not name:
        raise InputError(f"{f}.name", "a non-empty string", name)
    kind = _choice(spec, "kind", KINDS, None, f"{f}.kind")
    model = _choice(spec, "element_model", ELEMENT_MODELS, None, f"{f}.element_model") if "element_model" in spec \
        else None
    law = _element_law(spec, f, kind, units)
    if law is None:
        constants = spec.get("constants")
        if not isinstance(constants, list) or len(constants) != 5:
            raise InputError(f"{f}.constants", "a list of five numbers [A1, A2, A3, A4, A5]", constants)
        constants = tuple(finite_number(c, f"{f}.constants[{k}]") for k, c in enumerate(constants))
    else:
        constants = (0.0,) * 5
    initial_force = spec.get("initial_force")
    if reference_mode == "section_5_1" or initial_force is not None:
        if initial_force != "static":
            initial_force = finite_number(initial_force, f"{f}.initial_force")
            if initial_force < 0.0:
                raise InputError(f"{f}.initial_force", "'static' or a preload >= 0", initial_force)
        if law is not None:
            check_failure_preload(law, initial_force, f"{f}.initial_force", units)
    signs = spec.get("component_signs")
    if signs is not None:
        if not isinstance(signs, list) or len(signs) != 2 or any(s not in (-1, 1) for s in signs):
            raise InputError(f"{f}.component_signs", "a list of two signs, each -1 or 1", signs)
        signs = (int(signs[0]), int(signs[1]))
    reference = spec.get("reference")
    if reference_mode == "explicit":
        reference = _explicit_reference(reference, f"{f}.reference")
    tested = spec.get("tested_range")
    if tested is not None:
        tested = point(tested, f"{f}.tested_range")
        if not tested[0] < tested[1]:
            raise InputError(f"{f}.tested_range", "[lo, hi] with lo < hi", list(tested))
    elif kind == "tension" and law is None:
        tested = LIGAMENT_TESTED_RANGE.get(units)
    if law is None:
        check_law_where_tested(constants, kind, tested, f"{f}.constants", name, units)
    return Element(eid, name, kind, point(spec.get("t1_point"), f"{f}.t1_point"),
                   point(spec.get("c7_point"), f"{f}.c7_point"), constants, initial_force, signs,
                   reference, tested, law, model)


def _element_law(spec: dict, f: str, kind: str, units: str) -> LigamentLaw | None:
    """The element's ``law`` (MODEL.md §11, §18), or None (Eq 2.1 by its ``constants``); a law replaces the
    constants, on a tension element only."""
    if "law" not in spec:
        return None
    if "constants" in spec:
        raise InputError(f"{f}.constants", "no Eq 2.1 constants beside a 'law' object (one law per element)",
                         spec["constants"])
    if kind != "tension":
        raise InputError(f"{f}.law", "a law through failure on a tension element only (a ligament)", spec["law"])
    return parse_joint_law(spec["law"], f"{f}.law", _unit_names(units))


def check_failure_preload(law: LigamentLaw, preload, field: str, units: str) -> None:
    """Refuse an initial force that a law through failure cannot carry before it fails: ``"static"`` (section
    5.1's unknown forces are Eq 2.1 elements') or a preload outside ``[0, F_f)``, in the file's units."""
    force = _unit_names(units)[1]
    if preload == "static" or not 0.0 <= preload < law.failure_force:
        raise InputError(field, f"a preload >= 0 and below the law's failure force {law.failure_force:.6g} {force} "
                         "(an element with a law through failure is never one of section 5.1's two 'static' "
                         "elements)", preload)


def _unit_names(units: str) -> tuple[str, str]:
    """The length and force units of a unit system, as the messages write them."""
    return ("in", "lb") if units == "lb-in-s" else ("m", "N")


def _span(lo: float, hi: float, unit: str) -> str:
    if math.isinf(hi):
        return f"from {lo:.4g} {unit} on"
    if math.isinf(lo):
        return f"up to {hi:.4g} {unit}"
    return f"{lo:.4g} ... {hi:.4g} {unit}"


def check_law_where_tested(constants, kind: str, tested, field: str, name: str, units: str) -> None:
    """Refuse a law that cannot be what its element is where it was tested (the schema's rule; the engine's parser
    applies the same one, docs/DESIGN.md §2a).

    On the tested range ``tested`` = [lo, hi] (the element's ``tested_range``, a ligament's default the paper's
    Appendix C 0–0.05 in: :data:`LIGAMENT_TESTED_RANGE`; none for a disc that states none), in the file's units:

    * a tension element's elastic force ``P(x, 0) = A1 + A2 x + A3 x² + A4 x³`` (Eq 2.1) must be positive somewhere:
      a law that pushes or is slack on all of it (every constant's sign flipped) is no ligament;
    * the law's rising branch (:func:`~.law.rising_branch`; none at all is refused there) must reach into it.

    Raises
    ------
    InputError
        Naming the field (``elements[k].constants``), the element, the range and the law's values, in the file's
        units; ``got`` is the constants as written.
    """
    if tested is None:
        return
    length, force = _unit_names(units)
    lo, hi = float(tested[0]), float(tested[1])
    a1, a2, a3, a4 = (float(c) for c in constants[:4])
    critical = np.roots([3.0 * a4, 2.0 * a3, a2]).real  # a complex pair's real part is one more sample: harmless
    inside = [float(r) for r in critical if lo < r < hi]
    values = [((a4 * x + a3) * x + a2) * x + a1 for x in (lo, hi, *inside)]
    if kind == "tension" and max(values) <= 0.0:
        raise InputError(field, f"a tension law that pulls (P(x, 0) > 0) somewhere on its tested range "
                         f"{_span(lo, hi, length)}: {name}'s P(x, 0) is {min(values):.4g} ... {max(values):.4g} "
                         f"{force} there (it pushes when stretched: constants of the wrong sign?)", list(constants))
    branch = rising_branch(constants, field)
    if branch.hi <= lo or branch.lo >= hi:
        raise InputError(field, f"a law that rises somewhere on its tested range {_span(lo, hi, length)}: {name}'s "
                         f"rising branch is {_span(branch.lo, branch.hi, length)}", list(constants))


def _explicit_reference(ref, field: str):
    if ref == "zero_deflection":
        return ref
    if isinstance(ref, dict) and len(ref) == 1:
        (key, value), = ref.items()
        if key in ("I", "d0"):
            return {key: point(value, f"{field}.{key}")}
        if key == "L0":
            length = finite_number(value, f"{field}.L0")
            if length <= 0.0:
                raise InputError(f"{field}.L0", "a reference length > 0", length)
            return {key: length}
    raise InputError(field, "'zero_deflection', {\"I\": [x, y]}, {\"d0\": [x, y]} or {\"L0\": length}", ref)


def frame_matrix(alpha: float, gamma, trig: str):
    """``M(gamma)``: C7-frame components to inertial (MODEL.md §3; App. A for small angle)."""
    if trig == "exact":
        c, s = np.cos(alpha + gamma), np.sin(alpha + gamma)
        return np.array([[c, -s], [s, c]])
    q1 = math.sin(alpha) + gamma * math.cos(alpha)
    q2 = math.cos(alpha) - gamma * math.sin(alpha)
    return np.array([[q2, -q1], [q1, q2]])


def tangency_residual(trig: str, gamma, s1, s2):
    """Eq 2.4 / 2.16: exact ``gamma − atan f1' + atan f2'``, or ``gamma(1 + f1' f2') − (f1' − f2')``."""
    if trig == "exact":
        return gamma - np.arctan(s1) + np.arctan(s2)
    return gamma * (1.0 + s1 * s2) - (s1 - s2)


def parse_joint(obj) -> Joint:
    """Validate a joint-JSON object (MODEL.md §11) and build a :class:`Joint`.

    Raises
    ------
    InputError
        For the first problem found, naming the field.
    """
    if not isinstance(obj, dict):
        raise InputError("(top level)", "a JSON object", type(obj).__name__)
    if obj.get("schema") != SCHEMA:
        raise InputError("schema", f"'{SCHEMA}'", obj.get("schema"))
    warn_unknown_keys(obj, TOP_KEYS, "")
    units = obj.get("units")
    if not isinstance(units, str) or not units:
        raise InputError("units", "a unit-system string such as 'lb-in-s' or 'N-m-s'", units)
    if ("alpha_deg" in obj) == ("alpha_rad" in obj):
        raise InputError("alpha_deg", "exactly one of 'alpha_deg' and 'alpha_rad'", obj.get("alpha_deg"))
    if "alpha_deg" in obj:
        alpha = math.radians(finite_number(obj["alpha_deg"], "alpha_deg"))
    else:
        alpha = finite_number(obj["alpha_rad"], "alpha_rad")
    if abs(alpha) >= math.pi / 2:
        raise InputError("alpha_deg", "a facet angle between -90 and 90 degrees", math.degrees(alpha))
    p12 = point(obj.get("t1_facet_origin"), "t1_facet_origin")
    p22 = point(obj.get("c7_load_point"), "c7_load_point")
    c7_frame = _choice(obj, "c7_points_frame", ("c7_facet", "inertial_initial"), "c7_facet")
    facets = obj.get("facets")
    if not isinstance(facets, dict):
        raise InputError("facets", "an object with 't1' and 'c7' curves", facets)
    warn_unknown_keys(facets, FACET_KEYS, "facets.")
    t1_facet = parse_curve(facets.get("t1"), "facets.t1")
    c7_facet = parse_curve(facets.get("c7"), "facets.c7")
    for side in FACET_KEYS:
        warn_unknown_keys(facets[side], CURVE_KEYS[facets[side]["type"]], f"facets.{side}.")
    element_model = _choice(obj, "element_model", ELEMENT_MODELS, "component")
    trig = _choice(obj, "trig", TRIGS, "exact")
    velocity = obj.get("velocity", {})
    if not isinstance(velocity, dict):
        raise InputError("velocity", "an object {enabled, scheme, form}", velocity)
    warn_unknown_keys(velocity, VELOCITY_KEYS, "velocity.")
    enabled = _bool(velocity, "enabled", True, "velocity.enabled")
    scheme = _choice(velocity, "scheme", SCHEMES, "implicit", "velocity.scheme")
    form = _choice(velocity, "form", VELOCITY_FORMS, "dissipative", "velocity.form")
    slack = _bool(obj, "slack", False, "slack")
    facet_contact = _choice(obj, "facet_contact", FACET_CONTACTS, "bilateral")
    if facet_contact == "unilateral" and enabled:
        raise InputError("facet_contact", "'bilateral' with the velocity term on (unilateral facets are quasi-static "
                         "only: set velocity.enabled false)", facet_contact)
    initial = obj.get("initial")
    if not isinstance(initial, dict):
        raise InputError("initial", "an object {x23, x32, gamma, reference}", initial)
    warn_unknown_keys(initial, INITIAL_KEYS, "initial.")
    x23 = finite_number(initial.get("x23"), "initial.x23")
    x32 = finite_number(initial.get("x32"), "initial.x32")
    gamma = finite_number(initial.get("gamma", 0.0), "initial.gamma")
    reference_mode = _choice(initial, "reference", REFERENCE_MODES, "section_5_1", "initial.reference")
    elements = obj.get("elements")
    if not isinstance(elements, list) or not elements:
        raise InputError("elements", "a non-empty list of elements", elements)
    elements = [_element(e, i, units, reference_mode) for i, e in enumerate(elements)]
    for k, e in enumerate(elements):
        if e.law is not None and (e.element_model or element_model) != "axial":
            raise InputError("element_model" if e.element_model is None else f"elements[{k}].element_model",
                             "'axial' for an element with a law through failure, the joint's or the element's own "
                             "(the law is one of a ligament's elongation, MODEL.md §18)",
                             e.element_model or element_model)
    ids = [e.id for e in elements]
    if len(set(ids)) != len(ids):
        raise InputError("elements[].id", "unique element ids", ids)
    if reference_mode == "section_5_1":
        n_static = sum(e.initial_force == "static" for e in elements)
        if n_static != 2:
            raise InputError("elements[].initial_force",
                             "exactly two elements with initial_force 'static' (section 5.1)", n_static)
    try:
        s1 = t1_facet.derivatives(x23)
        s2 = c7_facet.derivatives(x32)
    except FacetRangeError as exc:
        raise InputError("initial.x23", f"an initial contact on both facet curves ({exc})", x23) from None
    mismatch = tangency_residual(trig, gamma, s1[1], s2[1])
    if abs(mismatch) > 1e-9:
        hint = _tangent_hint(c7_facet, trig, gamma, s1[1], x32)
        raise InputError("initial", "an initial contact that satisfies the tangency constraint (eq 2.4) "
                         f"to 1e-9 rad; the residual is {float(mismatch):.3e}{hint}",
                         {"x23": x23, "x32": x32, "gamma": gamma})
    inertial = obj.get("inertial")
    com = None
    if isinstance(inertial, dict) and "com" in inertial:
        com = point(inertial["com"], "inertial.com")
    if c7_frame == "inertial_initial":
        elements, (p22, com) = _to_c7_frame(elements, (p22, com), alpha, trig, p12, (x23, s1[0]), (x32, s2[0]),
                                            gamma)
    if inertial is not None:
        c7_points = np.array([*(e.c7_point for e in elements), p22, (x32, s2[0])])
        spec = {**inertial, "com": list(com)} if com is not None else inertial
        inertial = parse_inertial(spec, units, c7_points)
    return Joint(units, alpha, p12, p22, t1_facet, c7_facet, element_model, trig, enabled, scheme, form,
                 slack, x23, x32, gamma, reference_mode, tuple(elements), inertial, facet_contact)


def _tangent_hint(c7_facet, trig: str, gamma: float, slope1: float, x32: float) -> str:
    """A suggestion for ``initial.x32``: the C7 facet point nearest ``x32`` tangent to the T1 facet."""

    def residual(x):
        return tangency_residual(trig, gamma, slope1, c7_facet.derivatives(x)[1])

    try:
        x = x32
        for _ in range(50):
            _, s2, k2 = c7_facet.derivatives(x)
            slope = k2 / (1.0 + s2 * s2) if trig == "exact" else k2 * (1.0 + gamma * slope1)
            if slope == 0.0:
                return ""
            x -= residual(x) / slope
        if abs(residual(x)) > 1e-12:
            return ""
    except (FacetRangeError, ArithmeticError, ValueError):
        return ""
    return f" (with x23 and gamma as given, x32 = {float(x)!r} satisfies it)"


def _to_c7_frame(elements, points, alpha, trig, p12, c1, c2, gamma):
    """Re-express C7 points given in (x2, y2) at the initial state in the C7 frame: the elements' and
    ``points`` (each a point or None)."""
    a = frame_matrix(alpha, 0.0, "exact")
    m = frame_matrix(alpha, gamma, trig)
    o3 = np.asarray(p12) + a @ np.asarray(c1) - m @ np.asarray(c2)

    def local(p):
        return tuple(float(v) for v in np.linalg.solve(m, np.asarray(p) - o3))

    return ([dataclasses.replace(e, c7_point=local(e.c7_point)) for e in elements],
            [None if p is None else local(p) for p in points])


def load_joint(source) -> Joint:
    """A validated :class:`Joint` from a JSON file path or an already-parsed object.

    Raises
    ------
    InputError
        Naming the file, the field and what is allowed.
    """
    return load_description(source, parse_joint, "joint JSON")
