"""The tissue plugin's state in ``mjData.plugin_state``: quasi-static mode and the elements' deflections.

An ``mjjoint.tissue`` instance keeps, in its plugin state (``nstate``; layout ``MJJ_TISSUE_STATE``,
``MJJ_QUASISTATIC``, ``MJJ_ELEMENT_SLOT`` of ``native/layout.h``, read by :mod:`mjjoint.layout`), the ids of the
model's numerics, then ``[mode (1 = quasi-static), dt, damage commit]``, then one slot per tendon ``[x_prev(2),
x_now(2), x_max]`` (the element tendons use the first ones, in model order; ``x_max`` the damage state of a law
through failure, MODEL.md §18). ``mjData.userdata`` stays the user's: the plugin neither
reads nor writes it. The state is copied by ``mj_copyData``, pickled with the data and reset by ``mj_resetData``
(dynamic mode, slots at zero).

Examples
--------
>>> import mujoco
>>> from mjjoint.resources import scene_path
>>> model = mujoco.MjModel.from_xml_path(str(scene_path("c7t1_circle.xml")))
>>> data = mujoco.MjData(model)
>>> data.qpos[model.joint("C7_rot").qposadr[0]] = 0.01
>>> mujoco.mj_forward(model, data)
>>> bool(abs(slots(model, data)[0, X_NOW]).max() > 0)  # the first element's current deflections
True
>>> model.nuserdata  # the shipped scenes claim no userdata: it is the user's (tests/scene/test_attach.py)
0
"""

from __future__ import annotations

import mujoco
import numpy as np

from mjjoint.layout import LAYOUT
from mjjoint.native import PLUGIN, library
from mjjoint.scene.params import SceneError

__all__ = ["COMMIT", "DT", "MODE", "X_MAX", "X_NOW", "X_PREV", "commit_damage", "quasistatic", "slots",
           "tissue_state"]

_HEAD = len(LAYOUT["TISSUE_STATE"])
_QS = len(LAYOUT["QUASISTATIC"])
_SLOT = len(LAYOUT["ELEMENT_SLOT"])
MODE = LAYOUT["QUASISTATIC"].index("mode")
DT = LAYOUT["QUASISTATIC"].index("dt")
X_PREV = slice(LAYOUT["ELEMENT_SLOT"].index("x_prev_0"), LAYOUT["ELEMENT_SLOT"].index("x_prev_1") + 1)
X_NOW = slice(LAYOUT["ELEMENT_SLOT"].index("x_now_0"), LAYOUT["ELEMENT_SLOT"].index("x_now_1") + 1)
"""Columns of a slot: the previous (quasi-static) and the current deflections (component model: x, y; axial:
the first)."""
X_MAX = LAYOUT["ELEMENT_SLOT"].index("x_max")
"""Column of a slot: the damage state of a law through failure (MODEL.md §18), the largest deflection committed."""
COMMIT = LAYOUT["QUASISTATIC"].index("damage_commit")
"""Entry of :func:`quasistatic`: 1 after a step (the plugin's advance), until the next evaluation, at the accepted
state, has committed every element's deflection to its damage state."""


def tissue_state(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The state of the model's first ``mjjoint.tissue`` instance (a writable view into ``data.plugin_state``).

    Raises
    ------
    SceneError
        If the model has no instance of the plugin.
    """
    slot = library().mjjoint_plugin_slot()
    for i, s in enumerate(model.plugin):
        if int(s) == slot:
            adr, n = int(model.plugin_stateadr[i]), int(model.plugin_statenum[i])
            return data.plugin_state[adr:adr + n]
    raise SceneError(f"the model has no instance of the engine plugin {PLUGIN}")


def quasistatic(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """``[mode, dt, damage commit]`` (a writable view): mode 1 with dt > 0 is quasi-static (rates (x − x_prev) / dt)."""
    return tissue_state(model, data)[_HEAD:_HEAD + _QS]


def slots(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The tendons' slots, shape (ntendon, 4) (a writable view; the element tendons' are the first rows)."""
    return tissue_state(model, data)[_HEAD + _QS:].reshape(-1, _SLOT)


def commit_damage(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """A converged quasi-static step's deflections enter the damage states: ``x_max ← max(x_max, x_now)`` of every
    slot (the axial deflection; MODEL.md §18). The plugin does the same itself after each dynamic step."""
    s = slots(model, data)
    np.maximum(s[:, X_MAX], s[:, X_NOW.start], out=s[:, X_MAX])
