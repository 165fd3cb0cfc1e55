"""The multiscale step loop of a one-way coupled run (paper section 2).

Per fluid step ``dt`` (CFL <= 0.5): advance the fluid, sample its velocity at every
particle (volume average or interpolation, :class:`coupler.coupling.sampling.SlabSampler`),
inject it into LAMMPS (:class:`coupler.particles.drag_system.DragParticles`), run
``n_sub`` particle steps of ``dt_p = dt / n_sub``. Fluid: x slabs over the MPI ranks;
LAMMPS: ``processors P 1 1`` over the same ranks, so each rank samples next to its own
particles.

Run directory layout (owned by one run: :mod:`coupler.runs.directory`)::

    run.json               the run's identity: its physics, their hash, the start time
    case.toml              the validated case, defaults filled in
    coupler.log            everything printed (stability numbers, progress)
    log.lammps             LAMMPS' own log
    fluid_stats.h5         fluid statistics time series (turbulence only)
    fluid_stats.csv        the same as a table, time from particle insertion
    dumps/dump.NNNNNNNNNN.lammpstrj   particle frames, named by LAMMPS timestep (time in the header)
    snapshots/snapshot_NNNN.h5 + .xmf  fluid velocity and vorticity (turbulence only;
                                       snapshots.xmf opens the series in ParaView)
    checkpoints/ckpt_NNNNNNNNNN/      lammps.restart + fluid.h5 + state.json
    checkpoints/latest     name of the newest complete checkpoint
    summary.json           wall-time breakdown of the whole run (all segments), floc count

Checkpoints are written to a temporary directory and renamed; ``latest`` is replaced
atomically after the rename, and state.json records the size of every file of the
checkpoint, so a run killed at any moment resumes (``--resume``) from a complete
checkpoint, and a damaged newest one falls back to the previous one. Checkpoints do not
change the trajectory: a resumed run takes exactly the steps of the uninterrupted one
(:class:`coupler.particles.drag_system.DragParticles`, docs/coupled_runs.md).
"""
from __future__ import annotations

import functools
import json
import os
import shutil
import sys
import time

import numpy as np

from ..atomic_files import write_text_atomic
from ..config import dump_case, load_case
from ..config.tables import member_cases
from ..coupling import planner, preflight
from ..coupling.fluid_source import FluidSource
from ..coupling.frozen_source import FrozenFlowSource
from ..coupling.sampling import SlabSampler
from .collective import on_root
from .directory import RunDirectory, RunDirError
from .loop import Output, Progress, advance
from .stepping import CoupledSteps


RUN_SUBDIRS = ("dumps", "checkpoints")


@functools.lru_cache(maxsize=None)        # read once per process, not at every checkpoint
def this_cpu() -> str:
    """This machine's CPU, as ``"<model name>, <n> cores"`` (Linux /proc/cpuinfo, else the
    platform's processor string)."""
    import platform
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            model = next((line.split(":", 1)[1].strip() for line in fh
                          if line.startswith("model name")), model)
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores"


class ParticleBlowUp(RuntimeError):
    """Particle velocities or positions became non-finite."""


def cfl_step(fluid, comm) -> float:
    """CFL step (T0) of a turbulence solver's current field: ``cfl h / max(|u|+|v|+|w|)``,
    capped at its ``dt_max``."""
    from mpi4py import MPI
    u = fluid.velocity()
    speed = comm.allreduce(float(np.abs(u).sum(axis=0).max()) if u.size else 0.0, op=MPI.MAX)
    return fluid.dt_max if speed == 0.0 else min(fluid.dt_max, fluid.cfl_target * fluid.h / speed)


