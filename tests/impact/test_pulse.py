"""The pulse format eddy-pulse/1 (one reader, mjjoint_reference/formats/pulse.py, shared by rule: DESIGN.md §2a) and the
engine's prescribed base motion (mjjoint/impact/pulse.py). The reader is checked against values written by hand,
since no second reader cross-checks it."""

import math

import numpy as np
import pytest

from mjjoint.errors import InputError
from mjjoint.impact.pulse import BaseMotion, read_pulse
from mjjoint.impact.report import NBDL_PULSE
from mjjoint.resources import data_path
from mjjoint.units import STANDARD_GRAVITY as G0


def test_the_shipped_nbdl_pulse_reads_in_si_and_its_velocity_change_is_the_sleds():
    p = read_pulse(data_path(NBDL_PULSE))
    assert p.t[0] == 0.0 and p.t[-1] == pytest.approx(0.299) and len(p.t) == 599
    dv = float(np.sum(0.5 * (p.ax[1:] + p.ax[:-1]) * np.diff(p.t)))
    assert -17.5 < dv < -16.7  # the NBDL 15 g runs' ≈ 17 m/s (per volunteer 16.7 ... 17.4 m/s)
    assert np.degrees(p.theta).max() == pytest.approx(21.83, abs=0.01)  # the mean T1 rotation's peak


def _write(tmp_path, text):
    path = tmp_path / "p.csv"
    path.write_text(text)
    return path


def test_units_and_axes(tmp_path):
    p = read_pulse(_write(tmp_path, "# units: t=s ax=m/s2 az=g theta=rad\nt,ax,az,theta\n0,1,1,0\n0.1,2,1,0.1\n"
                                    "0.2,3,1,0.2\n0.3,4,1,0.3\n"))
    assert p.az[0] == pytest.approx(G0)
    motion = BaseMotion(p)
    a = motion.acceleration(0.05)
    assert a[0] == pytest.approx(1.5) and a[1] == pytest.approx(-G0)  # crash z is inferior: MuJoCo Z = -az
    assert a[2] == pytest.approx(0.0, abs=1e-9)  # theta linear in t: no angular acceleration
    assert motion.initial_velocity()[2] == pytest.approx(1.0)


def test_angular_acceleration_of_a_parabola(tmp_path):
    t = np.linspace(0, 0.1, 11)
    rows = "\n".join(f"{ti * 1e3:g},0,0,{np.degrees(0.5 * 300.0 * ti**2):.12g}" for ti in t)
    motion = BaseMotion(read_pulse(_write(tmp_path, f"# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n{rows}\n")))
    assert motion.acceleration(0.037)[2] == pytest.approx(300.0, rel=1e-6)


@pytest.mark.parametrize(("text", "field"), [
    ("t,ax,az,theta\n0,0,0,0\n", "units"),
    ("# units: t=min ax=g az=g theta=deg\nt,ax,az,theta\n0,0,0,0\n", "units"),
    ("# units: t=ms ax=g az=g\nt,ax,az,theta\n0,0,0,0\n", "units"),
    ("# units: t=ms ax=g az=g theta=deg\nt,ax,theta\n0,0,0\n1,0,0\n2,0,0\n3,0,0\n", "header"),
    ("# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n1,0,0,0\n2,0,0,0\n3,0,0,0\n4,0,0,0\n", "t (line 3)"),
    ("# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n0,0,0,0\n2,0,0,0\n2,0,0,0\n4,0,0,0\n", "t (line 5)"),
    ("# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n0,0,0,0\n1,nan,0,0\n2,0,0,0\n3,0,0,0\n", "ax (line 4)"),
    ("# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n0,0,0,0\n1,abc,0,0\n2,0,0,0\n3,0,0,0\n", "ax (line 4)"),
    ("# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n", "rows"),
])
def test_bad_pulses_name_the_file_and_field(tmp_path, text, field):
    path = _write(tmp_path, text)
    with pytest.raises(InputError) as err:
        read_pulse(path)
    assert err.value.field == field and str(path) in str(err.value)


def test_the_volunteers_pulses_average_to_the_shipped_mean_pulse():
    from mjjoint.impact.report import NBDL_SUBJECTS, nbdl_subject

    mean = read_pulse(data_path(NBDL_PULSE))
    subjects = [nbdl_subject(pid)[0] for pid in NBDL_SUBJECTS]
    for name in ("ax", "az", "theta"):  # two files written separately from the source; rounded to 6 digits
        avg = np.mean([getattr(s, name) for s in subjects], axis=0)
        scale = np.max(np.abs(getattr(mean, name)))
        assert np.max(np.abs(avg - getattr(mean, name))) < 1e-5 * scale
    with pytest.raises(InputError, match="one of"):
        nbdl_subject("9999")


def test_times_that_do_not_increase_are_named_in_the_files_unit_with_the_previous_time(tmp_path):
    path = _write(tmp_path, "# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n0,0,0,0\n1,1,0,0\n3,1,0,0\n3,1,0,0\n"
                            "4,0,0,0\n")
    with pytest.raises(InputError, match=r"t \(line 6\)'.*after line 5's 3 ms; got '3 ms'"):
        read_pulse(path)


