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


#: Axis labels with the simulation units (box edge L0, T0 = L0/U0).
T_LABEL = "$t$ ($T_0$)"
LENGTH_LABEL = "length ($L_0$)"
THETA_LABELS = {"theta_id": r"$\theta_{id}$", "theta_ad": r"$\theta_{ad}$",
                "theta_br": r"$\theta_{br}$", "theta_id_gro": r"$\theta_{id,gro}$",
                "theta_id_shr": r"$\theta_{id,shr}$", "theta_big": r"$\theta_{big}$",
                "theta_big_id_gro": r"$\theta_{big,id,gro}$",
                "theta_big_id_shr": r"$\theta_{big,id,shr}$",
                "theta_big_ad": r"$\theta_{big,ad}$", "theta_big_br": r"$\theta_{big,br}$"}


def plot_all(results, out_dir: str, eta: float | None) -> list[str]:
    """Write the PNGs; returns their paths. Lengths in L0, times in T0 (simulation units).
    The equilibrium quantities (t_eq, N_f,eq, the size distribution after t_eq) are drawn
    as such only where the analysis found a plateau; otherwise the figures say
    "provisional". Figures without data (a single frame has no transitions) are not
    written."""
    fr = results.statistics.frames
    t = fr["time"]
    st = results.stage
    reached = bool(st["reached"])
    paths = []

    fig, ax = plt.subplots(figsize=(5, 3.6))                       # paper: N_f(t)
    ax.plot(t, fr["N_f"], "k-")
    if reached:
        ax.axvline(st["t_eq"], ls="--", c="gray", label=f"$t_{{eq}}$ = {st['t_eq']:.3g}")
        ax.axhline(st["N_f_eq"], ls=":", c="gray", label=f"$N_{{f,eq}}$ = {st['N_f_eq']:.4g}")
        ax.legend(fontsize=8)
    frozen = reached and not st.get("breakage", 1.0) > 0
    ax.set(xlabel=T_LABEL, ylabel="$N_f$",
           title="number of flocs" + (" (plateau without breakage: frozen?)" if frozen else
                                      "" if reached else " (no plateau yet)"))
    paths.append(_save(fig, out_dir, "N_f.png"))

    fig, ax = plt.subplots(figsize=(5, 3.6))                       # paper: N_f by N_p
    for col, lab in (("N_f_1", "$N_p=1$"), ("N_f_2", "$N_p=2$"), ("N_f_3", "$N_p=3$"),
                     ("N_f_gt3", "$N_p>3$")):
        ax.plot(t, fr[col], label=lab)
    ax.set(xlabel=T_LABEL, ylabel="number of flocs", yscale="log", title="flocs by $N_p$")
    ax.legend()
    paths.append(_save(fig, out_dir, "N_p_classes.png"))

    tr = results.transitions.table
    if tr["t_start"].size:
        paths.append(_plot_transitions(tr, eta, out_dir))

    fig, axs = plt.subplots(1, 3, figsize=(13, 3.6))              # paper: temporal evolution
    ax = axs[0]
    ax.plot(t, fr["D_f_mean"], label=r"$\overline{D}_f$")
    ax.plot(t, fr["D_g_mean"], label=r"$\overline{D}_g$")
    ax.plot(t, fr["D_f_max"], label=r"$D_{f,max}$", alpha=0.6)
    fit = results.fit
    if np.isfinite(fit["b1"]):
        tf = t[t <= fit["t_max"]]
        ax.plot(tf, fit["b1"] * (np.exp(fit["b2"] * (tf - fit["t0"])) - 1) + results.d_p, "k--",
                label=f"fit $b_1(e^{{b_2 t}}-1)+D_p$, $b_2$ = {fit['b2']:.3g}")
    if eta is not None:
        ax.axhline(eta, c="gray", ls=":", label=r"$\eta$")
    ax.set(xlabel=T_LABEL, ylabel=LENGTH_LABEL, yscale="log", title="floc size")
    ax.legend(fontsize=7)
    ax = axs[1]
    ax.plot(t, fr["n_f_mean"], label=r"$\overline{n}_f$")
    ax.plot(t, fr["n_f_lar_mean"], label=r"$\overline{n}_{f,lar}$ ($N_p\geq 3$)")
    ax.set(xlabel=T_LABEL, ylabel="fractal dimension", title="floc shape")
    ax.legend(fontsize=7)
    ax = axs[2]                                                    # paper: growth rate
    gr = results.growth_rate
    if t.size > 4:             # measured: centred differences, smoothed over 5 frames
        rate = np.convolve(np.gradient(fr["D_f_mean"], t), np.ones(5) / 5, mode="same")
        ax.plot(t[2:-2], rate[2:-2], c="gray", lw=0.8, label="measured (5-frame mean)")
    if gr["time"].size:
        ax.plot(gr["time"], gr["dDf_dt"], "k-", label="of the fit")
    if t.size > 4 or gr["time"].size:
        ax.legend(fontsize=7)
    ax.set(xlabel=T_LABEL, ylabel=r"$d\overline{D}_f/dt$ ($L_0/T_0$)",
           title="growth rate of the mean size" + ("" if reached else " (provisional)"))
    paths.append(_save(fig, out_dir, "sizes.png"))

    sd = results.size_distribution                                 # paper: size distribution
    fig, ax = plt.subplots(figsize=(5, 3.6))
    centres = 0.5 * (sd["edges"][1:] + sd["edges"][:-1])
    ok = sd["pdf"] > 0
    ax.semilogy(centres[ok], sd["pdf"][ok], "o-")
    when = (f"$t \\geq t_{{eq}}$ = {st['t_eq']:.3g}" if reached else
            f"provisional: $t \\geq$ {st['t_eq']:.3g}, no plateau yet" if np.isfinite(st["t_eq"])
            else "all frames")
    ax.set(xlabel="$D_f/D_p$", ylabel="PDF")
    ax.set_title(f"size distribution, {when}\n(bins of {stages.SIZE_BIN} $D_p$)", fontsize=9)
    paths.append(_save(fig, out_dir, "size_distribution.png"))

    if results.big_growth is not None and results.big_growth.episodes["duration"].size:
        paths.append(_plot_big_growth(results.big_growth, out_dir))
    paths.append(_plot_floc_history(results, eta, out_dir))

    al = results.alignment                                         # fig:Alignment of linear flocs
    if al is not None:
        centres = 0.5 * (al.bin_edges[1:] + al.bin_edges[:-1])
        # e_omega vs e_m and x_f vs e_Lm are not results: e_omega is parallel to e_2 and
        # x_f to e_L1 by construction (alignment.py), so those columns are not drawn
        groups = (("xf_e", r"$x_f$ vs $e_m$"), ("eomega_eL", r"$e_\omega$ vs $e_{Lm}$"))
        fig, axs = plt.subplots(3, 2, figsize=(8, 8.5), sharex=True)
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
                else:
                    ax.text(0.5, 0.5, "no flocs of this class", ha="center", va="center",
                            transform=ax.transAxes, fontsize=8, color="gray")
        fig.suptitle(r"alignment of linear flocs ($e_\omega \parallel e_2$ and "
                     r"$x_f \parallel e_{L1}$ by construction: not drawn)", fontsize=9)
        paths.append(_save(fig, out_dir, "alignment.png"))
    return paths