class CoupledRun:
    """One coupled run in ``out_dir`` for a validated ``case`` (see module docstring).

    ``resume``: continue from ``out_dir/checkpoints/latest``. ``quiet``: no progress lines
    on screen (they still go to coupler.log).
    """

    def __init__(self, case, out_dir: str, comm, resume: bool = False, quiet: bool = False):
        self.case, self.out, self.comm = case, out_dir, comm
        self.rank = comm.rank
        self.resume, self.quiet = resume, quiet
        self.directory = RunDirectory(out_dir)
        self.p, self.c = case["particles"], case["coupling"]
        # wall time of the particle phase by part; the fluid-only spin-up is kept apart
        self.timers = {k: 0.0 for k in ("fluid", "sampling", "injection", "lammps", "output")}
        self.spinup_s = 0.0
        self._loop0 = None             # start of a solo run's step loop (summary loop_s)
        self.last_dt = float("nan")    # the last fluid step (T0), for the progress lines
        self.fluid_ahead_steps = 0     # counted by coupler.runs.stepping.CoupledSteps
        self.spinup_writers = ()       # the statistics files the spin-up feeds (set in start)
        self.load_fluid = True         # a resume loads the fluid (an ensemble's first member)
        self._log_fh = None
        self._warned_tc = False
        self.last_n_f = None           # N_f at the last progress line

    # ------------------------------------------------------------------ logging
    def log(self, msg: str, screen: bool = True) -> None:
        if self.rank:
            return
        if self._log_fh is None:
            self._log_fh = open(os.path.join(self.out, "coupler.log"), "a")
        self._log_fh.write(msg + "\n")
        self._log_fh.flush()
        if screen and not self.quiet:
            print(msg, flush=True)

    # ------------------------------------------------------------------ set-up
    def make_fluid(self) -> FluidSource:
        """The carrier flow of the case: the turbulence solver or a frozen flow."""
        # ahead of the particles the fluid steps in a thread of its own, on a communicator
        # of its own (coupler.runs.stepping)
        comm = self.comm.Dup() if self.c["fluid_ahead"] else self.comm
        if self.c["flow"] == "turbulence":
            from ..fluid import TurbulenceSolver
            return TurbulenceSolver.from_case(self.case, comm=comm, threads=self.c["threads"])
        return FrozenFlowSource.from_case(self.case, comm)

    def _make_particles(self, t_c: float, f_ref: float):
        from ..particles.drag_system import DragParticles
        from ..particles.engines import new_engine
        from ..particles.floc_system import FlocPairStyle
        p = self.p
        rigid = p["contact"] == "rigid"
        if p["pair"] == "stock":        # LIGGGHTS' granular peer (docs/liggghts.md)
            from ..particles.stock_granular import StockGranular
            pair = StockGranular(d_p=p["D_p"], f_ref=f_ref, overlap=p["overlap"], co=p["Co"],
                                 edry=p["edry"], friction=p["friction"])
        else:
            pair = FlocPairStyle(mu=self.fluid.nu, tc=t_c, edry=p["edry"], friction=p["friction"],
                                 zmin=p["zmin"], hco=p["hco"], hlub=p["hlub"],
                                 lubrication=p["lubrication"], lubtangential=p["lubtangential"],
                                 overlap=p["overlap"] if rigid else 0.0,
                                 fref=f_ref if rigid else None, co=p["Co"])
        # its own communicator (collectives of concurrent members never meet); its log
        # appended: one log for all segments
        self._free_lammps_comm()
        self._lammps_comm = self.comm.Dup()
        lmp = new_engine(p["engine"], comm=self._lammps_comm)
        lmp.command(f"log {os.path.join(self.out, 'log.lammps')} append")
        return DragParticles(lmp, pair, p["D_p"], p["rho_s"], self.fluid.nu, self.comm.size,
                             drag=self.c["drag"], log_path=os.path.join(self.out, "log.lammps"))

    def _spin_up(self) -> None:
        c = self.c
        if c["fluid_checkpoint"]:
            self.fluid.load_checkpoint(c["fluid_checkpoint"], regrid=True)
            self.log(f"fluid read from {c['fluid_checkpoint']} (t = {self.fluid.time:.4g})")
            return
        if c["spinup"] <= 0:
            return
        self.log(f"spinning up the fluid to t = {c['spinup']:g}")
        t0 = time.perf_counter()
        from ..fluid import statistics
        fluid = self.fluid
        progress = Progress(lambda line: self.log("  spin-up " + line), fluid.time, c["spinup"])

        writers = [w for w in self.spinup_writers if w is not None]

        def after_step():
            if writers and fluid.step_count % c["stats_every"] == 0:
                row = statistics(fluid)                      # kept: negative run time
                for w in writers:
                    w.append(row)
            if fluid.step_count % (10 * c["progress_every"]) == 0:
                progress.report(fluid.time, fluid.step_count, f"dt = {fluid.dt:.3e}")
        advance(lambda: fluid.time, lambda max_dt: fluid.step(max_dt=max_dt), c["spinup"],
                after_step=after_step)
        self.spinup_s = time.perf_counter() - t0

    def _preflight(self, dt: float, t_c: float) -> preflight.ContactPlan:
        eta = None
        if self.c["flow"] == "turbulence":
            from ..fluid import statistics
            eta = statistics(self.fluid).get("eta")
        g = preflight.shear_rate(self.fluid.re, eta, getattr(self.fluid, "shear_rate", None))
        plan = preflight.plan_contacts(self.case, dt, self.fluid.re, g, eta, t_c)
        nums = preflight.stability_numbers(self.case, dt, self.fluid.n, self.fluid.re,
                                           cfl=self.fluid.cfl or None, eta=eta, plan=plan)
        self.log("stability numbers at insertion (fluid dt = %.4g, n_sub = %d%s, dt_p = %.4g, "
                 "T_c = %.4g):" % (dt, plan.n_sub, "" if self.c["n_sub"] else " (automatic)",
                                   dt / plan.n_sub, t_c))
        self.log(preflight.report(nums))
        if plan.model == "rigid":
            self.log(f"rigid contacts: overlap <= {self.p['overlap']:g} D_p under the reference "
                     f"load {plan.f_ref:.4g} (G = {g:.4g}) and at impact; design impact speed "
                     f"{plan.u_design:.3g} lasts {plan.shortest / (dt / plan.n_sub):.1f} particle "
                     f"steps; static overlap at F = Co: {plan.overlap_at_co:.2%} of D_p")
        else:
            self.log(f"contacts: the paper's calibration (T_c = {t_c:.4g}, Biegert's velocity "
                     f"floor): static overlap at F = Co: {plan.overlap_at_co:.2%} of D_p")
        preflight.check(nums)
        return plan

    def _fresh_start(self, spin_up: bool = True) -> None:
        positions = preflight.initial_positions(self.case)     # before the spin-up
        if spin_up:
            self._spin_up()
        dt = self._insertion_dt()
        t_c = self.c["T_c"] if self.c["T_c"] is not None else 10.0 * dt
        plan = self._preflight(dt, t_c)
        self.state = {"insert_time": self.fluid.time, "T_c": t_c, "n_sub": plan.n_sub,
                      "f_ref": plan.f_ref, "t": 0.0,
                      "fluid_steps": 0, "snapshot_index": 0}
        self.particles = self._make_particles(t_c, plan.f_ref)
        self.particles.create(positions, dt / plan.n_sub, plan.n_sub)
        self.log(f"inserted {self.p['N']} particles at t_fluid = {self.fluid.time:.4g}")

    def open_stats(self, resume_time) -> None:
        """fluid_stats.h5 of a turbulent run (None for a frozen flow); a resumed run drops
        the samples after its checkpoint's fluid time."""
        self.stats = None
        if self.c["flow"] == "turbulence":
            from ..fluid import STAT_KEYS
            from ..fluid.io import StatsWriter
            self.stats = StatsWriter(os.path.join(self.out, "fluid_stats.h5"), STAT_KEYS,
                                     self.comm, resume_time=resume_time)

    def _insertion_dt(self) -> float:
        """The fluid step at insertion (T0): the fixed step, or the CFL step the current field
        will take (not the last step taken, which may have been shortened to land on a time)."""
        f = self.fluid
        if isinstance(f, FrozenFlowSource) or f.dt_fixed:
            return f.dt_fixed
        return cfl_step(f, self.comm)

    def _resume(self) -> None:
        """Continue from the newest usable checkpoint (the first of ``usable_checkpoints``
        whose files LAMMPS and the fluid solver accept); warn for each one skipped."""
        candidates = self.usable
        for i, path in enumerate(candidates):
            with open(os.path.join(path, "state.json")) as fh:
                state = json.load(fh)
            try:
                if self.load_fluid:
                    self.fluid.load_checkpoint(os.path.join(path, "fluid.h5"))
                self.particles = self._make_particles(state["T_c"], state["f_ref"])
                self.particles.from_restart(os.path.join(path, "lammps.restart"), state["dt_p"],
                                            state["n_sub"], state.get("forces_saved", False),
                                            time=state.get("particle_time"))
            except Exception as exc:    # CheckpointError; LAMMPS raises plain Exception
                if getattr(self, "particles", None) is not None:
                    self.particles.lmp.close()
                    self.particles = None
                if i + 1 == len(candidates):
                    raise RunDirError(f"--resume: no checkpoint in {self.directory.checkpoint_dir} "
                                      f"can be read (last tried {path}: {exc})") from None
                self.log(f"WARNING: checkpoint {path} cannot be read ({exc}); "
                         f"falling back to {candidates[i + 1]}")
                continue
            self.state = state    # outputs are scheduled from its time (intervals may change)
            self.log(f"resumed from {path} at t = {self.state['t']:.6g}")
            on_root(self.comm, self.directory.discard_outputs_after,
                    state["fluid_steps"] * state["n_sub"], state["snapshot_index"])
            return

    # ------------------------------------------------------------------ output
    def _dump(self) -> None:
        step = self.particles.lmp.extract_global("ntimestep")     # LAMMPS' naming: by timestep
        path = os.path.join(self.out, "dumps", f"dump.{step:010d}.lammpstrj")
        self.particles.write_dump(path)

    def _snapshot(self) -> None:
        from ..fluid import write_snapshot
        st = self.state
        directory = os.path.join(self.out, "snapshots")
        if self.rank == 0:
            os.makedirs(directory, exist_ok=True)
        self.comm.Barrier()
        write_snapshot(self.fluid, directory, st["snapshot_index"], time_origin=st["insert_time"])
        st["snapshot_index"] += 1
        st["snapshot_step"] = st["fluid_steps"]

    def _checkpoint(self) -> None:
        st = self.state
        ckdir = self.directory.checkpoint_dir
        name = f"ckpt_{st['fluid_steps']:010d}"
        tmp = os.path.join(ckdir, "." + name + ".tmp")

        def make_tmp():
            shutil.rmtree(tmp, ignore_errors=True)
            try:
                os.makedirs(tmp)
            except OSError as exc:
                raise RunDirError(f"cannot write a checkpoint into {ckdir} "
                                  f"({exc.strerror or exc}); the last complete one is kept") from None
        on_root(self.comm, make_tmp)
        self.fluid.save_checkpoint(os.path.join(tmp, "fluid.h5"))
        self.particles.write_restart(os.path.join(tmp, "lammps.restart"))
        st["dt_p"] = self.particles.dt_p
        st["particle_time"] = self.particles.time()     # LIGGGHTS' restarts do not keep it
        st["forces_saved"] = True
        st["checkpoint_step"] = st["fluid_steps"]
        st["totals"] = self._totals()

        def publish():
            st["files"] = {f: os.path.getsize(os.path.join(tmp, f))
                           for f in ("fluid.h5", "lammps.restart")}
            write_text_atomic(os.path.join(tmp, "state.json"), json.dumps(st, indent=1))
            final = os.path.join(ckdir, name)
            shutil.rmtree(final, ignore_errors=True)
            os.replace(tmp, final)
            write_text_atomic(os.path.join(ckdir, "latest"), name + "\n")
            self.directory.prune_checkpoints(keep=2)
        on_root(self.comm, publish)
        if self.stats is not None:         # a run that dies keeps its statistics table
            on_root(self.comm, lambda: self._write_stats_csv(self.stats.read()))

    def checkpoint_before_landing(self) -> None:
        """The state before the step that lands on the end time (the one step a longer run
        takes differently): `coupler run --extend` continues from here."""
        if self.state.get("checkpoint_step") != self.state["fluid_steps"]:
            self._checkpoint()

    def _totals(self) -> dict:
        """Wall time and timers of the whole run: the segments before this one (from the
        checkpoint resumed) plus this one so far (seconds)."""
        base = self.base_totals
        now = {"wall_s": base.get("wall_s", 0.0) + time.perf_counter() - self.wall0,
               "spinup_s": base.get("spinup_s", 0.0) + self.spinup_s,
               "segments": base.get("segments", 0) + 1,
               # fluid steps computed while the particles stepped (their time overlaps)
               "fluid_ahead_steps": base.get("fluid_ahead_steps", 0) + self.fluid_ahead_steps,
               # the machines' CPUs: a run resumed on another machine mixes their speeds
               "cpus": list(dict.fromkeys(base.get("cpus", []) + [this_cpu()]))}
        now["timers_s"] = {k: base.get("timers_s", {}).get(k, 0.0) +
                           self.comm.allreduce(v) / self.comm.size for k, v in self.timers.items()}
        return now

    def _frame_numbers(self) -> dict:
        """Floc count N_f and the contact overlaps of the current particles (every rank)."""
        from ..analysis.flocs import find_flocs
        from ..analysis.overlaps import overlap_summary, pair_overlaps
        x = self.particles.gather("x")
        r = self.particles.gather("radius")
        if not np.all(np.isfinite(x)):
            raise ParticleBlowUp("non-finite particle positions")
        flocs = find_flocs(x, r, np.ones(3), hco=self.p["hco"])
        out = {"N_f": flocs.n_flocs}
        out.update(overlap_summary(pair_overlaps(x, r, flocs.pairs, np.ones(3))))
        return out

    # ------------------------------------------------------------------ main loop
    def run(self, max_steps: int | None = None, deadline: float | None = None) -> dict:
        """Run to the end of the particle phase (or for at most ``max_steps`` fluid steps,
        or until the wall-clock ``deadline``, ``time.time()`` seconds); returns the summary
        (also written to summary.json)."""
        self.start(self.make_fluid())
        steps = self.coupled_steps([self], max_steps, deadline)
        self._loop0 = time.perf_counter()
        try:
            finished = advance(lambda: self.state["t"], steps, self.c["duration"],
                               self.outputs, after_step=lambda: self.after_step(steps.row),
                               max_steps=max_steps, longest_step=steps.longest_step,
                               before_landing=self.checkpoint_before_landing,
                               should_stop=lambda: steps.stop)
        finally:
            steps.close()
        return self.finish(finished)

    def coupled_steps(self, members, max_steps: int | None = None,
                      deadline: float | None = None) -> CoupledSteps:
        """The step function for ``members`` (this run first) in this run's fluid, as
        the case's ``member_threads`` and ``fluid_ahead`` ask."""
        c = self.c
        return CoupledSteps(self.fluid, members, member_threads=c["member_threads"],
                            fluid_ahead=c["fluid_ahead"], t_end=c["duration"],
                            longest_step=self.fluid.dt_fixed or self.fluid.dt_max,
                            max_steps=max_steps, deadline=deadline,
                            fluid_outputs=[out for m in members for out in m.outputs
                                           if out.name in ("checkpoint", "snapshot")])

    def start(self, fluid, spin_up: bool = True, stats_open: bool = False) -> None:
        """Set up the run on ``fluid``: resume from a checkpoint or insert the particles
        (after the spin-up, unless ``spin_up`` is False: an ensemble's later members share
        the first one's spun-up fluid); ``stats_open``: fluid_stats.h5 already opened (an
        ensemble opens every member's before the spin-up)."""
        c, comm = self.c, self.comm
        self.wall0 = time.perf_counter()
        on_root(comm, write_text_atomic, os.path.join(self.out, "case.toml"),
                dump_case(self.case))
        self.fluid = fluid
        if self.resume:
            self._resume()
            if not stats_open:
                self.open_stats(resume_time=self.fluid.time)
        else:
            if not stats_open:
                self.open_stats(resume_time=None)      # the spin-up's statistics too
                self.spinup_writers = (self.stats,)
            self._fresh_start(spin_up)
            if c["dump_every"] > 0:
                self._dump()                                 # the inserted particles
        if self.stats is not None:
            self.stats.set_attrs(insert_time=self.state["insert_time"],
                                 time_origin="t is the fluid clock; the particles were "
                                             "inserted at insert_time (time 0 of dumps and "
                                             "fluid_stats.csv)")
        self.base_totals = self.state.pop("totals", {})
        st = self.state
        self.outputs = [Output("dump", c["dump_every"], self._dump),
                        Output("snapshot", c["snapshot_every"] if self.stats is not None
                               else 0.0, self._snapshot),
                        Output("checkpoint", c["checkpoint_every"], self._checkpoint)]
        for out in self.outputs:
            out.schedule(st["t"])
        self.progress = Progress(self.log, st["t"], c["duration"])

    def finish(self, finished: bool) -> dict:
        """End of the run (``finished``: the duration was reached): the last snapshot and
        checkpoint, summary.json; returns the summary."""
        st, comm = self.state, self.comm
        stats = self.stats
        n_sub = st["n_sub"]
        if stats is not None and st.get("snapshot_step") != st["fluid_steps"]:
            self._snapshot()                      # the end state, unless just written
        st["landed"] = finished       # the last step was cut to land on the duration
        self._checkpoint()
        st.pop("landed")
        if stats is not None:
            stats.close()
        fr = self._frame_numbers()
        self._overlap_history(fr)
        n_f = fr["N_f"]
        summary = {"t_end": st["t"], "fluid_steps": st["fluid_steps"], "N_f": n_f,
                   # this segment's step loop (a solo run; an ensemble gives its own)
                   "loop_s": (time.perf_counter() - self._loop0 if self._loop0 is not None
                              else None),
                   "N": self.p["N"], "T_c": st["T_c"], "n_sub": n_sub, "ranks": comm.size,
                   "overlap_final": {k: fr[k] for k in fr if k != "N_f"},
                   "overlap_p99_largest": st["overlap_p99_largest"],
                   "overlap_max_largest": st["overlap_max_largest"],
                   "contacts": self.particles.contact_diagnostics(),
                   **self._totals(),
                   "sampling_rank0": {k: (v if not isinstance(v, dict) else
                                          {" ".join(map(str, kk)): vv for kk, vv in v.items()})
                                      for k, v in self._sampler().summary.items()}}
        on_root(comm, write_text_atomic, os.path.join(self.out, "summary.json"),
                json.dumps(summary, indent=1, default=str) + "\n")
        self.log(f"done: t = {st['t']:.6g}, N_f = {n_f}, wall {summary['wall_s']:.1f} s "
                 f"(fluid {summary['timers_s']['fluid']:.1f}, sampling "
                 f"{summary['timers_s']['sampling']:.1f}, injection "
                 f"{summary['timers_s']['injection']:.1f}, LAMMPS {summary['timers_s']['lammps']:.1f}, "
                 f"output {summary['timers_s']['output']:.1f})")
        return summary

    def before_fluid_step(self, fluid_busy: bool = False):
        """The particles' side before the fluid steps: positions and, for linear u_f, the
        fluid velocity at the start of the step (``fluid_busy``: the fluid is already
        computing the next step, so it cannot be sampled at the start of this one)."""
        t0 = time.perf_counter()
        linear = self.c["time_interpolation"] == "linear"
        x, d = self._particle_positions(self.state)
        u_start = None
        if linear:
            # u_f along each particle's path: from u(x_n, t_n) (the end value of the last
            # step, carried by the atoms; sampled afresh on the first step) to
            # u(x_n + v_n dt, t_n + dt), so the seen velocity changes with both the flow's
            # time derivative and the particle's motion through it (second order in dt)
            u_start = self.particles.fluid_velocity_at_step_start()
            if u_start is None:
                if fluid_busy:
                    raise RuntimeError("the fluid ran ahead of a member that has no fluid "
                                       "velocity from the previous step")
                sampler = self._sampler()
                sampler.prepare(x, d)
                u_start = sampler.sample(self.fluid.velocity())
        self.timers["sampling"] += time.perf_counter() - t0
        return x, d, u_start

    def prepare_substeps(self, dt: float, before) -> None:
        """Sample the stepped fluid at the particles and inject it (collective over the
        fluid's communicator: an ensemble calls it member by member)."""
        st = self.state
        x, d, u_start = before
        n_sub = st["n_sub"]
        linear = u_start is not None
        t1 = time.perf_counter()
        if st["T_c"] / (dt / n_sub) < preflight.MIN_CONTACT_STEPS and not self._warned_tc:
            self._warned_tc = True
            self.log(f"WARNING: the adaptive fluid step grew to dt = {dt:.4g}: T_c/dt_p = "
                     f"{st['T_c'] / (dt / n_sub):.3g} < {preflight.MIN_CONTACT_STEPS:g}, "
                     f"contacts are under-resolved (set [coupling] T_c or [fluid] dt_max)")
        sampler = self._sampler()
        sampler.prepare(x + dt * self.particles.local_velocities() if linear else x, d)
        u_f = sampler.sample(self.fluid.velocity())
        t2 = time.perf_counter()
        self.particles.set_fluid_velocity(u_f, dt / n_sub, u_f - u_start if linear else None)
        t3 = time.perf_counter()
        for k, a, b in (("sampling", t1, t2), ("injection", t2, t3)):
            self.timers[k] += b - a

    def run_substeps(self, dt: float) -> None:
        """The n_sub LAMMPS steps of the fluid step ``dt`` (after :meth:`prepare_substeps`).
        LAMMPS runs on its own duplicate of the communicator, so an ensemble may run its
        members' substeps in concurrent threads."""
        st, c = self.state, self.c
        n_sub = st["n_sub"]
        t3 = time.perf_counter()
        step = st["fluid_steps"] + 1
        log = (f"fluid step {step}, t = {st['t'] + dt:.6g} (time since insertion)"
               if step == 1 or step % c["progress_every"] == 0 else None)
        self.particles.advance(n_sub, linear=c["time_interpolation"] == "linear", log=log)
        st["t"] += dt
        st["fluid_steps"] += 1
        self.last_dt = dt
        self.timers["lammps"] += time.perf_counter() - t3

    def after_step(self, row: dict | None) -> None:
        """Statistics every stats_every fluid steps (``row``: the fluid statistics taken by
        :class:`~coupler.runs.stepping.CoupledSteps` when they fell due, for all members),
        a progress line every progress_every."""
        st, c = self.state, self.c
        t0 = time.perf_counter()
        if self.stats is not None and st["fluid_steps"] % c["stats_every"] == 0:
            self.stats.append(row)
        if st["fluid_steps"] % c["progress_every"] == 0:
            fr = self._frame_numbers()
            self._overlap_history(fr)
            self.last_n_f = fr["N_f"]
            self.progress.report(st["t"], st["fluid_steps"],
                                 f"dt = {self.last_dt:.3e}  N_f = {fr['N_f']:6d}  overlap p99 "
                                 f"{fr['overlap_p99']:.2%} max {fr['overlap_max']:.2%}")
        self.timers["output"] += time.perf_counter() - t0

    def _overlap_history(self, fr: dict) -> None:
        """Keep the largest overlap percentiles seen at progress lines (in the state, so that
        they survive a resume)."""
        st = self.state
        st["overlap_p99_largest"] = max(st.get("overlap_p99_largest", 0.0), fr["overlap_p99"])
        st["overlap_max_largest"] = max(st.get("overlap_max_largest", 0.0), fr["overlap_max"])

    def _write_stats_csv(self, series: dict) -> None:
        """fluid_stats.csv: the fluid statistics as a table (read by `coupler analyse`
        for eta). ``time`` counts from particle insertion as in the dumps (the spin-up has
        negative times), ``fluid_time`` is the fluid clock and ``fluid_step`` the fluid
        solver's step count since its start."""
        keys = [k for k in series if k not in ("t", "step")]
        t = np.asarray(series["t"])
        cols = [t - self.state["insert_time"], t, series["step"]] + [series[k] for k in keys]
        lines = [",".join(["time", "fluid_time", "fluid_step"] + keys)]
        lines += [",".join(repr(float(c[i])) if j != 2 else str(int(c[i]))
                           for j, c in enumerate(cols)) for i in range(len(t))]
        write_text_atomic(os.path.join(self.out, "fluid_stats.csv"), "\n".join(lines) + "\n")

    def _particle_positions(self, st):
        x, d = self.particles.local_state()
        if not np.all(np.isfinite(x)):
            raise ParticleBlowUp(f"non-finite particle positions at t = {st['t']:.6g}: "
                                 f"check T_c/dt_p, the drag and the lubrication mode")
        return x, d

    def _sampler(self) -> SlabSampler:
        if getattr(self, "_sampler_obj", None) is None:
            self._sampler_obj = SlabSampler(self.fluid.n, comm=self.comm, method=self.c["sampling"],
                                            margin=0.5 * self.p["D_p"])
        return self._sampler_obj

    def close(self) -> None:
        if getattr(self, "particles", None) is not None:
            self.particles.lmp.close()
        self._free_lammps_comm()
        if self._log_fh is not None:
            self._log_fh.close()

    def _free_lammps_comm(self) -> None:
        comm = getattr(self, "_lammps_comm", None)
        if comm is not None:
            comm.Free()
            self._lammps_comm = None


