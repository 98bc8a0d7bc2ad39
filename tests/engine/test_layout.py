"""layout.h is the one statement of every layout: Python reads it (mjjoint.layout), the compiled library reports
the same lists, and the plugin reads each field where Python writes it."""

import ctypes

import mujoco
import numpy as np
import pytest

from mjjoint import layout
from mjjoint.engine import state as tissue
from mjjoint.native import element_laws, library
from mjjoint.resources import scene_path
from mjjoint.scene import params


def compiled(name: str) -> tuple[str, ...]:
    """List ``name`` as the compiled library holds it (its names array, made from the same X-macro)."""
    lib = library()
    lib.mjjoint_layout_size.restype = ctypes.c_int
    lib.mjjoint_layout_size.argtypes = [ctypes.c_char_p]
    lib.mjjoint_layout_name.restype = ctypes.c_char_p
    lib.mjjoint_layout_name.argtypes = [ctypes.c_char_p, ctypes.c_int]
    n = lib.mjjoint_layout_size(name.encode())
    assert n >= 0, f"the library has no layout {name}"
    return tuple(lib.mjjoint_layout_name(name.encode(), i).decode() for i in range(n))


@pytest.mark.parametrize("name", sorted(layout.LAYOUT))
def test_python_reads_every_list_as_the_library_compiled_it(name):
    assert layout.LAYOUT[name] == compiled(name)


def test_the_parser_refuses_a_header_it_cannot_read(tmp_path):
    text = layout.HEADER.read_text(encoding="utf-8")
    bad = tmp_path / "layout.h"
    bad.write_text(text.replace("  X(KAPPA, kappa) \\\n", "  X(KAPPA kappa) \\\n"), encoding="utf-8")
    with pytest.raises(layout.LayoutError, match="TENDON_USER"):
        layout.read_layout(bad)


def test_a_list_changed_in_the_header_is_what_python_reads(tmp_path):
    """The parser reads the header, not a copy: a field moved there moves in what Python reads."""
    text = layout.HEADER.read_text(encoding="utf-8")
    moved = tmp_path / "layout.h"
    moved.write_text(text.replace("  X(A1, A1) \\\n  X(A2, A2) \\\n", "  X(A2, A2) \\\n  X(A1, A1) \\\n"),
                     encoding="utf-8")
    lists, _, _ = layout.read_layout(moved)
    assert lists["TENDON_USER"][2:4] == ("A2", "A1")
    assert layout.LAYOUT["TENDON_USER"][2:4] == ("A1", "A2")


def test_the_params_and_tables_are_the_headers():
    assert params.USER == layout.LAYOUT["TENDON_USER"] and params.NUSER == len(params.USER)
    assert params.OPTIONS == layout.LAYOUT["OPTIONS"]
    assert params.SCHEMA_VERSION == layout.SCHEMA_VERSION


@pytest.mark.parametrize("field", ["A1", "A2"])
def test_the_plugin_reads_each_constant_where_python_writes_it(field):
    """Writing one law constant through Python's index changes the compiled law by exactly what Eq 2.1 says."""
    model = mujoco.MjModel.from_xml_path(str(scene_path("c7t1_circle.xml")))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.qpos[model.joint("C7_rot").qposadr[0]] += 0.01
    mujoco.mj_forward(model, data)
    tendons = params.element_tendons(model)
    before = element_laws(model, data, len(tendons))
    t = tendons[0]
    u = layout.index("TENDON_USER")
    x = tissue.slots(model, data)[0, layout.index("ELEMENT_SLOT")["x_now_0"]]
    assert x != 0.0
    model.tendon_user[t, u[field]] += 1.0
    after = element_laws(model, data, len(tendons))
    change = 1.0 if field == "A1" else x  # dP/dA1 = 1, dP/dA2 = x (paper x of the component)
    assert after[0, 0] - before[0, 0] == pytest.approx(change, rel=1e-12)
    np.testing.assert_array_equal(after[1:], before[1:])


def test_the_kernels_problem_struct_has_the_compiled_size():
    """The ctypes.Structure built from MJJ_PROBLEM is as large as the C struct (fields, types and padding)."""
    from mjjoint.engine.equilibrium_kernel import _Problem

    library().mjjoint_problem_size.restype = ctypes.c_int
    assert ctypes.sizeof(_Problem) == library().mjjoint_problem_size()
    assert [name for name, _ in _Problem._fields_] == list(layout.LAYOUT["PROBLEM"])
