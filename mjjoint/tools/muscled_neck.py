"""Build the muscled head–neck description ``assets/head_neck_muscle.json`` and its scene (``.xml``).

The description is the physiological neck's (``assets/head_neck_physio.json``, written by
``python -m mjjoint.tools.neck_levels``; read here, so that a regenerated physiological neck carries over when this
is run again) with a ``muscles`` object (:mod:`mjjoint.scene.muscles`): the 72 muscles of HYOID 1.2
(``mjjoint/data/neck/muscles/hyoid12.json``, Mortensen et al. 2018), reduced to the sagittal plane as 36 pairs.
docs/CHAIN.md §10 states every step; in short:

1. **The source's pose.** Every OpenSim body's frame in the model's default pose (the joints' offset frames composed
   at zero coordinates, :func:`hyoid_pose`); every path point in the thorax's (ground's) axes.
2. **Anchors.** Each mjjoint body takes its points relative to one anatomical point that both models have
   (:data:`ANCHORS`): a vertebra C2…C7 its upper joint centre (HYOID's joint to the vertebra above, placed in the
   vertebra below; mjjoint's load point of the level whose superior vertebra it is, where the next level stands), C1
   the C1–C2 joint (mjjoint's ``c1_rot``), the head the C0–C1 joint (``head_rot``); T1 has no load point and is
   anchored at C7's anchor less the source's C7-to-T1 joint offset. A point's offset from its body's anchor is kept
   in the source's millimetres (not scaled: the moment arms about each joint are the source's) in the sagittal
   plane (its lateral coordinate dropped), and the point is written in its body's MuJoCo frame at home.
3. **Pairs.** The left and right muscles of a pair (mirror images but for three points within 1.21 mm) become one
   actuator: peak force the sum of the two, path points the mean of their two projections.
4. **Millard 2012 → MuJoCo.** MuJoCo's muscle has a rigid tendon and no pennation. Each fibre's force along the
   tendon is ``F_max cos α0`` at optimal length, so ``F_0 = (F_max,R + F_max,L) cos α0``; with the tendon rigid,
   ``L_M cos α = L_MT − ℓ_s``, and pennation is taken constant (``α = α0``), so ``L_0 = ℓ_o cos α0`` and
   ``L_T = ℓ_s``. The sagittal path at home is not the source's 3-D path at its default pose; both ``L_0`` and
   ``L_T`` are scaled by the ratio of the two lengths, so that every muscle's scaled length at rest is the
   source's. Shape: :data:`SHAPE` (with its sources).

``python -m mjjoint.tools.muscled_neck`` writes the description, then builds the scene as ``mjjoint chain
assets/head_neck_muscle.json --out assets/head_neck_muscle.xml`` does (the same function and header);
``tests/tools/test_muscled_neck.py`` checks that the shipped ones are what this gives.
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from scipy.optimize import lsq_linear

from mjjoint.output.files import write_text_atomic
from mjjoint.resources import data_path
from mjjoint.scene.chain import parse_chain
from mjjoint.scene.head_neck import (
    C1_JOINT,
    HEAD_JOINT,
    build_head_neck_spec,
    head_neck_header,
    parse_head,
    write_head_neck_scene,
)
from mjjoint.scene.muscles import muscle_bodies, parse_muscles, read_muscles

MUSCLE_FILE = "neck/muscles/hyoid12.json"
NECK_SCENE, MUSCLE_SCENE, MUSCLE_XML = "head_neck_physio.json", "head_neck_muscle.json", "head_neck_muscle.xml"

SHAPE = {
    "lmin": 0.4441,
    "lmax": 1.8123,
    "vmax": 10.0,
    "fpmax": 0.817,
    "fvmax": 1.4,
    "source": (
        "lmin, lmax: the zero points of every HYOID 1.2 muscle's active force-length curve "
        "(min_norm_active_fiber_length 0.4441, max_norm_active_fiber_length 1.8123, hyoid12.json; MuJoCo's bump has "
        "the same ends and peak, not Millard's shallow ascending limb). vmax: 10 optimal lengths/s, the "
        "max_contraction_velocity that OpenSim's Millard2012EquilibriumMuscle uses when the model file does not set "
        "it (HYOID 1.2 does not); MuJoCo's default 1.5 L0/s would take all active force away at 1.5 L0/s of "
        "shortening, and in the NBDL 15 g event the head turns at up to ~25 rad/s, which shortens a flexor of "
        "20-50 mm moment arm at 0.5-1.2 m/s, 5-15 L0/s. fvmax: 1.4, Millard's default eccentric force multiplier "
        "(max_eccentric_velocity_force_multiplier). fpmax: 0.817 F0 so that MuJoCo's passive curve "
        "(mjjoint_reference/law/muscle.py) reaches 1 F0 at 1.7 L0, where Millard's default fibre force-length curve "
        "does (strain_at_one_norm_force 0.7)."),
}
"""MuJoCo's shape constants of every muscle, converted from Millard 2012's curves (its ``source`` says how)."""

TIME_CONSTANTS_S = [0.01, 0.04]
"""Activation and deactivation time constants [s]: OpenSim's Millard2012EquilibriumMuscle defaults (not set in the
file), which are also MuJoCo's."""

