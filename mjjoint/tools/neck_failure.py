"""A variant of the physiological neck whose posterior-arch group also follows the law through failure, axial inside
the component-model levels (docs/CHAIN.md §9, where it is measured; not shipped). The shipped neck already has every
level's P.L.L. on its law (:data:`mjjoint.tools.neck_levels.THROUGH_FAILURE`).

* ``posterior``: the posterior-arch group as a ligamentum flavum and an interspinous element on its line, each on
  its law, axial. Both share the group's length, so they share its deflection: the group's force is split at the
  common deflection ``x0`` where their intact envelopes sum to it. A law through failure is never one of section
  5.1's two ``static`` elements, so the posterior disc becomes static in the group's place. The group's force: that
  of the neck's home (``posterior.json``: under the head's weight and moment, the shipped scene's t = 0 state) or that
  of the segment protocol's neutral state (``posterior_segment.json``: 50 N, no moment, each level cut out, as
  ``mjjoint segment-test`` cuts it). One preload cannot serve both: with the home's, the cut-out level's posterior
  disc would pull under the protocol's preload (section 5.1 refuses it).

Every other number is the shipped description's (``assets/head_neck_physio.json``, built by
:mod:`mjjoint.tools.neck_levels`). ``python -m mjjoint.tools.neck_failure OUT_DIR`` writes the two descriptions
there.
"""

from __future__ import annotations

import copy
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from scipy.optimize import brentq

from mjjoint.engine.scene import Scene
from mjjoint.output.files import write_text_atomic
from mjjoint.resources import data_path, scene_path
from mjjoint.tools.neck_levels import failure_law, on_failure_law
from mjjoint.validation.failure_laws import LAWS_FILE
from mjjoint.validation.levels import level_joint
from mjjoint.validation.segment import neutral_loads
from mjjoint_reference import SolverModel, parse_joint
from mjjoint_reference.law.ligament_law import envelope, parse_joint_law

BASE = "head_neck_physio"
"""The shipped neck the variants start from (description and scene in ``assets/``)."""
ARCH = "posterior_arch_ligaments"
ARCH_PARTS = ((7, "ligamentum_flavum"), (8, "interspinous"))
"""The group's two elements: their ids and the failure laws' ligament names."""
HELD = "disc_posterior"


def split_at_common_deflection(laws: Sequence[dict[str, Any]], force: float) -> tuple[float, list[float]]:
    """The deflection ``x0`` [m] at which the intact envelopes of ``laws`` (SI ``law`` objects) sum to ``force`` [N],
    and each one's force there."""
    parsed = [parse_joint_law(law, "law", ("m", "N")) for law in laws]

    def total(x: float) -> float:
        return sum(float(envelope(p, x)[0]) for p in parsed) - force

    x0 = brentq(total, 0.0, min(p.failure_deflection for p in parsed), xtol=1e-15)
    return x0, [float(envelope(p, x0)[0]) for p in parsed]


def posterior_variant(description: Mapping[str, Any], laws: Mapping[str, Any],
                      group_forces: Sequence[float]) -> dict[str, Any]:
    """The ``posterior`` variant (module docstring) with the group's force ``group_forces`` [N] per level."""
    out = copy.deepcopy(dict(description))
    for level, force in zip(out["levels"], group_forces, strict=True):
        elements = level["elements"]
        group = next(e for e in elements if e["name"] == ARCH)
        parts = [failure_law(laws, name, level["name"]) for _, name in ARCH_PARTS]
        _, preloads = split_at_common_deflection(parts, force)
        kept = {k: v for k, v in group.items() if k in ("kind", "t1_point", "c7_point", "component_signs")}
        split = [{"id": eid, "name": f"{name}_ligament" if name == "interspinous" else name, **kept,
                  "initial_force": preload} for (eid, name), preload in zip(ARCH_PARTS, preloads, strict=True)]
        for e, law in zip(split, parts, strict=True):
            on_failure_law(e, law)
        next(e for e in elements if e["name"] == HELD)["initial_force"] = "static"
        level["elements"] = [e for e in elements if e["name"] != ARCH] + split
    return out


def home_group_forces() -> list[float]:
    """The posterior-arch group's force [N] of every level at the shipped scene's t = 0 state (bottom-up)."""
    scene = Scene(str(scene_path(f"{BASE}.xml")))
    mujoco.mj_forward(scene.model, scene.data)
    out = []
    for level, state in zip(scene.levels, scene.states(), strict=True):
        k = [e.name for e in level.joint.elements].index(ARCH)
        out.append(float(np.hypot(*state.forces[k])))
    return out


def segment_group_forces(description: Mapping[str, Any]) -> list[float]:
    """The group's force [N] of every level cut out at the segment protocol's neutral state (50 N, no moment)."""
    out = []
    for k in range(len(description["levels"])):
        joint = parse_joint(level_joint(description, k))
        model = SolverModel(joint, neutral_loads(joint.units))
        i = [e.name for e in joint.elements].index(ARCH)
        out.append(float(np.hypot(model.z0[model.layout.fx][i], model.z0[model.layout.fy][i])))
    return out


def main(argv: list[str] | None = None) -> None:
    """Write the three variant descriptions into the folder named on the command line."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        raise SystemExit("usage: python -m mjjoint.tools.neck_failure OUT_DIR")
    out = Path(args[0])
    out.mkdir(parents=True, exist_ok=True)
    description = json.loads(scene_path(f"{BASE}.json").read_text(encoding="utf-8"))
    laws = json.loads(data_path(LAWS_FILE).read_text(encoding="utf-8"))["laws"]
    variants = {"posterior": posterior_variant(description, laws, home_group_forces()),
                "posterior_segment": posterior_variant(description, laws, segment_group_forces(description))}
    for name, variant in variants.items():
        write_text_atomic(out / f"{name}.json", json.dumps(variant, indent=1) + "\n")
        print(f"wrote {out / name}.json")


if __name__ == "__main__":
    main()
