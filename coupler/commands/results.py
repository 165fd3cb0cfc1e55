"""``coupler results``: the campaign's compact results and the reproduction report.

``collect`` analyses runs (where needed) and copies their compact statistics into the
results folder; ``restage`` re-derives their plateau verdicts after a change to the rule;
``report`` regenerates docs/reproduction.md's tables and figures from
that folder alone (:mod:`coupler.reproduction`)."""
from __future__ import annotations

import os
import sys

from . import on_rank_0


def register(sub) -> None:
    p = sub.add_parser("results", help="collect runs' compact statistics; regenerate the "
                                       "reproduction report",
                       description="The reproduction campaign's results folder and report "
                                   "(docs/reproduction.md).")
    actions = p.add_subparsers(dest="action", metavar="ACTION")
    c = actions.add_parser("collect", help="analyse runs and copy their compact statistics "
                                           "into the results folder",
                           description="For every realisation of each run (an ensemble's "
                                       "members, or the run): `coupler analyse` unless an "
                                       "analysis newer than the dumps exists, then frames.csv, "
                                       "transitions.csv, big_growth.csv, size_distribution.csv,"
                                       " alignment.csv and summary.json into RESULTS/<label>/"
                                       "<realisation>/.")
    c.add_argument("runs", nargs="+", metavar="RUN", help="run directories")
    c.add_argument("--results", default="results", metavar="DIR",
                   help="results folder (default ./results)")
    c.add_argument("--label", action="append", default=[],
                   help="name of each run in the results folder (default: its directory name)")
    c.add_argument("--case", help="the paper's case (Flo1 ... Flo15; default: from the case name)")
    c.add_argument("--role", choices=("campaign", "ladder", "context"), default="campaign",
                   help="what the run is for: the claims are judged on campaign runs only; "
                        "ladder runs compare fidelity rungs, context runs are kept for "
                        "reference (default campaign)")
    c.add_argument("--series", help="pool these runs with others of that name in the report "
                                    "(the runs of one case with different placement seeds, "
                                    "as a campaign entry with seeds makes them; default: "
                                    "each run alone)")
    c.add_argument("--quiet", action="store_true", help="no progress bars")
    c.set_defaults(func=on_rank_0(collect))
    r = actions.add_parser("report", help="regenerate docs/reproduction.md from the results",
                           description="Evaluate every claim of the paper on the results "
                                       "folder and rewrite the generated blocks of the "
                                       "document, and its figures in reproduction/ beside it.")
    r.add_argument("--results", default="results", metavar="DIR",
                   help="results folder (default ./results)")
    r.add_argument("--doc", default=os.path.join("docs", "reproduction.md"),
                   help="the document to update (default docs/reproduction.md)")
    r.add_argument("--no-figures", action="store_true", help="tables only")
    r.set_defaults(func=on_rank_0(report))
    g = actions.add_parser("restage", help="re-derive each collected realisation's plateau "
                                           "verdict from its frames.csv",
                           description="After a change to the plateau rule "
                                       "(coupler.analysis.stages.equilibrium_stage): the "
                                       "verdict (reached, drift, drift_err) of every "
                                       "summary.json in the results folder, from its N_f(t). "
                                       "Refused where t_eq or N_f,eq would move: collect "
                                       "those runs again. Then run `coupler results report`.")
    g.add_argument("--results", default="results", metavar="DIR",
                   help="results folder (default ./results)")
    g.set_defaults(func=on_rank_0(restage))
    k = actions.add_parser("campaign", help="run the campaign plan: resume or start each "
                                            "unfinished run, collect each finished one",
                           description="Take the runs of the plan in order: a finished run "
                                       "is collected (when its results are older) and "
                                       "skipped; the first unfinished one is resumed from "
                                       "its last checkpoint (or started) in RUNS/<case "
                                       "name>, run to its end and collected, and so on. "
                                       "Killed at any moment, it continues there when "
                                       "started again. Works under mpirun. Several "
                                       "campaigns may share one plan (one per core): "
                                       "each passes over the runs another one is "
                                       "making.")
    k.add_argument("plan", nargs="?", default=os.path.join("results", "campaign.toml"),
                   help="plan file (default results/campaign.toml)")
    k.add_argument("--runs", default="runs", metavar="DIR",
                   help="where the run directories are (default ./runs)")
    k.add_argument("--results", default="results", metavar="DIR",
                   help="results folder (default ./results)")
    k.add_argument("--doc", default=os.path.join("docs", "reproduction.md"),
                   help="the report regenerated after each collection (default "
                        "docs/reproduction.md)")
    k.add_argument("--no-report", action="store_true", help="do not regenerate the report")
    k.add_argument("--status", action="store_true",
                   help="say where each run stands, the wall hours spent and about how "
                        "many are left (docs/reproduction.md); run nothing")
    k.add_argument("--hours", type=float, default=None, metavar="H",
                   help="stop after the first fluid step past H hours of wall time, with a "
                        "checkpoint (a session's or job's time limit), and collect the run "
                        "part-way unless its results went further; start again to go on")
    k.add_argument("--quiet", action="store_true", help="no progress lines")
    k.set_defaults(func=campaign)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def collect(args) -> int:
    from coupler.reproduction.collect import collect_run
    if args.label and len(args.label) != len(args.runs):
        print(f"coupler results collect: {len(args.label)} --label for {len(args.runs)} runs",
              file=sys.stderr)
        return 2
    labels = args.label or [None] * len(args.runs)
    for run, label in zip(args.runs, labels):
        try:
            summaries = collect_run(run, args.results, label=label, paper_case=args.case,
                                    quiet=args.quiet, role=args.role, series=args.series)
        except (FileNotFoundError, ValueError, RuntimeError) as err:
            print(f"coupler results collect: {err}", file=sys.stderr)
            return 2
        for s in summaries:
            st = s["stage"]
            print(f"{s['run']}/{s['realisation']} ({s['paper_case']}): t = {s['t_reached']:.6g}"
                  f" of {s['duration']:g}, N_f,eq {st['N_f_eq']:.0f}, t_eq {st['t_eq']:.0f}, "
                  f"{'plateau' if st['reached'] else 'no plateau yet'}")
    return 0


