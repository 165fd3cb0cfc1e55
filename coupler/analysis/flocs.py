"""Floc detection and per-floc geometry (paper sections 4.2-4.3).

Two particles belong to the same floc when their surface gap is smaller than half the
cohesive range, ``zeta_ij < h_co/2`` (paper section 4.2). As in the pair style, ``h_co`` is
a fraction ``hco`` of the pair's mean diameter, ``h_co = hco (D_i + D_j)/2 = hco (R_i + R_j)``,
so the test is ``|r_ij| < (R_i + R_j)(1 + hco/2)``: polydisperse-correct, strict inequality
(a pair exactly at the threshold is *not* bonded). Flocs are the connected components of
the bond graph under periodic boundaries; every floc is unwrapped across the box (along a
spanning tree of its bonds) before its centre and diameters are computed.

All lengths are in simulation units (box edge 1 in the paper's units).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.spatial import cKDTree
from scipy.sparse.csgraph import breadth_first_order, connected_components

from ..config import constants

#: Default cohesive range as a fraction of the pair's mean diameter (paper eq. cohesive force).
HCO_DEFAULT = constants.H_CO


@dataclass
class Flocs:
    """The flocs of one frame. Lengths in simulation units; arrays over flocs have length
    ``n_flocs``, arrays over particles length ``N``.

    Attributes
    ----------
    labels : (N,) int   floc index of every particle (0 .. n_flocs-1)
    n_p : (n_flocs,) int   number of primary particles N_p
    d_p : (n_flocs,) float   mean primary diameter in the floc (the paper's D_p)
    d_f : (n_flocs,) float   Feret diameter D_f (eq:defination_Df)
    d_g : (n_flocs,) float   gyration diameter D_g (paper eq. after eq:defination_Df)
    n_f : (n_flocs,) float   fractal dimension n_f (eq:defination_nf; 1 for N_p <= 2)
    centre : (n_flocs, 3) float   centre of mass x_c, wrapped into the box
    centre_unwrapped : (n_flocs, 3) float   x_c in the frame of ``unwrapped``
    farthest : (n_flocs,) int   particle j farthest from x_c (section 4.4's x_p,j)
    unwrapped : (N, 3) float   positions with every floc made whole
    percolating : (n_flocs,) bool   floc connected to its own periodic image
    pairs : (n_bonds, 2) int   bonded particle pairs
    """

    labels: np.ndarray
    n_p: np.ndarray
    d_p: np.ndarray
    d_f: np.ndarray
    d_g: np.ndarray
    n_f: np.ndarray
    centre: np.ndarray
    centre_unwrapped: np.ndarray
    farthest: np.ndarray
    unwrapped: np.ndarray
    percolating: np.ndarray
    pairs: np.ndarray

    @property
    def n_flocs(self) -> int:
        return int(self.n_p.size)


def _minimum_image(d: np.ndarray, box: np.ndarray | None) -> np.ndarray:
    if box is None:
        return d
    return d - box * np.round(d / box)


def bonded_pairs(positions: np.ndarray, radii: np.ndarray, box: np.ndarray | None,
                 hco: float = HCO_DEFAULT) -> np.ndarray:
    """Particle pairs with surface gap ``< h_co/2``, ``h_co = hco (R_i + R_j)``.

    ``positions`` (N, 3) wrapped into ``[0, box)`` (simulation units), ``radii`` (N,),
    ``box`` the three edge lengths of a fully periodic orthogonal box, or None for open
    boundaries. Returns an (n_bonds, 2) int array with ``i < j``.

    Candidates within ``2 max(R) (1 + hco/2)`` come from SciPy's periodic KD-tree
    (``cKDTree(boxsize=...)``, float64); the per-pair criterion is then evaluated exactly.
    MDAnalysis' ``self_capped_distance`` wraps the same tree but was 2x slower on a
    flocculated frame (benchmarks/analysis_speed.py) and its grid method ~100x slower at
    this cutoff/box ratio.
    """
    x = np.array(positions, dtype=np.float64)
    r = np.asarray(radii, dtype=np.float64)
    if x.shape[0] < 2:
        return np.empty((0, 2), dtype=np.int64)
    if np.any(r <= 0) or not np.all(np.isfinite(r)):
        raise ValueError("particle radii must be positive and finite")
    cutoff = 2.0 * r.max() * (1.0 + 0.5 * hco)
    if box is not None:
        if cutoff >= 0.5 * box.min():
            raise ValueError(f"bond cutoff {cutoff:.3g} is not below half the box edge "
                             f"{box.min():.3g}: minimum-image floc detection is undefined")
        x = np.mod(x, box)
        x[x >= box] = 0.0                  # np.mod(-1e-17, 1) rounds to 1.0
        tree = cKDTree(x, boxsize=box)
    else:
        tree = cKDTree(x)
    cand = tree.query_pairs(cutoff * (1.0 + 1e-12), output_type="ndarray").astype(np.int64)
    i, j = cand[:, 0], cand[:, 1]
    d = _minimum_image(x[j] - x[i], box)
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    rsum = r[i] + r[j]
    keep = dist - rsum < 0.5 * hco * rsum       # zeta < h_co/2 (paper section 4.2)
    return cand[keep]


def _unwrap(x: np.ndarray, pairs: np.ndarray, labels: np.ndarray, n_flocs: int,
            box: np.ndarray | None):
    """Positions with every floc whole: each particle placed at its BFS-tree parent plus the
    minimum-image bond vector. Returns (unwrapped, percolating flag per floc)."""
    n = x.shape[0]
    if box is None or pairs.size == 0:
        return x.copy(), np.zeros(n_flocs, dtype=bool)
    # One BFS over the forest from a virtual root (node n) joined to one member per floc.
    first = np.full(n_flocs, n, dtype=np.int64)
    np.minimum.at(first, labels, np.arange(n))
    rows = np.concatenate([pairs[:, 0], np.full(n_flocs, n)])
    cols = np.concatenate([pairs[:, 1], first])
    graph = coo_matrix((np.ones(rows.size, dtype=np.int8), (rows, cols)), shape=(n + 1, n + 1))
    _, pred = breadth_first_order(graph.tocsr(), n, directed=False, return_predecessors=True)
    parent = pred[:n].astype(np.int64)
    root = parent == n
    parent[root] = np.flatnonzero(root)
    disp = _minimum_image(x - x[parent], box)  # bond vector to the parent, 0 at roots
    # Pointer jumping: accumulate displacements to the root in log2(depth) passes.
    while True:
        grand = parent[parent]
        if np.array_equal(grand, parent):
            break
        disp = disp + disp[parent]
        parent = grand
    u = x[parent] + disp
    # A bond the tree did not use must agree with the unwrapped positions; if not, the
    # floc reaches around the periodic box and D_f, D_g are undefined for it.
    bond = u[pairs[:, 1]] - u[pairs[:, 0]]
    direct = _minimum_image(x[pairs[:, 1]] - x[pairs[:, 0]], box)
    bad = np.abs(bond - direct).max(axis=1) > 1e-6 * box.min()
    percolating = np.zeros(n_flocs, dtype=bool)
    percolating[labels[pairs[bad, 0]]] = True
    return u, percolating


def _group_max(labels: np.ndarray, key: np.ndarray, n_flocs: int):
    """Largest ``key`` in each floc and the index of a particle that attains it."""
    best = np.full(n_flocs, -np.inf)
    np.maximum.at(best, labels, key)
    at = np.flatnonzero(key == best[labels])
    where = np.empty(n_flocs, dtype=np.int64)
    where[labels[at]] = at
    return best, where


def find_flocs(positions: np.ndarray, radii: np.ndarray, box, hco: float = HCO_DEFAULT,
               periodic: bool = True) -> Flocs:
    """Detect the flocs of one frame and compute their geometry.

    Parameters
    ----------
    positions : (N, 3) float   particle centres (simulation units), inside ``[0, box)``
        when periodic
    radii : (N,) float   particle radii (simulation units)
    box : (3,) float or None   edge lengths of the orthogonal box
    hco : float   cohesive range as a fraction of the pair's mean diameter (default 0.05)
    periodic : bool   periodic boundaries in all three directions

    Geometry (paper section 4.3), with weights ``w_i = R_i^3`` (the centre of mass; for
    identical particles the paper's plain mean) and ``D_p`` the floc's mean diameter:
    ``x_c = sum w_i x_i / sum w_i``; ``D_f = 2 max_i (|x_i - x_c| + R_i)``, which is
    eq:defination_Df (``2 max |x_i - x_c| + D_p``) for identical particles;
    ``D_g = 2 sqrt(sum w_i |x_i - x_c|^2 / sum w_i)`` for ``N_p > 2``, ``sqrt(1.6) D_p`` for
    ``N_p = 2``, ``D_p`` for ``N_p = 1``; ``n_f = log N_p / log(D_f/D_p)`` (eq:defination_nf)
    for ``N_p >= 3`` and 1 for ``N_p <= 2`` (paper: "flocs with one or two primary particles
    have a constant fractal dimension n_f = 1").
    """
    x = np.asarray(positions, dtype=np.float64)
    rad = np.asarray(radii, dtype=np.float64)
    n = x.shape[0]
    if rad.shape != (n,):
        raise ValueError(f"radii has shape {rad.shape}, expected ({n},)")
    if hco <= 0:
        raise ValueError(f"hco must be positive, got {hco}")
    boxv = np.asarray(box, dtype=np.float64)[:3] if periodic else None
    pairs = bonded_pairs(x, rad, boxv, hco)
    if pairs.size:
        g = coo_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])),
                       shape=(n, n))
        n_flocs, labels = connected_components(g, directed=False)
    else:
        n_flocs, labels = n, np.arange(n)
    labels = labels.astype(np.int64)
    u, percolating = _unwrap(x, pairs, labels, n_flocs, boxv)

    n_p = np.bincount(labels, minlength=n_flocs)
    w = rad ** 3
    wsum = np.bincount(labels, w, n_flocs)
    xc = np.stack([np.bincount(labels, w * u[:, k], n_flocs) for k in range(3)], axis=1)
    xc /= wsum[:, None]
    rel = u - xc[labels]
    dist = np.sqrt(np.einsum("ij,ij->i", rel, rel))
    d_p = np.bincount(labels, 2.0 * rad, n_flocs) / n_p
    d_f = 2.0 * _group_max(labels, dist + rad, n_flocs)[0]        # eq:defination_Df
    farthest = _group_max(labels, dist, n_flocs)[1]
    d_g = 2.0 * np.sqrt(np.bincount(labels, w * dist ** 2, n_flocs) / wsum)
    d_g = np.where(n_p == 2, np.sqrt(1.6) * d_p, d_g)              # paper's N_p = 2 value
    d_g = np.where(n_p == 1, d_p, d_g)
    n_f = np.ones(n_flocs)
    big = n_p >= 3
    with np.errstate(divide="ignore", invalid="ignore"):
        n_f[big] = np.log(n_p[big]) / np.log(d_f[big] / d_p[big])  # eq:defination_nf
    # D_f <= D_p with N_p >= 3 needs overlaps larger than the particles: no fractal dimension.
    n_f[big & ~(d_f > d_p)] = np.nan
    centre = np.mod(xc, boxv) if boxv is not None else xc
    return Flocs(labels=labels, n_p=n_p, d_p=d_p, d_f=d_f, d_g=d_g, n_f=n_f, centre=centre,
                 centre_unwrapped=xc, farthest=farthest, unwrapped=u,
                 percolating=percolating, pairs=pairs)
