/* Registers the styles of flocplugin.so with LAMMPS (floc_styles.h lists them). */
#include "lammpsplugin_api.h"

#include "floc_styles.h"

using namespace LAMMPS_NS;

#ifndef FLOC_LAMMPS_VERSION
#error "FLOC_LAMMPS_VERSION (e.g. \"22 Jul 2025\") must be defined by the build"
#endif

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
