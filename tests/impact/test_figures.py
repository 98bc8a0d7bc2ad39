"""Impact figures: the whole event on the axes (the time past the validity horizon shaded, the corridors at full
height), a blow-up past the horizon off the axes with a note, titles naming scene and pulse, a diverged run's stop."""

import numpy as np
import pytest

from mjjoint.impact.figures import criteria_figure, kinematics_figure, levels_figure


def _columns(until: float):
    t = np.linspace(0.0, 0.1, 201)
    smooth = np.sin(np.pi * t / 0.1)
    garbage = np.where(t >= until, 1e6, 1.0)  # the rows past the horizon: a blow-up
    c = {k: smooth * garbage for k in ("head_rot_deg", "head_omega", "head_alpha", "head_ax", "head_az", "Fx", "Fz",
                                         "My", "T1_ax_local", "OC_ax_local", "head_x_rel_T1", "L1.rot_deg",
                                         "L2.rot_deg", "c0c2_rot_deg")}
    c["t"] = t
    c["head_x_rel_T1"] = c["head_x_rel_T1"] * 1e-3  # [m], drawn in mm
    return c


def _info(until: float, **extra) -> dict:
    return {"scene": "assets/head_neck.xml", "pulse": "/x/mjjoint/data/neck/nbdl_15g/pulse_t1_mean.csv",
            "validity": {"valid_to_the_end": False, "valid_until_s": until}, **extra,
            "nij": {"value": 0.5, "mode": "NTF", "time_s": 0.04},
            "nic": {"max_m2_s2": 0.1, "time_s": 0.02, "impact_direction": "frontal"},
            "level_rotation_peak_deg": {"C7-T1": 1.0, "C6-C7": 1.0}}


def _time_axes(fig) -> list:
    """The panels of a figure that draw a time history (not the bar chart, the text panel or an inset)."""
    return [ax for ax in fig.axes if ax.lines and ax.get_xlabel() in ("t [ms]", "") and ax.get_title()
            and not ax.get_title().startswith(("per-level peak", "the results"))]


def _reach(ax) -> float:
    """The largest finite |y| of an axis's curves (not its one- or two-point marks)."""
    values = np.concatenate([np.asarray(line.get_ydata(), dtype=float) for line in ax.lines
                             if len(line.get_ydata()) > 2])
    return float(np.max(np.abs(values[np.isfinite(values)])))


@pytest.mark.slow
def test_a_blow_up_past_the_horizon_leaves_the_axes_with_a_note(tmp_path):
    until = 0.06
    c = _columns(until)
    figures = [kinematics_figure(c, None, tmp_path / "k.png", _info(until)),
               criteria_figure(c, _info(until), tmp_path / "c.png"), levels_figure(c, _info(until), tmp_path / "l.png")]
    checked = 0
    for fig in figures:
        for ax in _time_axes(fig):
            lo, hi = ax.get_ylim()
            assert -10.0 < lo and hi < 10.0, (ax.get_title(), lo, hi)  # the curves reach 1e6 past the horizon
            if _reach(ax) > 10.0:
                assert any("off the axes" in t.get_text() for t in ax.texts), ax.get_title()
                checked += 1
    assert checked == 5 + 7 + 2  # kinematics, criteria (NIC's relative acceleration stays 0), levels
    for path in ("k.png", "c.png", "l.png"):
        assert (tmp_path / path).stat().st_size > 10_000


@pytest.mark.slow
def test_what_follows_the_horizon_stays_on_the_axes(tmp_path):
    """The head rotation, the moment, every history rises 50-fold past the horizon: each axis shows all of it."""
    until = 0.06
    c = _columns(1.0)  # no blow-up in the run's 0.1 s
    for key, v in c.items():
        if key != "t":
            c[key] = v * np.where(c["t"] >= until, 50.0, 1.0)
    figures = [kinematics_figure(c, None, tmp_path / "k.png", _info(until)),
               criteria_figure(c, _info(until), tmp_path / "c.png"), levels_figure(c, _info(until), tmp_path / "l.png")]
    for fig in figures:
        for ax in _time_axes(fig):
            top = _reach(ax)
            lo, hi = ax.get_ylim()
            assert max(hi, -lo) >= top, (ax.get_title(), ax.get_ylim(), top)
            assert not any("off the axes" in t.get_text() for t in ax.texts)


