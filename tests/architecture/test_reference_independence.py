"""The independence rule (docs/DESIGN.md §2a): the reference never imports mjjoint or mujoco.

Every module of ``mjjoint_reference`` is imported in a fresh interpreter, which then reports
what it has loaded; a shared bug cannot hide in the cross-check only while this holds.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: The reference's folder, named as it is imported.
REFERENCE = ROOT / "mjjoint_reference"

_PROBE = """
import importlib, json, sys
names = json.loads(sys.argv[1])
for name in names:
    importlib.import_module(name)
print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in ('mujoco', 'mjjoint'))))
"""


def _loaded_after_importing(names: list[str]) -> list[str]:
    out = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(names)], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout)


@pytest.mark.slow
def test_every_reference_module_imports_without_mujoco_or_mjjoint():
    names = []
    for path in sorted(REFERENCE.rglob("*.py")):
        parts = ("mjjoint_reference", *path.relative_to(REFERENCE).with_suffix("").parts)
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    assert "mjjoint_reference" in names and len(names) > 10
    assert _loaded_after_importing(names) == []


@pytest.mark.slow
def test_the_probe_sees_an_import_of_mjjoint():
    """The check can fail: importing mjjoint's errors module pulls in mjjoint."""
    assert "mjjoint.errors" in _loaded_after_importing(["mjjoint.errors"])
