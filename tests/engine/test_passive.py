"""The compiled tissue law through both of its entries, the engine plugin and the baseline callback: law,
dispatch, ownership of the global callback, no double counting."""


import mujoco
import numpy as np
import pytest

from benchmarks.passive_baseline import PassiveForces
from mjjoint import units
from mjjoint.engine import state as tissue
from mjjoint.engine.scene import Scene
from mjjoint.law.tissue import TissueLaw
from mjjoint.native import PLUGIN
from mjjoint.scene import params
from mjjoint.scene.configure import Options, configure
from tests.helpers import CIRCLE

_ONE = """<mujoco><size nuser_tendon="19" nuserdata="7"/>
<custom><numeric name="mjjoint_options" data="1 1 1 {form} {slack} 0"/></custom>
<worldbody><site name="a"/>
<body name="b" pos="{x0!r} 0 0"><joint type="slide" axis="1 0 0"/><geom size="0.001" mass="0.1"/>
<site name="s"/></body></worldbody>
<tendon><spatial name="e" user="3 {kappa} {a} 0 0 0 0 {smode} {sx!r} {sp!r} 1 1 0 0 0.01">
<site site="a"/><site site="s"/></spatial></tendon></mujoco>"""
_EXTENSION = f'<extension><plugin plugin="{PLUGIN}"><instance name="tissue"/></plugin></extension>'
HOSTS = ("plugin", "callback")


def forward(xml: str, host: str, qvel) -> mujoco.MjData:
    """``mj_forward`` of ``xml`` at ``qvel`` with the law run by the plugin (declared in the MJCF) or by the
    global callback (a model without the plugin)."""
    if host == "plugin":
        xml = xml.replace("<worldbody>", _EXTENSION + "<worldbody>", 1)
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qvel[:] = qvel
    if host == "plugin":
        assert mujoco.get_mjcb_passive() is None
        mujoco.mj_forward(m, d)
    else:
        with PassiveForces():
            mujoco.mj_forward(m, d)
    return d


_PLL = units.law_constants([7.57, 1181, 25909, -209831, 262], form="x_xdot", from_units="lb-in-s",
                           to_units="N-m-s")
_DISC = units.law_constants([1.4288, -82.5037, 56413.6201, -145972.1075, 262], form="x_xdot",
                            from_units="lb-in-s", to_units="N-m-s")


@pytest.mark.parametrize("consts, kind", [(_PLL, "tension"), (_DISC, "compression")])
@pytest.mark.parametrize("form", ["off", "x_xdot", "dissipative"])
@pytest.mark.parametrize("slack", [False, True])
@pytest.mark.parametrize("x, v", [(1e-3, 0.4), (1e-5, -0.3), (-1e-4, 0.2), (-3e-4, -0.1)])
@pytest.mark.parametrize("host", HOSTS)
def test_axial_law_matches_tissue(consts, kind, form, slack, x, v, host):
    law = TissueLaw(consts, kind=kind, form=form, slack=slack, units="N-m-s")
    rule = law.slack_rule
    kappa = law.kappa
    d = forward(_ONE.format(
        form=params.FORM_CODE[form], slack=int(slack), x0=0.01 + kappa * x, kappa=kappa,
        a=" ".join(repr(c) for c in consts), smode=params.SLACK_CODE[rule.mode],
        sx=rule.x_off if rule.mode == "root" else rule.x_lo, sp=0.0 if rule.mode == "root" else rule.p_lo),
        host, [kappa * v])
    expected = -kappa * float(law.force(x, v))
    assert d.qfrc_passive[0] == pytest.approx(expected, rel=1e-9, abs=1e-9)
    if host == "plugin":  # the deflections live in the plugin's state (the plain callback keeps none)
        assert tissue.slots(d.model, d)[0, tissue.X_NOW.start] == pytest.approx(x, abs=1e-15)
    np.testing.assert_array_equal(d.userdata, 0.0)  # the user's, untouched


def test_scene_runs_on_its_plugin_and_other_models_are_ignored():
    scene = Scene(CIRCLE)
    assert mujoco.get_mjcb_passive() is None  # nothing global is installed
    scene.reset()
    mujoco.mj_forward(scene.model, scene.data)
    plugin_only = scene.data.qfrc_passive.copy()
    assert np.abs(plugin_only).max() > 1.0
    other = "<mujoco><worldbody><body><joint/><geom size='.1'/></body></worldbody></mujoco>"
    with PassiveForces():
        m = mujoco.MjModel.from_xml_string(other)  # a compiled callback does not break compilation
        d = mujoco.MjData(m)
        d.qvel[0] = 1.0
        mujoco.mj_forward(m, d)
        assert d.qfrc_passive[0] == 0.0  # not an mjjoint model: ignored
        mujoco.mj_forward(scene.model, scene.data)  # a model with the plugin: the callback adds nothing
        np.testing.assert_array_equal(scene.data.qfrc_passive, plugin_only)
        with PassiveForces():  # contexts share the global callback
            assert mujoco.get_mjcb_passive() is not None
        assert mujoco.get_mjcb_passive() is not None  # the outer context still holds it
    assert mujoco.get_mjcb_passive() is None


