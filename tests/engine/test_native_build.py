"""The compiled library fits the MuJoCo that loads it (mjjoint/native.py, mjjoint/native_build.py).

Each case runs ``import mjjoint`` in a child process on a copy of the package whose library's build record says
another MuJoCo built it (pip's isolated build takes the newest mujoco, whatever the installed one), or whose
library is missing: the import succeeds, with a library compiled into the per-version cache where a compiler is
at hand, else with one line on stderr naming what is wrong and the fix. Never a traceback.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import mujoco
import pytest

from mjjoint import native_build
from mjjoint.native import installed_library_path, library_path
from tests.helpers import ROOT

pytestmark = pytest.mark.versions  # CI runs these on the oldest supported versions too (.ci/run)

OTHER = "3.99.0"  # a MuJoCo version that is not the installed one


def _package(tmp_path: Path, record: str | None, library: bool = True) -> Path:
    """A copy of mjjoint's modules and C sources under ``tmp_path``; its library: the one this process loaded (it
    fits this MuJoCo) with its build record's MuJoCo version set to ``record`` (None: as built), or none at all."""
    shutil.copytree(ROOT / "mjjoint", tmp_path / "mjjoint", ignore=shutil.ignore_patterns("data", "__pycache__"))
    copy = tmp_path / "mjjoint" / "engine" / installed_library_path().name
    copy.unlink(missing_ok=True)
    native_build.record_path(copy).unlink(missing_ok=True)
    if library:
        shutil.copy(library_path(), copy)
        rec = native_build.read_record(library_path()) or {"header_version": mujoco.mj_version()}
        rec = rec if record is None else {**rec, "mujoco": record}
        native_build.record_path(copy).write_text(json.dumps(rec), encoding="utf-8")
    return tmp_path


def _import(where: Path, cache: Path, code: str = "", **env: str) -> subprocess.CompletedProcess:
    run_env = os.environ | {"PYTHONPATH": str(where), "MJJOINT_CACHE_DIR": str(cache)} | env
    return subprocess.run([sys.executable, "-c", f"import mjjoint, mjjoint.native as n\n{code}"], cwd=where,
                          capture_output=True, text=True, env=run_env, timeout=300)


def _one_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


@pytest.mark.slow
def test_a_library_built_for_another_mujoco_is_reported_in_one_line_without_a_compiler(tmp_path):
    where = _package(tmp_path, OTHER)
    done = _import(where, tmp_path / "cache", "print(n.register_plugin() is None)", CC="no-such-compiler")
    assert done.returncode == 0 and done.stdout.strip() == "False"
    line = _one_line(done.stderr)
    assert f"built for MuJoCo {OTHER}, but MuJoCo {mujoco.__version__} is installed" in line
    assert f'fix: pip install "mujoco=={OTHER}"' in line and "C compiler" in line
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").rglob("*.so"))


@pytest.mark.slow
def test_a_missing_library_is_reported_in_one_line_with_its_fix(tmp_path):
    where = _package(tmp_path, None, library=False)
    done = _import(where, tmp_path / "cache", CC="no-such-compiler")
    assert done.returncode == 0
    line = _one_line(done.stderr)
    assert "libmjjoint_tissue" in line and "is missing" in line and "fix: install a C compiler" in line


@pytest.mark.slow
def test_the_library_is_used_without_a_word_where_it_fits(tmp_path):
    where = _package(tmp_path, None)
    done = _import(where, tmp_path / "cache", "print(n.library_path())", CC="no-such-compiler")
    assert done.returncode == 0 and done.stderr == ""
    assert done.stdout.strip() == str(where / "mjjoint" / "engine" / installed_library_path().name)


@pytest.mark.slow
def test_a_library_built_for_another_mujoco_is_rebuilt_once_into_the_cache_and_runs_the_scene(tmp_path):
    if native_build.compiler() is None:
        pytest.skip("no C compiler here")
    where, cache = _package(tmp_path, OTHER), tmp_path / "cache"
    scene = ROOT / "assets" / "c7t1.xml"
    code = (f"import mujoco\nm = mujoco.MjModel.from_xml_path({str(scene)!r}); d = mujoco.MjData(m)\n"
            "d.qpos[m.joint('C7_rot').qposadr[0]] = 0.01; mujoco.mj_forward(m, d)\n"
            "print(n.library_path(), abs(d.qfrc_passive).max() > 1.0)")
    first = _import(where, cache, code)
    assert first.returncode == 0, first.stderr
    assert "compiled the tissue library for MuJoCo" in _one_line(first.stderr)
    path, forces = first.stdout.split()
    assert Path(path).parent.parent == cache and Path(path).parent.name.startswith(f"mujoco-{mujoco.__version__}-")
    assert forces == "True"  # the plugin of the cached library acts
    assert native_build.read_record(Path(path))["mujoco"] == mujoco.__version__
    again = _import(where, cache, code)  # the cached build is found: no word, the same library
    assert again.returncode == 0 and again.stderr == "" and again.stdout == first.stdout
