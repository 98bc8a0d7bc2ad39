"""The labels of a scene picture, in anatomical words.

A picture names what it shows: every vertebral body, and for a joint (a chain: its top level, the same at every
level) each element by its anatomical name (docs/MODEL.md §1: elements 3 and 4 the disc's anterior and posterior
point loads, 5 the anterior and 6 the posterior longitudinal ligament, 7 the posterior arch ligaments), the facet
joint, the line between the facets' circle centres that holds their contact, and the load point (the paper's point
(2,2), where the applied forces act). Each label is a text and the MuJoCo world point it names
(:func:`mjjoint.output.render.render_scene` draws it with a leader line).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

__all__ = ["ELEMENT_WORDS", "element_words", "picture_note", "scene_labels"]

ELEMENT_WORDS = {
    "disc_anterior": "intervertebral disc, anterior",
    "disc_posterior": "intervertebral disc, posterior",
    "anterior_longitudinal_ligament": "anterior longitudinal ligament",
    "posterior_longitudinal_ligament": "posterior longitudinal ligament",
    "posterior_arch_ligaments": "posterior arch ligaments (flavum, interspinous, supraspinous)",
}
"""The anatomical words of the paper's element names (a joint file's own names are shown with spaces)."""


def element_words(name: str) -> str:
    """An element's name in words: :data:`ELEMENT_WORDS`, else the name with spaces for underscores."""
    return ELEMENT_WORDS.get(name, name.replace("_", " "))


def picture_note(level: str, levels: int) -> str | None:
    """The line under a picture of ``levels`` levels that says which level its element labels name (None for
    one level)."""
    return None if levels < 2 else f"discs, ligaments, facet and load point labelled at the top level, {level}"


def scene_labels(model: mujoco.MjModel, data: mujoco.MjData, *, vertebrae: Sequence[str], fixed: str,
                 level: str, prefix: str, superior: str, elements: Sequence[tuple[int, str]],
                 contact: np.ndarray | None) -> list[tuple[str, np.ndarray]]:
    """What a scene picture names, in the state ``data`` (forwarded): text and MuJoCo world point.

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The scene and its state.
    vertebrae : sequence of str
        The vertebrae (bodies with a ``<name>_body`` geom), each labelled "<name> vertebral body".
    fixed : str
        The vertebra held fixed (its label says so).
    level, prefix, superior : str
        The level whose parts are labelled (its name, e.g. "C7-T1", the prefix of its MuJoCo names, its upper
        vertebra, which carries the load point).
    elements : sequence of (int, str)
        The level's elements: the paper's number j and the name (labelled at the middle of tendon ``elem<j>``).
    contact : ndarray, shape (3,), optional
        The facet contact point (world); None: not labelled.
    """
    labels = []
    for name in vertebrae:
        geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{name}_body")
        if geom >= 0:
            labels.append((f"{name} vertebral body" + (" (fixed)" if name == fixed else ""),
                           data.geom_xpos[geom].copy()))

    def middle(tendon: int) -> np.ndarray:
        ends = [data.site_xpos[model.wrap_objid[model.tendon_adr[tendon] + k]] for k in (0, 1)]
        return 0.5 * (ends[0] + ends[1])

    for number, name in elements:
        tendon = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, f"{prefix}elem{number}")
        if tendon >= 0:
            labels.append((element_words(name), middle(tendon)))
    if contact is not None:
        labels.append((f"facet joint {level}: contact point", np.asarray(contact)))
    gap = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, f"{prefix}facet_gap")
    if gap >= 0:
        labels.append(("facet circle centres (their distance holds the contact)", middle(gap)))
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{prefix}load_point")
    if site >= 0:
        labels.append((f"load point on {superior}: the applied forces act here", data.site_xpos[site].copy()))
    return labels
