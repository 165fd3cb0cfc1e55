"""What happens to each floc between two frames (paper sections 4.2, 4.5 and 4.6).

A floc ``F`` at time ``t`` is followed to ``t + Delta T`` (paper: ``Delta T = 3``) and is
* **id** (maintains its identity) when exactly the same primary particles form a floc at
  ``t + Delta T``; split into **id,gro** (``D_f`` increases or stays constant) and
  **id,shr** (``D_f`` decreases), eq:PDF flocs 2;
* **ad** (adds primary particles) when all its particles are in one floc that has more;
* **br** (breakage) otherwise: its particles are in two or more flocs at ``t + Delta T``.
Fractions are over the ``N_f`` flocs at ``t``: ``theta_id + theta_ad + theta_br = 1``
(eq:PDF flocs 1) and ``theta_br + theta_id,gro + theta_id,shr + theta_ad = 1``
(eq:PDF flocs 3). The big versions count only flocs with ``D_f > eta`` at ``t``, still over
all ``N_f``, so that they add up to ``theta_big`` (section 4.6).

A single particle that stays single keeps its D_f and so counts as id,gro. Where most flocs
are single particles (strong turbulence), theta_id,gro then says little about stretching;
``theta_id_gro_np2`` and ``theta_id_shr_np2`` count only the flocs of ``N_p >= 2`` at ``t``
(still over all ``N_f``), the ones that can change shape.

Singletons can only be id or ad. Atoms are matched by LAMMPS id (the reader sorts by id).
"""
from __future__ import annotations

import warnings
from collections import deque
from dataclasses import dataclass

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from .flocs import HCO_DEFAULT
from .statistics import FlocFinder, atoms_of

ID_GRO, ID_SHR, AD, BR = 0, 1, 2, 3
CLASS_NAMES = ("id_gro", "id_shr", "ad", "br")

#: Columns of ``FlocTransitions.results.table`` (and transitions.csv), in order.
TRANSITION_COLUMNS = ("t_start", "t_end", "N_f_start", "theta_id", "theta_ad", "theta_br",
                      "theta_id_gro", "theta_id_shr", "theta_big", "theta_big_id",
                      "theta_big_ad", "theta_big_br", "theta_big_id_gro", "theta_big_id_shr",
                      "theta_id_gro_np2", "theta_id_shr_np2")

#: Relative tolerance under which a change of D_f counts as "stays constant" (id,gro): far
#: above float64 round-off of unwrapped coordinates (1e-14 D_f), far below any deformation.
DF_REL_TOL = 1e-9


