"""``coupler check``: verify the installation (MPI, LAMMPS wheel, the floc plugin)."""
from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("check", help="verify that MPI, LAMMPS and pair style floc are usable",
                       description="Load mpi4py, the LAMMPS wheel and the floc plugin and "
                                   "report versions and paths. Exit code 1 if any is missing.")
    p.set_defaults(func=run)


def run(args) -> int:
    from mpi4py import MPI

    from floc_plugin import plugin_path
    from coupler.particles.lammps_instance import has_floc_plugin, new_lammps

    lmp = new_lammps()
    ok = has_floc_plugin(lmp)
    print(f"MPI:     {MPI.Get_library_version().splitlines()[0].strip()}")
    print(f"LAMMPS:  {lmp.version()} (MPI support: {lmp.has_mpi_support})")
    print(f"plugin:  {plugin_path()}")
    print(f"pair_style floc registered: {'yes' if ok else 'NO'}")
    lmp.close()
    return 0 if ok else 1
