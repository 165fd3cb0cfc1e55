"""The particle engines pair floc runs in, and the few commands they spell differently.

``lammps`` (default): the PyPI wheel, pair floc loaded as a plugin
(:mod:`coupler.particles.lammps_instance`). ``liggghts``: LIGGGHTS 3.8 through its C library,
pair floc registered at start (:mod:`coupler.particles.liggghts_instance`; optional,
docs/liggghts.md).
"""
from __future__ import annotations

ENGINES = ("lammps", "liggghts")


def engine_of(lmp) -> str:
    """``"liggghts"`` for a :class:`~coupler.particles.liggghts_instance.LiggghtsInstance`,
    else ``"lammps"``."""
    return getattr(lmp, "engine", "lammps")


def new_engine(engine: str = "lammps", args: list[str] | None = None, comm=None,
               quiet: bool = True):
    """A new instance of ``engine`` with pair floc available. ``comm`` (an mpi4py
    communicator) applies to LAMMPS only: a LIGGGHTS instance runs on one rank of its own."""
    if engine == "lammps":
        from .lammps_instance import new_lammps
        return new_lammps(args, comm=comm, quiet=quiet)
    if engine == "liggghts":
        from . import liggghts_instance
        reason = liggghts_instance.available()
        if reason:
            raise RuntimeError(f"particle engine 'liggghts' is not available: {reason}")
        if comm is not None and comm.Get_size() > 1:
            raise ValueError("particle engine 'liggghts' runs on one rank (LIGGGHTS is built "
                             "on OpenMPI, this package's MPI is MPICH): use engine 'lammps' "
                             "for multi-rank particle systems")
        return liggghts_instance.LiggghtsInstance(args, quiet=quiet)
    raise ValueError(f"unknown particle engine {engine!r} (known: {', '.join(ENGINES)})")


def ghost_velocity_command(lmp) -> str:
    """The command that makes ghost atoms carry velocities (pair floc needs it)."""
    return "communicate single vel yes" if engine_of(lmp) == "liggghts" else "comm_modify vel yes"


def add_per_atom_doubles(lmp, fix_id: str, names) -> None:
    """Give every atom the doubles ``names`` (``d_...``), kept in restart files and readable
    by name through ``lmp.numpy.extract_atom``."""
    if engine_of(lmp) == "liggghts":
        lmp.add_per_atom_doubles(fix_id, names)
    else:
        lmp.command(f"fix {fix_id} all property/atom " + " ".join(names))


def set_timestep(lmp, dt: float) -> None:
    """Change the particle time step between runs (also where the next run skips its setup)."""
    if engine_of(lmp) == "liggghts":
        lmp.set_timestep(dt)
    else:
        lmp.command(f"timestep {dt:.17g}")
