"""The MuJoCo scene of a chain of vertebrae (docs/CHAIN.md, schema ``eddy-chain/1``), built with MjSpec.

A chain is a stack of joints: vertebra V0 (fixed, a body of the world) and one
:func:`mjjoint.scene.build.add_level` per level, bottom-up, each on the body of the vertebra
below. Level k joins V(k−1) and Vk; its sites, tendons, actuators, equalities and
numerics carry the prefix ``L{k}_`` (:func:`mjjoint.scene.params.level_prefix`), its moving
body is named after Vk (joints ``Vk_x``, ``Vk_z``, ``Vk_rot``: the level's planar degrees
of freedom relative to its level frame, so ``Vk_rot`` is the level's γ − γ0).

``add_level`` expects the inferior body's frame to be the level's (x2, y2) frame, and
the body it creates is parallel to that frame at the home state. Vertebra k's own frame
(its inferior facet frame, in which level k + 1's frame is placed) is that body frame
turned by α_k + γ0_k. So level k + 1 gets a fixed child body ``L{k+1}_frame`` of Vk's
body at origin R(α_k + γ0_k)·ρ and angle α_k + γ0_k + η (ρ, η: the level's ``frame``
placement); a level 1 with a non-default placement gets one on V0.

Level k's section 5.1 loads are the wrench its superior vertebra carries at the home
state: that vertebra's own row-0 loads plus the reaction of the level above, at its load
point in the level frame, found top-down (:func:`level_wrenches`). The home keyframe is
then every level's section 5.1 state and every vertebra is in equilibrium there.

The scene carries the numeric marker ``mjjoint_chain`` (version, number of levels), the
row-0 loads of every moving vertebra (``mjjoint_loads0``, 3 per vertebra, inertial) and
each level's name (text ``L{k}_mjjoint_level``), so that
:func:`mjjoint.scene.export.export_chain` gives back the description in float64.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mjjoint import units
from mjjoint.errors import InputError
from mjjoint.model.geometry import rot, to_mj
from mjjoint.model.inertials import Inertial, check_fixed_vertebra, vertebra_inertial
from mjjoint.model.joint import Joint, initial_state, parse_joint
from mjjoint.output.files import write_text_atomic
from mjjoint.scene import params
from mjjoint.scene.build import add_home, add_level, new_spec, quat_y, scene_xml
from mjjoint.scene.configure import Options
from mjjoint.scene.facets import osculating_joint
from mjjoint_reference import InputError as ReferenceInputError
from mjjoint_reference.chain.chain_description import LEVEL_KEYS, PHYSICS_KEYS
from mjjoint_reference.chain.chain_description import parse_chain as reference_parse_chain
from mjjoint_reference.errors import UnknownKeyWarning
from mjjoint_reference.formats.io import read_json

__all__ = ["Chain", "build_chain_spec", "level_wrenches", "load_chain", "osculating_chain", "parse_chain",
           "top_loads", "write_chain_scene"]



@dataclass(frozen=True)
class Chain:
    """A validated chain description in SI (N, m, s).

    Attributes
    ----------
    vertebrae : tuple of str
        Names, bottom-up; ``vertebrae[0]`` is fixed.
    level_names : tuple of str
    levels : tuple of Joint
        ``levels[k]`` joins ``vertebrae[k]`` and ``vertebrae[k + 1]``; T1-side data in
        its level frame, C7-side data in the superior vertebra's frame.
    frames : tuple of ((float, float), float)
        Per level, the origin [m] and angle [rad] of its level frame in the inferior
        vertebra's frame.
    inertials : tuple of Inertial
        Mass properties of every moving vertebra (``vertebrae[1:]``;
        :func:`mjjoint.model.inertials.vertebra_inertial`), dynamic runs only.
    """

    vertebrae: tuple[str, ...]
    level_names: tuple[str, ...]
    levels: tuple[Joint, ...]
    frames: tuple[tuple[tuple[float, float], float], ...]
    inertials: tuple[Inertial, ...]

    @property
    def options(self) -> Options:
        """The chain-wide physics options."""
        return Options.of(self.levels[0])


def parse_chain(obj: Mapping[str, Any]) -> Chain:
    """Validate a chain description (docs/CHAIN.md §2) and convert it to SI.

    The description is validated by the reference's parser (the errors of docs/CHAIN.md
    §2's table); each level is then parsed as an engine joint, which also rejects what
    the engine does not model (e.g. ``initial.reference: explicit``), and each moving
    vertebra gets its mass properties (:func:`mjjoint.model.inertials.vertebra_inertial`).

    Raises
    ------
    mjjoint_reference.InputError or InputError
        Naming the field (``levels[k].field``) and what it may hold.
    """
    ref = reference_parse_chain(obj)
    physics = {key: obj[key] for key in PHYSICS_KEYS if key in obj}
    joints = []
    for k, level in enumerate(obj["levels"]):
        spec = {**physics, **{key: v for key, v in level.items() if key not in LEVEL_KEYS}, "units": obj["units"]}
        try:
            with warnings.catch_warnings():  # the reference's parse above warned of the same keys, with the level
                warnings.simplefilter("ignore", UnknownKeyWarning)
                joints.append(parse_joint(spec))
        except InputError as exc:
            raise InputError(f"levels[{k}].{exc.field}", exc.allowed, exc.got) from None
    frames = tuple((tuple(float(v) for v in units.length(list(origin), obj["units"], units.SI)), float(angle))
                   for origin, angle in ref.frames)
    check_fixed_vertebra(obj["vertebrae"][0], "vertebrae[0]")
    inertials = []
    for i, v in enumerate(obj["vertebrae"][1:], start=1):  # a plain loop: warnings point at the caller
        inertials.append(vertebra_inertial(v, f"vertebrae[{i}]"))
    return Chain(ref.vertebrae, ref.level_names, tuple(joints), frames, tuple(inertials))  # type: ignore[arg-type]


def load_chain(path: str | Path) -> tuple[Chain, dict[str, Any]]:
    """Read and validate a chain description file; returns the chain and the parsed JSON object.

    Raises
    ------
    mjjoint_reference.InputError or InputError
        Naming the file and the field.
    """
    obj = read_json(str(path), "chain JSON")
    try:
        return parse_chain(obj), obj
    except ReferenceInputError as exc:
        raise exc.in_file(str(path)) from None
    except InputError as exc:  # the engine's own checks of a level
        raise InputError(exc.field, exc.allowed, exc.got, source=str(path)) from None


def osculating_chain(obj: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of a chain description whose levels' polynomial facets are replaced by their osculating
    circles at the initial contact (:func:`mjjoint.scene.facets.osculating_joint`, per level): the exact
    cross-check chain, as ``assets/c7t1_circle.xml`` is for the single joint."""
    return {**obj, "levels": [osculating_joint(level) for level in obj["levels"]]}


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def level_wrenches(chain: Chain, loads0: np.ndarray) -> list[tuple[float, float, float]]:
    """Every level's section 5.1 loads (F13, F23, M3) in its level frame, at its load point.

    Top-down (docs/CHAIN.md §4): the top level carries its vertebra's loads; every level
    below carries its superior vertebra's own loads plus the reaction of the level above
    (its element and facet forces at t = 0, reversed, at their inferior attachments).

    Parameters
    ----------
    chain : Chain
    loads0 : array, shape (n, 3)
        Row-0 loads (F13, F23, M3) on every moving vertebra, bottom-up, inertial components, SI.
    """
    n = len(chain.levels)
    loads0 = np.asarray(loads0, dtype=float).reshape(n, 3)
    relative = np.array([j.alpha + j.gamma for j in chain.levels])
    eta = np.array([f[1] for f in chain.frames])
    theta0 = np.cumsum(eta + relative)  # absolute angle of every moving vertebra's frame
    out: list[tuple[float, float, float]] = [(0.0, 0.0, 0.0)] * n
    reaction = np.zeros(3)  # wrench of the level above on vertebra k + 1, at its load point, in its frame
    for k in range(n - 1, -1, -1):
        force = rot(relative[k]) @ (rot(theta0[k]).T @ loads0[k, :2] + reaction[:2])
        out[k] = (float(force[0]), float(force[1]), float(loads0[k, 2] + reaction[2]))
        if k == 0:
            break
        joint, below = chain.levels[k], chain.levels[k - 1]
        state = initial_state(joint, out[k])
        s1 = joint.t1_facet.f(joint.x23, 1)
        f8 = state.f8 * rot(joint.alpha) @ np.array([-s1, 1.0]) / math.hypot(1.0, s1)
        origin, angle = chain.frames[k]
        load_point = rot(angle).T @ (np.array(below.c7_load_point) - np.array(origin))  # in level k's frame
        forces = np.vstack([state.forces, f8])
        points = np.vstack([[e.t1_point for e in joint.elements], state.contact]) - load_point
        reaction = np.array([*(rot(angle) @ -forces.sum(axis=0)), -float(_cross(points, forces).sum())])
    return out


