"""Mass properties of the cervical vertebrae, from the literature (dynamic runs only).

Eddy's bodies are massless (the quasi-static model and the reference do not depend on
anything here); a MuJoCo ``dynamic`` run needs each moving vertebra's mass and inertia.
They are those of the cervical spine of the AnyBody Managed Model Repository:

    *The AnyBody Managed Model Repository (AMMR)*, version 3.2.1 (2026-05-21), Zenodo,
    doi:10.5281/zenodo.20321946 (all versions: doi:10.5281/zenodo.1250764); its
    cervical spine is the model of de Zee M., Falla D., Farina D., Rasmussen J. (2007)
    *A detailed rigid-body cervical spine model based on inverse dynamics*, J. Biomech.
    40(2):S284 (conference abstract), and its documentation
    (``Docs/body/cervical_spine_model.md``) names M. van der Horst's thesis (TU
    Eindhoven, 2002, https://pure.tue.nl/ws/files/2084228/200211336.pdf) as the data the
    model is based on.

Read from the AMMR files (checked number by number against the repository):

* **Inertia**: ``Body/AAUHuman/Trunk/TrunkData1.1/CervicalNodes.any``, ``Jii`` of each
  vertebra, diagonal, about its centre of mass (``JaboutCoMOnOff = On``), in AMMR's
  axes x anterior, y superior, z lateral (right). C7: (0.00022, 0.00043, 0.00022) kg·m².
* **Centre of mass**: ``sCoM_pos`` minus the node of the joint below the vertebra
  (``T1C7JntNode_pos`` for C7; both in the trunk's one reference frame): C7's centre of
  mass lies 10 mm superior and 1 mm posterior of the C7–T1 joint centre. The scenes
  place it at that offset from the centre of the level's disc (:func:`disc_centre`) in
  the level frame, whose orientation against AMMR's standing axes is not known (the
  reconstructed disc slopes 38.6°, AMMR's T1 endplate 23.7°: matched to the endplate
  the offset would be ≈ 1.6 mm anterior, 9.9 mm superior).
* **Mass**: ``SegmentsCervicalSpine.any`` gives vertebra Ck the share s_k of the
  cervical mass ``CervicalSpineMass = 0.26 × 0.081 × BodyMass``
  (``TrunkData1.1/ModelParameters.any``; 0.081 × BodyMass is AMMR's head (C7–T1 to ear
  canal), 0.26 of it the cervical part), at the dataset's ``BodyMass = 75`` kg (AMMR
  scales masses by the subject's body mass, by 1 at 75 kg; ``Jii`` is not scaled):
  m_k = s_k × 1.5795 kg, C7: 0.135 × 1.5795 = 0.2132 kg. The seven shares sum to 0.999.

The seven vertebrae thus split the whole cervical mass, so each is a lumped segment, a
vertebra with its share of the neck's soft tissue (a dry cervical vertebra alone weighs
a few grams). In MuJoCo's body axes of the scenes (X anterior, Y lateral = the hinge
axis, Z superior) the AMMR (Jxx, Jyy, Jzz) become (Jxx, Jzz, Jyy); only Y
(flexion–extension, 2.2e-4 kg·m² for C7) acts in the planar scenes.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mjjoint.errors import InputError, MjjointWarning
from mjjoint.model.geometry import rot
from mjjoint.model.joint import Joint
from mjjoint_reference.formats.fields import warn_unknown_keys

__all__ = ["CERVICAL", "CERVICAL_SPINE_MASS", "COM_KEY", "INERTIA_KEY", "MASS_KEY", "PLANAR_RATIOS", "SOURCE",
           "VERTEBRA_KEYS", "Inertial", "check_fixed_vertebra", "described_inertial", "disc_centre", "mass_note",
           "vertebra_inertial"]


class MassPropertyWarning(MjjointWarning):
    """Mass properties that look implausible (a unit slip?), borrowed or ignored (dynamic runs only)."""

SOURCE = ("AMMR 3.2.1 cervical spine (de Zee et al. 2007, based on van der Horst 2002), "
          "doi:10.5281/zenodo.20321946")
"""Short citation written into the scenes (the module docstring has the full one)."""

CERVICAL_SPINE_MASS = 0.26 * 0.081 * 75.0
"""AMMR ``CervicalSpineMass`` at its 75 kg standard body [kg]."""

MASS_KEY = "mass_kg"
"""Optional key of a chain description's vertebra object: its mass [kg] (overrides the table)."""
INERTIA_KEY = "inertia_kg_m2"
"""Optional key: its principal inertia about the centre of mass [kg·m²], MuJoCo body axes (X, Y, Z)."""
COM_KEY = "com_m"
"""Optional key: its centre of mass [m], (anterior, superior) from the centre of the disc below it."""
VERTEBRA_KEYS = ("name", MASS_KEY, INERTIA_KEY, COM_KEY)
"""The keys of a chain description's vertebra object the engine reads."""


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _positive(value: Any) -> bool:
    return _finite(value) and value > 0


