"""Least-squares fit of the Eq 2.1 constants to ligament test records (Chapter IV, Table 4.1).

Eq 2.1 is linear in its constants, ``P = X(x, ẋ) · A`` with the design row

    X = [1, x, x², x³, c₁(x) ẋ],        c₁ = max(x, 0) (``dissipative``, the default),
                                           x (``x_xdot``, the paper's reading, E1), 1 (``xdot``),

so the fit is a linear least-squares problem, solved per test and pooled over all tests
(the paper fitted each test, Table 4.1, and averaged; a pooled fit is the least-squares
alternative to averaging). The rows are built from :mod:`mjjoint.law.tissue` itself (the
law evaluated with unit constants), not from a third copy of the law.

**Velocity.** A record's ``xdot`` column is used when present. Otherwise ``ẋ`` is
estimated from ``x(t)`` by a local least-squares quadratic over a window of ``w``
samples (Savitzky–Golay, polynomial order 2; equal to ``scipy.signal.savgol_filter``
with ``deriv=1, mode="interp"`` on equally spaced times, and valid for unequal ones).
Why this smoother: the test pulse (Fig. 3.1) is piecewise linear, and its rounded apex
is close to a parabola, so a local quadratic reproduces the velocity exactly except
within half a window of the pulse's corners; its noise gain on the derivative falls as
``w^(-3/2)``. The window trades the corner smear against deflection noise; it is chosen
per test as the one (5, 7, ... samples) that minimises the load residual of the fit —
too small a window passes deflection noise into ``x ẋ``, too large a one smears the
corners, and both raise the residual.

**Statistics** (per fit): residual RMS, R², and the standard errors of the constants
from the design matrix, ``cov A = s² (XᵀX)⁻¹`` with ``s² = SSR/(n − 5)``, computed from
the SVD of the column-scaled design. The scaled design's rank and condition number
decide identifiability: below full rank, or above :data:`CONDITION_LIMIT`, an
:class:`IdentifiabilityWarning` names the constants in the near-null space — e.g. a
loading ramp with no unloading, where ``x·ẋ = r x`` never changes sign and A5 cannot be
told from A2; a full loop at one rate does identify A5.

**Form.** The default is the project's ``dissipative`` form (:data:`DEFAULT_FIT_FORM`),
the one every other command and the engine use by default. On tensile-test records,
whose deflection never goes below the pre-stressed state (``x ≥ 0``), ``max(x, 0) ẋ =
x ẋ``: the design, and so the fitted constants, equal those of the paper's ``x_xdot``
form exactly, and the constants mean the same in either form. Only records with
``x < 0`` (slack) tell the two apart.

**Ligaments.** A test id that is an Appendix C test number names its ligament
(Table 3.1, :func:`ligament_of`). Pooling tests of different ligaments mixes two
tissues: :func:`fit_records` warns (:class:`MixedLigamentWarning`), and
:meth:`FitReport.yield_ligaments` then applies no Table 3.3 yield load to the pooled fit.

**Within a corridor** (``within=``, :class:`ForceBounds`). Least squares minimises the misfit on
average; where the data are a band of specimens (a corridor), the least-squares cubic can leave the
band where the band is narrow (the posterior arch's, docs/VALIDATION.md §5). With ``within`` the
pooled fit is least squares **subject to** ``low + m ≤ P(x_k, 0) ≤ high − m`` at the bounds'
deflections ``x_k`` (``m`` = :attr:`ForceBounds.margin` × (high − low), so that rounding the constants
cannot step outside): a convex quadratic programme in A1..A5 (the design is linear), solved by SLSQP
in the column-scaled variables from the least-squares solution. Where no bound is active the result is
the least-squares fit itself; :attr:`LawFit.active_bounds` counts the bounds the solution rests on. The
standard errors are still those of the unconstrained design (they ignore the constraints). Only the
static law ``P(x, 0)`` is bounded, without the slack rule. No law within the bounds: :class:`InputError`.

**Validity.** Each fit reports its rising branch (MODEL.md §5c), the data range it was
fitted on (:class:`~mjjoint.law.tissue.TestedRange`), and, for the ligaments, where the
fitted static curve reaches Table 3.3's average yield loads (A.L.L. 138 lb, P.L.L. 94.6
lb; Chapter III: yielding began at 0.05–0.07 in extension).

Examples
--------
>>> from mjjoint.law.constants import TABLE_4_1
>>> from mjjoint.ligament.tensile import pulse_of, simulate
>>> from mjjoint.law.tissue import TissueLaw
>>> rec = simulate(TissueLaw(TABLE_4_1[173].constants, form="x_xdot"), pulse_of(173, 0.2))
>>> fit = fit_records([rec]).pooled  # dissipative form: the same on x >= 0
>>> [round(a, 4) for a in fit.constants]
[7.94, 1209.3, 30350.37, -219646.08, 190.76]
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from mjjoint import units as _units
from mjjoint.errors import InputError, MjjointWarning
from mjjoint.law.tissue import (
    DEFAULT_FORM,
    RisingBranch,
    TestedRange,
    TissueLaw,
    check_form,
    elastic,
    rising_branch,
    velocity_coefficient,
)
from mjjoint.ligament.records import MIN_SAMPLES, Record, check_record
from mjjoint.ligament.tensile import appendix_c

__all__ = [
    "BOUNDS_COLUMNS",
    "BOUNDS_MARGIN",
    "CONDITION_LIMIT",
    "DEFAULT_FIT_FORM",
    "YIELD_EXTENSION",
    "YIELD_LOADS",
    "FitReport",
    "ForceBounds",
    "IdentifiabilityWarning",
    "LawFit",
    "MixedLigamentWarning",
    "YieldCheck",
    "design_matrix",
    "estimate_velocity",
    "fit_law",
    "fit_records",
    "ligament_of",
    "read_corridor",
    "read_force_bounds",
    "yield_check",
]

FloatArray = NDArray[np.float64]

DEFAULT_FIT_FORM = DEFAULT_FORM
"""The project's velocity term, A5·max(x, 0)·ẋ (``dissipative``). On test records
(x ≥ 0) it equals the paper's A5·x·ẋ of the Table 4.1 fits (MODEL.md §5, E1), so the
fitted constants are the same in either form."""
CONDITION_LIMIT = 1e8
"""Largest condition number of the column-scaled design accepted as identifying all five
constants: a standard error is at most about ``condition × noise / sqrt(n)`` relative to
its column's scale, so beyond 1e8 even 1e-8 relative noise leaves a constant undetermined."""
YIELD_LOADS: dict[str, float] = {"ALL": 138.0, "PLL": 94.6}
"""Table 3.3 average yield loads [lb]."""
YIELD_EXTENSION: tuple[float, float] = (0.05, 0.07)
"""Extensions at which yielding occurred [in] (Chapter III, "0.50 and 0.70" read as 0.05–0.07)."""
BOUNDS_MARGIN = 0.005
"""Fraction of a corridor's width (high − low) that a ``within`` fit keeps clear of each bound."""
RISING_SLOPE = 1e-3
"""The least slope of a ``rising`` fit (:class:`ForceBounds`), as a fraction of the band's largest force over its span
of deflections: strictly rising at the band's end, so that its rising branch ends past it."""
_WINDOW_MIN = 5
_WINDOW_MAX = 101
WINDOW_TIE = 1e-9
"""Relative difference of two windows' load residuals below which :func:`_velocity` counts them as equal."""
_CONSTANTS = ("A1", "A2", "A3", "A4", "A5")


