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
releases (the plugin checks the same before registering itself). All other metadata lives in pyproject.toml.
"""

import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

LIBRARY = "mjjoint.engine.libmjjoint_tissue"
NATIVE = "mjjoint/engine/native"


class BuildTissueLibrary(build_ext):
    """Point the library at the headers and the shared library of the build environment's mujoco."""

    def run(self):
        import mujoco

        root = Path(mujoco.__file__).parent
        libs = sorted(root.glob("libmujoco.so*")) + sorted(root.glob("libmujoco*.dylib"))
        if not libs:
            raise RuntimeError(f"no libmujoco shared library in {root}")
        for ext in self.extensions:
            ext.include_dirs.append(str(root / "include"))
            ext.extra_link_args.append(str(libs[0]))
        super().run()

    def get_ext_filename(self, fullname):
        # called with the full dotted name and with its last part alone: a plain library name for both
        if fullname.split(".")[-1] == LIBRARY.split(".")[-1]:
            suffix = ".dylib" if sys.platform == "darwin" else ".so"
            return str(Path(*fullname.split("."))) + suffix
        return super().get_ext_filename(fullname)

    def get_export_symbols(self, ext):
        return ["mjjoint_passive", "mjjoint_header_version", "mjjoint_plugin_slot", "mjjoint_element_laws",
                "mjjoint_qs_residual", "mjjoint_qs_differences", "mjjoint_clock_us", "mjjoint_layout_size",
                "mjjoint_layout_name", "mjjoint_problem_size"]


SOURCES = ("law", "tissue", "plugin", "passive", "equilibrium", "layout")
HEADERS = ("tissue", "law", "layout")

setup(
    ext_modules=[Extension(LIBRARY, sources=[f"{NATIVE}/{name}.c" for name in SOURCES],
                           depends=[f"{NATIVE}/{name}.h" for name in HEADERS], extra_compile_args=["-O2", "-std=c99"],
                           extra_link_args=[])],
    cmdclass={"build_ext": BuildTissueLibrary},
)