def usable_checkpoints(directory: RunDirectory) -> tuple[list[str], list[str]]:
    """(checkpoints whose state.json parses and whose files have the recorded sizes, newest
    first; one warning per damaged checkpoint skipped). Rank 0."""
    usable, warnings = [], []
    for path in directory.checkpoints():
        try:
            with open(os.path.join(path, "state.json")) as fh:
                state = json.load(fh)
            for key in ("t", "fluid_steps", "T_c", "f_ref", "dt_p", "n_sub"):
                state[key]
            for name, size in state.get("files", {}).items():
                actual = os.path.getsize(os.path.join(path, name))
                if actual != size:
                    raise ValueError(f"{name} has {actual} bytes, {size} were written")
        except (OSError, ValueError, KeyError, TypeError) as exc:
            warnings.append(f"WARNING: checkpoint {path} is damaged ({exc}); skipped")
            continue
        usable.append(path)
    return usable, warnings


def _common_checkpoints(directories) -> tuple[list[str], list[str]]:
    """:func:`usable_checkpoints` of the first directory, kept where every other directory
    has a usable checkpoint of the same name (an ensemble's members resume at one step)."""
    usable, warnings = usable_checkpoints(directories[0])
    for d in directories[1:]:
        others, more = usable_checkpoints(d)
        warnings += more
        names = {os.path.basename(p) for p in others}
        usable = [p for p in usable if os.path.basename(p) in names]
    return usable, warnings