class IdentifiabilityWarning(MjjointWarning):
    """The data cannot determine some Eq 2.1 constants (rank-deficient or ill-conditioned design)."""


class MixedLigamentWarning(MjjointWarning):
    """Tests of different ligaments (Appendix C, Table 3.1) were pooled into one fit."""


def ligament_of(test: str) -> str | None:
    """The ligament (``"ALL"`` or ``"PLL"``) of a test id that is an Appendix C test number.

    ``None`` for any other id, and for Appendix C tests whose ligament is unknown.
    """
    row = appendix_c().get(int(test)) if test.isdigit() else None
    return row.ligament or None if row is not None else None


# --------------------------------------------------------------------------- velocity

def estimate_velocity(t: FloatArray, x: FloatArray, window: int) -> FloatArray:
    """Deflection velocity by a local least-squares quadratic (Savitzky–Golay, order 2).

    Parameters
    ----------
    t, x : ndarray, shape (n,)
        Strictly increasing times and the deflection.
    window : int
        Odd number of samples per local fit (≥ 5, ≤ n). Near the ends the window is
        shifted inside the record (``savgol_filter``'s ``mode="interp"``).

    Returns
    -------
    ndarray, shape (n,)
        ``dx/dt`` of the local quadratic at each sample.
    """
    n = len(t)
    if window % 2 == 0 or window < _WINDOW_MIN or window > n:
        raise InputError("window", f"an odd number of samples in [{_WINDOW_MIN}, {n}]", window)
    half = window // 2
    start = np.clip(np.arange(n) - half, 0, n - window)
    idx = start[:, None] + np.arange(window)[None, :]  # (n, w)
    span = t[idx[:, -1]] - t[idx[:, 0]]
    s = (t[idx] - t[:, None]) / span[:, None]  # centred, scaled local time
    basis = np.stack([np.ones_like(s), s, s * s], axis=-1)  # (n, w, 3)
    bt = np.swapaxes(basis, 1, 2)
    coef = np.linalg.solve(bt @ basis, bt @ x[idx][..., None])
    return coef[:, 1, 0] / span


