"""Orientation of elongated flocs (paper section 4.5.1 "Orientation of elongated flocs").

For every elongated floc (``n_f <= 1.2`` and ``N_p >= 2``) with centre ``x_c``, farthest
particle ``j`` (``x_p,j``), floc-averaged fluid velocity ``u_f,c`` and fluid velocity
``u_f,j`` at particle j (dump columns ``d_ufx d_ufy d_ufz``, the fluid velocity sampled at
each particle), with ``dx = x_c - x_p,j``, ``du = u_f,c - u_f,j`` and the floc orientation
``x_f = x_p,j - x_c``:

* paper's definitions (``gradient="paper"``, default):
  ``A(m,n) = du_n / dx_m`` (Eulerian velocity difference tensor),
  ``S = (A + A^T)/2`` with eigenvalues ``r_1 > r_2 > r_3`` and eigenvectors ``e_m``,
  ``Q = (A - A^T)/2`` and the modified vorticity ``omega_i = eps_ijk A_jk`` (the curl for
  ``A_jk = du_k/dx_j``), ``e_omega = omega/|omega|``;
  ``B(m,n) = dx_m / (dx_n + dt du_n)`` (modified deformation gradient), ``C = B B^T``
  with eigenvalues ``r_L1 > r_L2 > r_L3`` and eigenvectors ``e_Lm``.
  As written in the paper, these A and B are rank one (outer products), so ``r_2 = 0``,
  ``e_omega`` is parallel to ``e_2`` and ``x_f`` to ``e_L1`` *by construction*; ``C`` has
  ``r_L2 = r_L3 = 0`` and ``e_L2, e_L3`` are undefined (reported as NaN). A floc with
  ``|dx_m| < 1e-3 |dx|`` for some m (or a vanishing B denominator) has no A (or B) and is
  counted in ``results.skipped``.
* coarse-grained velocity gradient (``gradient="coarse"``): the least-squares gradient
  over all particles of the floc, ``u_f,i - u_f,c = (x_i - x_c) . A`` (pseudo-inverse: a
  nearly straight floc only constrains the derivative along itself), with the standard
  deformation gradient ``F = I + dt A^T`` over ``dt`` and ``C = F F^T``.

Flocs are grouped by ``D_f / eta``: small ``< 0.8``, medium ``0.8 .. 1.2``, large ``> 1.2``.
The statistic is ``|cos alpha|`` between unit vectors, with PDFs on ``[0, 1]``.
"""
from __future__ import annotations

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from .dump import require_columns
from .flocs import HCO_DEFAULT, Flocs
from .statistics import FlocFinder, atoms_of

FLUID_VELOCITY_COLUMNS = ("d_ufx", "d_ufy", "d_ufz")
SIZE_CLASSES = ("small", "medium", "large")         # D_f/eta < 0.8, 0.8-1.2, > 1.2
#: The angle pairs, in the order of the columns of ``results.cos``.
PAIRS = ("xf_e1", "xf_e2", "xf_e3", "eomega_e1", "eomega_e2", "eomega_e3",
         "xf_eL1", "xf_eL2", "xf_eL3", "eomega_eL1", "eomega_eL2", "eomega_eL3")
ELONGATED_NF = 1.2
DEGENERATE_DX = 1e-3         # |dx_m| / |dx| below which A(m, .) is undefined
EIG_TOL = 1e-9               # relative eigenvalue gap below which eigenvectors are undefined
N_BINS = 20


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, v / n, np.nan)


def _eig_desc(t):
    """Eigenvalues (descending) and unit eigenvectors (columns) of symmetric (K,3,3);
    eigenvectors of (near-)degenerate eigenvalues are NaN."""
    w, v = np.linalg.eigh(t)
    w, v = w[:, ::-1], v[:, :, ::-1]
    scale = np.maximum(np.abs(w).max(axis=1, keepdims=True), 1e-300)
    gap = np.diff(w, axis=1) / scale            # (K, 2), <= 0
    bad = np.zeros(w.shape, dtype=bool)
    bad[:, :2] |= gap > -EIG_TOL
    bad[:, 1:] |= gap > -EIG_TOL
    v = np.where(bad[:, None, :], np.nan, v)
    return w, v


