/* The factories of the three styles of pair floc, shared by both engines' registration:
 * plugin.cpp (LAMMPS' plugin loader) and liggghts/floc_liggghts.cpp (LIGGGHTS' style maps).
 *   pair_style floc     -- contact, lubrication and cohesion of wet cohesive spheres
 *   fix floc/history    -- per-atom state of pair floc: contact history, last resistance
 *   fix floc/resistance -- implicit lubrication and drag of pair floc
 * (both fixes are created by the pair style itself) */
#ifndef FLOC_STYLES_H
#define FLOC_STYLES_H

#include "fix_floc_history.h"
#include "fix_floc_resistance.h"
#include "pair_floc.h"

namespace LAMMPS_NS {

inline Pair *pair_floc_creator(LAMMPS *lmp)
{
  return new PairFloc(lmp);
}

inline Fix *fix_floc_history_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixFlocHistory(lmp, narg, arg);
}

inline Fix *fix_floc_resistance_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixFlocResistance(lmp, narg, arg);
}

}    // namespace LAMMPS_NS

#endif
