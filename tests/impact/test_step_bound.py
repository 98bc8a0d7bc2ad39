"""RK4's stability bound at an impact's state and the runs whose step follows it (mjjoint/impact/step_bound.py)."""

import mujoco
import numpy as np
import pytest

from mjjoint.engine.exact_facets import facet_rows
from mjjoint.engine.scene import Scene
from mjjoint.errors import InputError
from mjjoint.impact.pulse import read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.impact.run import ImpactCase, run_impact
from mjjoint.impact.step_bound import DIFFERENCE, REAL_AXIS, DampingRate, bounded_step
from mjjoint.resources import data_path, scene_path


def _rk4_amplification(z: float) -> float:
    return abs(1 + z + z * z / 2 + z ** 3 / 6 + z ** 4 / 24)


def test_the_real_axis_limit_is_where_rk4_s_amplification_reaches_one():
    assert _rk4_amplification(-REAL_AXIS) == pytest.approx(1.0, abs=1e-14)
    assert _rk4_amplification(-REAL_AXIS * (1 - 1e-6)) < 1.0 < _rk4_amplification(-REAL_AXIS * (1 + 1e-6))


def test_the_step_is_the_bound_s_fraction_at_most_the_largest():
    assert bounded_step(1e5, 0.8, 1e-4) == pytest.approx(0.8 * REAL_AXIS / 1e5)
    assert bounded_step(1e3, 0.8, 1e-4) == 1e-4 and bounded_step(0.0, 0.8, 1e-4) == 1e-4


def _dense_rate(m: mujoco.MjModel, d: mujoco.MjData) -> float:
    """The largest eigenvalue of D v = r M v on the facets' null space, D by central differences along every dof."""
    n, work = m.nv, mujoco.MjData(m)
    D = np.zeros((n, n))
    for j in range(n):
        pair = []
        for sign in (1.0, -1.0):
            mujoco.mj_copyData(work, m, d)
            work.qvel[j] += sign * DIFFERENCE
            mujoco.mj_forward(m, work)
            pair.append(work.qfrc_passive + work.qfrc_actuator)
        D[:, j] = -(pair[0] - pair[1]) / (2 * DIFFERENCE)
    M = np.zeros((n, n))
    mujoco.mj_fullM(m, d, M)
    J = d.efc_J.reshape(d.nefc, n)[facet_rows(m, d)]
    N = np.linalg.svd(J)[2][J.shape[0]:].T
    return float(np.max(np.linalg.eigvals(np.linalg.solve(N.T @ M @ N, N.T @ D @ N)).real))


@pytest.mark.parametrize("t_end", [0.03, 0.09])
def test_the_power_iteration_finds_the_constrained_damping_s_largest_rate(t_end):
    """At 30 ms (the soft neck) and 90 ms (folding: a ligament's damping sets the bound) of the NBDL impact the
    warm-started power iteration converges to the dense eigenvalue, and leaves the data as it was."""
    case = ImpactCase(Scene(str(scene_path("head_neck.xml"))), read_pulse(data_path(NBDL_PULSE)), timestep=1.4e-5,
                      duration=t_end)
    m, d = case.scene.model, case.scene.data
    case.arm()
    for k in range(1, len(case.rows)):
        n, m.opt.timestep = case.steps_to(k)
        mujoco.mj_step(m, d, n)
    mujoco.mj_forward(m, d)
    before = d.qacc.copy(), d.qfrc_passive.copy()
    estimate = DampingRate(m)
    rates = [estimate(d) for _ in range(40)]
    assert np.array_equal(d.qacc, before[0]) and np.array_equal(d.qfrc_passive, before[1])
    assert rates[-1] == pytest.approx(_dense_rate(m, d), rel=1e-3)
    assert rates[-1] > 1e3  # a real bound: the step it gives lies within the diagram's steps
    case.arm(False)
    case.restore()


def test_the_rate_from_the_rows_facet_solve_is_the_rate_made_from_the_data_to_the_bit():
    """A run hands the bound the rigid facets' solve of its last row (their J and M^-1 J^T at that state): the rate
    and its iterate are the ones made from the data alone, bit for bit, at 90 ms (the facets held)."""
    case = ImpactCase(Scene(str(scene_path("head_neck.xml"))), read_pulse(data_path(NBDL_PULSE)), timestep=1e-4,
                      step_safety=0.8, duration=0.09)
    m, d = case.scene.model, case.scene.data
    case.arm()
    for k in range(1, len(case.rows)):
        n, m.opt.timestep = case.steps_to(k)
        mujoco.mj_step(m, d, n)
        assert case.row_done(k)
    assert case._facets.J.shape[0] > 0
    shared, alone = DampingRate(m), DampingRate(m)
    for _ in range(3):
        assert shared(d, case._facets) == alone(d)
        assert np.array_equal(shared.v, alone.v)
    case.arm(False)
    case.restore()


def test_a_bounded_step_needs_rk4_and_a_fraction_of_the_bound():
    scene, pulse = Scene(str(scene_path("head_neck.xml"))), read_pulse(data_path(NBDL_PULSE))
    for integrator, safety in (("Euler", 0.8), ("RK4", 1.5), ("RK4", 0.0)):
        with pytest.raises(InputError) as err:
            run_impact(scene, pulse, timestep=1e-4, integrator=integrator, step_safety=safety, duration=0.001)
        assert err.value.field == "step_safety"


def test_a_bounded_run_takes_fewer_steps_where_the_neck_is_soft_and_records_its_safety():
    """Over the first 20 ms the bound is far (the neck soft): the steps are the cap's, and the result says so."""
    result = run_impact(Scene(str(scene_path("head_neck.xml"))), read_pulse(data_path(NBDL_PULSE)), timestep=1e-4,
                        step_safety=0.8, duration=0.02)
    assert result.step_safety == 0.8 and result.timestep == 1e-4
    assert result.steps == 200  # 40 rows of 0.5 ms, 5 steps each (none longer than the bounded step)


def test_no_step_of_a_bounded_interval_is_longer_than_the_bounded_step_and_the_facets_follow_it():
    """A bounded step of 1.45e-4 s over a 0.5 ms row: 4 steps of 1.25e-4 s (rounding would take 3 of 1.67e-4 s, past
    the bound), the facets' solref 2 x 1.25e-4 s for the interval."""
    case = ImpactCase(Scene(str(scene_path("head_neck.xml"))), read_pulse(data_path(NBDL_PULSE)), timestep=2e-4,
                      step_safety=0.8, duration=0.001)
    case._damping = lambda d, facets: 0.8 * REAL_AXIS / 1.45e-4  # a rate whose bounded step is 1.45e-4 s
    n, dt = case.steps_to(1)
    assert n == 4 and dt == pytest.approx(1.25e-4, rel=1e-12)
    m = case.scene.model
    assert np.all(m.eq_solref[:, 0] == 2.0 * dt) and np.all(m.tendon_solref_lim[:, 0] == 2.0 * dt)
    case.restore()
