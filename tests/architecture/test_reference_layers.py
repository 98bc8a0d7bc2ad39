"""The reference's floors (docs/DESIGN.md §2, the reference's rooms): imports point down, no circles.

Read as ``test_layers.py`` reads mjjoint: every import of every module under ``mjjoint_reference/`` with
:mod:`ast`; the subpackage a module lives in is its room (the top-level modules are the ground floor), and the
room fixes its floor.
"""

from __future__ import annotations

from pathlib import Path

from tests.architecture.test_layers import find_circle, module_graph

PACKAGE = Path(__file__).resolve().parents[2] / "mjjoint_reference"
GROUND = "(top level)"
#: The floors, lowest first: a module may import from its own room or from a lower floor.
LAYERS: tuple[tuple[str, ...], ...] = (
    (GROUND,),
    ("formats",),
    ("law",),
    ("joint",),
    ("quasistatic",),
    ("dynamic", "batch"),
    ("chain",),
    ("head_neck",),
)
LAYER_OF = {room: level for level, rooms in enumerate(LAYERS) for room in rooms}
GRAPH = module_graph(PACKAGE)


def room(module: str) -> str | None:
    """A module's room: its subpackage, the ground floor for a top-level module, None for the package's face."""
    parts = module.split(".")
    if len(parts) == 1:
        return None
    return parts[1] if len(parts) > 2 or (PACKAGE / parts[1]).is_dir() else GROUND


def test_every_room_has_a_floor():
    assert {room(m) for m in GRAPH} - {None} <= set(LAYER_OF), "a new room needs its floor in LAYERS"


def test_imports_point_downwards():
    upward = {m: sorted(d for d in deps if room(d) not in (None, room(m)) and LAYER_OF[room(d)] >= LAYER_OF[room(m)])
              for m, deps in GRAPH.items() if room(m) is not None}
    assert {m: d for m, d in upward.items() if d} == {}


def test_no_import_circles():
    assert find_circle(GRAPH) is None


def test_the_face_imports_no_room_at_import_time():
    """The public names load on first use (PEP 562), so ``import mjjoint_reference`` loads no solver."""
    assert GRAPH["mjjoint_reference"] == set()
