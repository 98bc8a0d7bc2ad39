/* The tissue laws of law.h (its comment describes the shape). */
#include "law.h"

#include <math.h>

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

/* The intact envelope E(x) of the law through failure (MODEL.md §18); f: the element's MJJ_TENDON_LAW row. */
static double failure_envelope(const mjtNum* f, double x) {
  double xt = f[TL_TOE], k = f[TL_K], k0 = f[TL_K0], xy = f[TL_XY], fy = f[TL_FY], xf = f[TL_XF];
  if (x <= 0.0) return 0.0;
  if (x <= xt) return k0 * x + (k - k0) * x * x / (2.0 * xt);
  if (x <= xy) return k * (x - 0.5 * xt) + 0.5 * k0 * xt;
  if (x <= xf) {
    double d = xf - xy, s = (x - xy) / d, df = f[TL_FF] - fy;
    return fy + df * (3.0 * s * s - 2.0 * s * s * s) + k * d * (s - 2.0 * s * s + s * s * s);
  }
  return f[TL_FF];
}

/* s(rate) g(max(x_max, x)) E(x); the strain rate v / L0 (0 where the velocity term is off). */
static double failure_force(const mjtNum* u, double x, double v, int form, const mjtNum* state) {
  const mjtNum* f = u + U_COUNT;
  double reached = state && state[0] > x ? state[0] : x;
  double past = reached > f[TL_XF] ? (reached - f[TL_XF]) / f[TL_DECAY] : 0.0;
  double rate = form == FORM_OFF ? 0.0 : v / u[U_L0];
  double s = rate > f[TL_RATE0] ? 1.0 + f[TL_BETA] * log(rate / f[TL_RATE0]) : 1.0;
  return s * exp(-past * past) * failure_envelope(f, x);
}

double mjj_law_force(const mjjLaw* law, double x, double v, mjtNum* state) {
  switch (law->kind) {
    case MJJ_LAW_LIGAMENT_FAILURE:
      return failure_force(law->user, x, v, law->form, state);
    case MJJ_LAW_EQ21:
    default:
      return eq21_force(law->user, x, v, law->form, law->slack);
  }
}

void mjj_law_commit(const mjjLaw* law, double x, mjtNum* state) {
  if (law->kind == MJJ_LAW_LIGAMENT_FAILURE && state && x > state[0]) state[0] = x;
}

double mjj_law_damping(const mjjLaw* law, double x) {
  switch (law->kind) {
    case MJJ_LAW_LIGAMENT_FAILURE:
      return 0.0;
    case MJJ_LAW_EQ21:
    default:
      return eq21_damping(law->user, x, law->form);
  }
}
