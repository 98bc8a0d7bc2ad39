"""Impact figures: y-axes scaled to the rows before the validity horizon, the time past it drawn but clipped."""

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


def _info(until: float) -> dict:
    return {"validity": {"valid_to_the_end": False, "valid_until_s": until},
            "nij": {"value": 0.5, "mode": "NTF", "time_s": 0.04},
            "nic": {"max_m2_s2": 0.1, "time_s": 0.02, "impact_direction": "frontal"},
            "level_rotation_peak_deg": {"C7-T1": 1.0, "C6-C7": 1.0}}


@pytest.mark.slow
def test_garbage_past_the_horizon_does_not_set_the_scales(tmp_path):
    until = 0.06
    c = _columns(until)
    figures = [kinematics_figure(c, None, tmp_path / "k.png", until), criteria_figure(c, _info(until), tmp_path /
               "c.png"), levels_figure(c, _info(until), tmp_path / "l.png")]
    checked = 0
    for fig in figures:
        for ax in fig.axes:
            if ax.get_title().startswith("per-level peak"):
                continue  # the bar chart of the summary's peaks
            lo, hi = ax.get_ylim()
            assert -10.0 < lo and hi < 10.0, (ax.get_title(), lo, hi)  # the curves reach 1e6 past the horizon
            checked += 1
    assert checked == 4 + 1 + 8 + 2  # kinematics (and the moment's twin axis), criteria, levels
    for path in ("k.png", "c.png", "l.png"):
        assert (tmp_path / path).stat().st_size > 10_000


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
    figures = [kinematics_figure(c, read_corridors(), tmp_path / "k.png", until),
               criteria_figure(c, _info(until), tmp_path / "c.png"), levels_figure(c, _info(until), tmp_path / "l.png")]
    for fig in figures:
        labels = [t.get_text() for t in fig.legends[0].get_texts()]
        colours = _legend_colours(fig)
        assert len(labels) >= 4 and len(set(colours)) == len(colours), list(zip(labels, colours, strict=True))
