"""Engine histories as the result columns of MODEL.md §11 (SI); for chains those of docs/CHAIN.md §5.

A chain's table has ``t, F13, F23, M3`` (the top vertebra), ``NAME.F13 …`` for the
other moving vertebrae, ``V{k}.x, V{k}.y, V{k}.theta`` (frame origin and absolute angle
of moving vertebra k, inertial) and every single-joint column of level k prefixed
``L{k}.``, in the level frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mjjoint.engine.scene import Level, Scene, State
from mjjoint.law.tissue import TissueLawSet
from mjjoint.model.geometry import from_mj, rot
from mjjoint.model.joint import Joint

__all__ = ["History", "chain_columns", "columns", "level_columns"]


class History:
    """Rows of an engine run, turned into MODEL.md §11 columns by :meth:`columns`."""

    def __init__(self, scene: Scene):
        self.scene = scene
        self.rows: list[dict[str, float]] = []

    def add(self, t: float, loads: np.ndarray, states: Sequence[State], **extra: float) -> None:
        """Append the row of one instant (``states``: per level; ``loads``: per moving body, (n, 3))."""
        row = columns(self.scene, t, loads, states[0]) if self.scene.chain is None else \
            chain_columns(self.scene, t, loads, states)
        self.rows.append(row | extra)

    def columns(self) -> dict[str, np.ndarray]:
        """Name → array over the history."""
        if not self.rows:
            return {}
        return {k: np.array([r[k] for r in self.rows]) for k in self.rows[0]}


def columns(scene: Scene, t: float, loads: Sequence[float], s: State) -> dict[str, float]:
    """One result row of a single joint (MODEL.md §11 names; ``f{j}_*`` are forces on C7)."""
    f13, f23, m3 = np.ravel(loads)
    return {"t": t, "F13": f13, "F23": f23, "M3": m3} | level_columns(scene.levels[0], s)


def chain_columns(scene: Scene, t: float, loads: np.ndarray, states: Sequence[State]) -> dict[str, float]:
    """One result row of a chain (docs/CHAIN.md §5)."""
    chain = scene.chain
    loads = np.reshape(loads, (len(states), 3))
    row = {"t": t, "F13": loads[-1, 0], "F23": loads[-1, 1], "M3": loads[-1, 2]}
    for name, values in zip(chain.vertebrae[1:-1], loads[:-1], strict=True):
        row |= {f"{name}.F13": values[0], f"{name}.F23": values[1], f"{name}.M3": values[2]}
    theta = 0.0
    d = scene.data
    for k, (level, s, (_, eta)) in enumerate(zip(scene.levels, states, chain.frames, strict=True), start=1):
        theta += eta + level.joint.alpha + s.gamma
        x, y = from_mj(d.xpos[level.body])
        row |= {f"V{k}.x": float(x), f"V{k}.y": float(y), f"V{k}.theta": theta}
    branch = 0.0
    for k, (level, s) in enumerate(zip(scene.levels, states, strict=True), start=1):
        cols = level_columns(level, s)
        branch += cols["n_branch_viol"]
        row |= {f"L{k}.{name}": value for name, value in cols.items()}
    row["n_branch_viol"] = branch
    return row


def level_columns(level: Level, s: State) -> dict[str, float]:
    """A level's MODEL.md §11 columns (level frame; ``f{j}_*`` are forces on its superior body)."""
    j = level.joint
    f8 = s.F8 * _normal(j, s.x23)
    row = {"x23": s.x23, "y23": s.y23, "x32": s.x32, "y32": s.y32, "gamma": s.gamma,
           "gamma_deg": math.degrees(s.gamma), "F8": s.F8,
           "O3_x": s.o3[0], "O3_y": s.o3[1], "C_x": s.contact[0], "C_y": s.contact[1]}
    d = (s.vector - np.asarray(level.references)).tolist()
    defl, law_f, forces = s.deflection.tolist(), s.law_forces.tolist(), s.forces.tolist()
    mags = np.linalg.norm(s.forces, axis=1).tolist()
    lengths = np.linalg.norm(s.vector, axis=1).tolist()
    for i, e in enumerate(j.elements):
        k = e.id
        row[f"d{k}_x"], row[f"d{k}_y"] = d[i]
        if level.models[i] == "component":
            row[f"del{k}_x"], row[f"del{k}_y"] = defl[i]
            row[f"P{k}_x"], row[f"P{k}_y"] = law_f[i]
        else:
            row[f"L{k}"] = lengths[i]
            row[f"del{k}"] = defl[i][0]
            row[f"P{k}"] = law_f[i][0]
        row[f"f{k}_x"], row[f"f{k}_y"] = forces[i]
        row[f"f{k}_mag"] = mags[i]
    row["f8_x"], row["f8_y"] = f8
    # Reactions at the origin of the level frame (MODEL.md §6): what holds the inferior body against the forces.
    t1_points = np.array([e.t1_point for e in j.elements])
    row["F12"], row["F22"] = s.forces.sum(axis=0) + f8
    row["M2"] = float(np.sum(t1_points[:, 0] * s.forces[:, 1] - t1_points[:, 1] * s.forces[:, 0])
                      + s.contact[0] * f8[1] - s.contact[1] * f8[0])
    row["n_branch_viol"] = float(_off_branch(level.laws, s.deflection[level.eq_channels]))
    return row


def _off_branch(laws: TissueLawSet, x: np.ndarray) -> int:
    """Law channels off the rising branch while carrying load (MODEL.md §5c; slack ones excepted).

    ``x``: the law deflections of a level's Eq 2.1 channels, one channel of ``laws`` per entry (its
    ``eq_channels``, row-major; a law through failure has no rising branch to leave).
    """
    x = np.asarray(x, dtype=float).ravel()
    above = x > laws.hi
    below = np.zeros_like(above) if laws.slack else x < laws.lo
    return int(np.sum(above | below))


def _normal(joint: Joint, x23: float) -> np.ndarray:
    s1 = joint.t1_facet.f(x23, 1)
    return rot(joint.alpha) @ np.array([-s1, 1.0]) / math.hypot(1.0, s1)
