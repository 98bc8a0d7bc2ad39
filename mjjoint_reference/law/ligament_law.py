"""A ligament law through failure: toe, linear, traumatic and post-failure regions, with damage kept (MODEL.md §18).

The reference's own copy (numpy only; it never imports mjjoint). For a deflection ``x`` (elongation of the
ligament from its zero-force length, ``x > 0`` stretched) and the largest deflection ``x_max`` the ligament has
reached so far in the run (its damage state)::

    P(x, x_max) = g(x_max) · E(x)

with the intact envelope ``E`` (parameters: toe end ``x_t``, stiffness ``k``, the toe's initial slope ``k₀``
(0 by default), yield ``(x_y, F_y)``, failure ``(x_f, F_f)``)::

    E(x) = 0                                          x ≤ 0              (slack)
         = k₀ x + (k − k₀) x² / (2 x_t)               0 < x ≤ x_t        (toe)
         = k (x − x_t / 2) + k₀ x_t / 2               x_t < x ≤ x_y      (linear)
         = F_y + ΔF (3s² − 2s³) + k d (s − 2s² + s³)  x_y < x ≤ x_f      (traumatic; s = (x − x_y)/d,
                                                                           d = x_f − x_y, ΔF = F_f − F_y)
         = F_f                                        x > x_f

and the damage factor (decay length ``λ``)::

    g(x_max) = 1                                      x_max ≤ x_f
             = exp(−((x_max − x_f) / λ)²)             x_max > x_f        (post-failure)

and, where a rate sensitivity ``β`` is given, the rate factor of the strain rate ``ε̇`` (reference rate
``ε̇_qs``, at and below which the law is the quasi-static one)::

    P(x, x_max, ε̇) = s(ε̇) · g(x_max) · E(x),     s(ε̇) = 1 + β ln(max(ε̇, ε̇_qs) / ε̇_qs)

On monotone loading ``x_max = x``, so past failure the force falls from ``F_f`` as a half Gaussian. A ligament
whose ``x_max`` passed ``x_f`` has failed: it keeps ``g(x_max)`` for the rest of the run, on unloading and on
reloading alike, and never carries more than ``g(x_max) F_f``. Below failure the law is elastic (no damage is
accumulated in the traumatic region).

Joins: ``E`` is C1 on ``x > 0`` when ``x_t > 0`` (slope ``k₀`` at 0, ``k`` at ``x_t`` and ``x_y``, 0 at ``x_f``),
with a slope jump 0 → ``k₀`` at 0 (0 → ``k`` when ``x_t = 0``); the loading curve ``P(x, x)`` is C1 at ``x_f``.
``0 ≤ k₀ ≤ k``: the toe stiffens into the linear region. The linear region ends at
``F_y = k (x_y − x_t/2) + k₀ x_t/2``: a stated ``F_y`` that differs is refused (the regions would not join). The
traumatic cubic rises monotonically from ``(x_y, F_y)`` with slope ``k`` to its peak ``(x_f, F_f)`` with slope 0
exactly when ``k d ≤ 3 ΔF``; otherwise it would overshoot ``F_f`` and is refused.

Examples
--------
>>> law = parse_ligament_law({"toe_end_m": 0.001, "stiffness_N_per_m": 1.0e5, "yield_m": 0.003,
...                          "yield_force_N": 250.0, "failure_m": 0.004, "failure_force_N": 300.0,
...                          "decay_m": 0.0005})
>>> float(envelope(law, 0.003)[0]), float(envelope(law, 0.004)[0])
(250.0, 300.0)
>>> forces, x_max = carry_history(law, [0.002, 0.006, 0.002])
>>> bool(forces[2] < 0.01 * 150.0)   # failed at 6 mm, back at 2 mm: no longer the intact 150 N
True
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..formats.fields import warn_unknown_keys

FIELDS = ("toe_end_m", "stiffness_N_per_m", "yield_m", "yield_force_N", "failure_m", "failure_force_N", "decay_m")
"""The fields of a ligament-law object, SI: lengths in m, stiffness in N/m, forces in N."""
RATE_FIELDS = {"rate_sensitivity": 0.0, "reference_strain_rate_per_s": 0.5}
"""Optional fields and their defaults: ``β`` (dimensionless, ≥ 0; 0: quasi-static) and ``ε̇_qs`` [1/s] (> 0)."""
TOE_FIELDS = {"toe_stiffness_N_per_m": 0.0}
"""Optional field and its default: ``k₀`` [N/m], the toe's slope at zero deflection (0 ≤ ``k₀`` ≤ ``k``)."""
JOIN_RTOL = 1e-9
"""Relative tolerance of the yield join ``F_y = k (x_y − x_t/2)`` (of ``max(1, |F_y|)``)."""
JOINT_LAW_KIND = "ligament_failure"
"""The ``kind`` of an element law of this form in a joint file (MODEL.md §11, §18)."""
JOINT_KEYS = {"toe_end_m": "toe_end", "stiffness_N_per_m": "stiffness", "yield_m": "yield",
              "yield_force_N": "yield_force", "failure_m": "failure", "failure_force_N": "failure_force",
              "decay_m": "decay", "rate_sensitivity": "rate_sensitivity",
              "reference_strain_rate_per_s": "reference_strain_rate", "toe_stiffness_N_per_m": "toe_stiffness"}
