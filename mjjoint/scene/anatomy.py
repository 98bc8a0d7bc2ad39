"""The physiological per-level neck: an ``eddy-chain/1`` description built from the per-level anatomy file.

Inputs (each with its sources in its own file, docs/CHAIN.md §9):

* the level joint, ``mjjoint/data/c7t1_physiological.json`` (the paper's structure and reconstructed C7–T1
  geometry, MODEL.md §12, with physiological constants, docs/VALIDATION.md §5);
* the anatomy, ``mjjoint/data/neck/anatomy/levels.json`` (:data:`ANATOMY_FILE`);
* the per-level ligament constants, ``mjjoint/data/neck/anatomy/ligaments.json`` (:data:`LIGAMENTS_FILE`,
  written by ``python -m mjjoint.tools.neck_levels``: calibration on element data).

Level k (C7–T1 … C2–C3) is the level joint

1. scaled by the **depth ratio** s_k = (mean end-plate depth at level k) / (the same at C7–T1): the mean of the
   superior vertebra's inferior and the inferior vertebra's superior end-plate depth (:func:`depth_ratio`);
   lengths only, as :func:`mjjoint_reference.chain.chain_stack.scaled_joint`;
2. with its facets turned about the initial contact (:func:`mjjoint_reference.chain.chain_stack.turned_facets`) so
   that their inclination to the end plate differs from C7–T1's by the published difference of the superior
   facets' angle to the transverse plane against C6–C7's (:func:`facet_turn`; C6–C7 and C7–T1 keep the
   reconstruction's inclination: the table has no C7–T1 row);
3. with its ligament constants from the ligament file (the level's own fit, or the C7–T1 set where the level
   has too few specimens, as that file states); the disc keeps the level joint's constants (its factor was
   calibrated on C7–T1 flexion only).

The levels are stacked as the default chain is (:func:`mjjoint_reference.chain.chain_stack.stacked_levels`:
parallel level frames, no lordosis). Everything the anatomy file marks ``scaled`` is the reconstruction's
value scaled by s_k.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from mjjoint_reference.chain.chain_description import parse_chain
from mjjoint_reference.chain.chain_model import ChainModel
from mjjoint_reference.chain.chain_stack import scaled_joint as scale_lengths
from mjjoint_reference.chain.chain_stack import stacked_levels, turned_facets

__all__ = ["ANATOMY_FILE", "CARRIER", "FACET_ANCHOR", "HELD", "LIGAMENTS_FILE", "NECK_VERTEBRAE", "anatomical_chain",
           "carried_home", "depth_ratio", "facet_turn", "level_names", "section_5_1_forces"]

ANATOMY_FILE = "neck/anatomy/levels.json"
LIGAMENTS_FILE = "neck/anatomy/ligaments.json"
NECK_VERTEBRAE = ("T1", "C7", "C6", "C5", "C4", "C3", "C2")
"""Bottom-up."""
CARRIER, HELD = "posterior_arch_ligaments", "disc_posterior"
"""The elements :func:`carried_home` makes ``static`` and holds at its neutral force."""
FACET_ANCHOR = "C6-C7"
"""The level whose published facet angle stands for C7–T1's (the table stops at C7's superior facet)."""


def level_names(vertebrae: tuple[str, ...] = NECK_VERTEBRAE) -> list[str]:
    """Level names bottom-up (``C7-T1`` … ``C2-C3``)."""
    return [f"{vertebrae[k + 1]}-{vertebrae[k]}" for k in range(len(vertebrae) - 1)]


def _level(anatomy: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    for lv in anatomy["levels"]:
        if lv["name"] == name:
            return lv
    raise KeyError(f"level {name!r} not in the anatomy file")


def _level_depth(anatomy: Mapping[str, Any], name: str) -> float:
    lv = _level(anatomy, name)
    vertebrae = anatomy["vertebrae"]
    return 0.5 * (vertebrae[lv["superior"]]["endplate_depth_inferior_mm"]["value"]
                  + vertebrae[lv["inferior"]]["endplate_depth_superior_mm"]["value"])


def depth_ratio(anatomy: Mapping[str, Any], name: str) -> float:
    """s_k: the level's mean end-plate depth over the reference level's (module docstring, step 1)."""
    return _level_depth(anatomy, name) / _level_depth(anatomy, anatomy["reference_level"])


def facet_turn(anatomy: Mapping[str, Any], name: str) -> float:
    """The change [rad] of the level's facet inclination to its end plate against the reference level's.

    Steeper facets (a larger angle to the transverse plane) are a clockwise turn in the paper's (x2, y2)
    frame (x2 posterior): the facet tangent at the contact lies alpha + phi = −15.9° from x2 while the end
    plate rises at +38.6° (MODEL.md §12), so the inclination grows as alpha falls.
    """
    angle = _level(anatomy, name)["facet_angle_to_transverse_deg"]
    if "value" not in angle:
        return 0.0
    anchor = _level(anatomy, FACET_ANCHOR)["facet_angle_to_transverse_deg"]["value"]
    return -math.radians(angle["value"] - anchor)


def _with_ligaments(joint: dict, constants: Mapping[str, Mapping[str, Any]]) -> dict:
    out = copy.deepcopy(joint)
    for e in out["elements"]:
        c = constants.get(e["name"])
        if c is not None:
            e["constants"] = list(c["constants"])
            e["tested_range"] = list(c["tested_range"])
    return out


def anatomical_chain(joint: Mapping[str, Any], anatomy: Mapping[str, Any], ligaments: Mapping[str, Any],
                     *, description: str = "") -> dict[str, Any]:
    """The per-level chain C2–T1 (``eddy-chain/1``) from the level joint, the anatomy and the ligament file.

    Parameters
    ----------
    joint : mapping
        A joint object (MODEL.md §11), C7 points in the C7 facet frame (the physiological C7–T1 joint).
    anatomy : mapping
        The anatomy file (:data:`ANATOMY_FILE`).
    ligaments : mapping
        The ligament file (:data:`LIGAMENTS_FILE`): ``levels[name][element] = {constants, tested_range, …}``.
    """
    base = {k: v for k, v in joint.items() if k not in ("description", "calibration")}
    joints = []
    for name in level_names():
        level = turned_facets(scale_lengths(base, depth_ratio(anatomy, name)), facet_turn(anatomy, name))
        joints.append(_with_ligaments(level, ligaments["levels"][name]))
    return stacked_levels(joints, list(NECK_VERTEBRAE), units=joint["units"], description=description)


def section_5_1_forces(chain_obj: Mapping[str, Any], top_load: tuple[float, float, float]) -> list[dict[str, float]]:
    """Every level's element forces [the chain's units] (bottom-up, by element name) in the section 5.1 state under
    ``top_load`` (F13, F23, M3) on the top vertebra (docs/CHAIN.md §4; the reference's initialisation)."""
    chain = parse_chain({k: v for k, v in chain_obj.items() if k != "head"})
    loads = np.zeros((chain.n_levels, 3))
    loads[-1] = top_load
    out = []
    for level, model in zip(chain.levels, ChainModel(chain, loads).models, strict=True):
        lay = model.layout
        f = np.hypot(model.z0[lay.fx], model.z0[lay.fy])[:-1]  # the last entry is the facet force f8
        out.append({e.name: float(v) for e, v in zip(level.elements, f, strict=True)})
    return out


def carried_home(chain_obj: Mapping[str, Any], weight: float) -> dict[str, Any]:
    """A copy of the chain whose section 5.1 state carries the head's moment as well as its weight.

    The physiological levels carry 1 N in each ligament at their neutral state (an axial load): the moment of the
    head's weight about its hinge would need a tensile posterior disc there. Here, per level, the posterior disc
    (:data:`HELD`) keeps its force of the neutral state under the head's ``weight`` alone [the chain's units], and
    the posterior-arch group (:data:`CARRIER`) becomes ``static``: with the anterior disc and the facet force it
    takes up the moment in the section 5.1 solve (eqs 2.7–2.11), as Eddy's x-ray state carries the head's load.
    Under no moment this is the neutral state itself.
    """
    neutral = section_5_1_forces(chain_obj, (0.0, -weight, 0.0))
    out = copy.deepcopy(dict(chain_obj))
    for level, forces in zip(out["levels"], neutral, strict=True):
        for e in level["elements"]:
            if e["name"] == HELD:
                e["initial_force"] = round(forces[HELD], 6)
            elif e["name"] == CARRIER:
                e["initial_force"] = "static"
    return out
