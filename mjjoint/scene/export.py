"""Export the joint description (MODEL.md §11) from a compiled scene.

The scene is the source of truth (DESIGN.md §3): :func:`export_joint` reads every
number the reference solver needs from the compiled model (float64), so the
reference solves exactly the model the engine simulates. Points come from the
sites (T1 points in T1's frame, C7 points rotated from C7's body frame, which is
parallel to T1's at the home state, into the C7 facet frame), the law constants and
element kinds from the element tendons' user data, the rest from custom numerics.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from mjjoint.errors import MjjointError
from mjjoint.model.geometry import from_mj, rot
from mjjoint.model.inertials import COM_KEY, INERTIA_KEY, MASS_KEY, Inertial, disc_centre
from mjjoint.model.joint import Joint, parse_joint
from mjjoint.scene import params
from mjjoint.scene.configure import a1_actuator
from mjjoint.scene.facets import curve_from_row
from mjjoint.scene.params import FORM_CODE, MODEL_CODE, SceneError, U

__all__ = ["check_scene", "export_chain", "export_inertial", "export_joint"]

_MODEL_NAME = {v: k for k, v in MODEL_CODE.items()}
_FORM_NAME = {v: k for k, v in FORM_CODE.items()}


def _site(model: mujoco.MjModel, name: str) -> int:
    try:
        return model.site(name).id
    except KeyError:
        raise SceneError(f"scene has no site '{name}'") from None


def _body(model: mujoco.MjModel, name: str) -> int:
    try:
        return model.body(name).id
    except KeyError:
        raise SceneError(f"scene has no body '{name}'") from None


def _finite(values: np.ndarray, what: str) -> None:
    if not np.all(np.isfinite(values)):
        raise SceneError(f"{what} holds a non-finite number: {np.asarray(values).tolist()}")


def _named(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str, what: str, note: str = "") -> int:
    idx = mujoco.mj_name2id(model, kind, name)
    if idx < 0:
        raise SceneError(f"scene has no {what} '{name}'" + (f" ({note})" if note else ""))
    return idx


def _element_law(model: mujoco.MjModel, t: int) -> dict[str, Any] | None:
    """The ``law`` object (MODEL.md §11, §18; SI) of element tendon ``t`` with a law through failure, or None (Eq
    2.1 by its constants: a scene without the law block, or law kind 0)."""
    if model.nuser_tendon < params.NUSER_LAW:
        return None
    row = model.tendon_user[t]
    kind = int(row[params.L["law_kind"]])
    if kind == params.LAW_CODE["eq21"]:
        return None
    if kind != params.LAW_CODE["ligament_failure"]:
        raise SceneError(f"tendon '{model.tendon(t).name}': user law_kind {row[params.L['law_kind']]:g} is none of "
                         f"{params.LAW_CODE}")
    return {"kind": "ligament_failure", **{name: float(row[params.L[name]]) for name in params.LAW_PARAMETERS}}


def _own_model(model: mujoco.MjModel, t: int) -> str | None:
    """The own element model (MODEL.md §11) of element tendon ``t``, or None: the scene's (a scene without the law
    block, or code 0)."""
    if model.nuser_tendon < params.NUSER_LAW:
        return None
    code = model.tendon_user[t, params.L["element_model"]]
    names = {c: name for name, c in params.OWN_MODEL_CODE.items()}
    if code not in names:
        raise SceneError(f"tendon '{model.tendon(t).name}': user element_model {code:g} is none of "
                         f"{params.OWN_MODEL_CODE}")
    return names[code]


def _check_row(model: mujoco.MjModel, t: int, prefix: str) -> None:
    """The element parameter row of tendon ``t`` (:data:`mjjoint.scene.params.USER`), named ``{prefix}elem{id}``."""
    name = model.tendon(t).name
    row = model.tendon_user[t]
    _finite(row, f"tendon '{name}': user data")
    layout = f"the {params.NUSER} numbers of mjjoint.scene.params.USER ({', '.join(params.USER)})"
    eid = int(row[U["id"]])
    if name != f"{prefix}{params.TENDON_PREFIX}{eid}":
        raise SceneError(f"tendon '{name}': user data must hold {layout}; its id {row[U['id']]:g} "
                         f"does not match the name (expected '{prefix}{params.TENDON_PREFIX}{eid}')")
    bad = [f for f in ("kappa", "u_x", "u_y") if row[U[f]] not in (-1.0, 1.0)]
    spring = model.tendon_lengthspring[t, 0]
    if bad or not row[U["L0"]] > 0 or not abs(row[U["L0"]] - spring) <= 1e-9 * spring:
        raise SceneError(f"tendon '{name}': user data must hold {layout}; found kappa = {row[U['kappa']]:g}, "
                         f"u = ({row[U['u_x']]:g}, {row[U['u_y']]:g}), L0 = {row[U['L0']]:g} against "
                         f"springlength {spring:g} (too few numbers are padded with zeros by MuJoCo)")


def check_scene(model: mujoco.MjModel, superior: str = "C7", prefix: str = "") -> None:
    """Raise :class:`~mjjoint.scene.params.SceneError` naming what a scene (or one level of a chain) lacks.

    Checks the options numeric, the element tendons (user data of the right layout
    and finite, two end sites of the right names, a tendon for every pair of element
    sites, the A1 actuator where the scene has any, the element-name text), the load and facet sites, the
    facet tendon and numerics (sizes, finite values, curve encoding), the joints,
    the ``home`` keyframe, and the mass and inertia of the moving body.
    ``prefix`` and ``superior`` name a chain level's objects (:func:`export_chain`).
    """
    p = prefix
    opts = params.numeric(model, "mjjoint_options", len(params.OPTIONS))
    _finite(opts, "custom numeric 'mjjoint_options'")
    if int(opts[0]) != params.SCHEMA_VERSION:
        raise SceneError(f"mjjoint_options version {opts[0]} (this mjjoint reads {params.SCHEMA_VERSION})")
    if int(opts[1]) not in _MODEL_NAME or int(opts[3]) not in _FORM_NAME:
        raise SceneError(f"custom numeric 'mjjoint_options' {opts.tolist()}: element model must be one of "
                         f"{_MODEL_NAME} and velocity form one of {_FORM_NAME}")
    if model.nuser_tendon not in (params.NUSER, params.NUSER_LAW):
        raise SceneError(f"nuser_tendon must be {params.NUSER} (the element parameters) or {params.NUSER_LAW} (with "
                         f"the law block of a law through failure), it is {model.nuser_tendon}")
    tendons = params.level_tendons(model, p)
    if not tendons:
        raise SceneError(f"scene has no element tendon '{p}{params.TENDON_PREFIX}*' (tendon user data with an id > 0)")
    names = {model.tendon(t).name for t in tendons}
    for s in range(model.nsite):
        site = model.site(s).name
        head = f"{p}t1_{params.TENDON_PREFIX}"
        if site.startswith(head) and f"{p}{params.TENDON_PREFIX}{site[len(head):]}" not in names:
            tag = f"{p}{params.TENDON_PREFIX}{site[len(head):]}"
            raise SceneError(f"scene has no element tendon '{tag}' (its site '{site}' is there)")
    with_a1 = any(a1_actuator(model, t) >= 0 for t in params.element_tendons(model))
    for t in tendons:
        _check_row(model, t, p)
        name = model.tendon(t).name
        eid = int(model.tendon_user[t, U["id"]])
        adr, num = model.tendon_adr[t], model.tendon_num[t]
        want = (f"{p}t1_{params.TENDON_PREFIX}{eid}", f"{p}c7_{params.TENDON_PREFIX}{eid}")
        for end, wanted in zip((adr, adr + num - 1), want, strict=True):
            if model.wrap_type[end] != mujoco.mjtWrap.mjWRAP_SITE or \
                    model.site(model.wrap_objid[end]).name != wanted:
                raise SceneError(f"tendon '{name}' must run from site '{want[0]}' to site '{want[1]}'")
        if with_a1 and a1_actuator(model, t) < 0:
            raise SceneError(f"scene has no actuator 'A1_{name}' (constant A1 of tendon '{name}'; a scene has "
                             f"one for every element tendon or none)")
        _named(model, mujoco.mjtObj.mjOBJ_TEXT, f"mjjoint_{name}", "custom text",
               f"the element name of tendon '{name}'")
    for site in ("load_point", "t1_facet", "t1_facet_centre", "c7_facet_centre"):
        _site(model, p + site)
    _named(model, mujoco.mjtObj.mjOBJ_TENDON, f"{p}facet_gap", "tendon")
    for name, size in (("mjjoint_alpha", 1), ("mjjoint_initial", 3), ("mjjoint_facet_gap", 2)):
        _finite(params.numeric(model, p + name, size), f"custom numeric '{p}{name}'")
    _finite(params.numeric(model, "mjjoint_loads0", 3 * (params.chain_levels(model) or 1)),
            "custom numeric 'mjjoint_loads0'")
    for name in (f"{p}mjjoint_t1_facet", f"{p}mjjoint_c7_facet"):
        row = params.numeric(model, name)
        _finite(row, f"custom numeric '{name}'")
        try:
            curve_from_row(row, name)
        except MjjointError as exc:
            raise SceneError(f"custom numeric {exc}") from None
    follower = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{superior}_follower") >= 0
    facet_eqs = ("facet_y23", "facet_t1", "facet_c7", "facet_y32", "facet_h", "facet_weld") if follower else ("facet",)
    if follower:
        _named(model, mujoco.mjtObj.mjOBJ_TENDON, f"{p}facet_normal_gap", "tendon",
               f"the facet gap h of the polynomial facets' follower body '{superior}_follower'")
    for eq in facet_eqs:
        _named(model, mujoco.mjtObj.mjOBJ_EQUALITY, p + eq, "equality",
               "the facet constraint" + (f" of the polynomial facets' follower body '{superior}_follower'"
                                         if follower else " of the circular facets"))
    for joint in (f"{superior}_x", f"{superior}_z", f"{superior}_rot"):
        _named(model, mujoco.mjtObj.mjOBJ_JOINT, joint, "joint")
    _named(model, mujoco.mjtObj.mjOBJ_KEY, "home", "keyframe", "the section 5.1 state")
    b = _body(model, superior)
    if not model.body_mass[b] > 0.0:
        raise SceneError(f"body '{superior}' must have a positive mass, it has {model.body_mass[b]}")
    if not np.all(model.body_inertia[b] > 0.0):
        raise SceneError(f"body '{superior}' must have a positive inertia, it has {model.body_inertia[b].tolist()}")


def _text(model: mujoco.MjModel, name: str) -> str:
    tid = _named(model, mujoco.mjtObj.mjOBJ_TEXT, name, "custom text")
    adr, size = model.text_adr[tid], model.text_size[tid]
    return bytes(model.text_data[adr:adr + size - 1]).decode()


def export_joint(model: mujoco.MjModel, superior: str = "C7", prefix: str = "", *,
                 inertial: bool = True) -> dict[str, Any]:
    """The joint description (MODEL.md §11, SI, ``c7_points_frame = c7_facet``) of a scene.

    ``superior`` and ``prefix`` select one level of a chain scene (:func:`export_chain`);
    its T1-side points are then in its level frame. With ``inertial`` the description holds
    C7's mass properties (MODEL.md §11.1: mass, the moment about the plane normal, MuJoCo Y,
    and the mass centre in the C7 frame), which the dynamic reference needs.
    A scene built from a joint whose
    ``calibration.fitted_on`` names data sets carries them (text :data:`~mjjoint.scene.params.FITTED_ON`)
    and gives them back as ``calibration.fitted_on``.

    Raises
    ------
    SceneError
        If the model is not a valid mjjoint scene (:func:`check_scene`).
    """
    p = prefix
    check_scene(model, superior, p)
    opts = params.numeric(model, "mjjoint_options")
    alpha = float(params.numeric(model, f"{p}mjjoint_alpha")[0])
    x23, x32, gamma = (float(v) for v in params.numeric(model, f"{p}mjjoint_initial"))
    m0t = rot(alpha + gamma).T
    c7 = _body(model, superior)
    if not np.allclose(model.body_quat[c7], [1, 0, 0, 0], atol=0.0, rtol=0.0):
        raise SceneError(f"body '{superior}' must be parallel to T1 at the home state (quat 1 0 0 0)")

    def c7_point(site: str) -> list[float]:
        sid = _site(model, site)
        if model.site_bodyid[sid] != c7:
            raise SceneError(f"site '{site}' must belong to body '{superior}'")
        return (m0t @ from_mj(model.site_pos[sid])).tolist()

    def t1_point(site: str) -> list[float]:
        return from_mj(model.site_pos[_site(model, site)]).tolist()

    elements = []
    for t in params.level_tendons(model, p):
        u = model.tendon_user[t]
        eid = int(u[U["id"]])
        name = model.tendon(t).name
        e: dict[str, Any] = {
            "id": eid,
            "name": _text(model, f"mjjoint_{name}"),
            "kind": "tension" if u[U["kappa"]] > 0 else "compression",
            "t1_point": t1_point(f"{p}t1_{params.TENDON_PREFIX}{eid}"),
            "c7_point": c7_point(f"{p}c7_{params.TENDON_PREFIX}{eid}"),
            "initial_force": "static" if u[U["initial_mode"]] == 0 else float(u[U["preload"]]),
        }
        law = _element_law(model, t)
        if law is None:
            e["constants"] = [float(c) for c in u[U["A1"]:U["A5"] + 1]]
        else:
            e["law"] = law
        own = _own_model(model, t)
        if own is not None:
            e["element_model"] = own
        if u[U["sign_x"]] != 0:
            e["component_signs"] = [int(u[U["sign_x"]]), int(u[U["sign_y"]])]
        tested = f"mjjoint_{name}{params.TESTED_SUFFIX}"
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, tested) >= 0:
            rng = params.numeric(model, tested, 2)
            _finite(rng, f"custom numeric '{tested}'")
            if not rng[0] < rng[1]:
                raise SceneError(f"custom numeric '{tested}' must hold [lo, hi] with lo < hi, it holds "
                                 f"{rng.tolist()}")
            e["tested_range"] = [float(v) for v in rng]
        elements.append(e)
    out: dict[str, Any] = {
        "schema": "eddy-c7t1-joint/1",
        "units": "N-m-s",
        "alpha_rad": alpha,
        "t1_facet_origin": t1_point(f"{p}t1_facet"),
        "c7_load_point": c7_point(f"{p}load_point"),
        "c7_points_frame": "c7_facet",
        "facets": {
            "t1": curve_from_row(params.numeric(model, f"{p}mjjoint_t1_facet"), "mjjoint_t1_facet").to_json(),
            "c7": curve_from_row(params.numeric(model, f"{p}mjjoint_c7_facet"), "mjjoint_c7_facet").to_json(),
        },
        "element_model": _MODEL_NAME[int(opts[1])],
        "trig": "exact",
        "velocity": {"enabled": bool(opts[2]), "scheme": "implicit", "form": _FORM_NAME[int(opts[3])]},
        "slack": bool(opts[4]),
        "initial": {"x23": x23, "x32": x32, "gamma": gamma, "reference": "section_5_1"},
        "elements": elements,
    }
    if inertial:
        out["inertial"] = _planar_inertial(model, c7, m0t, superior)
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, params.FITTED_ON) >= 0:
        out["calibration"] = {"fitted_on": _text(model, params.FITTED_ON).split(params.FITTED_ON_SEPARATOR)}
    return out


def _planar_inertial(model: mujoco.MjModel, body: int, m0t: np.ndarray, name: str) -> dict[str, Any]:
    """MODEL.md §11.1's ``inertial`` of the moving body: its mass, its moment about MuJoCo Y (the plane normal)
    and its mass centre in the C7 facet frame (``m0t``: inertial to C7 frame components at home)."""
    b = model.body(body)
    if not np.allclose(b.iquat, [1.0, 0.0, 0.0, 0.0], rtol=0.0, atol=1e-12):
        raise SceneError(f"body '{name}': its inertial must be aligned with the body (quat 1 0 0 0, principal "
                         f"moments about X Y Z), it is turned by quat {b.iquat.tolist()}")
    return {"mass": float(b.mass[0]), "inertia": float(b.inertia[1]), "com": (m0t @ from_mj(b.ipos)).tolist()}


def _angle_y(quat: np.ndarray) -> float:
    """Angle of a rotation about MuJoCo +Y (= paper CCW) from its quaternion."""
    return 2.0 * math.atan2(float(quat[2]), float(quat[0]))


def export_inertial(model: mujoco.MjModel, body: str, joint: Joint) -> Inertial:
    """The mass properties of a level's moving body ``body`` (:class:`mjjoint.model.inertials.Inertial`).

    The centre of mass is given back relative to the level's
    :func:`~mjjoint.model.inertials.disc_centre`, as the scenes place it.

    Parameters
    ----------
    model : mujoco.MjModel
    body : str
        The moving body (``C7``, or a chain's vertebra).
    joint : Joint
        Its level (:func:`export_joint`, parsed).

    Raises
    ------
    SceneError
        If the body's principal axes are not its own (an ``<inertial quat>`` or ``fullinertia``
        the description cannot state).
    """
    b = model.body(_body(model, body))
    if not np.allclose(b.iquat, [1.0, 0.0, 0.0, 0.0], rtol=0.0, atol=1e-12):
        raise SceneError(f"body '{body}': its inertial must be aligned with the body (quat 1 0 0 0, principal "
                         f"moments about X Y Z), it is turned by quat {b.iquat.tolist()}")
    o3 = from_mj(b.pos)
    offset = from_mj(b.ipos) + o3 - disc_centre(joint, o3)
    return Inertial(float(b.mass[0]), tuple(float(v) for v in b.inertia),  # type: ignore[arg-type]
                    (float(-offset[0]), float(offset[1])), "the scene")


def export_chain(model: mujoco.MjModel) -> dict[str, Any]:
    """The chain description (``eddy-chain/1``, docs/CHAIN.md §2, SI) of a chain scene.

    Each level is :func:`export_joint` of its prefix (``L{k}_``) and moving body; its
    ``frame`` is read from the fixed body ``L{k}_frame`` (absent: the inferior
    vertebra's frame itself). Vertebra names are the body names; every moving vertebra
    carries its compiled mass properties (``mass_kg``, ``inertia_kg_m2``, ``com_m``:
    :func:`export_inertial`), and every level the planar ``inertial`` of its superior
    vertebra (MODEL.md §11.1) that the reference's dynamic chain solver reads.

    Raises
    ------
    SceneError
        If the model is not a valid chain scene.
    """
    n = params.chain_levels(model)
    if n is None:
        raise SceneError(f"not a chain scene (no custom numeric '{params.CHAIN_MARKER}')")
    names = [model.body(model.site_bodyid[_site(model, f"{params.level_prefix(1)}t1_facet")]).name]
    levels = []
    vertebrae: list[dict[str, Any]] = [{"name": names[0]}]
    turn = 0.0
    for k in range(1, n + 1):
        p = params.level_prefix(k)
        superior = model.body(model.site_bodyid[_site(model, f"{p}load_point")]).name
        inferior = model.body_parentid[_body(model, superior)]
        frame = {"origin": [0.0, 0.0], "angle_rad": 0.0}
        if model.body(inferior).name == f"{p}frame":
            origin = rot(turn).T @ from_mj(model.body_pos[inferior])
            frame = {"origin": origin.tolist(), "angle_rad": _angle_y(model.body_quat[inferior]) - turn}
            inferior = model.body_parentid[inferior]
        if model.body(inferior).name != names[-1]:
            raise SceneError(f"level {k}: body '{superior}' must stand on vertebra '{names[-1]}' (or on its "
                             f"'{p}frame'), it stands on '{model.body(inferior).name}'")
        joint = export_joint(model, superior, p)  # with its planar `inertial`, for the dynamic reference
        inertial = export_inertial(model, superior, parse_joint(joint))
        vertebrae.append({"name": superior, MASS_KEY: inertial.mass, INERTIA_KEY: list(inertial.inertia),
                          COM_KEY: list(inertial.com)})
        levels.append({"name": _text(model, f"{p}{params.LEVEL_NAME}"), "inferior": names[-1], "superior": superior,
                       "frame": frame, **joint})
        names.append(superior)
        turn = joint["alpha_rad"] + joint["initial"]["gamma"]
    physics = {key: levels[0][key] for key in ("element_model", "trig", "velocity", "slack")}
    return {"schema": "eddy-chain/1", "units": "N-m-s", **physics, "vertebrae": vertebrae, "levels": levels}
