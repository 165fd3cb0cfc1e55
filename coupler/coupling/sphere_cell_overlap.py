"""Exact volume of a sphere inside the cells of a Cartesian grid.

This is the geometry behind the particle volume average of the paper (``u_f,i = sum_k
phi_ik u_f,k``, ``phi_ik`` the fraction of particle ``i``'s volume in the cell of node ``k``;
paper section 2, SPEC.md section 4). Everything here is in units of the sphere radius,
with the sphere centred at the origin: the unit ball ``B``.

Method (closed form, no quadrature). Let ``F(x, y, z) = |B ∩ {X<=x, Y<=y, Z<=z}|``.
The volume of ``B`` in the box ``[x0,x1]x[y0,y1]x[z0,z1]`` is the mixed difference of
``F`` over the box's 8 corners, so the fractions of a whole stencil of cells follow from
``F`` on the stencil's (m+1)^3 face corners by three ``np.diff``. ``F`` reduces to the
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
their absolute error is a few 1e-16; tests compare against adaptive quadrature to 1e-12.
"""
from __future__ import annotations

import numpy as np

BALL_VOLUME = 4.0 * np.pi / 3.0  # |B|, unit radius


def _w(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The pair term ``w(x, y)`` of the corner volume, for ``x, y >= 0``.

    Only meaningful where ``x^2 + y^2 <= 1``; outside, ``s`` is clamped to 0 and the value
    is discarded by the callers' masks.
    """
    s = np.sqrt(np.maximum(0.0, 1.0 - x * x - y * y))
    xy = x * y
    return ((0.5 * x - x ** 3 / 6.0) * np.arctan2(y, s)
            + (0.5 * y - y ** 3 / 6.0) * np.arctan2(x, s)
            - (np.arctan2(xy, s) - xy * s) / 3.0)


def _cap(a: np.ndarray) -> np.ndarray:
    """``|B ∩ {X >= a}|`` for ``0 <= a <= 1``: the spherical cap ``pi (1-a)^2 (2+a) / 3``."""
    return np.pi * (2.0 - 3.0 * a + a ** 3) / 3.0


def _wedge(a: np.ndarray, b: np.ndarray, w_ab: np.ndarray) -> np.ndarray:
    """``|B ∩ {X >= a, Y >= b}| = 2 u(a, b, 0)`` for ``a, b >= 0``, given ``w(a, b)``."""
    vol = 2.0 * (np.pi / 12.0 * (2.0 - 3.0 * (a + b) + a ** 3 + b ** 3) + w_ab)
    return np.where(a * a + b * b < 1.0, vol, 0.0)


def _corner(a, b, c, w_ab, w_bc, w_ca) -> np.ndarray:
    """``|B ∩ {X >= a, Y >= b, Z >= c}| = u(a, b, c)`` for ``a, b, c >= 0``."""
    vol = (np.pi / 12.0 * (2.0 - 3.0 * (a + b + c) + a ** 3 + b ** 3 + c ** 3)
           + w_ab + w_bc + w_ca - a * b * c)
    return np.where(a * a + b * b + c * c < 1.0, vol, 0.0)


def corner_volume(a, b, c) -> np.ndarray:
    """Volume of the unit ball in ``{X >= a, Y >= b, Z >= c}`` for ``a, b, c >= 0``.

    Parameters are in units of the radius (broadcast together); the result is in units of
    radius^3. Refuses negative arguments (use :func:`cumulative_volume` for signed ones).
    """
    a, b, c = (np.asarray(v, dtype=float) for v in (a, b, c))
    if np.any(a < 0) or np.any(b < 0) or np.any(c < 0):
        raise ValueError("corner_volume needs a, b, c >= 0 (distances from the centre)")
    return _corner(a, b, c, _w(a, b), _w(b, c), _w(c, a))


def _axis_terms(f: np.ndarray):
    """Per-axis ingredients of ``F`` at face coordinates ``f`` (clamped to [-1, 1]).

    ``{X <= f}`` has the volume of its mirror ``{X >= -f}``. With ``a = -f``: for ``a >= 0``
    that half-space is the constrained one (sign +1); for ``a < 0`` it is the whole ball
    minus ``{X >= |a|}`` (indicator ``P = [f > 0]``, sign -1 on the constrained part).
    Returns ``(P, sign, |f|)``.
    """
    pos = f > 0.0
    return pos.astype(float), np.where(pos, -1.0, 1.0), np.abs(f)


def cumulative_volume(x, y, z) -> np.ndarray:
    """``F(x, y, z) = |B ∩ {X <= x, Y <= y, Z <= z}|`` for signed x, y, z (units of radius).

    Arguments broadcast together; result in radius^3. ``F`` is the building block of the
    cell fractions; exposed for tests and for readers checking the sign bookkeeping.
    """
    x, y, z = np.broadcast_arrays(*(np.clip(np.asarray(v, dtype=float), -1.0, 1.0)
                                    for v in (x, y, z)))
    (px, sx, ax), (py, sy, ay), (pz, sz, az) = (_axis_terms(v) for v in (x, y, z))
    wxy, wyz, wzx = _w(ax, ay), _w(ay, az), _w(az, ax)
    return (BALL_VOLUME * px * py * pz
            + sx * _cap(ax) * py * pz + sy * _cap(ay) * px * pz + sz * _cap(az) * px * py
            + sx * sy * _wedge(ax, ay, wxy) * pz
            + sy * sz * _wedge(ay, az, wyz) * px
            + sz * sx * _wedge(az, ax, wzx) * py
            + sx * sy * sz * _corner(ax, ay, az, wxy, wyz, wzx))


def _embed(interior: np.ndarray, ndim_grid: int) -> np.ndarray:
    """Pad the first ``ndim_grid`` axes of ``interior`` with one zero layer on each side."""
    shape = tuple(k + 2 for k in interior.shape[:ndim_grid]) + interior.shape[ndim_grid:]
    out = np.zeros(shape)
    out[(slice(1, -1),) * ndim_grid] = interior
    return out


def cell_fractions(fx: np.ndarray, fy: np.ndarray, fz: np.ndarray) -> np.ndarray:
    """Fractions of the unit ball's volume in the cells of a tensor stencil.

    Parameters
    ----------
    fx, fy, fz : arrays (mx+1, n), (my+1, n), (mz+1, n)
        Increasing cell-face coordinates of each of ``n`` stencils along x, y, z, relative
        to the sphere centre, in units of the radius (particle index last, so that numpy's
        inner loops run over particles). The first face of each axis must be at or below
        -1 and the last at or above +1 (the stencil covers the ball).

    Returns
    -------
    (mx, my, mz, n) array: the fraction of the ball in cell ``[fx[j], fx[j+1]] x ...``.
    They sum to 1 up to round-off (callers normalise).

    Cost: ``F`` is a sum of products of per-axis, per-pair and corner terms, and the mixed
    difference of a product is the product of differences; so only the corner term lives
    on the 3-D corner grid, and the transcendental pair terms are evaluated on the
    interior faces alone (on the outer faces, clamped to +-1, caps, wedges and corners
    vanish).
    """
    f = [np.clip(np.asarray(v, dtype=float), -1.0, 1.0) for v in (fx, fy, fz)]
    if any(v.ndim != 2 or v.shape[0] < 2 for v in f) or len({v.shape[1] for v in f}) != 1:
        raise ValueError("cell_fractions needs face arrays of shape (m+1, n), m >= 1")
    if any(np.any(v[0] > -1.0) or np.any(v[-1] < 1.0) for v in f):
        raise ValueError("cell_fractions: the stencil does not cover the sphere "
                         "(first face must be <= -1 and last >= +1 radius)")
    P, s, a = zip(*(_axis_terms(v) for v in f))
    dP = [np.diff(p, axis=0) for p in P]                      # (m, n): the centre's cell
    dcap = [np.diff(si * _cap(ai), axis=0) for si, ai in zip(s, a)]
    si = [v[1:-1] for v in s]                                  # interior faces only
    ai = [v[1:-1] for v in a]

    dwedge, w = {}, {}
    for i, j in ((0, 1), (0, 2), (1, 2)):
        a_i, a_j = ai[i][:, None], ai[j][None, :]
        w[i, j] = _w(a_i, a_j)                                 # (mi-1, mj-1, n)
        wedge = _embed(si[i][:, None] * si[j][None, :] * _wedge(a_i, a_j, w[i, j]), 2)
        dwedge[i, j] = np.diff(np.diff(wedge, axis=0), axis=1)

    def X(t):
        return t[:, None, None]

    def Y(t):
        return t[None, :, None]

    def Z(t):
        return t[None, None, :]

    corner = X(si[0]) * Y(si[1]) * Z(si[2]) * _corner(
        X(ai[0]), Y(ai[1]), Z(ai[2]), w[0, 1][:, :, None], w[1, 2][None], w[0, 2][:, None])
    vol = np.diff(np.diff(np.diff(_embed(corner, 3), axis=0), axis=1), axis=2)
    dPyz = Y(dP[1]) * Z(dP[2])
    vol += X(BALL_VOLUME * dP[0] + dcap[0]) * dPyz
    vol += X(dP[0]) * (Y(dcap[1]) * Z(dP[2]) + Y(dP[1]) * Z(dcap[2]))
    vol += dwedge[0, 1][:, :, None] * Z(dP[2])
    vol += dwedge[0, 2][:, None] * Y(dP[1])
    vol += dwedge[1, 2][None] * X(dP[0])
    return vol / BALL_VOLUME
