"""Unit conversion between the paper's lb–in–s system and SI (N–m–s).

This module is the one place in mjjoint where unit factors live (MODEL.md §10).
The factors are exact by definition:

* 1 lbf = 4.4482216152605 N (international avoirdupois pound × standard gravity);
* 1 in  = 0.0254 m;
* time is in seconds in both systems.

A quantity whose dimension is ``force**f · length**l · time**t`` converts from
lb-in-s to SI by the factor ``LBF_TO_N**f · IN_TO_M**l`` (:func:`factor`).

Eq 2.1, ``P = A1 + A2 x + A3 x² + A4 x³ + c(x) ẋ``, gives the dimensions of its
constants (MODEL.md §10):

====== =================== ==================================
const  lb-in-s units        SI factor
====== =================== ==================================
A1     lb                   4.4482216152605
A2     lb/in                175.1268 ...
A3     lb/in²               6894.757 ...
A4     lb/in³               271447.1 ...
A5     lb·s/in² (x·ẋ forms) 6894.757 ...
A5     lb·s/in (``xdot``)   175.1268 ...
====== =================== ==================================

A polynomial facet curve ``y = Σ a_i x^(i−1)`` (i = 1, 2, ...) has
``a_i`` in length^(2−i), so ``a_i`` scales by ``0.0254**(2−i)`` going to SI.

Examples
--------
>>> round(moment(1.0, "lb-in-s", "N-m-s"), 10)
0.112984829
>>> law_constants([1, 1, 1, 1, 1], form="xdot", from_units="lb-in-s", to_units="lb-in-s")
(1.0, 1.0, 1.0, 1.0, 1.0)
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjjoint.errors import InputError

__all__ = [
    "IN_TO_M",
    "LBF_TO_N",
    "MOMENT_TO_SI",
    "SI",
    "STANDARD_GRAVITY",
    "UNIT_SYSTEMS",
    "US",
    "Reading",
    "chain_dict",
    "check_units",
    "facet_coeffs",
    "factor",
    "force",
    "joint_dict",
    "law_constant_factors",
    "law_constant_units",
    "law_constants",
    "length",
    "loads",
    "moment",
    "read_in",
    "stiffness",
    "unit_names",
    "velocity",
]

LBF_TO_N: float = 4.4482216152605
"""Newtons per pound-force (exact)."""
IN_TO_M: float = 0.0254
"""Metres per inch (exact)."""
MOMENT_TO_SI: float = LBF_TO_N * IN_TO_M
"""N·m per in·lb (0.1129848290276167)."""
STANDARD_GRAVITY: float = 9.80665
"""Standard gravity g [m/s²] (exact, by definition): the gravity of the head–neck scenes and the unit g of pulse
files and of the impact outputs (the reference keeps its own)."""

US = "lb-in-s"
"""The paper's unit system: pound-force, inch, second."""
SI = "N-m-s"
"""SI: newton, metre, second."""
UNIT_SYSTEMS: tuple[str, str] = (US, SI)

# Velocity forms whose A5 multiplies x·ẋ (A5 in force·time/length²); the ``xdot``
# form's A5 multiplies ẋ alone (force·time/length).  ``off`` keeps the x·ẋ
# dimension: the constants were fitted with that reading (MODEL.md §5, E1).
_X_XDOT_FORMS = ("dissipative", "x_xdot", "off")
_XDOT_FORMS = ("xdot",)
_FORMS = _X_XDOT_FORMS + _XDOT_FORMS


def check_units(units: object, field: str = "units") -> str:
    """Return ``units`` if it names a known unit system, else raise.

    Parameters
    ----------
    units : object
        ``"lb-in-s"`` or ``"N-m-s"``.
    field : str
        Name of the field, for the error message.

    Raises
    ------
    InputError
        If ``units`` is not one of :data:`UNIT_SYSTEMS`.
    """
    if not isinstance(units, str) or units not in UNIT_SYSTEMS:
        raise InputError(field, f"one of {UNIT_SYSTEMS}", units)
    return units


@dataclass(frozen=True)
class Reading:
    """How the numbers of one input file are read (:func:`read_in`).

    Attributes
    ----------
    units : str
        The unit system the file's numbers are in: the one it states, else the default.
    to_units : str
        The unit system they are used in (converted to, where it differs).
    stated : bool
        Whether the file stated its units.
    notice : str or None
        The line to tell the user (a conversion, or the default taken), None where the
        file states the units it is used in.
    """

    units: str
    to_units: str
    stated: bool
    notice: str | None

    @property
    def converts(self) -> bool:
        """Whether the numbers are converted (stated units other than those they are used in)."""
        return self.units != self.to_units