# --------------------------------------------------------------------------- design

def design_matrix(x: FloatArray, v: FloatArray, form: str = DEFAULT_FIT_FORM) -> FloatArray:
    """Rows ``[1, x, x², x³, c₁(x) ẋ]`` of Eq 2.1, shape (n, 5), from :mod:`mjjoint.law.tissue`.

    Column k is the law with constants e_k (the k-th unit vector): the law is linear
    in A1..A5, so ``P(x, ẋ) = design_matrix(x, ẋ) @ A`` (without the slack rule).
    """
    eye = np.eye(5)
    xs = np.asarray(x, dtype=float)[:, None]
    p0, _ = elastic(eye, xs)
    c, _ = velocity_coefficient(eye, xs, check_form(form))
    return p0 + c * np.asarray(v, dtype=float)[:, None]


def _column_names(form: str) -> tuple[str, ...]:
    velocity = {"x_xdot": "x·ẋ", "dissipative": "max(x,0)·ẋ", "xdot": "ẋ", "off": "0"}[form]
    return ("1", "x", "x²", "x³", velocity)


# --------------------------------------------------------------------------- fit

@dataclass(frozen=True)
class LawFit:
    """One least-squares fit of Eq 2.1.

    Attributes
    ----------
    label : str
        What was fitted ("pooled" or the test id).
    constants, stderr : tuple of 5 floats
        A1..A5 and their standard errors (``inf`` where not identifiable), in ``units``.
    rms : float
        Residual root mean square (force unit).
    r2 : float
        Coefficient of determination.
    n : int
        Samples.
    rank : int
        Rank of the column-scaled design.
    condition : float
        Its condition number (``inf`` when rank-deficient).
    form, units : str
        Velocity form of the design and unit system.
    tested : TestedRange
        Deflection range and largest ``|ẋ|`` of the data.
    velocity : str
        Where ``ẋ`` came from: ``"xdot column"`` or ``"estimate (window w)"``.
    residuals : ndarray, shape (n,)
        ``F − X A``.
    active_bounds : int
        With ``within`` (:class:`ForceBounds`): how many of its bounds the solution rests on (0: the
        least-squares fit itself, or no bounds given).
    """

    label: str
    constants: tuple[float, ...]
    stderr: tuple[float, ...]
    rms: float
    r2: float
    n: int
    rank: int
    condition: float
    form: str
    units: str
    tested: TestedRange
    velocity: str
    residuals: FloatArray = field(repr=False)
    active_bounds: int = 0

    @property
    def identifiable(self) -> bool:
        """Full rank and condition number within :data:`CONDITION_LIMIT`."""
        return self.rank == 5 and self.condition <= CONDITION_LIMIT

    @property
    def branch(self) -> RisingBranch | None:
        """Rising branch of the fitted static curve (MODEL.md §5c); ``None`` if it rises nowhere."""
        try:
            return rising_branch(self.constants)
        except InputError:
            return None

    @property
    def branch_covers_data(self) -> bool:
        """Whether the fitted data's deflections all lie on the rising branch."""
        br = self.branch
        return br is not None and br.lo <= self.tested.x_lo and self.tested.x_hi <= br.hi

    def law(self) -> TissueLaw:
        """The fitted :class:`~mjjoint.law.tissue.TissueLaw` (raises if it has no rising branch)."""
        return TissueLaw(self.constants, form=self.form, units=self.units, name=f"fit {self.label}")  # type: ignore[arg-type]

    def as_dict(self) -> dict[str, object]:
        """``units``, ``A``, ``stderr``, ``rms``, ``r2`` (the ``mjjoint fit --json`` keys), JSON-safe:
        an infinite standard error or undefined R² is ``None``."""
        def clean(value: float) -> float | None:
            return value if math.isfinite(value) else None

        return {"units": self.units, "A": list(self.constants), "stderr": [clean(s) for s in self.stderr],
                "rms": self.rms, "r2": clean(self.r2)}


