"""Physics options of a scene: what the tissue plugin, native springs and actuators carry.

One function, :func:`element_rows`, computes every element tendon's parameter row
(:data:`mjjoint.scene.params.USER`) from a joint and its section 5.1 state; the scene
builder writes the rows into the MJCF, and :func:`configure` writes them (and the
matching native-spring and actuator fields) into a compiled model. So the split of
Eq 2.1 between MuJoCo's native polynomial tendon springs and the tissue plugin
is decided in one place and never double-counts (DESIGN.md §4):

=====================  ==============================  ===========================
element model, slack   native (spring + A1 actuator)   tissue plugin (C)
=====================  ==============================  ===========================
axial, no slack        A1 (actuator), A2..A4 (spring)  velocity term
axial, slack           nothing                          whole law with slack rule
component              nothing                          whole law, per component
=====================  ==============================  ===========================

The native spring force on a tendon of length L is ``−(a u + b u² + c u³)``,
``u = L − L0``. The law's tendon force is ``−κ P(κ u)``, so ``a = A2``,
``b = κ A3``, ``c = A4`` and the constant ``−κ A1`` is the actuator's bias.

A scene built without the ``A1_<tendon>`` actuators (chain scenes whose description's element model
has no native elasticity: :func:`mjjoint.scene.build.add_level`'s ``a1_actuator``) runs the axial model
without slack on the tissue plugin alone (the whole law, as the ligament test machine does): the
native split needs every element tendon's actuator (:func:`has_a1_actuators`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np

from mjjoint.model.joint import ELEMENT_MODELS, InitialState, Joint, initial_state
from mjjoint.scene import params
from mjjoint.scene.params import FORM_CODE, MODEL_CODE, NUSER, NUSER_LAW, OWN_MODEL_CODE, SLACK_CODE, L, U

__all__ = ["Options", "a1_actuator", "configure", "element_rows", "has_a1_actuators", "options_row"]


@dataclass(frozen=True)
class Options:
    """Physics options of a run (MODEL.md §5, DESIGN.md §3)."""

    element_model: str = "component"
    velocity_enabled: bool = True
    velocity_form: str = "dissipative"
    slack: bool = False

    @classmethod
    def of(cls, joint: Joint) -> Options:
        """The options the joint description states."""
        return cls(joint.element_model, joint.velocity_enabled, joint.velocity_form, joint.slack)

    @property
    def native_elastic(self) -> bool:
        """Whether native tendon springs carry A1..A4 (axial model without slack)."""
        return self.element_model == "axial" and not self.slack

    @property
    def form(self) -> str:
        """Effective velocity form (``off`` when disabled)."""
        return self.velocity_form if self.velocity_enabled else "off"


def options_row(opts: Options, *, native_elastic: bool | None = None) -> list[float]:
    """The ``mjjoint_options`` numeric (:data:`mjjoint.scene.params.OPTIONS`).

    ``native_elastic`` overrides :attr:`Options.native_elastic` (e.g. a model whose
    tissue plugin must carry the whole law, like the ligament test machine).
    """
    if opts.element_model not in ELEMENT_MODELS:
        raise ValueError(f"element_model must be one of {ELEMENT_MODELS}, got {opts.element_model!r}")
    native = opts.native_elastic if native_elastic is None else native_elastic
    return [params.SCHEMA_VERSION, MODEL_CODE[opts.element_model], float(opts.velocity_enabled),
            FORM_CODE[opts.velocity_form], float(opts.slack), float(native)]


def element_rows(joint: Joint, loads0: tuple[float, float, float]) -> tuple[np.ndarray, InitialState,
                                                                              InitialState]:
    """Parameter rows of the element tendons, shape (n, :data:`~mjjoint.scene.params.NUSER`), or (n,
    :data:`~mjjoint.scene.params.NUSER_LAW`) for a joint with a law through failure or an element of its own element
    model (the law's kind and parameters and the element's own model after the Eq 2.1 fields; MODEL.md §11, §18).

    Both element models' reference data are filled (I from the component-model
    initialisation, L0 from the axial one), so a compiled scene can switch models; an element of its own model
    keeps it in both (an element with a law through failure is axial); an axial joint with a law through failure
    runs axial only, and its I are the axial state's.

    Returns
    -------
    rows : ndarray (n, NUSER)
    component, axial : InitialState
        The section 5.1 states of both element models.
    """
    ax = initial_state(joint, loads0, "axial")
    axial_only = joint.has_failure_laws and joint.element_model == "axial"
    comp = ax if axial_only else initial_state(joint, loads0, "component")
    long = joint.has_failure_laws or joint.has_own_models
    rows = np.zeros((len(joint.elements), NUSER_LAW if long else NUSER))
    for i, e in enumerate(joint.elements):
        rule = joint.law(e).slack_rule if e.law is None else None
        row = rows[i]
        if long:
            row[L["element_model"]] = OWN_MODEL_CODE[e.element_model]
        if e.law is not None:
            params.write_law(row, e.law)
        row[U["id"]] = e.id
        row[U["kappa"]] = e.kappa
        row[U["A1"]:U["A5"] + 1] = e.constants
        row[U["initial_mode"]] = 0.0 if e.initial_force is None else 1.0
        row[U["preload"]] = e.initial_force or 0.0
        if e.signs:
            row[U["sign_x"]], row[U["sign_y"]] = e.signs
        if rule is not None:
            row[U["slack_mode"]] = SLACK_CODE[rule.mode]
            row[U["slack_x"]] = rule.x_off if rule.mode == "root" else rule.x_lo
            row[U["slack_p"]] = 0.0 if rule.mode == "root" else rule.p_lo
        row[U["u_x"]], row[U["u_y"]] = comp.signs[i]
        row[U["I_x"]], row[U["I_y"]] = comp.reference[i]
        # an element of its own component model has no axial state: its rest length is |I| (MODEL.md §8)
        row[U["L0"]] = float(np.hypot(*comp.reference[i])) if e.element_model == "component" else ax.rest_length[i]
    return rows, comp, ax


def a1_actuator(model, tendon: int) -> int:
    """Id of the constant-A1 actuator ``A1_<tendon name>`` of element tendon ``tendon`` (−1: the scene has none)."""
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"A1_{model.tendon(tendon).name}")


def has_a1_actuators(model) -> bool:
    """Whether every element tendon of ``model`` has its A1 actuator (what the native split needs)."""
    return all(a1_actuator(model, t) >= 0 for t in params.element_tendons(model))


def configure(model, joint: Joint, opts: Options, loads0: tuple[float, float, float], prefix: str = ""
              ) -> np.ndarray:
    """Write ``opts`` and the element rows for ``loads0`` into a compiled scene model.

    ``prefix`` selects a chain level's tendons (:func:`mjjoint.scene.params.level_tendons`).
    Returns the rows written (n, NUSER).
    """
    run = replace(joint, element_model=opts.element_model)
    if any(e.law is not None and model != "axial" for e, model in zip(joint.elements, run.element_models,
                                                                        strict=True)):
        raise ValueError("an element with a law through failure runs in the axial element model only: the run's, "
                         "or its own (MODEL.md §18)")
    if opts.slack and any(e.law is None and joint.law(e).slack_rule is None for e in joint.elements):
        raise ValueError("slack requested but an element's law has no slack rule")
    rows, _, _ = element_rows(joint, loads0)
    scene_native = opts.native_elastic and has_a1_actuators(model)
    params.set_numeric(model, "mjjoint_options", options_row(opts, native_elastic=scene_native))
    for row, t, own in zip(rows, params.level_tendons(model, prefix), run.element_models, strict=True):
        model.tendon_user[t] = 0.0  # a chain whose other levels have laws through failure: law kind 0 (Eq 2.1)
        model.tendon_user[t, :len(row)] = row
        kappa = row[U["kappa"]]
        a1, a2, a3, a4 = row[U["A1"]:U["A4"] + 1]
        native = scene_native and own == "axial"  # an element of its own component model has no native spring
        model.tendon_stiffness[t] = a2 if native else 0.0
        model.tendon_stiffnesspoly[t] = (kappa * a3, a4) if native else (0.0, 0.0)
        model.tendon_lengthspring[t] = row[U["L0"]]
        act = a1_actuator(model, t)
        if act >= 0:
            model.actuator_biasprm[act, 0] = -kappa * a1 if native else 0.0
    return rows
