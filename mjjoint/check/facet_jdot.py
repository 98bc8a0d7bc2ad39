"""The velocity-product term J̇q̇ of a facet's gap tendon, which MuJoCo's constraints omit (issue 22, deliverable 4).

MuJoCo enforces a constraint row at the acceleration level as ``J q̈ = a_ref`` (softened), with
``a_ref = −b J q̇ − k r`` (``k = 1/(d_max τ ζ)²``, ``b = 2/(d_max τ)``, ``solref = (τ, ζ)``, ``d_max`` the
impedance's); the gap's true acceleration is ``J q̈ + J̇ q̇``. The missing ``J̇ q̇`` is absorbed by the constraint's
spring: in a steady state the constraint force is the right one (it supplies ``m_eff J̇q̇``) and the price is a gap of
``r_J = J̇q̇ (d_max τ ζ)²`` (docs/VALIDATION.md §7 measures it on the NBDL run against the soft constraint's whole gap).
"""

from __future__ import annotations

import mujoco
import numpy as np

from mjjoint.engine.exact_facets import JDOT_STEP, tendon_jdots

__all__ = ["JDOT_STEP", "gap_error_of_jdot", "tendon_jdot"]


def tendon_jdot(model: mujoco.MjModel, data: mujoco.MjData, tendon: int, scratch: mujoco.MjData | None = None
                ) -> float:
    """``J̇q̇`` of ``tendon`` [m/s² for a spatial tendon] at the state of ``data``
    (:func:`mjjoint.engine.exact_facets.tendon_jdots`: a central difference of :data:`JDOT_STEP` along ``q̇``;
    ``data`` is not changed; ``scratch`` a spare :class:`mujoco.MjData` of ``model``)."""
    return float(tendon_jdots(model, data, [tendon], scratch)[0])


def gap_error_of_jdot(jdot: float, solref: np.ndarray, solimp: np.ndarray) -> float:
    """The steady gap ``r_J = J̇q̇ (d_max τ ζ)²`` [m] that the missing term leaves (module docstring); ``solref``
    ``(τ, ζ)`` with τ > 0, ``solimp`` MuJoCo's five impedance numbers (``d_max`` the second)."""
    tau, zeta = float(solref[0]), float(solref[1])
    return jdot * (float(solimp[1]) * tau * zeta) ** 2
