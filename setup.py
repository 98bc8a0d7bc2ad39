"""Build step of mjjoint's compiled library ``mjjoint/engine/libmjjoint_tissue.so``.

One shared library, compiled from ``mjjoint/engine/native/``:

* ``layout.h``: every layout shared with Python (read by ``mjjoint.layout``), reported by ``layout.c``;
* ``law.c``: the tissue laws (Eq 2.1), apart from the drives;
* ``tissue.c``: Eq 2.1's tissue forces on an mjjoint scene (the law, both element models, the load table);
* ``plugin.c``: the MuJoCo engine plugin ``mjjoint.tissue`` (passive-force capability), registered when the
  library is loaded (``mj_loadPluginLibrary`` at ``import mjjoint``, or MuJoCo's ``simulate`` from its
  ``mujoco_plugin`` directory);
* ``passive.c``: the same forces as a plain passive callback (the measured baseline), the header version and a
  clock for MuJoCo's stage timers;
* ``equilibrium.c``: the quasi-static residual kernel.

It is a plain shared library (not a Python extension module, so its name carries no ABI tag), linked against the
build environment's ``libmujoco`` (resolved at run time to the one already loaded, by its soname) and compiled
against that mujoco's headers; it reports the header version it was built with (``mjjoint_header_version``),
which mjjoint checks against ``mujoco.mj_version()`` at load time, because mjModel/mjData layouts change between
releases (the plugin checks the same before registering itself). Beside it goes its build record
(``libmjjoint_tissue.json``: the mujoco version, header version and sources digest, ``mjjoint/native_build.py``),
which ``import mjjoint`` reads before loading: a library built for another MuJoCo (pip's isolated build takes the
newest) is rebuilt into a per-version cache instead (docs/INSTALL.md). All other metadata lives in pyproject.toml.
"""

import importlib.util
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

LIBRARY = "mjjoint.engine.libmjjoint_tissue"
ROOT = Path(__file__).resolve().parent


def _native_build():
    """``mjjoint/native_build.py`` alone (importing the package would load the library it is about to build)."""
    spec = importlib.util.spec_from_file_location("_mjjoint_native_build", ROOT / "mjjoint" / "native_build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


NATIVE_BUILD = _native_build()


class BuildTissueLibrary(build_ext):
    """Point the library at the headers and the shared library of the build environment's mujoco; leave its
    build record (mjjoint/native_build.py) beside it."""

    def run(self):
        import mujoco

        include, libmujoco = NATIVE_BUILD.mujoco_files(Path(mujoco.__file__).parent)
        for ext in self.extensions:
            ext.include_dirs.append(str(include))
            ext.extra_link_args.append(str(libmujoco))
        super().run()
        for ext in self.extensions:
            NATIVE_BUILD.write_record(Path(self.get_ext_fullpath(ext.name)), mujoco.__version__,
                                      mujoco.mj_version())

    def get_outputs(self):
        return [*super().get_outputs(),
                *(str(NATIVE_BUILD.record_path(Path(self.get_ext_fullpath(e.name)))) for e in self.extensions)]

    def get_ext_filename(self, fullname):
        # called with the full dotted name and with its last part alone: a plain library name for both
        if fullname.split(".")[-1] == LIBRARY.split(".")[-1]:
            suffix = ".dylib" if sys.platform == "darwin" else ".so"
            return str(Path(*fullname.split("."))) + suffix
        return super().get_ext_filename(fullname)

    def get_export_symbols(self, ext):
        return NATIVE_BUILD.EXPORTS


setup(
    ext_modules=[Extension(LIBRARY, sources=[str(p.relative_to(ROOT)) for p in NATIVE_BUILD.sources()],
                           depends=[str(p.relative_to(ROOT)) for p in sorted(NATIVE_BUILD.NATIVE.glob("*.h"))],
                           extra_compile_args=NATIVE_BUILD.COMPILE_ARGS, extra_link_args=[])],
    cmdclass={"build_ext": BuildTissueLibrary},
)