"""The keys of an element's ``law`` object in a joint file, per field: the same quantities in the file's units
(lengths, forces, force per length; the reference strain rate in 1/s, the rate sensitivity dimensionless)."""


@dataclass(frozen=True)
class LigamentLaw:
    """Parameters of the ligament law through failure (module docstring), SI.

    Attributes
    ----------
    toe_end : float
        ``x_t`` [m], end of the toe region (≥ 0).
    stiffness : float
        ``k`` [N/m], slope of the linear region (> 0).
    yield_deflection, yield_force : float
        ``x_y`` [m] (> ``x_t``) and ``F_y`` [N] = ``k (x_y − x_t/2)``: end of the linear region.
    failure_deflection, failure_force : float
        ``x_f`` [m] (> ``x_y``) and ``F_f`` [N] (≥ ``F_y + k (x_f − x_y)/3``): the peak, end of the traumatic region.
    decay : float
        ``λ`` [m] (> 0), length over which the post-failure force falls by a factor e.
    rate_sensitivity, reference_rate : float
        ``β`` (≥ 0) and ``ε̇_qs`` [1/s] (> 0) of the rate factor.
    toe_stiffness : float
        ``k₀`` [N/m] (0 ≤ ``k₀`` ≤ ``k``), the toe's slope at zero deflection.
    """

    toe_end: float
    stiffness: float
    yield_deflection: float
    yield_force: float
    failure_deflection: float
    failure_force: float
    decay: float
    rate_sensitivity: float = 0.0
    reference_rate: float = 0.5
    toe_stiffness: float = 0.0


