"""Figures, the offscreen render and ``paper-study``: files written, claims judged from numbers."""

import argparse
import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from mjjoint.check.compare import deviation
from mjjoint.cli import paper_study
from mjjoint.engine.scene import Scene
from mjjoint.output import plots
from mjjoint.output.plots import deviation_scale, plot_run
from mjjoint.output.render import _png, _scale_bar, compose, render_scene
from mjjoint.paper import study as paper_study_module
from mjjoint.paper.study import CASE_STYLES, CASES, FAILS, HOLDS, WEAK, claims, grade
from mjjoint.resources import LOADS_RAMP, data_path
from mjjoint_reference import load_joint, load_loads, solve_history
from tests.helpers import ROOT, no_render_backend

PNG = b"\x89PNG\r\n\x1a\n"


def assert_png(path: Path) -> None:
    assert path.is_file() and path.stat().st_size > 0
    assert path.read_bytes()[:8] == PNG


@pytest.fixture(scope="module")
def runs() -> dict:
    """The reference runs of the study (keys of paper_study.CASES), lb-in-s."""
    loads = load_loads(data_path(LOADS_RAMP), "lb-in-s")
    return {c.key: solve_history(load_joint(data_path(c.joint_file)).with_options(**c.options), loads,
                                 "full").columns for c in CASES}


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> tuple[int, Path]:
    out = tmp_path_factory.mktemp("study")
    return paper_study.run(argparse.Namespace(out=out, loads=None)), out


@pytest.mark.slow
def test_plot_run_writes_the_pngs(runs, tmp_path):
    reference = runs["m22_novel"]
    engine = {k: v * 1.001 for k, v in reference.items()}  # any second set of columns
    paths = plot_run(engine, reference, tmp_path / "both", element_ids=[3, 4, 5, 6, 7], units="lb-in-s",
                     label="test case", bounds={"gamma": 1e-6})
    assert [p.name for p in paths] == ["rotation.png", "contact.png", "forces.png", "deviation.png"]
    for p in paths:
        assert_png(p)
    only = plot_run(None, reference, tmp_path / "ref", element_ids=[3], units="N-m-s")
    assert [p.name for p in only] == ["rotation.png", "contact.png", "forces.png"]  # nothing to deviate from
    for p in only:
        assert_png(p)
    with pytest.raises(ValueError, match="needs"):
        plot_run(None, None, tmp_path, element_ids=[3], units="lb-in-s")


def _captured(monkeypatch) -> list:
    """Replace plots.plot_vs_time by a recorder of ``(path, panels)``."""
    calls = []
    monkeypatch.setattr(plots, "plot_vs_time", lambda path, title, panels, **kw: calls.append((Path(path), panels)))
    return calls


def test_deviation_figure_is_the_comparison_normalised(runs, monkeypatch, tmp_path):
    reference = runs["m22_novel"]
    t = reference["t"]
    engine = {k: v + 1e-6 * np.ptp(v) * np.sin(40 * t) for k, v in reference.items() if k != "t"} | {"t": t}
    engine["F8"] = engine["F8"] + 5e-6 * np.ptp(reference["F8"]) * (t > 0.1)  # a failure after 100 ms
    calls = _captured(monkeypatch)
    plots.deviation_figure(engine, reference, tmp_path / "d.png", element_ids=[3, 6], title="x",
                           bounds={"F8": 2e-6, "gamma": None})
    panels = calls[0][1]
    assert [p.title.split(" ")[0] for p in panels] == ["γ", "x23", "x32", "F8", "|f3|", "|f6|"]
    for name, panel in zip(["gamma", "x23", "x32", "F8", "f3_mag", "f6_mag"], panels, strict=True):
        (series,) = panel.series
        np.testing.assert_allclose(np.max(np.abs(series.values)), deviation(engine[name], reference[name])[1],
                                   rtol=1e-12)
    f8 = panels[3]
    assert [v for v, _ in f8.hlines] == [2e-6, -2e-6] and "> BOUND 2e-06" in f8.title
    assert np.all(np.abs(f8.series[0].values[t > 0.1]) > 2e-6) and np.all(np.abs(f8.series[0].values[t < 0.1]) < 2e-6)
    assert panels[0].hlines == [] and "BOUND" not in panels[0].title


