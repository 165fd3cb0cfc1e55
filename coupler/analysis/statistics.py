"""Per-frame floc statistics (paper sections 4.2-4.3 and 4.6).

:class:`FlocFinder` turns an MDAnalysis timestep into :class:`~coupler.analysis.flocs.Flocs`
(and caches the last frame, so that several analyses run over the same pass detect the flocs
once). :class:`FlocStatistics` is an MDAnalysis ``AnalysisBase``: one row of
:func:`frame_summary` per frame in ``results.frames``, one row per floc per frame in
``results.flocs``, and the floc label of every particle in ``results.labels``.
"""
from __future__ import annotations

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from .dump import require_columns
from .flocs import HCO_DEFAULT, Flocs, find_flocs
from .overlaps import SUMMARY_KEYS as OVERLAP_COLUMNS
from .overlaps import overlap_summary, pair_overlaps

#: Columns of ``results.frames`` (and frames.csv), in order.
FRAME_COLUMNS = ("time", "N", "N_f", "N_f_1", "N_f_2", "N_f_3", "N_f_gt3", "N_p_mean",
                 "D_f_mean", "D_g_mean", "n_f_mean", "n_f_lar_mean", "D_f_max", "N_f_big",
                 "theta_big", "N_f_percolating") + OVERLAP_COLUMNS

#: Columns of ``results.flocs`` (and flocs.csv), in order.
FLOC_COLUMNS = ("frame", "time", "floc", "N_p", "D_f", "D_g", "n_f", "x_c", "y_c", "z_c")


def atoms_of(atoms):
    """``(trajectory, rows)`` of what an analysis is given: a Universe (rows None: every
    atom) or an AtomGroup (rows: the indices of its atoms, sorted and unique, into the
    universe's atoms, which the dump reader orders by id)."""
    from MDAnalysis.core.groups import AtomGroup
    if isinstance(atoms, AtomGroup):
        if atoms.n_atoms == 0:
            raise ValueError("the AtomGroup is empty")
        return atoms.universe.trajectory, np.unique(atoms.ix)
    return atoms.trajectory, None


class FlocFinder:
    """Floc detection for MDAnalysis timesteps of :class:`~coupler.analysis.dump.FlocDumpReader`.

    ``hco``: cohesive range as a fraction of the pair's mean diameter (bond when the surface
    gap is below ``h_co/2``). ``rows``: the atoms taken (indices, see :func:`atoms_of`;
    None: all). Needs the per-atom ``radius`` column. The result of the last frame is
    cached (keyed on the timestep object and frame number).
    """

    def __init__(self, hco: float = HCO_DEFAULT, rows: np.ndarray | None = None):
        if not hco > 0:
            raise ValueError(f"hco must be positive, got {hco}")
        self.hco = float(hco)
        self.rows = rows
        self._key = None
        self._flocs = None

    def column(self, ts, name: str) -> np.ndarray:
        """Per-atom column ``name`` of frame ``ts`` for the atoms taken."""
        values = ts.data[name]
        return values if self.rows is None else values[self.rows]

    def __call__(self, ts) -> Flocs:
        key = (id(ts), ts.frame, ts.data.get("step"))
        if key != self._key:
            require_columns(ts, ["radius"], "floc detection (surface gap from each pair's radii)")
            pos = ts.data.get("positions")
            if pos is None:
                pos = ts.positions.astype(np.float64)
            if self.rows is not None:
                pos = pos[self.rows]
            self._flocs = find_flocs(pos, self.column(ts, "radius"), ts.dimensions[:3],
                                     self.hco, periodic=ts.data.get("periodic", True))
            self._key = key
        return self._flocs


def frame_summary(flocs: Flocs, eta: float | None = None) -> dict:
    """The per-frame statistics of paper section 4 (lengths in simulation units).

    ``N_f`` number of flocs; ``N_f_1, N_f_2, N_f_3, N_f_gt3`` flocs with N_p = 1, 2, 3, > 3
    (fig:Nf_t_varying_Nplocal); ``N_p_mean = N / N_f``; ``D_f_mean, D_g_mean, n_f_mean``
    averages over all flocs (eq:defination_Df, D_g, eq:defination_nf); ``n_f_lar_mean`` over
    flocs with N_p >= 3 (NaN if none); ``D_f_max``; ``N_f_big`` flocs with D_f > eta and
    ``theta_big = N_f_big / N_f`` (section 4.6; NaN without ``eta``); ``N_f_percolating``
    flocs connected to their own periodic image (their D_f, D_g are meaningless).
    """
    n_p = flocs.n_p
    n_f_total = flocs.n_flocs
    lar = n_p >= 3
    n_big = int(np.count_nonzero(flocs.d_f > eta)) if eta is not None else np.nan
    return {
        "N": int(n_p.sum()),
        "N_f": n_f_total,
        "N_f_1": int(np.count_nonzero(n_p == 1)),
        "N_f_2": int(np.count_nonzero(n_p == 2)),
        "N_f_3": int(np.count_nonzero(n_p == 3)),
        "N_f_gt3": int(np.count_nonzero(n_p > 3)),
        "N_p_mean": n_p.sum() / n_f_total,
        "D_f_mean": float(flocs.d_f.mean()),
        "D_g_mean": float(flocs.d_g.mean()),
        "n_f_mean": float(np.nanmean(flocs.n_f)),
        "n_f_lar_mean": float(np.nanmean(flocs.n_f[lar])) if lar.any() else np.nan,
        "D_f_max": float(flocs.d_f.max()),
        "N_f_big": n_big,
        "theta_big": n_big / n_f_total,
        "N_f_percolating": int(np.count_nonzero(flocs.percolating)),
    }


