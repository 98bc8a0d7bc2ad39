"""Equilibrium of both bodies recomputed from the result CSV alone (MODEL.md §3, §4, §6).

The result is written with ``History.write_csv``, read back as text, and every check uses
only those columns plus the input geometry of the joint JSON (points, facet coefficients,
alpha). Nothing is taken from the solver's objects.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from mjjoint_reference import Loads, load_joint, load_loads, solve_history
from tests.helpers import DATA

JOINTS = {"m22": DATA / "c7t1_paper.json", "m35": DATA / "c7t1_paper_m35.json"}
LOADS = {"ramp": DATA / "loads_ramp.csv", "fast": DATA / "loads_fast.csv"}
TOL = 1e-9


def read_result_csv(path) -> dict[str, np.ndarray]:
    with open(path, encoding="utf-8", newline="") as fh:
        lines = [line for line in fh if line.strip() and not line.startswith("#")]
    rows = list(csv.reader(lines))
    header, body = rows[0], rows[1:]
    data = np.array([[float(v) for v in row] for row in body])
    assert data.shape[1] == len(header)
    return {name: data[:, k] for k, name in enumerate(header)}


def cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def rot(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s], [s, c]])


def c7_map(alpha, gamma, trig):
    """M(gamma) per row, shape (K, 2, 2): exact rotation, or App. A's small-angle matrix."""
    if trig == "exact":
        c, s = np.cos(alpha + gamma), np.sin(alpha + gamma)
        return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    q1 = math.sin(alpha) + gamma * math.cos(alpha)
    q2 = math.cos(alpha) - gamma * math.sin(alpha)
    return np.stack([np.stack([q2, -q1], -1), np.stack([q1, q2], -1)], -2)


def poly(coeffs, x):
    f = sum(a * x**i for i, a in enumerate(coeffs))
    df = sum(i * a * x ** (i - 1) for i, a in enumerate(coeffs) if i > 0)
    return f, df


CASES = [
    ("m22", "ramp", "component", "exact", False, 101),
    ("m22", "fast", "axial", "exact", True, 41),
    ("m35", "ramp", "component", "small_angle", True, 41),
    ("m35", "fast", "axial", "small_angle", False, 41),
]


