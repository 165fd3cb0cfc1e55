"""A fluid-only run (``coupler turbulence``): forced turbulence to a stationary state
(paper section 3 and its table of single-phase runs), on the shared step loop of
:mod:`coupler.runs.loop`.

Writes into the run directory (owned by the run, :mod:`coupler.runs.directory`):
``run.json`` (its identity), ``case.toml`` (the case as run), ``stats.h5`` (time series
and spectra), ``checkpoint.h5`` (every checkpoint_every and at the end; continued with
``--resume``) and ``checkpoint_before_end.h5`` (the state before the step that landed on
t_end, from which a later t_end continues, so that the extended run equals a fresh
longer one), ``snapshot_NNNN.h5/.xmf`` + ``snapshots.xmf``, ``summary.json`` (window
averages with standard errors) and the PNGs ``stats_timeseries.png``, ``spectra.png``,
``vorticity_slice.png``.
"""
from __future__ import annotations

import json
import os
import sys

import numpy as np

from ..atomic_files import write_text_atomic
from ..config import CaseError, dump_case
from .collective import on_root
from .directory import RunDirectory
from .loop import Output, Progress, advance

CHECKPOINT = "checkpoint.h5"
BEFORE_END = "checkpoint_before_end.h5"
LANDED = "checkpoint.json"      # {"time": t, "landed": bool} of checkpoint.h5


