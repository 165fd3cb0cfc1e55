"""``coupler run CASE.toml``: a one-way coupled flocculation run (serial or under mpirun)."""
from __future__ import annotations

import os


def register(sub) -> None:
    p = sub.add_parser(
        "run", help="coupled run: spectral turbulence + LAMMPS particles (serial or mpirun)",
        description="Run a coupled case: spin up (or read) the turbulence, insert the "
                    "particles at random, then per fluid step sample the fluid velocity at "
                    "the particles, inject the Stokes drag through fix external and run "
                    "n_sub LAMMPS steps. Prints the stability numbers first and refuses "
                    "combinations known to fail. Under MPI: `mpirun -np P coupler run ...` "
                    "(the grid must be a multiple of P). Outputs: see docs/coupled_runs.md.")
    p.add_argument("case", help="case file (TOML) with [particles] and [coupling] tables")
    p.add_argument("--out", default=None, help="run directory (default: runs/<case name>)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--resume", action="store_true",
                      help="continue the run in the run directory from its newest complete "
                           "checkpoint; refused if the case changes its physics (only "
                           "duration, output intervals, progress and threads may change); "
                           "starts afresh where there is no checkpoint yet")
    mode.add_argument("--extend", type=float, default=None, metavar="T",
                      help="run a (finished) run on to particle time T")
    mode.add_argument("--overwrite", action="store_true",
                      help="delete the outputs of the run in the run directory, then start "
                           "afresh")
    p.add_argument("--quiet", action="store_true", help="no progress lines on screen")
    p.add_argument("--max-steps", type=int, default=None, metavar="N",
                   help="stop after N fluid steps (profiling, smoke tests); resumable")
    p.add_argument("--max-hours", type=float, default=None, metavar="H",
                   help="stop after the first fluid step past H hours of wall time, with a "
                        "checkpoint (a job's time limit); resume with --resume")
    p.set_defaults(func=run)


def run(args) -> int:
    from mpi4py import MPI

    from ..config import CaseError
    from ..coupling.preflight import PreflightError
    from ..runs.coupled import ParticleBlowUp, run_case
    from ..fluid import CheckpointError, FluidBlowUp

    comm = MPI.COMM_WORLD
    out = args.out or os.path.join("runs", os.path.splitext(os.path.basename(args.case))[0])
    try:
        run_case(args.case, out, comm, resume=args.resume, quiet=args.quiet,
                 max_steps=args.max_steps, overwrite=args.overwrite, extend=args.extend,
                 max_hours=args.max_hours)
    except (CaseError, PreflightError, CheckpointError, FileNotFoundError) as exc:
        if comm.rank == 0:
            print(f"coupler run: {exc}", flush=True)
        return 2
    except (FluidBlowUp, ParticleBlowUp) as exc:
        if comm.rank == 0:
            print(f"coupler run: blow-up: {exc}. The last good checkpoint in "
                  f"{out}/checkpoints is kept; fix the case and rerun (or --resume).", flush=True)
        return 3
    return 0