def _check(mass: Any, inertia: Any, com: Any, where: str) -> None:
    """Raise :class:`InputError` (field ``{where}.mass_kg`` …) unless these are a rigid body's mass properties."""
    if not _positive(mass):
        raise InputError(f"{where}.{MASS_KEY}", "a positive number of kilograms", mass)
    if not (isinstance(inertia, list | tuple) and len(inertia) == 3 and all(_positive(v) for v in inertia)):
        raise InputError(f"{where}.{INERTIA_KEY}", "three positive principal moments [kg m^2] about MuJoCo body "
                         "X (anteroposterior), Y (lateral), Z (superior)", inertia)
    a, b, c = sorted(float(v) for v in inertia)
    if a + b < c:
        raise InputError(f"{where}.{INERTIA_KEY}", "principal moments of a rigid body (the two smaller ones add "
                         "up to at least the largest)", inertia)
    if not (isinstance(com, list | tuple) and len(com) == 2 and all(_finite(v) for v in com)):
        raise InputError(f"{where}.{COM_KEY}", "two numbers [m]: the centre of mass (anterior, superior) from the "
                         "centre of the disc below the vertebra", com)


@dataclass(frozen=True)
class Inertial:
    """A vertebra's mass properties.

    Attributes
    ----------
    mass : float
        [kg].
    inertia : (float, float, float)
        Principal moments about the centre of mass [kg·m²], about MuJoCo body X
        (anteroposterior), Y (lateral, the scenes' hinge axis) and Z (superior).
    com : (float, float)
        Centre of mass [m]: (anterior, superior) offset from the centre of the disc below
        the vertebra (:func:`disc_centre`), in the level frame at the home state.
    source : str
        Where the numbers come from (not compared: equal numbers are equal mass properties).
    """

    mass: float
    inertia: tuple[float, float, float]
    com: tuple[float, float]
    source: str = field(compare=False)

    def __post_init__(self) -> None:
        _check(self.mass, self.inertia, self.com, "inertial")


def _ammr(share: float, jii: tuple[float, float, float], com: tuple[float, float],
          joint_below: tuple[float, float]) -> Inertial:
    """An AMMR vertebra: mass share of the cervical mass; ``Jii``, ``sCoM_pos`` and the node of the joint
    below, in AMMR axes (x anterior, y superior, z lateral)."""
    offset = (round(com[0] - joint_below[0], 6), round(com[1] - joint_below[1], 6))
    return Inertial(round(share * CERVICAL_SPINE_MASS, 10), (jii[0], jii[2], jii[1]), offset, SOURCE)


CERVICAL: dict[str, Inertial] = {
    "C1": _ammr(0.135, (0.00022, 0.00042, 0.00022), (0.026 - 0.008, 0.573), (0.035, 0.574)),
    "C2": _ammr(0.153, (0.00025, 0.00048, 0.00025), (0.034 - 0.008, 0.561), (0.031, 0.543)),
    "C3": _ammr(0.147, (0.00024, 0.00046, 0.00024), (0.034 - 0.008, 0.543), (0.030, 0.529)),
    "C4": _ammr(0.141, (0.00023, 0.00044, 0.00023), (0.033 - 0.008, 0.526), (0.029, 0.511)),
    "C5": _ammr(0.141, (0.00023, 0.00045, 0.00023), (0.030 - 0.008, 0.508), (0.026, 0.495)),
    "C6": _ammr(0.147, (0.00024, 0.00047, 0.00024), (0.026 - 0.008, 0.490), (0.019, 0.479)),
    "C7": _ammr(0.135, (0.00022, 0.00043, 0.00022), (0.018 - 0.008, 0.471), (0.011, 0.461)),
}
"""Literature mass properties of C1–C7 (module docstring)."""