def _warn_unidentified(label: str, vt: FloatArray, sv: FloatArray, rank: int, cond: float,
                       form: str) -> None:
    weak = [i for i in range(5) if i >= rank or sv[i] * CONDITION_LIMIT < sv[0]]
    involved = sorted({k for i in weak for k in np.flatnonzero(np.abs(vt[i]) > 0.2)})
    names = ", ".join(_CONSTANTS[k] for k in involved)
    cols = ", ".join(_column_names(form)[k] for k in involved)
    warnings.warn(
        f"{label}: constants {names} are not identifiable from these data (scaled design rank {rank} "
        f"of 5, condition number {cond:.3g} > {CONDITION_LIMIT:.0e}): the design columns {cols} "
        "(from columns 'x' and 'xdot' or the velocity estimate) are (nearly) linearly dependent. "
        "A loading ramp without unloading, where x·ẋ never changes sign, cannot separate A5 from A2: "
        "record a full loading-unloading loop.", IdentifiabilityWarning, stacklevel=3)


@dataclass(frozen=True)
class ForceBounds:
    """Bounds on a fitted law's static force ``P(x, 0)`` at given deflections: a corridor (``within=``).

    Attributes
    ----------
    x, low, high : ndarray, shape (m,)
        Deflections and the force band there, in the data's units (``low ≤ high``, all finite).
    margin : float
        Fraction of ``high − low`` kept clear of each bound, in [0, 0.5) (default :data:`BOUNDS_MARGIN`).
    rising : bool
        Also hold the slope ``dP/dx(x, 0)`` at zero deflection and at the deflections ``x`` at or above
        :data:`RISING_SLOPE` of the band's largest force over its span: the law stays on its rising branch
        (MODEL.md §5c) from zero over the band, its end past the last ``x`` (default False: the force bounds only).
    """

    x: FloatArray
    low: FloatArray
    high: FloatArray
    margin: float = BOUNDS_MARGIN
    rising: bool = False

    def __post_init__(self) -> None:
        x, low, high = (np.asarray(a, dtype=float).ravel() for a in (self.x, self.low, self.high))
        if not (x.size == low.size == high.size) or x.size == 0:
            raise InputError("within", "deflections, low and high bounds of one (non-zero) length",
                             (x.size, low.size, high.size))
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(low)) and np.all(np.isfinite(high))):
            raise InputError("within", "finite deflections and bounds", "a NaN or infinite value")
        if np.any(low > high):
            k = int(np.flatnonzero(low > high)[0])
            raise InputError("within", f"low <= high at every deflection (x = {x[k]:.6g})", (low[k], high[k]))
        if not 0.0 <= self.margin < 0.5:
            raise InputError("within.margin", "a fraction in [0, 0.5)", self.margin)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)

    def band(self) -> tuple[FloatArray, FloatArray]:
        """The bounds with the margin taken off each side."""
        pad = self.margin * (self.high - self.low)
        return self.low + pad, self.high - pad