@pytest.mark.slow
def test_the_corridors_at_full_height_and_the_titles_name_scene_and_pulse(tmp_path):
    from mjjoint.impact.report import read_corridors

    until = 0.06
    c = _columns(until)
    fig = kinematics_figure(c, read_corridors(), tmp_path / "k.png", _info(until))
    head = next(ax for ax in fig.axes if ax.get_title().startswith("head rotation"))
    assert head.get_ylim()[1] > 85.6  # the volunteers' mean peak, at 166.5 ms
    assert head.get_xlim()[1] >= 299.0  # the volunteers' whole test, though the run ends at 100 ms
    for f in (fig, criteria_figure(c, _info(until), tmp_path / "c.png"),
              levels_figure(c, _info(until), tmp_path / "l.png")):
        title = f.get_suptitle()
        assert "head_neck.xml" in title and "NBDL 15 g" in title, title


@pytest.mark.slow
def test_a_diverged_run_marks_its_stop(tmp_path):
    until = 0.06
    c = _columns(until)
    info = _info(until, diverged=True, stopped_at_s=0.1005, stop_reason="L1.rot_deg 92.67 deg beyond +-90 deg")
    for fig in (kinematics_figure(c, None, tmp_path / "k.png", info), criteria_figure(c, info, tmp_path / "c.png"),
                levels_figure(c, info, tmp_path / "l.png")):
        for ax in _time_axes(fig):
            stops = [line for line in ax.lines if line.get_label() == "run stopped: diverged at 100.5 ms"]
            assert len(stops) == 1 and ax.get_xlim()[1] > 100.5, ax.get_title()
    k = kinematics_figure(c, None, tmp_path / "k.png", info)
    assert "92.67 deg" in " ".join(t.get_text() for ax in k.axes for t in ax.texts)


def _legend_colours(fig) -> list[tuple]:
    """The RGB colour of every entry of the figure's legend (a line's colour, a patch's or a fill's face)."""
    from matplotlib.colors import to_rgb

    out = []
    for handle in fig.legends[0].legend_handles:
        if hasattr(handle, "get_color") and not hasattr(handle, "get_facecolor"):
            colour = handle.get_color()
        else:
            colour = np.atleast_2d(handle.get_facecolor())[0]
        out.append(tuple(round(v, 3) for v in to_rgb(colour)))
    return out


@pytest.mark.slow
def test_no_two_legend_entries_share_a_colour(tmp_path):
    """criteria.png had blue for X, NTE and NIC(t), orange for Z and NTF; kinematics.png blue for the model and Fz."""
    from mjjoint.impact.report import read_corridors

    until = 0.06
    c = _columns(until)
    c["Fz"] = np.where(c["t"] < 0.03, 1.0, -1.0) * np.abs(c["Fz"])  # every Nij mode drawn
    c["My"] = np.where((c["t"] // 0.015) % 2 == 0, 1.0, -1.0) * np.abs(c["My"])
    figures = [kinematics_figure(c, read_corridors(), tmp_path / "k.png", _info(until)),
               criteria_figure(c, _info(until), tmp_path / "c.png"), levels_figure(c, _info(until), tmp_path / "l.png")]
    for fig in figures:
        labels = [t.get_text() for t in fig.legends[0].get_texts()]
        colours = _legend_colours(fig)
        assert len(labels) >= 4 and len(set(colours)) == len(colours), list(zip(labels, colours, strict=True))
