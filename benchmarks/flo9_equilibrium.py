"""Flo9 to the equilibrium stage with rigid contacts, against the paper's contact calibration.

Runs (or resumes) the two cases ``cases/Flo9_64.toml`` (rigid contacts, the default) and
``cases/Flo9_64_paper_contacts.toml`` (Biegert et al.'s calibration alone), analyses their
dumps with ``coupler analyse`` and writes, for docs/flo9_equilibrium.md:

* ``docs/flo9_equilibrium.csv``: per dumped frame and run, N_f (and by N_p = 1, 2, 3, > 3),
  mean D_f, mean D_g, largest D_f, mean n_f of flocs with N_p >= 3, theta_big, the number of
  touching pairs and their overlap median, 99th percentile and maximum (``coupler analyse``'s
  frames.csv columns of the same names, docs/analysis.md);
* ``docs/flo9_equilibrium.png``: the same against time, both runs;
* the equilibrium stage (N_f,eq, t_eq; paper section 4.1) and the wall time of each run.

    python benchmarks/flo9_equilibrium.py --runs-dir runs            # run, analyse, collect
    python benchmarks/flo9_equilibrium.py --runs-dir runs --collect  # collect only

A run that was interrupted is resumed from its last checkpoint (``coupler run --resume``).
Each run takes 2-3 hours on one core of the 2-core development machine.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)
CASES = {"rigid": "Flo9_64", "paper": "Flo9_64_paper_contacts"}
D_P = 0.008
ETA = 2.25 * D_P        # Kolmogorov length of Tur5 (paper, table of the Flo cases: eta/D_p)
COLUMNS = ("time", "N_f", "N_f_1", "N_f_2", "N_f_3", "N_f_gt3", "D_f_mean", "D_g_mean",
           "D_f_max", "n_f_lar_mean", "theta_big", "contacts", "overlap_median", "overlap_p99",
           "overlap_max")


def run_and_analyse(runs_dir: str, name: str) -> None:
    """`coupler run` (resumed when the directory holds a checkpoint), then `coupler analyse`."""
    out = os.path.join(runs_dir, name)
    cmd = [sys.executable, "-m", "coupler", "run", os.path.join(REPO, "cases", f"{name}.toml"),
           "--out", out]
    if os.path.exists(os.path.join(out, "checkpoints", "latest")):
        cmd.append("--resume")
    env = dict(os.environ, PYTHONPATH=REPO + os.pathsep + os.environ.get("PYTHONPATH", ""))
    subprocess.run(cmd, check=True, env=env)
    subprocess.run([sys.executable, "-m", "coupler", "analyse", out, "--out",
                    os.path.join(out, "analysis"), "--quiet"], check=True, env=env)


def read_frames(path: str) -> dict:
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def collect(runs_dir: str) -> None:
    from coupler.analysis.stages import equilibrium_stage

    table, runs = [], {}
    for label, name in CASES.items():
        out = os.path.join(runs_dir, name)
        fr = read_frames(os.path.join(out, "analysis", "frames.csv"))
        runs[label] = fr
        with open(os.path.join(out, "summary.json")) as fh:
            summary = json.load(fh)
        stage = equilibrium_stage(fr["time"], fr["N_f"])
        p99, mx = fr["overlap_p99"], fr["overlap_max"]
        print(f"{label:6s} ({name}): t = 0 .. {fr['time'][-1]:g}, {len(fr['time'])} frames; "
              f"N_f {fr['N_f'][0]:.0f} -> {fr['N_f'][-1]:.0f}; N_f,eq = {stage['N_f_eq']:.0f}, "
              f"t_eq = {stage['t_eq']:.4g} (plateau {'reached' if stage['reached'] else 'NOT reached'}, "
              f"drift {stage['drift']:+.3f}); mean D_f/D_p at the end "
              f"{fr['D_f_mean'][-1] / D_P:.3f}, n_f,lar {fr['n_f_lar_mean'][-1]:.3f}")
        print(f"        overlaps of touching pairs over all frames: 99th percentile <= "
              f"{np.nanmax(p99):.4f} D_p, maximum <= {np.nanmax(mx):.4f} D_p "
              f"(last frame {p99[-1]:.4f} / {mx[-1]:.4f}; {fr['contacts'][-1]:.0f} contacts)")
        print(f"        wall {summary['wall_s'] / 3600:.2f} h (+ spin-up "
              f"{summary.get('spinup_s', 0.0) / 60:.1f} min); n_sub {summary.get('n_sub')}; "
              f"timers {json.dumps({k: round(v) for k, v in summary['timers_s'].items()})}; "
              f"contacts {json.dumps({k: round(v, 6) for k, v in summary['contacts'].items()})}")
        for i in range(len(fr["time"])):
            table.append([label] + [fr[c][i] for c in COLUMNS])
    path = os.path.join(REPO, "docs", "flo9_equilibrium.csv")
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(("contacts_model",) + COLUMNS)
        for row in table:
            w.writerow([row[0]] + [f"{v:.6g}" for v in row[1:]])
    print(f"wrote {path}")
    plot(runs, os.path.join(REPO, "docs", "flo9_equilibrium.png"))


def plot(runs: dict, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    style = {"rigid": dict(color="C0", label="rigid contacts (overlap <= 1% D_p)"),
             "paper": dict(color="C3", label="paper's calibration alone")}
    fig, axs = plt.subplots(2, 2, figsize=(11, 7.5), sharex=True)
    for label, fr in runs.items():
        t = fr["time"]
        axs[0, 0].plot(t, fr["N_f"], **style[label])
        axs[0, 1].plot(t, fr["D_f_mean"] / D_P, **style[label])
        axs[1, 0].plot(t, fr["n_f_lar_mean"], **style[label])
        axs[1, 1].semilogy(t, np.maximum(fr["overlap_p99"], 1e-5), lw=1.2, **style[label])
        axs[1, 1].semilogy(t, np.maximum(fr["overlap_max"], 1e-5), lw=0.6, ls=":",
                           color=style[label]["color"])
    axs[0, 1].axhline(ETA / D_P, color="k", lw=0.6, ls="--")
    axs[0, 1].text(0.02, ETA / D_P, r" $\eta$ (the paper: $\overline{D}_f < \eta$ at all times)",
                   transform=axs[0, 1].get_yaxis_transform(), va="bottom", fontsize=8)
    axs[0, 0].set_ylabel("number of flocs $N_f$")
    axs[0, 1].set_ylabel(r"mean Feret diameter $\overline{D}_f / D_p$")
    axs[1, 0].set_ylabel(r"mean fractal dimension $\overline{n}_{f,lar}$ ($N_p \geq 3$)")
    axs[1, 1].set_ylabel("overlap of touching pairs / $D_p$\n(solid: 99th percentile, "
                         "dotted: maximum)")
    axs[1, 1].axhline(0.02, color="k", lw=0.6, ls="--")
    axs[1, 1].axhline(0.05, color="k", lw=0.6, ls="-.")
    axs[1, 1].text(0.3, 0.02, "2%: bound of the 99th percentile", ha="left", va="bottom",
                   transform=axs[1, 1].get_yaxis_transform(), fontsize=7)
    axs[1, 1].text(0.3, 0.05, "5%: bound of the maximum", ha="left", va="bottom",
                   transform=axs[1, 1].get_yaxis_transform(), fontsize=7)
    for ax in axs[1]:
        ax.set_xlabel("time since insertion $t / T_0$")
    axs[0, 0].legend()
    fig.suptitle("Flo9 (Tur5 flow, 64$^3$, trilinear sampling, 10,000 particles)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs-dir", default="runs")
    ap.add_argument("--collect", action="store_true", help="only collect finished analyses")
    args = ap.parse_args()
    if not args.collect:
        for name in CASES.values():
            run_and_analyse(args.runs_dir, name)
    collect(args.runs_dir)


if __name__ == "__main__":
    main()
