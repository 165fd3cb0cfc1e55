"""Time breakdown of a coupled fluid step (fluid, sampling, injection, LAMMPS substeps,
output) for Flo9 with 10,000 particles at 64^3 (trilinear) and 128^3 (volume average).

    python benchmarks/coupled_breakdown.py [--grids 64 128] [--steps 40]

Each grid: a short spin-up from a random field (t = 2), insertion, then --steps fluid steps
with 15 substeps each (`coupler run --max-steps`). Prints seconds per fluid step of every part and the ratio
(sampling + injection) / fluid (goal at 128^3: <= 0.2). Run serially, one thread.
"""
import argparse
import os
import tempfile

from mpi4py import MPI

from coupler.runs.coupled import run_case


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grids", type=int, nargs="+", default=[64, 128])
    ap.add_argument("--steps", type=int, default=40)
    args = ap.parse_args()
    here = os.path.dirname(os.path.abspath(__file__))
    base = open(os.path.join(here, "..", "cases", "Flo9.toml")).read()
    print(f"{'grid':>5s} {'sampling':>9s} {'fluid':>8s} {'sampling':>9s} {'inject':>8s} "
          f"{'LAMMPS':>8s} {'output':>8s} {'(samp+inj)/fluid':>17s}   [s per fluid step]")
    for n in args.grids:
        with tempfile.TemporaryDirectory() as tmp:
            case = (base.replace("grid = 128", f"grid = {n}")
                    .replace("spinup = 40.0", "spinup = 2.0")
                    .replace("duration = 1000.0", "duration = 1.0e4")
                    .replace("dump_every = 1.0", "dump_every = 0.0")
                    .replace("checkpoint_every = 20.0", "checkpoint_every = 0.0"))
            case += f"progress_every = {args.steps + 1}\n"
            path = os.path.join(tmp, "case.toml")
            with open(path, "w") as fh:
                fh.write(case)
            summary = run_case(path, os.path.join(tmp, "run"), MPI.COMM_WORLD, quiet=True,
                               max_steps=args.steps)
            t = {k: v / summary["fluid_steps"] for k, v in summary["timers_s"].items()}
            method = "volume" if 0.008 * n >= 1 else "trilinear"
            print(f"{n:5d} {method:>9s} {t['fluid']:8.4f} {t['sampling']:9.4f} "
                  f"{t['injection']:8.4f} {t['lammps']:8.4f} {t['output']:8.4f} "
                  f"{(t['sampling'] + t['injection']) / t['fluid']:17.3f}")


if __name__ == "__main__":
    main()
