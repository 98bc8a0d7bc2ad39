/* mjjoint's tissue laws, one C unit apart from the drives: what an element's force is at a deflection x and
   a rate v. tissue.c measures x and v on the element tendons and applies -u P along them; the drives (load
   table, T1's pulse, the C0-C2 hinge) live elsewhere.

   Shape (for a second law kind)
     mjjLaw            one element's law: its kind (mjjLawKind), the element's constants (its tendon_user row,
                       laid out by MJJ_TENDON_USER in layout.h) and the scene's velocity form and slack switch.
     mjj_law_force     P(law, x, v, state): the force [N] at deflection x [m] and rate v [m/s]. `state` is the
                       element's own state (NULL for a law without one, as EQ21), for a law that remembers, e.g.
                       damage that stays once a ligament failed; mjj_law_force only reads it.
     mjj_law_commit    an accepted state's deflection x enters the element's state (nothing for a law without one).
     mjj_law_damping   c(x), the velocity coefficient alone (the axial model whose native tendon springs carry
                       the elastic part adds only c(x) v).

   Kinds (MJJ_LAW_KIND in layout.h; an element's kind is its TENDON_LAW law_kind, EQ21 in a scene whose user rows
   stop before MJJ_TENDON_LAW)
     MJJ_LAW_EQ21      Eddy (1977) Eq 2.1 with MODEL.md §5's velocity forms and optional slack rule:
                       P = A1 + A2 x + A3 x^2 + A4 x^3 + c(x) v, c = A5 x (x_xdot), A5 max(x, 0)
                       (dissipative), 0 (off).
     MJJ_LAW_LIGAMENT_FAILURE
                       the ligament law through failure (MODEL.md §18): P = s(v / L0) g(max(x_max, x)) E(x) with
                       the toe, linear, traumatic and post-failure envelope E, the damage factor g and the rate
                       factor s (1 where the velocity term is off); its parameters the element's MJJ_TENDON_LAW
                       row. Its state is x_max (the element slot's x_max, in the plugin state, never userdata):
                       mjj_law_force reads it; the tissue forces commit x_max <- max(x_max, x) at an accepted
                       state (tissue.c). With state NULL (no memory: the plain callback) x_max is x itself.
                       Its slack is its own (E = 0 for x <= 0): the scene's slack switch does not apply. */
#ifndef MJJOINT_LAW_H_
#define MJJOINT_LAW_H_

#include <mujoco/mujoco.h>

#include "layout.h"

typedef enum { MJJ_LAW_EQ21 = LAW_EQ21, MJJ_LAW_LIGAMENT_FAILURE = LAW_LIGAMENT_FAILURE } mjjLawKind;

typedef struct {
  mjjLawKind kind;
  const mjtNum* user;  /* the element's tendon_user row (MJJ_TENDON_USER, then MJJ_TENDON_LAW where it has one) */
  int form;            /* velocity form (MJJ_VELOCITY_FORM; FORM_OFF where the velocity term is off) */
  int slack;           /* 1: the slack rule of user[U_SLACKMODE] applies */
} mjjLaw;

/* The force P(x, v) of the element's law; state: its law state (NULL for kinds without one). */
double mjj_law_force(const mjjLaw* law, double x, double v, mjtNum* state);

/* The deflection x of an accepted state enters the law's state (a law through failure: x_max <- max(x_max, x)). */
void mjj_law_commit(const mjjLaw* law, double x, mjtNum* state);

/* The velocity coefficient c(x) alone (0 for a law through failure: it has no Eq 2.1 velocity term). */
double mjj_law_damping(const mjjLaw* law, double x);

#endif  /* MJJOINT_LAW_H_ */
