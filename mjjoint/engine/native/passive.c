/* The tissue forces as a plain passive-force callback (mujoco.set_mjcb_passive), called through ctypes.

   Scenes run on the engine plugin (plugin.c); this entry point is kept as the baseline the plugin
   is measured against (benchmarks/engine_speed.py, tests/engine/test_plugin.py) on a copy of a
   scene without its plugin instance. On a model that has the plugin it does nothing, so the
   forces are never added twice. Also exports the header version the library was built with
   (checked at load by mjjoint.native), and a monotonic clock for MuJoCo's timer callback. */
#define _POSIX_C_SOURCE 199309L
#include <time.h>

#include <mujoco/mujoco.h>

#include "tissue.h"

/* mjVERSION_HEADER of the headers this file was compiled against. */
MJJ_EXPORT int mjjoint_header_version(void);
/* The callback. Exported under a fixed name for ctypes. */
MJJ_EXPORT void mjjoint_passive(const mjModel* m, mjData* d);

/* A monotonic clock [us] for mujoco.set_mjcb_time: MuJoCo's stage timers (mjData.timer) count only while a
   timer callback is installed, and a Python one costs more than the short stages it would time
   (benchmarks/impact_speed.py --profile). */
MJJ_EXPORT mjtNum mjjoint_clock_us(void);

int mjjoint_header_version(void) { return mjVERSION_HEADER; }

mjtNum mjjoint_clock_us(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (mjtNum)t.tv_sec * 1e6 + (mjtNum)t.tv_nsec * 1e-3;
}

void mjjoint_passive(const mjModel* m, mjData* d) {
  int slot = m->nplugin ? mjjoint_plugin_slot() : -1;
  for (int i = 0; slot >= 0 && i < m->nplugin; i++) {
    if (m->plugin[i] == slot) return;
  }
  mjjIds ids; /* the baseline as it was: the numerics looked up by name at every evaluation */
  mjjoint_resolve_ids(m, NULL, &ids);
  mjjoint_tissue_forces(m, d, &ids, NULL);
}