def test_contexts_on_several_threads_share_the_callback():
    """Engine sweeps run cases on threads of one worker: the last context out restores None."""
    import threading

    barrier = threading.Barrier(4)
    seen = []

    def work():
        with PassiveForces():
            barrier.wait()
            seen.append(mujoco.get_mjcb_passive() is not None)
            barrier.wait()

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert seen == [True] * 4
    assert mujoco.get_mjcb_passive() is None


def test_native_springs_do_not_double_count():
    """Axial model: native springs + A1 actuator + the plugin's velocity term == the plugin's whole law."""
    scene = Scene(CIRCLE, options=Options("axial", True, "dissipative", False))
    m, d = scene.model, scene.data
    totals = []
    for native in (True, False):
        configure(m, scene.joint, Options("axial", True, "dissipative", False), scene.loads0)
        if not native:
            opts = params.numeric(m, "mjjoint_options")
            opts[5] = 0.0
            m.tendon_stiffness[:] = 0.0
            m.tendon_stiffnesspoly[:] = 0.0
            m.actuator_biasprm[:, 0] = 0.0
        scene.reset()
        d.qpos[:3] = [2e-5, -3e-5, 1e-3]
        d.qvel[:3] = [0.01, -0.02, 0.5]
        mujoco.mj_forward(m, d)
        totals.append((d.qfrc_passive + d.qfrc_actuator).copy())
    assert np.abs(totals[0]).max() > 1.0
    np.testing.assert_allclose(totals[0], totals[1], rtol=1e-10, atol=1e-9)


_TWO = """<mujoco><size nuser_tendon="19" nuserdata="7"/>
<custom><numeric name="mjjoint_options" data="1 0 1 {form} {slack} 0"/></custom>
<worldbody><site name="a"/>
<body name="b" pos="{px!r} 0 {pz!r}"><joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 0 1"/>
<geom size="0.001" mass="0.1"/><site name="s"/></body></worldbody>
<tendon><spatial name="e" user="3 {kappa} {a} 0 0 0 0 {smode} {sx!r} {sp!r} {ux} {uy} {ix!r} {iy!r} 0.01">
<site site="a"/><site site="s"/></spatial></tendon></mujoco>"""


@pytest.mark.parametrize("consts, kind", [(_PLL, "tension"), (_DISC, "compression")])
@pytest.mark.parametrize("form", ["off", "x_xdot", "dissipative"])
@pytest.mark.parametrize("slack", [False, True])
@pytest.mark.parametrize("xs, vs", [((1e-3, 1e-5), (0.4, -0.3)), ((-1e-4, 2e-4), (0.2, -0.1)),
                                    ((-3e-4, 5e-4), (-0.1, 0.05))])
@pytest.mark.parametrize("host", HOSTS)
def test_component_law_matches_tissue(consts, kind, form, slack, xs, vs, host):
    """The compiled component path (site kinematics, u = κσ signs, per-component law) equals
    :class:`mjjoint.law.tissue.TissueLaw` applied to each component (MODEL.md §5a).

    World site ``a`` at the origin, site ``s`` on a body with slides along MuJoCo X and
    Z; the components are along e_x = −X (the paper's x2) and e_y = +Z (y2).
    """
    law = TissueLaw(consts, kind=kind, form=form, slack=slack, units="N-m-s")
    rule = law.slack_rule
    u = (law.kappa * -1.0, law.kappa * 1.0)  # sigma = (-1, +1), as in the calibrated joint
    ref = (0.004, 0.006)
    comp = [ref[i] + xs[i] / u[i] for i in range(2)]  # r·e_i giving deflections xs
    d = forward(_TWO.format(
        form=params.FORM_CODE[form], slack=int(slack), px=-comp[0], pz=comp[1], kappa=law.kappa,
        a=" ".join(repr(c) for c in consts), smode=params.SLACK_CODE[rule.mode],
        sx=rule.x_off if rule.mode == "root" else rule.x_lo, sp=0.0 if rule.mode == "root" else rule.p_lo,
        ux=u[0], uy=u[1], ix=ref[0], iy=ref[1]),
        host, [-vs[0] / u[0], vs[1] / u[1]])  # rdot·e_x = −qvel_X, rdot·e_y = qvel_Z
    p = [float(law.force(xs[i], vs[i])) for i in range(2)]
    # force on the C7 site f = −Σ u_i P_i e_i; generalized: f·∂r/∂q, with e_x·X = −1, e_y·Z = +1
    expected = [u[0] * p[0], -u[1] * p[1]]
    np.testing.assert_allclose(d.qfrc_passive, expected, rtol=1e-9, atol=1e-9)
    if host == "plugin":
        np.testing.assert_allclose(tissue.slots(d.model, d)[0, tissue.X_NOW], xs, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(d.userdata, 0.0)
    assert max(abs(v) for v in expected) > 0.1 or slack  # not vacuous where the law is active
