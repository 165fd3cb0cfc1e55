"""One module per ``coupler`` sub-command; each defines ``register(subparsers)``."""
from __future__ import annotations

import functools


def on_rank_0(action):
    """``action`` on rank 0 alone where a serial command is started under mpirun (with the
    same launch line as the campaign's, say): its files have one writer (an HDF5 file is
    locked while open for writing) and its lines are printed once. The other ranks wait
    and return rank 0's exit status."""
    @functools.wraps(action)
    def run_on_rank_0(args) -> int:
        from mpi4py import MPI
        comm = MPI.COMM_WORLD
        if comm.size == 1:
            return action(args)
        status = 1                          # what the others return if rank 0 raises
        try:
            if comm.rank == 0:
                status = action(args)
        finally:
            status = comm.bcast(status, root=0)
        return status
    return run_on_rank_0