def test_a_non_number_names_its_column_and_line_and_an_empty_table_asks_for_data_rows(tmp_path):
    """It said "field 'rows': expected numbers; got could not convert string to float: 'abc'" and "shape (0,)"."""
    path = _write(tmp_path, "# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n0,0,0,0\n\n1,0,0,abc\n"
                            "2,0,0,0\n3,0,0,0\n")
    with pytest.raises(InputError) as err:
        read_pulse(path)
    assert err.value.field == "theta (line 5)" and "abc" in str(err.value)
    with pytest.raises(InputError) as err:
        read_pulse(_write(tmp_path, "# units: t=ms ax=g az=g theta=deg\nt,ax,az,theta\n"))
    assert "data rows" in str(err.value) and "shape" not in str(err.value)


_U = "# units: t=ms ax=g az=g theta=deg\n"
_T = "t,ax,az,theta\n0,0,0,0\n1,1,0,0\n2,2,0,0\n3,3,0,0\n"


@pytest.mark.parametrize(("text", "field"), [
    (_U + "# units: t=s ax=g az=g theta=deg\n" + _T, "units"),  # two units lines: which one?
    ("  " + _U + "  # units: t=s ax=g az=g theta=rad\n" + _T, "units"),  # indented comments are comments
    (_U + "t,ax,az,theta\n0,0,0,0\n1,1,0\n2,2,0,0\n3,3,0,0\n", "rows (line 4)"),  # ragged: named, no numpy message
    (_U + "t,ax,az,theta\n0,0,0,0\n1,1,0,0,9\n2,2,0,0\n3,3,0,0\n", "rows (line 4)"),
    (_U + "t,ax,az,theta\n0,0,0,0\n1,x,0,0\n2,2,0,0\n3,3,0,0\n", "ax (line 4)"),
    (_U + "t,ax,az,theta\n0,0,0,0\n1,1,0,0\n2,2,0,0\n", "rows"),
    (_U.replace("t=ms", "t") + _T, "units"),
])
def test_more_bad_pulses_are_mjjoints_input_errors_naming_the_field(tmp_path, text, field):
    path = _write(tmp_path, text)
    with pytest.raises(InputError) as err:
        read_pulse(path)
    assert err.value.field == field and str(path) in str(err.value)


@pytest.mark.parametrize("text", [
    _U + _T,
    "  " + _U + "\n" + "   # a note\n" + _T,  # indented comments, blank lines
    _U + "t, ax, az, theta\n" + _T.split("\n", 1)[1],  # spaces in the header
    "# source: a test\n" + _U + _T.replace("\n", "\n\n"),
    _U + "theta,az,t,ax\n0,0,0,0\n0,0,1,1\n0,0,2,2\n0,0,3,3\n",  # columns in another order
])
def test_good_pulses_read_as_written_by_hand(tmp_path, text):
    p = read_pulse(_write(tmp_path, text))
    assert p.t.tolist() == [0.0, 0.001, 0.002, 0.003]
    assert p.ax.tolist() == [0.0, 9.80665, 2 * 9.80665, 3 * 9.80665]
    assert p.az.tolist() == [0.0] * 4 and p.theta.tolist() == [0.0] * 4


def test_each_unit_converts_by_its_factor_written_by_hand(tmp_path):
    rows = "t,ax,az,theta\n0,0,0,0\n250,2,-1,90\n500,4,-2,180\n750,6,-3,270\n"
    p = read_pulse(_write(tmp_path, "# units: t=ms ax=g az=g theta=deg\n" + rows))
    assert p.t[1] == 0.25 and p.ax[1] == 2 * 9.80665 and p.az[1] == -9.80665
    assert p.theta[1] == pytest.approx(math.pi / 2, rel=1e-15)
    q = read_pulse(_write(tmp_path, "# units: t=s ax=m/s2 az=m/s2 theta=rad\n" + rows))
    assert q.t[1] == 250.0 and q.ax[1] == 2.0 and q.az[1] == -1.0 and q.theta[1] == 90.0
    assert len(q) == 4 and q.source.endswith("p.csv")


def test_the_formats_gravity_is_the_units_modules():
    from mjjoint_reference.formats.pulse import STANDARD_GRAVITY

    assert STANDARD_GRAVITY == G0


def test_the_engine_and_the_reference_select_the_same_rows_for_a_duration():
    """Before, the engine took t <= duration + 1e-12 and the reference at least two rows with a relative 1e-12."""
    from mjjoint.impact.pulse import output_rows
    from mjjoint_reference.head_neck.base_motion import rows_until

    t = np.arange(0.0, 0.0101, 0.0005)
    for duration in (None, 0.0, 1e-4, 0.0005, 0.0005 * (1 + 5e-13), 0.0005 * (1 + 1e-9), 0.003, 0.00999999999, 0.01,
                     1.0):
        rows = output_rows(t, duration)
        np.testing.assert_array_equal(rows, t[:rows_until(t, duration)])
        assert duration is None or rows[-1] <= duration * (1 + 1e-12)
    assert output_rows(t, 0.0005).size == 2 and output_rows(t, 0.0).size == 1
