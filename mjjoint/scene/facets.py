"""The facet contact (element 8) of a scene, in two modes (DESIGN.md §3, §4).

**equality** (bilateral, as in the paper):

* circular arcs: the distance of the two arc centres is fixed, ``|c1 − c2| =
  |σ1 r1 − σ2 r2|`` (σ = +1 upper branch, −1 lower), a tendon equality on the tendon
  ``facet_gap`` between the centre sites. This is exact: two circles stay tangent
  iff their centre distance is the sum or difference of the radii.
* polynomial curves: an exact follower. Body ``C7_follower`` carries the contact
  kinematics of MODEL.md §3–4 and §17.1 as seven joints applied in sequence, slide x23 and y23
  along the T1 facet axes, hinge θ1 about the contact point C, slide h along the T1 facet's
  normal n(x23) there (the frame has turned by θ1), hinge −θ2 about C7's contact point C + h·n,
  slide x32 and y32 along the (rotated) C7 facet axes, so that its frame is the C7 frame
  ``O3 = C + h·n − M(γ)·c2`` with ``γ = θ1 − θ2``; h is the curves' signed distance along their
  common normal (> 0 apart). The equality ``facet_h`` holds h = 0. Joint equalities tie y23 = f1(x23) and
  y32 = f2(x32) (quartic joint couplings: exact for curves up to degree 4) and the
  tangent angles θ1 = atan f1'(x23), θ2 = atan f2'(x32) (quartic fits in the offset,
  error stored in numeric ``mjjoint_facet_fit``, ≈1e-9 rad for the default facets);
  a weld equality ties C7 to the follower. The fits span ±:data:`FIT_HALF_RANGE` about
  the initial contact; the engine recentres them on the contact as it slides
  (:func:`recentre_tangent_fits`; a contact 5 mm off the built fit deviated by 1e-3 of range).

**contact** (unilateral): the equality that holds the facets together is released and a
tendon limit takes its place, exact on the curves:

* circular arcs: the ``facet_gap`` tendon gets its limit, the exact one-sided condition for
  two circles (internal tangency ``|c1 − c2| ≤ r2 − r1`` for the concave-on-convex default
  facets; external ``≥ r1 + r2`` for convex pairs);
* polynomial curves: ``facet_h`` is released and the fixed tendon ``facet_normal_gap``
  (length h, the follower's gap slide) gets the limit h ≥ 0; the follower stays welded to
  C7 and keeps its couplings, so the one-sided condition acts on the true curves. A
  limit on a joint coordinate is linear in q, so MuJoCo's constraint Jacobian is exact
  (no linearisation at the moving contact). (The ``facet_gap`` tendon between the
  osculating circles' centres stays, unlimited, for drawing.)
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from mjjoint.errors import InputError
from mjjoint.model.geometry import Circle, Curve, Polynomial, osculating_circle, parse_curve, rot, to_mj
from mjjoint.model.joint import InitialState, Joint
from mjjoint.scene import params
from mjjoint.scene.params import SceneError

__all__ = ["FACET_CONTACT", "FACET_MODES", "FOLLOWER_JOINTS",
           "FOLLOWER_X23", "FOLLOWER_X32", "FOLLOWER_Y23", "FOLLOWER_Y32", "add_facet", "apply_facet_mode",
           "closing_equality",
           "contact_gap", "curve_from_row", "curve_row", "facet_equalities", "osculating_joint",
           "recentre_tangent_fits"]

FACET_MODES = ("equality", "contact")
#: The reference's ``facet_contact`` (MODEL.md §11) that solves each facet mode of the engine: the bilateral facet
#: constraint of the paper (an equality) or one-sided facets (a contact, lost and regained).
FACET_CONTACT = {"equality": "bilateral", "contact": "unilateral"}
FOLLOWER_JOINTS = ("x23", "y23", "t1", "h", "c7", "x32", "y32")
"""The follower's joints (``facet_<tag>``), in the order MuJoCo applies them."""
FOLLOWER_X23, FOLLOWER_Y23, FOLLOWER_X32, FOLLOWER_Y32 = (FOLLOWER_JOINTS.index(k)
                                                          for k in ("x23", "y23", "x32", "y32"))