def _abs_cos(a, vecs):
    """|cos| between unit vectors a (K,3) and each column of vecs (K,3,3) -> (K,3)."""
    return np.abs(np.einsum("ki,kij->kj", a, vecs))


def floc_tensors(flocs: Flocs, u_f: np.ndarray, dt: float, gradient: str = "paper",
                 select: np.ndarray | None = None) -> dict:
    """Alignment of the flocs ``select`` (indices; default: elongated flocs) of one frame.

    ``u_f`` (N, 3) fluid velocity at each particle, ``dt`` the time interval of B (both in
    simulation units). Returns dict ``floc`` (indices), ``cos`` (K, 12) |cos alpha| in the
    order of :data:`PAIRS`, ``A``, ``B`` (K,3,3), ``r`` (K,3) eigenvalues of S, ``r_L``
    (K,3) eigenvalues of C, and ``skipped`` (flocs without a defined A or B).
    """
    if select is None:
        select = np.flatnonzero((flocs.n_p >= 2) & (flocs.n_f <= ELONGATED_NF))
    sel = np.asarray(select, dtype=np.int64)
    j = flocs.farthest[sel]
    xc = flocs.centre_unwrapped[sel]
    lab = flocs.labels
    n_fl = flocs.n_flocs
    ufc_all = np.stack([np.bincount(lab, u_f[:, k], n_fl) for k in range(3)], 1)
    ufc_all /= flocs.n_p[:, None]                      # u_f,c: plain floc average (paper)
    dx = xc - flocs.unwrapped[j]
    du = ufc_all[sel] - u_f[j]
    x_f = _unit(-dx)
    if gradient == "paper":
        ok = (np.abs(dx) > DEGENERATE_DX * np.linalg.norm(dx, axis=1, keepdims=True)).all(1)
        den = dx + dt * du
        ok &= (np.abs(den) > DEGENERATE_DX * np.linalg.norm(dx, axis=1, keepdims=True)).all(1)
        dx, du, den, x_f, sel = dx[ok], du[ok], den[ok], x_f[ok], sel[ok]
        with np.errstate(divide="ignore"):
            A = (1.0 / dx)[:, :, None] * du[:, None, :]      # A(m,n) = du_n / dx_m
            B = dx[:, :, None] * (1.0 / den)[:, None, :]      # B(m,n) = dx_m / (dx_n + dt du_n)
        C = B @ np.swapaxes(B, 1, 2)
        skipped = int((~ok).sum())
    elif gradient == "coarse":
        rel = flocs.unwrapped - flocs.centre_unwrapped[lab]
        urel = u_f - ufc_all[lab]
        M = np.zeros((n_fl, 3, 3))
        Nm = np.zeros((n_fl, 3, 3))
        for a in range(3):
            for b in range(3):
                M[:, a, b] = np.bincount(lab, rel[:, a] * rel[:, b], n_fl)
                Nm[:, a, b] = np.bincount(lab, rel[:, a] * urel[:, b], n_fl)
        A = np.linalg.pinv(M[sel], rcond=1e-8) @ Nm[sel]     # least squares: U = X A
        B = np.eye(3) + dt * np.swapaxes(A, 1, 2)              # F = I + dt grad(u)^T
        C = B @ np.swapaxes(B, 1, 2)
        skipped = 0
    else:
        raise ValueError(f"gradient must be 'paper' or 'coarse', got {gradient!r}")
    S = 0.5 * (A + np.swapaxes(A, 1, 2))
    omega = np.stack([A[:, 1, 2] - A[:, 2, 1], A[:, 2, 0] - A[:, 0, 2],
                      A[:, 0, 1] - A[:, 1, 0]], axis=1)
    e_om = _unit(omega)
    r, e = _eig_desc(S)
    r_l, e_l = _eig_desc(C)
    cos = np.concatenate([_abs_cos(x_f, e), _abs_cos(e_om, e),
                          _abs_cos(x_f, e_l), _abs_cos(e_om, e_l)], axis=1)
    return {"floc": sel, "cos": cos, "A": A, "B": B, "r": r, "r_L": r_l, "skipped": skipped}


