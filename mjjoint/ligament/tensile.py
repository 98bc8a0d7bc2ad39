"""The ligament tensile test of Chapter III simulated with the tissue law (Fig. 3.1, Fig. 4.1).

Each test drove the specimen through a triangular deflection pulse (Fig. 3.1): from the
pre-stressed state (``x = 0``, load = the Appendix C pre-stress) to the peak extension
``Δe`` in the time ``Δt`` and back in another ``Δt``, at the rate ``r = Δe/Δt``
(0.5 or 1 in/s for the Table 4.1 tests). "The top of the triangular pulse tended to be
rounded off" (§3.5), which rounds the corners of the response (Fig. 4.1, dotted). The
option ``rounding = ρ`` replaces the apex on ``|t − Δt| < τ``, ``τ = ρ Δt``, by the
parabola that joins both ramps with a continuous slope::

    x(t) = r t                                    0 ≤ t ≤ Δt − τ
    x(t) = Δe − r τ/2 − r (t − Δt)² / (2 τ)       |t − Δt| < τ
    x(t) = r (2 Δt − t)                           Δt + τ ≤ t ≤ 2 Δt

so the peak is lowered by ``r τ / 2`` and the velocity falls linearly from ``r`` to
``−r`` across the apex. At a sharp apex (``ρ = 0``) the velocity is undefined; the
sample there takes the symmetric value 0 (the vertical jump of Fig. 4.1).

The load is Eq 2.1 evaluated by :class:`mjjoint.law.tissue.TissueLaw` (never written
again here). The test parameters (Δe, Δt, pre-stress, initial set) of every test of
Appendix C are package data, ``mjjoint/data/appendix_c.csv``; the ligament of each
test comes from its specimen (Table 3.1). Transcription choices (ditto marks, OCR
slips) are in that file's ``note`` column and in :data:`mjjoint.law.constants.OCR_DOUBTS`.

Examples
--------
>>> from mjjoint.law.tissue import TissueLaw
>>> from mjjoint.law.constants import TABLE_4_1
>>> rec = simulate(TissueLaw(TABLE_4_1[175].constants, form="x_xdot"), pulse_of(175), samples=101)
>>> round(float(rec.x.max()), 6), round(float(rec.F[0]), 2)
(0.05, 7.2)
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mjjoint.errors import InputError
from mjjoint.law.tissue import TissueLaw
from mjjoint.ligament.records import Record
from mjjoint.resources import data_path

__all__ = ["APPENDIX_C", "AppendixCTest", "Pulse", "add_noise", "appendix_c", "pulse_of", "series", "simulate"]

FloatArray = NDArray[np.float64]

APPENDIX_C = "appendix_c.csv"
"""Package data file of the Appendix C test table."""


@dataclass(frozen=True)
class AppendixCTest:
    """One row of Appendix C (lb, in, s).

    Attributes
    ----------
    test : int
        Test number; its leading digits name the specimen.
    specimen : str
        Specimen (Table 3.1), e.g. ``"17X"``.
    ligament : str
        ``"ALL"`` or ``"PLL"`` (Table 3.1).
    peak_extension : float
        ``Δe`` [in] (Fig. 3.1).
    rise_time : float
        ``Δt`` [s] (printed in ms).
    prestress : float
        Load at the start of the test [lb].
    initial_set : float
        Specimen gauge length at the start: the fixture lips (0.14 in) plus the gap
        between the fixture halves [in].
    note : str
        Transcription note (ditto marks, OCR readings).
    """

    __test__ = False  # not a pytest test class

    test: int
    specimen: str
    ligament: str
    peak_extension: float
    rise_time: float
    prestress: float
    initial_set: float
    note: str

    @property
    def rate(self) -> float:
        """Loading rate ``Δe/Δt`` [in/s]."""
        return self.peak_extension / self.rise_time


@cache
def appendix_c() -> dict[int, AppendixCTest]:
    """Every test of Appendix C, by test number (read once from the package data)."""
    out = {}
    with data_path(APPENDIX_C).open(newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            n = int(row["test"])
            out[n] = AppendixCTest(n, row["specimen"], row["ligament"], float(row["e_in"]),
                                   float(row["t_ms"]) * 1e-3, float(row["prestress_lb"]),
                                   float(row["initial_set_in"]), row["note"])
    return out


def series(specimen: str) -> list[AppendixCTest]:
    """The tests of one specimen (e.g. ``"17X"``), in test order.

    Raises
    ------
    InputError
        If Appendix C has no test of that specimen.
    """
    tests = [t for t in appendix_c().values() if t.specimen == specimen.upper()]
    if not tests:
        known = sorted({t.specimen for t in appendix_c().values()})
        raise InputError("specimen", f"one of {known}", specimen)
    return tests


@dataclass(frozen=True)
class Pulse:
    """Triangular deflection pulse of Fig. 3.1, optionally with a rounded apex.

    Parameters
    ----------
    peak : float
        ``Δe`` (> 0), in the record's length unit.
    rise_time : float
        ``Δt`` (> 0) [s].
    rounding : float
        ``ρ = τ/Δt`` in [0, 1): half-width of the rounded apex as a fraction of ``Δt``.
    """

    peak: float
    rise_time: float
    rounding: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.peak) and self.peak > 0.0):
            raise InputError("peak", "a positive extension", self.peak)
        if not (np.isfinite(self.rise_time) and self.rise_time > 0.0):
            raise InputError("rise_time", "a positive time", self.rise_time)
        if not (0.0 <= self.rounding < 1.0):
            raise InputError("rounding", "a fraction of the rise time in [0, 1)", self.rounding)

    @property
    def rate(self) -> float:
        """``r = Δe/Δt``."""
        return self.peak / self.rise_time

    @property
    def duration(self) -> float:
        """``2 Δt``."""
        return 2.0 * self.rise_time

    def times(self, samples: int) -> FloatArray:
        """``samples`` equally spaced times over ``[0, 2 Δt]``."""
        if samples < 3:
            raise InputError("samples", "at least 3", samples)
        return np.linspace(0.0, self.duration, samples)

    def deflection(self, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Deflection and its velocity at times ``t`` (see the module docstring).

        Returns
        -------
        x, v : ndarray
            Same shape as ``t``; outside ``[0, 2 Δt]`` the specimen rests at ``x = 0``.
        """
        t = np.asarray(t, dtype=float)
        r, dt, tau = self.rate, self.rise_time, self.rounding * self.rise_time
        s = t - dt
        x = r * (dt - np.abs(s))
        v = -r * np.sign(s)
        if tau > 0.0:
            apex = np.abs(s) < tau
            x = np.where(apex, self.peak - r * tau / 2.0 - r * s * s / (2.0 * tau), x)
            v = np.where(apex, -r * s / tau, v)
        outside = (t < 0.0) | (t > self.duration)
        return np.where(outside, 0.0, x), np.where(outside, 0.0, v)