"""Positions in :data:`FOLLOWER_JOINTS` of the follower's curve coordinates."""
NORMAL_GAP_RANGE = 1.0
"""Upper end [m] of the ``facet_normal_gap`` tendon's range (the lower, 0, is the contact; this one is never
reached)."""
FIT_HALF_RANGE = 0.001
"""Half range [m] of the quartic fits of the tangent angles (±0.04 in about the start)."""
FOLLOWER_FRACTION = 0.005
"""Mass and inertia of the follower, as a fraction of C7's (dynamic runs: welded to C7, it
adds this fraction to C7's inertia)."""
FOLLOWER_ARMATURE = 0.001
"""Armature of the follower's six joints, as a fraction of C7's mass (slides) or sagittal
inertia (hinges). Six joints carry three planar degrees of freedom, so the follower's own
mass matrix needs armature to be regular; but the joints move at the contact point's
sliding and rolling rates, so armature is kinetic energy C7 does not have: at 0.05 (an
earlier value) the scene moved like C7 with 8–65 % more inertia, depending on the
direction of motion. With these two fractions the scene's inertia, restricted to the
motions the facet allows, is 1.006–1.017 times C7's (1.005–1.054 times the vertebrae's in
the six-level chain ``c2t1.xml``, where the followers' armatures add up; ``tests/model/test_inertials.py``);
less armature makes MuJoCo's regularisation of the follower's equalities soft (a steady
F8 offset of 0.2 % of its range at 0.001, 1.4 % at 0.0001). The dynamic references carry the same follower as a part
of the model (docs/MODEL.md §17.2, ``mjjoint.check.compare.follower_inertia``), so this inertia is not an error of
the engine against them."""
GAP_CLOSED_ARMATURE = 100.0
"""The gap slide h's armature while the facets are held closed (equality mode), in units of the other slides'
(:data:`FOLLOWER_ARMATURE` of C7's mass): h does not move on the contact manifold, so this is no kinetic energy there,
but it keeps the soft equality ``facet_h`` from adding a compliant mode (the dynamic F8 of ``c7t1.xml`` without the
velocity term against the reference: 1.27e-3 with no armature on h, 7.7e-4 at 1, 5.7e-4 at 10, 5.4e-4 at 100, the
follower without h). In contact mode (:func:`apply_facet_mode`) h moves while the facets are apart, and its armature is
the other slides'."""
CONTACT_BODY_FRACTION = 1e-9
"""Mass and inertia of the follower's contact body (its first four joints, up to the gap slide h), as a fraction of
C7's: MuJoCo refuses a moving body without mass; at 1e-9 of C7's its kinetic energy is far below every bound (the
dynamic references do not carry it)."""
_SOLIMP = [0.9999, 0.9999, 0.001, 0.5, 2.0]


def curve_row(curve: Curve) -> list[float]:
    """Numeric encoding: ``[0, a1..aN]`` (polynomial) or ``[1, xc, yc, r, branch]``."""
    if isinstance(curve, Polynomial):
        return [0.0, *curve.coeffs]
    return [1.0, curve.xc, curve.yc, curve.r, float(curve.branch)]


def curve_from_row(row: np.ndarray, field: str) -> Curve:
    """Inverse of :func:`curve_row`."""
    row = np.asarray(row, dtype=float)
    if row.size >= 2 and row[0] == 0.0:
        return Polynomial(tuple(float(a) for a in row[1:]))
    if row.size == 5 and row[0] == 1.0 and row[4] in (1.0, -1.0) and row[3] > 0:
        return Circle(float(row[1]), float(row[2]), float(row[3]), int(row[4]))
    raise InputError(field, "[0, a1, ...] (polynomial) or [1, xc, yc, r, ±1] (circle)", row.tolist())


def _circles(joint: Joint) -> tuple[np.ndarray, float, int, np.ndarray, float, int]:
    """Centres (facet frames), radii and branch signs σ (+1: centre below the curve)."""
    out: list = []
    for curve, x in ((joint.t1_facet, joint.x23), (joint.c7_facet, joint.x32)):
        if isinstance(curve, Circle):
            out += [np.array([curve.xc, curve.yc]), curve.r, curve.branch]
        else:
            out += list(osculating_circle(curve, x))
    return tuple(out)  # type: ignore[return-value]


