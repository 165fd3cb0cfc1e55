"""Run the 200-particle test cluster (all forces of pair floc on) and save positions by ID.

    python cluster_run.py OUT.npy --steps N [--write-restart FILE] [--read-restart FILE]
                          [--procs "2 1 1"] [--newton on|off] [--split K]

Used by the tests under `mpirun -np 2` and serially. The cluster straddles x = 0.5, the
boundary between the two ranks of `processors 2 1 1`, so contacts and their tangential
history cross ranks.
"""
import argparse

import numpy as np

from coupler.particles.floc_system import FlocPairStyle, build_spheres, gather_by_id
from coupler.particles.lammps_instance import new_lammps
from floc_scenes import D_P, RHO_S, random_cluster

# Flo9-like wet parameters (Re = 5000), cohesion strong enough to hold contacts
PAIR = FlocPairStyle(mu=1 / 5000, tc=0.015, co=2e-6)
DT = PAIR.tc / 150


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--steps", type=int, required=True)
    ap.add_argument("--write-restart")
    ap.add_argument("--read-restart")
    ap.add_argument("--procs", default=None)
    ap.add_argument("--newton", default="on")
    ap.add_argument("--split", type=int, default=0,
                    help="split the run into two `run` commands after this many steps")
    args = ap.parse_args()
    lmp = new_lammps()
    if args.read_restart:
        cmds = [f"newton {args.newton}"]
        if args.procs:
            cmds.append(f"processors {args.procs}")
        cmds += [f"read_restart {args.read_restart}", "comm_modify vel yes",
                 f"neighbor {D_P} bin", "neigh_modify every 1 delay 0 check yes",
                 f"timestep {DT}", "fix integrate all nve/sphere"]
        lmp.commands_list(cmds)
    else:
        lmp.command(f"newton {args.newton}")
        x, v, omega = random_cluster(200, seed=3)
        build_spheres(lmp, x, D_P, RHO_S, PAIR, DT, v=v, omega=omega, processors=args.procs)
    if args.split:
        lmp.command(f"run {args.split}")
        lmp.command(f"run {args.steps - args.split}")
    else:
        lmp.command(f"run {args.steps}")
    if args.write_restart:
        lmp.command(f"write_restart {args.write_restart}")
    np.save(args.out, np.concatenate([gather_by_id(lmp, "x"), gather_by_id(lmp, "v"),
                                       gather_by_id(lmp, "omega")], axis=1))
    lmp.close()


if __name__ == "__main__":
    main()
