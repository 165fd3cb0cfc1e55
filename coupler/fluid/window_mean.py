"""Statistics of the fluctuations about a finite window's time-mean field.

Homogeneous turbulence has zero mean velocity, and :func:`coupler.fluid.statistics`
takes fluctuations about it. Codes that accumulate running point-wise means instead
decompose u = u_bar_T(x) + u' over an averaging window of length T; then
    <k>_T = k(u_bar_T) + k_fluct,    <epsilon>_T = epsilon(u_bar_T) + epsilon_fluct
(cross terms vanish in the time average), and a finite T leaves part of the slowly
evolving forced scales in u_bar_T (docs/table2.md: 22% of k for Tur5 at T = 60). This
module accumulates u_bar over consecutive windows ("blocks") of length T and records
k and epsilon of each block's mean field; :func:`summarise_blocks` turns them, with the
sampled series, into the paper's derived quantities of the fluctuations.
"""
from __future__ import annotations

import numpy as np

from . import kernels
from .diagnostics import derived, energy_and_dissipation


class WindowMean:
    """Point-wise time mean of the velocity over consecutive blocks of ``length`` (T0),
    starting at ``t_start``; collective over the solver's communicator.

    :meth:`add` after every step; completed blocks are in :attr:`blocks` as
    (t0, t1, k_mean_field (U0^2), epsilon_mean_field (U0^3/L0)). The running block can
    be saved into and restored from a checkpoint (:meth:`state`, :meth:`restore`), so
    a resumed run gives the same blocks as an uninterrupted one.
    """

    def __init__(self, solver, length: float, t_start: float):
        if length <= 0:
            raise ValueError(f"window length {length}: must be > 0")
        self.length, self.t_start = float(length), float(t_start)
        self.acc = np.zeros_like(solver.u_hat)  # time integral of u_hat over the block
        self.t0: float | None = None
        self.dur = 0.0
        self.blocks: list[tuple[float, float, float, float]] = []

    def add(self, solver, dt: float) -> None:
        """Account for the step of length ``dt`` that just ended at ``solver.time``
        (rectangle rule with the end-of-step state; error O(dt/T))."""
        if solver.time - dt < self.t_start - 1e-12:
            return
        if self.t0 is None:
            self.t0, self.dur = solver.time - dt, 0.0
            self.acc[...] = 0.0
        kernels.axpy(dt, solver.u_hat, self.acc)
        self.dur += dt
        if self.dur >= self.length - 1e-9:
            k_m, eps_m = energy_and_dissipation(solver, self.acc / self.dur)
            self.blocks.append((self.t0, solver.time, k_m, eps_m))
            self.t0 = None

    def state(self) -> tuple[np.ndarray, dict]:
        """(local accumulator, JSON-able attributes) for a checkpoint."""
        return self.acc, {"length": self.length, "t_start": self.t_start,
                          "t0": self.t0, "dur": self.dur, "blocks": self.blocks}

    def restore(self, acc: np.ndarray, attrs: dict) -> None:
        """Inverse of :meth:`state`; raises ValueError if the window length differs."""
        if not np.isclose(attrs["length"], self.length, rtol=1e-12):
            raise ValueError(f"checkpoint accumulated windows of {attrs['length']} T0, "
                             f"this run asks for {self.length}")
        np.copyto(self.acc, acc)
        self.t0, self.dur = attrs["t0"], float(attrs["dur"])
        self.blocks = [tuple(b) for b in attrs["blocks"]]


def summarise_blocks(blocks, series: dict, re: float) -> dict:
    """Derived quantities of the fluctuations about each block's mean field, averaged
    over blocks. ``series``: the sampled statistics (t, k, epsilon); ``re``: Reynolds
    number. Returns keys ``<q>_fluct`` and ``<q>_fluct_se`` (standard error over blocks)
    for q in eta, u_rms, Re_lambda, G, k, epsilon; ``mean_field_k_fraction``; and
    ``blocks`` (count). Blocks without samples are skipped."""
    t, k, eps = (np.asarray(series[key]) for key in ("t", "k", "epsilon"))
    rows = []
    for t0, t1, k_m, eps_m in blocks:
        sel = (t > t0) & (t <= t1 + 1e-9)
        if not sel.any():
            continue
        kb, eb = float(k[sel].mean()), float(eps[sel].mean())
        d = derived(kb - k_m, eb - eps_m, re)
        rows.append({"k": kb - k_m, "epsilon": eb - eps_m, "eta": d["eta"],
                     "u_rms": d["u_rms"], "Re_lambda": d["Re_lambda"], "G": d["G"],
                     "frac": k_m / kb})
    out = {"blocks": len(rows)}
    for key in ("eta", "u_rms", "Re_lambda", "G", "k", "epsilon"):
        v = np.array([r[key] for r in rows])
        out[key + "_fluct"] = float(v.mean()) if len(v) else float("nan")
        out[key + "_fluct_se"] = (float(v.std(ddof=1) / np.sqrt(len(v))) if len(v) > 1
                                  else float("nan"))
    out["mean_field_k_fraction"] = (float(np.mean([r["frac"] for r in rows])) if rows
                                    else float("nan"))
    return out
