"""``coupler analyse``: the floc statistics of paper section 4 from LAMMPS dump files."""
from __future__ import annotations

import csv
import glob
import os
import sys
import time as _time

from . import on_rank_0

#: Fluid statistics files looked for in a run directory when --eta is not given.
FLUID_STATS_GLOB = "fluid*.csv"
FLUID_SERIES_H5 = "fluid_stats.h5"      # written during a coupled run (the csv at its end)


def register(sub) -> None:
    p = sub.add_parser(
        "analyse", help="floc statistics (paper section 4) of LAMMPS dump trajectories",
        description="Detect flocs (surface gap < h_co/2) in every frame of LAMMPS dump "
                    "files and write frames.csv, transitions.csv, big_growth.csv (with "
                    "eta), analysis.h5 (everything, the per-floc table included) and PNG "
                    "figures; optionally flocs.csv and the particles with their floc for "
                    "OVITO or ParaView. Lengths and times in simulation units. See "
                    "docs/analysis.md.")
    p.add_argument("path", nargs="+", metavar="PATH",
                   help="run directories (dumps *.lammpstrj, *.dump or dump.*.txt in them "
                        "or in their dumps/ folder; each analysed on its own), or dump "
                        "files or glob patterns (quoted or not; analysed together)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="output directory (default: RUN/analysis for a run directory, the "
                        "run directory's analysis/ for dumps inside one, else analysis/ "
                        "next to the dumps; with several run directories, DIR/<run name>)")
    p.add_argument("--hco", type=float, default=0.05,
                   help="cohesive range h_co as a fraction of the pair's mean diameter "
                        "(default 0.05); bonded when the surface gap < h_co/2")
    p.add_argument("--eta", type=float, default=None,
                   help="Kolmogorov length (simulation units); default: mean 'eta' column "
                        f"of {FLUID_STATS_GLOB} of the run directory the dumps are in, else "
                        f"of {FLUID_SERIES_H5} over the dumps' time span; without it the "
                        "eta-dependent results (theta_big, big-floc transitions, Delta "
                        "t_big,gro, alignment) are skipped")
    p.add_argument("--dT", type=float, default=3.0,
                   help="interval of the floc transitions (default 3, the paper's)")
    p.add_argument("--step-dt", type=float, default=None,
                   help="LAMMPS timestep size, for frames without an ITEM: TIME header")
    p.add_argument("--gradient", choices=("paper", "coarse"), default="paper",
                   help="velocity-difference tensor for the alignment: the paper's "
                        "definition (default) or the coarse-grained least-squares gradient")
    p.add_argument("--stride", type=int, default=1, metavar="K",
                   help="analyse every K-th frame (memory: ~70 bytes per floc per frame)")
    p.add_argument("--flocs-csv", action="store_true",
                   help="also write the per-floc table as flocs.csv (it is in analysis.h5; "
                        "the csv is large: ~600 kB per frame of 10,000 particles)")
    p.add_argument("--particles", choices=("dump", "xdmf"), action="append", default=[],
                   help="write every particle with its floc (id, N_p and D_f of the floc) per "
                        "frame: 'dump' as particles.lammpstrj (OVITO), 'xdmf' as "
                        "particles.xmf + particles.h5 (ParaView); may be given twice")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=on_rank_0(run))


def expand_paths(args_paths) -> list[str]:
    """The arguments with glob patterns expanded (a pattern that matches nothing and is not
    a file stays, for the error message)."""
    out = []
    for p in args_paths:
        matches = sorted(glob.glob(p)) if glob.has_magic(p) else []
        out.extend(matches or [p])
    return out


def run_dir_of(paths) -> str | None:
    """The run directory the dump files are in (their folder, or its parent when the folder
    is ``dumps/``), if it holds fluid statistics; else None."""
    folder = os.path.dirname(os.path.abspath(paths[0]))
    for d in (folder, os.path.dirname(folder)) if os.path.basename(folder) == "dumps" else (folder,):
        if glob.glob(os.path.join(d, FLUID_STATS_GLOB)) or os.path.isfile(
                os.path.join(d, FLUID_SERIES_H5)):
            return d
    return None


