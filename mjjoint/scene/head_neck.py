"""The head–neck scene: a chain description with a ``head`` (docs/CHAIN.md §8), T1 on driven joints.

The chain is built as every chain (:func:`mjjoint.scene.chain.build_chain_spec`); then

* T1 gets three joints, ``T1_x``, ``T1_z`` (slides along MuJoCo X, Z) and ``T1_rot`` (hinge about +Y), each with
  the armature :data:`BASE_ARMATURE`: the impact run drives them with the generalized force armature × the
  prescribed acceleration, so T1 follows the pulse to ≈ (neck's reaction) / armature (≈ 1e-5 m/s², measured in
  ``tests/impact``);
* the head is a body on the top vertebra at its load point (Eddy's point where the head's load acts), on the
  hinge ``head_rot`` about +Y: the lumped C0–C2 joint, whose bilinear moment–rotation (flexion and extension),
  damping and preload the scene carries in the numeric ``mjjoint_upper_neck`` and the impact run applies;
* the numeric :data:`PULSE_TABLE` (unarmed) holds room for a pulse, which the impact run fills and arms so that the
  engine plugin applies T1's drive and the hinge's moment at every stage (no Python in the step);
* gravity is on (−Z, 9.80665 m/s²), and the row-0 loads of the chain are the head's static wrench on the top
  vertebra (its weight and the moment of its weight about the hinge), so that home is the chain's section 5.1
  state under the head it carries.

The preload: a passive C0–C2 cannot hold the head up (its weight's moment about the hinge, 0.81 N·m with the
shipped head, rotates it ≈ 11° on the tested curve); the volunteers' muscles do. The hinge carries that moment
as a constant preload, so the head starts upright in equilibrium and the curve acts on the rotation from there:
an assumption, stated in every impact output.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mjjoint.errors import InputError
from mjjoint.layout import LAYOUT, NUMERIC
from mjjoint.output.files import write_text_atomic
from mjjoint.scene import params
from mjjoint.scene.build import scene_xml
from mjjoint.scene.chain import Chain, build_chain_spec, osculating_chain, top_loads
from mjjoint.units import STANDARD_GRAVITY

__all__ = ["BASE_ARMATURE", "BASE_JOINTS", "HEAD_BODY", "HEAD_JOINT", "HEAD_MARKER", "OC_SITE",
           "PULSE_ROW", "PULSE_TABLE", "PULSE_TABLE_HEADER", "PULSE_TABLE_ROWS", "UPPER_NECK", "Head", "UpperNeck",
           "build_head_neck_spec", "head_neck_description", "parse_head",
           "read_head", "write_head_neck_scene"]

BASE_JOINTS = ("T1_x", "T1_z", "T1_rot")
BASE_ARMATURE = 1e8
"""Armature of T1's driven joints [kg, kg·m²]: the neck's reaction moves T1 by its ratio to this."""
HEAD_BODY, HEAD_JOINT, OC_SITE = "head", "head_rot", "head_oc"
HEAD_MARKER = "mjjoint_head"
UPPER_NECK = NUMERIC["UPPER_NECK"]
PULSE_TABLE = NUMERIC["PULSE_TABLE"]
"""Numeric ``[armed, rows, dof T1_x, dof T1_z, dof T1_rot, dof head_rot, qpos head_rot, preload, t × capacity,
(a_X, a_Z, c2, c3) × capacity]`` (c2, c3: T1's rotation spline on the interval from the row): T1's drive and the
C0–C2 hinge for the engine plugin (``native/tissue.c``), filled and armed by the impact run
(:mod:`mjjoint.impact.run`)."""
PULSE_TABLE_HEADER = len(LAYOUT["PULSE_TABLE_HEAD"])
PULSE_ROW = 1 + len(LAYOUT["PULSE_ROW"])
"""Numbers per pulse row: t, then :data:`mjjoint.layout.LAYOUT` ``["PULSE_ROW"]`` (layout.h)."""
PULSE_TABLE_ROWS = 4096
"""Rows the scene's pulse table holds (a pulse with more rows runs on the Python control callback)."""
HEAD_KEYS = ("mass_kg", "inertia_kg_m2", "com_m", "upper_neck", "schema", "source", "note")
UPPER_NECK_KEYS = ("model", "flexion_deg_at_Nm", "extension_deg_at_Nm", "tested_moment_Nm", "damping_Nms_per_rad",
                   "source")


@dataclass(frozen=True)
class UpperNeck:
    """The lumped C0–C2 hinge: bilinear per direction through (0, 0), (M_a, θ_a), (M_b, θ_b); SI.

    Attributes
    ----------
    flexion, extension : ((M_a, θ_a), (M_b, θ_b))
        Moments [N·m] and rotations [rad] (positive) of the two points per direction.
    damping : float
        [N·m·s/rad].
    tested_moment : float
        The largest moment of the data [N·m]; beyond it the curve is extrapolated (warned).
    """

    flexion: tuple[tuple[float, float], tuple[float, float]]
    extension: tuple[tuple[float, float], tuple[float, float]]
    damping: float
    tested_moment: float

    def moment(self, angle: np.ndarray | float) -> np.ndarray:
        """The hinge's moment on the head [N·m] about +Y (flexion positive) at ``angle`` [rad]: it opposes it."""
        a = np.asarray(angle, dtype=float)
        out = np.empty_like(a)
        for sign, ((ma, ta), (mb, tb)) in ((1.0, self.flexion), (-1.0, self.extension)):
            x = np.abs(a)
            mag = np.where(x <= ta, x * ma / ta, ma + (x - ta) * (mb - ma) / (tb - ta))
            side = a >= 0.0 if sign > 0 else a < 0.0
            out = np.where(side, -sign * mag, out)
        return out

    def row(self) -> list[float]:
        """The numbers of the numeric :data:`UPPER_NECK`, in the order of ``MJJ_UPPER_NECK`` (layout.h)."""
        (fa, fb), (ea, eb) = self.flexion, self.extension
        named = {"flexion_Ma": fa[0], "flexion_theta_a": fa[1], "flexion_Mb": fb[0], "flexion_theta_b": fb[1],
                 "extension_Ma": ea[0], "extension_theta_a": ea[1], "extension_Mb": eb[0],
                 "extension_theta_b": eb[1], "damping": self.damping, "tested_moment": self.tested_moment}
        return [named[k] for k in LAYOUT["UPPER_NECK"]]

    @classmethod
    def of_row(cls, row) -> UpperNeck:
        """The hinge of a :meth:`row`."""
        r = {k: float(v) for k, v in zip(LAYOUT["UPPER_NECK"], row, strict=True)}
        return cls(((r["flexion_Ma"], r["flexion_theta_a"]), (r["flexion_Mb"], r["flexion_theta_b"])),
                   ((r["extension_Ma"], r["extension_theta_a"]), (r["extension_Mb"], r["extension_theta_b"])),
                   r["damping"], r["tested_moment"])


@dataclass(frozen=True)
class Head:
    """The head: mass [kg], principal inertia about its centre of mass [kg·m²] (MuJoCo body X, Y, Z), centre of mass
    [m] (anterior, superior) from the C0–C2 hinge, and the hinge."""

    mass: float
    inertia: tuple[float, float, float]
    com: tuple[float, float]
    upper_neck: UpperNeck

    @property
    def preload(self) -> float:
        """The hinge's constant moment on the head [N·m] about +Y that holds it upright at rest (module docstring)."""
        return -self.com[0] * self.mass * STANDARD_GRAVITY


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _curve(obj: Any, field: str) -> tuple[tuple[float, float], tuple[float, float]]:
    ok = (isinstance(obj, list) and len(obj) == 2 and all(isinstance(p, list) and len(p) == 2 for p in obj)
          and all(_number(v) and v > 0 for p in obj for v in p))
    if not ok or not (obj[0][0] < obj[1][0] and obj[0][1] < obj[1][1]):
        raise InputError(field, "two points [[M_a, deg_a], [M_b, deg_b]] with 0 < M_a < M_b [N m] and "
                         "0 < deg_a < deg_b [deg]", obj)
    return tuple((float(m), math.radians(d)) for m, d in obj)  # type: ignore[return-value]


def parse_head(obj: Mapping[str, Any], where: str = "head") -> Head:
    """Validate a ``head`` object (docs/CHAIN.md §8) and convert it to SI.

    Raises
    ------
    InputError
        Naming ``head.<field>`` and what it may hold.
    """
    if not isinstance(obj, Mapping):
        raise InputError(where, "an object with mass_kg, inertia_kg_m2, com_m, upper_neck", obj)
    unknown = sorted(set(obj) - set(HEAD_KEYS))
    if unknown:
        raise InputError(f"{where}.{unknown[0]}", f"one of {HEAD_KEYS}", unknown[0])
    mass = obj.get("mass_kg")
    if not (_number(mass) and 0.5 <= mass <= 10.0):
        raise InputError(f"{where}.mass_kg", "a head's mass in kilograms, 0.5 ... 10", mass)
    inertia = obj.get("inertia_kg_m2")
    if not (isinstance(inertia, list) and len(inertia) == 3 and all(_number(v) and 0 < v < 0.2 for v in inertia)):
        raise InputError(f"{where}.inertia_kg_m2", "three principal moments [kg m^2] about MuJoCo X, Y, Z, each "
                         "0 ... 0.2", inertia)
    a, b, c = sorted(inertia)
    if a + b < c:
        raise InputError(f"{where}.inertia_kg_m2", "a rigid body's moments (the two smaller add up to the largest)",
                         inertia)
    com = obj.get("com_m")
    if not (isinstance(com, list) and len(com) == 2 and all(_number(v) and abs(v) < 0.2 for v in com)):
        raise InputError(f"{where}.com_m", "two numbers [m], each within 0.2 m: (anterior, superior) from the "
                         "C0-C2 hinge", com)
    un = obj.get("upper_neck")
    if not isinstance(un, Mapping):
        raise InputError(f"{where}.upper_neck", "an object (model, flexion_deg_at_Nm, extension_deg_at_Nm, "
                         "tested_moment_Nm, damping_Nms_per_rad)", un)
    unknown = sorted(set(un) - set(UPPER_NECK_KEYS))
    if unknown:
        raise InputError(f"{where}.upper_neck.{unknown[0]}", f"one of {UPPER_NECK_KEYS}", unknown[0])
    if un.get("model") != "bilinear":
        raise InputError(f"{where}.upper_neck.model", "'bilinear'", un.get("model"))
    damping = un.get("damping_Nms_per_rad", 0.0)
    if not (_number(damping) and damping >= 0):
        raise InputError(f"{where}.upper_neck.damping_Nms_per_rad", "a number >= 0 [N m s/rad]", damping)
    tested = un.get("tested_moment_Nm")
    if not (_number(tested) and tested > 0):
        raise InputError(f"{where}.upper_neck.tested_moment_Nm", "a positive moment [N m]", tested)
    neck = UpperNeck(_curve(un.get("flexion_deg_at_Nm"), f"{where}.upper_neck.flexion_deg_at_Nm"),
                     _curve(un.get("extension_deg_at_Nm"), f"{where}.upper_neck.extension_deg_at_Nm"),
                     float(damping), float(tested))
    return Head(float(mass), tuple(float(v) for v in inertia), tuple(float(v) for v in com), neck)  # type: ignore


def head_loads0(chain: Chain, head: Head) -> np.ndarray:
    """Row-0 loads (n, 3): the head's static wrench on the top vertebra at its load point (paper axes: x2 posterior)."""
    weight = head.mass * STANDARD_GRAVITY
    return top_loads(len(chain.levels), (0.0, -weight, head.com[0] * weight))


def build_head_neck_spec(chain: Chain, head: Head, *, name: str = "head_neck") -> mujoco.MjSpec:
    """The MjSpec of a head on ``chain`` with T1 on driven joints (module docstring)."""
    spec = build_chain_spec(chain, head_loads0(chain, head), name=name)
    spec.option.gravity = [0.0, 0.0, -STANDARD_GRAVITY]
    for key in list(spec.keys):
        spec.delete(key)
    t1 = spec.body(chain.vertebrae[0])
    t1.mass, t1.inertia, t1.explicitinertial = 1.0, [1e-2, 1e-2, 1e-2], True
    for joint, kind, axis in zip(BASE_JOINTS, (mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_SLIDE,
                                               mujoco.mjtJoint.mjJNT_HINGE), ([1, 0, 0], [0, 0, 1], [0, 1, 0]),
                                 strict=True):
        t1.add_joint(name=joint, type=kind, axis=axis, armature=BASE_ARMATURE)
    top = spec.body(chain.vertebrae[-1])
    hinge = spec.site(f"{params.level_prefix(len(chain.levels))}load_point")
    body = top.add_body(name=HEAD_BODY, pos=list(hinge.pos))
    body.mass, body.inertia, body.explicitinertial = head.mass, list(head.inertia), True
    body.ipos = [head.com[0], 0.0, head.com[1]]
    body.add_joint(name=HEAD_JOINT, type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    body.add_site(name=OC_SITE, pos=[0.0, 0.0, 0.0], size=[0.003, 0, 0])
    body.add_geom(name="head_shape", type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=[0.095, 0.075, 0.1],
                  pos=[head.com[0], 0.0, head.com[1]], contype=0, conaffinity=0, density=0, rgba=[0.9, 0.8, 0.7, 0.4])
    spec.add_numeric(name=HEAD_MARKER, data=[head.mass, *head.inertia, *head.com])
    spec.add_numeric(name=UPPER_NECK, data=head.upper_neck.row())
    spec.add_numeric(name=PULSE_TABLE, data=np.zeros(PULSE_TABLE_HEADER + PULSE_ROW * PULSE_TABLE_ROWS))
    spec.add_key(name="home", qpos=[0.0] * len(spec.joints))
    return spec


def read_head(model: mujoco.MjModel) -> Head | None:
    """The head a head–neck scene carries (None: not a head–neck scene)."""
    try:
        h = model.numeric(HEAD_MARKER).data
        un = model.numeric(UPPER_NECK).data
    except KeyError:
        return None
    return Head(float(h[0]), (float(h[1]), float(h[2]), float(h[3])), (float(h[4]), float(h[5])),
                UpperNeck.of_row(un))


def head_neck_description(chain_obj: Mapping[str, Any], head_obj: Mapping[str, Any]) -> dict[str, Any]:
    """The shipped head–neck description (``assets/head_neck.json``) from a chain description and a head object.

    The chain's polynomial facets become their osculating circles at the initial contact
    (:func:`mjjoint.scene.chain.osculating_chain`: exact facet kinematics without followers, docs/CHAIN.md §7) and
    the slack rule is on (MODEL.md §5): with the smooth polynomials the component model's elements push where a
    ligament cannot, and the shipped NBDL run diverges at 110 ms (docs/VALIDATION.md).
    """
    head = {k: v for k, v in head_obj.items() if k != "schema"}
    out = {**osculating_chain(chain_obj), "slack": True, "head": head}
    out["description"] = ("Head-neck chain for impact runs (issue 14): " + str(chain_obj.get("description", ""))
                          + " Facets replaced by their osculating circles at the initial contact; slack rule on; "
                          "head and lumped C0-C2 from mjjoint/data/neck/head.json (sources in its README).")
    return out


def write_head_neck_scene(chain: Chain, head: Head, path: str | Path, *, name: str = "head_neck",
                          header: str = "") -> mujoco.MjModel:
    """Build the head–neck scene, write it to ``path`` (complete or not at all) and return it reloaded."""
    xml = scene_xml(build_head_neck_spec(chain, head, name=name), header)
    model = mujoco.MjModel.from_xml_string(xml)
    write_text_atomic(Path(path), xml)
    return model