def _gap_limit(r1: float, s1: int, r2: float, s2: int) -> tuple[float, int]:
    """Target centre distance and limit side (+1: distance ≤ target, −1: ≥ target).

    T1 lies below its curve (inside its circle on the upper branch), C7 above its curve
    (outside its circle on the upper branch).
    """
    t1_inside, c7_inside = s1 > 0, s2 < 0
    if t1_inside and not c7_inside:
        if r2 <= r1:
            raise InputError("facets", "a concave C7 arc wider than the convex T1 arc (r2 > r1)",
                             (r1, r2))
        return r2 - r1, 1
    if t1_inside and c7_inside:
        return r1 + r2, -1
    if c7_inside and not t1_inside:
        if r1 <= r2:
            raise InputError("facets", "a concave T1 arc wider than the convex C7 arc (r1 > r2)", (r1, r2))
        return r1 - r2, 1
    raise InputError("facets", "one convex facet (both concave facets cannot touch)")


def _taylor(curve: Polynomial, x0: float) -> list[float]:
    """Coefficients of ``f(x0 + u) − f(x0)`` in u (joint polycoef a0..a4)."""
    if len(curve.coeffs) > 5:
        raise InputError("facets.coeffs", "polynomials up to degree 4 (quartic joint couplings)",
                         list(curve.coeffs))
    return [0.0] + [curve.f(x0, k) / math.factorial(k) for k in range(1, 5)]


def _angle_fit(curve: Polynomial, x0: float, sign: float, centre: float = 0.0) -> tuple[list[float], float]:
    """Quartic in u fitting ``g(u) = sign·(atan f'(x0+u) − atan f'(x0))`` on ``centre ± FIT_HALF_RANGE``.

    Exact at ``u = centre`` (the fit is of ``g(u) − g(centre)`` in powers of ``u − centre``); returned as
    the joint coupling's ``a0..a4`` in powers of ``u`` (``a0 = 0`` at ``centre = 0``), with the fit's
    largest error [rad] on the range. Computed in Python floats (:func:`_least_squares`), so that a shipped
    scene's coefficients are the same digits under every supported numpy.
    """
    def g(u: float) -> float:
        return sign * (math.atan(curve.f(x0 + u, 1)) - math.atan(curve.f(x0, 1)))

    h = FIT_HALF_RANGE
    nodes = [math.cos(math.pi * (k + 0.5) / 81) for k in range(81)]  # w = h t, t on Chebyshev nodes
    g0 = g(centre) if centre else 0.0
    target = [g(centre + h * t) - g0 for t in nodes]
    basis = [[t, t * t, t * t * t, t * t * t * t] for t in nodes]  # in t = w / h: columns of one size
    scaled = _least_squares(basis, target)
    err = max(abs(math.fsum(c * b for c, b in zip(scaled, row, strict=True)) - y)
              for row, y in zip(basis, target, strict=True))
    coef = [c / h ** (k + 1) for k, c in enumerate(scaled)]
    if not centre:
        return [0.0, *coef], err
    shifted = np.polynomial.Polynomial([g0, *coef])(np.polynomial.Polynomial([-centre, 1.0]))
    return np.pad(shifted.coef, (0, 5 - shifted.coef.size)).tolist(), err


def _least_squares(basis: list[list[float]], target: list[float]) -> list[float]:
    """Least-squares coefficients of ``basis`` (rows) for ``target``: the normal equations, every sum correctly
    rounded (``math.fsum``), solved by Gaussian elimination with partial pivoting, in Python floats.

    The same digits under every numpy and LAPACK build: through ``numpy.linalg.lstsq`` the quartic's coefficient
    (whose term is 1e-5 of the fit's size on the range) moved at 1e-11 between builds. The basis here is scaled to
    [-1, 1], so the normal equations' condition number stays small (about 1e3).
    """
    n = len(basis[0])
    a = [[math.fsum(row[i] * row[j] for row in basis) for j in range(n)] for i in range(n)]
    b = [math.fsum(row[i] * y for row, y in zip(basis, target, strict=True)) for i in range(n)]
    for k in range(n):
        pivot = max(range(k, n), key=lambda i: abs(a[i][k]))
        a[k], a[pivot], b[k], b[pivot] = a[pivot], a[k], b[pivot], b[k]
        for i in range(k + 1, n):
            m = a[i][k] / a[k][k]
            a[i] = [x - m * y for x, y in zip(a[i], a[k], strict=True)]
            b[i] -= m * b[k]
    x = [0.0] * n
    for k in reversed(range(n)):
        x[k] = (b[k] - math.fsum(a[k][j] * x[j] for j in range(k + 1, n))) / a[k][k]
    return x