def size_class(d_f: np.ndarray, eta: float) -> np.ndarray:
    """0, 1, 2 for D_f/eta < 0.8, 0.8 <= D_f/eta <= 1.2, > 1.2 (paper section 4.5.1)."""
    q = np.asarray(d_f) / eta
    return np.where(q < 0.8, 0, np.where(q <= 1.2, 1, 2)).astype(np.int8)


class FlocAlignment(AnalysisBase):
    """PDFs of |cos alpha| between elongated flocs, e_omega and the eigenvectors of S and C,
    in the three ``D_f/eta`` classes (MDAnalysis AnalysisBase).

    Parameters: ``eta`` Kolmogorov length; ``dt`` interval of B (default: median dump
    interval); ``gradient`` "paper" or "coarse" (module docstring). Needs the dump columns
    ``radius`` and ``d_ufx d_ufy d_ufz``.

    Results: ``results.samples`` dict ``frame, time, floc, size_class, D_f`` and ``cos``
    (n, 12) in the order of :data:`PAIRS`; ``results.pdf`` (3, 12, 20) PDF of |cos| per size
    class and pair (NaN where a class has no sample); ``results.bin_edges``;
    ``results.counts`` samples per class; ``results.skipped`` flocs without a defined A/B.
    """

    def __init__(self, universe, eta: float, dt: float | None = None,
                 gradient: str = "paper", hco: float = HCO_DEFAULT,
                 finder: FlocFinder | None = None, **kwargs):
        trajectory, rows = atoms_of(universe)
        super().__init__(trajectory, **kwargs)
        if eta is None or not eta > 0:
            raise ValueError("FlocAlignment needs the Kolmogorov length eta > 0 "
                             f"(simulation units) for its D_f/eta classes, got {eta}")
        if gradient not in ("paper", "coarse"):
            raise ValueError(f"gradient must be 'paper' or 'coarse', got {gradient!r}")
        if dt is None:
            times = np.asarray(getattr(trajectory, "times", []), dtype=float)
            dt = float(np.median(np.diff(times))) if times.size > 1 else 1.0
        self.eta, self.dt, self.gradient = float(eta), float(dt), gradient
        self.finder = finder or FlocFinder(hco, rows)

    def _prepare(self):
        self._parts = []
        self._skipped = 0

    def _single_frame(self):
        ts = self._ts
        require_columns(ts, FLUID_VELOCITY_COLUMNS, "floc alignment (fluid velocity at "
                        "each particle, section 4.5.1)")
        flocs = self.finder(ts)
        u_f = np.stack([self.finder.column(ts, c) for c in FLUID_VELOCITY_COLUMNS], axis=1)
        out = floc_tensors(flocs, u_f, self.dt, self.gradient)
        self._skipped += out["skipped"]
        d_f = flocs.d_f[out["floc"]]
        self._parts.append((self._frame_index, ts.time, out["floc"], d_f, out["cos"]))

    def _conclude(self):
        p = self._parts
        k = [x[2].size for x in p]
        d_f = np.concatenate([x[3] for x in p]) if p else np.empty(0)
        cos = np.concatenate([x[4] for x in p]) if p else np.empty((0, len(PAIRS)))
        cls = size_class(d_f, self.eta)
        self.results.samples = {
            "frame": np.repeat([x[0] for x in p], k).astype(np.int32),
            "time": np.repeat([x[1] for x in p], k).astype(float),
            "floc": np.concatenate([x[2] for x in p]).astype(np.int32) if p else np.empty(0, np.int32),
            "size_class": cls, "D_f": d_f, "cos": cos}
        edges = np.linspace(0.0, 1.0, N_BINS + 1)
        pdf = np.full((3, len(PAIRS), N_BINS), np.nan)
        for c in range(3):
            for q in range(len(PAIRS)):
                v = cos[cls == c, q]
                v = v[np.isfinite(v)]
                if v.size:
                    pdf[c, q] = np.histogram(np.clip(v, 0, 1), bins=edges, density=True)[0]
        self.results.pdf = pdf
        self.results.bin_edges = edges
        self.results.counts = np.bincount(cls, minlength=3)
        self.results.skipped = self._skipped
        del self._parts
