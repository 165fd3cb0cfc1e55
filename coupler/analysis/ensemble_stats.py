"""Realisations of one case combined: mean and spread of the floc statistics over the
members of a seed ensemble (``coupler compare``), and cases overlaid in one figure."""
from __future__ import annotations

import csv
import glob
import os
import warnings

import h5py
import numpy as np

#: The per-frame statistics combined (columns of frames.csv).
SERIES = ("N_f", "D_f_mean", "n_f_lar_mean", "theta_big")
SERIES_LABELS = {"N_f": "$N_f$", "D_f_mean": r"$\overline{D}_f$ ($L_0$)",
                 "n_f_lar_mean": r"$\overline{n}_{f,lar}$", "theta_big": r"$\theta_{big}$"}


def realisations(path: str) -> list[str]:
    """The run directories of one case: an ensemble's members (``members/*``, sorted), or
    the directory itself."""
    members = sorted(d for d in glob.glob(os.path.join(path, "members", "*"))
                     if os.path.isdir(d))
    return members or [path]


def _frames(analysis_dir: str) -> dict:
    with open(os.path.join(analysis_dir, "frames.csv"), newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) for r in rows]) for k in ("time",) + SERIES}


def _nearest(times: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Index of the entry of the increasing ``times`` nearest to each of ``at``."""
    if times.size == 1:
        return np.zeros(at.size, int)
    i = np.clip(np.searchsorted(times, at), 1, times.size - 1)
    return i - ((at - times[i - 1]) < (times[i] - at))


def combine(analysis_dirs) -> dict:
    """Mean, sample standard deviation (ddof 1; 0 for one realisation) and count of every
    series of :data:`SERIES` over the realisations, at the first realisation's frame times
    where every other one has a frame within half the frame interval (an ensemble's
    members share their frame times; solo runs dump at the first fluid step past each dump
    time, so theirs differ by up to a fluid step). Each realisation's NaN, e.g. n_f,lar
    before flocs of three exist, is left out. Returns dict ``time, count`` and
    ``<series>_mean, <series>_std``."""
    tables = [_frames(d) for d in analysis_dirs]
    times = tables[0]["time"]
    half = 0.5 * float(np.median(np.diff(times))) if times.size > 1 else 0.0
    for t in tables[1:]:
        times = times[np.abs(t["time"][_nearest(t["time"], times)] - times) <= half + 1e-9]
    out = {"time": times}
    for key in SERIES:
        stack = np.full((len(tables), times.size), np.nan)
        for i, t in enumerate(tables):
            stack[i] = t[key][_nearest(t["time"], times)]
        count = np.sum(np.isfinite(stack), axis=0)
        with warnings.catch_warnings():          # all-NaN columns: mean NaN, no warning
            warnings.simplefilter("ignore", RuntimeWarning)
            mean = np.nanmean(stack, axis=0)
            std = np.nanstd(stack, axis=0, ddof=1)
        out[key + "_mean"], out[key + "_std"] = mean, np.where(count > 1, std, 0.0)
        out["count"] = np.maximum(out.get("count", count), count)
    return out


def equilibrium_table(cases: dict) -> list[dict]:
    """Per case (``{label: [analysis dirs]}``): members, how many reached a plateau, and
    the mean and standard deviation of N_f,eq and t_eq over those (analysis.h5 ``stage``)."""
    rows = []
    for label, dirs in cases.items():
        values = []
        for d in dirs:
            with h5py.File(os.path.join(d, "analysis.h5"), "r") as h:
                st = dict(h["stage"].attrs)
            if st.get("reached"):
                values.append((float(st["N_f_eq"]), float(st["t_eq"])))
        v = np.array(values).reshape(-1, 2)
        std = v.std(axis=0, ddof=1) if len(v) > 1 else np.full(2, np.nan)
        rows.append({"case": label, "members": len(dirs), "reached": len(v),
                     "N_f_eq_mean": v[:, 0].mean() if len(v) else np.nan,
                     "N_f_eq_std": std[0], "t_eq_mean": v[:, 1].mean() if len(v) else np.nan,
                     "t_eq_std": std[1]})
    return rows


def write_series(combined: dict, path: str) -> str:
    """compare_series.csv: one row per case and frame time."""
    cols = ["case", "time", "count"] + [f"{k}_{s}" for k in SERIES for s in ("mean", "std")]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for label, table in combined.items():
            for i in range(table["time"].size):
                w.writerow([label] + [f"{table[c][i]:.10g}" for c in cols[1:]])
    return path


def write_equilibrium(rows: list[dict], path: str) -> str:
    """compare_equilibrium.csv: one row per case."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return path


def plot_comparison(combined: dict, path: str, title: str | None = None) -> str:
    """compare.png: one panel per series, one line per case (the mean), its spread
    (one standard deviation) shaded; ``title`` goes before the figure's explanation."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(1, len(SERIES), figsize=(4.2 * len(SERIES), 3.6))
    for ax, key in zip(axs, SERIES):
        for label, table in combined.items():
            t, m, s = table["time"], table[key + "_mean"], table[key + "_std"]
            n = int(table["count"].max()) if table["count"].size else 0
            line, = ax.plot(t, m, label=f"{label} ({n})")
            if n > 1:
                ax.fill_between(t, m - s, m + s, color=line.get_color(), alpha=0.25, lw=0)
        if not any(np.isfinite(table[key + "_mean"]).any() for table in combined.values()):
            ax.text(0.5, 0.5, "no values (e.g. no flocs of 3 or more yet)", ha="center",
                    va="center", transform=ax.transAxes, fontsize=8, color="gray")
        ax.set(xlabel="$t$ ($T_0$)", ylabel=SERIES_LABELS[key])
    axs[0].legend(fontsize=7, title="case (realisations)", title_fontsize=7)
    fig.suptitle((f"{title}: " if title else "")
                 + "mean over the realisations, one standard deviation shaded", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
