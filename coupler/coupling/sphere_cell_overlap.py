"""Exact volume of a sphere inside the cells of a Cartesian grid.

This is the geometry behind the particle volume average of the paper (``u_f,i = sum_k
phi_ik u_f,k``, ``phi_ik`` the fraction of particle ``i``'s volume in the cell of node ``k``;
paper section 2). Everything here is in units of the sphere radius,
with the sphere centred at the origin: the unit ball ``B``.

Method (closed form, no quadrature). Let ``F(x, y, z) = |B ∩ {X<=x, Y<=y, Z<=z}|``.
The volume of ``B`` in the box ``[x0,x1]x[y0,y1]x[z0,z1]`` is the mixed difference of
``F`` over the box's 8 corners, so the fractions of a whole stencil of cells follow from
``F`` on the stencil's (m+1)^3 face corners by mixed differences. ``F`` reduces to the
volume of ``B`` in a corner region ``{X>=a, Y>=b, Z>=c}`` with ``a, b, c >= 0``,

    u(a,b,c) = pi/12 (2 - 3(a+b+c) + a^3+b^3+c^3) + w(a,b) + w(b,c) + w(c,a) - abc,
    w(x,y)   = (x/2 - x^3/6) atan2(y,s) + (y/2 - y^3/6) atan2(x,s) - (atan2(xy,s) - xys)/3,
    s        = sqrt(1 - x^2 - y^2),

valid for ``a^2+b^2+c^2 < 1`` (zero otherwise); this closed form is the one used by
A. Baddeley's sphere/box intersection routine in spatstat (1991). Reflections ``X -> -X``
turn each signed half-space into "everything minus the mirrored half-space", so ``F`` is a
signed sum of the full ball, caps ``4u(a,0,0)``, wedges ``2u(a,b,0)`` and corners
``u(a,b,c)`` (see :func:`cumulative_volume`).

Accuracy: exact up to round-off. ``F`` is O(1) and the fractions are differences of it, so
their absolute error is a few 1e-16; tests compare against adaptive quadrature to 1e-11.

Implementation: scalar numba kernels, one particle at a time, so a particle's weights are
bitwise the same whatever array (rank, group, order) it is computed in -- numpy's SIMD
transcendentals and multi-axis sums are not (their last bit depends on the array layout),
and that would let 1 vs 2 ranks, or a resumed run, drift apart from round-off on.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, vectorize

BALL_VOLUME = 4.0 * math.pi / 3.0  # |B|, unit radius
_OPTS = dict(cache=True, nogil=True, fastmath=False, boundscheck=False)


@njit(**_OPTS)
def _w(x, y):
    """The pair term ``w(x, y)`` of the corner volume, ``x, y >= 0``, ``x^2 + y^2 <= 1``
    (``s`` clamped to 0 outside; callers discard those values)."""
    s = math.sqrt(max(0.0, 1.0 - x * x - y * y))
    xy = x * y
    return ((0.5 * x - x ** 3 / 6.0) * math.atan2(y, s)
            + (0.5 * y - y ** 3 / 6.0) * math.atan2(x, s)
            - (math.atan2(xy, s) - xy * s) / 3.0)


@njit(**_OPTS)
def _cap(a):
    """``|B ∩ {X >= a}|`` for ``0 <= a <= 1``: the spherical cap ``pi (1-a)^2 (2+a) / 3``."""
    return math.pi * (2.0 - 3.0 * a + a ** 3) / 3.0


@njit(**_OPTS)
def _wedge(a, b, w_ab):
    """``|B ∩ {X >= a, Y >= b}| = 2 u(a, b, 0)`` for ``a, b >= 0``, given ``w(a, b)``."""
    if a * a + b * b >= 1.0:
        return 0.0
    return 2.0 * (math.pi / 12.0 * (2.0 - 3.0 * (a + b) + a ** 3 + b ** 3) + w_ab)


@njit(**_OPTS)
def _corner(a, b, c, w_ab, w_bc, w_ca):
    """``|B ∩ {X >= a, Y >= b, Z >= c}| = u(a, b, c)`` for ``a, b, c >= 0``."""
    if a * a + b * b + c * c >= 1.0:
        return 0.0
    return (math.pi / 12.0 * (2.0 - 3.0 * (a + b + c) + a ** 3 + b ** 3 + c ** 3)
            + w_ab + w_bc + w_ca - a * b * c)


@vectorize(["float64(float64, float64, float64)"], cache=True)
def _corner_ufunc(a, b, c):
    return _corner(a, b, c, _w(a, b), _w(b, c), _w(c, a))


def corner_volume(a, b, c) -> np.ndarray:
    """Volume of the unit ball in ``{X >= a, Y >= b, Z >= c}`` for ``a, b, c >= 0``.

    Parameters are in units of the radius (broadcast together); the result is in units of
    radius^3. Refuses negative arguments (use :func:`cumulative_volume` for signed ones).
    """
    a, b, c = (np.asarray(v, dtype=float) for v in (a, b, c))
    if np.any(a < 0) or np.any(b < 0) or np.any(c < 0):
        raise ValueError("corner_volume needs a, b, c >= 0 (distances from the centre)")
    return _corner_ufunc(a, b, c)


@njit(**_OPTS)
def _axis_terms(f):
    """Ingredients of ``F`` at a face coordinate ``f`` (clamped to [-1, 1]).

    ``{X <= f}`` has the volume of its mirror ``{X >= -f}``. With ``a = -f``: for ``a >= 0``
    that half-space is the constrained one (sign +1); for ``a < 0`` it is the whole ball
    minus ``{X >= |a|}`` (indicator ``P = [f > 0]``, sign -1 on the constrained part).
    Returns ``(P, sign, |f|)``.
    """
    f = min(1.0, max(-1.0, f))
    if f > 0.0:
        return 1.0, -1.0, f
    return 0.0, 1.0, -f


@vectorize(["float64(float64, float64, float64)"], cache=True)
def cumulative_volume(x, y, z):
    """``F(x, y, z) = |B ∩ {X <= x, Y <= y, Z <= z}|`` for signed x, y, z (units of radius).

    A numpy ufunc (arguments broadcast); result in radius^3. ``F`` is the building block
    of the cell fractions; exposed for tests and for readers checking the sign bookkeeping.
    """
    px, sx, ax = _axis_terms(x)
    py, sy, ay = _axis_terms(y)
    pz, sz, az = _axis_terms(z)
    wxy, wyz, wzx = _w(ax, ay), _w(ay, az), _w(az, ax)
    return (BALL_VOLUME * px * py * pz
            + sx * _cap(ax) * py * pz + sy * _cap(ay) * px * pz + sz * _cap(az) * px * py
            + sx * sy * _wedge(ax, ay, wxy) * pz
            + sy * sz * _wedge(ay, az, wyz) * px
            + sz * sx * _wedge(az, ax, wzx) * py
            + sx * sy * sz * _corner(ax, ay, az, wxy, wyz, wzx))


@njit(**_OPTS)
def _cell_fractions(fx, fy, fz, out):
    """Kernel of :func:`cell_fractions`; ``out`` (mx, my, mz, n), normalised per particle.

    Per particle: the mixed difference of ``F`` over each cell, with ``F`` split into its
    product terms (the difference of a product is the product of the differences), so the
    transcendental pair terms are evaluated on the interior faces only (on the outer faces,
    clamped to +-1, caps, wedges and corners vanish).
    """
    mx, my, mz, n = out.shape
    m1 = max(mx, my, mz) + 1
    P = np.zeros((3, m1))
    S = np.zeros((3, m1))
    A = np.zeros((3, m1))
    dP = np.zeros((3, m1))
    dcap = np.zeros((3, m1))
    W = np.zeros((3, m1, m1))      # w on interior face pairs (xy, xz, yz)
    E = np.zeros((3, m1, m1))      # signed wedge terms on face pairs, 0 on outer faces
    C = np.zeros((m1, m1, m1))     # signed corner term on face triples, 0 on outer faces
    dims = (mx, my, mz)
    pairs = ((0, 1), (0, 2), (1, 2))
    for p in range(n):
        for ax in range(3):
            faces = fx if ax == 0 else (fy if ax == 1 else fz)
            m = dims[ax]
            for j in range(m + 1):
                P[ax, j], S[ax, j], A[ax, j] = _axis_terms(faces[j, p])
            for i in range(m):
                dP[ax, i] = P[ax, i + 1] - P[ax, i]
                dcap[ax, i] = (S[ax, i + 1] * _cap(A[ax, i + 1])
                               - S[ax, i] * _cap(A[ax, i]))
        for q in range(3):
            a0, a1 = pairs[q]
            for i in range(1, dims[a0]):
                for j in range(1, dims[a1]):
                    W[q, i, j] = _w(A[a0, i], A[a1, j])
                    E[q, i, j] = S[a0, i] * S[a1, j] * _wedge(A[a0, i], A[a1, j], W[q, i, j])
        for i in range(1, mx):
            for j in range(1, my):
                for k in range(1, mz):
                    C[i, j, k] = S[0, i] * S[1, j] * S[2, k] * _corner(
                        A[0, i], A[1, j], A[2, k], W[0, i, j], W[2, j, k], W[1, i, k])
        for i in range(mx):
            for j in range(my):
                for k in range(mz):
                    vol = (C[i + 1, j + 1, k + 1] - C[i, j + 1, k + 1] - C[i + 1, j, k + 1]
                           - C[i + 1, j + 1, k] + C[i, j, k + 1] + C[i, j + 1, k]
                           + C[i + 1, j, k] - C[i, j, k])
                    vol += (BALL_VOLUME * dP[0, i] + dcap[0, i]) * dP[1, j] * dP[2, k]
                    vol += dP[0, i] * (dcap[1, j] * dP[2, k] + dP[1, j] * dcap[2, k])
                    vol += (E[0, i + 1, j + 1] - E[0, i, j + 1] - E[0, i + 1, j]
                            + E[0, i, j]) * dP[2, k]
                    vol += (E[1, i + 1, k + 1] - E[1, i, k + 1] - E[1, i + 1, k]
                            + E[1, i, k]) * dP[1, j]
                    vol += (E[2, j + 1, k + 1] - E[2, j, k + 1] - E[2, j + 1, k]
                            + E[2, j, k]) * dP[0, i]
                    out[i, j, k, p] = vol
        total = 0.0                 # normalise in a fixed order (not numpy's reduction,
        for i in range(mx):         # whose order depends on the array shape)
            for j in range(my):
                for k in range(mz):
                    total += out[i, j, k, p]
        for i in range(mx):
            for j in range(my):
                for k in range(mz):
                    out[i, j, k, p] /= total


def cell_fractions(fx: np.ndarray, fy: np.ndarray, fz: np.ndarray) -> np.ndarray:
    """Fractions of the unit ball's volume in the cells of a tensor stencil.

    Parameters
    ----------
    fx, fy, fz : arrays (mx+1, n), (my+1, n), (mz+1, n)
        Increasing cell-face coordinates of each of ``n`` stencils along x, y, z, relative
        to the sphere centre, in units of the radius. The first face of each axis must be
        at or below -1 and the last at or above +1 (the stencil covers the ball).

    Returns
    -------
    (mx, my, mz, n) array: the fraction of the ball in cell ``[fx[j], fx[j+1]] x ...``,
    normalised so that each particle's fractions sum to 1 (a correction of round-off size:
    the raw sum telescopes to the ball's volume).
    """
    f = [np.ascontiguousarray(v, dtype=float) for v in (fx, fy, fz)]
    if any(v.ndim != 2 or v.shape[0] < 2 for v in f) or len({v.shape[1] for v in f}) != 1:
        raise ValueError("cell_fractions needs face arrays of shape (m+1, n), m >= 1")
    if any(np.any(v[0] > -1.0) or np.any(v[-1] < 1.0) for v in f):
        raise ValueError("cell_fractions: the stencil does not cover the sphere "
                         "(first face must be <= -1 and last >= +1 radius)")
    out = np.empty((f[0].shape[0] - 1, f[1].shape[0] - 1, f[2].shape[0] - 1, f[0].shape[1]))
    _cell_fractions(f[0], f[1], f[2], out)
    return out
