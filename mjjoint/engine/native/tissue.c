/* Eq 2.1 of Eddy (1977) on MuJoCo tendons: mjjoint's tissue forces, shared by its two entry points.

   mjjoint_tissue_forces adds the tissue forces of an mjjoint scene to qfrc_passive. It is called
   by the engine plugin "mjjoint.tissue" (plugin.c, the way every scene runs) and by the plain
   passive callback mjjoint_passive (passive.c, the measured baseline of benchmarks/engine_speed.py).
   The parameter layout is the one mjjoint.scene.params writes and this file reads.

   The law (MODEL.md §5):  P(x, v) = A1 + A2 x + A3 x^2 + A4 x^3 + c(x) v,
     c = A5 x (x_xdot), A5 max(x, 0) (dissipative), 0 (off); optional slack rule. An axial element whose
     MJJ_TENDON_LAW kind is the ligament law through failure (law.h, MODEL.md §18) follows that law instead, its
     damage state x_max in its slot: the first evaluation after a step (the damage-commit flag of the plugin's
     advance callback) commits x_max <- max(x_max, x) there, at the accepted state.

   It returns at once for any model that has no numeric field "mjjoint_options" of the expected
   version (mjjoint_tissue_options).

   Element models (the scene's, in mjjoint_options; an element may state its own in MJJ_TENDON_LAW, so a component
   level can hold axial ligaments: each element is evaluated in its own model, MODEL.md §11)
     axial      x = kappa (L - L0), v = kappa dL/dt; tendon force -kappa P through the
                tendon Jacobian (with native springs carrying A2..A4 and an actuator A1,
                only the velocity term is added here).
     component  law per component of d = R - I in the frame of the inferior site
                (paper x = -site X axis, paper y = site Z axis); the paper's force pair:
                f = -sum_i u_i P_i e_i on the superior site, -f on the inferior site, and no
                couple from the turning of the inferior site's axes (MODEL.md 5a: the
                pair carries the couple R x f; on a moving inferior body, a chain level,
                this is docs/CHAIN.md's m'). The deflection rate does include that turning. The pairs
                enter qfrc_passive as one wrench per body (couples about its tree's centre of mass),
                summed over the elements and mapped through the bodies' dofs once a stage.

   Quasi-static mode (the plugin state's MJJ_QUASISTATIC mode == 1, layout.h): v = (x - x_prev) / dt, x_prev
   read from the element's slot of the plugin state; current deflections are always written back there.
   mjData.userdata belongs to the user: nothing here reads or writes it.

   The drives (load table, T1's pulse, the upper-neck hinges) are plugins of their own (drives.c): nothing here
   reads their tables or writes qfrc_applied.

   mjjoint_element_laws evaluates the same laws at the current state without applying anything
   (the run's outputs read the elements' forces from it: the forces the step applied).
*/
#include <math.h>
#include <stddef.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "law.h"
#include "layout.h"
#include "tissue.h"

static int site_of(const mjModel* m, int adr) {
  return m->wrap_type[adr] == mjWRAP_SITE ? m->wrap_objid[adr] : -1;
}

static void axial(const mjModel* m, mjData* d, int t, const mjjLaw* law, mjtNum* slot,
                  int qs, double dt, int native, int commit, mjtNum* law_out) {
  const mjtNum* u = law->user;
  double kappa = u[U_KAPPA];
  double x = kappa * (d->ten_length[t] - u[U_L0]);
  double v = (qs && slot) ? (x - slot[ES_XPREV0]) / dt : kappa * d->ten_velocity[t];
  mjtNum* state = slot ? slot + ES_XMAX : NULL;
  if (slot) slot[ES_XNOW0] = x;
  if (commit) mjj_law_commit(law, x, state);
  if (law_out) { /* the element's law force only, nothing applied */
    law_out[0] = mjj_law_force(law, x, v, state);
    return;
  }
  /* native springs carry Eq 2.1's elastic part (a law through failure has none: its force is all here) */
  double p = (native && law->kind == MJJ_LAW_EQ21) ? mjj_law_damping(law, x) * v : mjj_law_force(law, x, v, state);
  double f = -kappa * p;
  int adr = m->ten_J_rowadr[t];
  for (int i = 0; i < m->ten_J_rownnz[t]; i++) {
    d->qfrc_passive[m->ten_J_colind[adr + i]] += d->ten_J[adr + i] * f;
  }
}

