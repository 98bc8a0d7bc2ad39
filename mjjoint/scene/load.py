"""Compile a scene file into a MuJoCo model, with the project's errors."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import mujoco

from mjjoint.errors import InputError
from mjjoint.scene.params import SceneError, check_named_constants

__all__ = ["DESCRIPTIONS", "check_not_a_description", "description_kind", "load_model", "not_a_scene"]

#: The JSON descriptions a scene is built from: schema → (what the file is, the command that builds its scene).
DESCRIPTIONS: dict[str, tuple[str, str]] = {
    "eddy-c7t1-joint/1": ("joint description", "mjjoint scene"),
    "eddy-chain/1": ("chain description", "mjjoint chain"),
}


def description_kind(obj: Any) -> str | None:
    """What the parsed document ``obj`` is when its ``schema`` is one of :data:`DESCRIPTIONS` ("joint description",
    "chain description"), else None."""
    schema = obj.get("schema") if isinstance(obj, Mapping) else None
    return DESCRIPTIONS[schema][0] if isinstance(schema, str) and schema in DESCRIPTIONS else None


def check_not_a_description(obj: Any, what: str, schema: str, doc: str, source: str | None = None) -> None:
    """Refuse a joint or chain description (:func:`description_kind`) read where ``what`` (schema ``schema``,
    documented in ``doc``; with its article) belongs, e.g. given to ``mjjoint sweep``.

    Raises
    ------
    InputError
        Field ``schema``: says what the file is and what belongs there.
    """
    kind = description_kind(obj)
    if kind is not None:
        raise InputError("schema", f"'{schema}'; this is a {kind}, not {what} ({doc})", obj["schema"],
                         source=source)


def not_a_scene(path: Path) -> str | None:
    """Why the file ``path`` (named ``*.json``) is no MJCF scene, with the command that builds its scene; None for a
    file of any other name (MuJoCo's parser judges it).

    A joint description (``eddy-c7t1-joint/1``) names ``mjjoint scene``, a chain description (``eddy-chain/1``)
    ``mjjoint chain``, any other JSON file both.
    """
    if path.suffix.lower() != ".json":
        return None
    try:
        obj = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        obj = None
    schema = obj.get("schema") if description_kind(obj) else None
    if schema is None:
        return ("this is a JSON file, not an MJCF scene (.xml): build a scene from a joint description "
                "(eddy-c7t1-joint/1) with 'mjjoint scene JOINT.json --out SCENE.xml', from a chain description "
                "(eddy-chain/1) with 'mjjoint chain CHAIN.json --out SCENE.xml'")
    what, builder = DESCRIPTIONS[schema]
    return f"this is a {what} ({schema}), not an MJCF scene (.xml): build its scene with '{builder} {path} --out " \
           "SCENE.xml'"


def load_model(path: Path, *, expected: str = "") -> mujoco.MjModel:
    """Compile a scene file, turning MuJoCo's errors into the project's.

    A joint or chain description (or any ``*.json``) is refused with the command that builds its scene
    (:func:`not_a_scene`), followed by ``expected`` (what the command takes instead), if given.
    """
    if not path.is_file():
        raise SceneError(f"{path}: no such scene file")
    reason = not_a_scene(path)
    if reason is not None:
        raise SceneError(f"{path}: {reason}" + (f"; {expected}" if expected else ""))
    try:
        path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise SceneError(f"{path}: MuJoCo cannot load the scene: not UTF-8 text") from None
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise SceneError(f"{path}: MuJoCo cannot load the scene: {exc}") from None
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, "mjjoint_options") < 0:
        raise SceneError(f"{path}: not an mjjoint scene: this MuJoCo model has no custom numeric 'mjjoint_options' "
                         "(the joint's parameters); build a scene with 'mjjoint scene JOINT.json' or 'mjjoint chain'")
    check_named_constants(model, str(path))
    return model
