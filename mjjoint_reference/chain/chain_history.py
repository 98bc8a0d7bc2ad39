"""Quasi-static stepping of a chain over a load history (MODEL.md §9) and its result table.

Every step solves the whole chain (:class:`~.chain.ChainSystem`) with the implicit
backward-difference velocity of :func:`~.history.velocity_input`; row 0 is the static
section 5.1 state. Laws through failure (MODEL.md §18.1) keep their damage state in the
chain's law set, committed after every converged step. The table (docs/CHAIN.md §5) has,
per level ``k`` (1 = the bottom one), the single joint's result columns (MODEL.md §11)
prefixed ``L{k}.``, in the level's level frame, and per moving vertebra ``V{k}.x, V{k}.y,
V{k}.theta`` (inertial; V0 is the fixed bottom one). Loads on intermediate vertebrae appear as in the loads CSV
(``C5.F13`` ...).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError
from ..formats.io import write_csv_atomic
from ..quasistatic.history import channel_flags, level_range_warnings, step_guesses, velocity_input
from ..quasistatic.step import SolveRecord
from .chain import ChainSystem
from .chain_description import Chain
from .chain_loads import ChainLoads
from .chain_model import OX, OY, THETA, ChainModel


@dataclass
class ChainStep:
    """One converged (or failed) load step: the unknowns, the residual's values there, its record."""

    q: np.ndarray
    parts: dict | None
    record: SolveRecord
    wall_s: float


@dataclass
class ChainHistory:
    """The solution of a chain's load history; a failed step stops the run (``failure``)."""

    model: ChainModel
    loads: ChainLoads
    steps: list[ChainStep] = field(default_factory=list)
    failure: ConvergenceError | None = None

    @property
    def ok(self) -> bool:
        return self.failure is None

    @property
    def columns(self) -> dict[str, np.ndarray]:
        return chain_columns(self)

    def range_warnings(self, every: int = 1) -> list[str]:
        """Where a level leaves its joint's range (:func:`~.history.level_range_warnings`: the laws' ranges
        and facet tension; the velocity term's hazard is not analysed for chains), judging every
        ``every``-th step (the rows of a load table the history subdivided)."""
        rows = list(range(0, sum(s.record.converged for s in self.steps), every))
        done = [self.steps[k] for k in rows]
        t = np.asarray(self.loads.t, dtype=float)[rows]
        out: list[str] = []
        for k, name in enumerate(self.model.chain.level_names):
            ch = self.model.level_channels(k)
            x = np.array([s.parts["law"]["x"][ch] for s in done]).reshape(len(done), -1)
            f8 = np.array([s.parts["level"]["F8"][k] for s in done])
            gamma = np.array([s.parts["level"]["gamma"][k] for s in done])
            out += level_range_warnings(self.model.models[k], t, x, f8, gamma, prefix=f"{name}: ")
        return out

    def write_csv(self, path) -> None:
        """Write the result CSV completely or not at all."""
        j = self.model.chain.physics
        write_chain_csv(path, self.model.chain, self.columns, self.failure,
                        "mjjoint reference solver (chain)", f"velocity {j.law_form} ({j.velocity_scheme})")


def write_chain_csv(path, chain: Chain, columns: dict[str, np.ndarray], failure, title: str, velocity: str,
                    extra: tuple[str, ...] = ()) -> None:
    """A chain's result CSV (docs/CHAIN.md §5), written completely or not at all: the comment header names
    the solver (``title``), the units, the physics, the vertebrae and the levels, then ``extra`` lines and
    the failure, if any."""
    j = chain.physics
    comments = [f"{title}; units {chain.units}",
                f"element_model {j.element_model}, trig {j.trig}, {velocity}, slack {str(j.slack).lower()}",
                "vertebrae " + ", ".join(f"V{k} = {v}" for k, v in enumerate(chain.vertebrae)),
                "levels " + ", ".join(f"L{k + 1} = {v}" for k, v in enumerate(chain.level_names)), *extra]
    if failure is not None:
        comments.append(str(failure))
    write_csv_atomic(path, columns, comments)


def solve_chain_history(chain: Chain, loads: ChainLoads, *, model: ChainModel | None = None,
                        progress=None) -> ChainHistory:
    """Solve every load step of ``loads`` for ``chain`` (row 0 = the static initial state).

    Parameters
    ----------
    chain : Chain
    loads : ChainLoads
    model : ChainModel, optional
        A prepared model of ``chain`` for ``loads`` row 0 (reuse across runs).
    progress : callable, optional
        Called with the number of finished steps.
    """
    model = model or ChainModel(chain, loads.row(0))
    system = ChainSystem(model)
    history = ChainHistory(model, loads)
    channels = model.law.a.shape[0]
    xs: list[np.ndarray] = []
    qs: list[np.ndarray] = []
    model.law.reset_damage()
    for k in range(len(loads)):
        step = velocity_input(chain.physics, channels, loads.t, k, xs, loads.row(k))
        start = time.perf_counter()
        for guess in step_guesses(model.q0, qs, loads.t[:k + 1], bool(model.law.failing)):
            q, record, parts = system.solve(guess, step)
            if record.converged:
                break
        history.steps.append(ChainStep(q, parts, record, time.perf_counter() - start))
        if progress is not None:
            progress(k + 1)
        if not record.converged:
            history.failure = ConvergenceError(k, float(loads.t[k]), record.reason)
            break
        xs.append(np.asarray(parts["law"]["x"], dtype=float))
        model.law.commit(xs[-1])  # the converged step's deflections enter the damage state (MODEL.md §18)
        qs.append(q)
    return history


