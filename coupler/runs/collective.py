"""Collective error handling for steps that only rank 0 performs (file-system work)."""
from __future__ import annotations


def on_root(comm, fn, *args, **kwargs):
    """Call ``fn`` on rank 0 only and broadcast its result to every rank. An exception on
    rank 0 is re-raised on every rank (same type where it can be rebuilt from its message,
    else RuntimeError), so that no rank waits forever at the next collective call."""
    result, error = None, None
    if comm.rank == 0:
        try:
            result = fn(*args, **kwargs)
        except Exception as exc:      # re-raised below, on every rank
            error = (type(exc), str(exc))
    result, error = comm.bcast((result, error) if comm.rank == 0 else None)
    if error is not None:
        kind, message = error
        try:
            exc = kind(message)
        except TypeError:
            exc = RuntimeError(message)
        raise exc
    return result
