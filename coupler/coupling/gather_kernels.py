"""Compiled loops of the sampling hot path (numba, compiled once and cached).

Node addresses: a stencil node is either on this rank's slab, address ``(x N + y) N + z``
into the flattened ``(C, nx*N*N)`` slab, or on a ghost plane, address
``L + (p N + y) N + z`` with ``L = nx N N`` and ``p`` the plane in the ``(C, 2g, N, N)``
ghost buffer (see :func:`coupler.coupling.sampling.exchange_ghost_planes`). One address
array serves every component, so the stencil is built once per fluid step.
"""
from __future__ import annotations

import numpy as np
from numba import njit

_OPTS = dict(cache=True, nogil=True, fastmath=False, boundscheck=False)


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
            x = sx[p] + a
            if x < 0:
                base = L + (x + g) * n * n
            elif x >= nx:
                base = L + (x - nx + g) * n * n
            else:
                base = x * n * n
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
