"""Time per step of pair_style floc against LAMMPS' own pair_style granular on the same
configuration, in the same process.

    python benchmarks/pair_floc_vs_granular.py [--steps 2000]

Scenes: 'dilute' = 10,000 spheres D = 0.008, rho_s = 2.65 at random in the unit box
(phi = 0.268%, the paper's loading); 'dense' = a compact floc of 4,000 spheres at local
phi = 0.3 in the middle of the unit box (every particle in several contacts or cohesive
bonds). Two timings per variant: 'static' evaluates the forces (and the neighbor list)
on the frozen initial configuration, the fair per-pair cost; 'dynamic' integrates from
random speeds 0.05, where the different contact laws give different trajectories (numbers
of contacts), so its ratio mixes cost per pair with dynamics.
Variants: floc contact-only (mu 0, Co 0), floc with all forces (Flo9: mu 2e-4, Co 1.2e-7,
rigid contacts, implicit lubrication; the last column is its mean number of conjugate-
gradient iterations per step), granular hertz + damping coeff_restitution + tangential
linear_history (the contact-only peer), and granular dmt (a cohesive normal model, the
closest stock peer of floc with all forces). Prints ms/step and the ratios.
"""
import argparse
import time

import numpy as np

from coupler.particles.floc_system import FlocPairStyle, build_spheres, resistance_diagnostics
from coupler.particles.lammps_instance import new_lammps

D, RHO, DT = 0.008, 2.65, 0.003


def positions(n, phi, seed=1, box=None):
    """n spheres relaxed to no overlap in a periodic cube at volume fraction phi; with
    ``box`` given the cube is placed in the middle of that larger box."""
    from scipy.spatial import cKDTree
    side = (n * np.pi / 6 * D**3 / phi) ** (1 / 3)
    rng = np.random.default_rng(seed)
    x = rng.random((n, 3)) * side
    for _ in range(200):       # push overlapping pairs apart (crude relaxation)
        tree = cKDTree(x, boxsize=side)
        pairs = tree.query_pairs(1.01 * D, output_type="ndarray")
        if len(pairs) == 0:
            break
        d = x[pairs[:, 0]] - x[pairs[:, 1]]
        d -= side * np.round(d / side)
        r = np.linalg.norm(d, axis=1)[:, None]
        push = 0.5 * (1.01 * D - r) * d / np.maximum(r, 1e-12)
        np.add.at(x, pairs[:, 0], push)
        np.add.at(x, pairs[:, 1], -push)
        x %= side
    if box is None:
        return x, side
    return x + 0.5 * (box - side), box


def time_run(x, side, variant, steps, static=False):
    lmp = new_lammps()
    rng = np.random.default_rng(2)
    v = np.zeros_like(x) if static else 0.05 * rng.standard_normal(x.shape)
    if variant.startswith("floc"):
        pair = (FlocPairStyle(mu=0.0, tc=150 * DT) if variant == "floc-contact"
                else FlocPairStyle(mu=2e-4, tc=150 * DT, co=1.2e-7))
    else:
        pair = FlocPairStyle(mu=0.0, tc=150 * DT)     # only for the cutoff/skin set-up
    build_spheres(lmp, x, D, RHO, pair, DT, v=v, box=(side,) * 3, skin=0.5 * D,
                  integrate=not static)
    if variant == "granular-dmt":
        # cohesive peer: DMT normal model (similar stiffness, pull-off 2 pi w R_eff ~ Co)
        lmp.commands_list([
            "pair_style granular",
            "pair_coeff * * dmt 0.0136 0.5 0.22 9.5e-6 damping viscoelastic "
            "tangential linear_history 1e-5 1.0 0.15",
        ])
    if variant == "granular":
        # Hertz stiffness of the same order as floc's calibrated one at u ~ 0.05 (contact
        # time ~ T_c = 150 dt), restitution damping, Coulomb-capped tangential history
        lmp.commands_list([
            "pair_style granular",
            "pair_coeff * * hertz 1e-2 0.5 damping coeff_restitution "
            "tangential linear_history 1e-5 1.0 0.15",
        ])
    lmp.command("run 100")
    before = resistance_diagnostics(lmp) if variant.startswith("floc") else None
    t0 = time.perf_counter()
    lmp.command(f"run {steps}")
    ms = (time.perf_counter() - t0) / steps * 1e3
    iterations = 0.0
    if before is not None:
        after = resistance_diagnostics(lmp)
        solves = after["cg_solves"] - before["cg_solves"]
        if solves:
            iterations = (after["cg_iterations_total"] - before["cg_iterations_total"]) / solves
    lmp.close()
    return ms, iterations


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=2000)
    args = ap.parse_args()
    scenes = {"dilute (N=10000, phi=0.268%)": positions(10_000, 0.00268),
              "dense floc (N=4000, phi=0.30)": positions(4_000, 0.30, box=1.0)}
    print(f"{'scene':30s} {'mode':8s} {'granular':>9s} {'gran-dmt':>9s} {'floc-contact':>13s} "
          f"{'floc-all':>9s} {'contact/gran':>13s} {'all/gran':>9s} {'all/dmt':>8s} "
          f"{'CG it.':>7s}   [ms/step, 1 rank]")
    for name, (x, side) in scenes.items():
        for static in (True, False):
            runs = {var: time_run(x, side, var, args.steps, static)
                    for var in ("granular", "granular-dmt", "floc-contact", "floc-all")}
            t = {var: r[0] for var, r in runs.items()}
            print(f"{name:30s} {'static' if static else 'dynamic':8s} {t['granular']:9.3f} "
                  f"{t['granular-dmt']:9.3f} {t['floc-contact']:13.3f} {t['floc-all']:9.3f} "
                  f"{t['floc-contact'] / t['granular']:13.2f} {t['floc-all'] / t['granular']:9.2f} "
                  f"{t['floc-all'] / t['granular-dmt']:8.2f} {runs['floc-all'][1]:7.1f}")


if __name__ == "__main__":
    main()