def eta_from_run_dir(run_dir: str, t_range: tuple[float, float] | None = None):
    """Mean Kolmogorov length from the run directory's fluid statistics, or None.

    Looks at ``fluid*.csv`` files (header row, a column ``eta``, optionally ``time``);
    averages over rows with time inside ``t_range`` when both exist. Returns
    ``(eta, source)`` or None.
    """
    for path in sorted(glob.glob(os.path.join(run_dir, FLUID_STATS_GLOB))):
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            if not reader.fieldnames or "eta" not in reader.fieldnames:
                continue
            rows = [r for r in reader if r.get("eta") not in (None, "")]
        values = [(float(r["time"]) if r.get("time") else None, float(r["eta"])) for r in rows]
        if t_range is not None and all(t is not None for t, _ in values):
            inside = [e for t, e in values if t_range[0] <= t <= t_range[1]]
            values = [(None, e) for e in inside] or values
        if values:
            return sum(e for _, e in values) / len(values), path
    return _eta_from_series(os.path.join(run_dir, FLUID_SERIES_H5), t_range)


def _eta_from_series(path: str, t_range):
    """Mean of ``series/eta`` of a coupled run's ``fluid_stats.h5`` (a run still going or
    one that died before its first checkpoint, which has no csv yet) over the dumps' time
    span: the series counts the fluid clock, the dumps time from insertion (the file's
    ``insert_time``; files without it: the series' last stretch of that span)."""
    if not os.path.isfile(path):
        return None
    import h5py
    import numpy as np
    try:
        with h5py.File(path, "r") as f:
            t, eta = f["series/t"][...], f["series/eta"][...]
            insert_time = f.attrs.get("insert_time")
    except (OSError, KeyError):
        return None
    if eta.size == 0:
        return None
    if t_range is not None and t.size == eta.size:
        if insert_time is not None:
            run_t = t - insert_time
            keep = (run_t >= t_range[0]) & (run_t <= t_range[1])
        else:
            keep = t >= t[-1] - (t_range[1] - t_range[0])
        eta = eta[keep] if keep.any() else eta
    return float(np.mean(eta)), path


def run(args) -> int:
    for name in ("hco", "dT", "stride"):
        if not getattr(args, name) > 0:
            print(f"coupler analyse: --{name} must be positive, got {getattr(args, name)}",
                  file=sys.stderr)
            return 2
    if args.eta is not None and not args.eta > 0:
        print(f"coupler analyse: --eta must be positive, got {args.eta}", file=sys.stderr)
        return 2
    paths = expand_paths(args.path)
    dirs = [p for p in paths if os.path.isdir(p)]
    if dirs and len(dirs) != len(paths):
        print("coupler analyse: give run directories or dump files, not both",
              file=sys.stderr)
        return 2
    if len(dirs) > 1:                          # several runs: one analysis each
        rc = 0
        for d in dirs:
            out = (os.path.join(args.out, os.path.basename(os.path.normpath(d)))
                   if args.out else None)
            rc = max(rc, analyse_one([d], d, out, args))
        return rc
    run_dir = dirs[0] if dirs else None
    return analyse_one(paths, run_dir, args.out, args)


