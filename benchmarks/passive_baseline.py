"""The tissue forces as MuJoCo's global passive callback: the baseline the engine plugin is measured against.

A benchmark's helper, not part of the package: ``benchmarks/engine_speed.py`` times the plugin against it and
``tests/engine/test_plugin.py``, ``tests/engine/test_passive.py`` compare their forces (both import it from here).

Every mjjoint scene declares the engine plugin ``mjjoint.tissue`` (:mod:`mjjoint.native`), which
adds Eq 2.1's forces in ``mj_passive``; no run path installs a global callback any more. The
plain callback ``mjjoint_passive`` (``mjjoint/engine/native/passive.c``, the same C function
``mjjoint_tissue_forces`` behind a different entry) is kept for one reason: to measure the plugin
against the way the forces were computed before it, on the same scene without its plugin
instance (:func:`without_plugin`): the same ``qfrc_passive`` (``tests/engine/test_plugin.py``) and
the speed ratio (``benchmarks/engine_speed.py``). On a model that has the plugin the callback
does nothing, so the forces are never added twice.

``mujoco.set_mjcb_passive`` is process-global, so one :class:`PassiveForces` context owns the
callback while it is installed and restores the previous one on exit (reference counted).

Examples
--------
>>> import mjjoint  # registers the plugin, loads the library
>>> from mjjoint.resources import scene_path
>>> model = without_plugin(scene_path("c7t1_circle.xml"))
>>> data = mujoco.MjData(model)
>>> data.qpos[model.joint("C7_rot").qposadr[0]] = 0.01  # flex C7 by 0.01 rad
>>> mujoco.mj_forward(model, data)
>>> float(abs(data.qfrc_passive).max())  # without the plugin the tissue is inert
0.0
>>> with PassiveForces():
...     mujoco.mj_forward(model, data)
>>> bool(abs(data.qfrc_passive).max() > 1.0)  # with the callback, Eq 2.1 acts on C7
True
"""

from __future__ import annotations

import ctypes
import os
import threading
from types import TracebackType

import mujoco

from mjjoint.native import PLUGIN, library

__all__ = ["PassiveForces", "callback_pointer", "without_plugin"]


def callback_pointer() -> ctypes._CFuncPtr:
    """The ctypes handle of the C function ``mjjoint_passive``."""
    return library().mjjoint_passive


def without_plugin(path: str | os.PathLike) -> mujoco.MjModel:
    """The scene at ``path`` compiled without its ``mjjoint.tissue`` plugin instances: its tissue inert unless
    :class:`PassiveForces` is active. Compiled from the same MJCF as ``MjModel.from_xml_path(path)``, so every
    other number is the same."""
    spec = mujoco.MjSpec.from_file(str(path))
    for plugin in list(spec.plugins):
        if plugin.plugin_name == PLUGIN:
            spec.delete(plugin)
    return spec.compile()


class PassiveForces:
    """Context manager that installs the compiled callback and restores the previous one.

    The callback is global to the process, so the contexts share it: the first to enter
    installs it and the last to exit restores what was there before (reference counted,
    thread-safe). It keeps no state and acts only on models that carry mjjoint's parameters
    and no plugin instance.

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
