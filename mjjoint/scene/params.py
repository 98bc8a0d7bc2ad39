"""Where an mjjoint scene keeps its parameters inside the MuJoCo model.

The compiled tissue law (``mjjoint/engine/native/tissue.c``, run by the engine plugin
``mjjoint.tissue``) and the exporter read them from the model itself, at every evaluation. Every layout below is
stated once, in the plugin's header ``mjjoint/engine/native/layout.h``, and read from there (:mod:`mjjoint.layout`).

* numeric ``mjjoint_options`` (:data:`OPTIONS`): schema version, element model,
  velocity switch and form, slack switch, and whether native tendon springs carry
  the elastic part (axial model without slack).
* ``tendon_user`` of every element tendon (:data:`USER`, ``nuser_tendon`` =
  :data:`NUSER`): element id (> 0 marks an element tendon), κ, A1..A5 (SI), the
  §5.1 initial-force rule, the optional component signs, and the derived slack
  rule, component signs u = κσ, reference vector I and rest length L0; in a scene
  with a law through failure (MODEL.md §18) or an element of its own element model, then :data:`LAW`
  (``nuser_tendon`` = :data:`NUSER_LAW`): the law kind (:data:`LAW_CODE`), that law's parameters (SI) and the
  element's own element model (:data:`OWN_MODEL_CODE`; 0: the scene's).
* the tissue plugin's state (``mjData.plugin_state``, :mod:`mjjoint.engine.state`): the numerics' ids,
  ``[mode (1 = quasi-static), dt, damage commit]`` and per element ``[x_prev(2), x_now(2), x_max]``.
  ``mjData.userdata`` is the user's: an mjjoint scene neither reads nor writes it.
* further numerics (``mjjoint_alpha``, ``mjjoint_initial``, ``mjjoint_t1_facet``,
  ``mjjoint_c7_facet``, ``mjjoint_loads0``) carry the rest of the joint description.
* for a reader of the MJCF, each element's law constants also stand in numerics named by
  element and constant (``mjjoint_elem3_A1`` … ``mjjoint_elem3_A5``, :func:`constant_name`), and a
  comment in ``<tendon>`` names the ``user`` fields (:data:`USER_COMMENT`). The user data stay what
  the callback and the exporter read; :func:`check_named_constants` refuses a scene whose named
  constants and user data disagree (an edit of one of the two).
"""

from __future__ import annotations

import mujoco
import numpy as np

from mjjoint.errors import MjjointError
from mjjoint.layout import LAYOUT, SCHEMA_VERSION

__all__ = [
    "CHAIN_MARKER",
    "CHAIN_VERSION",
    "FORM_CODE",
    "LAW",
    "LAW_CODE",
    "LAW_PARAMETERS",
    "LEVEL_NAME",
    "MODEL_CODE",
    "NAMED_CONSTANTS",
    "NUSER",
    "NUSER_LAW",
    "OPTIONS",
    "OWN_MODEL_CODE",
    "SCHEMA_VERSION",
    "SLACK_CODE",
    "USER",
    "USER_COMMENT",
    "SceneError",
    "chain_levels",
    "check_named_constants",
    "constant_name",
    "element_tendons",
    "level_prefix",
    "level_tendons",
    "numeric",
    "set_numeric",
    "write_law",
]

OPTIONS = LAYOUT["OPTIONS"]
USER = LAYOUT["TENDON_USER"]
NUSER = len(USER)
U = {name: i for i, name in enumerate(USER)}
LAW = LAYOUT["TENDON_LAW"]
"""The fields after :data:`USER` in a scene with a law through failure (MODEL.md §18) or an element of its own element
model: ``nuser_tendon`` = :data:`NUSER_LAW`; a scene of Eq 2.1 elements only, all in the scene's model, keeps
:data:`NUSER`."""
LAW_PARAMETERS = LAW[1:LAW.index("element_model")]
"""The parameters of the ligament law through failure among :data:`LAW`'s fields (SI; MODEL.md §18)."""
NUSER_LAW = NUSER + len(LAW)
L = {name: NUSER + i for i, name in enumerate(LAW)}
"""Positions of :data:`LAW`'s fields in a tendon's user row."""
LAW_CODE = {name: i for i, name in enumerate(LAYOUT["LAW_KIND"])}
_LAW_ATTRIBUTE = {"toe_end": "toe_end", "stiffness": "stiffness", "yield": "yield_deflection",
                  "yield_force": "yield_force", "failure": "failure_deflection", "failure_force": "failure_force",
                  "decay": "decay", "rate_sensitivity": "rate_sensitivity", "reference_strain_rate": "reference_rate",
                  "toe_stiffness": "toe_stiffness"}
"""The attribute of :class:`mjjoint.law.failure.FailureLaw` that each of :data:`LAW_PARAMETERS` holds."""
NAMED_CONSTANTS = ("A1", "A2", "A3", "A4", "A5")
"""The user fields that also stand in named numerics (:func:`constant_name`)."""
USER_COMMENT = (f" Element tendons: user = {' '.join(USER)} (SI: A1 N, A2 N/m, A3 N/m^2, A4 N/m^3, A5 N s/m^2; "
                "kappa +1 tension, -1 compression; mjjoint/scene/params.py). The constants A1..A5 also stand in "
                "the numerics mjjoint_<tendon>_A<k> and must agree with user (a scene that differs is refused): "
                "edit the joint JSON and rebuild with 'mjjoint scene'. ")
