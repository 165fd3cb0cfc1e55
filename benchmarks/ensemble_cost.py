"""Cost of an ensemble (K particle systems in one fluid) against one member, per fluid step,
and what running the fluid one step ahead of the particles saves.

The flow is one-way coupled, so K members share one fluid solve: per fluid step the cost is
the fluid's once plus every member's sampling, injection and LAMMPS substeps. This script
runs the Flo9 scene (Tur5 flow, 10,000 Flo9 particles per member, just inserted: dilute)
as an ensemble of 1 and of K members for a few fluid steps on each grid, each in three
threadings: everything in one thread; the members' LAMMPS in ``member_threads = 2``; and
that plus ``fluid_ahead = true`` (the fluid steps in a thread of its own meanwhile). It
prints, per fluid step, the fluid's and the particles' time (timers) and the wall time of
the step loop (set-up excluded), and the ratios against one member in one thread.

    .venv/bin/python benchmarks/ensemble_cost.py [--grids 64 128] [--members 4] [--steps 10]

With ``--from-run RUN`` it times the three threadings on a real ensemble instead: each
resumes a copy of RUN's newest checkpoint (dumps and analysis left behind) for
``--steps`` fluid steps, so the members are as dense as that run is by then; ``--n-sub``
continues them with another number of particle steps per fluid step, ``--threadings``
picks the threadings, and under ``mpirun -np P`` every rank runs the same copies.

    .venv/bin/python benchmarks/ensemble_cost.py --from-run runs/Flo9_64_seeds --steps 40
    .venv/bin/mpirun -np 2 .venv/bin/python benchmarks/ensemble_cost.py \
        --from-run runs/Flo9_64_seeds/members/seed1 --threadings serial --n-sub 10
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import re
import shutil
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
spinup = 0.0
member_threads = {member_threads}
fluid_ahead = {fluid_ahead}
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


THREADINGS = (("serial", 1, "false"), ("member_threads", 2, "false"),
              ("fluid_ahead", 2, "true"))


def with_threading(case_text: str, member_threads: int, fluid_ahead: str) -> str:
    """A case as run (RUN/case.toml) with its [coupling] threading keys replaced."""
    text = re.sub(r"(?m)^(member_threads|fluid_ahead) = .*\n", "", case_text)
    return text.replace("[coupling]\n", f"[coupling]\nmember_threads = {member_threads}\n"
                                         f"fluid_ahead = {fluid_ahead}\n", 1)


def _states(run_dir: str) -> list[str]:
    """The state.json of every checkpoint of a run copy, newest first."""
    ckpt = os.path.join(run_dir, "checkpoints")
    return sorted(glob.glob(os.path.join(ckpt, "ckpt_*", "state.json")), reverse=True)


def running_on(case_text: str, t_from: float, steps: int) -> str:
    """A case as run with its duration moved past ``t_from`` (T0), so that a copy of a
    finished run, or of one about to finish, still runs its ``steps`` timed fluid steps
    (at most 10 T0 each)."""
    return re.sub(r"(?m)^duration = .*$", f"duration = {t_from + 10.0 * steps!r}", case_text,
                  count=1)


def _set_substeps(run_dir: str, n_sub: int) -> None:
    """Make the checkpoints of a run copy continue with ``n_sub`` particle steps per fluid
    step (every one: a finished run resumes from the one before its last, landing step;
    the run's physics then differ from its start: for timing only)."""
    for path in _states(run_dir):
        with open(path) as fh:
            state = json.load(fh)
        state["n_sub"] = n_sub
        with open(path, "w") as fh:
            json.dump(state, fh)


def time_run(run_dir: str, steps: int, threadings, n_sub: int | None = None) -> None:
    """The ``threadings`` on copies of ``run_dir`` resumed for ``steps`` fluid steps (with
    ``n_sub`` substeps instead of the run's, if given). Under mpirun every rank runs the
    same copy; rank 0 makes it."""
    comm = MPI.COMM_WORLD
    with open(os.path.join(run_dir, "case.toml")) as fh:
        case_text = fh.read()
    if comm.rank == 0:
        print(f"{run_dir} ({comm.size} rank(s){f', n_sub {n_sub}' if n_sub else ''}): "
              f"{'threading':>15} {'wall s/step':>12} {'ratio':>6}")
    base = None
    tmp = comm.bcast(tempfile.mkdtemp() if comm.rank == 0 else None)
    try:
        for label, threads, ahead in THREADINGS:
            if label not in threadings:
                continue
            copy = os.path.join(tmp, label)
            path = os.path.join(tmp, label + ".toml")
            if comm.rank == 0:
                shutil.copytree(run_dir, copy,
                                ignore=shutil.ignore_patterns("dumps", "analysis"))
                if n_sub:
                    _set_substeps(copy, n_sub)
                with open(_states(copy)[0]) as fh:
                    t_from = json.load(fh)["particle_time"]
                with open(path, "w") as fh:
                    fh.write(running_on(with_threading(case_text, threads, ahead), t_from,
                                        steps))
            comm.Barrier()
            summary = run_case(path, copy, comm, resume=True, quiet=True, max_steps=steps)
            wall = summary["loop_s"] / steps
            base = base or wall
            if comm.rank == 0:
                print(f"{'':>{len(run_dir) + 1}} {label:>15} {wall:>12.4f} "
                      f"{wall / base:>6.2f}", flush=True)
    finally:
        comm.Barrier()
        if comm.rank == 0:
            shutil.rmtree(tmp)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grids", type=int, nargs="+", default=[64, 128])
    ap.add_argument("--members", type=int, default=4)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--from-run", metavar="RUN", help="time an existing ensemble run instead")
    ap.add_argument("--threadings", nargs="+", choices=[t[0] for t in THREADINGS],
                    default=[t[0] for t in THREADINGS], help="with --from-run: which to time")
    ap.add_argument("--n-sub", type=int, help="with --from-run: continue with this many "
                                              "particle steps per fluid step")
    args = ap.parse_args()
    if args.from_run:
        time_run(args.from_run, args.steps, args.threadings, args.n_sub)
        return
    print(f"{'grid':>5} {'members':>8} {'threading':>15} {'fluid s/step':>13} "
          f"{'particles s/step':>17} {'wall s/step':>12} {'wall ratio':>11}")
    with tempfile.TemporaryDirectory() as tmp:
        for grid in args.grids:
            base = None
            for k in (1, args.members):
                members = ", ".join(f'{{name = "s{i}", seed = {i}}}' for i in range(1, k + 1))
                for label, threads, ahead in THREADINGS:
                    name = f"g{grid}_k{k}_{label}"
                    path = os.path.join(tmp, name + ".toml")
                    with open(path, "w") as fh:
                        fh.write(CASE.format(grid=grid, members=members,
                                             member_threads=threads, fluid_ahead=ahead))
                    summary = run_case(path, os.path.join(tmp, name), MPI.COMM_WORLD,
                                       quiet=True, max_steps=args.steps)
                    fluid, particles = loop_seconds_per_step(summary)
                    wall = summary["loop_s"] / summary["fluid_steps"]
                    base = base or wall
                    print(f"{grid:>5} {k:>8} {label:>15} {fluid:>13.4f} {particles:>17.4f} "
                          f"{wall:>12.4f} {wall / base:>11.2f}", flush=True)


if __name__ == "__main__":
    main()