/* One evaluation's workspace, shared between the elements: per body, its velocity (angular, then linear at its
   tree's centre of mass: the spatial velocity of its chain, made for every body in one pass from the root as
   MuJoCo's cvel) and the wrench its elements put on it (force, then couple about that centre of mass), mapped to the
   dofs once after the last element (apply_wrenches): the body chains are walked once a stage, not twice per element
   (MODEL.md 5a's force pair; the same generalized forces up to rounding). */
typedef struct {
  mjtNum* vel;     /* 6 per body (dynamic mode) */
  mjtNum* wrench;  /* 6 per body */
  int qs;          /* quasi-static mode: rates from the slots, dt */
  double dt;
} mjjWork;

static void cross3(mjtNum res[3], const mjtNum a[3], const mjtNum b[3]) {
  res[0] = a[1] * b[2] - a[2] * b[1];
  res[1] = a[2] * b[0] - a[0] * b[2];
  res[2] = a[0] * b[1] - a[1] * b[0];
}

static mjtNum dot3(const mjtNum a[3], const mjtNum b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Every body's spatial velocity: its parent's plus cdof x qvel of its own dofs (bodies follow their parents). */
static void body_velocities(const mjModel* m, const mjData* d, mjtNum* vel) {
  mju_zero(vel, 6);
  for (int b = 1; b < m->nbody; b++) {
    mjtNum* v = vel + 6 * b;
    mju_copy(v, vel + 6 * m->body_parentid[b], 6);
    for (int j = m->body_dofadr[b]; j < m->body_dofadr[b] + m->body_dofnum[b]; j++) {
      for (int c = 0; c < 6; c++) v[c] += d->cdof[6 * j + c] * d->qvel[j];
    }
  }
}

/* Force f at the point `offset` from the tree's centre of mass, added to a body's wrench (force, couple). */
static void add_force(mjtNum* wrench, const mjtNum f[3], const mjtNum offset[3]) {
  mjtNum couple[3];
  cross3(couple, offset, f);
  for (int c = 0; c < 3; c++) {
    wrench[c] += f[c];
    wrench[3 + c] += couple[c];
  }
}

/* The elements' wrenches into qfrc_passive: summed over each body's subtree (from the leaves), each dof gets cdof's
   linear part . force + its angular part . couple of its body's subtree (the transposed Jacobian of the centre of
   mass, where the couples are taken). */
static void apply_wrenches(const mjModel* m, mjData* d, mjtNum* wrench) {
  for (int b = m->nbody - 1; b > 0; b--) {
    mjtNum* w = wrench + 6 * b;
    for (int j = m->body_dofadr[b]; j < m->body_dofadr[b] + m->body_dofnum[b]; j++) {
      const mjtNum* cdof = d->cdof + 6 * j;
      d->qfrc_passive[j] += dot3(cdof + 3, w) + dot3(cdof, w + 3);
    }
    if (m->body_parentid[b] > 0) mju_addTo(wrench + 6 * m->body_parentid[b], w, 6);
  }
}

static void component(const mjModel* m, mjData* d, int t, const mjjLaw* law, mjtNum* slot, mjjWork* w,
                      mjtNum* law_out) {
  const mjtNum* u = law->user;
  int adr = m->tendon_adr[t];
  int s1 = site_of(m, adr), s2 = site_of(m, adr + m->tendon_num[t] - 1);
  if (s1 < 0 || s2 < 0) return;
  int qs = w->qs && slot;
  const mjtNum* mat = d->site_xmat + 9 * s1;
  mjtNum e[2][3] = {{-mat[0], -mat[3], -mat[6]}, {mat[2], mat[5], mat[8]}};
  const mjtNum *p1 = d->site_xpos + 3 * s1, *p2 = d->site_xpos + 3 * s2;
  int b1 = m->site_bodyid[s1], b2 = m->site_bodyid[s2];
  mjtNum r[3], off1[3], off2[3];
  const mjtNum *c1 = d->subtree_com + 3 * m->body_rootid[b1], *c2 = d->subtree_com + 3 * m->body_rootid[b2];
  for (int c = 0; c < 3; c++) {
    r[c] = p2[c] - p1[c];
    off1[c] = p1[c] - c1[c];
    off2[c] = p2[c] - c2[c];
  }
  mjtNum rdot[3] = {0, 0, 0}, omega[3] = {0, 0, 0};
  if (!qs) { /* relative velocity of the sites and angular velocity of the inferior site */
    const mjtNum *v1 = w->vel + 6 * b1, *v2 = w->vel + 6 * b2;
    mjtNum t1[3], t2[3];
    cross3(t1, v1, off1);
    cross3(t2, v2, off2);
    for (int c = 0; c < 3; c++) {
      rdot[c] = (v2[3 + c] + t2[c]) - (v1[3 + c] + t1[c]);
      omega[c] = v1[c];
    }
  }
  mjtNum f[3] = {0, 0, 0}; /* the force on the superior site */
  for (int i = 0; i < 2; i++) {
    double ui = u[U_UX + i];
    double x = ui * (dot3(r, e[i]) - u[U_IX + i]);
    double v;
    if (qs) {
      v = (x - slot[ES_XPREV0 + i]) / w->dt;
    } else {
      mjtNum exr[3];
      cross3(exr, e[i], r);
      v = ui * (dot3(rdot, e[i]) + dot3(omega, exr));
    }
    if (slot) slot[ES_XNOW0 + i] = x;
    if (law_out) { /* the component's law force only, nothing applied */
      law_out[i] = mjj_law_force(law, x, v, NULL);
      continue;
    }
    double g = -ui * mjj_law_force(law, x, v, NULL); /* along e_i */
    for (int c = 0; c < 3; c++) f[c] += g * e[i][c];
  }
  if (law_out) return;
  add_force(w->wrench + 6 * b2, f, off2);
  for (int c = 0; c < 3; c++) f[c] = -f[c];
  add_force(w->wrench + 6 * b1, f, off1);
}

/* Id of numeric prefix + name (-1: none, or a name too long for the buffer). */
static int numeric_id(const mjModel* m, const char* prefix, const char* name) {
  char full[256];
  size_t np = prefix ? strlen(prefix) : 0, nn = strlen(name);
  if (np + nn + 1 > sizeof(full)) return -1;
  memcpy(full, prefix ? prefix : "", np);
  memcpy(full + np, name, nn + 1);
  return mj_name2id(m, mjOBJ_NUMERIC, full);
}

void mjjoint_resolve_ids(const mjModel* m, const char* prefix, mjjIds* ids) {
  ids->options = numeric_id(m, prefix, MJJ_NUMERIC_OPTIONS);
}

/* The scene's options, or NULL where it is no mjjoint scene of this layout: tendon user rows of Eq 2.1's fields only
   or with the whole law block (a row that stops inside the block was built for another layout of it). */
const mjtNum* mjjoint_tissue_options(const mjModel* m, int id) {
  int rows = m->nuser_tendon;
  if (id < 0 || rows < U_COUNT || (rows > U_COUNT && rows < U_COUNT + TL_COUNT) || m->numeric_size[id] < O_COUNT) {
    return NULL;
  }
  const mjtNum* o = m->numeric_data + m->numeric_adr[id];
  return (int)o[O_VERSION] == MJJ_SCHEMA_VERSION ? o : NULL;
}

/* The element model of the element whose user row is u: its own (MJJ_TENDON_LAW's OWN_MODEL, in a scene whose rows
   have that block), else the scene's. */
static int element_model(const mjtNum* u, int scene_model, int has_law) {
  int own = has_law ? (int)u[U_COUNT + TL_OWN_MODEL] : OWN_SCENE;
  return own == OWN_SCENE ? scene_model : own - 1;
}

/* Every element of an mjjoint scene: its forces added to qfrc_passive, or (law_out != NULL) only its law
   forces written there, 2 per element in slot order (component: P_x, P_y; axial: P, 0). */
static void each_element(const mjModel* m, mjData* d, const mjtNum* o, mjtNum* state, mjtNum* law_out) {
  int model = (int)o[O_MODEL];
  mjjLaw law = {MJJ_LAW_EQ21, NULL, o[O_VEL_ENABLED] != 0.0 ? (int)o[O_VEL_FORM] : FORM_OFF, o[O_SLACK] != 0.0};
  int native = model == MODEL_AXIAL && o[O_NATIVE] != 0.0;
  mjjWork w = {NULL, NULL, 0, 0.0};
  mjtNum* qs = state ? state + TS_COUNT : NULL; /* MJJ_QUASISTATIC, then the slots */
  w.qs = qs && qs[QS_MODE] == 1.0 && qs[QS_DT] > 0.0;
  w.dt = w.qs ? qs[QS_DT] : 0.0;
  int has_law = m->nuser_tendon >= U_COUNT + TL_COUNT;
  int any_component = 0; /* whether an element follows the component model (its own or the scene's) */
  for (int t = 0; t < m->ntendon && !any_component; t++) {
    const mjtNum* u = m->tendon_user + t * m->nuser_tendon;
    if (u[U_ID] > 0.0) any_component = element_model(u, model, has_law) == MODEL_COMPONENT;
  }
  mj_markStack(d);
  if (any_component) {
    w.wrench = mj_stackAllocNum(d, 6 * m->nbody);
    mju_zero(w.wrench, 6 * m->nbody);
    if (!w.qs) {
      w.vel = mj_stackAllocNum(d, 6 * m->nbody);
      body_velocities(m, d, w.vel);
    }
  }
  /* the first evaluation after a step (plugin advance) is at the accepted state: its deflections enter the laws'
     states there (MODEL.md §18); quasi-static runs commit their converged steps themselves */
  int commit = qs && !w.qs && !law_out && qs[QS_COMMIT] == 1.0;
  if (commit) qs[QS_COMMIT] = 0.0;
  int k = 0;
  for (int t = 0; t < m->ntendon; t++) {
    const mjtNum* u = m->tendon_user + t * m->nuser_tendon;
    if (u[U_ID] <= 0.0) continue;
    mjtNum* slot = qs ? qs + QS_COUNT + ES_COUNT * k : NULL;
    mjtNum* out = law_out ? law_out + 2 * k : NULL;
    k++;
    law.user = u;
    law.kind = has_law ? (mjjLawKind)(int)u[U_COUNT + TL_KIND] : MJJ_LAW_EQ21;
    if (element_model(u, model, has_law) == MODEL_AXIAL) {
      if (out) out[1] = 0.0;
      axial(m, d, t, &law, slot, w.qs, w.dt, native, commit, out);
    } else {
      component(m, d, t, &law, slot, &w, out);
    }
  }
  if (any_component && !law_out) apply_wrenches(m, d, w.wrench);
  mj_freeStack(d);
}

void mjjoint_tissue_forces(const mjModel* m, mjData* d, const mjjIds* ids, mjtNum* state) {
  const mjtNum* o = mjjoint_tissue_options(m, ids->options);
  if (o) each_element(m, d, o, state, NULL);
}

/* Slot of the registered plugin (-1 if it is not registered): a model runs the tissue forces on the
   plugin if one of its instances m->plugin[i] is this slot. */
int mjjoint_plugin_slot(void) {
  int slot = -1;
  return mjp_getPlugin(MJJ_PLUGIN_NAME, &slot) ? slot : -1;
}

mjtNum* mjjoint_tissue_state(const mjModel* m, mjData* d) {
  int slot = mjjoint_plugin_slot();
  for (int i = 0; slot >= 0 && i < m->nplugin; i++) {
    if (m->plugin[i] == slot) return d->plugin_state + m->plugin_stateadr[i];
  }
  return NULL;
}

int mjjoint_element_laws(const mjModel* m, mjData* d, mjtNum* law_out) {
  int slot = mjjoint_plugin_slot(), instance = -1;
  for (int i = 0; slot >= 0 && i < m->nplugin && instance < 0; i++) {
    if (m->plugin[i] == slot) instance = i;
  }
  mjjIds ids;
  mjjoint_resolve_ids(m, instance >= 0 ? mj_getPluginConfig(m, instance, MJJ_ATTR_PREFIX) : NULL, &ids);
  const mjtNum* o = mjjoint_tissue_options(m, ids.options);
  if (!o) return -1;
  each_element(m, d, o, mjjoint_tissue_state(m, d), law_out);
  return 0;
}