def test_deviation_scale_follows_compare():
    for ref in (np.linspace(3.0, 5.0, 9), np.full(9, 2.0) + 1e-6 * np.arange(9), np.zeros(9)):
        eng = ref + 1e-3 * np.cos(np.arange(9))
        assert np.max(np.abs(eng - ref)) / deviation_scale(ref) == pytest.approx(deviation(eng, ref)[1], rel=1e-12)


def test_paper_study_cases_keep_their_style(runs, monkeypatch, tmp_path):
    calls = _captured(monkeypatch)
    for write in paper_study_module.figures(runs, tmp_path, "lb-in-s")[1:]:  # Figs 5.2-5.6 (5.1 shows loads)
        write()
    styles = {c.label: CASE_STYLES[c.key] for c in CASES}
    seen: dict[str, set] = {}
    for _, panels in calls:
        for panel in panels:
            for s in panel.series:
                seen.setdefault(s.label, set()).add(tuple(sorted(s.style.items())))
    assert {label: len(found) for label, found in seen.items()} == {label: 1 for label in styles}
    assert all(found == {tuple(sorted(styles[label].items()))} for label, found in seen.items())
    assert len({tuple(sorted(st.items())) for st in CASE_STYLES.values()}) == len(CASES)
    differences = {path.name: sum("difference from" in p.title for p in panels) for path, panels in calls}
    assert differences == {"fig5_2_rotation_m22.png": 1, "fig5_3_contact_m22_novel.png": 0,
                           "fig5_4_contact_m22_vel.png": 4, "fig5_5_rotation_m35.png": 1,
                           "fig5_6_contact_m35.png": 4}
    fig54 = dict(calls)[tmp_path / "fig5_4_contact_m22_vel.png"]
    assert [p.title.split(" ")[0] for p in fig54] == ["x23", "y23", "Δx23:", "Δy23:", "x32", "y32", "Δx32:", "Δy32:"]
    dx23 = {s.label: s.values for s in fig54[2].series}
    label = {c.key: c.label for c in CASES}
    np.testing.assert_allclose(dx23[label["m22_vel"]], runs["m22_vel"]["x23"] - runs["m22_novel"]["x23"],
                               rtol=1e-12)
    assert label["m22_novel"] not in dx23


def test_caption_composed_around_the_render(tmp_path):
    image = np.zeros((120, 200, 3), dtype=np.uint8)
    bare = tmp_path / "bare.png"
    bare.write_bytes(_png(image))
    out = compose(bare, tmp_path / "captioned.png", "c7t1", 101.0)
    shown = imread(out)
    assert shown.shape[1] == 200 and shown.shape[0] > 120 + 50  # title above, caption below
    assert [_scale_bar(w) for w in (101.0, 40.0, 7.0, 260.0)] == [20.0, 10.0, 1.0, 50.0]


def test_png_writer_round_trips(tmp_path):
    image = np.arange(4 * 5 * 3, dtype=np.uint8).reshape(4, 5, 3)
    path = tmp_path / "tiny.png"
    path.write_bytes(_png(image))
    np.testing.assert_array_equal(np.round(imread(path) * 255).astype(np.uint8), image)


@pytest.mark.slow
def test_render_scene_writes_a_captioned_png(tmp_path):
    scene = Scene(str(ROOT / "assets" / "c7t1.xml"))
    scene.reset()
    qpos = scene.data.qpos.copy()
    out = render_scene(scene.model, scene.data, tmp_path / "scene.png", width=900, height=640)
    np.testing.assert_array_equal(scene.data.qpos, qpos)
    if out is None:
        no_render_backend("nothing to check")
    assert out == tmp_path / "scene.png" and out.read_bytes()[:8] == PNG
    assert imread(out).shape[:2] == (640 + 100, 900)  # captioned: as wide as the render, taller by the captions


@pytest.mark.slow
def test_render_scene_without_a_backend_returns_none(tmp_path, monkeypatch):
    scene = Scene(str(ROOT / "assets" / "c7t1.xml"))
    monkeypatch.setenv("MUJOCO_GL", "no-such-backend")
    assert render_scene(scene.model, scene.data, tmp_path / "none.png") is None
    assert not (tmp_path / "none.png").exists()