def restage(args) -> int:
    from coupler.reproduction.collect import restage as restage_results
    if not os.path.isdir(args.results):
        print(f"coupler results restage: {args.results}: no such results folder",
              file=sys.stderr)
        return 2
    try:
        changed = restage_results(args.results)
    except ValueError as err:
        print(f"coupler results restage: {err}", file=sys.stderr)
        return 2
    print(f"restaged {len(changed)} realisation(s)" + "".join(f"\n  {p}" for p in changed))
    return 0


def report(args) -> int:
    from coupler.reproduction.report import write_report
    for path, what in ((args.results, "results folder"), (args.doc, "document")):
        if not os.path.exists(path):
            print(f"coupler results report: {path}: no such {what}", file=sys.stderr)
            return 2
    try:
        written = write_report(args.results, args.doc, figures=not args.no_figures)
    except ValueError as err:
        print(f"coupler results report: {err}", file=sys.stderr)
        return 2
    print("wrote " + ", ".join(written))
    return 0


def campaign(args) -> int:
    from mpi4py import MPI

    from coupler.reproduction.campaign import campaign_status, load_plan, run_campaign
    from coupler.reproduction.report import write_report
    try:
        plan = load_plan(args.plan)
    except ValueError as err:
        print(f"coupler results campaign: {err}", file=sys.stderr)
        return 2
    comm = MPI.COMM_WORLD
    if args.status:
        rows = campaign_status(plan, args.runs, args.results)
        for row in rows:
            where = ("finished" if row["finished"] else
                     "not started" if row["t"] is None else f"at t = {row['t']:.6g}")
            if row["busy"]:
                where += ", running"
            got = ("not collected" if row["collected"] is None
                   else f"collected at t = {row['collected']:.6g}")
            wall = ("" if row["wall_h"] is None else f"; {row['wall_h']:.2f} h spent")
            if row["left_h"] is not None and not row["finished"]:
                wall += f"; about {row['left_h']:.2f} h left"
                if row["again"] is not None:        # made afresh: its collected record
                    wall += f" (its collected record to t = {row['again']:.6g}, then"
                    wall += (" its own rate)" if row["guide"] is None else
                             f" the pace of {row['guide']} x {row['scale']:.2f})")
                elif row["guide"] is not None:
                    wall += (f" (at the pace of {row['guide']}"
                             + (f" x {row['scale']:.2f})" if row["scale"] != 1.0 else ")"))
            print(f"{row['name']:<28} {row['role']:<9} {where} (to t = {row['duration']:g});"
                  f" {got}{wall}")
        todo = [r for r in rows if not r["finished"]]
        known = [r["left_h"] for r in todo if r["left_h"] is not None]
        print(f"left: {len(todo)} of {len(rows)} runs; about {sum(known):.1f} h for the "
              f"{len(known)} with an estimate" + (f", {len(todo) - len(known)} without one"
                                                  if len(known) < len(todo) else ""))
        return 0
    from coupler.config import CaseError
    from coupler.coupling.preflight import PreflightError
    from coupler.fluid import CheckpointError, FluidBlowUp
    from coupler.runs.coupled import ParticleBlowUp

    def regenerate() -> None:
        write_report(args.results, args.doc)

    report = regenerate if not args.no_report and os.path.isfile(args.doc) else None
    try:
        done = run_campaign(plan, args.runs, args.results, comm, quiet=args.quiet,
                            report=report, hours=args.hours)
    except (CaseError, PreflightError, CheckpointError, FileNotFoundError, ValueError) as err:
        if comm.rank == 0:
            print(f"coupler results campaign: {err}", file=sys.stderr)
        return 2
    except (FluidBlowUp, ParticleBlowUp) as err:
        if comm.rank == 0:
            print(f"coupler results campaign: blow-up: {err}. The run's last good checkpoint "
                  "is kept; fix its case and start the campaign again.", file=sys.stderr)
        return 3
    if comm.rank == 0:
        print("campaign: every run finished and collected" if done
              else "campaign: stopped before its end")
    return 0
