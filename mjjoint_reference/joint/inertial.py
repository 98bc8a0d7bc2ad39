"""C7's mass properties in the joint description (MODEL.md §11.1, the optional ``inertial`` object).

Eddy's bodies are massless; a dynamic run (:mod:`.dynamic`) needs C7's mass ``m``, its
moment of inertia ``I`` about the axis normal to the sagittal plane through its mass
centre, and the mass centre in C7's frame (x32, y32), all in the joint file's consistent
units (N-m-s: kg, kg·m², m; lb-in-s: lb·s²/in, lb·s²·in, in). A joint without the object
is massless.

The checks catch what no vertebral segment has, most often a unit slip: a mass outside
:data:`MASS_RANGE` for the file's unit system, a mass centre or a radius of gyration
``sqrt(I/m)`` more than :data:`REACH` times C7's size away from C7's points.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..formats.fields import finite_number, point, warn_unknown_keys

INERTIAL_KEYS = ("mass", "inertia", "com")

#: 1 lb·s²/in in kg (4.448222 N / 0.0254 m).
SLINCH_KG = 4.448222 / 0.0254

#: Plausible lumped mass of one vertebral segment (with its share of the neck's soft tissue),
#: per unit system of the joint file; other unit systems are checked for positivity only.
MASS_RANGE = {"N-m-s": (0.01, 5.0), "lb-in-s": (0.01 / SLINCH_KG, 5.0 / SLINCH_KG)}

#: The mass centre, and the radius of gyration, may lie at most this many times C7's size (the largest
#: distance of its points from their mean) from the mean of C7's points.
REACH = 2.0


@dataclass(frozen=True)
class Inertial:
    """C7's planar mass properties, in the joint file's units.

    Attributes
    ----------
    mass : float
        m.
    inertia : float
        I about the plane normal through the mass centre.
    com : (float, float)
        Mass centre in C7's frame (x32, y32).
    """

    mass: float
    inertia: float
    com: tuple[float, float]

    def scaled(self, factor: float) -> Inertial:
        """The same body with mass and inertia multiplied by ``factor`` (the massless limit)."""
        return dataclasses.replace(self, mass=self.mass * factor, inertia=self.inertia * factor)


def c7_size(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Mean of C7's points (k, 2) and their largest distance from it."""
    centre = points.mean(axis=0)
    return centre, float(np.max(np.hypot(*(points - centre).T)))


def parse_inertial(spec, units: str, c7_points: np.ndarray) -> Inertial:
    """Validate the ``inertial`` object (MODEL.md §11.1).

    Parameters
    ----------
    spec : dict
        ``{"mass": m, "inertia": I, "com": [x32, y32]}``.
    units : str
        The joint file's unit system (selects :data:`MASS_RANGE`).
    c7_points : ndarray, shape (k, 2)
        C7's element points, load point and initial contact in (x32, y32): the mass centre must lie
        near them.

    Raises
    ------
    InputError
        Naming the field (``inertial.mass`` ...) and the allowed range.
    """
    if not isinstance(spec, dict):
        raise InputError("inertial", "an object {mass, inertia, com}", spec)
    warn_unknown_keys(spec, INERTIAL_KEYS, "inertial.")
    for key in INERTIAL_KEYS:
        if key not in spec:
            raise InputError(f"inertial.{key}", "a value (mass, inertia and com are all required)", None)
    mass = finite_number(spec["mass"], "inertial.mass")
    lo, hi = MASS_RANGE.get(units, (0.0, math.inf))
    if not (mass > 0.0 and lo <= mass <= hi):
        unit = {"N-m-s": " kg", "lb-in-s": " lb s^2/in"}.get(units, "")
        raise InputError("inertial.mass", f"a mass > 0 in the file's units {units}"
                         + (f", between {lo:.4g} and {hi:.4g}{unit} (a vertebral segment)" if hi < math.inf else ""),
                         mass)
    inertia = finite_number(spec["inertia"], "inertial.inertia")
    centre, size = c7_size(c7_points)
    reach = REACH * size
    if not inertia > 0.0 or math.sqrt(inertia / mass) > reach:
        raise InputError("inertial.inertia", f"a moment of inertia > 0 whose radius of gyration sqrt(I/m) is at most "
                         f"{reach:.4g} ({REACH:g} x C7's size, in the file's units {units}): at most "
                         f"{mass * reach * reach:.4g}", inertia)
    com = point(spec["com"], "inertial.com")
    distance = float(np.hypot(*(np.asarray(com) - centre)))
    if distance > reach:
        raise InputError("inertial.com", f"a mass centre in C7's frame within {reach:.4g} of the mean "
                         f"({centre[0]:.4g}, {centre[1]:.4g}) of C7's points ({REACH:g} x C7's size, in the file's "
                         f"units {units}); it is {distance:.4g} away", list(com))
    return Inertial(mass, inertia, com)
