"""Compile a scene file into a MuJoCo model, with the project's errors."""

from __future__ import annotations

from pathlib import Path

import mujoco

from mjjoint.scene.params import SceneError, check_named_constants

__all__ = ["load_model"]


def load_model(path: Path) -> mujoco.MjModel:
    """Compile a scene file, turning MuJoCo's errors into the project's."""
    if not path.is_file():
        raise SceneError(f"{path}: no such scene file")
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
