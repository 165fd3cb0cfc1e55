"""The particle step of a run as it stands, against the calibration of `coupler plan`.

`coupler plan` times the LAMMPS step twice, on the dilute particles of the start and on
the same particles in random flocs of 8 (docs/coupled_runs.md, "Cost"). This script checks
the second figure against a real late state: it restarts the LAMMPS side of a coupled run
from the run's newest checkpoint (the flocs, contact history and fluid velocity the
checkpoint carries; the fluid velocity is then held, drag included), times ``--steps``
fluid steps of the run's substeps, and then runs the plan's calibration of the same case
on the same machine at the same moment.

    .venv/bin/python benchmarks/particle_step.py runs/Flo3_48_linear_seed1 [--steps 40]
    .venv/bin/mpirun -np 2 .venv/bin/python benchmarks/particle_step.py RUN

Prints ms per particle step with the lubricated pairs and CG iterations of each. For a
profile, run it under ``perf record -g`` (docs/pair_floc.md, "Cost"). A solo run only: for
an ensemble, pass one member's directory (RUN/members/NAME).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

from mpi4py import MPI

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)

from coupler.config import load_case  # noqa: E402
from coupler.coupling import planner  # noqa: E402
from coupler.particles.drag_system import DragParticles  # noqa: E402
from coupler.particles.floc_system import FlocPairStyle, resistance_diagnostics  # noqa: E402
from coupler.particles.lammps_instance import new_lammps  # noqa: E402
from coupler.runs.directory import RunDirectory  # noqa: E402


def time_checkpoint(run_dir: str, steps: int, comm) -> dict:
    """ms per particle step of ``run_dir``'s newest checkpoint over ``steps`` fluid steps
    (after one untimed step: LAMMPS' setup), with its diagnostics and the case."""
    case = load_case(os.path.join(run_dir, "case.toml"))
    p = case["particles"]
    if p["pair"] != "floc" or p["engine"] != "lammps":
        raise SystemExit(f"{run_dir}: pair {p['pair']!r} on {p['engine']!r}: this times "
                         "pair floc on LAMMPS")
    ckpts = RunDirectory(run_dir).checkpoints()
    if not ckpts:
        raise SystemExit(f"{run_dir}: no checkpoint (an ensemble: pass RUN/members/NAME)")
    with open(os.path.join(ckpts[0], "state.json")) as fh:
        state = json.load(fh)
    mu = 1.0 / planner.fluid_estimate(case)["re"]
    pair = FlocPairStyle(mu=mu, tc=state["T_c"], hco=p["hco"], hlub=p["hlub"])  # its cutoff
    parts = DragParticles(new_lammps(comm=comm), pair, p["D_p"], p["rho_s"], mu, comm.size,
                          drag=case["coupling"]["drag"])
    parts.from_restart(os.path.join(ckpts[0], "lammps.restart"), state["dt_p"],
                       state["n_sub"], state.get("forces_saved", False))
    linear = case["coupling"]["time_interpolation"] == "linear"
    parts.advance(state["n_sub"], linear=linear)
    before = resistance_diagnostics(parts.lmp)
    t0 = time.perf_counter()
    for _ in range(steps):
        parts.advance(state["n_sub"], linear=linear)
    seconds = comm.allreduce(time.perf_counter() - t0, op=MPI.MAX)
    diag = resistance_diagnostics(parts.lmp)
    parts.lmp.close()
    cg = ((diag["cg_iterations_total"] - before["cg_iterations_total"])
          / max(diag["cg_solves"] - before["cg_solves"], 1.0))
    return {"case": case, "t": state["particle_time"], "dt_p": state["dt_p"],
            "n_sub": state["n_sub"], "ms": 1e3 * seconds / (steps * state["n_sub"]),
            "pairs": diag["lubricated_pairs"], "cg": cg}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="a coupled run's directory (with checkpoints/)")
    ap.add_argument("--steps", type=int, default=40, help="fluid steps timed (default 40)")
    args = ap.parse_args()
    comm = MPI.COMM_WORLD
    real = time_checkpoint(args.run, args.steps, comm)
    case = real["case"]
    est = planner.fluid_estimate(case)
    plan = planner.calibrate_case(case, est, [est["grid"]], dt_p=real["dt_p"], comm=comm)
    if comm.rank == 0:
        print(f"{args.run} ({comm.size} rank(s)), ms per particle step:")
        print(f"  its checkpoint at t = {real['t']:g}: {real['ms']:.2f} ms "
              f"({real['pairs']:.0f} lubricated pairs, {real['cg']:.2f} CG iterations per "
              f"step, {real['n_sub']} substeps per fluid step)")
        print(f"  coupler plan's calibration: {plan['lammps_step'] * 1e3:.2f} ms dilute, "
              f"{plan['lammps_step_flocs'] * 1e3:.2f} ms in flocs of "
              f"{planner.FLOC_CALIBRATION_SIZE} ({plan['lubricated_pairs_flocs']} lubricated "
              f"pairs); the run's step / the plan's in flocs: "
              f"{real['ms'] / (plan['lammps_step_flocs'] * 1e3):.2f}")


if __name__ == "__main__":
    main()