def _level_columns(model: ChainModel, k: int, steps: list[ChainStep]) -> dict[str, np.ndarray]:
    """Level ``k``'s columns, named as the single joint's (MODEL.md §11), in the level frame."""
    sub = model.models[k]
    rows = [s.parts for s in steps]
    lv = [p["level"] for p in rows]

    def level(key):
        return np.array([v[key][k] for v in lv])

    gamma = level("gamma")
    cols = {"x23": level("x23"), "y23": level("y23"), "x32": level("x32"), "y32": level("y32"), "gamma": gamma,
            "gamma_deg": np.degrees(gamma), "F8": level("F8"), "F12": level("Flx"), "F22": level("Fly"),
            "M2": level("M2"), "O3_x": level("ox"), "O3_y": level("oy"), "C_x": level("cx"), "C_y": level("cy")}
    e = slice(model.offsets[k], model.offsets[k + 1])
    names = ("wx", "wy", "Rx", "Ry", "dx", "dy", "fx", "fy", "L")
    el = {key: np.array([p["element"][i][e] if p["element"][i] is not None else [] for p in rows])
          for i, key in enumerate(names)}
    ch = model.level_channels(k)
    X = np.array([p["law"]["x"][ch] for p in rows]).reshape(len(rows), -1)
    P = np.array([p["law"]["P"][ch] for p in rows]).reshape(len(rows), -1)
    for i, eid in enumerate(sub.ids):
        cols[f"d{eid}_x"], cols[f"d{eid}_y"] = el["dx"][:, i], el["dy"][:, i]
        where = np.flatnonzero(sub.channels.element == i)  # its channels: x, y (component) or one (axial)
        if len(where) == 2:
            cols[f"del{eid}_x"], cols[f"del{eid}_y"] = X[:, where[0]], X[:, where[1]]
            cols[f"P{eid}_x"], cols[f"P{eid}_y"] = P[:, where[0]], P[:, where[1]]
        else:
            cols[f"L{eid}"] = el["L"][:, i]
            cols[f"del{eid}"], cols[f"P{eid}"] = X[:, where[0]], P[:, where[0]]
        cols[f"f{eid}_x"], cols[f"f{eid}_y"] = el["fx"][:, i], el["fy"][:, i]
        cols[f"f{eid}_mag"] = np.hypot(el["fx"][:, i], el["fy"][:, i])
    cols["f8_x"], cols["f8_y"] = level("f8x"), level("f8y")
    flags = [channel_flags(sub, x) for x in X]
    cols["n_branch_viol"] = np.array([f[0].sum() for f in flags], dtype=float)
    cols["n_tested_viol"] = np.array([f[1].sum() for f in flags], dtype=float)
    cols["facet_tension"] = (cols["F8"] < 0.0).astype(float)
    return cols


def chain_columns(history: ChainHistory) -> dict[str, np.ndarray]:
    """The chain's result table (docs/CHAIN.md §5) from the steps that reached a residual evaluation."""
    model, loads = history.model, history.loads
    steps = [s for s in history.steps if s.parts is not None]
    K = len(steps)
    values = loads.values[:K]
    cols: dict[str, np.ndarray] = {"t": loads.t[:K], "F13": values[:, -1, 0], "F23": values[:, -1, 1],
                                   "M3": values[:, -1, 2]}
    for k in range(model.n - 1):
        if np.any(values[:, k] != 0.0):
            for i, name in enumerate(("F13", "F23", "M3")):
                cols[f"{model.chain.vertebrae[k + 1]}.{name}"] = values[:, k, i]
    Q = np.array([s.q for s in steps]).reshape(K, model.n, -1)
    for k in range(model.n):
        v = f"V{k + 1}."
        cols[v + "x"], cols[v + "y"], cols[v + "theta"] = Q[:, k, OX], Q[:, k, OY], Q[:, k, THETA]
    branch = np.zeros(K)
    for k in range(model.n):
        level = _level_columns(model, k, steps)
        branch += level["n_branch_viol"]
        cols.update({f"L{k + 1}.{name}": value for name, value in level.items()})
    cols["n_branch_viol"] = branch
    cols["iterations"] = np.array([s.record.iterations for s in steps], dtype=float)
    cols["residual_inf"] = np.array([s.record.residual_inf[-1] if s.record.residual_inf else math.nan
                                     for s in steps])
    cols["converged"] = np.array([float(s.record.converged) for s in steps])
    cols["wall_s"] = np.array([s.wall_s for s in steps])
    return cols
