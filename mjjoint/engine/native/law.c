/* The tissue laws of law.h (its comment describes the shape). */
#include "law.h"

#include "layout.h"

static double eq21_damping(const mjtNum* u, double x, int form) {
  switch (form) {
    case FORM_X_XDOT: return u[U_A5] * x;
    case FORM_DISSIPATIVE: return x > 0.0 ? u[U_A5] * x : 0.0;
    default: return 0.0;
  }
}

static double eq21_elastic(const mjtNum* u, double x) {
  return u[U_A1] + x * (u[U_A2] + x * (u[U_A3] + x * u[U_A4]));
}

/* Eq 2.1 with the optional slack rule (MODEL.md §5). */
static double eq21_force(const mjtNum* u, double x, double v, int form, int slack) {
  double c = eq21_damping(u, x, form);
  if (!slack) return eq21_elastic(u, x) + c * v;
  double pe;
  switch ((int)u[U_SLACKMODE]) {
    case SLACK_ROOT:
      if (x < u[U_XTHR]) return 0.0;
      pe = eq21_elastic(u, x);
      break;
    case SLACK_RAMP:
      if (x <= 0.0) return 0.0;
      pe = x < u[U_XTHR] ? u[U_PTHR] * x / u[U_XTHR] : eq21_elastic(u, x);
      break;
    default:
      pe = eq21_elastic(u, x);
  }
  double p = pe + c * v;
  return p > 0.0 ? p : 0.0;
}

double mjj_law_force(const mjjLaw* law, double x, double v, mjtNum* state) {
  (void)state;
  switch (law->kind) {
    case MJJ_LAW_EQ21:
    default:
      return eq21_force(law->user, x, v, law->form, law->slack);
  }
}

double mjj_law_damping(const mjjLaw* law, double x) {
  switch (law->kind) {
    case MJJ_LAW_EQ21:
    default:
      return eq21_damping(law->user, x, law->form);
  }
}
