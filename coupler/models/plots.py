"""Figures of section 5 (matplotlib, Agg backend): model vs simulation and ``n_f`` vs ``D_f/D_p``."""
from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend first)
import numpy as np  # noqa: E402

MODEL_COLORS = {"Present model": "tab:red", "Combined model": "tab:blue",
                "Zhao et al. (2020)": "0.45"}
LINESTYLES = ("-", "--", ":", "-.")


def _save(fig, path) -> str:
    path = os.fspath(path)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return path


def plot_model_comparison(predictions, path, data: dict | None = None, D_p: float | None = None,
                          title: str = "") -> str:
    """Two panels as fig:new_model_comparsion: (a) ``D_f/D_p`` vs ``t`` [T0], (b) ``n_f`` vs ``t``.

    ``predictions``: :class:`~coupler.models.zhao2020.ModelPrediction` objects; the first of
    each model is drawn solid, further ones (other coefficients) dashed, then dotted.
    ``data``: optional frames (``time``, ``D_f_mean``, and ``n_f_mean``), drawn as points,
    with ``D_p`` [L0] to scale ``D_f``. Returns the PNG path.
    """
    fig, (ax_d, ax_n) = plt.subplots(1, 2, figsize=(10, 4))
    if data is not None:
        if D_p is None:
            raise ValueError("D_p is needed to plot simulation D_f/D_p")
        kw = dict(s=8, color="k", alpha=0.6, label="simulation", zorder=1)
        ax_d.scatter(data["time"], np.asarray(data["D_f_mean"]) / D_p, **kw)
        nf_key = next((k for k in ("n_f_mean", "n_f_lar_mean") if k in data), None)
        if nf_key:
            ax_n.scatter(data["time"], data[nf_key], **{**kw, "label": f"simulation ({nf_key})"})
    seen: dict = {}
    for pred in predictions:
        k = seen.get(pred.name, 0)
        seen[pred.name] = k + 1
        style = dict(color=MODEL_COLORS.get(pred.name, None), ls=LINESTYLES[k % len(LINESTYLES)],
                     lw=1.8, label=pred.label, zorder=2)
        ax_d.plot(pred.t, pred.D_f_over_D_p, **style)
        ax_n.plot(pred.t, pred.n_f, **style)
    ax_d.set(xlabel="t", ylabel=r"$\overline{D}_f / D_p$", title="(a) mean floc size")
    ax_n.set(xlabel="t", ylabel=r"$\overline{n}_f$", title="(b) mean fractal dimension",
             ylim=(0.9, 3.1))
    ax_d.legend(fontsize=7)
    ax_n.legend(fontsize=7)
    if title:
        fig.suptitle(title)
    return _save(fig, path)


def plot_nf_vs_size(path, data=(), curves=(), title: str = "", log_x: bool = False) -> str:
    """``n_f`` vs ``D_f/D_p`` as fig:relation_Df_nf: measured points and relation curves.

    ``data``: ``(label, D_f/D_p, n_f)`` point sets; ``curves``: ``(label, D_f/D_p, n_f)``
    lines (e.g. power-law fits, Khelifa & Hill, the new relation). Returns the PNG path.
    """
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    markers = "os^vD<>"
    for i, (label, d, n) in enumerate(data):
        ax.scatter(d, n, s=10, marker=markers[i % len(markers)], alpha=0.6, label=label)
    for i, (label, d, n) in enumerate(curves):
        ax.plot(d, n, ls=LINESTYLES[i // 7 % len(LINESTYLES)], lw=1.6, label=label)
    # n_f > 3 would be denser than compact; curves that enter it are cut at the top.
    top = max([3.5] + [float(np.nanmax(n)) * 1.05 for _, _, n in data if np.size(n)])
    ax.axhspan(3.0, top, color="0.9", zorder=0, label=r"$n_f > 3$ (denser than compact)")
    ax.set(xlabel=r"$\overline{D}_f / D_p$", ylabel=r"$\overline{n}_f$", title=title,
           ylim=(0.9, top))
    if log_x:
        ax.set_xscale("log")
    ax.legend(fontsize=7)
    return _save(fig, path)


def plot_k2_parity(path, k2, laws, labels=(), title: str = "") -> str:
    """Measured ``k_2`` of each run against the fitted laws' ``k_2`` (log-log, 1:1 line).

    ``k2``: one value per run; ``laws``: ``(label, predicted k2 per run)``; ``labels``:
    run names written next to the points. Returns the PNG path.
    """
    k2 = np.asarray(k2, float)
    fig, ax = plt.subplots(figsize=(5.2, 4.6))
    values = [k2] + [np.asarray(pred, float) for _, pred in laws]
    lo = min(float(np.min(v[v > 0])) for v in values) / 1.5
    hi = max(float(np.max(v)) for v in values) * 1.5
    ax.plot([lo, hi], [lo, hi], color="0.6", lw=1, label="1:1")
    for (label, pred), marker in zip(laws, "os^"):
        ax.scatter(k2, pred, marker=marker, s=22, label=label)
    for x, y, name in zip(k2, np.asarray(laws[0][1], float) if laws else k2, labels):
        ax.annotate(name, (x, y), fontsize=6, xytext=(3, 3), textcoords="offset points")
    ax.set(xscale="log", yscale="log", xlim=(lo, hi), ylim=(lo, hi), xlabel=r"$k_2$ of the run",
           ylabel=r"$k_2$ of the law", title=title)
    ax.legend(fontsize=7)
    return _save(fig, path)
