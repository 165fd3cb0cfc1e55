"""One coupled step for one fluid and its particle systems, with the fluid optionally one
step ahead of the particles.

The flow is one-way coupled: the particles never act on it, and its step size (the CFL
step, or the time left to the end) does not depend on them. So once the particles have
sampled the fluid at ``t_{n+1}``, the fluid may already compute ``t_{n+2}`` in a worker
thread while the particles integrate ``[t_n, t_{n+1}]`` (``[coupling] fluid_ahead``).
The fluid takes exactly the steps it would take otherwise, so the trajectories are the
same to the last bit. The fluid runs ahead only when the next step is certain and needs
no fluid output first: not before the last step, not into the step that lands on the end
time (which a checkpoint precedes), and not past a checkpoint or snapshot, which must see
the fluid at the particles' time. Fluid statistics due after the step are taken before
the fluid moves on. The fluid then works on its own duplicate of the communicator, so
its transposes never mix with the collectives the particles' side makes meanwhile.
FFTW and the fluid's numba kernels release the GIL, and so do LAMMPS' library calls.
"""
from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor

from mpi4py import MPI

from .schedule import reached


class CoupledSteps:
    """The step function of :func:`coupler.runs.loop.advance` for ``members`` (CoupledRun
    objects, started on ``fluid``) sharing ``fluid``: per call, the fluid steps once (or
    its step computed ahead is collected), every member samples it and runs its substeps
    (in ``member_threads`` threads). ``t_end`` [T0], ``longest_step`` [T0] and
    ``max_steps`` are those given to ``advance``; ``fluid_outputs``: the outputs that read
    the fluid state (checkpoints, snapshots); ``deadline`` (``time.time()`` seconds): the
    wall-clock time after which :attr:`stop` turns True (then the loop ends after that
    step and the run is left resumable). :attr:`row` holds the fluid statistics of the
    step just taken when they fell due (else None)."""

    def __init__(self, fluid, members, *, member_threads: int = 1, fluid_ahead: bool = False,
                 t_end: float, longest_step: float, max_steps: int | None = None,
                 fluid_outputs=(), deadline: float | None = None):
        self.members = list(members)
        threads = min(member_threads, len(self.members))
        if (threads > 1 or fluid_ahead) and fluid.comm.size > 1:
            if MPI.Query_thread() < MPI.THREAD_MULTIPLE:
                raise RuntimeError("member_threads > 1 and fluid_ahead need an MPI library "
                                   "initialised with MPI_THREAD_MULTIPLE under several ranks")
        self.fluid = fluid
        self.t_end, self.longest_step, self.max_steps = t_end, longest_step, max_steps
        self.fluid_outputs = list(fluid_outputs)
        self.deadline = deadline    # time.time() after which the run stops (None: never)
        self.stop = False           # decided before each step's fluid may run ahead
        self._members_pool = ThreadPoolExecutor(threads) if threads > 1 else None
        self._fluid_pool = ThreadPoolExecutor(1) if fluid_ahead else None
        self._ahead = None          # future of the fluid step computed ahead: (dt, seconds)
        self.steps = 0
        self.row = None
        from ..fluid import statistics      # the fluid package loads FFTW: not at import
        self._statistics = statistics

    def _fluid_step(self, max_dt: float) -> tuple[float, float]:
        t0 = time.perf_counter()
        dt = self.fluid.step(max_dt=max_dt)
        return dt, time.perf_counter() - t0

    def _collect(self, max_dt: float) -> tuple[float, float]:
        if self._ahead is None:
            return self._fluid_step(max_dt)
        dt, spent = self._ahead.result()
        self._ahead = None
        return dt, spent

    def _may_run_ahead(self, t_next: float) -> bool:
        """Is a next step after ``t_next`` certain, and does nothing read the fluid at
        ``t_next`` after the particles' substeps?"""
        if self._fluid_pool is None or self.stop or reached(t_next, self.t_end):
            return False
        if self.max_steps is not None and self.steps + 1 >= self.max_steps:
            return False
        if self.t_end - t_next <= self.longest_step * (1 + 1e-12):
            return False        # the landing step follows, after a checkpoint of t_next
        return not any(reached(t_next, out.next) for out in self.fluid_outputs)

    def __call__(self, max_dt: float) -> None:
        first = self.members[0]
        # the particles' side at t_n first: a member without a carried u(x_n, t_n) samples
        # the fluid at t_n, which only happens on a run's first step (nothing ahead yet)
        befores = [m.before_fluid_step(fluid_busy=self._ahead is not None)
                   for m in self.members]
        dt, spent = self._collect(max_dt)
        for m, before in zip(self.members, befores):
            m.timers["fluid"] += spent        # each member's cost as if run alone
            m.prepare_substeps(dt, before)    # collective on the run's communicator
        self.row = None
        if (first.stats is not None
                and (first.state["fluid_steps"] + 1) % first.c["stats_every"] == 0):
            self.row = self._statistics(self.fluid)
        t_next = first.state["t"] + dt        # as run_substeps will advance the clock
        if self.deadline is not None:         # one decision for every rank, made before
            # the fluid could run past the stop
            self.stop = bool(self.fluid.comm.allreduce(time.time() >= self.deadline,
                                                        op=MPI.LOR))
        if self._may_run_ahead(t_next):
            self._ahead = self._fluid_pool.submit(self._fluid_step, self.t_end - t_next)
            for m in self.members:
                m.fluid_ahead_steps += 1
        try:
            if self._members_pool is None:
                for m in self.members:
                    m.run_substeps(dt)
            else:       # LAMMPS releases the GIL; each member on its own communicator
                for future in [self._members_pool.submit(m.run_substeps, dt)
                               for m in self.members]:
                    future.result()
        except BaseException:
            self.close()        # no fluid step left running behind an error
            raise
        self.steps += 1

    def close(self) -> None:
        """Wait for a fluid step still under way and stop the worker threads."""
        if self._ahead is not None:
            try:
                self._ahead.result()
            except Exception:   # the particles' error is the one to report
                pass
            self._ahead = None
        for pool in (self._fluid_pool, self._members_pool):
            if pool is not None:
                pool.shutdown()
