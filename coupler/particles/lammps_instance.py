"""Create LAMMPS instances from Python with the ``floc`` plugin available.

The PyPI ``lammps`` wheel links ``liblammps.so`` against MPICH's ``libmpi.so.12`` but does
not put it on the loader path; importing :mod:`mpi4py.MPI` first loads it. Importing
:mod:`lammps` also runs the ``lammps.plugins`` entry points, which put the directory of
``flocplugin.so`` on ``LAMMPS_PLUGIN_PATH`` so every new instance knows ``pair_style floc``.
"""
from __future__ import annotations

from mpi4py import MPI  # noqa: F401  -- must precede `import lammps` (loads libmpi.so.12)

import lammps


def new_lammps(args: list[str] | None = None, comm=None, quiet: bool = True) -> "lammps.lammps":
    """Return a new LAMMPS instance.

    Parameters
    ----------
    args : extra command-line arguments for LAMMPS (e.g. ``["-var", "x", "1"]``).
    comm : mpi4py communicator; ``MPI.COMM_WORLD`` by default.
    quiet : send screen output and the log nowhere (``-screen none -log none``).
    """
    cmdargs = ["-nocite"]
    if quiet:
        cmdargs += ["-screen", "none", "-log", "none"]
    cmdargs += list(args or [])
    return lammps.lammps(cmdargs=cmdargs, comm=comm if comm is not None else MPI.COMM_WORLD)


def has_floc_plugin(lmp) -> bool:
    """True when ``pair_style floc`` is registered in this LAMMPS instance."""
    return lmp.has_style("pair", "floc")
