"""The run layer: the step loop, the run directory and the two kinds of run.

* :mod:`coupler.runs.loop`: the step loop every run uses (outputs that never move the
  steps, landing on the end time, a progress reporter with ETA);
* :mod:`coupler.runs.schedule`: when an output or the end is due;
* :mod:`coupler.runs.directory`: a run owns its directory; a resume continues exactly the
  recorded physics; a damaged newest checkpoint falls back to the previous complete one;
* :mod:`coupler.runs.collective`: a file-system step done on rank 0 fails on every rank
  with the same message (no rank left waiting at a barrier);
* :mod:`coupler.runs.coupled` (``coupler run``) and :mod:`coupler.runs.turbulence`
  (``coupler turbulence``): the runs themselves. The commands only parse arguments.
"""
from .collective import on_root
from .directory import RunDirError, RunDirectory, changed_keys, physics_of

__all__ = ["RunDirError", "RunDirectory", "changed_keys", "on_root", "physics_of"]
