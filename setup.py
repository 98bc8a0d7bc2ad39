"""Build step of mjjoint's compiled library: the passive-force callback (``mjjoint/engine/native/passive.c``)
and the quasi-static residual kernel (``mjjoint/engine/native/equilibrium.c``).

The callback is a plain shared library loaded with ctypes (not a Python extension
module). It is compiled against the headers of the mujoco found in the build
environment; the library reports the header version it was built with
(``mjjoint_header_version``), which mjjoint checks against ``mujoco.mj_version()`` at
load time, because mjModel/mjData layouts change between releases.
All other metadata lives in pyproject.toml.
"""

from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext


class BuildPassive(build_ext):
    """Point the extension at the headers of the build environment's mujoco."""

    def run(self):
        import mujoco

        include = Path(mujoco.__file__).parent / "include"
        for ext in self.extensions:
            ext.include_dirs.append(str(include))
        super().run()

    def get_export_symbols(self, ext):
        return ["mjjoint_passive", "mjjoint_header_version", "mjjoint_qs_residual", "mjjoint_qs_differences"]


setup(
    ext_modules=[Extension("mjjoint.engine._passive", sources=["mjjoint/engine/native/passive.c",
                                                                     "mjjoint/engine/native/equilibrium.c"],
                           extra_compile_args=["-O2", "-std=c99"])],
    cmdclass={"build_ext": BuildPassive},
)