def analyse_one(paths, run_dir, out, args) -> int:
    """Analyse one trajectory: the dumps of ``run_dir`` (a run directory) or the dump files
    ``paths``; outputs into ``out`` (default: see the --out option). Exit status."""
    import numpy as np

    from coupler.analysis import FlocAnalysis, open_dumps
    from coupler.analysis.dump import DumpFormatError, dump_paths
    from coupler.analysis.output import write_hdf5, write_particles, write_tables

    try:
        paths = dump_paths(paths if run_dir is None else run_dir)
        universe = open_dumps(paths, step_dt=args.step_dt)
    except (FileNotFoundError, DumpFormatError) as exc:
        print(f"coupler analyse: {exc}", file=sys.stderr)
        return 2
    home = run_dir or run_dir_of(paths)
    times = universe.trajectory.times
    eta, eta_source = args.eta, "--eta"
    if eta is None and home is not None:
        found = eta_from_run_dir(home, (times[0], times[-1]))
        if found:
            eta, eta_source = found
    out = out or os.path.join(home or os.path.dirname(os.path.abspath(paths[0])), "analysis")
    os.makedirs(out, exist_ok=True)
    print(f"{len(paths)} dump file(s), {universe.trajectory.n_frames} frames, "
          f"{universe.atoms.n_atoms} particles, t = {times[0]:g} .. {times[-1]:g}; "
          + (f"eta = {eta:g} ({eta_source})" if eta is not None else "eta unknown")
          + f"; h_co/D = {args.hco:g}; dT = {args.dT:g}")
    if eta is None:
        print("eta unknown (no --eta, no fluid statistics next to the dumps): theta_big, "
              "the big-floc transitions, Delta t_big,gro and the alignment are skipped")
    gaps = np.diff(times)
    spacing = float(np.median(gaps)) if gaps.size else 0.0
    close = np.flatnonzero(gaps < 0.5 * spacing)
    if close.size:
        print(f"warning: {close.size} frame(s) follow the one before by less than half the "
              f"median dump interval {spacing:g} (t = {times[close[0] + 1]:g} .. "
              f"{times[close[-1] + 1]:g}): outputs written twice; every statistic over "
              "frames counts those times twice (delete the extra dumps to analyse the run "
              "on its regular times)")
    t0 = _time.perf_counter()
    try:
        analysis = FlocAnalysis(universe, hco=args.hco, eta=eta, dT=args.dT,
                                gradient=args.gradient,
                                time_tol=0.5 * args.stride * spacing if args.stride > 1 else None)
        if eta is not None and "alignment" not in analysis.analyses:
            print("no fluid velocity columns d_ufx d_ufy d_ufz in the dump: alignment skipped")
        analysis.run(step=args.stride, verbose=not args.quiet)
    except (DumpFormatError, ValueError) as exc:
        print(f"coupler analyse: {exc}", file=sys.stderr)
        return 2
    res = analysis.results
    t1 = _time.perf_counter()
    written = write_tables(res, out, flocs_csv=args.flocs_csv)
    written.append(write_hdf5(res, os.path.join(out, "analysis.h5"), {
        "sources": ";".join(os.path.abspath(p) for p in paths), "hco": args.hco,
        "eta": eta, "eta_source": eta_source if eta is not None else "none", "dT": args.dT,
        "d_p": res.d_p, "gradient": args.gradient,
        "units": "simulation units (box edge, T0 = L0/U0)"}))
    for fmt in dict.fromkeys(args.particles):
        written += write_particles(universe, res, out, fmt, stride=args.stride)
    if not args.no_plots:
        from coupler.analysis.plots import plot_all
        written += plot_all(res, out, eta)
    t2 = _time.perf_counter()
    st, fit = res.stage, res.fit
    if st["reached"] and not st["breakage"] > 0:
        plateau = "reached, but no floc breaks in it: a frozen state, not an equilibrium"
    else:
        plateau = "reached" if st["reached"] else "NOT reached"
    print(f"N_f,eq = {st['N_f_eq']:.5g}, t_eq = {st['t_eq']:.5g} "
          f"(plateau {plateau}, drift {st['drift']:.3g}); "
          f"early growth D_f = b1 (exp(b2 t) - 1) + D_p: b1 = {fit['b1']:.4g}, "
          f"b2 = {fit['b2']:.4g}, initial dD_f/dt = {fit['b1'] * fit['b2']:.4g} {fit['message']}")
    if res.big_growth is not None:
        ep = res.big_growth.episodes
        print(f"big flocs: continuous growth Delta t_big,gro = {res.big_growth.mean_growth:.4g}"
              f" (mean over {int(np.count_nonzero(~ep['growth_censored']))} episodes), "
              f"big and whole for {res.big_growth.mean_duration:.4g} "
              f"({int(np.count_nonzero(~ep['censored']))})")
    n_perc = int(np.max(res.statistics.frames["N_f_percolating"]))
    if n_perc:
        print(f"WARNING: up to {n_perc} floc(s) per frame connect to their own periodic "
              "image; their D_f, D_g, n_f are meaningless", file=sys.stderr)
    print(f"analysis {t1 - t0:.1f} s, output {t2 - t1:.1f} s; wrote {len(written)} files "
          f"in {out}")
    return 0
