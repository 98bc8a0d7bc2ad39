"""What an installation gives (docs/INSTALL.md): a quick ``--help``/``--version`` that loads no command, the
extras asked for by name before anything is computed, and ``mjjoint doctor``."""

from __future__ import annotations

import argparse
import subprocess
import sys

import mujoco
import numpy as np
import pytest
import scipy

from mjjoint.cli.app import build_parser
from mjjoint.cli.commands import COMMANDS
from mjjoint.native import library_path
from tests.helpers import ROOT, run_cli

#: Modules that come with the commands, not with ``import mjjoint`` or the command line's face.
HEAVY = ("scipy", "matplotlib", "mjjoint.engine.scene", "mjjoint.cli.run", "mjjoint_reference.dynamic.dynamic")


@pytest.mark.slow
@pytest.mark.parametrize("argv", [["--help"], ["--version"]])
def test_help_and_version_load_no_command(argv):
    code = ("import sys\nfrom mjjoint.cli import main\ntry:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
            f"print([m for m in {HEAVY!r} if m in sys.modules])")
    done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"
    assert ("COMMAND" if argv == ["--help"] else f"mujoco {mujoco.__version__}") in done.stdout


def test_every_command_is_its_modules_with_its_summary():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert list(sub.choices) == list(COMMANDS)
    assert {a.dest: a.help for a in sub._choices_actions} == {name: text for name, (_, text) in COMMANDS.items()}
    for name in COMMANDS:  # the module's own parser, not a placeholder
        assert sub.choices[name]._actions  # a placeholder (add_help=False) has none


@pytest.mark.parametrize("argv", [["sweep", "spec.toml", "--out", "r.parquet"], ["sweep-report", "r.parquet"],
                                  ["impact", "head_neck.json", "--sweep", "s.toml", "--out", "out"]])
def test_a_command_of_the_sweep_extra_without_pyarrow_exits_2_naming_it(argv, monkeypatch, tmp_path, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # importlib.util.find_spec: not installed
    assert run_cli(argv) == 2
    err = capsys.readouterr().err
    assert 'the optional extra "sweep"' in err and 'pip install "mjjoint[sweep]"' in err and "pyarrow" in err
    assert list(tmp_path.iterdir()) == []  # nothing computed, nothing written


def test_doctor_names_the_versions_and_the_library(capsys):
    assert run_cli(["doctor", "--no-render"]) == 0
    out = capsys.readouterr().out
    for name, version in (("mujoco", mujoco.__version__), ("numpy", np.__version__), ("scipy", scipy.__version__)):
        assert f"{name} " in out and version in out
    assert str(library_path()) in out and f"built for MuJoCo {mujoco.__version__}" in out
    assert "engine plugin mjjoint.tissue registered" in out