def parse_ligament_law(obj, source: str | None = None, where: str = "", keys: dict[str, str] | None = None,
                       units: tuple[str, str] = ("m", "N")) -> LigamentLaw:
    """A :class:`LigamentLaw` from a mapping with :data:`FIELDS`, checked.

    Parameters
    ----------
    obj : mapping
        The law's fields.
    source : str, optional
        File the mapping came from (named in errors).
    where : str
        Dotted prefix of the mapping in its file (e.g. ``ligaments.ALL.``).
    keys : dict, optional
        The key in ``obj`` of each field of :data:`FIELDS`, :data:`RATE_FIELDS` and :data:`TOE_FIELDS` (default: the
        field's own name);
        a joint file's element law uses :data:`JOINT_KEYS`.
    units : (str, str)
        The length and force units that the messages name (the values are checked in whatever consistent units
        they are given).

    Raises
    ------
    InputError
        A missing or non-finite field, a negative stiffness, a toe slope outside [0, k], a failure before yield,
        regions that do not join.
    """
    key = keys or {name: name for name in (*FIELDS, *RATE_FIELDS, *TOE_FIELDS)}
    length, force_unit = units
    if not isinstance(obj, dict):
        raise InputError(where.rstrip(".") or "(top level)", "an object with the fields "
                         + ", ".join(key[name] for name in FIELDS), type(obj).__name__, source)
    vals = {}
    for name in FIELDS:
        v = obj.get(key[name])
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(where + key[name], "a finite number", v, source)
        vals[name] = float(v)
    x_t, k, x_y, f_y = vals["toe_end_m"], vals["stiffness_N_per_m"], vals["yield_m"], vals["yield_force_N"]
    x_f, f_f, lam = vals["failure_m"], vals["failure_force_N"], vals["decay_m"]
    if k <= 0.0:
        raise InputError(where + key["stiffness_N_per_m"], f"a stiffness > 0 {force_unit}/{length}", k, source)
    if x_t < 0.0:
        raise InputError(where + key["toe_end_m"], f"a toe end >= 0 {length}", x_t, source)
    if x_y <= x_t:
        raise InputError(where + key["yield_m"], f"a yield deflection > the toe end ({x_t:.6g} {length})", x_y, source)
    if x_f <= x_y:
        raise InputError(where + key["failure_m"], f"a failure deflection > the yield deflection ({x_y:.6g} {length}): "
                         "failure before yield", x_f, source)
    if lam <= 0.0:
        raise InputError(where + key["decay_m"], f"a decay length > 0 {length}", lam, source)
    k0 = obj.get(key["toe_stiffness_N_per_m"], TOE_FIELDS["toe_stiffness_N_per_m"])
    if isinstance(k0, bool) or not isinstance(k0, (int, float)) or not math.isfinite(k0):
        raise InputError(where + key["toe_stiffness_N_per_m"], "a finite number", k0, source)
    k0 = float(k0)
    if not 0.0 <= k0 <= k:
        raise InputError(where + key["toe_stiffness_N_per_m"], f"a toe slope in [0, k = {k:.6g}] {force_unit}/{length} "
                         "(the toe stiffens into the linear region)", k0, source)
    joined = k * (x_y - 0.5 * x_t) + 0.5 * k0 * x_t
    if abs(f_y - joined) > JOIN_RTOL * max(1.0, abs(f_y)):
        raise InputError(where + key["yield_force_N"], f"the linear region's force at yield, k (x_y - x_t/2) + "
                         f"k0 x_t/2 = {joined:.12g} {force_unit} (the regions must join)", f_y, source)
    lowest = f_y + k * (x_f - x_y) / 3.0
    if f_f < lowest * (1.0 - JOIN_RTOL):
        raise InputError(where + key["failure_force_N"], f"a failure force >= F_y + k (x_f - x_y)/3 = "
                         f"{lowest:.6g} {force_unit} (the traumatic region must rise from yield to its peak without "
                         "overshoot)", f_f, source)
    rate = []
    for name, default in RATE_FIELDS.items():
        v = obj.get(key[name], default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(where + key[name], "a finite number", v, source)
        rate.append(float(v))
    if rate[0] < 0.0:
        raise InputError(where + key["rate_sensitivity"], "a rate sensitivity >= 0", rate[0], source)
    if rate[1] <= 0.0:
        raise InputError(where + key["reference_strain_rate_per_s"], "a reference strain rate > 0 /s", rate[1], source)
    return LigamentLaw(x_t, k, x_y, f_y, x_f, f_f, lam, rate[0], rate[1], k0)


def parse_joint_law(obj, where: str, units: tuple[str, str]) -> LigamentLaw:
    """The ``law`` object of a joint file's element (MODEL.md §11, §18): ``kind`` :data:`JOINT_LAW_KIND` and the
    fields of :data:`JOINT_KEYS` in the file's units, checked by :func:`parse_ligament_law`.

    Parameters
    ----------
    obj : mapping
        The element's ``law`` object.
    where : str
        Its field in the file, e.g. ``elements[4].law``.
    units : (str, str)
        The file's length and force units, for the messages.

    Raises
    ------
    InputError
        Naming ``where.kind`` or ``where.FIELD``: another kind, a missing or bad field (:func:`parse_ligament_law`).
    """
    if not isinstance(obj, dict):
        raise InputError(where, f"an object {{\"kind\": \"{JOINT_LAW_KIND}\", ...}}", obj)
    if obj.get("kind") != JOINT_LAW_KIND:
        raise InputError(f"{where}.kind", f"'{JOINT_LAW_KIND}' (an element without a law object follows Eq 2.1 "
                         "through its constants)", obj.get("kind"))
    warn_unknown_keys(obj, ("kind", *JOINT_KEYS.values()), f"{where}.")
    return parse_ligament_law(obj, None, f"{where}.", JOINT_KEYS, units)


def load_ligament_law(path: str) -> LigamentLaw:
    """:func:`parse_ligament_law` of a JSON file (its top-level object), errors naming ``path``."""
    try:
        with open(path, encoding="utf-8") as fh:
            obj = json.load(fh)
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError("(file)", "a readable JSON file", str(exc), path) from None
    return parse_ligament_law(obj, path)


def envelope(law: LigamentLaw, x) -> tuple[np.ndarray, np.ndarray]:
    """The intact envelope ``E(x)`` and ``dE/dx`` (module docstring), elementwise."""
    x = np.asarray(x, dtype=float)
    x_t, k, x_y, f_y = law.toe_end, law.stiffness, law.yield_deflection, law.yield_force
    k0 = law.toe_stiffness
    d = law.failure_deflection - x_y
    df = law.failure_force - f_y
    e = np.zeros(x.shape)
    de = np.zeros(x.shape)
    toe = (x > 0.0) & (x <= x_t)
    e[toe] = k0 * x[toe] + (k - k0) * x[toe] ** 2 / (2.0 * x_t)
    de[toe] = k0 + (k - k0) * x[toe] / x_t
    lin = (x > x_t) & (x <= x_y)
    e[lin] = k * (x[lin] - 0.5 * x_t) + 0.5 * k0 * x_t
    de[lin] = k
    tr = (x > x_y) & (x <= law.failure_deflection)
    s = (x[tr] - x_y) / d
    e[tr] = f_y + df * (3.0 * s ** 2 - 2.0 * s ** 3) + k * d * (s - 2.0 * s ** 2 + s ** 3)
    de[tr] = (df * (6.0 * s - 6.0 * s ** 2) + k * d * (1.0 - 4.0 * s + 3.0 * s ** 2)) / d
    past = x > law.failure_deflection
    e[past] = law.failure_force
    return e, de


def damage_factor(law: LigamentLaw, x_max) -> tuple[np.ndarray, np.ndarray]:
    """``g(x_max)`` and ``dg/dx_max`` (module docstring), elementwise."""
    x_max = np.asarray(x_max, dtype=float)
    u = np.maximum(x_max - law.failure_deflection, 0.0) / law.decay
    g = np.exp(-u * u)
    return g, -2.0 * u / law.decay * g


def rate_factor(law: LigamentLaw, strain_rate) -> tuple[np.ndarray, np.ndarray]:
    """``s(ε̇)`` and ``ds/dε̇`` (module docstring), elementwise."""
    rate = np.asarray(strain_rate, dtype=float)
    above = rate > law.reference_rate
    s = 1.0 + law.rate_sensitivity * np.log(np.where(above, rate, law.reference_rate) / law.reference_rate)
    return s, np.where(above, law.rate_sensitivity / np.where(above, rate, 1.0), 0.0)


def force(law: LigamentLaw, x, x_max, strain_rate=0.0) -> tuple[np.ndarray, np.ndarray]:
    """``P(x, x_max, ε̇)`` and ``dP/dx`` along a path where ``x_max`` follows ``x`` (loading where ``x ≥ x_max``).

    ``x_max`` is the largest deflection reached before this sample; the state after it is ``max(x_max, x)``.
    """
    x = np.asarray(x, dtype=float)
    reached = np.maximum(np.asarray(x_max, dtype=float), x)
    e, de = envelope(law, x)
    g, dg = damage_factor(law, reached)
    s, _ = rate_factor(law, strain_rate)
    loading = x >= reached
    return s * g * e, s * (g * de + np.where(loading, dg * e, 0.0))


def carry_history(law: LigamentLaw, deflections, x_max0: float = 0.0, strain_rates=0.0
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Forces along a deflection history, the damage state carried from sample to sample.

    Parameters
    ----------
    law : LigamentLaw
    deflections : array_like, shape (n,)
        ``x`` at each sample, in order.
    x_max0 : float
        The damage state before the first sample (largest deflection reached earlier).
    strain_rates : float or array_like, shape (n,)
        ``ε̇`` [1/s] at each sample (default 0: quasi-static).

    Returns
    -------
    forces, x_max : ndarray, shape (n,)
        ``P`` at each sample and the damage state after it.
    """
    x = np.asarray(deflections, dtype=float).ravel()
    reached = np.maximum.accumulate(np.concatenate([[float(x_max0)], x]))[1:]
    e, _ = envelope(law, x)
    g, _ = damage_factor(law, reached)
    s, _ = rate_factor(law, np.broadcast_to(np.asarray(strain_rates, dtype=float), x.shape))
    return s * g * e, reached


def failed(law: LigamentLaw, x_max) -> np.ndarray:
    """Whether a ligament with damage state ``x_max`` has failed (``x_max > x_f``)."""
    return np.asarray(x_max, dtype=float) > law.failure_deflection
