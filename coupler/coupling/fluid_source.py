"""The interface a coupled run drives: a carrier flow on the slab-decomposed grid.

Two implementations: :class:`coupler.fluid.TurbulenceSolver` (the pseudo-spectral forced
turbulence) and :class:`coupler.coupling.frozen_source.FrozenFlowSource` (frozen analytic
flows for scenes that need no Navier-Stokes solver). :mod:`coupler.runs.coupled` uses
nothing else.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class FluidSource(Protocol):
    """A carrier flow. Units: L0, U0, T0 (the paper's)."""

    n: int                  # grid points per edge
    x_slab: tuple           # (start, stop) x planes owned by this rank
    re: float               # Reynolds number U0 L0 / nu
    nu: float               # kinematic viscosity 1/Re (the Stokes drag's mu with rho_f = 1)
    time: float             # the fluid clock (T0)
    step_count: int         # steps taken since the fluid's start
    dt: float               # last step (T0)
    cfl: float              # CFL number of the last step
    dt_fixed: float | None  # fixed step, or None for the CFL rule
    dt_max: float           # the largest step it takes (T0)

    def step(self, max_dt: float | None = None) -> float:
        """Advance by one step of at most ``max_dt``; return the step taken (T0)."""

    def velocity(self) -> np.ndarray:
        """This rank's slab of the velocity, (3, nx, N, N) (U0)."""

    def save_checkpoint(self, path: str) -> None:
        """Write the state to ``path`` (collective)."""

    def load_checkpoint(self, path: str, regrid: bool = False):
        """Restore the state from ``path`` (collective)."""
