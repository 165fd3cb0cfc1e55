"""Cost against accuracy of the implicit lubrication solve of pair floc (keyword `tolerance`).

    python benchmarks/resistance_tolerance.py [--steps 300] [--out docs]

Scene: a cohesive floc of 2,000 of the paper's Flo9 spheres (D = 0.008, rho_s = 2.65,
mu = 2e-4, Co = 1.2e-7, Stokes drag on) at local volume fraction 0.3, every sphere in
lubricated pairs with several neighbours, first relaxed for 300 steps under its own
cohesion, then sheared: each sphere feels the Stokes drag of a simple shear flow
u_f = (G y, 0, 0) with G = 0.62, the paper's Flo9 shear rate (fix addforce, the force
3 pi mu D u_f that the coupler injects). For each tolerance, the same `--steps` steps run
from the same state at dt_p = 0.003; the velocities at the end are compared with those of a
solve converged to 1e-10: the error is the RMS velocity difference over the RMS velocity
relative to the floc's mean motion. Also measured: CG iterations per step and ms per step.

Writes OUT/resistance_tolerance.csv and .png and prints the table; about 2 minutes.
"""
from __future__ import annotations

import argparse
import csv
import os
import sys
import time

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)

from coupler.particles.floc_system import (FlocPairStyle, build_spheres,  # noqa: E402
                                           gather_by_id, resistance_diagnostics)
from coupler.particles.lammps_instance import new_lammps  # noqa: E402
from pair_floc_vs_granular import positions  # noqa: E402  (the dense-floc placement)

D, RHO, MU, CO, DT, G = 0.008, 2.65, 2e-4, 1.2e-7, 0.003, 0.62
TOLERANCES = (1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 1e-6)


def relaxed_state(n: int, restart: str) -> None:
    """Relax the floc under cohesion alone and write a LAMMPS restart file."""
    lmp = new_lammps()
    x, _ = positions(n, 0.3, seed=3, box=1.0)     # a cube at phi = 0.3 in the unit box
    build_spheres(lmp, x, D, RHO,
                  FlocPairStyle(mu=MU, tc=150 * DT, co=CO, drag=True, tolerance=1e-10), DT,
                  skin=0.5 * D)
    lmp.commands_list(["run 300", f"write_restart {restart}"])
    lmp.close()


def sheared_run(restart: str, tolerance: float, steps: int, dt: float = DT):
    """Velocities (by atom ID) after `steps` sheared steps of size dt, ms/step, mean CG
    iterations."""
    lmp = new_lammps()
    cut = 1.1 * D + 0.5 * D
    gamma = 3 * np.pi * MU * D
    lmp.commands_list([
        f"read_restart {restart}", "comm_modify vel yes", f"neighbor {0.5 * D} bin",
        f"neigh_modify every 1 delay 0 check yes binsize {2 * cut}", f"timestep {dt}",
    ])
    # the tolerance is a pair-style setting: reissue the pair style with it
    pair = FlocPairStyle(mu=MU, tc=150 * DT, co=CO, drag=True, tolerance=tolerance)
    lmp.commands_list(pair.commands() + [
        f"variable fx atom {gamma:.17g}*{G}*(y-0.5)",     # drag of u_f = (G y, 0, 0)
        "fix shear all addforce v_fx 0 0", "fix integrate all nve/sphere", "run 0"])
    d0 = resistance_diagnostics(lmp)
    t0 = time.perf_counter()
    lmp.command(f"run {steps}")
    ms = (time.perf_counter() - t0) / steps * 1e3
    d1 = resistance_diagnostics(lmp)
    v = gather_by_id(lmp, "v")
    lmp.close()
    it = (d1["cg_iterations_total"] - d0["cg_iterations_total"]) / max(1.0, d1["cg_solves"] - d0["cg_solves"])
    return v, ms, it


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--n", type=int, default=2000, help="spheres in the floc")
    ap.add_argument("--out", default=os.path.join(REPO, "docs"))
    args = ap.parse_args()
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        restart = os.path.join(tmp, "floc.restart")
        relaxed_state(args.n, restart)
        v_ref, _, it_ref = sheared_run(restart, 1e-10, args.steps)
        rel = v_ref - v_ref.mean(axis=0)
        scale = np.sqrt((rel ** 2).sum(axis=1).mean())
        # the time-step error of the scheme itself: the same time at dt_p / 10
        v_fine, _, _ = sheared_run(restart, 1e-10, 10 * args.steps, DT / 10)
        dt_error = np.sqrt(((v_ref - v_fine) ** 2).sum(axis=1).mean()) / scale
        rows = []
        print(f"reference (tolerance 1e-10): {it_ref:.1f} CG iterations per step; RMS velocity "
              f"relative to the mean {scale:.3e}; time-step error of the converged solve "
              f"(against dt_p/10) {dt_error:.3e}")
        print(f"{'tolerance':>10s} {'CG it./step':>12s} {'ms/step':>8s} {'velocity error':>15s}")
        for tol in TOLERANCES:
            v, ms, it = sheared_run(restart, tol, args.steps)
            err = np.sqrt(((v - v_ref) ** 2).sum(axis=1).mean()) / scale
            rows.append((tol, it, ms, err))
            print(f"{tol:10.0e} {it:12.2f} {ms:8.2f} {err:15.3e}")
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "resistance_tolerance.csv")
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(("tolerance", "cg_iterations_per_step", "ms_per_step", "velocity_error"))
        w.writerows([(f"{a:g}", f"{b:.3f}", f"{c:.4g}", f"{d:.4g}") for a, b, c, d in rows])
        w.writerow(("time-step error (converged, dt_p vs dt_p/10)", "", "", f"{dt_error:.4g}"))
    plot(rows, dt_error, os.path.join(args.out, "resistance_tolerance.png"), args)
    print(f"wrote {path}")


def plot(rows, dt_error, path, args) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    tol, it, ms, err = (np.array(c) for c in zip(*rows))
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].loglog(tol, err, "o-", label="solve error (against tolerance 1e-10)")
    for a in ax:
        a.axhline(dt_error, color="C3", lw=0.8, label="time-step error (dt_p against dt_p/10)")
    ax[0].axvline(1e-3, color="k", ls="--", lw=0.7)
    ax[0].text(1e-3, err.min(), " default", fontsize=8)
    ax[0].set_xlabel("tolerance")
    ax[0].legend(fontsize=8)
    ax[0].set_ylabel(f"velocity error after {args.steps} steps\n(RMS, relative to the floc's "
                     "internal motion)")
    ax[1].plot(it, err, "o-")
    for t, k, e in zip(tol, it, err):
        ax[1].annotate(f"{t:g}", (k, e), textcoords="offset points", xytext=(4, 3), fontsize=7)
    ax[1].set_yscale("log")
    ax[1].set_xlabel("CG iterations per step (the cost: one lubrication matvec each)")
    ax[1].set_ylabel("velocity error")
    fig.suptitle(f"implicit lubrication solve: a sheared cohesive floc of {args.n} Flo9 spheres "
                 "(G = 0.62, dt_p = 0.003)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