BOUNDS_COLUMNS = ("x", "low", "high")


def read_force_bounds(path, margin: float = BOUNDS_MARGIN) -> ForceBounds:
    """A corridor CSV (header ``x,low,high``, ``#`` comments) as :class:`ForceBounds`, its numbers as written.

    Raises
    ------
    InputError
        Naming the file and the field: a wrong header, a bad line, ``low > high``, a NaN.
    """
    return read_corridor(path, None, margin)[0]


def read_corridor(path, to_units: str | None, margin: float = BOUNDS_MARGIN
                  ) -> tuple[ForceBounds, _units.Reading | None]:
    """A corridor CSV in ``to_units`` by the units rule (:func:`mjjoint.units.read_in`): a ``# units:`` line
    is converted from, a file without one is read in ``to_units``; ``to_units`` None: as written.

    Returns
    -------
    bounds : ForceBounds
    reading : Reading or None
        How the file was read, with its notice (None when ``to_units`` is None).

    Raises
    ------
    InputError
        As :func:`read_force_bounds`, or for stated units that are not a unit system.
    """
    from mjjoint_reference.formats.io import read_csv_table

    def check_header(header: list[str]) -> None:
        if tuple(header) != BOUNDS_COLUMNS:
            raise InputError("(header)", "the columns x,low,high", ",".join(header), str(path))

    _, data, stated = read_csv_table(str(path), "corridor CSV", check_header)
    reading = None
    if to_units is not None:
        reading = _units.read_in(stated, to_units, source=str(path), used_by="those of --units")
        data = np.column_stack([_units.length(data[:, 0], reading.units, to_units),
                                _units.force(data[:, 1:], reading.units, to_units)])
    try:
        return ForceBounds(data[:, 0], data[:, 1], data[:, 2], margin), reading
    except InputError as exc:
        raise InputError(exc.field, exc.allowed, exc.got, str(path)) from None


def _within(X: FloatArray, F: FloatArray, scale: FloatArray, a0: FloatArray, bounds: ForceBounds,
            form: str, label: str) -> tuple[FloatArray, int]:
    """Least squares ``min |X a − F|²`` subject to ``bounds`` on ``P(x_k, 0)`` (and, with ``bounds.rising``, on its
    slope, ``≥ 0``): (A, active bounds)."""
    from scipy.optimize import minimize

    S = design_matrix(bounds.x, np.zeros_like(bounds.x), form) / scale
    Xs = X / scale
    lo, hi = bounds.band()
    f_scale = max(float(F @ F), np.finfo(float).tiny)
    p_scale = max(float(np.max(np.abs(np.concatenate([lo, hi])))), np.finfo(float).tiny)
    G = np.vstack([S, -S]) / p_scale
    h = np.concatenate([lo, -hi]) / p_scale
    if bounds.rising:  # dP/dx(x, 0) at 0 and each x_k, scaled to a force over the band's span
        at = np.concatenate([[0.0], bounds.x])
        span = max(float(np.max(at) - np.min(at)), np.finfo(float).tiny)
        D = elastic(np.eye(5), at[:, None])[1] / scale
        G = np.vstack([G, D * span / p_scale])
        h = np.concatenate([h, np.full(at.size, RISING_SLOPE)])

    def objective(b: FloatArray) -> tuple[float, FloatArray]:
        r = Xs @ b - F
        return float(r @ r) / f_scale, 2.0 * (Xs.T @ r) / f_scale

    res = minimize(objective, a0 * scale, jac=True, method="SLSQP",
                   constraints=[{"type": "ineq", "fun": lambda b: G @ b - h, "jac": lambda b: G}],
                   options={"ftol": 1e-15, "maxiter": 1000})
    b = res.x
    slack = G @ b - h
    if not np.all(np.isfinite(b)) or np.min(slack) < -1e-9:
        k = int(np.argmin(slack)) % bounds.x.size
        raise InputError("within", f"bounds that an Eq 2.1 law can meet ({label}: the closest law found misses "
                         f"the band at x = {bounds.x[k]:.6g} by {-np.min(slack) * p_scale:.4g}; {res.message})",
                         "no law within the bounds")
    return b / scale, int(np.sum(slack < 1e-7))