def _plot_transitions(tr, eta, out_dir) -> str:
    """theta.png: the fractions of the transitions over Delta T (paper: PDF of the
    transitions), with eta the big-floc fractions and their ratios to all flocs' (the
    paper's ratio panel: which share of each transition the big flocs make)."""
    big = eta is not None
    fig, axs = plt.subplots(1, 3 if big else 1, figsize=(14 if big else 5, 3.6), squeeze=False)
    ax = axs[0, 0]
    for col in ("theta_id", "theta_ad", "theta_br", "theta_id_gro", "theta_id_shr"):
        ax.plot(tr["t_start"], tr[col], label=THETA_LABELS[col])
    ax.set(xlabel=r"$t$ at the start of $\Delta T$ ($T_0$)", ylabel="fraction of all flocs",
           title=r"transitions over $\Delta T$")
    ax.legend(fontsize=7)
    if big:
        ax = axs[0, 1]
        for col in ("theta_big", "theta_big_id_gro", "theta_big_id_shr", "theta_big_ad",
                    "theta_big_br"):
            ax.plot(tr["t_start"], tr[col], label=THETA_LABELS[col])
        ax.set(xlabel=r"$t$ at the start of $\Delta T$ ($T_0$)", ylabel="fraction of all flocs",
               title=r"big flocs ($D_f > \eta$)")
        ax.legend(fontsize=7)
        ax = axs[0, 2]
        with np.errstate(invalid="ignore", divide="ignore"):
            for big_col, col in (("theta_big_br", "theta_br"), ("theta_big_ad", "theta_ad"),
                                 ("theta_big_id_gro", "theta_id_gro"),
                                 ("theta_big_id_shr", "theta_id_shr")):
                ax.plot(tr["t_start"], tr[big_col] / tr[col],
                        label=f"{THETA_LABELS[big_col]} / {THETA_LABELS[col]}")
        ax.set(xlabel=r"$t$ at the start of $\Delta T$ ($T_0$)", ylabel="ratio", ylim=(0, 1.05),
               title="share of the big flocs")
        ax.legend(fontsize=7)
    return _save(fig, out_dir, "theta.png")


