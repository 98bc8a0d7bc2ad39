"""The floors of mjjoint's house (docs/DESIGN.md §2): imports point downwards only, no circles.

Every import of every module under ``mjjoint/`` is read with :mod:`ast` (module level and
inside functions alike); the subpackage a module lives in is its room, and the room fixes
its layer.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "mjjoint"

#: The layers, lowest first: a module may import from its own room or from a lower layer. The package's
#: top-level modules (errors, units, resources) are one room, the ground floor.
GROUND = "(top level)"
LAYERS: tuple[tuple[str, ...], ...] = (
    (GROUND,),
    ("output", "law"),
    ("model", "paper"),
    ("scene",),
    ("engine",),
    ("check", "impact", "ligament"),
    ("validation", "sweep"),
    ("cli", "tools"),
)
LAYER_OF = {room: level for level, rooms in enumerate(LAYERS) for room in rooms}


def module_name(root: Path, path: Path) -> str:
    """``<root>/engine/scene.py`` → ``<pkg>.engine.scene``; a package's ``__init__.py`` → the package."""
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_graph(root: Path) -> dict[str, set[str]]:
    """Module → the package's modules it imports. ``from a.b import c`` counts the module ``a.b.c``
    where there is one (a submodule), else ``a.b`` (a name defined there)."""
    modules = {module_name(root, p): p for p in root.rglob("*.py")}
    graph = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        found: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                found |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                subs = {f"{base}.{alias.name}" for alias in node.names} & set(modules)
                found |= subs if len(subs) == len(node.names) else subs | {base}
        graph[name] = {m for m in found if m in modules and m != name}
    return graph


def room(module: str) -> str | None:
    """A module's room: its subpackage, the ground floor for a top-level module, None for the package's face."""
    parts = module.split(".")
    if len(parts) == 1:
        return None
    return parts[1] if len(parts) > 2 or (PACKAGE / parts[1]).is_dir() else GROUND


def upward_imports(graph: dict[str, set[str]]) -> dict[str, list[str]]:
    """Imports into another room of the same or a higher layer, per importing module."""
    out = {}
    for module, deps in graph.items():
        own = room(module)
        bad = sorted(d for d in deps if own is not None and room(d) not in (None, own)
                     and LAYER_OF[room(d)] >= LAYER_OF[own])
        if bad:
            out[module] = bad
    return out


def find_circle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle (a depth-first back edge), or None."""
    state: dict[str, int] = {}

    def visit(node: str, path: list[str]) -> list[str] | None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt):], nxt]
            if nxt not in state and (circle := visit(nxt, [*path, nxt])):
                return circle
        state[node] = 2
        return None

    for module in sorted(graph):
        if module not in state and (circle := visit(module, [module])):
            return circle
    return None


GRAPH = module_graph(PACKAGE)


def test_every_room_has_a_layer():
    assert {room(m) for m in GRAPH} - {None} <= set(LAYER_OF), "a new subpackage needs its layer in LAYERS"
    assert len(LAYERS) <= 8


def test_imports_point_downwards():
    assert upward_imports(GRAPH) == {}


def test_no_library_module_imports_the_command_line():
    assert {m: d for m, d in GRAPH.items() if room(m) != "cli" and any(room(i) == "cli" for i in d)} == {}


def test_no_import_circles():
    assert find_circle(GRAPH) is None


def test_the_package_face_imports_only_the_plugin_registration():
    """``import mjjoint`` registers the engine plugin (mjjoint.native, ground floor) and imports nothing else."""
    assert GRAPH["mjjoint"] == {"mjjoint.native"}


@pytest.fixture
def bad_house(tmp_path):
    """A small package with one upward import (law → engine) and one circle (scene.a ↔ scene.b)."""
    root = tmp_path / "mjjoint"
    for sub in ("law", "engine", "scene"):
        (root / sub).mkdir(parents=True)
        (root / sub / "__init__.py").write_text("")
    (root / "__init__.py").write_text("")
    (root / "law" / "tissue.py").write_text("def f():\n    from mjjoint.engine.scene import Scene\n")
    (root / "engine" / "scene.py").write_text("Scene = 1\n")
    (root / "scene" / "a.py").write_text("from . import b\n")
    (root / "scene" / "b.py").write_text("from mjjoint.scene.a import x\n")
    return root


def test_the_checks_find_an_upward_import_and_a_circle(bad_house):
    graph = module_graph(bad_house)
    assert upward_imports(graph) == {"mjjoint.law.tissue": ["mjjoint.engine.scene"]}
    assert find_circle(graph) in (["mjjoint.scene.a", "mjjoint.scene.b", "mjjoint.scene.a"],
                                  ["mjjoint.scene.b", "mjjoint.scene.a", "mjjoint.scene.b"])