def fit_law(x: FloatArray, v: FloatArray, F: FloatArray, *, form: str = DEFAULT_FIT_FORM,
            units: str = _units.US, label: str = "fit", velocity: str = "given",
            within: ForceBounds | None = None) -> LawFit:
    """Least-squares Eq 2.1 constants for samples ``(x, ẋ, F)``, optionally within a corridor.

    Parameters
    ----------
    x, v, F : ndarray, shape (n,)
        Deflection, its velocity and the load, in ``units``.
    form : str
        Velocity form of the design (:func:`design_matrix`).
    units : str
        Unit system of the data (labels the result; the fit itself is unit-free).
    label, velocity : str
        Stored in the result (see :class:`LawFit`).
    within : ForceBounds, optional
        Keep the static force ``P(x_k, 0)`` inside these bounds (least squares subject to them; the
        module docstring's "Within a corridor").

    Returns
    -------
    LawFit

    Warns
    -----
    IdentifiabilityWarning
        If the column-scaled design is rank-deficient or its condition number exceeds
        :data:`CONDITION_LIMIT`; the constants concerned get the minimum-norm values
        and (if rank-deficient) infinite standard errors.

    Raises
    ------
    InputError
        If no Eq 2.1 law meets ``within``.
    """
    _units.check_units(units)
    X = design_matrix(x, v, form)
    n = X.shape[0]
    if n <= 5:
        raise InputError("t", f"more than 5 samples to fit 5 constants ({label})", n)
    scale = np.linalg.norm(X, axis=0)
    scale[scale == 0.0] = 1.0
    u, sv, vt = np.linalg.svd(X / scale, full_matrices=False)
    tol = sv[0] * max(X.shape) * np.finfo(float).eps
    rank = int(np.sum(sv > tol))
    cond = float(sv[0] / sv[-1]) if rank == 5 else math.inf
    inv = np.where(sv > tol, 1.0 / np.where(sv > tol, sv, 1.0), 0.0)
    a = (vt.T @ (inv * (u.T @ F))) / scale
    active = 0
    if within is not None:
        a, active = _within(X, F, scale, a, within, form, label)
    resid = F - X @ a
    ssr = float(resid @ resid)
    sst = float(np.sum((F - F.mean()) ** 2))
    s2 = ssr / (n - rank)
    var = (vt.T ** 2) @ (inv ** 2) * s2 / scale ** 2
    stderr = np.sqrt(var)
    if rank < 5:
        null = np.any(np.abs(vt[rank:]) > 1e-8, axis=0)
        stderr[null] = math.inf
    if rank < 5 or cond > CONDITION_LIMIT:
        _warn_unidentified(label, vt, sv, rank, cond, form)
    tested = TestedRange(float(np.min(x)), float(np.max(x)), float(np.max(np.abs(v))), units, True,
                         f"least-squares fit ({label}), n = {n}")
    return LawFit(label, tuple(float(c) for c in a), tuple(float(s) for s in stderr),
                  math.sqrt(ssr / n), 1.0 - ssr / sst if sst > 0.0 else math.nan, n, rank, cond,
                  form, units, tested, velocity, resid, active)


