"""The paper's tissue constants as data: Tables 4.1 and 4.2 and the §5.1 rules.

All numbers are in the paper's lb–in–s system; every accessor takes ``units`` and
converts through :mod:`mjjoint.units`.

* **Table 4.1** (Eq 2.1 fits to single ligament tests): tests 184 and 185 (A.L.L.,
  specimen 18X) and 173 and 175 (P.L.L., specimen 17X), one per ligament and
  loading rate, and the printed averages of A2..A5 (A1 averages are not printed).
* **Table 4.2** (lumbar disc, fitted to Markolf & Morris 1974): A1..A4; no A5.
* **§5.1 rules** (MODEL.md §10, E12, E13):

  - A.L.L. (F5), P.L.L. (F6): the printed averages, with A1 = the mean of the two
    tests (2.44 and 7.57);
  - posterior arch (F7) = 2 × P.L.L., all five constants;
  - disc halves (F3, F4) = Table 4.2 × 0.38 (cervical/lumbar area ratio) ÷ 2 (two
    point loads); A5 = the P.L.L. value (262), not scaled (E13; ``scale_disc_a5``
    gives the alternative 49.78).

OCR doubts resolved (see :data:`OCR_DOUBTS`):

1. Table 4.1, P.L.L. test 175, A4 reads −200416.12, but the printed average
   −209831 is the truncated mean only if it read −200016.12; with −200416.12 the
   mean is −210031.1. Similarly the P.L.L. A5 mean of the tests is 263.05, printed
   262. The per-test values are kept as the OCR shows them, and the printed
   averages are used for the model, because the text says they were (E12).
2. All other printed averages are the means of the two tests truncated to
   integers (A.L.L.: 489.71, 18218.735, −24731.045, 239.725; P.L.L.: 1181.49,
   25909.295), which confirms the OCR of those per-test entries.
3. Chapter III's "yielding occurred at extensions between 0.50 and 0.70 in" and
   "initial extension was 0.50 in ... 0.30 in" are decimal slips for 0.05–0.07,
   0.05 and 0.03 in: Appendix C lists e = 0.05 in for tests 151–154 (specimen 15X)
   and 0.03 in for the next tests. Appendix C test 165 "0.50 in" at 50 ms is read
   as 0.05 in likewise (not used here).

Tested ranges (:func:`tested_range`, MODEL.md §5c): the ligament fits come from
triangular pulses with peak extension e = 0.03–0.05 in at e/t = 0.5–1 in/s
(Appendix C: 173 = 0.03 in/60 ms, 175 = 0.05 in/50 ms, 184 = 0.05 in/50 ms,
185 = 0.05 in/100 ms), so ``0 ≤ x ≤ 0.05 in``, ``|v| ≤ 1 in/s``. The paper states
no deflection range for the disc data (Markolf & Morris 1974, Chapter IV) and no
velocity data at all (A5 borrowed from the P.L.L.): this project takes the disc
law's rising branch, 0.000733 … 0.2569 in, as its range (``stated=False``).
The area scaling multiplies forces only, so this range is the same for the
lumbar Table 4.2 law and the scaled cervical one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from mjjoint import units as _units
from mjjoint.errors import InputError
from mjjoint.law.tissue import TestedRange, TissueLaw, rising_branch

__all__ = [
    "DISC_AREA_RATIO",
    "DISC_LOAD_COUNT",
    "ELEMENT_GROUPS",
    "LIGAMENTS",
    "OCR_DOUBTS",
    "TABLE_4_1",
    "TABLE_4_1_AVERAGES",
    "TABLE_4_2",
    "LigamentTest",
    "PaperConstants",
    "disc_constants",
    "ligament_constants",
    "paper_constants",
    "per_test_constant_sets",
    "tested_range",
]

Constants = tuple[float, float, float, float, float]


@dataclass(frozen=True)
class LigamentTest:
    """One Table 4.1 row with its Appendix C test parameters (lb, in, s).

    Attributes
    ----------
    test : int
        Test number.
    ligament : {"ALL", "PLL"}
        Anterior or posterior longitudinal ligament.
    specimen : str
        Specimen (Table 3.1), from the test number's leading digits.
    constants : tuple of 5 floats
        A1..A5 as printed (A5 in lb·s/in², the x·ẋ reading).
    peak_extension : float
        Appendix C ``e`` [in].
    rise_time : float
        Appendix C ``t`` [s].
    prestress : float
        Appendix C pre-stress [lb].
    """

    test: int
    ligament: str
    specimen: str
    constants: Constants
    peak_extension: float
    rise_time: float
    prestress: float

    @property
    def rate(self) -> float:
        """Loading rate ``e / t`` [in/s]."""
        return self.peak_extension / self.rise_time


TABLE_4_1: Mapping[int, LigamentTest] = {
    184: LigamentTest(184, "ALL", "18X (C6-C7 A.L.L.)",
                      (2.37, 541.91, 17791.86, -22947.06, 176.01), 0.05, 0.050, 3.5),
    185: LigamentTest(185, "ALL", "18X (C6-C7 A.L.L.)",
                      (2.51, 437.51, 18645.61, -26515.03, 303.44), 0.05, 0.100, 2.8),
    173: LigamentTest(173, "PLL", "17X (C7-T1 P.L.L.)",
                      (7.94, 1209.3, 30350.37, -219646.08, 190.76), 0.03, 0.060, 9.6),
    175: LigamentTest(175, "PLL", "17X (C7-T1 P.L.L.)",
                      (7.20, 1153.68, 21468.22, -200416.12, 335.34), 0.05, 0.050, 10.6),
}
"""Table 4.1 per test (OCR values; see :data:`OCR_DOUBTS`)."""

TABLE_4_1_AVERAGES: Mapping[str, tuple[float | None, float, float, float, float]] = {
    "ALL": (None, 489.0, 18218.0, -24731.0, 239.0),
    "PLL": (None, 1181.0, 25909.0, -209831.0, 262.0),
}
"""Table 4.1 printed averages; A1 is not printed (``None``)."""

_A1_MEAN = {"ALL": 2.44, "PLL": 7.57}  # means of (2.37, 2.51) and (7.94, 7.20), MODEL.md §10

TABLE_4_2: tuple[float, float, float, float] = (7.52, -434.23, 296913.79, -768274.25)
"""Table 4.2 (lumbar disc) A1..A4; the paper gives no A5."""

DISC_AREA_RATIO = 0.38
"""Cervical / lower-thoracic-and-lumbar disc area ratio (§5.1, Yamada & Evans 1970)."""
DISC_LOAD_COUNT = 2
"""The disc is represented by two point loads (F3, F4) (§5.1)."""

LIGAMENTS: tuple[str, str] = ("ALL", "PLL")
ELEMENT_GROUPS: tuple[str, ...] = ("disc", "ALL", "PLL", "arch")
"""Element groups: disc (F3, F4), A.L.L. (F5), P.L.L. (F6), posterior arch (F7)."""

OCR_DOUBTS: tuple[str, ...] = (
    "Table 4.1 P.L.L. test 175 A4 reads -200416.12; the printed average -209831 implies "
    "-200016.12 (mean -209831.1 vs -210031.1). Kept as read; the printed average is used (E12).",
    "Table 4.1 P.L.L. A5 mean of the tests is 263.05, printed average 262. The printed "
    "average is used (E12).",
    "Table 4.1 A1 averages are not printed; the means 2.44 (A.L.L.) and 7.57 (P.L.L.) are used.",
    "Chapter III 'yielding ... between 0.50 and 0.70 in' read as 0.05-0.07 in (Appendix C "
    "extensions are 0.03-0.10 in; '0.50/0.30 in' for specimen 15X match e = 0.05/0.03 in).",
)


def _check_group(group: str) -> str:
    if group not in ELEMENT_GROUPS:
        raise InputError("group", f"one of {ELEMENT_GROUPS}", group)
    return group


def _convert(c: Constants, units: str, form: str) -> Constants:
    return _units.law_constants(c, form=form, from_units=_units.US, to_units=units)


def ligament_constants(ligament: str, source: int | str = "average", *, units: str = _units.US,
                       form: str = "x_xdot") -> Constants:
    """A1..A5 of a longitudinal ligament.

    Parameters
    ----------
    ligament : {"ALL", "PLL"}
        Anterior or posterior longitudinal ligament.
    source : {"average", "mean"} or int
        ``"average"``: the printed Table 4.1 averages with A1 = the mean of the two
        tests (the model's constants, MODEL.md §10); ``"mean"``: the exact means of
        the two tests (diagnostic, E12); a test number (184, 185 for A.L.L.; 173,
        175 for P.L.L.): that test's fit.
    units : str
        ``"lb-in-s"`` or ``"N-m-s"``.
    form : str
        Velocity form, fixing the dimension of A5 in the conversion (the fits used
        the x·ẋ reading).

    Returns
    -------
    tuple of 5 floats
    """
    if ligament not in LIGAMENTS:
        raise InputError("ligament", f"one of {LIGAMENTS}", ligament)
    tests = [t for t in TABLE_4_1.values() if t.ligament == ligament]
    if source == "average":
        avg = TABLE_4_1_AVERAGES[ligament]
        c: Constants = (_A1_MEAN[ligament], avg[1], avg[2], avg[3], avg[4])
    elif source == "mean":
        c = tuple(0.5 * (tests[0].constants[k] + tests[1].constants[k])  # type: ignore[assignment]
                  for k in range(5))
    elif isinstance(source, int) and not isinstance(source, bool) and source in TABLE_4_1 \
            and TABLE_4_1[source].ligament == ligament:
        c = TABLE_4_1[source].constants
    else:
        allowed = ["average", "mean", *[t.test for t in tests]]
        raise InputError("source", f"one of {allowed}", source)
    return _convert(c, units, form)


def disc_constants(*, a5: float | None = None, scale_a5: bool = False, units: str = _units.US,
                   form: str = "x_xdot") -> Constants:
    """A1..A5 of one disc half (F3 or F4), §5.1.

    A1..A4 = Table 4.2 × 0.38 / 2. A5 = ``a5`` (default: the P.L.L. average, 262
    lb·s/in²), multiplied by 0.38 / 2 too only if ``scale_a5`` (E13).

    Returns
    -------
    tuple of 5 floats
    """
    s = DISC_AREA_RATIO / DISC_LOAD_COUNT
    a5_val = ligament_constants("PLL")[4] if a5 is None else float(a5)
    if not math.isfinite(a5_val):
        raise InputError("a5", "a finite number", a5)
    c: Constants = (TABLE_4_2[0] * s, TABLE_4_2[1] * s, TABLE_4_2[2] * s, TABLE_4_2[3] * s,
                    a5_val * s if scale_a5 else a5_val)
    return _convert(c, units, form)


@dataclass(frozen=True)
class PaperConstants:
    """One complete set of element constants (§5.1), in ``units``.

    Attributes
    ----------
    disc, ALL, PLL, arch : tuple of 5 floats
        Disc half (F3 and F4), A.L.L. (F5), P.L.L. (F6), posterior arch (F7).
    units : str
    form : str
        Velocity form the A5 values are dimensioned for.
    source : str
        Which Table 4.1 rows were used.
    """

    disc: Constants
    ALL: Constants
    PLL: Constants
    arch: Constants
    units: str
    form: str
    source: str

    def by_element_id(self) -> dict[int, Constants]:
        """Constants keyed by the paper's element ids 3..7."""
        return {3: self.disc, 4: self.disc, 5: self.ALL, 6: self.PLL, 7: self.arch}

    def laws(self, *, form: str | None = None, slack: bool = False) -> dict[int, TissueLaw]:
        """:class:`~mjjoint.law.tissue.TissueLaw` per element id 3..7."""
        f = self.form if form is None else form
        kinds = {3: "compression", 4: "compression", 5: "tension", 6: "tension", 7: "tension"}
        return {j: TissueLaw(c, kind=kinds[j], form=f, slack=slack, units=self.units,  # type: ignore[arg-type]
                             name=f"element {j}")
                for j, c in self.by_element_id().items()}


def paper_constants(*, all_source: int | str = "average", pll_source: int | str = "average",
                    scale_disc_a5: bool = False, units: str = _units.US,
                    form: str = "x_xdot") -> PaperConstants:
    """The §5.1 constant set built from chosen Table 4.1 rows.

    Parameters
    ----------
    all_source, pll_source : {"average", "mean"} or int
        See :func:`ligament_constants`. The default gives the model's constants
        (MODEL.md §10; ``mjjoint/data/c7t1_paper.json``).
    scale_disc_a5 : bool
        Scale the disc's A5 by 0.38/2 too (E13's alternative).
    units, form : str
        Output unit system, and the velocity form that fixes A5's dimension.

    Returns
    -------
    PaperConstants
        F7 = 2 × the P.L.L. set (all five); the disc takes the P.L.L. set's A5.
    """
    all_c = ligament_constants("ALL", all_source)
    pll_c = ligament_constants("PLL", pll_source)
    arch_c: Constants = tuple(2.0 * c for c in pll_c)  # type: ignore[assignment]
    disc_c = disc_constants(a5=pll_c[4], scale_a5=scale_disc_a5)
    return PaperConstants(
        disc=_convert(disc_c, units, form), ALL=_convert(all_c, units, form),
        PLL=_convert(pll_c, units, form), arch=_convert(arch_c, units, form),
        units=_units.check_units(units), form=form, source=f"A.L.L. {all_source}, P.L.L. {pll_source}")


def per_test_constant_sets(*, units: str = _units.US, form: str = "x_xdot") -> list[PaperConstants]:
    """The four §5.1 sets built from single tests: (184 | 185) × (173 | 175)."""
    return [paper_constants(all_source=a, pll_source=p, units=units, form=form)
            for a in (184, 185) for p in (173, 175)]


def tested_range(group: str, units: str = _units.US) -> TestedRange:
    """Range of deflection and rate the constants of ``group`` were fitted on (MODEL.md §5c).

    Parameters
    ----------
    group : {"disc", "ALL", "PLL", "arch"}
    units : str

    Returns
    -------
    TestedRange
        Ligaments: ``0 ≤ x ≤ 0.05 in``, ``|v| ≤ 1 in/s`` (Appendix C); the arch
        (F7 = 2 × P.L.L., never tested itself) inherits the P.L.L. range with
        ``stated=False``. Disc: the rising branch of its law, no velocity limit,
        ``stated=False`` (the paper gives no range; see the module docstring).
    """
    _check_group(group)
    if group in LIGAMENTS:
        tests = [t for t in TABLE_4_1.values() if t.ligament == group]
        rng = TestedRange(0.0, max(t.peak_extension for t in tests), max(t.rate for t in tests),
                          _units.US, True,
                          "Appendix C, tests " + ", ".join(str(t.test) for t in tests))
    elif group == "arch":
        p = tested_range("PLL")
        rng = TestedRange(p.x_lo, p.x_hi, p.v_max, _units.US, False,
                          "F7 = 2 x P.L.L. (never tested); P.L.L. range, Appendix C tests 173, 175")
    else:
        br = rising_branch(disc_constants())
        rng = TestedRange(br.lo, br.hi, math.inf, _units.US, False,
                          "not stated (Markolf & Morris 1974 data, Table 4.2); rising branch of the "
                          "scaled law; disc velocity dependence untested (A5 borrowed from P.L.L.)")
    return rng.to_units(units)