def recentre_tangent_fits(model: mujoco.MjModel, joint: Joint, u23: float, u32: float, prefix: str = "") -> None:
    """Refit a follower's tangent-angle couplings about the contact offsets ``u23``, ``u32`` (polynomial facets).

    The couplings θ1 = atan f1'(x23), θ2 = atan f2'(x32) are quartic fits on ±:data:`FIT_HALF_RANGE` about
    the scene's initial contact (``joint.x23``, ``joint.x32``); a contact point that slides further
    (the physiological joint's slides 5.4 mm in flexion) leaves the fit, and the scene's equilibrium
    drifts from the exact curves (1.4e-3 of x23's range there). Rewriting ``eq_data`` of the two
    couplings with fits centred at the current offsets (joint positions of ``facet_x23``/``facet_x32``)
    keeps the kinematics exact to the fit's error near its centre. ``joint`` is the scene's joint.
    """
    for tag, curve, x0, sign, u in (("t1", joint.t1_facet, joint.x23, 1.0, u23),
                                    ("c7", joint.c7_facet, joint.x32, -1.0, u32)):
        coef, _ = _angle_fit(curve, x0, sign, float(u))  # type: ignore[arg-type]
        model.eq_data[model.equality(f"{prefix}facet_{tag}").id, :5] = coef


def add_facet(spec: mujoco.MjSpec, inferior: mujoco.MjsBody, superior_body: mujoco.MjsBody,
              joint: Joint, state: InitialState, *, prefix: str, superior: str) -> None:
    """Add the facet of one level to ``spec`` (equality active, contact limit inactive).

    ``superior_body`` is the level's moving body with its mass properties set (the
    follower of polynomial facets takes :data:`FOLLOWER_FRACTION` of them and
    :data:`FOLLOWER_ARMATURE`)."""
    p = prefix
    a = rot(joint.alpha)
    m0 = rot(joint.alpha + joint.gamma)
    c1, r1, s1, c2, r2, s2 = _circles(joint)
    target, side = _gap_limit(r1, s1, r2, s2)
    inferior.add_site(name=f"{p}t1_facet_centre",
                      pos=to_mj(np.array(joint.t1_facet_origin) + a @ c1).tolist())
    superior_body.add_site(name=f"{p}c7_facet_centre", pos=to_mj(m0 @ c2).tolist())
    spec.add_numeric(name=f"{p}mjjoint_facet_gap", data=[target, float(side)])
    gap = spec.add_tendon(name=f"{p}facet_gap", default=spec.find_default("facet"))
    gap.wrap_site(f"{p}t1_facet_centre")
    gap.wrap_site(f"{p}c7_facet_centre")
    gap.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    gap.range = [0.0, target] if side > 0 else [target, 10.0 * target]
    gap.solref_limit = [2 * spec.option.timestep, 1.0]
    gap.solimp_limit = _SOLIMP
    if isinstance(joint.t1_facet, Circle) and isinstance(joint.c7_facet, Circle):
        eq = spec.add_equality(name=f"{p}facet", type=mujoco.mjtEq.mjEQ_TENDON,
                               objtype=mujoco.mjtObj.mjOBJ_TENDON, name1=f"{p}facet_gap")
        eq.data = [0.0, 1.0] + [0.0] * 10
        _soft(eq, spec)
        return
    if not (isinstance(joint.t1_facet, Polynomial) and isinstance(joint.c7_facet, Polynomial)):
        raise InputError("facets", "two circles or two polynomials (mixed facets are not supported)")
    _follower(spec, inferior, superior_body, joint, state, p, superior)


def _soft(eq: mujoco.MjsEquality, spec: mujoco.MjSpec) -> None:
    eq.solref = [2 * spec.option.timestep, 1.0]
    eq.solimp = _SOLIMP