def classify(labels_a: np.ndarray, labels_b: np.ndarray, d_f_a: np.ndarray,
             d_f_b: np.ndarray, df_rel_tol: float = DF_REL_TOL):
    """Class of every floc of frame a with respect to frame b.

    ``labels_a``, ``labels_b``: (N,) floc labels of the same atoms (0..n-1 each);
    ``d_f_a``, ``d_f_b``: Feret diameters of the flocs of a and b (simulation units).
    Returns ``(codes, dest)``: ``codes[k]`` in {ID_GRO, ID_SHR, AD, BR} for floc k of a,
    ``dest[k]`` the floc of b holding all its particles (-1 after breakage).
    """
    la = np.asarray(labels_a, dtype=np.int64)
    lb = np.asarray(labels_b, dtype=np.int64)
    if la.shape != lb.shape:
        raise ValueError(f"frames have different atom counts ({la.size} vs {lb.size})")
    na, nb = d_f_a.size, d_f_b.size
    pairs = np.unique(la * nb + lb)
    n_dest = np.bincount(pairs // nb, minlength=na)
    dest = np.full(na, -1, dtype=np.int64)
    dest[la] = lb
    single = n_dest == 1
    dest[~single] = -1
    size_a = np.bincount(la, minlength=na)
    size_b = np.bincount(lb, minlength=nb)
    codes = np.full(na, BR, dtype=np.int8)
    same = single & (size_b[np.maximum(dest, 0)] == size_a)
    codes[single & ~same] = AD
    grew = d_f_b[np.maximum(dest, 0)] >= d_f_a * (1.0 - df_rel_tol)
    codes[same & grew] = ID_GRO
    codes[same & ~grew] = ID_SHR
    return codes, dest


def fractions(codes: np.ndarray, big: np.ndarray | None = None,
              n_p: np.ndarray | None = None) -> dict:
    """theta_* of eq:PDF flocs 1-3 from the codes of :func:`classify`; with ``big`` (bool per
    floc, D_f > eta at the start) also the theta_big_* of section 4.6 (over all flocs); with
    ``n_p`` (particles per floc at the start) also ``theta_id_gro_np2`` and
    ``theta_id_shr_np2``, the id,gro and id,shr flocs of two or more particles (over all
    flocs)."""
    n = codes.size
    count = np.bincount(codes, minlength=4) / n
    out = {"theta_id_gro": count[ID_GRO], "theta_id_shr": count[ID_SHR],
           "theta_ad": count[AD], "theta_br": count[BR],
           "theta_id": count[ID_GRO] + count[ID_SHR]}
    if n_p is None:
        out["theta_id_gro_np2"] = out["theta_id_shr_np2"] = np.nan
    else:
        cm = np.bincount(codes[np.asarray(n_p) >= 2], minlength=4) / n
        out.update(theta_id_gro_np2=cm[ID_GRO], theta_id_shr_np2=cm[ID_SHR])
    if big is None:
        for k in ("theta_big", "theta_big_id", "theta_big_ad", "theta_big_br",
                  "theta_big_id_gro", "theta_big_id_shr"):
            out[k] = np.nan
    else:
        cb = np.bincount(codes[big], minlength=4) / n
        out.update(theta_big=np.count_nonzero(big) / n, theta_big_id_gro=cb[ID_GRO],
                   theta_big_id_shr=cb[ID_SHR], theta_big_ad=cb[AD], theta_big_br=cb[BR],
                   theta_big_id=cb[ID_GRO] + cb[ID_SHR])
    return out


class FlocTransitions(AnalysisBase):
    """Fractions theta_* between frames ``dT`` apart (MDAnalysis AnalysisBase).

    Each analysed frame ``b`` is paired with the earlier frame ``a`` whose time is closest
    to ``t_b - dT``, if within ``time_tol`` (default: half the median frame spacing of the
    reader, or 1e-9 dT). ``eta`` (Kolmogorov length, simulation units) enables the big-floc
    fractions. Results: ``results.table`` dict of arrays with keys
    :data:`TRANSITION_COLUMNS`, one entry per frame pair.
    """

    def __init__(self, universe, dT: float = 3.0, hco: float = HCO_DEFAULT,
                 eta: float | None = None, time_tol: float | None = None,
                 finder: FlocFinder | None = None, **kwargs):
        trajectory, rows = atoms_of(universe)
        super().__init__(trajectory, **kwargs)
        if not dT > 0:
            raise ValueError(f"dT must be positive, got {dT}")
        self.dT = float(dT)
        self.eta = eta
        self.finder = finder or FlocFinder(hco, rows)
        if time_tol is None:
            times = np.asarray(getattr(universe.trajectory, "times", []), dtype=float)
            spacing = np.median(np.diff(times)) if times.size > 1 else 0.0
            time_tol = max(0.5 * spacing, 1e-9 * self.dT)
        self.time_tol = float(time_tol)

    def _prepare(self):
        self._buffer = deque()
        self._rows = []

    def _single_frame(self):
        flocs = self.finder(self._ts)
        t = self._ts.time
        target = t - self.dT
        while self._buffer and self._buffer[0][0] < target - self.time_tol:
            self._buffer.popleft()
        if self._buffer:
            k = int(np.argmin([abs(e[0] - target) for e in self._buffer]))
            t_a, labels_a, d_f_a, n_p_a = self._buffer[k]
            if abs(t_a - target) <= self.time_tol:
                codes, _ = classify(labels_a, flocs.labels, d_f_a, flocs.d_f)
                big = d_f_a > self.eta if self.eta is not None else None
                row = fractions(codes, big, n_p_a)
                row.update(t_start=t_a, t_end=t, N_f_start=d_f_a.size)
                self._rows.append(row)
        self._buffer.append((t, flocs.labels, flocs.d_f, flocs.n_p))

    def _conclude(self):
        tab = {c: np.array([r[c] for r in self._rows], dtype=float) for c in TRANSITION_COLUMNS}
        self.results.table = tab
        off = np.abs(tab["t_end"] - tab["t_start"] - self.dT)
        if off.size and off.max() > 1e-6 * self.dT:
            warnings.warn(f"transition intervals differ from dT = {self.dT:g} by up to "
                          f"{off.max():.3g} (no frame exactly dT apart): dump at a multiple "
                          "of dT for exact intervals", stacklevel=2)
        del self._buffer, self._rows


@dataclass
class _Lineage:
    start: float
    censored_start: bool
    growth: float | None = None     # duration of its continuous growth, once it stopped


class BigFlocGrowth(AnalysisBase):
    """Duration ``Delta t_big,gro`` of the growth episodes of big flocs (section 4.6).

    The paper measures, for every big floc (``D_f > eta``), how long it keeps growing
    "until its D_f is smaller than eta". Convention here (the paper gives no algorithm):
    an episode starts at the first frame where a floc is big; between consecutive frames
    it continues while the floc keeps all its particles (class id or ad) and its successor
    is still big; it ends at the first frame where the successor is not big ("small"), the
    floc broke ("broken"), or merged into a floc carrying an older episode ("merged").
    Duration = end time - start time (resolution: the dump interval). Episodes already
    running at the first frame or still running at the last are censored and excluded
    from the mean.

    The paper calls it "the duration of the continuous growth": each episode therefore also
    records ``growth``, the time from its start to the first frame at which the floc's D_f
    is not larger than at the frame before (or at which the episode ends), the time it
    kept growing. Its mean excludes the episodes censored at the start, and those still
    growing at the last frame.

    Results: ``results.episodes`` dict of arrays ``start, end, duration, reason,
    censored, growth, growth_censored``; ``results.mean_duration`` and
    ``results.mean_growth`` over the uncensored ones (NaN if none).
    """

    REASONS = ("small", "broken", "merged", "running")

    def __init__(self, universe, eta: float, hco: float = HCO_DEFAULT,
                 finder: FlocFinder | None = None, **kwargs):
        trajectory, rows = atoms_of(universe)
        super().__init__(trajectory, **kwargs)
        if eta is None or not eta > 0:
            raise ValueError("BigFlocGrowth needs the Kolmogorov length eta > 0 "
                             f"(simulation units), got {eta}")
        self.eta = float(eta)
        self.finder = finder or FlocFinder(hco, rows)

    def _prepare(self):
        self._prev = None
        self._active = {}
        self._episodes = []

    def _close(self, lineage: _Lineage, end: float, reason: str, censored: bool = False):
        growing = lineage.growth is None
        growth = end - lineage.start if growing else lineage.growth
        self._episodes.append((lineage.start, end, end - lineage.start,
                               self.REASONS.index(reason), censored or lineage.censored_start,
                               growth, lineage.censored_start or (censored and growing)))

    def _single_frame(self):
        flocs = self.finder(self._ts)
        t = self._ts.time
        big = flocs.d_f > self.eta
        active = {}
        if self._prev is None:
            for k in np.flatnonzero(big):
                active[int(k)] = _Lineage(t, True)
        else:
            labels_a, d_f_a = self._prev
            codes, dest = classify(labels_a, flocs.labels, d_f_a, flocs.d_f)
            for k, lin in sorted(self._active.items(), key=lambda kv: kv[1].start):
                g = int(dest[k])
                if codes[k] == BR:
                    self._close(lin, t, "broken")
                elif not big[g]:
                    self._close(lin, t, "small")
                elif g in active:
                    self._close(lin, t, "merged")
                else:
                    if lin.growth is None and not d_f_a[k] < flocs.d_f[g]:
                        lin.growth = t - lin.start          # its D_f stopped growing here
                    active[g] = lin
            for g in np.flatnonzero(big):
                if int(g) not in active:
                    active[int(g)] = _Lineage(t, False)
        self._active = active
        self._prev = (flocs.labels, flocs.d_f)
        self._t_last = t

    def _conclude(self):
        for lin in self._active.values():
            self._close(lin, self._t_last, "running", censored=True)
        ep = np.array(self._episodes, dtype=float).reshape(-1, 7)
        self.results.episodes = {"start": ep[:, 0], "end": ep[:, 1], "duration": ep[:, 2],
                                 "reason": ep[:, 3].astype(np.int8),
                                 "censored": ep[:, 4].astype(bool), "growth": ep[:, 5],
                                 "growth_censored": ep[:, 6].astype(bool)}
        done = ~self.results.episodes["censored"]
        self.results.mean_duration = (float(ep[done, 2].mean()) if done.any() else np.nan)
        grown = ~self.results.episodes["growth_censored"]
        self.results.mean_growth = (float(ep[grown, 5].mean()) if grown.any() else np.nan)
        del self._prev, self._active, self._episodes
