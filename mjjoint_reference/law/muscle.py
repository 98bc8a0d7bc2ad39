"""MuJoCo's muscle actuator, written for the reference from MuJoCo's documentation alone.

The later muscled neck runs MuJoCo's own ``<muscle>`` actuators; the dynamic reference needs the same forces and
activation dynamics without calling MuJoCo, so that a bug in how mjjoint sets up a muscle cannot hide in the
cross-check. Sources (all documentation, read from the MuJoCo package's ``doc/`` and the public repository's
``doc/_static/FLV.m``; no MuJoCo source code was read):

* ``modeling.rst``, section *Muscles*: the MuJoCo tendon length is the biological muscle plus an inelastic tendon,
  ``actuator_length = L_T + L_M``; ``L_0`` and ``L_T`` follow from the actuator's length range mapped onto the
  scaled operating range; the scaled length and velocity ``L = (length − L_T)/L_0``, ``V = velocity/L_0``; the force
  ``−FLV(L, V, act)·F_0`` with ``FLV = F_L(L)·F_V(V)·act + F_P(L)``; the activation filter
  ``d act/dt = (ctrl − act)/τ`` with Millard et al. (2013)'s ``τ = τ_act (0.5 + 1.5 act)`` when activating and
  ``τ_deact/(0.5 + 1.5 act)`` otherwise, ``ctrl`` clamped to [0, 1] (and, as the engine does, ``act`` clamped to
  [0, 1] inside ``τ``), and the optional ``tausmooth`` blend of the two
  over ``(ctrl − act) ± tausmooth/2``;
* ``FLV.m`` (the MATLAB function the documentation links): the piecewise shapes of ``F_L`` (a skewed quadratic
  bump, 0 at ``l_min`` and ``l_max``, 1 at 1), ``F_V`` (quadratic rise from −v_max, quadratic approach to ``f_vmax``
  when lengthening) and ``F_P`` (a polynomial from ``L = 1`` to ``b = (1 + l_max)/2``, then linear), with the
  defaults ``l_min, l_max, v_max, f_pmax, f_vmax = 0.5, 1.6, 1.5, 1.3, 1.2``.

  The engine does not compute two of FLV.m's pieces as FLV.m writes them, and the test that compares the two found
  it (found on MuJoCo 4.2; the test runs on every supported version); this module follows the engine, since it is
  the engine the reference cross-checks:

  - ``F_L`` is the one bump, without FLV.m's added ``0.15·bump(L, l_min, (l_min + 0.95)/2, 0.95)`` on the short
    side (FLV.m gives 0.47 at ``L = 0.7``, the engine 0.32);
  - ``F_P`` is ``f_pmax/2·x²`` with ``x = (L − 1)/(b − 1)`` up to ``b``, then ``f_pmax (1/2 + x')`` with
    ``x' = (L − b)/(b − 1)``, where FLV.m has ``f_pmax/4·x³`` and ``f_pmax/4·(1 + 3x')``: the engine's passive force
    is ``f_pmax`` at ``(b + l_max)/2`` and ``1.5 f_pmax`` at ``l_max``, where the XML reference says ``f_pmax`` at
    ``l_max``;
* the API reference's ``mju_sigmoid``: ``s(x) = 6x⁵ − 15x⁴ + 10x³`` on (0, 1), 0 below, 1 above.

Units: lengths in m, velocities in m/s, forces in N, times in s; ``F_0`` is the muscle's peak isometric force. The
force is MuJoCo's actuator force: negative is pulling. ``tests/reference/test_muscle.py`` compares every function
here with MuJoCo's own actuator force and activation rate over the whole operating range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError

__all__ = [
    "Muscle",
    "MuscleBank",
    "MuscleShape",
    "activation_rate",
    "active_force_length",
    "active_force_velocity",
    "passive_force_length",
    "quintic_sigmoid",
]

FloatOrArray = float | np.ndarray


@dataclass(frozen=True, kw_only=True)
class MuscleShape:
    """The five shape constants of MuJoCo's FLV curves (``muscle`` attributes lmin, lmax, vmax, fpmax, fvmax).

    Attributes
    ----------
    lmin, lmax : float
        Scaled lengths (units of ``L_0``) where the active force-length curve reaches 0; ``lmin < 1 < lmax``.
    vmax : float
        Shortening velocity (``L_0``/s) at which the active force vanishes; positive.
    fpmax : float
        Passive force (units of ``F_0``) at ``(b + lmax)/2``, ``b = (1 + lmax)/2`` (half of it at ``b``, 1.5 times
        it at ``lmax``: the engine's curve, see above); non-negative.
    fvmax : float
        Active force (units of ``F_0``) approached when lengthening fast; above 1.
    """

    lmin: float = 0.5
    lmax: float = 1.6
    vmax: float = 1.5
    fpmax: float = 1.3
    fvmax: float = 1.2

    def __post_init__(self) -> None:
        _check(self.lmin, "lmin", "a number in (0, 1)", 0.0 < self.lmin < 1.0)
        _check(self.lmax, "lmax", "a number above 1", self.lmax > 1.0)
        _check(self.vmax, "vmax", "a positive number [L0/s]", self.vmax > 0.0)
        _check(self.fpmax, "fpmax", "a non-negative number [F0]", self.fpmax >= 0.0)
        _check(self.fvmax, "fvmax", "a number above 1 [F0]", self.fvmax > 1.0)


def _check(value: float, name: str, allowed: str, ok: bool, owner: str = "") -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and ok):
        raise InputError(f"{owner}{name}", allowed, value)


def _bump(length: np.ndarray, lower: float, middle: float, upper: float) -> np.ndarray:
    """FLV.m's skewed bump: 0 outside (lower, upper), 1 at ``middle``, four quadratic pieces joined with slope."""
    left = 0.5 * (lower + middle)
    right = 0.5 * (middle + upper)
    rising = 0.5 * ((length - lower) / (left - lower)) ** 2
    below_peak = 1.0 - 0.5 * ((middle - length) / (middle - left)) ** 2
    above_peak = 1.0 - 0.5 * ((length - middle) / (right - middle)) ** 2
    falling = 0.5 * ((upper - length) / (upper - right)) ** 2
    value = np.select(
        [length <= lower, length < left, length < middle, length < right, length < upper],
        [0.0, rising, below_peak, above_peak, falling],
        default=0.0,
    )
    return value


def active_force_length(length: FloatOrArray, shape: MuscleShape = MuscleShape()) -> FloatOrArray:
    """``F_L(L)``: active force [F_0] at the scaled length ``L`` [L_0]; 1 at ``L = 1``, 0 outside (lmin, lmax)."""
    length = np.asarray(length, dtype=float)
    value = _bump(length, shape.lmin, 1.0, shape.lmax)
    return value[()] if value.ndim == 0 else value


def passive_force_length(length: FloatOrArray, shape: MuscleShape = MuscleShape()) -> FloatOrArray:
    """``F_P(L)``: passive force [F_0]: 0 up to ``L = 1``, ``f_pmax/2·x²`` to ``b = (1 + l_max)/2``
    (``x = (L − 1)/(b − 1)``), then linear with the quadratic's end slope, ``f_pmax (1/2 + (L − b)/(b − 1))``."""
    length = np.asarray(length, dtype=float)
    b = 0.5 * (1.0 + shape.lmax)
    quadratic = 0.5 * shape.fpmax * ((length - 1.0) / (b - 1.0)) ** 2
    linear = shape.fpmax * (0.5 + (length - b) / (b - 1.0))
    value = np.where(length <= 1.0, 0.0, np.where(length <= b, quadratic, linear))
    return value[()] if value.ndim == 0 else value


def active_force_velocity(velocity: FloatOrArray, shape: MuscleShape = MuscleShape()) -> FloatOrArray:
    """``F_V(V)``: active force factor at the scaled velocity ``V`` [L_0/s] (positive lengthening).

    0 at or below ``−v_max``, ``(v + 1)²`` while shortening (``v = V/v_max``), 1 at rest, then
    ``f_vmax − (c − v)²/c`` up to ``c = f_vmax − 1`` and ``f_vmax`` beyond.
    """
    v = np.asarray(velocity, dtype=float) / shape.vmax
    c = shape.fvmax - 1.0
    value = np.select(
        [v <= -1.0, v <= 0.0, v <= c],
        [0.0, (v + 1.0) ** 2, shape.fvmax - (c - v) ** 2 / c],
        default=shape.fvmax,
    )
    return value[()] if value.ndim == 0 else value


def quintic_sigmoid(x: FloatOrArray) -> FloatOrArray:
    """``s(x) = 6x⁵ − 15x⁴ + 10x³`` on (0, 1), 0 below and 1 above (the documentation's ``mju_sigmoid``)."""
    x = np.asarray(x, dtype=float)
    value = np.where(x <= 0.0, 0.0, np.where(x >= 1.0, 1.0, x**3 * (x * (6.0 * x - 15.0) + 10.0)))
    return value[()] if value.ndim == 0 else value


@dataclass(frozen=True, kw_only=True)
class Muscle:
    """One muscle: MuJoCo's ``<muscle>`` with its peak force and length range given, in SI.

    Attributes
    ----------
    name : str
        The muscle's name (errors name it).
    peak_force_N : float
        ``F_0``, the peak active isometric force; positive (MuJoCo's ``force``; the reference takes no ``scale``).
    length_range_m : tuple of float
        The actuator (MuJoCo tendon) length range ``(min, max)`` [m] that the operating range maps onto
        (MuJoCo's ``actuator_lengthrange``); ``0 < min < max``.
    operating_range : tuple of float
        The scaled muscle lengths ``(L_min, L_max)`` [L_0] at the two ends of the length range (MuJoCo's
        ``range``, default 0.75, 1.05); ``0 < L_min < L_max``.
    shape : MuscleShape
        The FLV shape constants.
    time_constants_s : tuple of float
        ``(τ_act, τ_deact)`` [s] (MuJoCo's ``timeconst``, default 0.01, 0.04); positive.
    tau_smooth : float
        Width of the blend between the two time constants, in units of ctrl (MuJoCo's ``tausmooth``); ≥ 0.
    """

    name: str
    peak_force_N: float
    length_range_m: tuple[float, float]
    operating_range: tuple[float, float] = (0.75, 1.05)
    shape: MuscleShape = field(default_factory=MuscleShape)
    time_constants_s: tuple[float, float] = (0.01, 0.04)
    tau_smooth: float = 0.0

    def __post_init__(self) -> None:
        owner = f"muscles[{self.name}]."
        _check(self.peak_force_N, "peak_force_N", "a positive force [N]", self.peak_force_N > 0.0, owner)
        low, high = _pair(self.length_range_m, f"{owner}length_range_m")
        _check(low, "length_range_m", "(min, max) with 0 < min < max [m]", 0.0 < low < high, owner)
        low, high = _pair(self.operating_range, f"{owner}operating_range")
        _check(low, "operating_range", "(min, max) with 0 < min < max [L0]", 0.0 < low < high, owner)
        tau_act, tau_deact = _pair(self.time_constants_s, f"{owner}time_constants_s")
        _check(tau_act, "time_constants_s", "two positive times [s]", tau_act > 0.0 and tau_deact > 0.0, owner)
        _check(self.tau_smooth, "tau_smooth", "a non-negative width [ctrl]", self.tau_smooth >= 0.0, owner)

    @property
    def optimal_length_m(self) -> float:
        """``L_0``: the length range's span over the operating range's span [m]."""
        (length_low, length_high), (scaled_low, scaled_high) = self.length_range_m, self.operating_range
        return (length_high - length_low) / (scaled_high - scaled_low)

    @property
    def tendon_length_m(self) -> float:
        """``L_T``: the inelastic tendon, the length range's minimum less ``L_min·L_0`` [m]."""
        return self.length_range_m[0] - self.operating_range[0] * self.optimal_length_m

    def scaled_length(self, length_m: FloatOrArray) -> FloatOrArray:
        """``L = (length − L_T)/L_0`` for the actuator (MuJoCo tendon) length [m]."""
        return (np.asarray(length_m, dtype=float) - self.tendon_length_m) / self.optimal_length_m

    def force(self, length_m: FloatOrArray, velocity_m_s: FloatOrArray, activation: FloatOrArray) -> FloatOrArray:
        """The actuator force ``−(F_L F_V act + F_P)·F_0`` [N] (negative pulls) at the actuator's length, its
        rate [m/s] and the activation."""
        scaled = self.scaled_length(length_m)
        scaled_velocity = np.asarray(velocity_m_s, dtype=float) / self.optimal_length_m
        active = active_force_length(scaled, self.shape) * active_force_velocity(scaled_velocity, self.shape)
        return -self.peak_force_N * (active * np.asarray(activation, dtype=float)
                                     + passive_force_length(scaled, self.shape))

    def activation_rate(self, control: FloatOrArray, activation: FloatOrArray) -> FloatOrArray:
        """``d act/dt = (ctrl − act)/τ(ctrl, act)`` [1/s], ``ctrl`` clamped to [0, 1] (Millard et al. 2013)."""
        return activation_rate(control, activation, self.time_constants_s, self.tau_smooth)


def activation_rate(control: FloatOrArray, activation: FloatOrArray, time_constants_s: tuple[float, float],
                    tau_smooth: float = 0.0) -> FloatOrArray:
    """``d act/dt = (ctrl − act)/τ(ctrl, act)`` [1/s] of muscles with the time constants ``(τ_act, τ_deact)`` [s] and
    the blend width ``tau_smooth`` (:class:`Muscle`), ``ctrl`` clamped to [0, 1] (Millard et al. 2013)."""
    control = np.clip(np.asarray(control, dtype=float), 0.0, 1.0)
    activation = np.asarray(activation, dtype=float)
    tau_act, tau_deact = time_constants_s
    recruited = 0.5 + 1.5 * np.clip(activation, 0.0, 1.0)
    activating, deactivating = tau_act * recruited, tau_deact / recruited
    difference = control - activation
    if tau_smooth > 0.0:
        blend = quintic_sigmoid(difference / tau_smooth + 0.5)
        tau = deactivating + (activating - deactivating) * blend
    else:
        tau = np.where(difference > 0.0, activating, deactivating)
    return difference / tau


class MuscleBank:
    """Many muscles at once: :meth:`Muscle.force` and :meth:`Muscle.activation_rate` of each, evaluated as one
    array per shape and per set of time constants (the same arithmetic element by element, so the same numbers; a
    dynamic run evaluates every muscle at every right-hand side).

    Parameters
    ----------
    muscles : sequence of Muscle
    """

    def __init__(self, muscles) -> None:
        self.size = len(muscles)
        self.peak_force = np.array([m.peak_force_N for m in muscles], dtype=float)
        self.tendon_length = np.array([m.tendon_length_m for m in muscles], dtype=float)
        self.optimal_length = np.array([m.optimal_length_m for m in muscles], dtype=float)
        self.groups = _groups(muscles, lambda m: m.shape)
        self.dynamics = _groups(muscles, lambda m: (m.time_constants_s, m.tau_smooth))

    def forces(self, lengths_m: np.ndarray, velocities_m_s: np.ndarray, activations: np.ndarray) -> np.ndarray:
        """Every muscle's actuator force [N] (negative pulls) at its length, rate [m/s] and activation."""
        scaled = (np.asarray(lengths_m, dtype=float) - self.tendon_length) / self.optimal_length
        scaled_velocity = np.asarray(velocities_m_s, dtype=float) / self.optimal_length
        activations = np.asarray(activations, dtype=float)
        out = np.empty(self.size)
        for shape, i in self.groups:
            active = active_force_length(scaled[i], shape) * active_force_velocity(scaled_velocity[i], shape)
            out[i] = -self.peak_force[i] * (active * activations[i] + passive_force_length(scaled[i], shape))
        return out

    def activation_rates(self, controls: np.ndarray, activations: np.ndarray) -> np.ndarray:
        """Every muscle's ``d act/dt`` [1/s] (:func:`activation_rate`) at its control and activation."""
        controls, activations = np.asarray(controls, dtype=float), np.asarray(activations, dtype=float)
        out = np.empty(self.size)
        for (time_constants, tau_smooth), i in self.dynamics:
            out[i] = activation_rate(controls[i], activations[i], time_constants, tau_smooth)
        return out


def _groups(muscles, key) -> list[tuple[object, np.ndarray]]:
    """The indices of ``muscles`` sharing each value of ``key``, in order of first appearance."""
    found: dict[object, list[int]] = {}
    for i, m in enumerate(muscles):
        found.setdefault(key(m), []).append(i)
    return [(k, np.array(index)) for k, index in found.items()]


def _pair(values, name: str) -> tuple[float, float]:
    try:
        low, high = (float(value) for value in values)
    except (TypeError, ValueError):
        raise InputError(name, "two numbers", values) from None
    return low, high
