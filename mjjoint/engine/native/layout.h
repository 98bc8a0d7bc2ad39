/* Every layout an mjjoint scene shares between Python and the compiled plugin: the one place each is stated.

   Each layout is an X-macro list, one X(C_NAME, python_name) entry per number, in order: the C side expands it
   into enums (below), and Python (mjjoint.layout) reads the same lists out of this file with a regular
   expression, so the two sides cannot drift apart. tests/engine/test_layout.py compares Python's reading with
   what the compiled library reports (mjjoint_layout_size, mjjoint_layout_name) and with what the law reads.

   A list may be edited (a field added, renamed, moved): both sides follow at the next build. Keep the form
   `#define MJJ_<LIST>(X) \` followed by one `X(NAME, name)` per line; Python refuses a file it cannot read.

   Lists
     MJJ_TENDON_USER       tendon_user of every element tendon (nuser_tendon >= its size; id > 0 marks an element)
     MJJ_TENDON_LAW        then, in a scene with a law other than Eq 2.1 or an element of its own element model
                           (nuser_tendon = both sizes), the element's law kind (MJJ_LAW_KIND; 0 = Eq 2.1 by A1..A5),
                           the parameters of the ligament law through failure (MODEL.md §18, SI) and the element's
                           own element model (MJJ_OWN_MODEL; 0 = the scene's, mjjoint_options); a scene whose user
                           rows stop before it is Eq 2.1 only, every element in the scene's model
     MJJ_OPTIONS           the numeric "mjjoint_options" (MJJ_SCHEMA_VERSION in its first number)
     MJJ_TISSUE_STATE      the plugin state of an "mjjoint.tissue" instance (mjData.plugin_state from
                           plugin_stateadr): the id of its options numeric, resolved when the mjData is made or reset;
     MJJ_QUASISTATIC       then the quasi-static mode (set by mjjoint.engine.quasistatic, 0: dynamic);
     MJJ_ELEMENT_SLOT      then one slot per tendon of the model (nstate is fixed before the compiler has filled
                           tendon_user): the element tendons use the first ones, in model order (previous and
                           current deflections; x_max, the damage state of a law through failure: the largest
                           deflection committed, MODEL.md §18).
                           mjData.userdata is the user's: the plugin neither reads nor writes it.
     MJJ_LOAD_TABLE_HEAD   the numeric "mjjoint_load_table": this head, then (site, body) per level
                           (MJJ_LOAD_LEVEL), t per row, (F13, F23, M3) per level per row (MJJ_LOAD_ROW)
     MJJ_PULSE_TABLE_HEAD  the numeric "mjjoint_pulse_table": this head (mode: MJJ_PULSE_MODE), then t x capacity,
                           then MJJ_PULSE_ROW x capacity
     MJJ_HINGE_LAW         each law block of the numeric "mjjoint_upper_neck" (one per upper-neck hinge)
     MJJ_LOAD_STATE, MJJ_PULSE_STATE, MJJ_HINGE_STATE
                           the plugin states of the drives "mjjoint.loads", "mjjoint.pulse", "mjjoint.hinge"
                           (drives.c): the address of the scene's tissue state (its quasi-static mode idles them;
                           -1: none) and the ids their config attributes name, resolved when the mjData is made or
                           reset; a hinge's arming and preload (set by the impact run, zero at reset)
     MJJ_ELEMENT_MODEL, MJJ_OWN_MODEL, MJJ_VELOCITY_FORM, MJJ_SLACK_MODE, MJJ_LAW_KIND, MJJ_PULSE_MODE: the codes
                           stored in the fields above
                           (value = position)
     MJJ_PROBLEM           the fields of the quasi-static kernel's problem struct mjjProblem (equilibrium.c), which
                           mjjoint.engine.equilibrium_kernel passes through ctypes: X(TYPE, field) with TYPE one of
                           INT, INT_PTR (const int*), NUM_PTR (const mjtNum*)
*/
#ifndef MJJOINT_LAYOUT_H_
#define MJJOINT_LAYOUT_H_

#define MJJ_SCHEMA_VERSION 1

/* Names of the numerics (mjjoint.scene.params, mjjoint.engine.load_table, mjjoint.scene.head_neck). */
#define MJJ_NUMERIC_OPTIONS "mjjoint_options"
#define MJJ_NUMERIC_LOAD_TABLE "mjjoint_load_table"
#define MJJ_NUMERIC_PULSE_TABLE "mjjoint_pulse_table"
#define MJJ_NUMERIC_UPPER_NECK "mjjoint_upper_neck"

#define MJJ_TENDON_USER(X) \
  X(ID, id) \
  X(KAPPA, kappa) \
  X(A1, A1) \
  X(A2, A2) \
  X(A3, A3) \
  X(A4, A4) \
  X(A5, A5) \
  X(INITMODE, initial_mode) \
  X(PRELOAD, preload) \
  X(SIGX, sign_x) \
  X(SIGY, sign_y) \
  X(SLACKMODE, slack_mode) \
  X(XTHR, slack_x) \
  X(PTHR, slack_p) \
  X(UX, u_x) \
  X(UY, u_y) \
  X(IX, I_x) \
  X(IY, I_y) \
  X(L0, L0)

