"""J̇q̇ of a facet's gap tendon (mjjoint/check/facet_jdot.py) against the two-site tendon's closed form."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjjoint.check.facet_jdot import gap_error_of_jdot, tendon_jdot
from mjjoint.engine.scene import Scene
from tests.helpers import CIRCLE


def test_jdot_of_the_gap_tendon_is_the_closed_form_for_a_translating_c7():
    """C7 translating (its hinge at rest) and T1 fixed: both centre sites' accelerations vanish at q̈ = 0, so for the
    tendon l = |c2 − c1| J̇q̇ = (|v|² − (ê·v)²)/l with v the C7 site's velocity (an independent formula)."""
    scene = Scene(CIRCLE)
    m, d = scene.model, scene.data
    level = scene.levels[0]
    mujoco.mj_forward(m, d)
    rot = m.joint(f"{level.superior}_rot").id
    d.qvel[:] = 0.0
    d.qvel[m.jnt_dofadr[m.joint(f"{level.superior}_x").id]] = 0.3
    d.qvel[m.jnt_dofadr[m.joint(f"{level.superior}_z").id]] = -0.2
    assert d.qvel[m.jnt_dofadr[rot]] == 0.0
    mujoco.mj_forward(m, d)
    c1, c2 = d.site_xpos[level.t1c], d.site_xpos[level.c7c]
    e = (c2 - c1) / np.linalg.norm(c2 - c1)
    v = np.array([0.3, 0.0, -0.2])
    expected = (v @ v - (e @ v) ** 2) / np.linalg.norm(c2 - c1)
    assert tendon_jdot(m, d, level.gap) == pytest.approx(expected, rel=1e-6)


def test_the_steady_gap_of_the_missing_term():
    assert gap_error_of_jdot(2.0, np.array([1e-5, 1.0]), np.array([0.9, 0.5, 0.001, 0.5, 2.0])) == \
        pytest.approx(2.0 * (0.5 * 1e-5) ** 2, rel=1e-12)
