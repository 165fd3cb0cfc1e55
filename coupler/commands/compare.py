"""``coupler compare``: the members of seed ensembles combined into mean and spread, and
cases overlaid the way the paper's figures are (one line per case, its seed spread shaded).
The combining itself is :mod:`coupler.analysis.ensemble_stats`."""
from __future__ import annotations

import os
import sys

from . import on_rank_0


def register(sub) -> None:
    p = sub.add_parser(
        "compare", help="mean and spread over ensemble members; cases overlaid",
        description="Combine analysed runs: every argument is a case, either an ensemble "
                    "run directory (its members/* are the realisations) or a single run "
                    "directory. Members without an analysis are analysed first (as "
                    "`coupler analyse` would, eta from their fluid statistics). Writes "
                    "compare_series.csv (per case and frame time: mean, standard deviation "
                    "and count of N_f, D_f_mean, n_f_lar_mean, theta_big), compare_"
                    "equilibrium.csv (per case: N_f,eq and t_eq, mean and standard deviation "
                    "over the members that reached a plateau) and compare.png. See "
                    "docs/analysis.md.")
    p.add_argument("cases", nargs="+", metavar="RUN",
                   help="ensemble run directories or run directories, one case each")
    p.add_argument("--out", metavar="DIR", default="compare",
                   help="output directory (default ./compare)")
    p.add_argument("--label", action="append", default=[], metavar="NAME",
                   help="legend label of each case, in order (default: directory names)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=on_rank_0(run))


def run(args) -> int:
    from coupler.analysis.ensemble_stats import (SERIES, combine, equilibrium_table,
                                                 plot_comparison, realisations,
                                                 write_equilibrium, write_series)

    if args.label and len(args.label) != len(args.cases):
        print(f"coupler compare: {len(args.label)} --label for {len(args.cases)} cases",
              file=sys.stderr)
        return 2
    labels = args.label or [os.path.basename(os.path.normpath(c)) for c in args.cases]
    cases = {}
    for label, path in zip(labels, args.cases):
        if not os.path.isdir(path):
            print(f"coupler compare: {path}: not a run directory", file=sys.stderr)
            return 2
        runs = realisations(path)
        frames = []
        for run_dir in runs:
            analysis = os.path.join(run_dir, "analysis")
            if not os.path.isfile(os.path.join(analysis, "frames.csv")):
                from coupler.cli import main as coupler_main
                argv = ["analyse", run_dir, "--no-plots"] + (["--quiet"] if args.quiet else [])
                if coupler_main(argv) != 0:
                    print(f"coupler compare: the analysis of {run_dir} failed", file=sys.stderr)
                    return 2
            frames.append(analysis)
        cases[label] = frames
    os.makedirs(args.out, exist_ok=True)
    combined = {label: combine(dirs) for label, dirs in cases.items()}
    written = [write_series(combined, os.path.join(args.out, "compare_series.csv")),
               write_equilibrium(equilibrium_table(cases),
                                 os.path.join(args.out, "compare_equilibrium.csv")),
               plot_comparison(combined, os.path.join(args.out, "compare.png"))]
    for label, table in combined.items():
        n = table["count"].max() if table["count"].size else 0
        last = {key: (table[key + "_mean"][-1], table[key + "_std"][-1]) for key in SERIES}
        print(f"{label}: {n} realisation(s), t = {table['time'][-1]:g}: "
              + ", ".join(f"{k} {m:.4g} +- {s:.2g}" for k, (m, s) in last.items()))
    print(f"wrote {', '.join(written)}")
    return 0
