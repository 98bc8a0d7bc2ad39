"""The neck variant whose posterior-arch group follows the law through failure (mjjoint.tools.neck_failure;
docs/CHAIN.md §9): built from the shipped description and the fitted laws, and a valid description."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mjjoint.resources import data_path, scene_path
from mjjoint.tools.neck_failure import (
    ARCH,
    HELD,
    failure_law,
    posterior_variant,
    segment_group_forces,
    split_at_common_deflection,
)
from mjjoint.tools.neck_levels import CAPSULE
from mjjoint.validation.failure_laws import LAWS_FILE
from mjjoint_reference.chain.chain_description import parse_chain
from mjjoint_reference.law.ligament_law import envelope, parse_joint_law

DESCRIPTION = json.loads(scene_path("head_neck_physio.json").read_text(encoding="utf-8"))
LAWS = json.loads(data_path(LAWS_FILE).read_text(encoding="utf-8"))["laws"]


def _chain(description: dict):
    return parse_chain({k: v for k, v in description.items() if k != "head"})


def test_the_split_carries_the_force_at_one_deflection():
    laws = [failure_law(LAWS, name, "C7-T1") for name in ("ligamentum_flavum", "interspinous")]
    x0, forces = split_at_common_deflection(laws, 7.0)
    assert sum(forces) == pytest.approx(7.0, rel=1e-12)
    for law, f in zip(laws, forces, strict=True):
        assert float(envelope(parse_joint_law(law, "law", ("m", "N")), x0)[0]) == pytest.approx(f, rel=1e-12)


def test_posterior_variant_replaces_the_group_by_two_axial_ligaments_and_makes_the_posterior_disc_static():
    forces = segment_group_forces(DESCRIPTION)
    assert all(0.0 < f < 2.0 for f in forces)  # the protocol's neutral state: no head moment to carry
    variant = posterior_variant(DESCRIPTION, LAWS, forces)
    for level, force in zip(variant["levels"], forces, strict=True):
        names = [e["name"] for e in level["elements"]]
        assert ARCH not in names and names[-2:] == ["ligamentum_flavum", "interspinous_ligament"]
        split = level["elements"][-2:]
        assert [e["id"] for e in split] == [7, 8] and all(e["element_model"] == "axial" for e in split)
        assert np.sum([e["initial_force"] for e in split]) == pytest.approx(force, rel=1e-12)
        assert next(e for e in level["elements"] if e["name"] == HELD)["initial_force"] == "static"
    for level in _chain(variant).levels:  # the P.L.L. and the two arch parts axial, the capsule component
        models = dict(zip([e.name for e in level.elements], level.element_models, strict=True))
        names = ("posterior_longitudinal_ligament", "ligamentum_flavum", "interspinous_ligament", CAPSULE)
        assert [models[n] for n in names] == ["axial", "axial", "axial", "component"]
