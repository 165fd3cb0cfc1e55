"""``coupler turbulence CASE.toml``: forced single-phase turbulence to a stationary state
(paper section 3, table tab:single-phase turbulence simulations).

Writes into the run directory (owned by the run, :mod:`coupler.runs.directory`):
``run.json`` (its identity), ``case.toml`` (the case as run), ``stats.h5`` (time series
and spectra), ``checkpoint.h5`` (continued with ``--resume``),
``snapshot_NNNN.h5/.xmf`` + ``snapshots.xmf``, ``summary.json`` (window averages with
standard errors) and the PNGs ``stats_timeseries.png``, ``spectra.png``,
``vorticity_slice.png``.
"""
from __future__ import annotations

import json
import math
import os
import sys
import time

from coupler.atomic_files import write_text_atomic
from coupler.runs import RunDirectory, on_root
from coupler.runs.schedule import next_after, reached


def register(sub) -> None:
    p = sub.add_parser(
        "turbulence", help="run forced homogeneous isotropic turbulence from a case file",
        description="Advance the pseudo-spectral forced turbulence of CASE.toml (table "
                    "[fluid], run control [run]) and write statistics, spectra, "
                    "snapshots, checkpoints, a summary JSON and PNGs. Run under mpirun "
                    "for x-slab MPI parallelism. A run owns its directory: a fresh run "
                    "needs an empty one; --resume continues the run there.")
    p.add_argument("case", help="TOML case file (see docs/case_format.md)")
    p.add_argument("--grid", type=int, help="override [fluid] grid (N for N^3)")
    p.add_argument("--until", type=float, help="override [run] t_end")
    p.add_argument("--average-from", type=float, dest="average_from",
                   help="override [run] t_average_start")
    p.add_argument("--out", help="run directory (default runs/<case name>)")
    p.add_argument("--summary-json", dest="summary_json",
                   help="also write the summary to this path")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true",
                      help="continue the run in the run directory from its checkpoint "
                           "(refused if the case changes its physics; [run] keys may "
                           "change, e.g. a later --until); starts afresh without one")
    mode.add_argument("--overwrite", action="store_true",
                      help="delete the outputs of the run in the run directory, then start "
                           "afresh")
    p.add_argument("--init-from", dest="init_from", metavar="CHECKPOINT",
                   help="start (when not resuming) from the state, time and forcing of "
                        "another run's checkpoint, of any grid (spectrally regridded)")
    p.add_argument("--mean-window", type=float, dest="mean_window", metavar="T",
                   help="override [run] mean_window: also report the statistics of the "
                        "fluctuations about the time mean over windows of T (T0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


class _Progress:
    """One-line progress bar on rank 0 (a line per 5% when not a terminal)."""

    def __init__(self, t0: float, t1: float, enabled: bool):
        self.t0, self.t1, self.enabled = t0, t1, enabled
        self.tty = sys.stdout.isatty()
        self.wall0, self.last = time.time(), -1

    def update(self, t: float, step: int, st: dict | None) -> None:
        if not self.enabled:
            return
        frac = min(1.0, (t - self.t0) / max(self.t1 - self.t0, 1e-300))
        tick = int(frac * 20)
        if not self.tty and tick == self.last:
            return
        self.last = tick
        wall = time.time() - self.wall0
        eta_s = wall / frac * (1 - frac) if frac > 0 else float("nan")
        bar = "#" * tick + "." * (20 - tick)
        info = ""
        if st:
            info = (f" k={st['k']:.3e} eta={st['eta']:.3e} Re_l={st['Re_lambda']:.2f}"
                    f" CFL={st['cfl']:.2f}")
        line = (f"[{bar}] t={t:8.3f}/{self.t1:g} step {step}{info} "
                f"wall {wall:6.0f}s left {eta_s:6.0f}s")
        print(("\r" + line) if self.tty else line, end="" if self.tty else "\n",
              flush=True)

    def done(self) -> None:
        if self.enabled and self.tty:
            print()




def run(args) -> int:
    from mpi4py import MPI

    from coupler.config import CaseError, dump_case, load_case
    from coupler.fluid import (STAT_KEYS, CheckpointError, FluidBlowUp, TurbulenceSolver,
                               eswaran_pope_epsilon, spectra, statistics, write_snapshot)
    import numpy as np

    from coupler.fluid.io import StatsWriter
    from coupler.fluid.window_mean import WindowMean

    comm = MPI.COMM_WORLD
    root = comm.rank == 0

    def say(msg: str, err: bool = False) -> None:
        if root:
            print(msg, file=sys.stderr if err else sys.stdout, flush=True)

    try:
        case = load_case(args.case, n_ranks=comm.size, require=("fluid", "run"),
                         overrides={"fluid": {"grid": args.grid},
                                    "run": {"t_end": args.until,
                                            "t_average_start": args.average_from,
                                            "mean_window": args.mean_window}})
    except CaseError as exc:
        say(f"error: {exc}", err=True)
        return 2
    fl, rc = case["fluid"], case["run"]
    name = case.label()
    out = args.out or os.path.join("runs", name)
    ckpt = os.path.join(out, "checkpoint.h5")
    directory = RunDirectory(out)
    try:
        resume = False
        has_run = args.resume and on_root(comm, directory.identity) is not None
        if has_run:
            on_root(comm, directory.check_resume, case)
            resume = on_root(comm, os.path.exists, ckpt)
        if not resume:
            if args.resume:
                say(f"--resume: no checkpoint in {out}; starting the run afresh")
            on_root(comm, directory.claim_fresh, case, args.overwrite or has_run)
        else:
            on_root(comm, directory.prepare_resume)
        on_root(comm, write_text_atomic, os.path.join(out, "case.toml"), dump_case(case))
    except CaseError as exc:
        say(f"error: {exc}", err=True)
        return 2

    # guard: Eswaran-Pope estimate of epsilon -> expected k_max eta (Eswaran and Pope 1988)
    solver = TurbulenceSolver.from_case(case, comm=comm)
    eps_est = eswaran_pope_epsilon(solver.forcing.sigma2, fl["T_L"], solver.forcing.n_forced)
    if eps_est > 0:
        kmax_eta = solver.wn.k_max * (fl["Re"] ** 3 * eps_est) ** -0.25
        say(f"{name}: N = {fl['grid']}, Re = {fl['Re']:g}, D_s = {fl['D_s']:g}; expected "
            f"k_max eta ~ {kmax_eta:.2f} (Eswaran-Pope estimate of epsilon)")
        if kmax_eta < 1.0:
            say(f"warning: [fluid] grid = {fl['grid']} under-resolves this flow "
                f"(k_max eta ~ {kmax_eta:.2f} < 1); statistics will be biased", err=True)

    extras = {}
    if resume:
        try:
            extras = solver.load_checkpoint(ckpt)
        except CheckpointError as exc:
            say(f"error: {exc} (use --overwrite to start over)", err=True)
            return 2
        say(f"resumed from {ckpt} at t = {solver.time:.4f} (step {solver.step_count})")
    elif args.init_from:
        try:
            solver.load_checkpoint(args.init_from, regrid=True)
        except CheckpointError as exc:
            say(f"error: --init-from: {exc}", err=True)
            return 2
        say(f"initial state from {args.init_from} at t = {solver.time:.4f}")
    t_end, t_avg = rc["t_end"], rc["t_average_start"]
    means = None  # fluctuations about finite-window time means (docs/table2.md)
    if rc["mean_window"] > 0:
        means = WindowMean(solver, rc["mean_window"], t_avg)
        if "window_mean" in extras:
            try:
                means.restore(*extras["window_mean"])
            except ValueError as exc:
                say(f"error: {ckpt}: {exc} (use --overwrite to start over)", err=True)
                return 2
        elif resume and solver.time > t_avg:
            means.t_start = solver.time
            say(f"warning: {ckpt} holds no time-mean accumulator: mean windows start "
                f"at t = {solver.time:.4f}", err=True)
    extra = (lambda: {"window_mean": means.state()}) if means else (lambda: None)
    stats = StatsWriter(os.path.join(out, "stats.h5"), STAT_KEYS, comm,
                        resume_time=solver.time if resume else None)
    progress = _Progress(solver.time, t_end, root and not args.quiet)
    next_ckpt = next_after(solver.time, rc["checkpoint_every"])
    next_snap = next_after(solver.time, rc["snapshot_every"])
    n_snap = sum(1 for f in os.listdir(out) if f.startswith("snapshot_")
                 and f.endswith(".h5")) if root else 0
    n_snap = comm.bcast(n_snap)
    wall0, steps0 = time.time(), solver.step_count
    last_snap = None

    def sample() -> dict:
        st = statistics(solver)
        stats.append(st)
        if solver.time >= t_avg:
            stats.append_spectra(solver.time, spectra(solver))
        return st

    st = sample() if not resume else None
    try:
        while not reached(solver.time, t_end):
            limit = min(t_end, next_ckpt, next_snap) - solver.time
            dt = solver.step(max_dt=limit)
            if means:
                means.add(solver, dt)
            if solver.step_count % rc["stats_every"] == 0:
                st = sample()
            if reached(solver.time, next_snap):
                write_snapshot(solver, out, n_snap)
                n_snap += 1
                last_snap = solver.time
                next_snap = next_after(solver.time, rc["snapshot_every"])
            if reached(solver.time, next_ckpt):
                solver.save_checkpoint(ckpt, extra())
                next_ckpt = next_after(solver.time, rc["checkpoint_every"])
            progress.update(solver.time, solver.step_count, st)
    except FluidBlowUp as exc:
        progress.done()
        say(f"error: {exc}. Stopped; the last good checkpoint "
            f"{ckpt if os.path.exists(ckpt) else '(none written yet)'} is untouched.",
            err=True)
        stats.close()
        return 3
    progress.done()
    if solver.step_count % rc["stats_every"]:
        sample()
    solver.save_checkpoint(ckpt, extra())
    if last_snap != solver.time:
        write_snapshot(solver, out, n_snap)
    wall = time.time() - wall0
    w = solver.vorticity()
    k_mid = solver.n // 2
    parts = comm.gather((w[:, :, :, k_mid] ** 2).sum(axis=0), root=0)  # [x, y] at z = 0.5
    wslice = np.concatenate(parts, axis=0) if root else None
    if root:
        summary = _summarise(stats, case, (t_avg, solver.time), solver, wall,
                             solver.step_count - steps0, means)
        _plots(stats, summary, wslice, solver, out, name)
        text = json.dumps(summary, indent=2)
        with open(os.path.join(out, "summary.json"), "w") as fh:
            fh.write(text + "\n")
        if args.summary_json:
            with open(args.summary_json, "w") as fh:
                fh.write(text + "\n")
        print(f"{name}: window [{summary['t_start']:g}, {summary['t_end']:g}]: "
              f"eta = {summary['eta']:.4g} +- {summary['eta_se']:.2g}, "
              f"u_rms = {summary['u_rms']:.4g} +- {summary['u_rms_se']:.2g}, "
              f"Re_lambda = {summary['Re_lambda']:.4g} +- {summary['Re_lambda_se']:.2g}, "
              f"G = {summary['G']:.4g} +- {summary['G_se']:.2g}  ({out})")
        if means:
            print(f"{name}: about the time means of {summary['mean_window_blocks']} "
                  f"windows of {means.length:g}: u_rms = {summary['u_rms_fluct']:.4g}, "
                  f"Re_lambda = {summary['Re_lambda_fluct']:.4g}, eta = "
                  f"{summary['eta_fluct']:.4g} (mean field: "
                  f"{100 * summary['mean_field_k_fraction']:.1f}% of k)")
    stats.close()
    return 0


def _summarise(stats, case, window, solver, wall, steps, means=None) -> dict:
    from coupler.fluid.averaging import window_average
    from coupler.fluid.window_mean import summarise_blocks

    series = stats.read()
    window = (max(window[0], float(series["t"][0])), window[1])  # run may start later
    out = {"case": case.label(), "grid": solver.n, "Re": solver.re, "D_s": solver.d_s,
           "t_start": window[0], "t_end": window[1], "ranks": solver.comm.size}
    for key in ("eta", "u_rms", "Re_lambda", "G", "epsilon", "k", "power", "k_max_eta",
                "mean_abs_u", "mean_abs_v", "mean_abs_w"):
        mean, se, m = window_average(series["t"], series[key], *window)
        out[key], out[key + "_se"] = mean, se
    out["samples"] = m
    out["steps_this_run"] = steps
    out["wall_s_this_run"] = wall
    out["wall_s_per_step"] = wall / steps if steps else float("nan")
    if means:
        fl = summarise_blocks(means.blocks, series, solver.re)
        out["mean_window"] = means.length
        out["mean_window_blocks"] = fl.pop("blocks")
        out.update(fl)
    return out


def _plots(stats, summary, wslice, solver, out, name) -> None:
    import numpy as np

    from coupler.fluid.plots import plot_spectra, plot_timeseries, plot_vorticity_slice

    series = stats.read()
    plot_timeseries(series, (summary["t_start"], summary["t_end"]),
                    os.path.join(out, "stats_timeseries.png"), name)
    sp = stats.read_spectra()
    if sp and len(sp["t"]):
        avg = {key: sp[key].mean(axis=0) for key in ("E11", "E22", "E33", "E")}
        avg.update(k=sp["k"], k_shell=sp["k_shell"])
        plot_spectra(avg, summary["eta"], os.path.join(out, "spectra.png"), name)
    g = summary["G"] if np.isfinite(summary["G"]) else series["G"][-1]
    plot_vorticity_slice(np.sqrt(np.asarray(wslice).reshape(solver.n, solver.n)), g,
                         solver.time, os.path.join(out, "vorticity_slice.png"), name)