def read_in(stated: object, to_units: str, *, source: str, field: str = "# units",
            used_by: str = "the model it is used with") -> Reading:
    """The one units rule of every mjjoint command, for every input file (MODEL.md §11).

    * A file that **states** its units (a loads or records CSV's comment line ``# units: lb-in-s``
      or ``# units: N-m-s``; a sweep description's ``units`` key) is read in them, and its
      numbers are converted to the units of what they are used with (``to_units``: a scene's
      SI, a joint file's or a chain description's ``units``). A notice says so.
    * A file that states **no** units is read in ``to_units``, the units of what it is used
      with, and a notice says that this default was taken (state the units to silence it).

    Parameters
    ----------
    stated : str or None
        The units the file states (None: none stated).
    to_units : str
        Unit system of what the file's numbers are used with.
    source : str
        The file, for the notice and errors.
    field : str
        Where a file states its units (for the error on an unknown system).
    used_by : str
        What the numbers are used with, for the notice (``"the scene's"``, ``"the joint file's"``).

    Returns
    -------
    Reading

    Raises
    ------
    InputError
        Naming the file and ``field`` if the stated units differ from ``to_units`` and either is not
        one of :data:`UNIT_SYSTEMS` (a file in the units it is used in needs no conversion, whatever they are).

    Examples
    --------
    >>> read_in("lb-in-s", SI, source="ramp.csv").notice
    'ramp.csv: converted from lb-in-s (stated) to N-m-s (the model it is used with)'
    >>> print(read_in(None, SI, source="mine.csv", used_by="the scene").notice)  # doctest: +ELLIPSIS
    mine.csv: states no units, read in N-m-s (the scene); to state them: a line '# units: lb-in-s' or ...
    >>> read_in(None, US, source="mine.csv", used_by="the joint file's units").units
    'lb-in-s'
    """
    if stated is None:
        how = (f"a line '{field}: {US}' or '{field}: {SI}'" if field.startswith("#") else
               f"{field} = '{US}' or '{SI}'")
        return Reading(to_units, to_units, False,
                       f"{source}: states no units, read in {to_units} ({used_by}); to state them: {how}")
    units = stated.strip() if isinstance(stated, str) else stated
    if units != to_units:  # a conversion: both must be systems this module knows
        if not isinstance(units, str) or units not in UNIT_SYSTEMS:
            raise InputError(field, f"one of {UNIT_SYSTEMS}", stated, source)
        check_units(to_units, "to_units")
    notice = None if units == to_units else f"{source}: converted from {units} (stated) to {to_units} ({used_by})"
    return Reading(units, to_units, True, notice)


def factor(force_exp: int, length_exp: int, from_units: str, to_units: str) -> float:
    """Conversion factor of a quantity of dimension ``force**force_exp · length**length_exp``.

    Time needs no factor (seconds in both systems).

    Parameters
    ----------
    force_exp, length_exp : int
        Powers of force and length in the quantity's dimension.
    from_units, to_units : str
        Unit systems, each ``"lb-in-s"`` or ``"N-m-s"``.

    Returns
    -------
    float
        Multiply a value in ``from_units`` by this to get it in ``to_units``.
    """
    check_units(from_units, "from_units")
    check_units(to_units, "to_units")
    if from_units == to_units:
        return 1.0
    to_si = LBF_TO_N**force_exp * IN_TO_M**length_exp
    return to_si if to_units == SI else 1.0 / to_si


def _scale(value: Any, f: float) -> Any:
    """``value · f`` for a float, a sequence or an array (float64 result)."""
    if f == 1.0:
        return _as_float(value)
    if isinstance(value, np.ndarray):
        return np.asarray(value, dtype=float) * f
    if isinstance(value, Sequence) and not isinstance(value, str):
        return [_scale(v, f) for v in value]
    return float(value) * f


