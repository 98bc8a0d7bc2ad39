"""Element forces along their lines: tension positive, compression negative (the run figures, ``f{j}_axial``).

A result carries each element's force on C7, ``f{j}_x, f{j}_y`` (MODEL.md §11), whose magnitude
``f{j}_mag`` says nothing of whether the element pulls or pushes. The element's line runs from its C7
attachment ``R2j = O3 + R(α + γ) · (2,j)`` (MODEL.md §1, §4; the point in the C7 facet frame) to its T1
attachment ``(1,j)``; the force's component along it is the element's tension (negative: compression):

    f{j}_axial = f_j · (P1j − R2j) / |P1j − R2j|

In the axial model the force lies on the line, so ``|f{j}_axial| = f{j}_mag``. In the paper's component
model (eq 2.14) the two law components can make the force leave the line; ``f{j}_axial`` is then its
tension part, continuous through a change of sign (a sign put on the magnitude would jump there). It holds
for either kind: a disc can be found in tension, a ligament pushing where its law's polynomial goes negative.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from mjjoint.model.joint import Joint

__all__ = ["axial_forces"]


def axial_forces(columns: Mapping[str, np.ndarray], joint: Joint) -> dict[str, np.ndarray]:
    """``{f{j}_axial: array}`` for every element of ``joint`` whose force columns ``columns`` has.

    Parameters
    ----------
    columns : mapping of column name to array, shape (m,)
        A result (MODEL.md §11) with ``O3_x, O3_y, gamma`` and ``f{j}_x, f{j}_y``, in the joint's units.
    joint : Joint
        The joint of the result (attachments, α).

    Examples
    --------
    >>> from mjjoint.model.geometry import rot
    >>> from mjjoint.model.joint import parse_joint
    >>> from mjjoint.resources import data_path
    >>> import json
    >>> j = parse_joint(json.loads(data_path("c7t1_paper.json").read_text()))
    >>> e = j.elements[0]
    >>> pull = np.array(e.t1_point) - (np.zeros(2) + rot(j.alpha) @ np.array(e.c7_point))
    >>> cols = {"O3_x": np.zeros(1), "O3_y": np.zeros(1), "gamma": np.zeros(1),
    ...         f"f{e.id}_x": np.array([-pull[0]]), f"f{e.id}_y": np.array([-pull[1]])}
    >>> round(float(axial_forces(cols, j)[f"f{e.id}_axial"][0] / np.hypot(*pull)), 12)  # pushing C7 away
    -1.0
    """
    o3 = np.column_stack([np.asarray(columns["O3_x"], float), np.asarray(columns["O3_y"], float)])
    turn = joint.alpha + np.asarray(columns["gamma"], float)
    c, s = np.cos(turn), np.sin(turn)
    out = {}
    for e in joint.elements:
        fx, fy = columns.get(f"f{e.id}_x"), columns.get(f"f{e.id}_y")
        if fx is None or fy is None:
            continue
        px, py = e.c7_point
        r2 = o3 + np.column_stack([c * px - s * py, s * px + c * py])
        line = np.asarray(e.t1_point, float) - r2
        f = np.column_stack([np.asarray(fx, float), np.asarray(fy, float)])
        out[f"f{e.id}_axial"] = np.sum(f * line, axis=1) / np.hypot(line[:, 0], line[:, 1])
    return out
