/* The layouts of layout.h as the compiled library sees them, for the test that Python reads the same
   (tests/engine/test_layout.py, through mjjoint.native.layout_of). */
#include <string.h>

#include "layout.h"
#include "tissue.h"

MJJ_EXPORT int mjjoint_layout_size(const char* list);
MJJ_EXPORT const char* mjjoint_layout_name(const char* list, int i);

#define MJJ_NAME(c, py) #py,
#define MJJ_NAMES(list) static const char* const names_##list[] = {MJJ_##list(MJJ_NAME) NULL};
MJJ_LAYOUTS(MJJ_NAMES)

/* The names of list `list` (e.g. "TENDON_USER"), NULL-terminated, or NULL for an unknown list. */
static const char* const* names_of(const char* list) {
#define MJJ_FIND(list_) if (!strcmp(list, #list_)) return names_##list_;
  MJJ_LAYOUTS(MJJ_FIND)
#undef MJJ_FIND
  return NULL;
}

/* Number of entries of list `list`, or -1 for an unknown list. */
int mjjoint_layout_size(const char* list) {
  const char* const* names = names_of(list);
  if (!names) return -1;
  int n = 0;
  while (names[n]) n++;
  return n;
}

/* Python name of entry i of list `list`, or NULL. */
const char* mjjoint_layout_name(const char* list, int i) {
  int n = mjjoint_layout_size(list);
  return (i >= 0 && i < n) ? names_of(list)[i] : NULL;
}
