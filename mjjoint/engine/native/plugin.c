/* The engine plugin "mjjoint.tissue": Eq 2.1's tissue forces (tissue.c) with the passive-force capability; the
   library registers the drives' plugins beside it (drives.c).

   A scene declares it in its MJCF,

     <extension><plugin plugin="mjjoint.tissue"><instance name="tissue"/></plugin></extension>

   so that MuJoCo adds the tissue forces in mj_passive wherever the scene runs (mj_step, mujoco.rollout
   and mujoco.batch threads, the viewer, simulate), and a host without the plugin refuses the scene with
   MuJoCo's "unknown plugin" error instead of running it without tissue.

   The library registers the plugin when it is loaded (mjPLUGIN_LIB_INIT): by mjjoint.native at
   `import mjjoint` through mj_loadPluginLibrary, or by simulate from its mujoco_plugin directory.
   It was compiled against one MuJoCo's headers (mjModel/mjData layouts change between releases), so
   under another MuJoCo it warns and registers nothing.

   The instance's state (nstate, layout.h) holds the id of the model's numeric "mjjoint_options" (MJJ_TISSUE_STATE),
   resolved by name once, when MuJoCo makes or resets the mjData (mj_makeData, mj_resetData), so that no stage
   looks up a name; then the quasi-static mode and the damage-commit flag that the advance callback sets after
   every step (MJJ_QUASISTATIC) and one slot of deflections and damage state per tendon
   (MJJ_ELEMENT_SLOT; the elements use the first ones), zeroed at reset (dynamic mode). They are numbers in mjData.plugin_state, which mj_copyData, pickling and
   mujoco.rollout's states carry as they are: no pointer (plugin data) that a copied mjData could carry into
   another process. A state that holds none (TS_RESOLVED != 1, e.g. set to zeros from outside) is resolved again
   at the next stage. Everything else it reads is in the mjModel (the parameters) and everything it writes is in the
   mjData (qfrc_passive, its own state; never qfrc_applied or userdata):
   with one mjData per thread it is thread-safe. The config attribute "prefix" (MJJ_ATTR_PREFIX) names the prefix of
   the numerics of a neck attached into another model (mjjoint.scene.attach); without it the names are plain. A model whose compile declares the plugin but carries no
   mjjoint parameters fails to compile (init returns -1). */
#include <mujoco/mujoco.h>

#include "drives.h"
#include "tissue.h"

static int tissue_nstate(const mjModel* m, int instance) {
  (void)instance;
  return TS_COUNT + QS_COUNT + ES_COUNT * m->ntendon;
}

static void ids_to_state(const mjjIds* ids, mjtNum* state) {
  state[TS_RESOLVED] = 1.0;
  state[TS_ID_OPTIONS] = ids->options;
}

/* The instance's name prefix (config attribute MJJ_ATTR_PREFIX; "" without one). */
static const char* prefix_of(const mjModel* m, int instance) {
  const char* prefix = mj_getPluginConfig(m, instance, MJJ_ATTR_PREFIX);
  return prefix ? prefix : "";
}

static int tissue_init(const mjModel* m, mjData* d, int instance) {
  mjjIds ids;
  mjjoint_resolve_ids(m, prefix_of(m, instance), &ids);
  if (!mjjoint_tissue_options(m, ids.options)) {
    mju_warning("%s: not an mjjoint scene: no custom numeric '%s%s' of schema version %d with tendon user data "
                "of %d numbers (Eq 2.1) or at least %d (with the law block; %d here: a scene of another mjjoint "
                "version is rebuilt from its JSON)", MJJ_PLUGIN_NAME, prefix_of(m, instance),
                MJJ_NUMERIC_OPTIONS, MJJ_SCHEMA_VERSION, U_COUNT, U_COUNT + TL_COUNT, m->nuser_tendon);
    return -1;
  }
  ids_to_state(&ids, d->plugin_state + m->plugin_stateadr[instance]);
  return 0;
}

static void tissue_reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)plugin_data;
  mjjIds ids;
  mjjoint_resolve_ids(m, prefix_of(m, instance), &ids);
  ids_to_state(&ids, plugin_state);
  mju_zero(plugin_state + TS_COUNT, m->plugin_statenum[instance] - TS_COUNT); /* dynamic mode, slots at 0 */
}

static void tissue_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  if (!(capability_bit & mjPLUGIN_PASSIVE)) return;
  for (int i = 0; i < instance; i++) { /* one set of forces however many instances are declared */
    if (m->plugin[i] == m->plugin[instance]) return;
  }
  mjtNum* state = d->plugin_state + m->plugin_stateadr[instance];
  mjjIds ids;
  if (state[TS_RESOLVED] != 1.0) {
    mjjoint_resolve_ids(m, prefix_of(m, instance), &ids);
    ids_to_state(&ids, state);
  } else {
    ids.options = (int)state[TS_ID_OPTIONS];
  }
  mjjoint_tissue_forces(m, d, &ids, state);
}

/* After a step: the next evaluation, at the accepted state, commits the laws' states (tissue.c, MODEL.md §18). */
static void tissue_advance(const mjModel* m, mjData* d, int instance) {
  d->plugin_state[m->plugin_stateadr[instance] + TS_COUNT + QS_COMMIT] = 1.0;
}

mjPLUGIN_LIB_INIT(mjjoint_tissue) {
  if (mj_version() != mjVERSION_HEADER) {
    mju_warning("mjjoint.tissue: built for MuJoCo headers %d but MuJoCo %d is running; not registered "
                "(reinstall mjjoint to rebuild it)", mjVERSION_HEADER, mj_version());
    return;
  }
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = MJJ_PLUGIN_NAME;
  plugin.capabilityflags = mjPLUGIN_PASSIVE;
  static const char* attributes[] = {MJJ_ATTR_PREFIX};
  plugin.nattribute = sizeof(attributes) / sizeof(attributes[0]);
  plugin.attributes = attributes;
  plugin.nstate = tissue_nstate;
  plugin.init = tissue_init;
  plugin.reset = tissue_reset;
  plugin.compute = tissue_compute;
  plugin.advance = tissue_advance;
  mjp_registerPlugin(&plugin);
  mjjoint_register_drives();
}
