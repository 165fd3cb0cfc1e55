"""Overlaps of touching spheres: how rigid the contacts of a frame are.

The particles are rigid in the paper's model; the soft-sphere contact law lets touching
spheres overlap by ``delta = R_i + R_j - |r_ij|``. This module measures it per contacting
pair (``delta > 0``), as a fraction of the pair's mean diameter ``R_i + R_j`` (``D_p`` for
equal spheres), and summarises a frame by the median, 99th percentile and maximum. A
rigid-sphere run keeps them at a few percent at most (docs/pair_floc.md).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

#: keys of :func:`overlap_summary`, also the frames.csv columns of `coupler analyse`
SUMMARY_KEYS = ("contacts", "overlap_median", "overlap_p99", "overlap_max")


def pair_overlaps(positions: np.ndarray, radii: np.ndarray, pairs: np.ndarray,
                  box: np.ndarray | None) -> np.ndarray:
    """Overlaps ``(R_i + R_j - r_ij) / (R_i + R_j)`` of those ``pairs`` ((n, 2) indices) that
    are in contact (> 0); ``r_ij`` by the minimum image when ``box`` (edge lengths of a fully
    periodic orthogonal box) is given. Positions and radii in simulation units."""
    x = np.asarray(positions, dtype=np.float64)
    r = np.asarray(radii, dtype=np.float64)
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    i, j = pairs[:, 0], pairs[:, 1]
    d = x[j] - x[i]
    if box is not None:
        box = np.asarray(box, dtype=np.float64)
        d -= box * np.round(d / box)
    rsum = r[i] + r[j]
    overlap = (rsum - np.sqrt(np.einsum("ij,ij->i", d, d))) / rsum
    return overlap[overlap > 0.0]


def contact_overlaps(positions: np.ndarray, radii: np.ndarray,
                     box: np.ndarray | None) -> np.ndarray:
    """Overlaps of every pair in contact, found with SciPy's (periodic) KD-tree; arguments as
    :func:`pair_overlaps` (``box`` None: open boundaries)."""
    x = np.array(positions, dtype=np.float64)
    r = np.asarray(radii, dtype=np.float64)
    if x.shape[0] < 2:
        return np.empty(0)
    if box is not None:
        box = np.asarray(box, dtype=np.float64)
        x = np.mod(x, box)
        x[x >= box] = 0.0
        tree = cKDTree(x, boxsize=box)
    else:
        tree = cKDTree(x)
    return pair_overlaps(x, r, tree.query_pairs(2.0 * r.max(), output_type="ndarray"), box)


def overlap_summary(overlaps: np.ndarray) -> dict:
    """Number of contacts and median, 99th percentile and maximum overlap (fractions of the
    mean diameter; 0 when nothing touches)."""
    if overlaps.size == 0:
        return dict(zip(SUMMARY_KEYS, (0, 0.0, 0.0, 0.0)))
    med, p99 = np.percentile(overlaps, [50.0, 99.0])
    return dict(zip(SUMMARY_KEYS, (int(overlaps.size), float(med), float(p99),
                                   float(overlaps.max()))))
