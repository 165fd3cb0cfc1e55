"""PNG figures of a turbulence run (matplotlib, Agg): statistics time series (paper
fig. temporal evolution of box-averaged quantities and box-averaged absolute fluid
velocity), window-averaged spectra, and a vorticity-modulus slice (paper fig. the
modulus of vorticity, |omega| / G in the plane z = 0.5)."""
from __future__ import annotations

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def plot_timeseries(series: dict, window: tuple[float, float], path: str, title: str) -> None:
    """eta, u_rms, Re_lambda, G and <|u_i|> against t; the averaging window shaded."""
    panels = [("eta", r"$\eta$"), ("u_rms", r"$u_{rms}$"), ("Re_lambda", r"$Re_\lambda$"),
              ("G", r"$G$"), ("epsilon", r"$\epsilon$"), (None, r"$\langle|u_i|\rangle$")]
    fig, axes = plt.subplots(3, 2, figsize=(10, 9), sharex=True)
    t = series["t"]
    for ax, (key, label) in zip(axes.ravel(), panels):
        if key is None:
            for k, lab in (("mean_abs_u", "u"), ("mean_abs_v", "v"), ("mean_abs_w", "w")):
                ax.plot(t, series[k], label=rf"$\langle|{lab}|\rangle$", lw=1)
            ax.legend(fontsize=8)
        else:
            ax.plot(t, series[key], lw=1)
        ax.axvspan(*window, color="0.9", zorder=0)
        ax.set_ylabel(label)
    for ax in axes[-1]:
        ax.set_xlabel("t")
    fig.suptitle(f"{title}: box averages (shaded: averaging window)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_spectra(spec: dict, eta: float, path: str, title: str) -> None:
    """Window-averaged E_11, E_22, E_33 and the shell spectrum E against k eta."""
    fig, ax = plt.subplots(figsize=(6.5, 5))
    for key in ("E11", "E22", "E33"):
        sel = spec["k"] > 0
        ax.loglog(spec["k"][sel] * eta, spec[key][sel], lw=1, label=key.replace("E", "E_"))
    sel = (spec["k_shell"] > 0) & (spec["E"] > 0)
    ax.loglog(spec["k_shell"][sel] * eta, spec["E"][sel], "k", lw=1.5, label="E (shell)")
    kk = spec["k_shell"][sel] * eta
    if kk.size > 2:
        ref = spec["E"][sel][1] * (kk / kk[1]) ** (-5.0 / 3.0)
        ax.loglog(kk, ref, "k:", lw=0.8, label=r"$k^{-5/3}$")
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel(r"$k\eta$")
    ax.set_ylabel("spectral density")
    ax.set_ylim(bottom=max(1e-14, spec["E"][sel].min() if sel.any() else 1e-14))
    ax.legend(fontsize=8)
    ax.set_title(f"{title}: spectra averaged over the window")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_vorticity_slice(wmag: np.ndarray, g: float, time: float, path: str,
                         title: str) -> None:
    """|omega| / G in the plane z = 0.5; ``wmag`` is (N, N) indexed [x, y]."""
    fig, ax = plt.subplots(figsize=(6, 5.2))
    im = ax.imshow(wmag.T / g, origin="lower", extent=(0, 1, 0, 1), cmap="viridis")
    fig.colorbar(im, ax=ax, label=r"$|\omega| / G$")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(f"{title}: vorticity modulus, z = 0.5, t = {time:.1f}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
