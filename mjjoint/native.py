"""mjjoint's compiled library and its MuJoCo engine plugin ``mjjoint.tissue``.

``mjjoint/engine/libmjjoint_tissue.so`` (built by ``pip install``, sources in
``mjjoint/engine/native/``) holds Eq 2.1's tissue forces as the engine plugin
:data:`PLUGIN` (passive-force capability), the same forces as a plain passive callback
(the measured baseline, ``benchmarks/passive_baseline.py``) and the quasi-static residual kernel.
``import mjjoint`` loads it with ``mujoco.mj_loadPluginLibrary`` (:func:`register_plugin`),
which registers the plugin, so that any scene that declares it (every scene mjjoint writes:
``<extension><plugin plugin="mjjoint.tissue"><instance name="tissue"/></plugin></extension>``)
runs with its tissue forces in ``mj_step``, ``mujoco.rollout``, ``mujoco.batch`` and the viewer.
A process that has not loaded the library refuses such a scene with MuJoCo's
"unrecognized plugin" error instead of running it without tissue. MuJoCo's ``simulate``
loads it when the library is copied into its ``mujoco_plugin`` directory
(:func:`library_path` says where the file is).

This module sits on the ground floor (docs/DESIGN.md §2) because every floor above needs
the plugin registered: the scene builder compiles models that declare it.

Examples
--------
>>> import mujoco
>>> from mjjoint.resources import scene_path
>>> model = mujoco.MjModel.from_xml_path(str(scene_path("c7t1_circle.xml")))
>>> has_plugin(model)
True
>>> data = mujoco.MjData(model)
>>> data.qpos[model.joint("C7_rot").qposadr[0]] = 0.01  # flex C7 by 0.01 rad
>>> mujoco.mj_forward(model, data)
>>> bool(abs(data.qfrc_passive).max() > 1.0)  # the plugin's Eq 2.1 forces act on C7
True
"""

from __future__ import annotations

import ctypes
import sys
from pathlib import Path

import mujoco
import numpy as np

from mjjoint.errors import MjjointError

__all__ = ["PLUGIN", "PLUGIN_INSTANCE", "NativeBuildError", "element_laws", "has_plugin", "library", "library_path",
           "register_plugin"]

PLUGIN = "mjjoint.tissue"
"""Name of the engine plugin (``MJJ_PLUGIN_NAME`` in ``native/tissue.h``)."""

PLUGIN_INSTANCE = "tissue"
"""Name of the plugin's one instance in a scene."""

_LIB: ctypes.CDLL | None = None
_ERROR: str | None = None


class NativeBuildError(MjjointError, RuntimeError):
    """The compiled library is missing or was built for another mujoco."""


def library_path() -> Path:
    """Path of the compiled library (``libmjjoint_tissue.so``; ``.dylib`` on macOS), whether or not it exists."""
    suffix = ".dylib" if sys.platform == "darwin" else ".so"
    return Path(__file__).resolve().parent / "engine" / f"libmjjoint_tissue{suffix}"


def _open() -> ctypes.CDLL:
    path = library_path()
    if not path.is_file():
        raise NativeBuildError(f"the compiled tissue library {path.name} is not in {path.parent}; reinstall "
                               "mjjoint (pip install -e .) so that setup.py builds it")
    # MuJoCo's own loader runs the library's registration of the plugin; ctypes then gets the same handle.
    mujoco.mj_loadPluginLibrary(str(path))
    lib = ctypes.CDLL(str(path))
    lib.mjjoint_header_version.restype = ctypes.c_int
    lib.mjjoint_plugin_slot.restype = ctypes.c_int
    lib.mjjoint_element_laws.restype = ctypes.c_int
    lib.mjjoint_element_laws.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    built = lib.mjjoint_header_version()
    if built != mujoco.mj_version():
        raise NativeBuildError(f"the tissue library was built against mujoco headers {built}, but mujoco "
                               f"{mujoco.mj_version()} is installed; reinstall mjjoint to rebuild it")
    if lib.mjjoint_plugin_slot() < 0:
        raise NativeBuildError(f"the tissue library loaded but the engine plugin {PLUGIN} is not registered")
    return lib


def register_plugin() -> str | None:
    """Load the library and register the plugin (once per process); the reason it failed, or None.

    Called by ``import mjjoint``, which must not fail for want of a build: :func:`library`
    raises the same reason when the library is needed.
    """
    global _LIB, _ERROR
    if _LIB is None and _ERROR is None:
        try:
            _LIB = _open()
        except (NativeBuildError, OSError) as exc:
            _ERROR = str(exc)
    return _ERROR


def library() -> ctypes.CDLL:
    """The loaded library (the plugin registered).

    Raises
    ------
    NativeBuildError
        If the library is missing, cannot be loaded or was built for another mujoco.
    """
    register_plugin()
    if _LIB is None:
        raise NativeBuildError(_ERROR)
    return _LIB


def has_plugin(model: mujoco.MjModel) -> bool:
    """Whether ``model`` has an instance of the plugin :data:`PLUGIN` (its tissue forces run in ``mj_passive``)."""
    slot = library().mjjoint_plugin_slot()
    return any(int(s) == slot for s in model.plugin)


def element_laws(model: mujoco.MjModel, data: mujoco.MjData, elements: int) -> np.ndarray:
    """Eq 2.1's law forces of a scene's ``elements`` element tendons at the current (forwarded) state, as the
    plugin evaluates and applies them: (elements, 2), in the plugin state's slot order (component model: P along
    the paper's x and y; axial: P, 0). Nothing is applied; the slots' current deflections are rewritten (the same
    values).

    Raises
    ------
    NativeBuildError
        If the library is not loaded, or the model is not an mjjoint scene.
    MjjointError
        If ``elements`` is not the number of element tendons the library writes (those whose ``tendon_user[0]``,
        the element id, is > 0, as the C loop counts them): the library writes 2 values per element into a buffer
        sized here, unchecked, so a mismatch is refused before the call.
    """
    # The C function takes no capacity: count what it will write by its own rule (tissue.c, each_element).
    if model.ntendon and model.nuser_tendon < 1:
        raise MjjointError(f"element_laws: the model's {model.ntendon} tendons carry no tendon_user data "
                           "(not an mjjoint scene)")
    writes = int(np.count_nonzero(model.tendon_user[:, 0] > 0.0)) if model.ntendon else 0
    if writes != elements:
        raise MjjointError(f"element_laws: the model has {writes} element tendons (tendon_user[0] > 0), the buffer "
                           f"is sized for {elements} elements: refused (the library would write {2 * writes} values "
                           f"into {2 * elements})")
    out = np.zeros((elements, 2))
    if library().mjjoint_element_laws(model._address, data._address, out.ctypes.data) != 0:
        raise NativeBuildError("element_laws: the model is not an mjjoint scene (no mjjoint_options)")
    return out
