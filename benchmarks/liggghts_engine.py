"""Time per step of pair floc built for LIGGGHTS against LIGGGHTS' own granular model and
against the LAMMPS build, on the same dense floc, in one process.

    python benchmarks/liggghts_engine.py [--steps 1000] [--n 4000]

The scene is that of pair_floc_vs_granular.py's 'dense floc': n spheres D = 0.008,
rho_s = 2.65 at local phi = 0.3 in the middle of the unit box. 'static' evaluates the
forces on the frozen configuration (the per-pair cost); 'dynamic' integrates from random
speeds 0.05. Variants:
  lammps floc     pair floc on the LAMMPS wheel, all forces (Flo9: mu 2e-4, Co 1.2e-7,
                  rigid contacts, implicit lubrication)
  liggghts floc   the same pair floc built for LIGGGHTS 3.8
  liggghts gran   LIGGGHTS' stock model of the peer rung (coupler/particles/stock_granular.py:
                  pair gran model hertz tangential history cohesion sjkr, stiffness of the
                  rigid contacts' floor, pull-off Co), newton off as it requires; no
                  lubrication
Prints ms/step and the ratios. Needs the LIGGGHTS engine (docs/liggghts.md).
"""
import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from pair_floc_vs_granular import D, DT, RHO, positions  # noqa: E402

from coupler.particles import liggghts_instance  # noqa: E402
from coupler.particles.engines import new_engine  # noqa: E402
from coupler.particles.floc_system import FlocPairStyle, build_spheres  # noqa: E402
from coupler.particles.stock_granular import StockGranular  # noqa: E402

# the peer rung's model with Flo9's constants: the rigid contacts' reference load at
# G = 0.65 (Co + the strain-rate drag on a doublet, as the Flo9 run logs it) and 1%
# overlap, pull-off Co
PEER = StockGranular(d_p=D, f_ref=1.59e-7, overlap=0.01, co=1.2e-7, edry=0.97, friction=0.15)


def time_run(x, side, engine, variant, steps, static):
    """ms per step of one variant after 100 steps of warm-up."""
    lmp = new_engine(engine)
    rng = np.random.default_rng(2)
    v = np.zeros_like(x) if static else 0.05 * rng.standard_normal(x.shape)
    pair = PEER if variant == "gran" else FlocPairStyle(mu=2e-4, tc=150 * DT, co=1.2e-7)
    build_spheres(lmp, x, D, RHO, pair, DT, v=v, box=(side,) * 3, skin=0.5 * D,
                  integrate=not static)
    lmp.command("run 100")
    t0 = time.perf_counter()
    lmp.command(f"run {steps}")
    ms = (time.perf_counter() - t0) / steps * 1e3
    lmp.close()
    return ms


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--n", type=int, default=4000, help="spheres in the floc")
    args = ap.parse_args()
    reason = liggghts_instance.available()
    if reason:
        sys.exit(f"liggghts_engine.py: {reason}")
    x, side = positions(args.n, 0.30, box=1.0)
    print(f"dense floc, N = {args.n}, phi = 0.30, {args.steps} steps, 1 rank  [ms/step]")
    print(f"{'mode':8s} {'lammps floc':>12s} {'liggghts floc':>14s} {'liggghts gran':>14s} "
          f"{'lig/lmp floc':>13s} {'floc/gran (lig)':>16s}")
    for static in (True, False):
        t = {key: time_run(x, side, key[0], key[1], args.steps, static)
             for key in (("lammps", "floc"), ("liggghts", "floc"), ("liggghts", "gran"))}
        a, b, c = t[("lammps", "floc")], t[("liggghts", "floc")], t[("liggghts", "gran")]
        print(f"{'static' if static else 'dynamic':8s} {a:12.3f} {b:14.3f} {c:14.3f} "
              f"{b / a:13.2f} {b / c:16.2f}")


if __name__ == "__main__":
    main()
