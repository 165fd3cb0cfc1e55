"""Ensemble runs: several particle systems (members) in one fluid, solved once.

The flow is one-way coupled, so particle systems that live in the same turbulence can
share its solve, which is most of the cost on the paper's grid. A case with an
``[ensemble]`` table (:func:`coupler.config.tables.member_cases`) runs every member as a
:class:`~coupler.runs.coupled.CoupledRun` of its own, in ``RUN/members/<name>/`` with its
own LAMMPS instance, dumps, statistics, log and checkpoints, exactly as if it had been run
alone (bit for bit in serial; tested), while one fluid advances for all. Per fluid step:
every member takes its positions (and start-of-step fluid velocity), the fluid steps once,
then every member samples, injects and runs its substeps. Checkpoints are taken by all
members at the same steps; a resume continues all of them from the newest step whose
checkpoint every member can read.
"""
from __future__ import annotations

import json
import os
import time

from ..atomic_files import write_text_atomic
from ..config import dump_case
from .collective import on_root
from .coupled import CoupledRun
from .loop import advance


class EnsembleRun:
    """The members ``[(name, case), ...]`` of ``case`` run together in ``out_dir``;
    ``checkpoint``: the checkpoint name (``ckpt_<step>``) to resume every member from, or
    None for a fresh start."""

    def __init__(self, case, members, out_dir: str, comm, checkpoint: str | None = None,
                 quiet: bool = False):
        self.case, self.out, self.comm, self.quiet = case, out_dir, comm, quiet
        self.resume = checkpoint is not None
        self.members = []
        for name, member_case in members:
            run = CoupledRun(member_case, os.path.join(out_dir, "members", name), comm,
                             resume=self.resume, quiet=True)
            run.name = name
            run.usable = ([os.path.join(run.directory.checkpoint_dir, checkpoint)]
                          if checkpoint else [])
            self.members.append(run)
        self._log_fh = None

    def log(self, msg: str) -> None:
        if self.comm.rank:
            return
        if self._log_fh is None:
            self._log_fh = open(os.path.join(self.out, "coupler.log"), "a")
        self._log_fh.write(msg + "\n")
        self._log_fh.flush()
        if not self.quiet:
            print(msg, flush=True)

    def run(self, max_steps: int | None = None, deadline: float | None = None) -> dict:
        """Run every member to the duration (or ``max_steps`` fluid steps, or until the
        wall-clock ``deadline``); returns the ensemble summary (also in RUN/summary.json),
        with each member's."""
        wall0 = time.perf_counter()
        on_root(self.comm, write_text_atomic, os.path.join(self.out, "case.toml"),
                dump_case(self.case))
        first, rest = self.members[0], self.members[1:]
        fluid = first.make_fluid()
        if self.resume:
            for m in rest:
                m.load_fluid = False            # the first member's checkpoint loads it
            for m in self.members:
                m.start(fluid)
        else:
            for m in self.members:
                m.open_stats(resume_time=None)
            first.spinup_writers = tuple(m.stats for m in self.members)
            first.start(fluid, stats_open=True)
            for m in rest:
                m.start(fluid, spin_up=False, stats_open=True)
        names = [m.name for m in self.members]
        self.log(f"ensemble of {len(names)} members in one fluid: {', '.join(names)}"
                 + (f"; resumed at t = {first.state['t']:.6g}" if self.resume else ""))
        c = first.c
        steps = first.coupled_steps(self.members, max_steps, deadline)

        def after_step() -> None:
            for m in self.members:
                m.after_step(steps.row)
            st = first.state
            if st["fluid_steps"] % c["progress_every"] == 0:
                n_f = ", ".join(f"{m.name} {m.last_n_f}" for m in self.members)
                self.log(f"t = {st['t']:9.3f} / {c['duration']:g}  step {st['fluid_steps']:7d}"
                         f"  N_f: {n_f}  wall {time.perf_counter() - wall0:.0f} s")

        outputs = [out for m in self.members for out in m.outputs]
        loop0 = time.perf_counter()
        try:
            finished = advance(lambda: first.state["t"], steps, c["duration"], outputs,
                               after_step=after_step, max_steps=max_steps,
                               longest_step=steps.longest_step,
                               before_landing=lambda: [m.checkpoint_before_landing()
                                                       for m in self.members],
                               should_stop=lambda: steps.stop)
        finally:
            steps.close()
        loop_s = time.perf_counter() - loop0
        summaries = {m.name: m.finish(finished) for m in self.members}
        # wall_s: the whole run, every segment (the members keep the totals); loop_s and
        # segment_wall_s: this segment
        summary = {"t_end": first.state["t"], "fluid_steps": first.state["fluid_steps"],
                   "wall_s": summaries[first.name]["wall_s"],
                   "segment_wall_s": time.perf_counter() - wall0, "loop_s": loop_s,
                   "segments": summaries[first.name]["segments"], "members": summaries}
        on_root(self.comm, write_text_atomic, os.path.join(self.out, "summary.json"),
                json.dumps(summary, indent=1, default=str) + "\n")
        self.log(f"done: t = {summary['t_end']:.6g}, N_f: "
                 + ", ".join(f"{n} {s['N_f']}" for n, s in summaries.items())
                 + f"; wall {summary['segment_wall_s']:.1f} s for {len(summaries)} members "
                 f"({summary['wall_s']:.1f} s in {summary['segments']} segment(s))")
        return summary

    def close(self) -> None:
        for m in self.members:
            m.close()
        if self._log_fh is not None:
            self._log_fh.close()
