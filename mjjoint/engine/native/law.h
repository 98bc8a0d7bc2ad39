/* mjjoint's tissue laws, one C unit apart from the drives: what an element's force is at a deflection x and
   a rate v. tissue.c measures x and v on the element tendons and applies -u P along them; the drives (load
   table, T1's pulse, the C0-C2 hinge) live elsewhere.

   Shape (for a second law kind)
     mjjLaw            one element's law: its kind (mjjLawKind), the element's constants (its tendon_user row,
                       laid out by MJJ_TENDON_USER in layout.h) and the scene's velocity form and slack switch.
     mjj_law_force     P(law, x, v, state): the force [N] at deflection x [m] and rate v [m/s]. `state` is the
                       element's own state (NULL for a law without one, as EQ21), for a law that remembers, e.g.
                       damage that stays once a ligament failed; a law with state reads and updates it there.
     mjj_law_damping   c(x), the velocity coefficient alone (the axial model whose native tendon springs carry
                       the elastic part adds only c(x) v).

   Kinds
     MJJ_LAW_EQ21      Eddy (1977) Eq 2.1 with MODEL.md §5's velocity forms and optional slack rule:
                       P = A1 + A2 x + A3 x^2 + A4 x^3 + c(x) v, c = A5 x (x_xdot), A5 max(x, 0)
                       (dissipative), 0 (off).
   A new kind (a toe-linear-yield-failure ligament law with damage, issue 24) adds an enumerator here, a case in
   each function of law.c, its constants to MJJ_TENDON_USER (with a field naming the kind, 0 = EQ21, so that
   existing scenes keep their meaning) and a count of its state numbers per element; its state then lives in the tissue plugin's state
   (mjData.plugin_state), never in userdata. EQ21 joints stay bit for bit what they are. */
#ifndef MJJOINT_LAW_H_
#define MJJOINT_LAW_H_

#include <mujoco/mujoco.h>

typedef enum { MJJ_LAW_EQ21 = 0 } mjjLawKind;

typedef struct {
  mjjLawKind kind;
  const mjtNum* user;  /* the element's tendon_user row (MJJ_TENDON_USER) */
  int form;            /* velocity form (MJJ_VELOCITY_FORM; FORM_OFF where the velocity term is off) */
  int slack;           /* 1: the slack rule of user[U_SLACKMODE] applies */
} mjjLaw;

/* The force P(x, v) of the element's law; state: its law state (NULL for kinds without one). */
double mjj_law_force(const mjjLaw* law, double x, double v, mjtNum* state);

/* The velocity coefficient c(x) alone. */
double mjj_law_damping(const mjjLaw* law, double x);

#endif  /* MJJOINT_LAW_H_ */
