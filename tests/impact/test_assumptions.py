"""Each head-neck scene states its own assumptions (mjjoint/impact/assumptions.py)."""

from mjjoint.engine.scene import Scene
from mjjoint.impact.assumptions import scene_assumptions
from mjjoint.resources import scene_path


def _lines(name: str) -> str:
    return "\n".join(scene_assumptions(Scene(str(scene_path(name)))))


def test_the_paper_chain_and_the_physiological_neck_state_different_assumptions():
    paper, physio = _lines("head_neck.xml"), _lines("head_neck_physio.xml")
    assert "the paper's C7-T1 joint (Eddy 1977 Tables 4.1-4.2) at every level" in paper
    assert "13-23x too stiff" in paper and "13-23x" not in physio
    assert "Appendix C 0-0.05 in for every ligament" in paper
    # the physiological neck: which levels have their own fits (ligaments.json: >= 2 specimens), the disc's basis
    assert ("C3-C4 A.L.L., C3-C4 capsules, C5-C6 A.L.L., C5-C6 capsules, C5-C6 posterior arch, C7-T1 A.L.L., "
            "C7-T1 capsules, C7-T1 posterior arch on their own level's") in physio
    assert "the others on the pooled curves of every level" in physio
    # its P.L.L.s on their laws through failure, recognised from the laws themselves (failure_laws.json)
    assert ("laws through failure (calibration on Mattucci's full curves, failure included, "
            "mjjoint/data/validation/mattucci_ligaments/failure_laws.json): C3-C4 P.L.L., C5-C6 P.L.L., C7-T1 P.L.L. "
            "on their own level's curves, the other levels' P.L.L. on the pooled curves") in physio
    assert "laws through failure" not in paper
    assert "each level's disc calibrated on that level's flexion segment data" in physio
    assert "every ligament's own" in physio and "velocity term off" in physio and "velocity term on" in paper
    for text in (paper, physio):
        assert "6 levels C7-T1 ... C2-C3" in text and "osculating circles" in text and "slack rule on" in text
        assert "Nightingale et al. 2002" in text and "AMMR" in text and "no muscles" in text


def test_the_calibration_line_does_not_contradict_the_constants_line():
    """A scene without mjjoint_fitted_on whose constants are the shipped per-level fits (calibration) does not say
    'calibration data: none' beside them (review 2026-12-16, item 10); the paper's chain, fitted on nothing, does."""
    paper, physio = _lines("head_neck.xml"), _lines("head_neck_physio.xml")
    assert "per-level fits on Mattucci's element data (calibration" in physio
    assert "calibration data named by the scene: none" not in physio
    assert "the shipped fits the constants line names" in physio
    assert "calibration data named by the scene: none (no mjjoint_fitted_on)" in paper


def test_the_calibration_line_is_decided_from_the_constants_sources_not_their_prose():
    """_fitted_on reads the sources _constants_line found (a per-level fit, the physiological joint: calibration;
    the paper's or the scene's own: none), not whether the constants line's text says 'calibration'."""
    from mjjoint.impact.assumptions import _constants_line, _fitted_on

    scene = Scene(str(scene_path("head_neck.xml")))
    text, sources = _constants_line(scene)
    assert sources == {"paper"} and "calibration" not in text
    for found, recognised in (({"paper"}, False), ({"own"}, False), ({"paper", "physio"}, True),
                              ({"own", "fit:C7-T1"}, True)):
        line = _fitted_on(scene.model, found)
        assert ("the shipped fits the constants line names" in line) is recognised, found
        assert ("calibration data named by the scene: none" in line) is not recognised, found

