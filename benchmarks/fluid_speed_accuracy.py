"""Speed vs accuracy of the grid: error of eta, epsilon, u_rms against 128^3 versus the
cost per unit simulated time, for Tur5 (and Tur8 with --case Tur8).

Method (free of sampling noise, cheap): every grid starts from the same developed
field (the checkpoint of a previous run, spectrally truncated or zero-padded, exact for
the retained modes) and is driven by the same force history: the forced modes do not
depend on N and a common fixed dt (stable at 128^3, CFL <= 0.5) makes the OU sequence
identical. Over a horizon of a few large-eddy times the runs stay correlated, so the
time averages of eta, epsilon, u_rms differ only through resolution. Cost per unit time
is the measured wall time per step times the number of steps a CFL = 0.5 run of that
grid would take per unit time (from the measured CFL number of the fixed-dt run).

Writes docs/fluid_speed_accuracy_<case>.csv and .png. Example (what was run for docs/):
    python benchmarks/fluid_speed_accuracy.py --case Tur5 \
        --start runs/table2/Tur5_N64/checkpoint.h5 --dt 0.02 --horizon 5
"""
import argparse
import csv
import os
import time

import numpy as np
from mpi4py import MPI

from coupler.config import load_case
from coupler.fluid import TurbulenceSolver, statistics

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_grid(case, n, start, dt, horizon, every):
    fl = case["fluid"]
    s = TurbulenceSolver(n, fl["Re"], fl["D_s"], comm=MPI.COMM_SELF, seed=fl["seed"],
                         dt_fixed=dt)
    s.load_checkpoint(start, regrid=True)
    t_end = s.time + horizon
    rows, cfl, steps, wall = [], [], 0, 0.0
    while s.time < t_end - 1e-9:
        t0 = time.perf_counter()
        s.step()
        wall += time.perf_counter() - t0
        steps += 1
        cfl.append(s.cfl)
        if steps % every == 0:
            rows.append(statistics(s))
    t = np.array([r["t"] for r in rows])
    avg = {k: float(np.trapezoid([r[k] for r in rows], t) / (t[-1] - t[0]))
           for k in ("eta", "epsilon", "u_rms")}
    dt_cfl = min(fl["dt_max"], dt * 0.5 / max(cfl))
    return dict(grid=n, wall_per_step=wall / steps, steps=steps, max_cfl=max(cfl),
                cost_per_time=wall / steps / dt_cfl, **avg)


def plot(res, stem, case, horizon):
    """Error against the finest grid versus cost per unit time (PNG)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ref = max(res, key=lambda r: r["grid"])
    others = [r for r in res if r is not ref]
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    for k, mk in (("eta", "o"), ("epsilon", "s"), ("u_rms", "^")):
        ax.loglog([r["cost_per_time"] for r in others],
                  [max(r[f"err_{k}"], 1e-15) for r in others], mk + "-", label=k)
    for r in others:
        ax.annotate(f"{int(r['grid'])}$^3$", (r["cost_per_time"], max(r["err_eta"], 1e-15)),
                    textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_xlabel("cost per unit simulated time at CFL 0.5 [s, 1 core]")
    ax.set_ylabel(f"relative error vs {int(ref['grid'])}$^3$")
    ax.set_title(f"{case}: speed vs accuracy (same start, same forcing, "
                 f"{horizon:g} time units)", fontsize=10)
    ax.legend()
    fig.tight_layout()
    fig.savefig(stem + ".png", dpi=110)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="Tur5")
    ap.add_argument("--start", required=True, help="checkpoint of a developed run")
    ap.add_argument("--grids", default="32,48,64,96,128")
    ap.add_argument("--dt", type=float, default=0.02)
    ap.add_argument("--horizon", type=float, default=5.0)
    ap.add_argument("--every", type=int, default=5)
    ap.add_argument("--replot", action="store_true", help="only redraw the PNG from the CSV")
    a = ap.parse_args()
    stem = os.path.join(REPO, "docs", f"fluid_speed_accuracy_{a.case}")
    if a.replot:
        with open(stem + ".csv") as fh:
            res = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]
        plot(res, stem, a.case, a.horizon)
        return
    case = load_case(os.path.join(REPO, "cases", f"{a.case}.toml"))
    res = []
    for n in map(int, a.grids.split(",")):
        r = run_grid(case, n, a.start, a.dt, a.horizon, a.every)
        res.append(r)
        print(f"N={n:4d}: {r['steps']} steps, {1e3 * r['wall_per_step']:.1f} ms/step, max "
              f"CFL {r['max_cfl']:.2f}, cost {r['cost_per_time']:.1f} s per unit time; "
              f"eta {r['eta']:.5g} eps {r['epsilon']:.5g} u_rms {r['u_rms']:.5g}", flush=True)
    ref = max(res, key=lambda r: r["grid"])
    for r in res:
        for k in ("eta", "epsilon", "u_rms"):
            r[f"err_{k}"] = abs(r[k] / ref[k] - 1.0)
    with open(stem + ".csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(res[0]))
        w.writeheader()
        w.writerows(res)
    plot(res, stem, a.case, a.horizon)
    print(f"wrote {stem}.csv/.png")


if __name__ == "__main__":
    main()