def _residual(X: FloatArray, F: FloatArray) -> float:
    """Sum of squared residuals of the least-squares fit ``F ≈ X a``, solved in the column-scaled design as
    :func:`fit_law` solves it, so that the value changes only by the load unit's square between unit systems."""
    scale = np.linalg.norm(X, axis=0)
    scale[scale == 0.0] = 1.0
    coef = np.linalg.lstsq(X / scale, F, rcond=None)[0]
    resid = F - (X / scale) @ coef
    return float(resid @ resid)


def _velocity(record: Record, form: str) -> tuple[FloatArray, str]:
    """The record's ``xdot``, or the estimate whose window minimises the fit residual.

    Windows whose residuals agree to :data:`WINDOW_TIE` (relative) count as equal, and the smallest of them is
    chosen, so that rounding cannot make the choice depend on the unit system.
    """
    if record.xdot is not None:
        return record.xdot, "xdot column"
    top = min(_WINDOW_MAX, record.n if record.n % 2 else record.n - 1)
    windows = range(_WINDOW_MIN, top + 1, 2)  # MIN_SAMPLES >= _WINDOW_MIN: never empty
    estimates = [estimate_velocity(record.t, record.x, w) for w in windows]
    residuals = np.array([_residual(design_matrix(record.x, v, form), record.F) for v in estimates])
    k = int(np.flatnonzero(residuals <= residuals.min() * (1.0 + WINDOW_TIE))[0])
    return estimates[k], f"estimate (window {windows[k]})"


@dataclass(frozen=True)
class FitReport:
    """Fits of a set of records: pooled over all tests and per test.

    Attributes
    ----------
    pooled : LawFit
    per_test : dict of str to LawFit
        In the records' order.
    ligaments : dict of str to str or None
        Each test's ligament (:func:`ligament_of`; ``None``: unknown).
    velocities : dict of str to ndarray
        The velocity each test's fit used (``xdot`` or the estimate).
    """

    pooled: LawFit
    per_test: dict[str, LawFit]
    ligaments: dict[str, str | None]
    velocities: dict[str, FloatArray] = field(repr=False)

    def yield_ligaments(self, test: str | None = None) -> tuple[str, ...]:
        """The ligaments whose Table 3.3 yield load applies to a fit.

        Parameters
        ----------
        test : str, optional
            A test id; ``None``: the pooled fit.

        Returns
        -------
        tuple of str
            A test of a known ligament: that ligament. A test of unknown ligament:
            both (either may apply). The pooled fit: the ligament of every test when
            they share one, both when no test's ligament is known, and none when
            the tests are of different ligaments or only some are known.
        """
        both = tuple(YIELD_LOADS)
        if test is not None:
            lig = self.ligaments[test]
            return (lig,) if lig else both
        known = set(self.ligaments.values())
        if known == {None}:
            return both
        lig = known.pop() if len(known) == 1 else None
        return (lig,) if lig else ()


def _warn_mixed(per_test: dict[str, LawFit], ligaments: dict[str, str | None], pooled: LawFit) -> None:
    groups: dict[str, list[str]] = {}
    for test, lig in ligaments.items():
        if lig:
            groups.setdefault(lig, []).append(test)
    if len(groups) < 2:
        return
    parts = "; ".join(f"{lig} tests {', '.join(tests)}" for lig, tests in groups.items())
    worst = min(f.r2 for f in per_test.values())
    warnings.warn(
        f"pooling tests of different ligaments ({parts}; Appendix C, Table 3.1): the pooled constants mix "
        f"two tissues (pooled R² {pooled.r2:.4f}, per test ≥ {worst:.4f}) and get no Table 3.3 yield check; "
        "fit each ligament's tests on their own", MixedLigamentWarning, stacklevel=3)


