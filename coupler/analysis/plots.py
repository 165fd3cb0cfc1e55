"""PNG figures of the paper's section 4 figure types (matplotlib, Agg backend)."""
from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import stages  # noqa: E402
from .alignment import PAIRS, SIZE_CLASSES  # noqa: E402


def _save(fig, out_dir, name):
    path = os.path.join(out_dir, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_all(results, out_dir: str, eta: float | None) -> list[str]:
    """Write the PNGs; returns their paths. Lengths in simulation units."""
    fr = results.statistics.frames
    t = fr["time"]
    st = results.stage
    paths = []

    fig, ax = plt.subplots(figsize=(5, 3.6))                       # fig:Nf_t
    ax.plot(t, fr["N_f"], "k-")
    if np.isfinite(st["t_eq"]):
        # a provisional equilibrium (no plateau yet) is said so in the legend
        tag = "" if st["reached"] else " (provisional: no plateau yet)"
        ax.axvline(st["t_eq"], ls="--", c="gray", label=f"$t_{{eq}}$ = {st['t_eq']:.3g}{tag}")
        ax.axhline(st["N_f_eq"], ls=":", c="gray", label=f"$N_{{f,eq}}$ = {st['N_f_eq']:.4g}")
        ax.legend(fontsize=8)
    ax.set(xlabel="t", ylabel="$N_f$", title="number of flocs")
    paths.append(_save(fig, out_dir, "N_f.png"))

    fig, ax = plt.subplots(figsize=(5, 3.6))                       # fig:Nf_t_varying_Nplocal
    for col, lab in (("N_f_1", "$N_p=1$"), ("N_f_2", "$N_p=2$"), ("N_f_3", "$N_p=3$"),
                     ("N_f_gt3", "$N_p>3$")):
        ax.plot(t, fr[col], label=lab)
    ax.set(xlabel="t", ylabel="number of flocs", yscale="log", title="flocs by $N_p$")
    ax.legend()
    paths.append(_save(fig, out_dir, "N_p_classes.png"))

    tr = results.transitions.table
    big = eta is not None and tr["t_start"].size
    fig, axs = plt.subplots(1, 2 if big else 1, figsize=(9 if big else 5, 3.6), squeeze=False)
    ax = axs[0, 0]                                                 # fig:PDF_Nplocal, PDF_Re2e3
    for col in ("theta_id", "theta_ad", "theta_br", "theta_id_gro", "theta_id_shr"):
        ax.plot(tr["t_start"], tr[col], label=col.replace("theta_", r"$\theta$ "))
    ax.set(xlabel="t (start of interval)", ylabel="fraction",
           title="transitions over $\\Delta T$")
    ax.legend(fontsize=7)
    if big:                                                        # fig:Re5e3_Ds5e4_theta_big
        ax = axs[0, 1]
        for col in ("theta_big", "theta_big_id_gro", "theta_big_id_shr", "theta_big_ad",
                    "theta_big_br"):
            ax.plot(tr["t_start"], tr[col], label=col.replace("theta_", r"$\theta$ "))
        ax.set(xlabel="t (start of interval)", ylabel="fraction", title="big flocs ($D_f>\\eta$)")
        ax.legend(fontsize=7)
    paths.append(_save(fig, out_dir, "theta.png"))

    fig, axs = plt.subplots(1, 3, figsize=(13, 3.6))              # fig:temporal evolution
    ax = axs[0]
    ax.plot(t, fr["D_f_mean"], label=r"$\overline{D}_f$")
    ax.plot(t, fr["D_g_mean"], label=r"$\overline{D}_g$")
    ax.plot(t, fr["D_f_max"], label=r"$D_{f,max}$", alpha=0.6)
    fit = results.fit
    if np.isfinite(fit["b1"]):
        tf = t[t <= fit["t_max"]]
        ax.plot(tf, fit["b1"] * (np.exp(fit["b2"] * (tf - fit["t0"])) - 1) + results.d_p, "k--",
                label=f"fit: $b_2$ = {fit['b2']:.3g}")
    if eta is not None:
        ax.axhline(eta, c="gray", ls=":", label=r"$\eta$")
    ax.set(xlabel="t", ylabel="length", yscale="log", title="floc size")
    ax.legend(fontsize=7)
    ax = axs[1]
    ax.plot(t, fr["n_f_mean"], label=r"$\overline{n}_f$")
    ax.plot(t, fr["n_f_lar_mean"], label=r"$\overline{n}_{f,lar}$ ($N_p\geq 3$)")
    ax.set(xlabel="t", ylabel="fractal dimension", title="floc shape")
    ax.legend(fontsize=7)
    ax = axs[2]                                                    # fig:Df_speed_t_varying_G
    gr = results.growth_rate
    if gr["time"].size:
        ax.plot(gr["time"], gr["dDf_dt"], "k-")
    ax.set(xlabel="t", ylabel=r"$d\overline{D}_f/dt$", title="growth rate (eq:fitting_Df fit)")
    paths.append(_save(fig, out_dir, "sizes.png"))

    sd = results.size_distribution                                 # fig:floc_size_distribution
    fig, ax = plt.subplots(figsize=(5, 3.6))
    centres = 0.5 * (sd["edges"][1:] + sd["edges"][:-1])
    ok = sd["pdf"] > 0
    ax.semilogy(centres[ok], sd["pdf"][ok], "o-")
    when = (f"t >= {st['t_eq']:.3g}" if np.isfinite(st["t_eq"]) else "all frames")
    ax.set(xlabel="$D_f/D_p$", ylabel="PDF",
           title=f"size distribution ({when}, bins {stages.SIZE_BIN})")
    paths.append(_save(fig, out_dir, "size_distribution.png"))

    al = results.alignment                                         # fig:Alignment of linear flocs
    if al is not None:
        centres = 0.5 * (al.bin_edges[1:] + al.bin_edges[:-1])
        groups = (("xf_e", r"$x_f$ vs $e_m$"), ("eomega_e", r"$e_\omega$ vs $e_m$"),
                  ("xf_eL", r"$x_f$ vs $e_{Lm}$"), ("eomega_eL", r"$e_\omega$ vs $e_{Lm}$"))
        fig, axs = plt.subplots(3, 4, figsize=(13, 8.5), sharex=True)
        for c, cname in enumerate(SIZE_CLASSES):
            for g, (prefix, title) in enumerate(groups):
                ax = axs[c, g]
                drawn = False
                for m in (1, 2, 3):
                    q = PAIRS.index(f"{prefix}{m}")
                    if np.isfinite(al.pdf[c, q]).any():
                        ax.plot(centres, al.pdf[c, q], label=f"m={m}")
                        drawn = True
                ax.set_title(f"{title}, {cname} (n={al.counts[c]})", fontsize=8)
                if c == 2:
                    ax.set_xlabel(r"$|\cos\alpha|$")
                if g == 0:
                    ax.set_ylabel("PDF")
                if drawn:
                    ax.legend(fontsize=6)
        paths.append(_save(fig, out_dir, "alignment.png"))
    return paths