@pytest.mark.slow
def test_paper_study_writes_the_figure_set(study):
    status, out = study
    assert status == 0
    for name in ("fig5_1_loads", "fig5_2_rotation_m22", "fig5_3_contact_m22_novel", "fig5_4_contact_m22_vel",
                 "fig5_5_rotation_m35", "fig5_6_contact_m35"):
        assert_png(out / f"{name}.png")
    text = (out / "claims.md").read_text(encoding="utf-8")
    assert text.count("\n## ") == 6  # five claims and the hazard note of the x_xdot run
    assert "x_xdot" in text.split("## Hazard")[1]


def _slope(cols, lo, hi):
    t = cols["t"]
    inside = (t >= lo - 1e-12) & (t <= hi + 1e-12)
    return np.polyfit(t[inside], cols["gamma_deg"][inside], 1)[0]


@pytest.mark.slow
def test_claims_text_quotes_the_computed_numbers(study, runs):
    text = (study[1] / "claims.md").read_text(encoding="utf-8")
    for c in CASES:
        if c.key in paper_study_module.JUDGED:
            ratio = _slope(runs[c.key], 0.12, 0.2) / _slope(runs[c.key], 0.0, 0.08)
            assert f"{c.label}: {ratio:.3f}" in text
            assert f"{c.label}: {runs[c.key]['gamma_deg'][-1]:.3f}°" in text
    rot = np.max(np.abs(runs["m22_vel"]["gamma_deg"] - runs["m22_novel"]["gamma_deg"])) \
        / np.max(np.abs(runs["m22_novel"]["gamma_deg"]))
    assert re.search(rf"\(dissipative form\): γ {100 * rot:.2f} %", text)
    # on this input: the flattening claim fails, the velocity claim holds only weakly (MODEL.md §13)
    verdicts = re.findall(r"^## \d\. .*: (holds only weakly|holds|does not hold)$", text, flags=re.M)
    assert verdicts == [HOLDS, WEAK, HOLDS, HOLDS, FAILS]


def test_claims_flip_when_the_numbers_do(runs):
    base = [c.verdict for c in claims(runs, "in")]
    assert base == [HOLDS, WEAK, HOLDS, HOLDS, FAILS]
    t = runs["m35_novel"]["t"]
    g = runs["m35_novel"]["gamma_deg"]
    knee = np.interp(0.08, t, g)
    flattened = np.where(t <= 0.08, g, knee + 0.3 * (g - knee))  # −35° flattens after 80 ms
    m22 = runs["m22_novel"]
    marked = {c: m22[c] + 0.2 * (m22[c] - m22[c][0]) for c in ("x23", "y23", "x32", "y32")}  # 20 % on contact
    changed = dict(runs, m35_novel={**runs["m35_novel"], "gamma_deg": flattened},
                   m22_vel={**runs["m22_vel"], "gamma_deg": m22["gamma_deg"] * 1.001, **marked},
                   m35_vel={**runs["m35_vel"], "gamma_deg": runs["m35_vel"]["gamma_deg"] * 10})
    verdicts = [c.verdict for c in claims(changed, "in")]
    assert verdicts[0] == FAILS  # |γ| ≈ 8° > 5°
    assert verdicts[1] == HOLDS  # contact 20 % vs rotation 0.1 %
    assert verdicts[4] == HOLDS


def test_grade_thresholds():
    assert grade(3.0, 2.0, 1.0) == HOLDS
    assert grade(1.5, 2.0, 1.0) == WEAK
    assert grade(0.5, 2.0, 1.0) == FAILS
    assert grade(1.0, 2.0, 5.0, below=True) == HOLDS
    assert grade(4.0, 2.0, 5.0, below=True) == WEAK
    assert grade(6.0, 2.0, 5.0, below=True) == FAILS


def test_paper_study_rejects_loads_shorter_than_the_windows(tmp_path, capsys):
    short = tmp_path / "short.csv"
    short.write_text("t,F13,F23,M3\n0,0,-12,8\n0.1,-5,-20,20\n", encoding="utf-8")
    assert paper_study.run(argparse.Namespace(out=tmp_path / "o", loads=short)) == 2
    assert "must span 0–200 ms" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_paper_study_parser_defaults():
    parser = argparse.ArgumentParser()
    paper_study.add_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["paper-study"])
    assert args.out == Path("paper_study") and args.loads is None and args.func is paper_study.run