def _follower(spec: mujoco.MjSpec, inferior: mujoco.MjsBody, moving: mujoco.MjsBody, joint: Joint,
              state: InitialState, p: str, superior: str) -> None:
    a = rot(joint.alpha)
    m0 = rot(joint.alpha + joint.gamma)
    mass, inertia = moving.mass, list(moving.inertia)
    # MuJoCo carries at most six joints per body: the first four on a contact body (of no mass but MuJoCo's least
    # moving one, CONTACT_BODY_FRACTION), the rest on the follower
    contact = inferior.add_body(name=f"{superior}_follower_contact", pos=to_mj(state.o3).tolist())
    contact.mass = CONTACT_BODY_FRACTION * mass
    contact.inertia = [CONTACT_BODY_FRACTION * i for i in inertia]
    contact.ipos = to_mj(state.contact - state.o3).tolist()
    contact.explicitinertial = True
    body = contact.add_body(name=f"{superior}_follower")
    body.mass = FOLLOWER_FRACTION * mass
    body.inertia = [FOLLOWER_FRACTION * i for i in inertia]
    body.ipos = list(moving.ipos)  # welded to the moving body: the same centre of mass
    body.explicitinertial = True
    anchor = to_mj(state.contact - state.o3).tolist()
    slide, hinge = mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE
    t1c, c7c = joint.t1_facet, joint.c7_facet
    s1 = t1c.f(joint.x23, 1)
    normal = a @ np.array([-s1, 1.0]) / math.hypot(1.0, s1)  # T1's outward normal at the initial contact
    axes = {"x23": (slide, to_mj(a @ [1.0, 0.0])), "y23": (slide, to_mj(a @ [0.0, 1.0])),
            "t1": (hinge, np.array([0.0, 1.0, 0.0])), "h": (slide, to_mj(normal)),
            "c7": (hinge, np.array([0.0, 1.0, 0.0])),
            "x32": (slide, -to_mj(m0 @ [1.0, 0.0])), "y32": (slide, -to_mj(m0 @ [0.0, 1.0]))}
    # seven joints for three planar degrees of freedom: armature keeps the mass matrix regular
    for tag in FOLLOWER_JOINTS:
        kind, axis = axes[tag]
        carrier = contact if tag in FOLLOWER_JOINTS[:4] else body
        armature = FOLLOWER_ARMATURE * (mass if kind == slide else inertia[1])
        carrier.add_joint(name=f"{p}facet_{tag}", type=kind, axis=axis.tolist(),
                          pos=anchor if kind == hinge else [0.0, 0.0, 0.0],
                          armature=armature * (GAP_CLOSED_ARMATURE if tag == "h" else 1.0))
    fit1, err1 = _angle_fit(t1c, joint.x23, 1.0)
    fit2, err2 = _angle_fit(c7c, joint.x32, -1.0)
    couplings = [("y23", "x23", _taylor(t1c, joint.x23)), ("t1", "x23", fit1),
                 ("c7", "x32", fit2), ("y32", "x32", _taylor(c7c, joint.x32))]
    for dep, ind, coef in couplings:
        eq = spec.add_equality(name=f"{p}facet_{dep}", type=mujoco.mjtEq.mjEQ_JOINT,
                               objtype=mujoco.mjtObj.mjOBJ_JOINT, name1=f"{p}facet_{dep}",
                               name2=f"{p}facet_{ind}")
        eq.data = coef + [0.0] * 7
        _soft(eq, spec)
    closed = spec.add_equality(name=f"{p}facet_h", type=mujoco.mjtEq.mjEQ_JOINT, objtype=mujoco.mjtObj.mjOBJ_JOINT,
                               name1=f"{p}facet_h")
    closed.data = [0.0] * 12  # h = 0: the facets in contact (bilateral)
    _soft(closed, spec)
    gap = spec.add_tendon(name=f"{p}facet_normal_gap", default=spec.find_default("facet"))
    gap.wrap_joint(f"{p}facet_h", 1.0)
    gap.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    gap.range = [0.0, NORMAL_GAP_RANGE]
    gap.solref_limit = [2 * spec.option.timestep, 1.0]
    gap.solimp_limit = _SOLIMP
    weld = spec.add_equality(name=f"{p}facet_weld", type=mujoco.mjtEq.mjEQ_WELD,
                             objtype=mujoco.mjtObj.mjOBJ_BODY, name1=superior,
                             name2=f"{superior}_follower")
    weld.data = [0.0] * 3 + [0.0] * 3 + [1.0, 0.0, 0.0, 0.0] + [1.0, 0.0]
    _soft(weld, spec)
    spec.add_numeric(name=f"{p}mjjoint_facet_fit", data=[FIT_HALF_RANGE, _rounded_up(err1), _rounded_up(err2)])


def _rounded_up(bound: float, digits: int = 2) -> float:
    """``bound`` rounded up to ``digits`` significant digits: a fit's largest error, whose later digits are round-off
    (they change with the LAPACK build), kept as the bound it is."""
    if not bound > 0.0:
        return bound
    step = 10.0 ** (math.floor(math.log10(bound)) - digits + 1)
    return float(f"{math.ceil(bound / step) * step:.{digits}g}")