def pulse_of(test: int, rounding: float = 0.0) -> Pulse:
    """The pulse of an Appendix C test (inches, seconds).

    Raises
    ------
    InputError
        If Appendix C has no such test.
    """
    table = appendix_c()
    if test not in table:
        raise InputError("test", "an Appendix C test number", test)
    row = table[test]
    return Pulse(row.peak_extension, row.rise_time, rounding)


def simulate(law: TissueLaw, pulse: Pulse, *, samples: int = 401, noise: float = 0.0,
             seed: int | None = 0, test: str | int = "1") -> Record:
    """The record of a test: the pulse's deflection and the Eq 2.1 load (Fig. 4.1).

    Parameters
    ----------
    law : TissueLaw
        The specimen's law, in the pulse's units.
    pulse : Pulse
        Deflection history.
    samples : int
        Equally spaced samples over ``[0, 2 Δt]``.
    noise : float
        Standard deviation of white Gaussian load noise, as a fraction of the peak load
        ``max |F|`` (0.01 = 1 %).
    seed : int, optional
        Seed of the noise generator (``numpy.random.default_rng``).
    test : str or int
        Test id of the record.

    Returns
    -------
    Record
        With the exact velocity in ``xdot``.
    """
    t = pulse.times(samples)
    x, v = pulse.deflection(t)
    return add_noise(Record(str(test), t, x, np.asarray(law.force(x, v), dtype=float), v), noise, seed)


def add_noise(record: Record, noise: float, seed: int | None = 0) -> Record:
    """The record with white Gaussian load noise of ``noise × max |F|`` standard deviation.

    Homoscedastic, as the least-squares statistics of :mod:`mjjoint.ligament.fit` assume.
    """
    if not (np.isfinite(noise) and noise >= 0.0):
        raise InputError("noise", "a non-negative fraction of the peak load", noise)
    if noise == 0.0:
        return record
    f = record.F + noise * float(np.max(np.abs(record.F))) * \
        np.random.default_rng(seed).standard_normal(record.F.shape)
    return Record(record.test, record.t, record.x, f, record.xdot)
