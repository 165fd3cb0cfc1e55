"""Per-particle sampling stencils on the fluid grid, in node units.

Grid convention (the fluid solver's, docs/fluid.md): node ``k`` sits at ``x = k h`` and
its cell is the cube of edge ``h`` centred on it. Positions here are in node units,
``xi = x / h``; a stencil is a tensor block of ``mx * my * mz`` nodes starting at integer node ``start`` with weights that
sum to one. Arrays put the particle index last (``(3, n)``, ``(mx, my, mz, n)``) so numpy's
inner loops run over particles.

Three ways to sample the fluid velocity ``u_f`` at particle ``i`` (paper section 2, eq. particle motion):

* ``volume``: the paper's average over the particle volume, ``u_f,i = sum_k phi_ik u_f,k``
  with ``phi_ik`` the fraction of the sphere in cell ``k`` (paper section 2, below
  ``eq:particle motion``), exact sphere/cell overlaps
  (:mod:`coupler.coupling.sphere_cell_overlap`). The paper requires ``D_p >= h``; below
  that a sphere lies in at most 8 cells and the "average" degenerates into a crude
  interpolation, so it is refused.
* ``trilinear``: interpolation between the 8 surrounding nodes (exact for linear fields).
* ``nearest``: the value at the nearest node.

What the volume average reproduces exactly (tested): a uniform field always (weights
normalised); a linear field only when the sphere's first moment over the node positions,
``sum_k phi_ik x_k``, equals its centre. That holds by symmetry when the centre is at a
node or midway between nodes along each axis, but not in general: by Poisson summation
the offset along x is

    delta(x) = (h/pi) sum_{m>=1} (-1)^m S(2 pi m R/h) sin(2 pi m x/h) / m,
    S(q) = 3 (sin q - q cos q) / q^3,

(``x`` measured from a node) -- up to 0.09 h at the paper's ``D_p/h = 1.024``. It vanishes
as ``R/h`` grows (``S ~ (h/R)^2``), which is why the volume average converges to the true
sphere average on refinement at fixed ``D_p``.
"""
from __future__ import annotations

import numpy as np

from ..particles.placement import check_diameters
from .sphere_cell_overlap import cell_fractions

VOLUME, TRILINEAR, NEAREST = "volume", "trilinear", "nearest"
METHODS = ("auto", VOLUME, TRILINEAR, NEAREST)


def choose_methods(diameters: np.ndarray, h: float, method: str = "auto") -> np.ndarray:
    """Sampling method per particle.

    Parameters
    ----------
    diameters : (n,) particle diameters ``D_p`` (length units, box edge = 1).
    h : grid spacing (length units).
    method : ``"auto"`` (volume average where ``D_p >= h``, trilinear otherwise: the rule
        of the paper's volume average), or one of ``"volume"``, ``"trilinear"``, ``"nearest"`` for all.

    Returns an array of method names, one per particle. Refuses ``"volume"`` when any
    ``D_p < h``, and non-positive or non-finite diameters.
    """
    d = check_diameters(diameters)
    if method not in METHODS:
        raise ValueError(f"unknown sampling method {method!r}; choose one of {METHODS}")
    if method == "auto":
        return np.where(d >= h, VOLUME, TRILINEAR)
    if method == VOLUME and np.any(d < h):
        bad = int(np.argmin(d))
        raise ValueError(
            f"volume averaging needs D_p >= h, but particle {bad} has D_p = {d[bad]:.6g} "
            f"< h = {h:.6g} (D_p/h = {d[bad] / h:.3f}): the sphere lies inside at most 8 "
            f"cells and phi_ik is not a volume average (paper section 2). Use "
            f"method='trilinear' (interpolation) or 'auto', or a finer grid "
            f"(N >= {int(np.ceil(1.0 / d[bad]))}).")
    return np.full(d.shape, method)