"""The comment that names the ``user`` fields in a scene's ``<tendon>`` section."""
MODEL_CODE = {name: i for i, name in enumerate(LAYOUT["ELEMENT_MODEL"])}
OWN_MODEL_CODE = {(None if name == "scene" else name): i for i, name in enumerate(LAYOUT["OWN_MODEL"])}
"""An element's own element model in its law block (``element_model``): None (the scene's), or its model."""
FORM_CODE = {name: i for i, name in enumerate(LAYOUT["VELOCITY_FORM"])}
SLACK_CODE = {(None if name == "none" else name): i for i, name in enumerate(LAYOUT["SLACK_MODE"])}
TENDON_PREFIX = "elem"
TESTED_SUFFIX = "_tested_range"
"""Numeric ``mjjoint_{tendon}_tested_range`` = [lo, hi] [m]: the element's ``tested_range`` (only where the
joint gives one; MODEL.md §11)."""
FITTED_ON = "mjjoint_fitted_on"
FITTED_ON_SEPARATOR = ";"
"""Text ``mjjoint_fitted_on``: the data sets of the joint's ``calibration.fitted_on``, separated by ``;`` (only
where the joint names some): ``mjjoint validate SCENE.xml`` then marks those comparisons ``fitted``."""
CHAIN_MARKER = "mjjoint_chain"
"""Numeric ``[version, number of levels]`` that marks a chain scene (docs/CHAIN.md)."""
CHAIN_VERSION = 1
LEVEL_NAME = "mjjoint_level"
"""Text holding a chain level's name (prefixed with the level's prefix)."""


def write_law(row: np.ndarray, law) -> None:
    """Put a law through failure (a :class:`mjjoint.law.failure.FailureLaw`) into a tendon's user ``row`` of
    :data:`NUSER_LAW` numbers: its kind and :data:`LAW_PARAMETERS` (SI)."""
    row[L["law_kind"]] = LAW_CODE["ligament_failure"]
    for name in LAW_PARAMETERS:
        row[L[name]] = getattr(law, _LAW_ATTRIBUTE[name])


def level_prefix(k: int) -> str:
    """Name prefix of chain level ``k`` (1 = the bottom level)."""
    return f"L{k}_"


def chain_levels(model) -> int | None:
    """Number of levels of a chain scene, None for a single-joint scene.

    Raises
    ------
    SceneError
        If the chain marker is malformed.
    """
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, CHAIN_MARKER) < 0:
        return None
    version, n = numeric(model, CHAIN_MARKER, 2)
    if int(version) != CHAIN_VERSION or not (n >= 1 and n == int(n)):
        raise SceneError(f"custom numeric '{CHAIN_MARKER}' must hold [{CHAIN_VERSION}, number of levels], "
                         f"it holds {[float(version), float(n)]}")
    return int(n)


class SceneError(MjjointError, ValueError):
    """A MuJoCo model that is not a valid mjjoint scene; the message names what is wrong."""


def numeric(model, name: str, size: int | None = None) -> np.ndarray:
    """The data of numeric field ``name`` (a view into ``model.numeric_data``).

    Raises
    ------
    SceneError
        If the model has no such field, or it does not hold ``size`` numbers.
    """
    try:
        nid = model.numeric(name).id
    except KeyError:
        raise SceneError(f"scene has no custom numeric '{name}'") from None
    if size is not None and model.numeric_size[nid] != size:
        raise SceneError(f"custom numeric '{name}' must hold {size} numbers, "
                         f"it holds {model.numeric_size[nid]}")
    adr, size = model.numeric_adr[nid], model.numeric_size[nid]
    return model.numeric_data[adr:adr + size]


def set_numeric(model, name: str, values) -> None:
    """Overwrite numeric field ``name`` of a compiled model (same size)."""
    numeric(model, name)[:] = values


def level_tendons(model, prefix: str) -> list[int]:
    """Ids of the element tendons of the level whose names start with ``prefix`` (all for ``""``)."""
    return [t for t in element_tendons(model) if not prefix or model.tendon(t).name.startswith(prefix + TENDON_PREFIX)]


def element_tendons(model) -> list[int]:
    """Ids of the element tendons, in model order (the tissue law's slot order)."""
    if model.nuser_tendon < NUSER:
        return []
    return [t for t in range(model.ntendon) if model.tendon_user[t, U["id"]] > 0]


def constant_name(tendon: str, constant: str) -> str:
    """Name of the numeric holding law constant ``constant`` (``"A1"`` … ``"A5"``) of element tendon ``tendon``."""
    return f"mjjoint_{tendon}_{constant}"


def check_named_constants(model, source: str) -> None:
    """Raise if a named law constant (:func:`constant_name`) differs from its tendon's user data.

    Scenes without the named numerics (older ones) pass.

    Raises
    ------
    SceneError
        Naming ``source``, the numeric, the tendon and both values.
    """
    for t in element_tendons(model):
        tendon = model.tendon(t).name
        for constant in NAMED_CONSTANTS:
            name = constant_name(tendon, constant)
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name) < 0:
                continue
            named = numeric(model, name, 1)[0]
            user = model.tendon_user[t, U[constant]]
            if named != user:
                raise SceneError(f"{source}: custom numeric '{name}' = {float(named)!r} differs from tendon "
                                 f"'{tendon}' user {constant} = {float(user)!r} (the user data are what the engine "
                                 "uses): edit the joint JSON and rebuild the scene with 'mjjoint scene'")