def facet_equalities(model: mujoco.MjModel, prefix: str = "") -> list[int]:
    """Ids of the facet equalities of a level."""
    name = f"{prefix}facet"
    return [i for i in range(model.neq) if model.equality(i).name == name
            or model.equality(i).name.startswith(name + "_")]


def contact_gap(model: mujoco.MjModel, prefix: str = "") -> tuple[int, float, float]:
    """The tendon whose limit is a level's one-sided facet, with its limit ``side·(target − length) ≥ 0``.

    Returns ``(tendon id, target, side)``: for a follower (polynomial facets) ``facet_normal_gap``, whose length
    is the gap h itself (target 0, side −1, so the gap is h); for circular arcs ``facet_gap`` with the numeric
    ``mjjoint_facet_gap`` (the circles' centre distance and its side, :func:`_gap_limit`).
    """
    normal = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, f"{prefix}facet_normal_gap")
    if normal >= 0:
        return normal, 0.0, -1.0
    gap = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, f"{prefix}facet_gap")
    if gap < 0:
        raise SceneError(f"scene has no tendon '{prefix}facet_gap'")
    target, side = (float(v) for v in params.numeric(model, f"{prefix}mjjoint_facet_gap", 2))
    return gap, target, side


def closing_equality(model: mujoco.MjModel, prefix: str = "") -> int:
    """Id of the equality that holds a level's facets shut, released in contact mode: ``facet_h`` (h = 0) of a
    follower, ``facet`` (the centre distance) of circular arcs. Its constraint row's Jacobian is the gradient of
    :func:`contact_gap`'s tendon length, so its force f is the gap limit's −side·f (compression > 0)."""
    for name in (f"{prefix}facet_h", f"{prefix}facet"):
        eq = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, name)
        if eq >= 0:
            return eq
    raise SceneError(f"scene has no facet equality '{prefix}facet'")


def apply_facet_mode(model: mujoco.MjModel, mode: str, prefix: str = "") -> None:
    """Switch a compiled scene's facet to ``mode`` (``equality`` or ``contact``).

    In contact mode the equality that closes the facets (``facet`` of circular arcs, ``facet_h`` of a
    follower) is released and the limit of :func:`contact_gap`'s tendon set; a follower stays welded to
    C7 and keeps its couplings, and its gap slide gets the other slides' armature (:data:`GAP_CLOSED_ARMATURE`). A
    changed armature changes the constants MuJoCo derives from the mass matrix at ``qpos0`` (``dof_M0``, the inverse
    weights ``dof_invweight0``, ``body_invweight0``, ``tendon_invweight0`` that scale the constraints' softness), so
    they are computed again (``mj_setConst``), as the compiler would have with that armature.
    Call :func:`mujoco.mj_resetData` (or set ``data.eq_active``) afterwards.
    """
    if mode not in FACET_MODES:
        raise InputError("facet", f"one of {FACET_MODES}", mode)
    eqs = facet_equalities(model, prefix)
    gap, _, _ = contact_gap(model, prefix)
    if not eqs:
        raise SceneError(f"scene has no facet equality '{prefix}facet*'")
    closing = closing_equality(model, prefix)
    for i in eqs:
        model.eq_active0[i] = 1 if (mode == "equality" or i != closing) else 0
    model.tendon_limited[gap] = 1 if mode == "contact" else 0
    h = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{prefix}facet_h")
    if h >= 0:  # the gap slide's armature: GAP_CLOSED_ARMATURE times the other slides' while held closed
        slide = float(model.dof_armature[model.jnt_dofadr[model.joint(f"{prefix}facet_x23").id]])
        armature = slide * (GAP_CLOSED_ARMATURE if mode == "equality" else 1.0)
        if model.dof_armature[model.jnt_dofadr[h]] != armature:
            model.dof_armature[model.jnt_dofadr[h]] = armature
            mujoco.mj_setConst(model, mujoco.MjData(model))


def osculating_joint(joint: dict) -> dict:
    """A copy of a joint dict whose polynomial facets are replaced by their osculating
    circles at the initial contact (same units; the contact and tangency are kept)."""
    out = dict(joint)
    init = joint["initial"]
    new = {}
    for key, x in (("t1", init["x23"]), ("c7", init["x32"])):
        curve = parse_curve(joint["facets"][key], f"facets.{key}")
        if isinstance(curve, Circle):
            new[key] = curve.to_json()
            continue
        centre, radius, branch = osculating_circle(curve, float(x))
        new[key] = Circle(float(centre[0]), float(centre[1]), radius, branch).to_json()
    out["facets"] = new
    return out
