"""The reference's unilateral facets: contact lost and regained, against the bilateral solve and the engine."""

from __future__ import annotations

import numpy as np
import pytest

from mjjoint.resources import data_path
from mjjoint.validation.segment import reference_unilateral, run_reference, segment_loads
from mjjoint_reference import InputError, Loads, load_joint
from mjjoint_reference.quasistatic.unilateral import solve_unilateral_history


@pytest.fixture(scope="module")
def joint():
    return load_joint(data_path("c7t1_physiological.json")).with_options(velocity_enabled=False)


@pytest.mark.slow
def test_contact_is_lost_and_regained_and_the_return_is_the_neutral_state(joint):
    up, _ = segment_loads(joint.units, "flexion", "neutral")
    rows = np.vstack([up, up[-2::-1]])  # 0 -> 3.5 N m -> 0
    rows[:, 0] = np.arange(len(rows))
    h = solve_unilateral_history(joint, Loads.from_arrays(*rows.T))
    assert h.failure is None and len(h.gamma) == len(rows)
    is_open = np.array(h.open)
    assert not is_open[0] and is_open[len(up) - 1] and not is_open[-1]  # closed, lost, regained
    assert np.all(np.array(h.F8) >= 0.0) and np.all(np.array(h.F8)[is_open] == 0.0)
    assert h.gamma[-1] == pytest.approx(h.gamma[0], abs=1e-9)  # quasi-static, no velocity: path-independent


def test_unilateral_equals_bilateral_while_the_facet_pushes(joint):
    run = run_reference(joint, "flexion")
    rotation, is_open, failure = reference_unilateral(joint, run)
    assert failure is None and rotation.size == run.rotation.size
    closed = ~is_open
    pushing = run.facet_force >= 0.0
    assert np.array_equal(closed, pushing)  # it opens exactly where the bilateral facet would pull
    assert np.allclose(rotation[closed], run.rotation[closed], rtol=1e-9, atol=1e-12)
    assert np.all(rotation[is_open] > run.rotation[is_open])  # released facets: a softer joint


def test_extension_never_opens_and_velocity_is_refused(joint):
    run = run_reference(joint, "extension")
    rotation, is_open, _ = reference_unilateral(joint, run)
    assert not is_open.any() and np.allclose(rotation, run.rotation, rtol=1e-9)
    table, _ = segment_loads(joint.units, "flexion", "neutral")
    with pytest.raises(InputError, match="velocity"):
        solve_unilateral_history(joint.with_options(velocity_enabled=True), Loads.from_arrays(*table.T))


# --------------------------------------------------------------------------- the reference's option

def _physio_dict(**changes):
    import json

    obj = json.loads(data_path("c7t1_physiological.json").read_text())
    obj.update(changes)
    return obj


def test_facet_contact_key_of_the_joint_file():
    import warnings

    from mjjoint_reference import parse_joint
    from mjjoint_reference.errors import UnknownKeyWarning

    assert parse_joint(_physio_dict()).facet_contact == "bilateral"
    assert parse_joint(_physio_dict(facet_contact="unilateral")).facet_contact == "unilateral"
    with pytest.raises(InputError, match="facet_contact"):
        parse_joint(_physio_dict(facet_contact="one-sided"))
    with pytest.raises(InputError, match=r"facet_contact.*quasi-static"):
        parse_joint(_physio_dict(facet_contact="unilateral", velocity={"enabled": True}))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parse_joint(_physio_dict(facet_contacts="unilateral"))
    assert any(issubclass(w.category, UnknownKeyWarning) and "facet_contact'" in str(w.message) for w in caught)


@pytest.mark.slow
def test_solve_history_with_unilateral_facets(joint):
    from mjjoint_reference import solve_history

    table, _ = segment_loads(joint.units, "flexion", "neutral")
    loads = Loads.from_arrays(*table.T)
    uni = solve_history(joint.with_options(facet_contact="unilateral"), loads)
    bi = solve_history(joint, loads)
    assert uni.solver == "unilateral" and uni.failure is None
    c, b = uni.columns, bi.columns
    is_open = c["facet_open"] == 1.0
    assert np.array_equal(is_open, b["F8"] < 0.0) and "facet_open" not in b
    closed = ~is_open
    for name in ("gamma", "x23", "x32", "F8", "O3_x", "O3_y", "C_x", "f7_mag"):
        assert np.allclose(c[name][closed], b[name][closed], rtol=1e-8, atol=1e-12), name
    assert np.all(c["F8"][is_open] == 0.0) and np.all(np.isnan(c["C_x"][is_open]))
    assert np.allclose(c["gamma"], solve_unilateral_history(joint, loads).gamma, rtol=0, atol=0)
    # open steps: O3 (from the first element) carries every element's C7 point, O3 + M(gamma) P2_j
    model = uni.model
    for k in np.flatnonzero(is_open):
        g = c["gamma"][k]
        m = np.array([[np.cos(model.alpha + g), -np.sin(model.alpha + g)],
                      [np.sin(model.alpha + g), np.cos(model.alpha + g)]])
        for j, eid in enumerate(model.ids):
            r2 = np.array([c[f"d{eid}_x"][k], c[f"d{eid}_y"][k]]) + model.P1[j] + model.I[j]
            assert np.allclose(r2, np.array([c["O3_x"][k], c["O3_y"][k]]) + m @ model.P2[j], rtol=0, atol=1e-12)


def test_reference_command_with_unilateral_facets(tmp_path, capsys):
    from mjjoint.cli.app import main

    joint_file = data_path("c7t1_physiological.json")
    loads = data_path("loads_segment_flexion.csv")
    out = tmp_path / "uni.csv"
    assert main(["reference", str(joint_file), str(loads), "--out", str(out), "--facet", "unilateral"]) == 0
    assert "unilateral: 29/29 load steps converged" in capsys.readouterr().out
    header = next(line for line in out.read_text().splitlines() if not line.startswith("#"))
    assert "facet_open" in header.split(",")
    paper = data_path("c7t1_paper.json")
    assert main(["reference", str(paper), str(data_path("loads_ramp.csv")), "--out", str(tmp_path / "p.csv"),
                 "--facet", "unilateral"]) == 2
    assert "--no-velocity" in capsys.readouterr().err
    assert main(["reference", str(joint_file), str(loads), "--out", str(out), "--facet", "unilateral",
                 "--solver", "both"]) == 2