#define MJJ_TENDON_LAW(X) \
  X(KIND, law_kind) \
  X(TOE, toe_end) \
  X(K, stiffness) \
  X(XY, yield) \
  X(FY, yield_force) \
  X(XF, failure) \
  X(FF, failure_force) \
  X(DECAY, decay) \
  X(BETA, rate_sensitivity) \
  X(RATE0, reference_strain_rate) \
  X(K0, toe_stiffness) \
  X(OWN_MODEL, element_model)

#define MJJ_OPTIONS(X) \
  X(VERSION, version) \
  X(MODEL, element_model) \
  X(VEL_ENABLED, velocity_enabled) \
  X(VEL_FORM, velocity_form) \
  X(SLACK, slack) \
  X(NATIVE, native_elastic)

#define MJJ_QUASISTATIC(X) \
  X(MODE, mode) \
  X(DT, dt) \
  X(COMMIT, damage_commit)

#define MJJ_ELEMENT_SLOT(X) \
  X(XPREV0, x_prev_0) \
  X(XPREV1, x_prev_1) \
  X(XNOW0, x_now_0) \
  X(XNOW1, x_now_1) \
  X(XMAX, x_max)

#define MJJ_LOAD_TABLE_HEAD(X) \
  X(ARMED, armed) \
  X(NLEVEL, levels) \
  X(NROW, rows)

#define MJJ_LOAD_LEVEL(X) \
  X(SITE, site) \
  X(BODY, body)

#define MJJ_LOAD_ROW(X) \
  X(F13, F13) \
  X(F23, F23) \
  X(M3, M3)

#define MJJ_PULSE_TABLE_HEAD(X) \
  X(ARMED, armed) \
  X(NROW, rows) \
  X(MODE, mode)

#define MJJ_PULSE_ROW(X) \
  X(AX, a_X) \
  X(AZ, a_Z) \
  X(C2, c2) \
  X(C3, c3)

/* One hinge law of the upper neck: this head, then MJJ_HINGE_POINTS x (M, theta) of flexion, then
   MJJ_HINGE_POINTS x (M, theta) of extension (the first flexion_points / extension_points used). */
#define MJJ_HINGE_POINTS 8
#define MJJ_HINGE_LAW(X) \
  X(FLEX_N, flexion_points) \
  X(EXT_N, extension_points) \
  X(DAMPING, damping) \
  X(TESTED, tested_moment)

#define MJJ_TISSUE_STATE(X) \
  X(RESOLVED, resolved) \
  X(ID_OPTIONS, id_options)

#define MJJ_LOAD_STATE(X) \
  X(RESOLVED, resolved) \
  X(TISSUE, tissue_state) \
  X(ID_TABLE, id_table)

#define MJJ_PULSE_STATE(X) \
  X(RESOLVED, resolved) \
  X(TISSUE, tissue_state) \
  X(ID_TABLE, id_table) \
  X(ACT_X, actuator_x) \
  X(ACT_Z, actuator_z) \
  X(ACT_ROT, actuator_rot) \
  X(BODY, body)

#define MJJ_HINGE_STATE(X) \
  X(RESOLVED, resolved) \
  X(TISSUE, tissue_state) \
  X(ID_LAW, id_law) \
  X(ACTUATOR, actuator) \
  X(ARMED, armed) \
  X(PRELOAD, preload)

#define MJJ_PULSE_MODE(X) \
  X(BASE, base) \
  X(INERTIAL, inertial)

#define MJJ_ELEMENT_MODEL(X) \
  X(COMPONENT, component) \
  X(AXIAL, axial)

/* An element's own element model: the scene's, or one of MJJ_ELEMENT_MODEL's (code = its code + 1). */
#define MJJ_OWN_MODEL(X) \
  X(SCENE, scene) \
  X(COMPONENT, component) \
  X(AXIAL, axial)

#define MJJ_VELOCITY_FORM(X) \
  X(OFF, off) \
  X(X_XDOT, x_xdot) \
  X(DISSIPATIVE, dissipative)

#define MJJ_SLACK_MODE(X) \
  X(NONE, none) \
  X(ROOT, root) \
  X(RAMP, ramp)

#define MJJ_LAW_KIND(X) \
  X(EQ21, eq21) \
  X(LIGAMENT_FAILURE, ligament_failure)

#define MJJ_PROBLEM(X) \
  X(INT, n) \
  X(INT_PTR, free) \
  X(INT, nlevel) \
  X(INT_PTR, load_body) \
  X(INT_PTR, load_site) \
  X(NUM_PTR, load_ft) \
  X(INT, neq) \
  X(INT_PTR, eq_rows) \
  X(INT_PTR, gap_closed) \
  X(INT_PTR, gap_tendon) \
  X(NUM_PTR, gap_side) \
  X(NUM_PTR, gap_target)

