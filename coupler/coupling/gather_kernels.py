"""Compiled loops of the sampling hot path (numba, compiled once and cached).

Node addresses: a stencil node is either on this rank's slab, address ``(x N + y) N + z``
into the flattened ``(C, nx*N*N)`` slab, or on a ghost plane, address
``L + (p N + y) N + z`` with ``L = nx N N`` and ``p`` the plane in the ``(C, 2g, N, N)``
ghost buffer (see :func:`coupler.coupling.sampling.exchange_ghost_planes`). One address
array serves every component, so the stencil is built once per fluid step.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

_OPTS = dict(cache=True, nogil=True, fastmath=False, boundscheck=False)


@njit(**_OPTS)
def _plane_base(x, nx, n, g, L):
    """Address of node (x, 0, 0): slab plane x in [0, nx), else ghost plane p = x + g
    (x < 0, lower ghosts) or p = x - nx + g (x >= nx, upper ghosts)."""
    if x < 0:
        return L + (x + g) * n * n
    if x >= nx:
        return L + (x - nx + g) * n * n
    return x * n * n


@njit(**_OPTS)
def node_addresses(sx, sy, sz, mx, my, mz, n, nx, g, out):
    """Addresses (k, mx*my*mz) of the tensor stencils starting at nodes (sx, sy, sz).

    ``sx`` is relative to the slab's first plane and must satisfy ``-g <= sx`` and
    ``sx + mx - 1 <= nx - 1 + g`` (the caller routes other particles elsewhere); ``sy``,
    ``sz`` are wrapped here (periodic in y and z).
    """
    L = nx * n * n
    for p in range(sx.shape[0]):
        s = 0
        for a in range(mx):
            base = _plane_base(sx[p] + a, nx, n, g, L)
            for b in range(my):
                y = (sy[p] + b) % n
                for c in range(mz):
                    out[p, s] = base + y * n + (sz[p] + c) % n
                    s += 1


@njit(**_OPTS)
def weighted_gather(field, ghost, addr, weights, rows, out):
    """``out[:, rows[p]] = sum_s weights[p, s] * node value at addr[p, s]``, all components.

    ``field`` (C, nx*N*N) and ``ghost`` (C, 2g*N*N) are the flattened slab and ghost
    buffer; ``addr``, ``weights`` (k, S); ``out`` (C, n_rows).
    """
    L = field.shape[1]
    C = field.shape[0]
    acc = np.empty(C)
    for p in range(addr.shape[0]):
        acc[:] = 0.0
        for s in range(addr.shape[1]):
            a, w = addr[p, s], weights[p, s]
            if a < L:
                for c in range(C):
                    acc[c] += w * field[c, a]
            else:
                for c in range(C):
                    acc[c] += w * ghost[c, a - L]
        for c in range(C):
            out[c, rows[p]] = acc[c]


@njit(**_OPTS)
def trilinear_plan(xi, shift, n, nx, g, addr, weights):
    """Trilinear stencils built and addressed in one pass (the hot path at ``D_p < h``).

    ``xi`` (3, k) global node coordinates, ``shift`` (k,) global-to-slab x offset; fills
    ``addr`` and ``weights`` (k, 8) in the node order of :func:`node_addresses`. The
    weights are those of :func:`coupler.coupling.stencils.trilinear_stencil`, bit for bit:
    ``(hx hy) hz`` with ``h = (1 - t, t)``, ``t = xi - floor(xi)``.
    """
    L = nx * n * n
    for p in range(xi.shape[1]):
        fx, fy, fz = math.floor(xi[0, p]), math.floor(xi[1, p]), math.floor(xi[2, p])
        tx, ty, tz = xi[0, p] - fx, xi[1, p] - fy, xi[2, p] - fz
        sx = int(fx) - shift[p]
        sy, sz = int(fy) % n, int(fz) % n
        s = 0
        for a in range(2):
            base = _plane_base(sx + a, nx, n, g, L)
            hx = 1.0 - tx if a == 0 else tx
            for b in range(2):
                y = (sy + b) % n
                hxy = hx * (1.0 - ty if b == 0 else ty)
                for c in range(2):
                    addr[p, s] = base + y * n + (sz + c) % n
                    weights[p, s] = hxy * (1.0 - tz if c == 0 else tz)
                    s += 1