def _landed(path: str) -> bool:
    with open(os.path.join(path, "state.json")) as fh:
        return bool(json.load(fh).get("landed", False))


def _newest_time(path: str) -> float:
    with open(os.path.join(path, "state.json")) as fh:
        return float(json.load(fh)["t"])


def run_case(path: str, out_dir: str, comm, resume: bool = False, quiet: bool = False,
             max_steps: int | None = None, overwrite: bool = False,
             extend: float | None = None, max_hours: float | None = None,
             overrides: dict | None = None) -> dict:
    """Validate the case file at ``path`` and run it in ``out_dir`` (the ``coupler run``
    command). A fresh run needs an empty (or new) directory, or ``overwrite``; ``resume``
    continues the run there if its physics equal the case's (a directory without a
    checkpoint starts afresh, as a requeued job expects); ``extend`` (T0) resumes a run and
    runs it on to that particle time; ``max_hours`` stops it after the first fluid step
    past that wall time (with a checkpoint: resumable); ``overrides``: ``{table: {key:
    value}}`` replacing keys of the case file (the campaign's placement seeds). Returns the
    summary (also in summary.json)."""
    if max_steps is not None and max_steps < 1:
        raise RunDirError(f"--max-steps {max_steps}: must be at least 1")
    if max_hours is not None and not max_hours > 0:
        raise RunDirError(f"--max-hours {max_hours}: must be positive")
    # one deadline for every rank (rank 0's clock)
    deadline = (comm.bcast(time.time() + 3600.0 * max_hours if comm.rank == 0 else None)
                if max_hours is not None else None)
    overrides = {t: dict(v) for t, v in (overrides or {}).items()}
    if extend is not None:
        overrides.setdefault("coupling", {})["duration"] = extend
    case = load_case(path, n_ranks=comm.size, require=("particles", "coupling"),
                     overrides=overrides or None)
    directory = RunDirectory(out_dir)
    members = member_cases(case) if "ensemble" in case else None
    # where the checkpoints are: the run's, or every member's (resumed at a common step)
    ckpt_dirs = ([RunDirectory(os.path.join(out_dir, "members", name)) for name, _ in members]
                 if members else [directory])
    usable, warnings, has_run, t_done = [], [], False, 0.0
    if resume or extend is not None:
        has_run = on_root(comm, directory.identity) is not None
        if has_run:
            on_root(comm, directory.check_resume, case)
            usable, warnings = on_root(comm, _common_checkpoints, ckpt_dirs)
            if not usable and warnings:     # never start over on top of damaged checkpoints
                raise RunDirError(f"--resume: no readable checkpoint in {out_dir}: "
                                  + "; ".join(w.removeprefix("WARNING: ").removesuffix("; skipped")
                                              for w in warnings)
                                  + " (--overwrite starts the run over)")
            if not usable and extend is not None:
                raise RunDirError(f"--extend: {out_dir} holds no complete checkpoint to extend")
        elif extend is not None:
            raise RunDirError(f"--extend: {out_dir} holds no run")
        if usable:
            for d in ckpt_dirs:
                on_root(comm, d.prepare_resume, RUN_SUBDIRS)
            t_done = on_root(comm, _newest_time, usable[0])
            duration = case["coupling"]["duration"]
            if extend is not None and extend <= t_done:
                raise RunDirError(f"--extend {extend:g}: the run in {out_dir} is already at "
                                  f"t = {t_done:.6g}; give a later end time")
            if on_root(comm, _landed, usable[0]):
                # continue from before the step that landed on the old end time: the longer
                # run takes that step in full (the landing checkpoint stays as a fallback)
                usable = usable[1:] + usable[:1]
            if t_done >= duration * (1 - 1e-12):
                if comm.rank == 0 and not quiet:
                    print(f"the run in {out_dir} is finished: it is at t = {t_done:.6g}, the "
                          f"case's duration is {duration:g}; nothing to do (--extend T runs "
                          f"it on to time T)",
                          flush=True)
                return on_root(comm, _read_summary, out_dir)
        elif comm.rank == 0 and not quiet:
            print(f"--resume: no checkpoint in {out_dir}; starting the run afresh", flush=True)
    if not usable:
        on_root(comm, directory.claim_fresh, case, overwrite or has_run,
                ("members",) if members else RUN_SUBDIRS)
        for d, (_, member_case) in zip(ckpt_dirs if members else [], members or []):
            on_root(comm, d.claim_fresh, member_case, True, RUN_SUBDIRS)
    on_root(comm, _check_free_space, case, out_dir, t_done)
    if members:
        from .ensemble import EnsembleRun
        run = EnsembleRun(case, members, out_dir, comm, quiet=quiet,
                          checkpoint=os.path.basename(usable[0]) if usable else None)
    else:
        run = CoupledRun(case, out_dir, comm, resume=bool(usable), quiet=quiet)
        run.usable = usable
    try:
        for w in warnings:
            run.log(w)
        return run.run(max_steps, deadline)
    finally:
        run.close()
        sys.stdout.flush()


def _check_free_space(case, out_dir: str, t_done: float) -> None:
    """Refuse a run whose outputs from ``t_done`` on (``coupler plan``'s disk estimate) do
    not fit in the free space of ``out_dir``'s disk: at the start, not hours later from a
    full disk."""
    need = planner.disk_still_needed(case, t_done)
    free = shutil.disk_usage(out_dir).free
    if need > free:
        size = planner.byte_size
        raise RunDirError(f"{out_dir}: the run would write about {size(need)} more (dumps, "
                          f"snapshots, checkpoints; coupler plan CASE lists them) but its disk "
                          f"has {size(free)} free: free some space, or dump less often "
                          f"([coupling] dump_every)")


def _read_summary(out_dir: str) -> dict:
    try:
        with open(os.path.join(out_dir, "summary.json")) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return {}
