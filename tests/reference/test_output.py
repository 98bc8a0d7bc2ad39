"""The result CSV (MODEL.md §11): its columns, failed runs, and all-or-nothing writes."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import mjjoint_reference.formats.io as io_module
import mjjoint_reference.quasistatic.full as full_module
from mjjoint_reference import ConvergenceError, Loads, load_joint, load_loads, solve_history, write_csv_atomic
from tests.helpers import DATA

JOINT = DATA / "c7t1_paper.json"
RAMP = DATA / "loads_ramp.csv"

COMMON = ["t", "F13", "F23", "M3", "x23", "y23", "x32", "y32", "gamma", "gamma_deg", "F8", "F12", "F22",
          "M2", "O3_x", "O3_y", "C_x", "C_y", "f8_x", "f8_y", "n_branch_viol", "iterations",
          "residual_inf", "converged", "wall_s", "stable"]


def model_columns(element_model: str, ids) -> list[str]:
    names = list(COMMON)
    for j in ids:
        names += [f"d{j}_x", f"d{j}_y", f"f{j}_x", f"f{j}_y", f"f{j}_mag"]
        if element_model == "component":
            names += [f"del{j}_x", f"del{j}_y", f"P{j}_x", f"P{j}_y"]
        else:
            names += [f"L{j}", f"del{j}", f"P{j}"]
    return names


def read_csv(path):
    with open(path, encoding="utf-8", newline="") as fh:
        lines = fh.readlines()
    comments = [line for line in lines if line.startswith("#")]
    rows = list(csv.reader(line for line in lines if line.strip() and not line.startswith("#")))
    header = rows[0]
    data = np.array([[float(v) for v in row] for row in rows[1:]])
    return comments, header, data


def _rows(n: int) -> Loads:
    lo = load_loads(RAMP, "lb-in-s")
    return Loads.from_arrays(lo.t[:n], lo.F13[:n], lo.F23[:n], lo.M3[:n])


@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_result_csv_has_every_model_column(tmp_path, element_model):
    joint = load_joint(JOINT).with_options(element_model=element_model)
    h = solve_history(joint, _rows(6))
    path = tmp_path / "result.csv"
    h.write_csv(path)
    comments, header, data = read_csv(path)
    missing = [c for c in model_columns(element_model, [3, 4, 5, 6, 7]) if c not in header]
    assert not missing
    assert len(header) == len(set(header))
    assert data.shape == (6, len(header))
    assert np.all(np.isfinite(data))
    col = {name: data[:, k] for k, name in enumerate(header)}
    assert np.all(col["converged"] == 1)
    # The written numbers round-trip exactly.
    for name, values in h.columns.items():
        np.testing.assert_array_equal(col[name], values, err_msg=name)
    assert any(element_model in line for line in comments)


def _check_failed_csv(h, path, fail_row: int):
    assert not h.ok
    assert isinstance(h.failure, ConvergenceError)
    assert h.failure.step == fail_row
    h.write_csv(path)
    comments, header, data = read_csv(path)
    col = {name: data[:, k] for k, name in enumerate(header)}
    assert data.shape[0] == fail_row + 1
    np.testing.assert_array_equal(col["converged"], [1.0] * fail_row + [0.0])
    assert any(f"load step {fail_row}" in line for line in comments)


def test_failed_run_writes_rows_with_converged_0(tmp_path, monkeypatch):
    """Newton limited to one iteration: step 0 (already solved by z0) converges, step 1 cannot."""
    monkeypatch.setattr(full_module, "MAX_ITERATIONS", 1)
    h = solve_history(load_joint(JOINT), _rows(5))
    _check_failed_csv(h, tmp_path / "result.csv", 1)
    assert "no convergence" in h.failure.reason


def test_paper_form_at_1ms_fails_and_writes_the_failing_row(tmp_path):
    """MODEL.md §9: with dt = 1 ms the paper's form makes component-model steps fail."""
    t = np.linspace(0.0, 0.2, 201)[:6]
    s = t / 0.2
    lo = Loads.from_arrays(t, -15.0 * s, -12.0 - 28.0 * s, 8.0 + 42.0 * s)
    h = solve_history(load_joint(JOINT).with_options(velocity_form="x_xdot"), lo)
    assert not h.ok
    _check_failed_csv(h, tmp_path / "result.csv", h.failure.step)
    assert h.failure.step >= 1


def test_interrupted_write_leaves_no_partial_file(tmp_path, monkeypatch):
    h = solve_history(load_joint(JOINT), _rows(8))
    path = tmp_path / "result.csv"
    calls = {"n": 0}
    real_fmt = io_module._fmt

    def failing_fmt(value):
        calls["n"] += 1
        if calls["n"] > 200:  # past the header and a few rows
            raise OSError("disk full")
        return real_fmt(value)

    monkeypatch.setattr(io_module, "_fmt", failing_fmt)
    with pytest.raises(OSError, match="disk full"):
        h.write_csv(path)
    assert calls["n"] > 200
    assert not path.exists()
    assert list(tmp_path.iterdir()) == []  # no temporary file left behind

    # An existing result is kept intact by a failed rewrite.
    monkeypatch.setattr(io_module, "_fmt", real_fmt)
    h.write_csv(path)
    before = path.read_bytes()
    calls["n"] = 0
    monkeypatch.setattr(io_module, "_fmt", failing_fmt)
    with pytest.raises(OSError):
        h.write_csv(path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["result.csv"]


def test_write_csv_atomic_writes_comments_header_and_rows(tmp_path):
    path = tmp_path / "x.csv"
    write_csv_atomic(path, {"a": np.array([1.0, 2.5]), "b": np.array([3.0, np.nan])}, ["hello"])
    assert path.read_text(encoding="utf-8").splitlines() == ["# hello", "a,b", "1,3", "2.5,nan"]