def _plot_big_growth(bg, out_dir) -> str:
    """big_growth.png: the episodes of big flocs (paper section 4.6): the time each kept
    growing (Delta t_big,gro) against its start, and the distributions of that time and of
    the time the floc stayed big and whole, for the completed episodes."""
    ep = bg.episodes
    grown, done = ~ep["growth_censored"], ~ep["censored"]
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6))
    ax = axs[0]
    ax.plot(ep["start"][grown], ep["growth"][grown], ".", ms=3, label="completed")
    if (~grown).any():
        ax.plot(ep["start"][~grown], ep["growth"][~grown], "x", ms=3, c="gray",
                label="cut by the run's start or end")
    ax.set(xlabel=r"start of the episode ($T_0$)", ylabel=r"$\Delta t_{big,gro}$ ($T_0$)",
           title=r"continuous growth of flocs with $D_f > \eta$")
    ax.legend(fontsize=7)
    ax = axs[1]
    for sel, values, mean, label in ((grown, ep["growth"], bg.mean_growth,
                                      r"growing, $\Delta t_{big,gro}$"),
                                     (done, ep["duration"], bg.mean_duration, "big and whole")):
        if sel.any():
            line = ax.hist(values[sel], bins=30, density=True, histtype="step",
                           label=f"{label}: mean {mean:.3g} ({int(sel.sum())})")[2][0]
            ax.axvline(mean, c=line.get_edgecolor(), ls="--")
    if grown.any() or done.any():
        ax.legend(fontsize=7)
    ax.set(xlabel=r"duration ($T_0$)", ylabel="PDF", title="completed episodes")
    return _save(fig, out_dir, "big_growth.png")


def _plot_floc_history(results, eta, out_dir) -> str:
    """floc_history.png: the largest floc at the end, followed back through its particles
    (paper: the history of single flocs)."""
    h = stages.floc_history(results.statistics.labels, results.statistics.flocs)
    t = results.statistics.frames["time"][h["frame"]]
    fig, axs = plt.subplots(1, 2, figsize=(9, 3.6))
    axs[0].plot(t, h["N_p"], "k-", label="$N_p$ of the floc")
    axs[0].plot(t, h["share"] * h["N_p"][-1], "C1--", lw=0.8,
                label="of which particles of the final floc")
    axs[0].set(xlabel=T_LABEL, ylabel="particles", title="the largest floc at the end")
    axs[0].legend(fontsize=7)
    axs[1].plot(t, h["D_f"], "k-", label="$D_f$")
    if eta is not None:
        axs[1].axhline(eta, c="gray", ls=":", label=r"$\eta$")
    axs[1].set(xlabel=T_LABEL, ylabel=LENGTH_LABEL, title="its size, followed backwards")
    axs[1].legend(fontsize=7)
    return _save(fig, out_dir, "floc_history.png")
