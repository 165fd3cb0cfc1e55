"""``coupler check``: verify the installation (MPI, LAMMPS wheel, the floc plugin) and say
whether the optional LIGGGHTS engine is usable."""
from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("check", help="verify that MPI, LAMMPS and pair style floc are usable",
                       description="Load mpi4py, the LAMMPS wheel and the floc plugin and "
                                   "report versions and paths; report whether the optional "
                                   "LIGGGHTS engine (docs/liggghts.md) can be used, and if "
                                   "not, why. Exit code 1 if LAMMPS' pair style floc is "
                                   "missing (the LIGGGHTS engine is optional).")
    p.set_defaults(func=run)


def run(args) -> int:
    from mpi4py import MPI

    import floc_plugin
    from coupler.particles.lammps_instance import has_floc_plugin, new_lammps

    lmp = new_lammps()
    ok = has_floc_plugin(lmp)
    print(f"MPI:     {MPI.Get_library_version().splitlines()[0].strip()}")
    print(f"LAMMPS:  {lmp.version()} (MPI support: {lmp.has_mpi_support})")
    print(f"plugin:  {floc_plugin.plugin_path()}")
    print(f"pair_style floc registered: {'yes' if ok else 'NO'}")
    lmp.close()
    from coupler.particles import liggghts_instance
    reason = liggghts_instance.available()
    if reason:
        print(f"LIGGGHTS engine: not available ({reason})")
    else:
        lig = liggghts_instance.LiggghtsInstance()
        print(f"LIGGGHTS engine: {floc_plugin.liggghts_path()}, pair_style floc registered: "
              f"{'yes' if lig.has_style('pair', 'floc') else 'NO'}")
        lig.close()
    return 0 if ok else 1