PLAUSIBLE_MASS = (0.01, 5.0)
"""Range [kg] of a vertebra's lumped mass outside which a stated one is probably in the wrong unit."""
PLAUSIBLE_GYRATION = 0.1
"""Largest radius of gyration sqrt(I/m) [m] of a vertebral segment not to warn about."""
PLAUSIBLE_COM = 0.05
"""Largest distance [m] of the centre of mass from the disc centre not to warn about."""


def _warn_implausible(mass: float, inertia: list[float], com: list[float], where: str) -> None:
    """Warn about stated mass properties no vertebral segment has (a unit slip, e.g. g for kg, mm for m)."""
    lo, hi = PLAUSIBLE_MASS
    gyration = math.sqrt(max(inertia) / mass)
    for bad, text in ((not lo <= mass <= hi, f"{MASS_KEY} {mass:g} kg is outside [{lo:g}, {hi:g}] kg"),
                      (gyration > PLAUSIBLE_GYRATION, f"{INERTIA_KEY} gives a radius of gyration of {gyration:.3g} m "
                                                      f"(more than {PLAUSIBLE_GYRATION:g} m)"),
                      (math.hypot(*com) > PLAUSIBLE_COM, f"{COM_KEY} {com} m is {math.hypot(*com):.3g} m from the "
                                                         f"disc centre (more than {PLAUSIBLE_COM:g} m)")):
        if bad:
            warnings.warn(f"{where}: {text}; is the unit right (SI: kg, kg m^2, m)?", MassPropertyWarning,
                          stacklevel=4)


def vertebra_inertial(entry: str | Mapping[str, Any], where: str) -> Inertial:
    """Mass properties of a chain description's vertebra (docs/CHAIN.md §2).

    ``mass_kg``, ``inertia_kg_m2`` and ``com_m`` in the vertebra's object are used where
    given; otherwise the literature value of :data:`CERVICAL` for its name; a vertebra that
    has neither (e.g. a thoracic one) gets C7's with a warning, since dynamic runs depend on it.

    Parameters
    ----------
    entry : str or dict
        The vertebra: its name, or an object ``{"name": ..., "mass_kg": ..., "inertia_kg_m2": [...],
        "com_m": [...]}``.
    where : str
        Its place in the description (``vertebrae[k]``), for error messages.

    Raises
    ------
    InputError
        For a mass that is not a positive number, an inertia that is not three
        positive numbers satisfying the triangle inequality (A + B ≥ C), or a centre of
        mass that is not two numbers.
    """
    name = entry if isinstance(entry, str) else entry.get("name")
    given = {} if isinstance(entry, str) else entry
    warn_unknown_keys(given, VERTEBRA_KEYS, f"{where}.")
    base = CERVICAL.get(name)
    if base is None and not all(key in given for key in (MASS_KEY, INERTIA_KEY, COM_KEY)):
        base = CERVICAL["C7"]
        warnings.warn(f"{where} ('{name}'): no literature mass properties (only {', '.join(CERVICAL)} have them) "
                      f"and not all of {MASS_KEY}, {INERTIA_KEY}, {COM_KEY} given; using C7's for those missing "
                      f"({base.mass:.4g} kg, {base.inertia} kg m^2, {base.com} m). Dynamic runs depend on them; "
                      "quasi-static runs do not.",
                      stacklevel=3)
    mass = given.get(MASS_KEY, base.mass if base else None)
    inertia = given.get(INERTIA_KEY, base.inertia if base else None)
    com = given.get(COM_KEY, base.com if base else None)
    _check(mass, inertia, com, where)
    custom = any(key in given for key in (MASS_KEY, INERTIA_KEY, COM_KEY))
    if custom:
        _warn_implausible(float(mass), [float(v) for v in inertia], [float(v) for v in com], where)
    return Inertial(float(mass), tuple(float(v) for v in inertia),  # type: ignore[arg-type]
                    (float(com[0]), float(com[1])), "the description" if custom or base is None else base.source)


