"""Numbers printed in Eddy (1977) that the project compares against."""

from __future__ import annotations

from dataclasses import dataclass

from mjjoint import units

#: Section 5.1 static loads on C7: F(1,3) = 0, F(2,3) = −12 lb (head and neck), M3 = 8 in·lb; the
#: state every shipped scene's home keyframe is in equilibrium with. The one definition of them.
SECTION_5_1_LOADS_LB_IN = (0.0, -12.0, 8.0)


def section_5_1_loads(system: str = units.SI) -> tuple[float, float, float]:
    """The section 5.1 loads (F13, F23, M3) in the unit system ``system`` (SI by default).

    Examples
    --------
    >>> [round(v, 4) for v in section_5_1_loads()]
    [0.0, -53.3787, 0.9039]
    """
    row = units.loads([[0.0, *SECTION_5_1_LOADS_LB_IN]], units.US, system)[0, 1:]
    return tuple(float(v) for v in row)


@dataclass(frozen=True)
class InitialTable:
    """Tables 5.1 and 5.2: the calculated section 5.1 values (lb, in·lb)."""

    table: str
    alpha_deg: float
    F3: float
    F4: float
    F8: float
    M2: float
    note: str = ""


TABLE_5_1 = InitialTable("Table 5.1", -22.0, F3=9.257, F4=11.003, F8=6.843, M2=-13.495)
TABLE_5_2 = InitialTable("Table 5.2", -35.0, F3=7.531, F4=14.44, F8=6.2, M2=13.505,
                         note="the sign of M2 is a misprint: M2 is fixed by global equilibrium "
                              "(MODEL.md §12), so |M2| is compared")
