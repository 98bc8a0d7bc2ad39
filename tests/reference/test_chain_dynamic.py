"""The dynamic reference of a chain (mjjoint_reference/chain/chain_dynamic.py): the single joint as a one-level chain,
energy conservation of a two-level chain, and its input."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from mjjoint_reference import InputError, Loads, load_joint
from mjjoint_reference.chain.chain_description import parse_chain
from mjjoint_reference.chain.chain_dynamic import solve_chain_dynamic
from mjjoint_reference.chain.chain_loads import ChainLoads
from mjjoint_reference.chain.chain_stack import stacked_chain
from mjjoint_reference.dynamic.dynamic import solve_dynamic
from tests.reference.test_dynamic import RAMP, _ramp_and_hold, _raw, _rows

NAMES = ["T1", "C7", "C6"]


def _chain(n: int, **physics) -> dict:
    return stacked_chain({**_raw(), **physics}, NAMES[:n + 1])


@pytest.mark.slow
@pytest.mark.parametrize("element_model", ["component", "axial"])
def test_one_level_chain_is_the_single_joint(element_model, tmp_path):
    """Two formulations: the single joint's Newton–Euler on its manifold, and the chain's, whose forces come from
    the chain's equilibrium rows and whose Jacobians propagate up the chain."""
    loads = _rows(RAMP, 4)
    single = solve_dynamic(load_joint(_raw()).with_options(element_model=element_model), loads).columns
    chain = parse_chain(_chain(1, element_model=element_model))
    history = solve_chain_dynamic(chain, ChainLoads.at_top(loads, chain))
    cols = history.columns
    history.write_csv(tmp_path / "chain.csv")
    assert "dynamic reference (chain" in (tmp_path / "chain.csv").read_text(encoding="utf-8").splitlines()[0]
    for name in ("gamma", "x23", "x32", "F8", "f3_x", "f7_y", "O3_x", "x23_dot"):
        scale = np.abs(single[name]).max()
        assert np.abs(cols[f"L1.{name}"] - single[name]).max() <= 1e-9 * scale, name
    assert np.abs(cols["V1.theta_dot"] - single["gamma_dot"]).max() <= 1e-9 * np.abs(single["gamma_dot"]).max()


def _chain_energy(chain, cols) -> tuple[np.ndarray, np.ndarray]:
    """Kinetic + elastic − the top load's potential, from the result table and the levels' mass properties."""
    kinetic = 0.0
    elastic = 0.0
    for k, level in enumerate(chain.levels, start=1):
        i = level.inertial
        theta, w = cols[f"V{k}.theta"], cols[f"V{k}.theta_dot"]
        c, s = np.cos(theta), np.sin(theta)
        arm = np.stack([c * i.com[0] - s * i.com[1], s * i.com[0] + c * i.com[1]])
        vx = cols[f"V{k}.x_dot"] - w * arm[1]
        vy = cols[f"V{k}.y_dot"] + w * arm[0]
        kinetic = kinetic + 0.5 * i.mass * (vx**2 + vy**2) + 0.5 * i.inertia * w**2
        for e in level.elements:
            x = cols[f"L{k}.del{e.id}"]
            a1, a2, a3, a4, _ = e.constants
            elastic = elastic + a1 * x + a2 * x**2 / 2 + a3 * x**3 / 3 + a4 * x**4 / 4
    n = len(chain.levels)
    theta = cols[f"V{n}.theta"]
    px, py = chain.levels[-1].c7_load_point
    r22 = np.stack([cols[f"V{n}.x"] + np.cos(theta) * px - np.sin(theta) * py,
                    cols[f"V{n}.y"] + np.sin(theta) * px + np.cos(theta) * py])
    loads = -(cols["F13"] * r22[0] + cols["F23"] * r22[1] + cols["M3"] * theta)
    return kinetic + elastic + loads, kinetic


@pytest.mark.slow
def test_two_level_chain_conserves_energy_while_the_loads_hold():
    chain = parse_chain(_chain(2, element_model="axial", velocity={"enabled": False}, slack=False))
    loads = _ramp_and_hold(3, 0.003, 0.0005)
    history = solve_chain_dynamic(chain, ChainLoads.at_top(loads, chain))
    assert history.ok
    energy, kinetic = _chain_energy(chain, history.columns)
    hold = loads.t >= loads.t[2]
    assert kinetic[hold].max() > 1e-7
    assert np.ptp(energy[hold]) < 1e-9 * np.ptp(kinetic[hold])  # measured 1.8e-11
    assert np.ptp(energy[~hold]) > 100 * np.ptp(energy[hold])


def test_chain_level_without_inertial_is_refused():
    obj = _chain(2)
    obj = copy.deepcopy(obj)
    del obj["levels"][1]["inertial"]
    chain = parse_chain(obj)
    with pytest.raises(InputError, match=r"levels\[1\]\.inertial"):
        solve_chain_dynamic(chain, ChainLoads.at_top(Loads(RAMP.t[:2], RAMP.F13[:2], RAMP.F23[:2], RAMP.M3[:2]),
                                                     chain))


@pytest.mark.slow
def test_one_level_chain_with_a_follower_is_the_single_joint_with_it():
    """The followers of the engine's polynomial facets as a part of the model (MODEL.md §17.2): the chain's
    formulation (its weld force found top-down) and the single joint's agree."""
    from mjjoint_reference.dynamic.dynamic import FollowerInertia

    joint, loads = load_joint(_raw()), _rows(RAMP, 4)
    m, inertia = joint.inertial.mass, joint.inertial.inertia
    follower = FollowerInertia(0.005 * m, 0.005 * inertia, 0.01 * m, 0.01 * inertia)
    single = solve_dynamic(joint, loads, follower=follower).columns
    plain = solve_dynamic(joint, loads).columns
    chain = parse_chain(_chain(1))
    cols = solve_chain_dynamic(chain, ChainLoads.at_top(loads, chain), followers=[follower]).columns
    for name in ("gamma", "x23", "F8", "f3_x"):
        scale = np.abs(single[name]).max()
        assert np.abs(cols[f"L1.{name}"] - single[name]).max() <= 1e-9 * scale, name
    assert np.abs(single["F8"] - plain["F8"]).max() > 1e-4 * np.abs(plain["F8"]).max()  # the follower counts