def volume_stencil_widths(xi: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """Nodes along each axis whose cells a sphere overlaps.

    ``xi`` : (3, n) centres and ``rho`` : (n,) radii, node units. The sphere spans
    ``[xi - rho, xi + rho]``; cell ``k`` is ``[k - 1/2, k + 1/2]``. Returns (3, n) int64
    widths, ``floor(2 rho) + 1`` or ``+ 2`` (at the paper's ``D_p/h = 1.024`` mostly 2).
    """
    xi, rho = np.asarray(xi, dtype=float), np.asarray(rho, dtype=float)
    return (np.floor(xi + rho + 0.5) - np.floor(xi - rho + 0.5)).astype(np.int64) + 1


def volume_stencil(xi: np.ndarray, rho: np.ndarray, widths=None):
    """Volume-average stencil: fraction of each sphere in the cells of the nodes around it.

    Parameters
    ----------
    xi : (3, n) sphere centres in node units (``x / h``).
    rho : (n,) sphere radii in node units (``R / h``), each ``>= 1/2`` (``D_p >= h``).
    widths : (mx, my, mz) nodes per axis shared by all n stencils, at least what each
        sphere needs (:func:`volume_stencil_widths`); default the maximum over particles.

    Returns
    -------
    start : (3, n) int64, first node of each stencil along x, y, z (not wrapped): the node
        whose cell holds the sphere's lowest point, ``floor(xi - rho + 1/2)``.
    weights : (mx, my, mz, n) float64, ``phi_ik``; each particle's weights sum to 1.
    """
    xi = np.asarray(xi, dtype=float)
    rho = np.asarray(rho, dtype=float)
    if np.any(rho < 0.5):
        raise ValueError("volume_stencil needs R/h >= 1/2 (D_p >= h); use trilinear")
    if widths is None:
        widths = volume_stencil_widths(xi, rho).max(axis=1, initial=1)
    start = np.floor(xi - rho + 0.5).astype(np.int64)
    # faces of the cells start-1/2 ... start+m-1/2, relative to the centre, units of R;
    # cell_fractions refuses stencils too narrow to cover the sphere
    faces = [(start[a][None, :] + (np.arange(m + 1) - 0.5)[:, None] - xi[a][None, :])
             / rho[None, :] for a, m in enumerate(widths)]
    return start, cell_fractions(*faces)


def trilinear_stencil(xi: np.ndarray):
    """Trilinear interpolation stencil (the 8 nodes around each point).

    ``xi`` : (3, n) points in node units. Returns ``start`` (3, n) int64 and ``weights``
    (2, 2, 2, n), the products of the 1-D hat weights ``(1 - t, t)``, ``t = xi - start``.
    """
    xi = np.asarray(xi, dtype=float)
    start = np.floor(xi).astype(np.int64)
    t = xi - start
    hx, hy, hz = (np.stack([1.0 - t[a], t[a]]) for a in range(3))  # (2, n) each
    return start, hx[:, None, None] * hy[None, :, None] * hz[None, None, :]


def nearest_stencil(xi: np.ndarray):
    """Nearest-node stencil: ``start`` (3, n) = round(xi) (halves round up), weights 1."""
    xi = np.asarray(xi, dtype=float)
    start = np.floor(xi + 0.5).astype(np.int64)
    return start, np.ones((1, 1, 1, xi.shape[1]))


def stencil_half_width(methods: np.ndarray, rho: np.ndarray) -> np.ndarray:
    """How far (node units) each particle's stencil nodes reach from its centre.

    All nodes lie in ``(xi - hw, xi + hw]``: ``volume``: ``hw = rho + 1/2`` (cells up to a
    half cell beyond the sphere); ``trilinear``: 1; ``nearest``: 1/2. ``methods`` and
    ``rho`` are per particle.
    """
    methods = np.asarray(methods)
    vol, tri = methods == VOLUME, methods == TRILINEAR
    unknown = ~(vol | tri | (methods == NEAREST))
    if np.any(unknown):
        raise ValueError(f"unknown sampling method {methods[unknown][0]!r}")
    return np.where(vol, np.asarray(rho, dtype=float) + 0.5, np.where(tri, 1.0, 0.5))


def stencil_extent(methods: np.ndarray, xi: np.ndarray, rho: np.ndarray):
    """First and last node (along one axis) of each particle's stencil, without building it.

    ``methods``, ``xi`` (node units, one axis) and ``rho`` (node units) are per particle;
    the rules are those of :func:`volume_stencil` (with per-particle widths),
    :func:`trilinear_stencil` and :func:`nearest_stencil`. Returns two int64 arrays.
    """
    methods, xi, rho = np.asarray(methods), np.asarray(xi, float), np.asarray(rho, float)
    vol = methods == VOLUME
    first = np.where(vol, np.floor(xi - rho + 0.5),
                     np.where(methods == TRILINEAR, np.floor(xi), np.floor(xi + 0.5)))
    last = np.where(vol, np.floor(xi + rho + 0.5), np.where(methods == TRILINEAR, first + 1,
                                                            first))
    return first.astype(np.int64), last.astype(np.int64)


def build_stencil(method: str, xi: np.ndarray, rho: np.ndarray, widths=None):
    """Dispatch to the stencil of ``method`` (``rho``, ``widths`` used by ``volume`` only)."""
    if method == VOLUME:
        return volume_stencil(xi, rho, widths)
    if method == TRILINEAR:
        return trilinear_stencil(xi)
    if method == NEAREST:
        return nearest_stencil(xi)
    raise ValueError(f"unknown sampling method {method!r}")