def mass_note(names: list[str] | tuple[str, ...], inertials: list[Inertial] | tuple[Inertial, ...]) -> str:
    """One sentence for a scene's header: every moving vertebra's mass properties and their source."""
    parts = ", ".join(f"{n} {i.mass:.4g} kg ({' '.join(f'{v:.2g}' for v in i.inertia)}; "
                      f"{i.com[0] * 1e3:.3g} {i.com[1] * 1e3:.3g})" for n, i in zip(names, inertials, strict=True))
    sources = "; ".join(dict.fromkeys(i.source for i in inertials))
    return (f"Mass, principal inertia about X Y Z [kg m^2] and centre of mass [mm, anterior superior of the "
            f"centre of the disc below] (segment with its share of neck soft tissue): {parts}; from {sources}. "
            f"Used by dynamic runs only (the paper's model is massless).")


def disc_centre(joint: Joint, o3: np.ndarray) -> np.ndarray:
    """Centre of a level's disc at the home state, level frame (x2, y2) [m].

    The mean of both attachments of the compression elements (Eddy's disc, MODEL.md §1);
    of all elements where a level has none.

    Parameters
    ----------
    joint : Joint
        The level (C7 points in the C7 facet frame).
    o3 : (2,) array
        The home C7 frame origin O3 in the level frame.
    """
    disc = [e for e in joint.elements if e.kind == "compression"] or list(joint.elements)
    m0 = rot(joint.alpha + joint.gamma)
    points = [np.array(e.t1_point) for e in disc] + [o3 + m0 @ np.array(e.c7_point) for e in disc]
    return np.mean(points, axis=0)


def check_fixed_vertebra(entry: str | Mapping[str, Any], where: str) -> None:
    """Warn where the fixed bottom vertebra of a chain states mass properties: it does not move, so they
    are ignored (a vertebra that should move must not be the first)."""
    given = {} if isinstance(entry, str) else entry
    warn_unknown_keys(given, VERTEBRA_KEYS, f"{where}.")
    stated = [key for key in (MASS_KEY, INERTIA_KEY, COM_KEY) if key in given]
    if stated:
        warnings.warn(f"{where} ('{given.get('name')}') is the fixed bottom vertebra: {', '.join(stated)} ignored "
                      "(it does not move)", MassPropertyWarning, stacklevel=3)


PLANAR_RATIOS = tuple(v / CERVICAL["C7"].inertia[1] for v in CERVICAL["C7"].inertia)
"""Principal moments (X, Y, Z) of the literature C7 over its in-plane one (Y): the proportions in which a joint
description's single in-plane moment is completed to the three a MuJoCo body needs."""


def described_inertial(spec: Mapping[str, Any], joint: Joint, o3: np.ndarray) -> Inertial:
    """C7's mass properties from a joint description's ``inertial`` object (MODEL.md §11.1), SI.

    The description is planar: C7's mass, its moment about the plane normal (MuJoCo Y) and its mass centre in
    the C7 frame (x32, y32). The out-of-plane moments (X, Z), which the planar scenes do not use, follow the
    literature C7's proportions (:data:`PLANAR_RATIOS`); the mass centre is re-expressed from the level's
    :func:`disc_centre`, as the scenes place it.

    Parameters
    ----------
    spec : mapping
        ``{"mass": kg, "inertia": kg m^2, "com": [x32, y32] m}`` (an SI description's).
    joint : Joint
        The level (C7 points in the C7 facet frame).
    o3 : (2,) array
        The home C7 frame origin O3 in the level frame.

    Raises
    ------
    mjjoint_reference.InputError
        Naming the field (``inertial.mass`` ...) and its allowed range (the reference's own checks).
    """
    from mjjoint_reference.joint.inertial import parse_inertial

    points = np.array([*(e.c7_point for e in joint.elements), joint.c7_load_point,
                       (joint.x32, joint.c7_facet.f(joint.x32))])
    planar = parse_inertial(dict(spec), "N-m-s", points)
    position = o3 + rot(joint.alpha + joint.gamma) @ np.asarray(planar.com)
    offset = position - disc_centre(joint, o3)
    inertia = tuple(planar.inertia * r for r in PLANAR_RATIOS)
    return Inertial(planar.mass, inertia, (float(-offset[0]), float(offset[1])), "the joint description")  # type: ignore[arg-type]
