"""Owner of MuJoCo's global passive-force callback: the compiled Eq 2.1 law.

The law of Eddy (1977) Eq 2.1 (MODEL.md §5) acts on the scene's element tendons
from ``mjjoint/engine/native/passive.c``, compiled at install time and loaded here with
ctypes. ``mujoco.set_mjcb_passive`` is process-global, so:

* the C callback dispatches on the model it is called with and returns at once for
  any model that is not an mjjoint scene (no numeric ``mjjoint_options``);
* one :class:`PassiveForces` object owns the callback while it is installed and
  restores the previous callback on exit;
* being compiled code, it does not break model compilation the way a Python
  callback does (DESIGN.md §4).

Examples
--------
>>> from mjjoint.resources import scene_path
>>> model = mujoco.MjModel.from_xml_path(str(scene_path("c7t1_circle.xml")))
>>> data = mujoco.MjData(model)
>>> data.qpos[:] = 0.0
>>> data.qpos[model.joint("C7_rot").qposadr[0]] = 0.01  # flex C7 by 0.01 rad
>>> mujoco.mj_forward(model, data)
>>> float(abs(data.qfrc_passive).max())  # without the callback the tissue is inert
0.0
>>> with PassiveForces():
...     mujoco.mj_forward(model, data)
>>> bool(abs(data.qfrc_passive).max() > 1.0)  # with it, Eq 2.1 acts on C7
True
"""

from __future__ import annotations

import ctypes
import glob
import importlib.machinery
import os
import threading
from types import TracebackType

import mujoco

from mjjoint.errors import MjjointError

__all__ = ["NativeBuildError", "PassiveForces", "callback_pointer"]

_LIB: ctypes.CDLL | None = None


class NativeBuildError(MjjointError, RuntimeError):
    """The compiled callback is missing or was built for another mujoco."""


def _load() -> ctypes.CDLL:
    """Load ``mjjoint/engine/_passive*.so`` once, after making libmujoco's symbols global."""
    global _LIB
    if _LIB is not None:
        return _LIB
    here = os.path.dirname(os.path.abspath(__file__))
    found = [p for suffix in importlib.machinery.EXTENSION_SUFFIXES
             for p in glob.glob(os.path.join(here, "_passive" + suffix))]
    if not found:
        raise NativeBuildError(
            f"the compiled passive callback (_passive*.so) is not in {here}; "
            "reinstall mjjoint (pip install -e .) so that setup.py builds it")
    # The callback calls mj_* functions; the mujoco bindings load libmujoco with
    # RTLD_LOCAL, so load it again with RTLD_GLOBAL (same handle, now global).
    libs = glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*"))
    for path in libs:
        ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
    lib = ctypes.CDLL(found[0])
    lib.mjjoint_header_version.restype = ctypes.c_int
    built = lib.mjjoint_header_version()
    if built != mujoco.mj_version():
        raise NativeBuildError(
            f"the passive callback was built against mujoco headers {built}, but mujoco "
            f"{mujoco.mj_version()} is installed; reinstall mjjoint to rebuild it")
    _LIB = lib
    return lib


def callback_pointer() -> ctypes._CFuncPtr:
    """The ctypes handle of the C function ``mjjoint_passive``."""
    return _load().mjjoint_passive


class PassiveForces:
    """Context manager that installs the compiled callback and restores the previous one.

    The callback is global to the process, so the contexts share it: the first to enter
    installs it and the last to exit restores what was there before (reference counted,
    thread-safe — engine sweeps run cases on several threads of one worker). The callback
    keeps no state and acts only on models that carry mjjoint's parameters (see
    :mod:`mjjoint.scene.params`), so other models can be compiled and stepped meanwhile.

    Raises
    ------
    NativeBuildError
        If the compiled library is missing or was built for another mujoco.
    """

    _lock = threading.Lock()
    _count = 0
    _previous: object = None

    def __init__(self) -> None:
        self._fn = callback_pointer()
        self._entered = False

    def __enter__(self) -> PassiveForces:
        with PassiveForces._lock:
            if PassiveForces._count == 0:
                PassiveForces._previous = mujoco.get_mjcb_passive()
                mujoco.set_mjcb_passive(self._fn)
            PassiveForces._count += 1
            self._entered = True
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        with PassiveForces._lock:
            if not self._entered:
                return
            self._entered = False
            PassiveForces._count -= 1
            if PassiveForces._count == 0:
                mujoco.set_mjcb_passive(PassiveForces._previous)
                PassiveForces._previous = None