ACTIVATION = {
    "baseline": 0.05,
    "reflex": {
        "delay_s": 0.024,
        "stretch_gain": 50.0,
        "threshold": 0.01,
        "source": (
            "delay: 24.0 ms (SE 1.7), the shortest neck-muscle latency of Aoki et al. 2001 (Exp Brain Res 140(1): "
            "20-24, 'Neck muscle responses to abrupt vertical acceleration in the seated human'): the "
            "sternocleidomastoids' first response from the onset of head acceleration, unchanged with the head held "
            "by a collar (a vestibular latency), used here as the loop delay of a muscle-spindle stretch reflex: an "
            "assumption. threshold: 0.01 L0 of stretch, this project's choice (no source): without one the delayed "
            "reflex is unstable at rest (gain 3: the head drifts 16 deg in 2 s at rest; with it, rest stays rest). "
            "gain: CALIBRATED on the NBDL 15 g mean pulse only (docs/CHAIN.md section 10), over the grid 0, 3, 10, "
            "50 at co-contraction 0.05 and 0, 10 at 0.1 (threshold 0.01 at every point): no point of it keeps the "
            "run valid past 82.0 ms (the C7-T1 posterior longitudinal ligament's shear leaves its law's rising "
            "branch first, at every point); 50 puts the head nearest the volunteers' mean at 120 and 150 ms (0.6 "
            "and 0.9 deg off)"),
    },
    "source": (
        "baseline: the co-contraction level every muscle's own baseline is balanced around (balance); 0.05, the "
        "lowest level tried whose start is stable (0 and 0.02 are not: the passive neck's rest is unstable) and one "
        "of the two whose start the continuation reaches (0.15, 0.2 and 0.3 fail it); chosen on the NBDL 15 g "
        "mean pulse with the gain (docs/CHAIN.md section 10)"),
}
"""The activation block (docs/CHAIN.md §10 says what is calibrated and on what)."""

BALANCE_RULE = ("each muscle's baseline: least squares nearest the co-contraction level activation.baseline, each "
                "in [0, 1], with the muscles' net moments at home about C0-C1 and C1-C2 equal to the moments that "
                "hold the head and C1 upright (their weights'; the hinges carry no preload in a muscled scene); "
                "residual_moments_Nm: what is left at C0-C1, C1-C2")
"""How the builder sets every muscle's baseline (:func:`balanced_baselines`)."""

ANCHORS = {  # mjjoint body -> (the source's joint whose parent-side location is the anchor, its body)
    **{f"C{k}": (f"aux{k}jnt", f"cerv{k}") for k in range(2, 8)},
    "C1": ("aux2jnt", "cerv2"),
    "head": ("aux1jnt", "cerv1"),
}
"""Each body's anchor in the source: the location of the named joint in the named (parent) body."""


def _rotation(orientation: list[float]) -> np.ndarray:
    """OpenSim's body-fixed X-Y-Z rotation of an offset frame's ``orientation`` [rad]."""
    out = np.eye(3)
    for axis, angle in enumerate(orientation):
        c, s = math.cos(angle), math.sin(angle)
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        r = np.eye(3)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        out = out @ r
    return out


