/* Registration interface between LAMMPS and a plugin shared object.
 *
 * The PyPI wheel does not ship LAMMPS' own `lammpsplugin.h`, so the structure is written
 * here from the LAMMPS developer documentation ("Writing plugins"): LAMMPS dlopen()s the
 * library, calls `lammpsplugin_init(lmp, handle, regfunc)`, and the plugin calls `regfunc`
 * once per style with a filled `lammpsplugin_t`. The layout must match LAMMPS' exactly. */
#ifndef FLOC_LAMMPSPLUGIN_API_H
#define FLOC_LAMMPSPLUGIN_API_H

extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);

typedef struct {
  const char *version;    // LAMMPS version the plugin was compiled for
  const char *style;      // "pair", "fix", ...
  const char *name;       // style name as used in input decks
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;    // styles constructed from (LAMMPS *) -- pair
    lammpsplugin_factory2 *v2;    // styles constructed from (LAMMPS *, narg, arg) -- fix
  } creator;
  void *handle;
} lammpsplugin_t;

typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
void lammpsplugin_init(void *lmp, void *handle, void *regfunc);
}

#endif
