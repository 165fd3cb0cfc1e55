"""A small flocculation scene written by LAMMPS itself, analysed by ``coupler analyse``.

Stock LAMMPS only (the wheel's ``pair_style granular`` with JKR cohesion, no plugin, no
fluid solver): particles with ``D_p = 0.008`` in a periodic box of edge ``L`` are dragged
towards a steady ABC (Arnold-Beltrami-Childress) flow,
``u_f = u0 (sin kz + cos ky, sin kx + cos kz, sin ky + cos kx)``, ``k = 2 pi / L``, by a
Stokes-type force ``-(m/tau_p)(v - u_f)`` (``fix addforce`` with atom-style variables).
The ABC flow is chaotic and divergence-free, so particles collide everywhere; cohesion
binds them and the shear breaks the larger flocs, as in the cellular-flow flocculation of
Zhao et al. (2020). The fluid velocity at each particle is dumped as ``d_ufx d_ufy d_ufz``
(``dump_modify colname``), so the alignment analysis runs too.

This is a demonstration trajectory with a real contact model, not one of the paper's
cases. Run: ``nice -n 10 .venv/bin/python benchmarks/analysis_lammps_scene.py`` (about
2-4 minutes on one core); it writes the run directory (default
/tmp/coupler_lammps_scene) and its analysis, and copies the PNGs to docs/images/.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time

from mpi4py import MPI  # noqa: F401  (before lammps: project convention)
import lammps  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)


def run_scene(run_dir: str, n: int, box: float, t_end: float, every: float, u0: float,
              tau_p: float, gamma: float, seed: int) -> str:
    dt = 1e-4
    os.makedirs(run_dir, exist_ok=True)
    dump = os.path.join(run_dir, "dump.lammpstrj")
    k = 6.283185307179586 / box
    lmp = lammps.lammps(cmdargs=["-log", os.path.join(run_dir, "log.lammps"), "-screen", "none"])
    lmp.commands_string(f"""
        units lj
        atom_style sphere
        boundary p p p
        comm_modify vel yes
        region b block 0 {box} 0 {box} 0 {box} units box
        create_box 1 b
        create_atoms 1 random {n} {seed} NULL overlap 0.0085 maxtry 1000 units box
        set type 1 diameter 0.008
        set type 1 density 2.65
        pair_style granular
        # JKR: Young's modulus, damping rate (mass_velocity: eta_n0 m_eff v_n), Poisson ratio,
        # surface energy
        pair_coeff * * jkr 1000.0 300.0 0.3 {gamma} damping mass_velocity tangential linear_history 300.0 1.0 0.15
        neighbor 0.002 bin
        variable ufx atom {u0}*(sin({k}*z)+cos({k}*y))
        variable ufy atom {u0}*(sin({k}*x)+cos({k}*z))
        variable ufz atom {u0}*(sin({k}*y)+cos({k}*x))
        variable fx atom -mass/{tau_p}*(vx-v_ufx)
        variable fy atom -mass/{tau_p}*(vy-v_ufy)
        variable fz atom -mass/{tau_p}*(vz-v_ufz)
        fix drag all addforce v_fx v_fy v_fz
        fix move all nve/sphere
        timestep {dt}
        dump d all custom {int(round(every / dt))} {dump} id type radius x y z vx vy vz v_ufx v_ufy v_ufz
        dump_modify d time yes format float %.10g colname v_ufx d_ufx colname v_ufy d_ufy colname v_ufz d_ufz
        thermo {int(round(1.0 / dt))}
        run {int(round(t_end / dt))}
    """)
    lmp.close()
    return dump


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run-dir", default="/tmp/coupler_lammps_scene")
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--box", type=float, default=0.16)
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--every", type=float, default=0.05)
    ap.add_argument("--u0", type=float, default=0.5)
    ap.add_argument("--tau-p", type=float, default=0.01)
    ap.add_argument("--gamma", type=float, default=0.002, help="JKR surface energy")
    ap.add_argument("--eta", type=float, default=0.018,
                    help="length scale used as 'eta' for the big-floc statistics")
    ap.add_argument("--dT", type=float, default=0.5)
    ap.add_argument("--docs", action="store_true", help="copy the PNGs to docs/images/")
    args = ap.parse_args()
    t0 = time.perf_counter()
    run_scene(args.run_dir, args.n, args.box, args.t_end, args.every, args.u0, args.tau_p,
              args.gamma, seed=12345)
    print(f"LAMMPS scene: {args.n} particles, box {args.box}, t = 0..{args.t_end}: "
          f"{time.perf_counter() - t0:.0f} s")
    out = os.path.join(args.run_dir, "analysis")
    env = dict(os.environ, PYTHONPATH=REPO)
    proc = subprocess.run([sys.executable, "-m", "coupler", "analyse", args.run_dir, "--eta",
                           str(args.eta), "--dT", str(args.dT), "--quiet", "--out", out],
                          env=env, capture_output=True, text=True)
    print(proc.stdout + proc.stderr)
    if proc.returncode:
        sys.exit(proc.returncode)
    if args.docs:
        dest = os.path.join(REPO, "docs", "images")
        os.makedirs(dest, exist_ok=True)
        for name in sorted(os.listdir(out)):
            if name.endswith(".png"):
                shutil.copy(os.path.join(out, name), os.path.join(dest, f"analysis_{name}"))
        print(f"copied the PNGs to {dest}/analysis_*.png")


if __name__ == "__main__":
    main()
