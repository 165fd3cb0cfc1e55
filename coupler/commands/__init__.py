"""One module per ``coupler`` sub-command; each defines ``register(subparsers)``."""
from __future__ import annotations

import contextlib
import functools

_serial_depth = 0       # > 0 while this process runs code on its own (see serial_section)


@contextlib.contextmanager
def serial_section():
    """Code that one rank runs on its own while the others wait (a collection on rank 0 of
    a campaign under mpirun): the serial commands it calls run here and now, without the
    broadcast of :func:`on_rank_0`, which no other rank would join. A broadcast left
    unmatched would be taken by the other ranks' next collective instead of the one meant
    for it, and they would go out of step (two ranks making two different runs)."""
    global _serial_depth
    _serial_depth += 1
    try:
        yield
    finally:
        _serial_depth -= 1


def on_rank_0(action):
    """``action`` on rank 0 alone where a serial command is started under mpirun (with the
    same launch line as the campaign's, say): its files have one writer (an HDF5 file is
    locked while open for writing) and its lines are printed once. The other ranks wait
    and return rank 0's exit status. Called within a :func:`serial_section` (a serial
    command that another one calls, such as the analysis a collection makes), it just runs."""
    @functools.wraps(action)
    def run_on_rank_0(args) -> int:
        from mpi4py import MPI
        comm = MPI.COMM_WORLD
        if comm.size == 1 or _serial_depth:
            return action(args)
        status = 1                          # what the others return if rank 0 raises
        try:
            if comm.rank == 0:
                with serial_section():
                    status = action(args)
        finally:
            status = comm.bcast(status, root=0)
        return status
    return run_on_rank_0
