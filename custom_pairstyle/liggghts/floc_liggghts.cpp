/* pair floc for LIGGGHTS 3.8: registration into a running instance, and the one fix external
 * call that LIGGGHTS' C library interface lacks.
 *
 * LIGGGHTS has no plugin loader, but its style factories are public maps (Force::pair_map,
 * Modify::fix_map). floc_liggghts_register() adds to them, in the instance it is given:
 *   pair_style floc, fix floc/history, fix floc/resistance
 * compiled from the same sources as the LAMMPS plugin (with -DFLOC_LIGGGHTS, see
 * floc_engine.h). floc_liggghts_set_callback() sets the force callback of a
 * `fix ID all external pf/callback N 1`, which library.h cannot reach.
 *
 * Both are plain C functions for ctypes (coupler/particles/liggghts_engine.py) and for the
 * `lmp-liggghts-floc` launcher (liggghts_main.cpp). */
#include "lammps.h"
#include "force.h"
#include "modify.h"
#include "fix_external.h"

#include "../fix_floc_history.h"
#include "../fix_floc_resistance.h"
#include "../pair_floc.h"

using namespace LAMMPS_NS;

/* Modify::fix_map is private in LIGGGHTS 3.8 (Force::pair_map is public). An explicit
   template instantiation may name a private member (C++17 [temp.explicit]/12), which gives
   us its pointer-to-member without touching LIGGGHTS' headers. */
using FixMap = std::map<std::string, Fix *(*) (LAMMPS *, int, char **)> *;
using FixMapMember = FixMap Modify::*;
template <FixMapMember Member> struct FixMapAccess {
  friend FixMapMember fix_map_member() { return Member; }
};
FixMapMember fix_map_member();
template struct FixMapAccess<&Modify::fix_map>;

static Pair *pair_floc_creator(LAMMPS *lmp)
{
  return new PairFloc(lmp);
}

static Fix *fix_floc_history_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixFlocHistory(lmp, narg, arg);
}

static Fix *fix_floc_resistance_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixFlocResistance(lmp, narg, arg);
}

// Returns 0 (the styles are known to the instance from now on).
extern "C" int floc_liggghts_register(void *handle)
{
  LAMMPS *lmp = static_cast<LAMMPS *>(handle);
  (*lmp->force->pair_map)["floc"] = &pair_floc_creator;
  (*(lmp->modify->*fix_map_member()))["floc/history"] = &fix_floc_history_creator;
  (*(lmp->modify->*fix_map_member()))["floc/resistance"] = &fix_floc_resistance_creator;
  return 0;
}

// 1 when `pair_style floc` is registered in this instance.
extern "C" int floc_liggghts_has_floc(void *handle)
{
  LAMMPS *lmp = static_cast<LAMMPS *>(handle);
  return lmp->force->pair_map->count("floc") ? 1 : 0;
}

typedef void (*FlocExternalCallback)(void *, bigint, int, int *, double **, double **);

// Sets the callback of fix external `fix_id`: 0 on success, -1 if there is no such fix,
// -2 if it is not a fix external.
extern "C" int floc_liggghts_set_callback(void *handle, const char *fix_id,
                                          FlocExternalCallback callback, void *caller)
{
  LAMMPS *lmp = static_cast<LAMMPS *>(handle);
  const int i = lmp->modify->find_fix(fix_id);
  if (i < 0) return -1;
  FixExternal *fix = dynamic_cast<FixExternal *>(lmp->modify->fix[i]);
  if (!fix) return -2;
  fix->set_callback(callback, caller);
  return 0;
}
