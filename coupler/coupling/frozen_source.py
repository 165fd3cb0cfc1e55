"""A frozen analytic flow behind the interface the coupled run drives
(:class:`coupler.coupling.fluid_source.FluidSource`).

Scenes such as Stokes relaxation (uniform flow) or tracers in a Taylor--Green or cellular
flow need no Navier--Stokes solver: :class:`FrozenFlowSource` is a time-independent (or
time-harmonic) field sampled on the same slab-decomposed grid as the turbulence.
"""
from __future__ import annotations

import json

import numpy as np

from ..atomic_files import write_text_atomic
from .frozen_flows import CellularFlow, TaylorGreen, UniformFlow
from .sampling import slab_range


def frozen_flow(name: str, amplitude: float):
    """The analytic flow ``name`` ("uniform" along x, "taylor_green", "cellular")."""
    if name == "uniform":
        return UniformFlow((amplitude, 0.0, 0.0))
    if name == "taylor_green":
        return TaylorGreen(A=amplitude)
    if name == "cellular":
        return CellularFlow(A=amplitude)
    raise ValueError(f"unknown frozen flow {name!r}")


class FrozenFlowSource:
    """Analytic velocity field on the N^3 grid, fixed step ``dt`` (T0): steady, or with
    ``period`` P > 0 time-harmonic, u(x) cos(2 pi t / P) (a uniform one is the classic test
    of a Stokes particle's lag: amplitude 1/sqrt(1 + (omega tau_p)^2), phase atan(omega
    tau_p))."""

    def __init__(self, flow, n_grid: int, dt: float, re: float, comm, period: float = 0.0):
        if period < 0:
            raise ValueError(f"period of a frozen flow must be >= 0 (0: steady), got {period}")
        self.flow, self.n, self.comm, self.period = flow, int(n_grid), comm, float(period)
        self.nu, self.re = 1.0 / re, re
        self.dt_fixed, self.dt_max, self.dt, self.cfl = dt, dt, 0.0, 0.0
        self.time, self.step_count = 0.0, 0
        start, nx = slab_range(self.n, comm.rank, comm.size)
        self.x_slab = (start, start + nx)
        self._u = flow.on_grid(self.n, start, nx)
        self._u.setflags(write=False)
        # largest velocity gradient A k of the sinusoidal flows (1/T0; 0 for a uniform flow)
        self.shear_rate = float(getattr(flow, "A", 0.0) * getattr(flow, "k", 0.0))
        speed = np.abs(self._u).sum(axis=0).max() if self._u.size else 0.0
        self._cfl_per_dt = comm.allreduce(float(speed), op=_max_op()) * self.n

    @classmethod
    def from_case(cls, case, comm) -> "FrozenFlowSource":
        c = case["coupling"]
        return cls(frozen_flow(c["flow"], c["flow_amplitude"]), c["flow_grid"],
                   c["flow_dt"], c["flow_Re"], comm, period=c["flow_period"])

    def step(self, max_dt: float | None = None) -> float:
        """Advance the clock by ``dt`` (or ``max_dt`` if shorter); returns the step (T0)."""
        dt = self.dt_fixed if max_dt is None else min(self.dt_fixed, max_dt)
        self.time += dt
        self.step_count += 1
        self.dt, self.cfl = dt, dt * self._cfl_per_dt
        return dt

    def velocity(self) -> np.ndarray:
        """(3, nx_local, N, N) read-only field (U0) at :attr:`time`."""
        if not self.period:
            return self._u
        u = self._u * np.cos(2.0 * np.pi * self.time / self.period)
        u.setflags(write=False)
        return u

    def save_checkpoint(self, path: str) -> None:
        if self.comm.rank == 0:
            write_text_atomic(path, json.dumps({"time": self.time, "step": self.step_count}))
        self.comm.Barrier()

    def load_checkpoint(self, path: str, regrid: bool = False) -> None:
        """Restore the clock (``regrid`` is accepted for interface parity; unused)."""
        with open(path) as fh:
            state = json.load(fh)
        self.time, self.step_count = float(state["time"]), int(state["step"])


def _max_op():
    from mpi4py import MPI
    return MPI.MAX
