/* Compiled residual of mjjoint's quasi-static equilibrium (MODEL.md §9) and its coloured differences.

   Called through ctypes by mjjoint.engine.equilibrium_kernel for mjjoint.engine.quasistatic. Per load step the
   unknowns are the free joint positions q and the multipliers lambda of the facet constraints:

     r = [ (qfrc_passive + qfrc_actuator + Q_load + J^T lambda)[free],  c ],

   with J, c the rows of the facet equalities (efc_J, efc_pos) and, in contact mode, of the closed
   facet-gap limits (-side * ten_J, side * (target - ten_length)). Q_load: the loads (force, torque,
   MuJoCo frame) applied at each level's load site with mj_applyFT, at the current kinematics.

   The position stage is what the residual needs of mj_forward (mj_kinematics, mj_comPos,
   mj_tendon, mj_transmission, mj_makeConstraint, mj_passive with the compiled tissue law,
   mj_fwdActuation): no mass matrix, no constraint solver.

   Everything lives in the caller's mjModel/mjData and the problem description: no globals, so
   several threads may run it on their own mjData.
*/
#include <string.h>

#include <mujoco/mujoco.h>

#include "layout.h"

#define MJJ_EXPORT __attribute__((visibility("default")))

/* The problem, fields as MJJ_PROBLEM of layout.h lists them (mjjoint.engine.equilibrium_kernel builds the same
   ctypes.Structure from that list):
     n            free dofs (1-dof joints: qpos address = dof address); free (n,)
     nlevel       levels; load_body, load_site (nlevel,): each level's load site and its body;
                  load_ft (nlevel, 6): force, torque in the MuJoCo frame
     neq          equality rows; eq_rows (neq,): rows of efc_J / efc_pos
     gap_closed   (nlevel,) 1 where the facet gap is a constraint (contact mode); gap_tendon, gap_side,
                  gap_target (nlevel,) */
#define MJJ_T_INT int
#define MJJ_T_INT_PTR const int*
#define MJJ_T_NUM_PTR const mjtNum*
#define MJJ_PROBLEM_FIELD(type, name) MJJ_T_##type name;
typedef struct {
  MJJ_PROBLEM(MJJ_PROBLEM_FIELD)
} mjjProblem;

/* sizeof(mjjProblem), for the test that the ctypes.Structure built from MJJ_PROBLEM has the same layout. */
MJJ_EXPORT int mjjoint_problem_size(void);
int mjjoint_problem_size(void) { return (int)sizeof(mjjProblem); }

MJJ_EXPORT int mjjoint_qs_residual(const mjModel* m, mjData* d, const mjjProblem* p, const mjtNum* q,
                                   const mjtNum* lam, mjtNum* res, mjtNum* cjac);
MJJ_EXPORT int mjjoint_qs_differences(const mjModel* m, mjData* d, const mjjProblem* p, const mjtNum* q,
                                      const mjtNum* lam, const mjtNum* base, int ngroup, const mjtNum* dirs,
                                      mjtNum scale, mjtNum* out);

static int rows_of(const mjjProblem* p) {
  int rows = p->neq;
  if (p->gap_closed) {
    for (int k = 0; k < p->nlevel; k++) rows += p->gap_closed[k] != 0;
  }
  return rows;
}

static void position_stage(const mjModel* m, mjData* d) {
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_tendon(m, d);
  mj_transmission(m, d);
  mj_makeConstraint(m, d);
  mj_passive(m, d);
  mj_fwdActuation(m, d);
}

/* Residual at q into res (n + rows); the constraint rows (rows, nv) into cjac unless NULL.
   Returns the number of constraint rows, or -1 if an equality row is out of range. */
int mjjoint_qs_residual(const mjModel* m, mjData* d, const mjjProblem* p, const mjtNum* q,
                        const mjtNum* lam, mjtNum* res, mjtNum* cjac) {
  int nv = m->nv, n = p->n;
  for (int i = 0; i < n; i++) d->qpos[p->free[i]] = q[i];
  position_stage(m, d);
  for (int r = 0; r < p->neq; r++) {
    if (p->eq_rows[r] < 0 || p->eq_rows[r] >= d->nefc) return -1;
  }
  mj_markStack(d);
  mjtNum* force = mj_stackAllocNum(d, nv);
  mjtNum* row = mj_stackAllocNum(d, nv);
  for (int i = 0; i < nv; i++) force[i] = d->qfrc_passive[i] + d->qfrc_actuator[i];
  for (int k = 0; k < p->nlevel; k++) {
    const mjtNum* ft = p->load_ft + 6 * k;
    int loaded = 0;
    for (int c = 0; c < 6; c++) loaded |= ft[c] != 0.0;
    if (loaded) mj_applyFT(m, d, ft, ft + 3, d->site_xpos + 3 * p->load_site[k], p->load_body[k], force);
  }
  int r = 0;
  for (; r < p->neq; r++) {
    const mjtNum* jr = d->efc_J + (size_t)p->eq_rows[r] * nv;
    mju_addToScl(force, jr, lam[r], nv);
    res[n + r] = d->efc_pos[p->eq_rows[r]];
    if (cjac) mju_copy(cjac + (size_t)r * nv, jr, nv);
  }
  for (int k = 0; p->gap_closed && k < p->nlevel; k++) {
    if (!p->gap_closed[k]) continue;
    int t = p->gap_tendon[k], adr = m->ten_J_rowadr[t];
    mju_zero(row, nv);
    for (int i = 0; i < m->ten_J_rownnz[t]; i++) {
      row[m->ten_J_colind[adr + i]] = -p->gap_side[k] * d->ten_J[adr + i];
    }
    mju_addToScl(force, row, lam[r], nv);
    res[n + r] = p->gap_side[k] * (p->gap_target[k] - d->ten_length[t]);
    if (cjac) mju_copy(cjac + (size_t)r * nv, row, nv);
    r++;
  }
  for (int i = 0; i < n; i++) res[i] = force[p->free[i]];
  mj_freeStack(d);
  return r;
}

/* Forward differences of the residual along each of ngroup directions dirs (ngroup, n):
   out[g] = scale * (r(q + dirs[g]) - base), each row of length n + rows, with base = r(q).
   Leaves the data at q + dirs[ngroup - 1]. Returns the rows, or -1 (see mjjoint_qs_residual). */
int mjjoint_qs_differences(const mjModel* m, mjData* d, const mjjProblem* p, const mjtNum* q,
                           const mjtNum* lam, const mjtNum* base, int ngroup, const mjtNum* dirs, mjtNum scale,
                           mjtNum* out) {
  int n = p->n, size = n + rows_of(p);
  mj_markStack(d);
  mjtNum* qp = mj_stackAllocNum(d, n);
  int rows = 0;
  for (int g = 0; g < ngroup && rows >= 0; g++) {
    const mjtNum* dir = dirs + (size_t)g * n;
    mjtNum* plus = out + (size_t)g * size;
    for (int i = 0; i < n; i++) qp[i] = q[i] + dir[i];
    rows = mjjoint_qs_residual(m, d, p, qp, lam, plus, NULL);
    for (int i = 0; i < size; i++) plus[i] = scale * (plus[i] - base[i]);
  }
  mj_freeStack(d);
  return rows;
}
