"""``coupler demo``: the whole pipeline on the embedded default scene, in a few minutes."""
from __future__ import annotations

import os

DEMO_CASE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                         "scenes", "demo.toml")


def register(sub) -> None:
    p = sub.add_parser(
        "demo", help="run the default scene end to end: turbulence, particles, analysis, plots",
        description="Spin up forced turbulence on a 32^3 grid, insert 10,000 of the paper's "
                    f"Flo9 particles and flocculate them (case file: {DEMO_CASE}), then run "
                    "`coupler analyse` on the dumps. Takes 1-3 minutes on 2 cores. Works "
                    "under mpirun too.")
    p.add_argument("--out", default=os.path.join("runs", "demo"), help="run directory")
    p.add_argument("--duration", type=float, default=None,
                   help="particle-phase duration (default: the scene's)")
    p.set_defaults(func=run)


def run(args) -> int:
    import tempfile

    from mpi4py import MPI

    from ..cli import main as coupler_main

    comm = MPI.COMM_WORLD
    case = DEMO_CASE
    if args.duration is not None:
        # a copy of the scene with the duration replaced (validated as any case file)
        tmpdir = tempfile.mkdtemp() if comm.rank == 0 else None
        tmpdir = comm.bcast(tmpdir)
        case = os.path.join(tmpdir, "demo.toml")
        if comm.rank == 0:
            with open(DEMO_CASE) as src, open(case, "w") as dst:
                for line in src:
                    dst.write(f"duration = {args.duration!r}\n" if line.startswith("duration")
                              else line)
        comm.Barrier()
    rc = coupler_main(["run", case, "--out", args.out, "--overwrite"])   # always afresh
    if rc:
        return rc
    if comm.rank == 0:
        rc = coupler_main(["analyse", args.out, "--out", os.path.join(args.out, "analysis")])
        print(f"\ndemo finished: run directory {args.out}, floc statistics and figures in "
              f"{os.path.join(args.out, 'analysis')}")
    return comm.bcast(rc)