def run_turbulence(case, out: str, comm, resume: bool = False, overwrite: bool = False,
                   init_from: str | None = None, summary_json: str | None = None,
                   quiet: bool = False) -> int:
    """Run the validated ``case`` (tables [fluid], [run]) in ``out``; returns the exit
    status (0 done, 2 bad directory or checkpoint, 3 blow-up)."""
    from ..fluid import (STAT_KEYS, CheckpointError, FluidBlowUp, TurbulenceSolver,
                         eswaran_pope_epsilon, spectra, statistics, write_snapshot)
    from ..fluid.io import StatsWriter
    from ..fluid.window_mean import WindowMean

    root = comm.rank == 0

    def say(msg: str, err: bool = False) -> None:
        if root:
            print(msg, file=sys.stderr if err else sys.stdout, flush=True)

    fl, rc = case["fluid"], case["run"]
    name = case.label()
    ckpt = os.path.join(out, CHECKPOINT)
    directory = RunDirectory(out)
    try:
        has_run = resume and on_root(comm, directory.identity) is not None
        start_from = None
        if has_run:
            on_root(comm, directory.check_resume, case)
            start_from = on_root(comm, _continue_from, out, rc["t_end"])
        if start_from is None:
            if resume:
                say(f"--resume: no checkpoint in {out}; starting the run afresh")
            on_root(comm, directory.claim_fresh, case, overwrite or has_run)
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
    if start_from is not None:
        try:
            extras = solver.load_checkpoint(start_from)
        except CheckpointError as exc:
            say(f"error: {exc} (use --overwrite to start over)", err=True)
            return 2
        say(f"resumed from {start_from} at t = {solver.time:.4f} (step {solver.step_count})")
    elif init_from:
        try:
            solver.load_checkpoint(init_from, regrid=True)
        except CheckpointError as exc:
            say(f"error: --init-from: {exc}", err=True)
            return 2
        say(f"initial state from {init_from} at t = {solver.time:.4f}")
    resumed = start_from is not None
    t_end, t_avg = rc["t_end"], rc["t_average_start"]
    means = None  # fluctuations about finite-window time means (docs/table2.md)
    if rc["mean_window"] > 0:
        means = WindowMean(solver, rc["mean_window"], t_avg)
        if "window_mean" in extras:
            try:
                means.restore(*extras["window_mean"])
            except ValueError as exc:
                say(f"error: {start_from}: {exc} (use --overwrite to start over)", err=True)
                return 2
        elif resumed and solver.time > t_avg:
            means.t_start = solver.time
            say(f"warning: {start_from} holds no time-mean accumulator: mean windows start "
                f"at t = {solver.time:.4f}", err=True)
    extra = (lambda: {"window_mean": means.state()}) if means else (lambda: None)
    stats = StatsWriter(os.path.join(out, "stats.h5"), STAT_KEYS, comm,
                        resume_time=solver.time if resumed else None)
    n_snap = comm.bcast(sum(1 for f in os.listdir(out) if f.startswith("snapshot_")
                            and f.endswith(".h5")) if root else 0)
    steps0 = solver.step_count
    latest = {"stats": None, "snapshot_step": None, "n_snap": n_snap}

    def sample() -> dict:
        st = statistics(solver)
        stats.append(st)
        if solver.time >= t_avg:
            stats.append_spectra(solver.time, spectra(solver))
        latest["stats"] = st
        return st

    def snapshot():
        write_snapshot(solver, out, latest["n_snap"])
        latest["n_snap"] += 1
        latest["snapshot_step"] = solver.step_count

    def checkpoint(path=ckpt, landed=False):
        solver.save_checkpoint(path, extra())
        if path == ckpt:
            on_root(comm, write_text_atomic, os.path.join(out, LANDED),
                    json.dumps({"time": solver.time, "landed": landed}) + "\n")

    def step(max_dt):
        dt = solver.step(max_dt=max_dt)
        if means:
            means.add(solver, dt)

    def after_step():
        if solver.step_count % rc["stats_every"] == 0:
            sample()
        if solver.step_count % progress_every == 0 and not quiet:
            st = latest["stats"]
            progress.report(solver.time, solver.step_count,
                            f"dt = {solver.dt:.3e}" + (
                                f"  k = {st['k']:.3e}  eta = {st['eta']:.3e}  Re_lambda = "
                                f"{st['Re_lambda']:.2f}  CFL = {st['cfl']:.2f}" if st else ""))

    if not resumed:
        sample()
    outputs = [Output("snapshot", rc["snapshot_every"], snapshot),
               Output("checkpoint", rc["checkpoint_every"], checkpoint)]
    for o in outputs:
        o.schedule(solver.time)
    progress = Progress(say, solver.time, t_end)
    progress_every = max(1, int(round(0.05 * (t_end - solver.time) / solver.dt_max)))
    try:
        advance(lambda: solver.time, step, t_end, outputs, after_step=after_step,
                longest_step=solver.dt_fixed or solver.dt_max,
                before_landing=lambda: checkpoint(os.path.join(out, BEFORE_END)))
    except FluidBlowUp as exc:
        say(f"error: {exc}. Stopped; the last good checkpoint "
            f"{ckpt if os.path.exists(ckpt) else '(none written yet)'} is untouched.",
            err=True)
        stats.close()
        return 3
    if solver.step_count % rc["stats_every"]:
        sample()
    checkpoint(landed=True)
    if latest["snapshot_step"] != solver.step_count:
        snapshot()
    wall = progress.wall()
    w = solver.vorticity()
    k_mid = solver.n // 2
    parts = comm.gather((w[:, :, :, k_mid] ** 2).sum(axis=0), root=0)  # [x, y] at z = 0.5
    wslice = np.concatenate(parts, axis=0) if root else None
    if root:
        summary = _summarise(stats, case, (t_avg, solver.time), solver, wall,
                             solver.step_count - steps0, means)
        _plots(stats, summary, wslice, solver, out, name)
        text = json.dumps(summary, indent=2) + "\n"
        write_text_atomic(os.path.join(out, "summary.json"), text)
        if summary_json:
            write_text_atomic(summary_json, text)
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


def _continue_from(out: str, t_end: float) -> str | None:
    """The checkpoint a resumed run continues from (rank 0): checkpoint.h5, except after a
    run that ended by landing on an earlier t_end, where the state before that step is
    taken (a longer run takes that step in full). None without a checkpoint."""
    ckpt, before = os.path.join(out, CHECKPOINT), os.path.join(out, BEFORE_END)
    if not os.path.exists(ckpt):
        return None
    try:
        with open(os.path.join(out, LANDED)) as fh:
            mark = json.load(fh)
        t_ckpt, t_before = _time_of(ckpt), _time_of(before)
    except (OSError, ValueError, KeyError):
        return ckpt
    # the mark must describe this checkpoint.h5 (not one copied in by hand)
    if mark.get("landed") and mark.get("time") == t_ckpt and t_before < t_ckpt < t_end:
        return before
    return ckpt


def _time_of(path: str) -> float:
    import h5py
    with h5py.File(path, "r") as f:
        return float(f.attrs["time"])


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
