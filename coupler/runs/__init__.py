"""Run directories: who owns one, what a resume may change, which checkpoint to continue from.

:mod:`coupler.runs.directory` holds the rules shared by the commands that write a run
directory (``coupler run``): a fresh run never writes into another run's directory, a
resume continues exactly the recorded physics, and a damaged newest checkpoint falls back
to the previous complete one. :mod:`coupler.runs.collective` makes a file-system step done
on rank 0 fail on every rank with the same message (no rank left waiting at a barrier).
"""
from .collective import on_root
from .directory import RunDirError, RunDirectory, changed_keys, physics_of

__all__ = ["RunDirError", "RunDirectory", "changed_keys", "on_root", "physics_of"]
