"""The reference solver's own copy of the Eq 2.1 tissue law.

This copy is deliberately independent of ``mjjoint.law.tissue`` (DESIGN.md §2a): the
cross-check between the engine and this solver would not catch a bug that both
shared. ``tests/law/test_law_copies.py`` compares the two.

Eq 2.1, as read in MODEL.md §5 (erratum E1)::

    P(x, v) = A1 + A2 x + A3 x² + A4 x³ + c(x) v

with the velocity coefficient ``c(x)``:

============== ======================
form           c(x)
============== ======================
``x_xdot``     A5 · x   (the paper's)
``dissipative`` A5 · max(x, 0) (the project's default; MODEL.md §9)
``xdot``       A5       (Eq 2.1 as printed; diagnostic only)
``off``        0
============== ======================

The optional slack rule (MODEL.md §5) makes tension elements tension-only from the
real root ``x_s`` of the elastic polynomial on its rising branch, and compression
elements whose polynomial stays positive at the lower branch end ``x_lo`` ramp
linearly to zero between ``x_lo`` and 0 and carry nothing below.

A channel may instead follow the ligament law through failure (MODEL.md §18,
:mod:`.ligament_law`): ``P = s(ε̇) g(max(x_max, x)) E(x)`` with the strain rate
``ε̇ = v / L0`` (0 with the velocity term off), its slack built in. Its damage state
``x_max`` is carried by the :class:`LawSet` along a history: a solver calls
:meth:`LawSet.reset_damage` before the first step and :meth:`LawSet.commit` with every
accepted state's deflections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..errors import InputError
from . import ligament_law

VELOCITY_FORMS = ("dissipative", "x_xdot", "xdot", "off")

# Velocity-coefficient codes, used vectorised in LawSet.
_FORM_CODE = {"off": 0, "x_xdot": 1, "dissipative": 2, "xdot": 3}


def _poly(a: np.ndarray, x):
    """Elastic part A1 + A2 x + A3 x² + A4 x³ and its derivative (Horner)."""
    p = ((a[..., 3] * x + a[..., 2]) * x + a[..., 1]) * x + a[..., 0]
    dp = (3.0 * a[..., 3] * x + 2.0 * a[..., 2]) * x + a[..., 1]
    return p, dp


@dataclass(frozen=True)
class Branch:
    """Rising branch ``[lo, hi]`` of the elastic polynomial ``P(x, 0)``.

    ``lo`` may be ``-inf`` and ``hi`` ``+inf`` for polynomials that rise without end.
    """

    lo: float
    hi: float


def rising_branch(constants, where: str = "constants") -> Branch:
    """The interval on which ``P(x, 0)`` increases (MODEL.md §5c).

    For the paper's cubics (A4 < 0) this is the bounded interval between the two
    real roots of ``P'(x) = A2 + 2 A3 x + 3 A4 x²``.

    Raises
    ------
    InputError
        If the polynomial has no rising branch at all.
    """
    _, a2, a3, a4, _ = (float(c) for c in constants)
    if a4 == 0.0:
        if a3 > 0.0:
            return Branch(-a2 / (2.0 * a3), math.inf)
        if a3 < 0.0:
            return Branch(-math.inf, -a2 / (2.0 * a3))
        if a2 > 0.0:
            return Branch(-math.inf, math.inf)
        raise InputError(where, "a law that rises somewhere (A2 > 0 when A3 = A4 = 0)", constants)
    disc = a3 * a3 - 3.0 * a2 * a4
    if disc <= 0.0:
        if a4 > 0.0:
            return Branch(-math.inf, math.inf)
        raise InputError(where, "a cubic with a rising branch (A3² > 3 A2 A4 when A4 < 0)", constants)
    # Roots of P' = 3 A4 x² + 2 A3 x + A2, in the cancellation-free form.
    q = -(a3 + math.copysign(math.sqrt(disc), a3))
    r1, r2 = sorted((q / (3.0 * a4), a2 / q)) if q != 0.0 else sorted((-math.sqrt(-a2 / (3.0 * a4)),
                                                                          math.sqrt(-a2 / (3.0 * a4))))
    if a4 < 0.0:
        return Branch(r1, r2)
    return Branch(r2, math.inf)


@dataclass(frozen=True)
class SlackZone:
    """Where a law under the slack rule is active (MODEL.md §5).

    ``kind == "root"``: active for ``x >= x_s``; nothing below.
    ``kind == "ramp"``: active for ``x >= lo``; elastic ``P(lo)·x/lo`` on ``0 < x < lo``;
    nothing for ``x <= 0``.
    """

    kind: str
    x_s: float  # root (kind "root") or 0 (kind "ramp")
    lo: float
    p_lo: float


def _bracket(a: np.ndarray, start: float, direction: float) -> float:
    """A point from ``start`` in ``direction`` (±1) where ``P(·, 0)`` has the sign of ``direction``
    (steps doubling from 1 length unit)."""
    step = 1.0
    for _ in range(1100):
        x = start + direction * step
        if direction * float(_poly(a, x)[0]) >= 0.0:
            return x
        step *= 2.0
    raise InputError("constants", "a law that reaches zero force (slack rule)", list(a))


def slack_zone(constants, branch: Branch, where: str = "constants") -> SlackZone:
    """Slack threshold of one law (MODEL.md §5 slack rule)."""
    a = np.asarray(constants, dtype=float)
    lo = branch.lo
    p_lo = float(_poly(a, lo)[0]) if math.isfinite(lo) else -math.inf
    if p_lo <= 0.0:
        # A branch unbounded below (a cubic rising everywhere, A4 > 0): bracket its one real root.
        lo_f = lo if math.isfinite(lo) else _bracket(a, min(branch.hi, 0.0) if math.isfinite(branch.hi) else 0.0, -1.0)
        hi = branch.hi if math.isfinite(branch.hi) else _bracket(a, max(lo_f, 0.0), 1.0)
        p_hi = float(_poly(a, hi)[0])
        if p_hi < 0.0:
            raise InputError(where, "a law that reaches zero force on its rising branch", constants)
        x_s = brentq(lambda x: float(_poly(a, x)[0]), lo_f, hi, xtol=1e-300, rtol=1e-15)
        return SlackZone("root", x_s, lo, p_lo)
    if lo <= 0.0:
        raise InputError(where, "a positive force at the rising branch's lower end only if that end is > 0",
                         constants)
    return SlackZone("ramp", 0.0, lo, p_lo)


class LawSet:
    """Eq 2.1 for ``m`` law channels at once (vectorised).

    A channel is one element in the axial model, or one component of one element in
    the component model.

    Parameters
    ----------
    constants : array_like, shape (m, 5)
        A1..A5 of every channel.
    form : str
        Velocity form, one of :data:`VELOCITY_FORMS`.
    slack : bool
        Apply the slack rule of MODEL.md §5.
    names : list of str, optional
        Channel names for messages.
    failure : sequence of LigamentLaw or None, optional
        Per channel, a law through failure (MODEL.md §18) that replaces Eq 2.1 there (its constants unused).
    lengths : array_like, shape (m,), optional
        Per channel, the length that turns a deflection rate into the strain rate of a failure law (``L0``).
    """

    def __init__(self, constants, form: str, slack: bool, names=None, failure=None, lengths=None):
        self.a = np.array(constants, dtype=float).reshape(-1, 5)
        if form not in _FORM_CODE:
            raise InputError("velocity.form", f"one of {VELOCITY_FORMS}", form)
        self.form = form
        self.code = _FORM_CODE[form]
        self.slack = bool(slack)
        m = self.a.shape[0]
        self.names = list(names) if names is not None else [f"channel {i}" for i in range(m)]
        self.failure = tuple(failure) if failure is not None else (None,) * m
        self.failing = [c for c in range(m) if self.failure[c] is not None]
        """Channels that follow a law through failure."""
        self.lengths = np.ones(m) if lengths is None else np.asarray(lengths, dtype=float)
        self.x_max = np.zeros(m)
        """The damage state of every channel (used by the failure channels): the largest deflection committed."""
        self.branches = [Branch(-math.inf, math.inf) if self.failure[i] is not None
                         else rising_branch(self.a[i], self.names[i]) for i in range(m)]
        self.lo = np.array([b.lo for b in self.branches])
        self.hi = np.array([b.hi for b in self.branches])
        self._c = [self.a[:, k].copy() for k in range(5)]  # A1..A5, contiguous
        self._zeros = np.zeros(m)
        if self.slack:
            zones = [SlackZone("root", -math.inf, -math.inf, -math.inf) if self.failure[i] is not None
                     else slack_zone(self.a[i], self.branches[i], self.names[i]) for i in range(m)]
            self.is_ramp = np.array([z.kind == "ramp" for z in zones])
            # Lower end of the active region: x_s for root laws, 0 for ramp laws.
            self.x_off = np.array([z.x_s for z in zones])
            self.zone_lo = np.array([z.lo for z in zones])
            self.p_zone_lo = np.array([z.p_lo for z in zones])
            with np.errstate(invalid="ignore", divide="ignore"):  # root laws may have zone_lo = -inf
                self.ramp_slope = np.where(self.is_ramp, self.p_zone_lo / self.zone_lo, 0.0)

    def velocity_coefficient(self, x):
        """``c(x)`` such that the velocity term is ``c(x)·v`` (no slack), and ``dc/dx``."""
        a5 = self._c[4]
        if self.code == 0:
            return self._zeros, self._zeros
        if self.code == 1:
            return a5 * x, a5
        if self.code == 2:
            pos = np.real(x) > 0.0
            return a5 * x * pos, a5 * pos
        return a5, self._zeros

    def evaluate(self, x, v):
        """Force and its partial derivatives.

        Parameters
        ----------
        x, v : ndarray, shape (m,)
            Law deflection and deflection velocity of every channel.

        Returns
        -------
        P, dP_dx, dP_dv : ndarray, shape (m,)
        """
        x = np.asarray(x)
        v = np.asarray(v)
        xr = np.real(x)
        a1, a2, a3, a4, _ = self._c
        p = ((a4 * x + a3) * x + a2) * x + a1
        dp = (3.0 * a4 * x + 2.0 * a3) * x + a2
        c, dc = self.velocity_coefficient(x)
        if self.failing:
            return self._with_failure(x, v, p + c * v, dp + dc * v, c)
        if not self.slack:
            return p + c * v, dp + dc * v, c
        # Ramp zone of compression-type laws: elastic P(lo)·x/lo on 0 < x < lo.
        in_ramp = self.is_ramp & (xr < self.zone_lo)
        slope = self.ramp_slope
        p = np.where(in_ramp, slope * x, p)
        dp = np.where(in_ramp, slope, dp)
        total = p + c * v
        active = np.where(self.is_ramp, xr > 0.0, xr >= self.x_off) & (np.real(total) > 0.0)
        return (np.where(active, total, 0.0), np.where(active, dp + dc * v, 0.0),
                np.where(active, c, 0.0))

    def _with_failure(self, x, v, p, dp, dv):
        """``(P, dP/dx, dP/dv)`` with the failure channels' own law (MODEL.md §18): Eq 2.1's values (``p``, ``dp``,
        ``dv``, no slack) elsewhere, the slack rule applied to those channels when the set has it."""
        if self.slack:
            p, dp, dv = self._slack_only(x, v)
        p, dp, dv = (np.array(a, dtype=float) for a in np.broadcast_arrays(p, dp, dv))
        for c in self.failing:
            law = self.failure[c]
            scale = 1.0 / self.lengths[c] if self.code != 0 else 0.0
            rate = float(v[c]) * scale
            p[c], dp[c] = (float(a) for a in ligament_law.force(law, x[c], self.x_max[c], rate))
            _, ds = ligament_law.rate_factor(law, rate)
            elastic = float(ligament_law.force(law, x[c], self.x_max[c])[0])
            dv[c] = float(ds) * scale * elastic
        return p, dp, dv

    def _slack_only(self, x, v):
        """Eq 2.1 with the slack rule (the failure channels' placeholder zones carry nothing)."""
        failing, self.failing = self.failing, []
        try:
            return self.evaluate(x, v)
        finally:
            self.failing = failing

    def reset_damage(self) -> None:
        """The damage state at the start of a run: nothing reached (``x_max = 0``)."""
        self.x_max = np.zeros_like(self.x_max)

    def commit(self, x) -> None:
        """An accepted state's deflections enter the damage state: ``x_max ← max(x_max, x)`` (MODEL.md §18)."""
        self.x_max = np.maximum(self.x_max, np.real(x))

    def invert_static(self, p_target, channel: int) -> float:
        """Deflection on the rising branch at which ``P(x, 0) = p_target``.

        Raises
        ------
        InputError
            If the force cannot be carried on the rising branch.
        """
        law = self.failure[channel]
        if law is not None:  # the intact envelope rises from 0 at x = 0 to F_f at x_f
            if not 0.0 <= p_target < law.failure_force:
                raise InputError(self.names[channel], f"an initial force in [0, {law.failure_force:.6g}) (below "
                                 "the law's failure force)", p_target)
            if p_target == 0.0:
                return 0.0
            return brentq(lambda x: float(ligament_law.envelope(law, x)[0][()]) - p_target, 0.0,
                          law.failure_deflection, xtol=1e-300, rtol=1e-15, maxiter=200)
        lo, hi = self.lo[channel], self.hi[channel]
        if self.slack:
            lo = self.x_off[channel]
        hi_eval = hi if math.isfinite(hi) else max(lo, 0.0) + 1e3
        lo_eval = lo if math.isfinite(lo) else min(hi, 0.0) - 1e3

        m = self.a.shape[0]

        def g(x):
            return float(self.evaluate(np.full(m, x), np.zeros(m))[0][channel]) - p_target

        g_lo, g_hi = g(lo_eval), g(hi_eval)
        if not (g_lo <= 0.0 <= g_hi):
            raise InputError(
                self.names[channel],
                f"an initial force between {g_lo + p_target:.6g} and {g_hi + p_target:.6g} "
                "(the law's rising branch)",
                p_target,
            )
        if g_lo == 0.0:
            return lo_eval
        return brentq(g, lo_eval, hi_eval, xtol=1e-300, rtol=1e-15, maxiter=200)
