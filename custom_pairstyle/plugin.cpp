/* Registers the styles of flocplugin.so with LAMMPS:
 *   pair_style floc     -- contact, lubrication and cohesion of wet cohesive spheres
 *   fix floc/history    -- per-atom state of pair floc: contact history, last resistance
 *   fix floc/resistance -- implicit lubrication and drag of pair floc
 * (both fixes are created by the pair style itself) */
#include "lammpsplugin_api.h"

#include "fix_floc_history.h"
#include "fix_floc_resistance.h"
#include "pair_floc.h"

using namespace LAMMPS_NS;

#ifndef FLOC_LAMMPS_VERSION
#error "FLOC_LAMMPS_VERSION (e.g. \"22 Jul 2025\") must be defined by the build"
#endif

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

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  auto register_plugin = (lammpsplugin_regfunc) regfunc;
  lammpsplugin_t plugin;
  plugin.version = FLOC_LAMMPS_VERSION;
  plugin.author = "floc-coupler developers";
  plugin.handle = handle;

  plugin.style = "pair";
  plugin.name = "floc";
  plugin.info = "pair style floc: Hertz contact calibrated per collision, Coulomb friction, "
                "Cox lubrication, parabolic cohesion (Zhao et al.)";
  plugin.creator.v1 = (lammpsplugin_factory1 *) &pair_floc_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.style = "fix";
  plugin.name = "floc/history";
  plugin.info = "fix floc/history: per-atom state (contacts, resistance) of pair style floc";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_floc_history_creator;
  (*register_plugin)(&plugin, lmp);

  plugin.name = "floc/resistance";
  plugin.info = "fix floc/resistance: implicit lubrication and Stokes drag of pair style floc";
  plugin.creator.v2 = (lammpsplugin_factory2 *) &fix_floc_resistance_creator;
  (*register_plugin)(&plugin, lmp);
}