class FlocStatistics(AnalysisBase):
    """Per-frame and per-floc statistics over a dump trajectory (MDAnalysis AnalysisBase).

    Parameters
    ----------
    universe : MDAnalysis.Universe (from :func:`~coupler.analysis.dump.open_dumps` or
        ``mda.Universe(path, format="FLOCDUMP")``) or an AtomGroup of it (the flocs among
        those atoms only)
    hco : float   cohesive range fraction (default 0.05)
    eta : float, optional   Kolmogorov length (simulation units), for ``theta_big``
    finder : FlocFinder, optional   share one between analyses run in the same pass

    Results
    -------
    ``results.frames``: dict of arrays, keys :data:`FRAME_COLUMNS` (the overlap columns:
    number of touching pairs, median, 99th percentile and maximum overlap as fractions of the
    pair's mean diameter, :mod:`coupler.analysis.overlaps`);
    ``results.flocs``: dict of arrays, keys :data:`FLOC_COLUMNS` (one entry per floc per
    frame; ``frame`` is the index into the analysed frames);
    ``results.labels``: (n_frames, N) int32 floc label of each particle (atoms by id).

    MDAnalysis' ``serial`` backend only: ``results.flocs["frame"]`` numbers the analysed
    frames in order, which split frame ranges would restart; run the frames you need with
    ``start/stop/step`` instead (the floc detection is compiled, about 10 ms per frame of
    10,000 particles).
    """

    def __init__(self, universe, hco: float = HCO_DEFAULT, eta: float | None = None,
                 finder: FlocFinder | None = None, **kwargs):
        trajectory, rows = atoms_of(universe)
        super().__init__(trajectory, **kwargs)
        if eta is not None and not eta > 0:
            raise ValueError(f"eta must be positive, got {eta}")
        self.eta = eta
        self.finder = finder or FlocFinder(hco, rows)
        self._n_atoms = trajectory.n_atoms if rows is None else rows.size

    def _prepare(self):
        self._rows = []
        self._floc_parts = []
        self._labels = np.empty((self.n_frames, self._n_atoms), dtype=np.int32)

    def _single_frame(self):
        flocs = self.finder(self._ts)
        row = frame_summary(flocs, self.eta)
        row["time"] = self._ts.time
        # touching pairs are bonded pairs (gap < h_co/2): their overlaps from the same bonds
        box = self._ts.dimensions[:3] if self._ts.data.get("periodic", True) else None
        row.update(overlap_summary(pair_overlaps(flocs.unwrapped,
                                                 self.finder.column(self._ts, "radius"),
                                                 flocs.pairs, box)))
        self._rows.append(row)
        self._labels[self._frame_index] = flocs.labels
        self._floc_parts.append((self._frame_index, self._ts.time, flocs.n_p, flocs.d_f,
                                 flocs.d_g, flocs.n_f, flocs.centre))

    def _conclude(self):
        self.results.frames = {c: np.array([r[c] for r in self._rows], dtype=float)
                               for c in FRAME_COLUMNS}
        for c in FRAME_COLUMNS:
            if (c.startswith("N") and c not in ("N_p_mean", "N_f_big")) or c == "contacts":
                self.results.frames[c] = self.results.frames[c].astype(np.int64)
        parts = self._floc_parts or [(0, np.nan, np.empty(0, np.int64), np.empty(0),
                                      np.empty(0), np.empty(0), np.empty((0, 3)))]
        counts = [p[2].size for p in parts]
        fl = {
            "frame": np.repeat([p[0] for p in parts], counts).astype(np.int32),
            "time": np.repeat([p[1] for p in parts], counts),
            "floc": np.concatenate([np.arange(c, dtype=np.int32) for c in counts]),
            "N_p": np.concatenate([p[2] for p in parts]).astype(np.int32),
            "D_f": np.concatenate([p[3] for p in parts]),
            "D_g": np.concatenate([p[4] for p in parts]),
            "n_f": np.concatenate([p[5] for p in parts]),
        }
        centre = np.concatenate([p[6] for p in parts])
        fl["x_c"], fl["y_c"], fl["z_c"] = centre[:, 0], centre[:, 1], centre[:, 2]
        self.results.flocs = fl
        self.results.labels = self._labels
        del self._rows, self._floc_parts