def _as_float(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return np.asarray(value, dtype=float).copy()
    if isinstance(value, Sequence) and not isinstance(value, str):
        return [_as_float(v) for v in value]
    return float(value)


def length(value: Any, from_units: str, to_units: str) -> Any:
    """Convert a length (in ↔ m); scalars, sequences or arrays."""
    return _scale(value, factor(0, 1, from_units, to_units))


def velocity(value: Any, from_units: str, to_units: str) -> Any:
    """Convert a velocity (in/s ↔ m/s)."""
    return _scale(value, factor(0, 1, from_units, to_units))


def force(value: Any, from_units: str, to_units: str) -> Any:
    """Convert a force (lb ↔ N)."""
    return _scale(value, factor(1, 0, from_units, to_units))


def moment(value: Any, from_units: str, to_units: str) -> Any:
    """Convert a moment (in·lb ↔ N·m)."""
    return _scale(value, factor(1, 1, from_units, to_units))


def mass(value: Any, from_units: str, to_units: str) -> Any:
    """Convert a mass (force·time²/length: kg ↔ lb·s²/in)."""
    return _scale(value, factor(1, -1, from_units, to_units))


def inertia(value: Any, from_units: str, to_units: str) -> Any:
    """Convert a moment of inertia (force·length·time²: kg·m² ↔ lb·s²·in)."""
    return _scale(value, factor(1, 1, from_units, to_units))


def stiffness(value: Any, from_units: str, to_units: str) -> Any:
    """Convert a translational stiffness (lb/in ↔ N/m)."""
    return _scale(value, factor(1, -1, from_units, to_units))


def law_constant_factors(form: str, from_units: str, to_units: str) -> tuple[float, ...]:
    """Factors for the five Eq 2.1 constants A1..A5.

    Parameters
    ----------
    form : str
        Velocity form: ``"dissipative"``, ``"x_xdot"`` or ``"off"`` (A5 multiplies
        x·ẋ: force·time/length²) or ``"xdot"`` (A5 multiplies ẋ: force·time/length).
    from_units, to_units : str
        Unit systems.

    Returns
    -------
    tuple of 5 floats
        ``A_k(to) = A_k(from) · factors[k-1]``.
    """
    return tuple(factor(1, e, from_units, to_units) for e in _law_length_exponents(form))


#: The names of force and length in each unit system (time is in seconds in both).
_UNIT_NAMES = {US: ("lb", "in"), SI: ("N", "m")}


def unit_names(units: str) -> tuple[str, str]:
    """The names of force and length in ``units`` (time is in seconds in both systems).

    Examples
    --------
    >>> unit_names("N-m-s")
    ('N', 'm')
    """
    return _UNIT_NAMES[check_units(units)]


def law_constant_units(form: str, units: str) -> tuple[str, str, str, str, str]:
    """The units of the five Eq 2.1 constants A1..A5 in ``units`` (MODEL.md §10, the table above).

    Parameters
    ----------
    form : str
        Velocity form, which fixes the dimension of A5 (see :func:`law_constant_factors`).
    units : str
        Unit system.

    Examples
    --------
    >>> law_constant_units("dissipative", "lb-in-s")
    ('lb', 'lb/in', 'lb/in²', 'lb/in³', 'lb·s/in²')
    >>> law_constant_units("xdot", "N-m-s")[4]
    'N·s/m'
    """
    force_name, length_name = unit_names(units)
    powers = {1: "", 2: "²", 3: "³"}
    per = [f"/{length_name}{powers[-e]}" if e else "" for e in _law_length_exponents(form)]
    return tuple(f"{force_name}{'·s' if k == 4 else ''}{p}" for k, p in enumerate(per))  # type: ignore[return-value]


def _law_length_exponents(form: str) -> tuple[int, int, int, int, int]:
    """The powers of length in the dimensions of A1..A5 (each is force · length^e; A5 also · time)."""
    if form not in _FORMS:
        raise InputError("form", f"one of {_FORMS}", form)
    return 0, -1, -2, -3, -1 if form in _XDOT_FORMS else -2


def law_constants(constants: Sequence[float], *, form: str, from_units: str,
                  to_units: str) -> tuple[float, float, float, float, float]:
    """Convert the five Eq 2.1 constants A1..A5 between unit systems.

    Parameters
    ----------
    constants : sequence of 5 floats
        A1..A5 in ``from_units``.
    form : str
        Velocity form, which fixes the dimension of A5 (see :func:`law_constant_factors`).
    from_units, to_units : str
        Unit systems.

    Returns
    -------
    tuple of 5 floats
        A1..A5 in ``to_units``.

    Examples
    --------
    >>> [round(c, 4) for c in law_constants([0, 0, 0, 0, 262.0], form="x_xdot",
    ...                                     from_units="lb-in-s", to_units="N-m-s")][4]
    1806426.4108
    """
    a = np.asarray(constants, dtype=float)
    if a.shape != (5,):
        raise InputError("constants", "5 numbers A1..A5", constants)
    f = law_constant_factors(form, from_units, to_units)
    return tuple(float(a[k]) * f[k] for k in range(5))  # type: ignore[return-value]


def facet_coeffs(coeffs: Sequence[float], from_units: str, to_units: str) -> list[float]:
    """Convert polynomial facet coefficients ``a_1, a_2, ...`` of ``y = Σ a_i x^(i−1)``.

    ``a_i`` has dimension length^(2−i) and scales by ``0.0254**(2−i)`` to SI.
    """
    out = []
    for k, a in enumerate(coeffs):  # k = i - 1
        out.append(float(a) * factor(0, 1 - k, from_units, to_units))
    return out


def loads(table: Any, from_units: str, to_units: str) -> np.ndarray:
    """Convert a loads table with columns ``t, F13, F23, M3`` (MODEL.md §11).

    Parameters
    ----------
    table : array_like, shape (n, 4)
        Time, the two force components on C7 and the moment M3.

    Returns
    -------
    ndarray, shape (n, 4)
    """
    arr = np.array(table, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 4:
        raise InputError("loads", "a table of shape (n, 4): t, F13, F23, M3", arr.shape)
    arr[:, 1:3] *= factor(1, 0, from_units, to_units)
    arr[:, 3] *= factor(1, 1, from_units, to_units)
    return arr


def _convert_facet(facet: Mapping[str, Any], where: str, fu: str, tu: str) -> dict[str, Any]:
    out = dict(facet)
    kind = facet.get("type")
    if kind == "polynomial":
        out["coeffs"] = facet_coeffs(facet["coeffs"], fu, tu)
    elif kind == "circle":
        out["center"] = length(facet["center"], fu, tu)
        out["radius"] = length(facet["radius"], fu, tu)
    else:
        raise InputError(f"{where}.type", "'polynomial' or 'circle'", kind)
    return out


def _convert_reference(ref: Any, where: str, fu: str, tu: str) -> Any:
    if not isinstance(ref, Mapping):
        return copy.deepcopy(ref)  # "zero_deflection" or other keyword
    out = dict(ref)
    for key in ("I", "d0", "L0"):
        if key in out:
            out[key] = length(out[key], fu, tu)
    return out


def chain_dict(chain: Mapping[str, Any], to_units: str) -> dict[str, Any]:
    """Convert a chain description (schema ``eddy-chain/1``, docs/CHAIN.md §2) to ``to_units``.

    Every level is converted as a joint (:func:`joint_dict`, under the chain's velocity
    form), and its ``frame.origin``; the vertebrae's mass properties are SI whatever the
    units and are copied.

    Raises
    ------
    InputError
        As :func:`joint_dict`, the field prefixed with ``levels[k].``.
    """
    from_units = check_units(chain.get("units"), "units")
    out: dict[str, Any] = copy.deepcopy(dict(chain))
    out["units"] = check_units(to_units, "to_units")
    physics = {"velocity": chain["velocity"]} if "velocity" in chain else {}
    levels = []
    for k, level in enumerate(chain.get("levels", [])):
        try:
            converted = joint_dict({**physics, **level}, to_units, from_units=from_units)
        except InputError as exc:
            raise InputError(f"levels[{k}].{exc.field}", exc.allowed, exc.got) from None
        for key in ("velocity", "units"):
            if key not in level:
                converted.pop(key, None)
        frame = level.get("frame")
        if isinstance(frame, Mapping) and "origin" in frame:
            converted["frame"] = {**frame, "origin": length(frame["origin"], from_units, to_units)}
        levels.append(converted)
    out["levels"] = levels
    return out


_LAW_LENGTHS = ("toe_end", "yield", "failure", "decay")
_LAW_FORCES = ("yield_force", "failure_force")


def _convert_element_law(law: Mapping[str, Any], fu: str, tu: str) -> dict[str, Any]:
    """An element's ``law`` object (MODEL.md §11, §18) in ``tu``: its lengths, forces and stiffnesses (force per
    length: the linear region's and the toe's initial slope); the rate sensitivity and the reference strain rate
    (1/s) are unit-free in a consistent system. A malformed entry is copied for the parser to name."""
    out = dict(law)
    for keys, convert in ((_LAW_LENGTHS, length), (_LAW_FORCES, force)):
        for key in keys:
            if isinstance(law.get(key), (int, float)) and not isinstance(law.get(key), bool):
                out[key] = convert(law[key], fu, tu)
    for key in ("stiffness", "toe_stiffness"):
        k = law.get(key)
        if isinstance(k, (int, float)) and not isinstance(k, bool):
            out[key] = stiffness(k, fu, tu)
    return out


def joint_dict(joint: Mapping[str, Any], to_units: str, *,
               from_units: str | None = None) -> dict[str, Any]:
    """Convert a whole joint description (schema ``eddy-c7t1-joint/1``) to ``to_units``.

    Converted: ``t1_facet_origin``, ``c7_load_point``; the facet curves (polynomial
    coefficients, circle ``center`` and ``radius``); ``initial.x23``/``x32`` (and
    ``y23``/``y32`` if present); per element ``t1_point``, ``c7_point``, ``tested_range``,
    ``constants`` (A5 per ``velocity.form``), a ``law`` object's lengths, forces and stiffness (MODEL.md §18), a
    numeric ``initial_force`` and the
    explicit ``reference`` entries ``I``, ``d0``, ``L0``; C7's ``inertial`` (``mass``, ``inertia``,
    ``com``; MODEL.md §11.1); the ``units`` key.
    Angles, signs, flags and keywords are unit-free and copied. Keys the schema does
    not define (``description``, ``calibration``, ...) are copied unchanged, not
    converted: they are informative only (MODEL.md §11).

    Parameters
    ----------
    joint : mapping
        The joint description; not modified.
    to_units : str
        ``"lb-in-s"`` or ``"N-m-s"``.
    from_units : str, optional
        Units of ``joint``; by default its ``units`` key (which must then be present).

    Returns
    -------
    dict
        A new description in ``to_units``.

    Raises
    ------
    InputError
        For unknown units, a missing ``units`` key, a facet of unknown type or a
        malformed constants list.
    """
    check_units(to_units, "to_units")
    if from_units is None:
        if "units" not in joint:
            raise InputError("units", f"one of {UNIT_SYSTEMS} (or pass from_units)")
        from_units = check_units(joint["units"], "units")
    else:
        check_units(from_units, "from_units")
        if "units" in joint and joint["units"] != from_units:
            raise InputError("units", f"{from_units!r} (the from_units given)", joint["units"])
    fu, tu = from_units, to_units
    out: dict[str, Any] = copy.deepcopy(dict(joint))
    out["units"] = tu
    for key in ("t1_facet_origin", "c7_load_point"):
        if key in joint:
            out[key] = length(joint[key], fu, tu)
    if "facets" in joint:
        out["facets"] = {name: _convert_facet(f, f"facets.{name}", fu, tu)
                         for name, f in joint["facets"].items()}
    if "initial" in joint:
        init = dict(joint["initial"])
        for key in ("x23", "x32", "y23", "y32"):
            if key in init and init[key] is not None:
                init[key] = length(init[key], fu, tu)
        out["initial"] = init
    inertial = joint.get("inertial")
    if isinstance(inertial, Mapping):
        out["inertial"] = dict(inertial)
        for key, convert in (("mass", mass), ("inertia", inertia), ("com", length)):
            try:
                out["inertial"][key] = convert(inertial[key], fu, tu)
            except (KeyError, TypeError, ValueError):
                pass  # missing or malformed: copied, for the parser to name the field
    velocity_cfg = joint.get("velocity", {})
    form = velocity_cfg.get("form", "x_xdot") if isinstance(velocity_cfg, Mapping) else "x_xdot"
    if "elements" in joint:
        elems = []
        for j, elem in enumerate(joint["elements"]):
            where = f"elements[{j}]"
            e = copy.deepcopy(dict(elem))
            for key in ("t1_point", "c7_point", "tested_range"):
                if key in elem:
                    e[key] = length(elem[key], fu, tu)
            if "constants" in elem:
                try:
                    e["constants"] = list(law_constants(elem["constants"], form=form,
                                                        from_units=fu, to_units=tu))
                except InputError as exc:
                    field = f"{where}.constants" if exc.field == "constants" else "velocity.form"
                    raise InputError(field, exc.allowed, exc.got) from None
            if isinstance(elem.get("law"), Mapping):
                e["law"] = _convert_element_law(elem["law"], fu, tu)
            init_f = elem.get("initial_force")
            if isinstance(init_f, (int, float)) and not isinstance(init_f, bool):
                if not math.isfinite(float(init_f)):
                    raise InputError(f"{where}.initial_force", "a finite force or 'static'", init_f)
                e["initial_force"] = force(init_f, fu, tu)
            if "reference" in elem:
                e["reference"] = _convert_reference(elem["reference"], f"{where}.reference", fu, tu)
            elems.append(e)
        out["elements"] = elems
    return out
