"""Wet restitution e_wet/e_dry against the collision Stokes number St = rho_s D u/(9 mu) for
several lubrication ranges hlub (and explicit vs stable integration), against the
experimental correlation exp(-35/St) of Legendre et al. (2006).

    python benchmarks/wet_restitution_hlub.py [--out docs]

Writes docs/wet_restitution_hlub.csv and docs/wet_restitution_hlub.png.
"""
import argparse
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from coupler.particles.collisions import D_P, RHO_S, collide

U = 0.05
STOKES = [2, 5, 10, 20, 50, 100, 300, 1000, 1e4]


def e_ratio(st, hlub, lubrication="stable", tc=0.015):
    mu = RHO_S * D_P * U / (9 * st)
    gap0 = 1.1 * hlub * D_P
    with np.errstate(all="ignore"):
        try:
            out = collide(U, tc=tc, mu=mu, hlub=hlub, lubrication=lubrication, gap0=gap0,
                          until_gap=gap0, max_steps=40_000)
        except Exception:          # explicit lubrication can blow up (lost atoms)
            return np.nan
    return -(out["v"][0, 0] - out["v"][1, 0]) / U / 0.97


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="docs")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    variants = [(0.02, "stable"), (0.05, "stable"), (0.1, "stable"), (0.2, "stable"),
                (0.1, "explicit")]
    rows = []
    for hlub, lub in variants:
        for st in STOKES:
            e = e_ratio(st, hlub, lub)
            rows.append((hlub, lub, st, e))
            print(f"hlub {hlub:5.2f} {lub:8s} St {st:8.1f}  e_wet/e_dry {e:8.4f}")
    with open(os.path.join(args.out, "wet_restitution_hlub.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["hlub", "lubrication", "St", "e_wet_over_e_dry"])
        w.writerows(rows)
    fig, ax = plt.subplots(figsize=(6, 4))
    st_fine = np.logspace(0, 4, 200)
    ax.semilogx(st_fine, np.exp(-35 / st_fine), "k--", label="exp(-35/St), Legendre et al. 2006")
    for hlub, lub in variants:
        sel = [(st, e) for h, l, st, e in rows if h == hlub and l == lub]
        st, e = np.array(sel).T
        ax.semilogx(st, np.clip(e, -0.2, 1.2), "o-" if lub == "stable" else "x:",
                    label=f"hlub = {hlub} ({lub})")
    ax.set_xlabel("collision Stokes number St")
    ax.set_ylabel("e_wet / e_dry")
    ax.set_ylim(-0.05, 1.05)
    ax.set_title("pair floc: head-on wet collisions, D = 0.008, u = 0.05")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "wet_restitution_hlub.png"), dpi=120)
    print("wrote", os.path.join(args.out, "wet_restitution_hlub.png"))


if __name__ == "__main__":
    main()
