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
 * Both are plain C functions for ctypes (coupler/particles/liggghts_instance.py) and for the
 * `lmp_liggghts_floc` launcher (liggghts_floc_main.cpp). */
#include "lammps.h"
#include "force.h"
#include "modify.h"
#include "fix_external.h"
#include "pair.h"
#include "update.h"

#include "../floc_styles.h"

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

// The step at which Update::atime was last set (library.h exports atime but not this).
extern "C" int64_t floc_liggghts_atimestep(void *handle)
{
  return static_cast<LAMMPS *>(handle)->update->atimestep;
}

// Changes the time step between runs as LAMMPS' `timestep` command does today: the elapsed
// time is booked at the old step, and every fix and the pair style take the new one.
// LIGGGHTS 3.8's `timestep` only sets Update::dt, which a run started with `pre no` never
// hands to fix nve/sphere (it keeps the old step) and which shifts Update::atime.
extern "C" void floc_liggghts_set_timestep(void *handle, double dt)
{
  LAMMPS *lmp = static_cast<LAMMPS *>(handle);
  lmp->update->update_time();
  lmp->update->dt = dt;
  lmp->update->timestep_set = true;
  if (lmp->force->pair) lmp->force->pair->reset_dt();
  for (int i = 0; i < lmp->modify->nfix; i++) lmp->modify->fix[i]->reset_dt();
}

// Sets the simulation time (LIGGGHTS 3.8's restart files do not keep it; LAMMPS' do).
extern "C" void floc_liggghts_set_time(void *handle, double t)
{
  LAMMPS *lmp = static_cast<LAMMPS *>(handle);
  lmp->update->atime = t;
  lmp->update->atimestep = lmp->update->ntimestep;
}

// Lets the values written into a new fix's per-atom arrays before the first run stand.
// LIGGGHTS' Modify::setup resets every per-atom value of a fix created since the last run
// (unless read from a restart) to its defaults; LAMMPS keeps what was written.
// 0 on success, -1 if there is no such fix.
extern "C" int floc_liggghts_keep_values(void *handle, const char *fix_id)
{
  LAMMPS *lmp = static_cast<LAMMPS *>(handle);
  const int i = lmp->modify->find_fix(fix_id);
  if (i < 0) return -1;
  lmp->modify->fix[i]->just_created = 0;
  return 0;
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