@pytest.mark.parametrize(("joint", "loads", "element_model", "trig", "slack", "rows"), CASES)
def test_equilibrium_from_written_columns(tmp_path, joint, loads, element_model, trig, slack, rows):
    raw = json.loads(JOINTS[joint].read_text(encoding="utf-8"))
    j = load_joint(raw).with_options(element_model=element_model, trig=trig, slack=slack)
    lo = load_loads(LOADS[loads], j.units)
    lo = Loads.from_arrays(lo.t[:rows], lo.F13[:rows], lo.F23[:rows], lo.M3[:rows])
    h = solve_history(j, lo)
    assert h.ok, h.failure
    out = tmp_path / "result.csv"
    h.write_csv(out)
    c = read_result_csv(out)
    K = len(c["t"])
    assert K == rows
    assert np.all(c["converged"] == 1)

    alpha = math.radians(raw["alpha_deg"])
    A = rot(alpha)
    ids = [e["id"] for e in raw["elements"]]
    P1 = np.array([e["t1_point"] for e in raw["elements"]])  # (n, 2), inertial
    P2 = np.array([e["c7_point"] for e in raw["elements"]])  # (n, 2), C7 frame
    p12 = np.array(raw["t1_facet_origin"])
    p22 = np.array(raw["c7_load_point"])
    kappa = np.array([1.0 if e["kind"] == "tension" else -1.0 for e in raw["elements"]])

    gamma = c["gamma"]
    np.testing.assert_allclose(c["gamma_deg"], np.degrees(gamma), rtol=1e-14, atol=0)
    M = c7_map(alpha, gamma, trig)
    O3 = np.column_stack([c["O3_x"], c["O3_y"]])
    C = np.column_stack([c["C_x"], c["C_y"]])
    F = np.column_stack([c["F13"], c["F23"]])
    f = np.stack([np.column_stack([c[f"f{j}_x"], c[f"f{j}_y"]]) for j in ids], 1)  # (K, n, 2)
    f8 = np.column_stack([c["f8_x"], c["f8_y"]])
    r2 = O3[:, None, :] + np.einsum("kab,nb->kna", M, P2)
    r22 = O3 + np.einsum("kab,b->ka", M, p22)
    R = r2 - P1[None]

    fscale = max(np.abs(f).max(), np.abs(f8).max(), np.abs(F).max())
    lscale = max(np.abs(r2).max(), np.abs(P1).max(), np.abs(C).max(), np.abs(r22).max())
    mscale = fscale * lscale

    # Contact kinematics (§3): the contact point on both facets and common to both bodies.
    f1, s1 = poly(raw["facets"]["t1"]["coeffs"], c["x23"])
    f2, s2 = poly(raw["facets"]["c7"]["coeffs"], c["x32"])
    np.testing.assert_allclose(c["y23"], f1, rtol=0, atol=TOL * lscale)
    np.testing.assert_allclose(c["y32"], f2, rtol=0, atol=TOL * lscale)
    np.testing.assert_allclose(C, p12 + np.column_stack([c["x23"], c["y23"]]) @ A.T, rtol=0, atol=TOL * lscale)
    np.testing.assert_allclose(C, O3 + np.einsum("kab,kb->ka", M, np.column_stack([c["x32"], c["y32"]])),
                               rtol=0, atol=TOL * lscale)
    if trig == "exact":
        tangency = gamma - np.arctan(s1) + np.arctan(s2)
    else:
        tangency = gamma * (1.0 + s1 * s2) - (s1 - s2)
    assert np.abs(tangency).max() <= TOL
    # Frictionless contact force along the T1 normal (§3.4) with magnitude F8.
    n = np.column_stack([-s1, np.ones(K)]) @ A.T / np.sqrt(1.0 + s1 * s1)[:, None]
    np.testing.assert_allclose(f8, c["F8"][:, None] * n, rtol=0, atol=TOL * fscale)

    # C7 force and moment balance (§6), the moment about the load point and about the origin.
    np.testing.assert_allclose(f.sum(1) + f8 + F, 0.0, rtol=0, atol=TOL * fscale)
    m_load = c["M3"] + cross(r2 - r22[:, None], f).sum(1) + cross(C - r22, f8)
    m_origin = c["M3"] + cross(r2, f).sum(1) + cross(C, f8) + cross(r22, F)
    assert np.abs(m_load).max() <= TOL * mscale
    assert np.abs(m_origin).max() <= TOL * mscale

    # T1 balance with the reactions at the origin (§6).
    np.testing.assert_allclose(c["F12"], f[..., 0].sum(1) + f8[:, 0], rtol=0, atol=TOL * fscale)
    np.testing.assert_allclose(c["F22"], f[..., 1].sum(1) + f8[:, 1], rtol=0, atol=TOL * fscale)
    m2 = cross(P1[None], f).sum(1) + cross(C, f8)
    np.testing.assert_allclose(c["M2"], m2, rtol=0, atol=TOL * mscale)

    # Global relations (§6).
    np.testing.assert_allclose(c["F12"], -c["F13"], rtol=0, atol=TOL * fscale)
    np.testing.assert_allclose(c["F22"], -c["F23"], rtol=0, atol=TOL * fscale)
    m2_global = -c["M3"] - cross(r22, F) - cross(R, f).sum(1)
    np.testing.assert_allclose(c["M2"], m2_global, rtol=0, atol=TOL * mscale)

    # Element forces against the written law columns (§5a / §5b).
    for k, j_id in enumerate(ids):
        np.testing.assert_allclose(c[f"f{j_id}_mag"], np.hypot(f[:, k, 0], f[:, k, 1]), rtol=1e-13, atol=0)
        if element_model == "axial":
            L = np.hypot(R[:, k, 0], R[:, k, 1])
            np.testing.assert_allclose(c[f"L{j_id}"], L, rtol=0, atol=TOL * lscale)
            # Along the line, magnitude |P|, pulling for tension and pushing for compression.
            np.testing.assert_allclose(f[:, k], -(kappa[k] * c[f"P{j_id}"] / L)[:, None] * R[:, k],
                                       rtol=0, atol=TOL * fscale)
        else:
            # sigma = (-1, +1) in the calibrated geometry: (-Px, +Py) on C7 for the disc,
            # (+Px, -Py) for ligaments (MODEL.md §5a, eqs 2.6-2.9).
            np.testing.assert_allclose(f[:, k, 0], kappa[k] * c[f"P{j_id}_x"], rtol=0, atol=TOL * fscale)
            np.testing.assert_allclose(f[:, k, 1], -kappa[k] * c[f"P{j_id}_y"], rtol=0, atol=TOL * fscale)
    if element_model == "axial":
        # No couple from axial forces: the last term of the global M2 relation vanishes.
        assert np.abs(cross(R, f).sum(1)).max() <= TOL * mscale
    else:
        # The component model's couple is zero at the section 5.1 state but not afterwards.
        couple = cross(R, f).sum(1)
        assert abs(couple[0]) <= TOL * mscale
        assert np.abs(couple).max() > 1e-6 * mscale
