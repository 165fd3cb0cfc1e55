"""``coupler turbulence CASE.toml``: forced single-phase turbulence to a stationary state
(paper section 3). The run itself: :mod:`coupler.runs.turbulence`."""
from __future__ import annotations

import os
import sys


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
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)


def run(args) -> int:
    from mpi4py import MPI

    from ..config import CaseError, load_case
    from ..runs.turbulence import run_turbulence

    comm = MPI.COMM_WORLD
    try:
        case = load_case(args.case, n_ranks=comm.size, require=("fluid", "run"),
                         overrides={"fluid": {"grid": args.grid},
                                    "run": {"t_end": args.until,
                                            "t_average_start": args.average_from,
                                            "mean_window": args.mean_window}})
    except CaseError as exc:
        if comm.rank == 0:
            print(f"error: {exc}", file=sys.stderr, flush=True)
        return 2
    out = args.out or os.path.join("runs", case.label())
    return run_turbulence(case, out, comm, resume=args.resume, overwrite=args.overwrite,
                          init_from=args.init_from, summary_json=args.summary_json,
                          quiet=args.quiet)
