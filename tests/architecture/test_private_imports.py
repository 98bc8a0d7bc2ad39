"""No private names across rooms: a module imports a ``_name`` only from its own room (docs/DESIGN.md §2).

A room is a subpackage of ``mjjoint`` (the top-level modules are the ground floor's room, as in
``test_layers.py``) or of ``mjjoint_reference``; the reference and the engine side are rooms of their own to each
other. Every ``from M import _x`` and ``import M._x`` of both packages is read with :mod:`ast`, at module level
and inside functions alike. Dunder names (``__version__``) are not private.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = {"mjjoint": ROOT / "mjjoint", "mjjoint_reference": ROOT / "mjjoint_reference"}


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _module(package: str, root: Path, path: Path) -> str:
    parts = (package, *path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def room(module: str, packages: dict[str, Path]) -> str:
    """``pkg.sub.mod`` → ``pkg.sub`` where ``sub`` is a folder; a top-level module → ``pkg`` (its ground floor)."""
    parts = module.split(".")
    if len(parts) > 2 or (len(parts) == 2 and (packages[parts[0]] / parts[1]).is_dir()):
        return ".".join(parts[:2])
    return parts[0]


def private_imports(packages: dict[str, Path]) -> list[str]:
    """``importer: module.name`` for every private name imported from another room."""
    found = []
    for package, root in packages.items():
        for path in sorted(root.rglob("*.py")):
            me = _module(package, root, path)
            here = me if path.name == "__init__.py" else me.rpartition(".")[0]
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.ImportFrom):
                    base = node.module or ""
                    if node.level:
                        up = here.split(".")[: len(here.split(".")) - node.level + 1]
                        base = ".".join(up + ([base] if base else []))
                    pairs = [(base, alias.name) for alias in node.names]
                elif isinstance(node, ast.Import):
                    pairs = [alias.name.rpartition(".")[::2] for alias in node.names]
                else:
                    continue
                for source, name in pairs:
                    private = _private(name) or any(_private(p) for p in source.split("."))
                    if (private and source.split(".")[0] in packages
                            and room(source, packages) != room(me, packages)):
                        found.append(f"{me}: {source}.{name}")
    return found


#: The private imports across rooms that stand today, each with the change that removes it. The list must match
#: exactly: a new one fails, and one that is gone must leave the list too.
KNOWN: dict[str, str] = {}


@pytest.mark.slow
def test_no_module_imports_a_private_name_from_another_room():
    assert private_imports(PACKAGES) == sorted(KNOWN)


@pytest.fixture
def probe(tmp_path):
    """A small house: impact imports engine's private callback; engine imports its own room's private helper."""
    root = tmp_path / "mjjoint"
    for sub in ("engine", "impact"):
        (root / sub).mkdir(parents=True)
        (root / sub / "__init__.py").write_text("")
    (root / "__init__.py").write_text("")
    (root / "engine" / "dynamic.py").write_text("from mjjoint.engine.scene import _helper\n_control_callback = 1\n")
    (root / "engine" / "scene.py").write_text("_helper = 1\n")
    (root / "impact" / "run.py").write_text("def f():\n    from ..engine.dynamic import _control_callback, Scene\n")
    (root / "impact" / "batch.py").write_text("import mjjoint.engine._native\n")
    return {"mjjoint": root}


def test_the_check_finds_a_private_import_across_rooms_and_allows_one_inside(probe):
    assert private_imports(probe) == ["mjjoint.impact.batch: mjjoint.engine._native",
                                      "mjjoint.impact.run: mjjoint.engine.dynamic._control_callback"]