def build_chain_spec(chain: Chain, loads0: np.ndarray, *, name: str = "chain") -> mujoco.MjSpec:
    """An MjSpec of a chain: vertebra bodies nested bottom-up, one :func:`~mjjoint.scene.build.add_level` per level.

    Parameters
    ----------
    chain : Chain
    loads0 : array, shape (n, 3)
        Row-0 loads on every moving vertebra (inertial, SI); home is in equilibrium with them.
    name : str
        Model name.

    Every moving vertebra gets its ``chain.inertials`` entry (dynamic runs only). The levels' constant-A1
    actuators are built only where the chain's element model uses them (the axial model without slack,
    :attr:`mjjoint.scene.configure.Options.native_elastic`): each one is evaluated at every step, and a scene
    without them runs any element model on the tissue plugin (:mod:`mjjoint.scene.configure`).
    """
    n = len(chain.levels)
    loads0 = np.asarray(loads0, dtype=float).reshape(n, 3)
    spec = new_spec(name, chain.options, loads0)
    spec.add_numeric(name=params.CHAIN_MARKER, data=[float(params.CHAIN_VERSION), float(n)])
    body = spec.worldbody.add_body(name=chain.vertebrae[0])
    turn = 0.0  # angle of the body's frame in the frame of the vertebra it stands for (α + γ0 of the level below)
    for k, (joint, wrench, (origin, angle), inertial) in enumerate(zip(
            chain.levels, level_wrenches(chain, loads0), chain.frames, chain.inertials, strict=True)):
        p = params.level_prefix(k + 1)
        inferior = body
        if k or origin != (0.0, 0.0) or angle != 0.0:
            inferior = body.add_body(name=f"{p}frame", pos=to_mj(rot(turn) @ np.array(origin)).tolist(),
                                     quat=quat_y(turn + angle))
        body = add_level(spec, inferior, joint, wrench, superior=chain.vertebrae[k + 1], prefix=p,
                         inertial=inertial, a1_actuator=chain.options.native_elastic)
        spec.add_text(name=f"{p}{params.LEVEL_NAME}", data=chain.level_names[k])
        turn = joint.alpha + joint.gamma
    add_home(spec)
    return spec


def write_chain_scene(chain: Chain, path: str | Path, loads0: np.ndarray, *, name: str = "chain",
                      header: str = "") -> mujoco.MjModel:
    """Build the scene of ``chain``, write it to ``path`` (full float64 precision) and return it reloaded."""
    xml = scene_xml(build_chain_spec(chain, loads0, name=name), header)
    model = mujoco.MjModel.from_xml_string(xml)  # compiled before anything is written
    write_text_atomic(Path(path), xml)
    return model


def top_loads(n: int, top: Sequence[float]) -> np.ndarray:
    """Row-0 loads (n, 3) with ``top`` (F13, F23, M3) on the top vertebra and none on the others."""
    out = np.zeros((n, 3))
    out[-1] = top
    return out
