"""Head-on collisions of two Flo13 spheres (rho_s = 50) with pair floc and with LIGGGHTS'
stock granular peer: do they stay together?

    python benchmarks/peer_collisions.py [--steps 3000]

Two spheres D = 0.008 start at a gap of 0.01 D_p closing at relative speed u in still fluid
(no drag; pair floc's lubrication with mu = 2e-4), for `steps` steps of dt = 0.002 (the
Flo13 particle step). Both models have Co = 1.2e-7 and the rigid contacts' stiffness floor
for Flo13's reference load 1.784e-7 (docs/liggghts.md, "The peer"). Prints the final
surface gap in D_p for each u: about zero (or the sticking overlap) means bound. The
impact speeds bracket Flo13's design impact speed 0.0197 (`coupler plan cases/Flo13.toml`).
Needs the LIGGGHTS engine.
"""
import argparse
import sys

import numpy as np

from coupler.particles import liggghts_instance
from coupler.particles.engines import new_engine
from coupler.particles.floc_system import FlocPairStyle, build_spheres, gather_by_id
from coupler.particles.stock_granular import StockGranular

D, RHO, DT, CO, F_REF = 0.008, 50.0, 0.002, 1.2e-7, 1.784e-7


def final_gap(pair, u, engine, steps):
    """Surface gap (D_p) after `steps` steps of a head-on pair closing at speed u."""
    lmp = new_engine(engine)
    x = [[0.3, 0.5, 0.5], [0.3 + 1.01 * D, 0.5, 0.5]]
    build_spheres(lmp, x, D, RHO, pair, DT, v=[[u / 2, 0, 0], [-u / 2, 0, 0]], skin=0.5 * D)
    lmp.command(f"run {steps}")
    xs = gather_by_id(lmp, "x")
    lmp.close()
    return (np.linalg.norm(xs[1] - xs[0]) - D) / D


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000)
    args = ap.parse_args()
    reason = liggghts_instance.available()
    if reason:
        sys.exit(f"peer_collisions.py: {reason}")
    floc = FlocPairStyle(mu=2e-4, tc=0.3, co=CO, fref=F_REF)
    stock = StockGranular(d_p=D, f_ref=F_REF, overlap=0.01, co=CO, edry=0.97, friction=0.15)
    print(f"{'u':>8s} {'pair floc gap/D':>16s} {'stock gap/D':>12s}   after {args.steps} steps")
    for u in (0.001, 0.003, 0.01, 0.0197, 0.04):
        print(f"{u:8.4f} {final_gap(floc, u, 'lammps', args.steps):16.4f} "
              f"{final_gap(stock, u, 'liggghts', args.steps):12.4f}")


if __name__ == "__main__":
    main()