/* The enums: U_ID, ..., U_COUNT; O_VERSION, ..., O_COUNT; and so on (prefix per list). */
#define MJJ_ENUM_U(c, py) U_##c,
#define MJJ_ENUM_TL(c, py) TL_##c,
#define MJJ_ENUM_O(c, py) O_##c,
#define MJJ_ENUM_QS(c, py) QS_##c,
#define MJJ_ENUM_ES(c, py) ES_##c,
#define MJJ_ENUM_LT(c, py) LT_##c,
#define MJJ_ENUM_LL(c, py) LL_##c,
#define MJJ_ENUM_LR(c, py) LR_##c,
#define MJJ_ENUM_PT(c, py) PT_##c,
#define MJJ_ENUM_PR(c, py) PR_##c,
#define MJJ_ENUM_UN(c, py) UN_##c,
#define MJJ_ENUM_TS(c, py) TS_##c,
#define MJJ_ENUM_LS(c, py) LS_##c,
#define MJJ_ENUM_PS(c, py) PS_##c,
#define MJJ_ENUM_HS(c, py) HS_##c,
#define MJJ_ENUM_PM(c, py) PULSE_##c,
#define MJJ_ENUM_MODEL(c, py) MODEL_##c,
#define MJJ_ENUM_OWN(c, py) OWN_##c,
#define MJJ_ENUM_FORM(c, py) FORM_##c,
#define MJJ_ENUM_SLACK(c, py) SLACK_##c,
#define MJJ_ENUM_LAW(c, py) LAW_##c,
enum { MJJ_TENDON_USER(MJJ_ENUM_U) U_COUNT };
enum { MJJ_TENDON_LAW(MJJ_ENUM_TL) TL_COUNT };
enum { MJJ_OPTIONS(MJJ_ENUM_O) O_COUNT };
enum { MJJ_QUASISTATIC(MJJ_ENUM_QS) QS_COUNT };
enum { MJJ_ELEMENT_SLOT(MJJ_ENUM_ES) ES_COUNT };
enum { MJJ_LOAD_TABLE_HEAD(MJJ_ENUM_LT) LT_COUNT };
enum { MJJ_LOAD_LEVEL(MJJ_ENUM_LL) LL_COUNT };
enum { MJJ_LOAD_ROW(MJJ_ENUM_LR) LR_COUNT };
enum { MJJ_PULSE_TABLE_HEAD(MJJ_ENUM_PT) PT_COUNT };
enum { MJJ_PULSE_ROW(MJJ_ENUM_PR) PR_COUNT };
enum { MJJ_HINGE_LAW(MJJ_ENUM_UN) UN_COUNT };
enum { UN_ROW = UN_COUNT + 4 * MJJ_HINGE_POINTS };
enum { MJJ_TISSUE_STATE(MJJ_ENUM_TS) TS_COUNT };
enum { MJJ_LOAD_STATE(MJJ_ENUM_LS) LS_COUNT };
enum { MJJ_PULSE_STATE(MJJ_ENUM_PS) PS_COUNT };
enum { MJJ_HINGE_STATE(MJJ_ENUM_HS) HS_COUNT };
enum { MJJ_PULSE_MODE(MJJ_ENUM_PM) PULSE_COUNT };
enum { MJJ_ELEMENT_MODEL(MJJ_ENUM_MODEL) MODEL_COUNT };
enum { MJJ_OWN_MODEL(MJJ_ENUM_OWN) OWN_COUNT };
enum { MJJ_VELOCITY_FORM(MJJ_ENUM_FORM) FORM_COUNT };
enum { MJJ_SLACK_MODE(MJJ_ENUM_SLACK) SLACK_COUNT };
enum { MJJ_LAW_KIND(MJJ_ENUM_LAW) LAW_COUNT };

/* The lists by name, for mjjoint_layout_size / mjjoint_layout_name (layout.c) and the test of both sides. */
#define MJJ_LAYOUTS(L) \
  L(TENDON_USER) \
  L(TENDON_LAW) \
  L(OPTIONS) \
  L(QUASISTATIC) \
  L(ELEMENT_SLOT) \
  L(LOAD_TABLE_HEAD) \
  L(LOAD_LEVEL) \
  L(LOAD_ROW) \
  L(PULSE_TABLE_HEAD) \
  L(PULSE_ROW) \
  L(HINGE_LAW) \
  L(TISSUE_STATE) \
  L(LOAD_STATE) \
  L(PULSE_STATE) \
  L(HINGE_STATE) \
  L(PULSE_MODE) \
  L(ELEMENT_MODEL) \
  L(OWN_MODEL) \
  L(VELOCITY_FORM) \
  L(SLACK_MODE) \
  L(LAW_KIND) \
  L(PROBLEM)

#endif  /* MJJOINT_LAYOUT_H_ */