def fit_records(records: Sequence[Record], *, form: str = DEFAULT_FIT_FORM,
                units: str = _units.US, within: ForceBounds | None = None) -> FitReport:
    """Fit Eq 2.1 to each record and to all records pooled (the pooled fit optionally within a corridor).

    Parameters
    ----------
    records : sequence of Record
        Tests (checked with :func:`mjjoint.ligament.records.check_record`).
    form : str
        Velocity form of the design (default :data:`DEFAULT_FIT_FORM`; on records with
        ``x ≥ 0`` every x·ẋ form gives the same fit).
    units : str
        Unit system of the records.
    within : ForceBounds, optional
        Bounds on the pooled fit's static force (:func:`fit_law`); the per-test fits are least squares.

    Returns
    -------
    FitReport

    Raises
    ------
    InputError
        For bad records (naming the column) or no records.

    Warns
    -----
    IdentifiabilityWarning
        For each fit whose design cannot identify every constant.
    MixedLigamentWarning
        If the records include Appendix C tests of both ligaments.
    """
    if not records:
        raise InputError("test", f"at least one test of {MIN_SAMPLES} or more samples", 0)
    recs = [check_record(r) for r in records]
    velocities: dict[str, FloatArray] = {}
    per_test: dict[str, LawFit] = {}
    for r in recs:
        v, source = _velocity(r, form)
        velocities[r.test] = v
        per_test[r.test] = fit_law(r.x, v, r.F, form=form, units=units, label=f"test {r.test}",
                                   velocity=source)
    sources = sorted({f.velocity.split(" (")[0] for f in per_test.values()})
    pooled = per_test[recs[0].test] if len(recs) == 1 and within is None else fit_law(
        np.concatenate([r.x for r in recs]), np.concatenate([velocities[r.test] for r in recs]),
        np.concatenate([r.F for r in recs]), form=form, units=units, label="pooled",
        velocity=" and ".join(sources), within=within)
    ligaments = {r.test: ligament_of(r.test) for r in recs}
    _warn_mixed(per_test, ligaments, pooled)
    return FitReport(pooled, per_test, ligaments, velocities)


# --------------------------------------------------------------------------- yield

@dataclass(frozen=True)
class YieldCheck:
    """Where a fitted static curve reaches a Table 3.3 yield load (lb, in).

    Attributes
    ----------
    ligament : str
        ``"ALL"`` or ``"PLL"``.
    load : float
        The yield load [lb].
    x : float or None
        Deflection at which ``P(x, 0)`` reaches it on the rising branch; ``None`` if it
        does not (the curve peaks first, or has no rising branch).
    peak : float
        ``P(x_hi, 0)``, the largest static load on the rising branch (``nan`` if none).
    within_data : bool
        Whether ``x`` lies within the fitted deflections (otherwise an extrapolation).
    within_yield_range : bool
        Whether ``x`` lies in Chapter III's 0.05–0.07 in.
    """

    ligament: str
    load: float
    x: float | None
    peak: float
    within_data: bool
    within_yield_range: bool


def yield_check(fit: LawFit, ligament: str) -> YieldCheck:
    """Check a fit's static curve against the Table 3.3 yield load of ``ligament``."""
    if ligament not in YIELD_LOADS:
        raise InputError("ligament", f"one of {tuple(YIELD_LOADS)}", ligament)
    load = YIELD_LOADS[ligament]
    br = fit.branch
    if br is None:
        return YieldCheck(ligament, load, None, math.nan, False, False)
    law = fit.law().to_units(_units.US)
    br = law.branch
    peak = float(law.elastic(br.hi)[0]) if math.isfinite(br.hi) else math.inf
    try:
        x = float(law.invert_static(load))
    except InputError:
        return YieldCheck(ligament, load, None, peak, False, False)
    tested = fit.tested.to_units(_units.US)
    return YieldCheck(ligament, load, x, peak, bool(tested.contains(x)),
                      YIELD_EXTENSION[0] <= x <= YIELD_EXTENSION[1])
