"""Element margins to the failure force of their level (mjjoint/impact/failure.py), on hand-made cases."""

import numpy as np
import pytest

from mjjoint.impact.failure import ALL_LEVELS, element_margins, failure_force, failure_tests, lowest_margin

TESTS = {"anterior_longitudinal": [("C7-T1", 300.0), ("C7-T1", 500.0), ("C5-C6", 100.0)],
         "posterior_longitudinal": [("C5-C6", 200.0)],
         "ligamentum_flavum": [("C7-T1", 120.0), ("C5-C6", 80.0)],
         "interspinous": [("C5-C6", 40.0)],
         "capsular": [("C7-T1", 150.0), ("C7-T1", 250.0)]}


def test_a_level_with_tests_uses_their_mean_and_states_n():
    f = failure_force("anterior_longitudinal_ligament", "C7-T1", TESTS)
    assert f.force_N == 400.0  # (300 + 500) / 2, not the all-level mean 300
    (part,) = f.parts
    assert (part.n, part.level) == (2, "C7-T1")
    assert f.basis() == "anterior_longitudinal: 400.0 N, n = 2, C7-T1"


def test_a_level_without_tests_falls_back_to_all_levels_and_says_so():
    f = failure_force("posterior_longitudinal_ligament", "C7-T1", TESTS)
    assert f.force_N == 200.0 and f.parts[0].level == ALL_LEVELS and f.parts[0].n == 1
    assert "all levels (no C7-T1 test)" in f.basis()


def test_the_posterior_arch_group_sums_its_parts_each_from_its_own_basis():
    f = failure_force("posterior_arch_ligaments", "C7-T1", TESTS)
    # flavum at C7-T1 (n = 1): 120; interspinous has no C7-T1 test: all levels 40; capsular x2 at C7-T1: 2 x 200
    assert f.force_N == pytest.approx(120.0 + 40.0 + 2 * 200.0)
    assert [(p.ligament, p.level, p.n) for p in f.parts] == [("ligamentum_flavum", "C7-T1", 1),
                                                            ("interspinous", ALL_LEVELS, 1), ("capsular", "C7-T1", 2)]


def test_shipped_means_per_level_differ_from_the_pooled_mean():
    tests = failure_tests()
    c7t1 = failure_force("anterior_longitudinal_ligament", "C7-T1", tests)
    assert c7t1.parts[0].n == 4 and c7t1.parts[0].level == "C7-T1"  # 4 C7-T1 ALL tests not excluded by the source
    pooled = np.mean([f for _, f in tests["anterior_longitudinal"]])
    assert pooled == pytest.approx(373.4, abs=0.05)  # n = 12 over all levels
    assert c7t1.force_N != pytest.approx(pooled, abs=1.0)
    c67 = failure_force("posterior_arch_ligaments", "C6-C7", tests)
    assert [p.level for p in c67.parts] == ["C6-C7", "C6-C7", ALL_LEVELS]  # no C6-C7 capsule test


def test_margins_per_level_on_a_hand_made_history(monkeypatch):
    import mjjoint.impact.failure as failure

    monkeypatch.setattr(failure, "failure_tests", lambda: TESTS)
    cols = {"t": np.array([0.0, 0.1, 0.2]),
            "L1.anterior_longitudinal_ligament": np.array([10.0, 800.0, 50.0]),  # C7-T1: 400 / 800 = 0.5
            "L2.anterior_longitudinal_ligament": np.array([0.0, 20.0, 25.0]),  # C5-C6: 100 / 25 = 4
            "L2.posterior_longitudinal_ligament": np.zeros(3),  # never loaded: no margin
            "L1.disc_anterior": np.array([5.0, 900.0, 1.0])}
    out = element_margins(cols, ("C7-T1", "C5-C6"))
    assert out["C7-T1"]["anterior_longitudinal_ligament"]["margin"] == pytest.approx(0.5)
    assert out["C7-T1"]["anterior_longitudinal_ligament"]["time_s"] == 0.1
    assert out["C5-C6"]["anterior_longitudinal_ligament"]["margin"] == pytest.approx(4.0)
    assert out["C5-C6"]["anterior_longitudinal_ligament"]["time_s"] == 0.2
    assert out["C5-C6"]["posterior_longitudinal_ligament"]["margin"] is None
    disc = out["C7-T1"]["disc_anterior"]
    assert disc["peak_N"] == 900.0 and disc["failure_N"] is None and "no verified" in disc["failure_basis"]
    assert lowest_margin(out) == {"level": "C7-T1", "element": "anterior_longitudinal_ligament", "margin": 0.5,
                                  "peak_N": 800.0, "failure_N": 400.0}


def test_a_level_with_a_capsule_element_of_its_own_leaves_the_capsules_out_of_the_arch_group():
    level = ("posterior_arch_ligaments", "capsular_ligaments")
    arch = failure_force("posterior_arch_ligaments", "C7-T1", TESTS, level)
    assert arch.force_N == pytest.approx(120.0 + 40.0)  # flavum + interspinous only
    assert [p.ligament for p in arch.parts] == ["ligamentum_flavum", "interspinous"]
    capsule = failure_force("capsular_ligaments", "C7-T1", TESTS, level)
    assert capsule.force_N == pytest.approx(2 * 200.0)  # both sides, the level's mean
    # a level without its own capsule element keeps Eddy's grouping
    assert failure_force("posterior_arch_ligaments", "C7-T1", TESTS, level[:1]).force_N == pytest.approx(560.0)


def test_margins_follow_the_levels_own_elements(monkeypatch):
    import mjjoint.impact.failure as failure

    monkeypatch.setattr(failure, "failure_tests", lambda: TESTS)
    cols = {"t": np.array([0.0, 0.1]), "L1.posterior_arch_ligaments": np.array([0.0, 80.0]),
            "L1.capsular_ligaments": np.array([0.0, 100.0]), "L2.posterior_arch_ligaments": np.array([0.0, 280.0])}
    out = element_margins(cols, ("C7-T1", "C6-C7"))
    assert out["C7-T1"]["posterior_arch_ligaments"]["margin"] == pytest.approx((120.0 + 40.0) / 80.0)
    assert out["C7-T1"]["capsular_ligaments"]["margin"] == pytest.approx(400.0 / 100.0)
    # C6-C7 has no capsule element: its arch group keeps both capsules (flavum, interspinous, capsular: all levels)
    assert out["C6-C7"]["posterior_arch_ligaments"]["failure_N"] == pytest.approx(100.0 + 40.0 + 2 * 200.0)
    assert "capsular_ligaments" not in out["C6-C7"]
