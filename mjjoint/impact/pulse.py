"""The T1 pulse of an impact run: the file ``eddy-pulse/1`` read by the shared format, and the base motion.

A pulse CSV prescribes T1's sagittal motion (docs/CHAIN.md §8; the format and its reader:
:mod:`mjjoint_reference.formats.pulse`, shared by rule, DESIGN.md §2a). In MuJoCo's axes (X anterior, Z superior, +Y the
flexion axis) the base moves with acceleration (ax, −az) and turns by theta; the accelerations are linear between
rows, theta a cubic spline through the rows (its second derivative is the prescribed angular acceleration). The
motion is physics, written here apart from the reference's (:mod:`mjjoint_reference.head_neck.base_motion`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from mjjoint.errors import from_reference
from mjjoint_reference import InputError as ReferenceInputError
from mjjoint_reference.formats.pulse import MIN_ROWS, STANDARD_GRAVITY, UNITS, Pulse
from mjjoint_reference.formats.pulse import read_pulse as read_pulse_file

__all__ = ["MIN_ROWS", "PLAUSIBLE_DURATION_S", "PLAUSIBLE_PEAK_G", "UNITS", "BaseMotion", "Pulse", "implausible_peak",
           "implausible_pulse", "output_rows", "read_pulse"]


def read_pulse(path: str | Path) -> Pulse:
    """Read a pulse CSV in SI (:func:`mjjoint_reference.formats.pulse.read_pulse`).

    Raises
    ------
    InputError
        mjjoint's, naming the file and the field as the format's reader does.
    """
    try:
        return read_pulse_file(path)
    except ReferenceInputError as exc:
        raise from_reference(exc) from None


PLAUSIBLE_PEAK_G = (5.0, 200.0)
"""The peak T1 acceleration [g] of a crash pulse, roughly: frontal sled and vehicle pulses reach some g to some tens
of g at T1 (the NBDL 15 g volunteers' mean T1 pulse peaks at 29.2 g), head impacts a few hundred. A peak outside
this range is as likely a units line that does not match the numbers (that NBDL pulse labelled m/s2 peaks at
29.2 m/s2 = 2.97 g; a pulse in m/s2 labelled g at hundreds of g) as an intended run (a low-speed sub-injury test
may peak at 2-4 g): it is noticed (:func:`implausible_peak`), not refused."""


PLAUSIBLE_DURATION_S = 5.0
"""The longest plausible crash pulse [s]: sled and vehicle pulses last some hundred milliseconds (the NBDL pulse
0.3 s), a rollover a few seconds. A longer pulse is as likely a time column in ms labelled s (the NBDL pulse so
labelled lasts 299 s, a run of about half an hour) and is noticed (:func:`implausible_pulse`), not refused."""


def implausible_pulse(pulse: Pulse) -> list[str]:
    """The notices on a pulse read from a file: an implausible peak (:func:`implausible_peak`) and a duration over
    :data:`PLAUSIBLE_DURATION_S` in the units its file states."""
    notices = [n for n in (implausible_peak(pulse),) if n is not None]
    end = float(pulse.t[-1])
    if pulse.units is not None and end > PLAUSIBLE_DURATION_S:
        unit = pulse.units["t"]
        hint = "; if its times are in ms, state 't=ms' in its units line" if unit == "s" else ""
        notices.append(f"{pulse.source}: the pulse lasts {end / UNITS['t'][unit]:.4g} {unit} ({end:.4g} s), "
                       f"implausibly long for a crash pulse (over {PLAUSIBLE_DURATION_S:g} s){hint}")
    return notices


def implausible_peak(pulse: Pulse) -> str | None:
    """A notice where the pulse's peak acceleration is implausible for a crash pulse in the units its file states
    (:data:`PLAUSIBLE_PEAK_G`): the peak in the file's own units and in g, and what the units line may mean; None
    where it is plausible, the pulse is still, or it was not read from a file."""
    if pulse.units is None:
        return None
    column = "ax" if np.max(np.abs(pulse.ax)) >= np.max(np.abs(pulse.az)) else "az"
    peak = float(np.max(np.abs(getattr(pulse, column))))
    low, high = PLAUSIBLE_PEAK_G
    peak_g = peak / STANDARD_GRAVITY
    if peak == 0.0 or low <= peak_g <= high:
        return None
    unit = pulse.units[column]
    stated = peak / UNITS[column][unit]
    other = "g" if unit == "m/s2" else "m/s2"
    return (f"{pulse.source}: the pulse's peak acceleration is {stated:.4g} {unit} ({column}; {peak_g:.3g} g), "
            f"implausibly {'low' if peak_g < low else 'high'} for a crash pulse ({low:g} ... {high:g} g); if its "
            f"numbers are in {other}, state '{column}={other}' in its units line")


def output_rows(t: np.ndarray, duration: float | None) -> np.ndarray:
    """The pulse times ``t`` [s] a run of ``duration`` [s] records: every row at or before it (a relative 1e-12
    over it counts as at it: a duration typed as a row's time), all of them when ``duration`` is None. The
    reference selects the same rows (:func:`mjjoint_reference.head_neck.head_neck.solve_head_neck`)."""
    if duration is None:
        return t.copy()
    return t[:max(1, int(np.searchsorted(t, duration * (1 + 1e-12), side="right")))]


class BaseMotion:
    """The prescribed motion of T1 from a pulse: accelerations in MuJoCo axes (X, Z, about Y) at any time.

    After the pulse's last row the accelerations are held at their last values.
    """

    def __init__(self, pulse: Pulse):
        self.pulse = pulse
        self._spline = CubicSpline(pulse.t, pulse.theta, bc_type="not-a-knot")

    @property
    def duration(self) -> float:
        return float(self.pulse.t[-1])

    def acceleration(self, t: float) -> np.ndarray:
        """(a_X, a_Z, α_Y) [m/s², rad/s²] at time ``t``: MuJoCo X anterior, Z superior, Y the flexion axis."""
        p = self.pulse
        tc = min(max(t, 0.0), float(p.t[-1]))
        return np.array([np.interp(tc, p.t, p.ax), -np.interp(tc, p.t, p.az), float(self._spline(tc, 2))])

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        """The rows as the engine plugin's pulse table holds them: times [s] (m,) and (a_X, a_Z, c2, c3) (m, 4).

        a_X, a_Z: the rows of :meth:`acceleration`'s linear interpolation; c2, c3: the rotation spline's quadratic
        and cubic coefficients on the interval that starts at the row (0 on the last row), from which the plugin
        evaluates α_Y = 2 c2 + 6 c3 (t − t_row) with scipy's arithmetic.
        """
        p = self.pulse
        coefficients = np.zeros((len(p.t), 2))
        coefficients[:-1] = self._spline.c[[1, 0]].T
        return p.t.copy(), np.column_stack([p.ax, -p.az, coefficients])

    def initial_velocity(self) -> np.ndarray:
        """(v_X, v_Z, ω_Y) at t = 0: zero translation (the frame moves with the sled), the spline's rate."""
        return np.array([0.0, 0.0, float(self._spline(0.0, 1))])

    def rotation(self, t: np.ndarray) -> np.ndarray:
        """T1's prescribed angle [rad] (the spline) at times ``t``."""
        return self._spline(np.clip(t, 0.0, self.duration))