def hyoid_pose(source: dict[str, Any]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Every body's (origin, rotation) in the ground's axes at the default pose: each joint's child frame on its
    parent frame (zero coordinates), the offset frames as transcribed."""
    pose = {"ground": (np.zeros(3), np.eye(3))}
    for joint in source["joints"]:
        parent, child = joint["parent_offset"], joint["child_offset"]
        origin, rot = pose[parent["body"]]
        frame_rot = rot @ _rotation(parent["orientation_rad"])
        frame = origin + rot @ np.array(parent["translation_m"])
        child_rot = frame_rot @ _rotation(child["orientation_rad"]).T
        pose[child["body"]] = (frame - child_rot @ np.array(child["translation_m"]), child_rot)
    return pose


def _sagittal(point: np.ndarray) -> np.ndarray:
    """(anterior, superior) of a point in OpenSim's axes (x anterior, y superior): its lateral z dropped."""
    return point[:2].copy()


def _anchors(source: dict[str, Any], pose, model: mujoco.MjModel, data: mujoco.MjData, chain_top: int
             ) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per mjjoint body its anchor in the source (sagittal, ground axes) and in mjjoint (world X, Z at home)."""
    joints = {j["name"]: j for j in source["joints"]}

    def source_point(joint: str, body: str) -> np.ndarray:
        origin, rot = pose[body]
        return _sagittal(origin + rot @ np.array(joints[joint]["parent_offset"]["translation_m"]))

    def site(name: str) -> np.ndarray:
        return data.site_xpos[model.site(name).id][[0, 2]].copy()

    out = {}
    for body, (joint, parent) in ANCHORS.items():
        if body == "C1":
            target = data.xpos[model.body("C1").id][[0, 2]].copy()
        elif body == "head":
            target = data.xpos[model.body("head").id][[0, 2]].copy()
        else:
            target = site(f"L{chain_top - int(body[1]) + 2}_load_point")
        out[body] = (source_point(joint, parent), target)
    c7_source, c7_target = out["C7"]
    t1_source = source_point("auxt1jnt", "spine")
    out["T1"] = (t1_source, c7_target + (t1_source - c7_source))
    return out


def _path_length(points: list[np.ndarray]) -> float:
    return float(sum(np.linalg.norm(b - a) for a, b in itertools.pairwise(points)))


def _pair_entry(right: dict, left: dict, pose, anchors, model, data) -> dict[str, Any]:
    """One sagittal muscle from a left-right pair (module docstring, steps 2-4)."""
    world = {side["side"]: [pose[p["opensim_body"]][0] + pose[p["opensim_body"]][1] @ np.array(p["location_m"])
                            for p in side["path"]] for side in (right, left)}
    path, points_world = [], []
    for k, point in enumerate(right["path"]):
        body = point["body"]
        projected = 0.5 * (_sagittal(world["right"][k]) + _sagittal(world["left"][k]))
        source_anchor, target_anchor = anchors[body]
        at = target_anchor + (projected - source_anchor)  # world (X, Z) at home
        b = model.body(body).id
        local = data.xmat[b].reshape(3, 3).T @ (np.array([at[0], 0.0, at[1]]) - data.xpos[b])
        path.append({"body": body, "pos_m": [float(local[0]), float(local[2])]})
        points_world.append(np.array([at[0], at[1]]))
    ratio = _path_length(points_world) / _path_length(world["right"])
    cos_pennation = math.cos(right["pennation_angle_at_optimal_rad"])
    force = (right["max_isometric_force_N"] + left["max_isometric_force_N"]) * cos_pennation
    return {
        "name": right["pair"],
        "peak_force_N": force,
        "optimal_length_m": ratio * right["optimal_fiber_length_m"] * cos_pennation,
        "tendon_length_m": ratio * right["tendon_slack_length_m"],
        "path": path,
        "source": {"muscles": [right["name"], left["name"]],
                   "max_isometric_force_N": [right["max_isometric_force_N"], left["max_isometric_force_N"]],
                   "optimal_fiber_length_m": right["optimal_fiber_length_m"],
                   "tendon_slack_length_m": right["tendon_slack_length_m"],
                   "pennation_angle_at_optimal_rad": right["pennation_angle_at_optimal_rad"],
                   "sagittal_to_source_length": ratio},
    }


def balanced_baselines(neck: dict[str, Any], muscles: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """Every muscle's baseline activation: as near the co-contraction level ``activation.baseline`` as they can be
    (least squares, each in [0, 1]) with the muscles' net moments at home about the C0–C1 and C1–C2 hinges those
    that hold the head and C1 upright (the moments of their weights, which the passive scenes' hinges carry as a
    preload: docs/CHAIN.md §8, §10); returns the baselines and the residual moments [N·m]."""
    chain, head = parse_chain(neck), parse_head(neck["head"])
    bodies = muscle_bodies(chain.vertebrae, head.upper_neck.atlas is not None)
    model = build_head_neck_spec(chain, head, muscles=parse_muscles(muscles, bodies)).compile()
    data = mujoco.MjData(model)
    ids = read_muscles(model).actuators
    dofs = [int(model.jnt_dofadr[model.joint(j).id]) for j in (HEAD_JOINT, C1_JOINT)]

    def moments(act: np.ndarray) -> np.ndarray:
        data.act[model.actuator_actadr[ids]] = act
        mujoco.mj_forward(model, data)
        return data.qfrc_actuator[dofs].copy()

    passive = moments(np.zeros(ids.size))
    arms = np.column_stack([moments(row) - passive for row in np.eye(ids.size)])
    level = float(muscles["activation"]["baseline"])
    target = np.array(head.preloads) - passive - arms @ np.full(ids.size, level)
    weight = 1e4  # the moments' rows against the activations' (N m against 1)
    fit = lsq_linear(np.vstack([weight * arms, np.eye(ids.size)]), np.concatenate([weight * target,
                                                                                   np.zeros(ids.size)]),
                     bounds=(-level, 1.0 - level), method="bvls")
    return level + fit.x, arms @ fit.x - target


def build_muscles(neck: dict[str, Any], source: dict[str, Any]) -> dict[str, Any]:
    """The ``muscles`` object of the muscled description for the physiological description ``neck``."""
    chain, head = parse_chain(neck), parse_head(neck["head"])
    model = build_head_neck_spec(chain, head).compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    pose = hyoid_pose(source)
    anchors = _anchors(source, pose, model, data, len(chain.levels))
    by_name = {m["name"]: m for m in source["muscles"]}
    entries = [_pair_entry(m, by_name[m["name"] + "_L"], pose, anchors, model, data)
               for m in source["muscles"] if m["side"] == "right"]
    out = {
        "source": ("HYOID 1.2 (Mortensen, Vasavada, Merryweather 2018, PLoS ONE 13(6): e0199912), transcribed in "
                   "mjjoint/data/neck/muscles/hyoid12.json (MyoHub/myoconverter@cadf380, MIT); per muscle its "
                   "source numbers under 'source'"),
        "sagittal": ("each left-right pair one actuator: peak force the sum of both sides, path points the mean of "
                     "the two sides' projections on the mid-sagittal plane; each point keeps its offset from its "
                     "body's anchor joint in the source (mjjoint.tools.muscled_neck, docs/CHAIN.md §10)"),
        "conversion": ("Millard 2012 to MuJoCo: rigid tendon, constant pennation: peak_force = F_max cos(alpha0) "
                       "(both sides), optimal_length = l_o cos(alpha0), tendon_length = l_s, both lengths times "
                       "the ratio of the sagittal path at home to the source's 3-D path at its default pose "
                       "(sagittal_to_source_length), so each muscle's scaled length at rest is the source's"),
        "shape": SHAPE,
        "time_constants_s": TIME_CONSTANTS_S,
        "activation": ACTIVATION,
        "set": entries,
    }
    baselines, residual = balanced_baselines(neck, out)
    for entry, value in zip(entries, baselines, strict=True):
        entry["baseline"] = float(value)
    out["balance"] = {"rule": BALANCE_RULE, "residual_moments_Nm": [float(f"{v:.3g}") for v in residual]}
    return out


def build_description(neck: dict[str, Any], source: dict[str, Any]) -> dict[str, Any]:
    """The muscled description: ``neck`` (the physiological one) with :func:`build_muscles`' ``muscles``."""
    out = dict(neck)
    out["description"] = ("Muscled head-neck chain: the physiological neck (head_neck_physio.json) with the 36 "
                          "sagittal muscle pairs of HYOID 1.2, built by python -m mjjoint.tools.muscled_neck "
                          "(docs/CHAIN.md section 10).")
    out["muscles"] = build_muscles(neck, source)
    return out


def main() -> None:
    assets = Path(__file__).resolve().parents[2] / "assets"
    neck = json.loads((assets / NECK_SCENE).read_text(encoding="utf-8"))
    source = json.loads(data_path(MUSCLE_FILE).read_text(encoding="utf-8"))
    description = build_description(neck, source)
    write_text_atomic(assets / MUSCLE_SCENE, json.dumps(description, indent=1) + "\n")
    print(f"wrote {assets / MUSCLE_SCENE}")
    chain, head = parse_chain(description), parse_head(description["head"])
    muscles = parse_muscles(description["muscles"], muscle_bodies(chain.vertebrae, head.upper_neck.atlas is not None))
    model = write_head_neck_scene(chain, head, assets / MUSCLE_XML, name=Path(MUSCLE_XML).stem,
                                  header=head_neck_header(MUSCLE_SCENE, chain), muscles=muscles)
    print(f"wrote {assets / MUSCLE_XML}: {len(muscles.muscles)} muscles, {model.nbody - 1} bodies")


if __name__ == "__main__":
    main()
