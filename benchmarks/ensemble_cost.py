"""Cost of an ensemble (K particle systems in one fluid) against one member, per fluid step.

The flow is one-way coupled, so K members share one fluid solve: per fluid step the cost is
the fluid's once plus every member's sampling, injection and LAMMPS substeps. This script
runs the Flo9 scene (Tur5 flow, 10,000 Flo9 particles per member, just inserted: dilute)
as an ensemble of 1 and of K members for a few fluid steps on each grid, and prints the
time per fluid step of the step loop (set-up excluded) and the ratio K members / 1 member.

    .venv/bin/python benchmarks/ensemble_cost.py [--grids 64 128] [--members 4] [--steps 10]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile

from mpi4py import MPI

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)

from coupler.runs.coupled import run_case  # noqa: E402

CASE = """[case]
name = "ensemble_cost"
[fluid]
Re = 5000.0
D_s = 50000.0
grid = {grid}
seed = 5
init = "random"
init_urms = 0.022
[particles]
N = 10000
rho_s = 2.65
Co = 1.2e-7
[coupling]
duration = 1000.0
sampling = "trilinear"
dump_every = 0.0
checkpoint_every = 0.0
progress_every = 100000
[ensemble]
members = [{members}]
"""


def loop_seconds_per_step(summary: dict) -> tuple[float, float]:
    """(fluid, particle side of all members) seconds per fluid step of the step loop."""
    members = list(summary["members"].values())
    steps = summary["fluid_steps"]
    fluid = members[0]["timers_s"]["fluid"]
    particles = sum(m["timers_s"][k] for m in members
                    for k in ("sampling", "injection", "lammps", "output"))
    return fluid / steps, particles / steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grids", type=int, nargs="+", default=[64, 128])
    ap.add_argument("--members", type=int, default=4)
    ap.add_argument("--steps", type=int, default=10)
    args = ap.parse_args()
    print(f"{'grid':>5} {'members':>8} {'fluid s/step':>13} {'particles s/step':>17} "
          f"{'total s/step':>13} {'ratio':>6}")
    with tempfile.TemporaryDirectory() as tmp:
        for grid in args.grids:
            base = None
            for k in (1, args.members):
                members = ", ".join(f'{{name = "s{i}", seed = {i}}}' for i in range(1, k + 1))
                path = os.path.join(tmp, f"g{grid}_k{k}.toml")
                with open(path, "w") as fh:
                    fh.write(CASE.format(grid=grid, members=members))
                summary = run_case(path, os.path.join(tmp, f"g{grid}_k{k}"), MPI.COMM_WORLD,
                                   quiet=True, max_steps=args.steps)
                fluid, particles = loop_seconds_per_step(summary)
                total = fluid + particles
                base = base or total
                print(f"{grid:>5} {k:>8} {fluid:>13.4f} {particles:>17.4f} {total:>13.4f} "
                      f"{total / base:>6.2f}", flush=True)


if __name__ == "__main__":
    main()
