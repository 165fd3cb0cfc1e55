"""Sampling a slab-decomposed fluid velocity at particle positions.

Decomposition (the fluid solver's, docs/fluid.md): the grid has ``N^3`` nodes, ``h = 1/N``;
rank ``r`` of ``P`` holds the x planes ``[r N/P, (r+1) N/P)`` as an array ``(3, N/P, N, N)``, ``[component, x,
y, z]``. Serial runs are ``P = 1`` on the same code path.

Assumption on the particle side: LAMMPS runs with ``processors P 1 1`` and a box
``[0,1)^3``, so rank ``r`` owns the atoms with ``x`` in the same slab ``[r/P, (r+1)/P)``
(up to the drift allowed between re-neighbourings, at most half the neighbour skin). Then
each rank samples its own atoms from its own planes plus ``g`` ghost planes copied from each
x neighbour (periodic), ``g`` set from the largest stencil half-width plus ``margin``
(:func:`ghost_width`). Atoms whose stencil still leaves the slab+ghosts (a different
processor grid, a large drift) are not an error: :class:`SlabSampler` routes them to the
rank whose slab holds them and routes the sampled velocity back (exact, only slower).

Cost: the stencil (node addresses and weights) is built once per fluid step by
:meth:`SlabSampler.prepare`; :meth:`SlabSampler.sample` then gathers all components in one
compiled pass per stencil group (:mod:`coupler.coupling.gather_kernels`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from mpi4py import MPI

from .gather_kernels import node_addresses, trilinear_plan, weighted_gather
from .stencils import METHODS, NEAREST, TRILINEAR, VOLUME, build_stencil, check_diameters, \
    choose_methods, stencil_extent, stencil_half_width, volume_stencil_widths


def slab_range(n_grid: int, rank: int, size: int) -> tuple[int, int]:
    """First global x index and number of x planes of ``rank``'s slab (``N % P == 0``)."""
    if n_grid % size:
        raise ValueError(f"grid N = {n_grid} is not a multiple of the number of ranks "
                         f"P = {size} (x slabs need N % P == 0)")
    nx = n_grid // size
    return rank * nx, nx


def ghost_width(half_width: float, margin: float) -> int:
    """Ghost planes on each side for stencils whose nodes lie within ``half_width`` nodes
    of a particle that may sit up to ``margin`` nodes outside its slab (at least 1)."""
    return max(1, int(np.ceil(half_width + margin)))


def exchange_ghost_planes(u_local: np.ndarray, g: int, comm) -> np.ndarray:
    """Ghost planes of a slab field from its periodic x neighbours.

    Parameters
    ----------
    u_local : (C, nx, N, N) this rank's planes (any units).
    g : planes wanted on each side, ``1 <= g <= nx``.
    comm : the slab communicator (``P = 1`` exchanges with itself: periodic wrap).

    Returns ``(C, 2g, N, N)``: ``[:, :g]`` the g planes just below the slab (global x indices
    ``x_start-g .. x_start-1``, mod N), ``[:, g:]`` the g planes just above it.
    Collective over ``comm``.
    """
    c, nx = u_local.shape[:2]
    if not 1 <= g <= nx:
        raise ValueError(f"ghost width g = {g} needs 1 <= g <= planes per rank = {nx}: "
                         f"use fewer ranks or a finer grid for this stencil")
    rank, size = comm.Get_rank(), comm.Get_size()
    lo, hi = (rank - 1) % size, (rank + 1) % size
    ghost = np.empty((c, 2 * g) + u_local.shape[2:], dtype=u_local.dtype)
    recv = np.empty((c, g) + u_local.shape[2:], dtype=u_local.dtype)
    # my top planes go up (they are the lower ghosts of rank+1), mine come from rank-1
    comm.Sendrecv(np.ascontiguousarray(u_local[:, nx - g:]), dest=hi, sendtag=11,
                  recvbuf=recv, source=lo, recvtag=11)
    ghost[:, :g] = recv
    comm.Sendrecv(np.ascontiguousarray(u_local[:, :g]), dest=lo, sendtag=12,
                  recvbuf=recv, source=hi, recvtag=12)
    ghost[:, g:] = recv
    return ghost


@dataclass(frozen=True)
class _Group:
    """One stencil kind for a set of particles: node addresses and weights."""

    method: str            # "volume", "trilinear" or "nearest"
    shape: tuple           # (mx, my, mz) nodes per axis
    rows: np.ndarray       # (k,) rows of the combined particle list
    addr: np.ndarray       # (k, S) slab or ghost addresses (gather_kernels)
    weights: np.ndarray    # (k, S)


class SlabSampler:
    """Fluid velocity at particles from an x-slab decomposed grid (collective over comm).

    Usage, once per fluid step (all ranks)::

        sampler.prepare(positions, diameters)   # stencils for this rank's particles
        uf = sampler.sample(u_local)             # (n, 3), same order as positions

    Parameters
    ----------
    n_grid : nodes per direction ``N`` (``h = 1/N``, box edge 1).
    comm : slab communicator (default ``MPI.COMM_WORLD``); ``N % P == 0``.
    method : ``"auto"`` (volume average where ``D_p >= h``, trilinear otherwise),
        ``"volume"``, ``"trilinear"`` or ``"nearest"``; see :mod:`coupler.coupling.stencils`.
    margin : how far (length units) a particle may sit outside its rank's slab and still be
        sampled from the ghost planes (LAMMPS: half the neighbour skin). Particles further
        out are routed to their owner rank, so this tunes speed, not correctness.
    """

    def __init__(self, n_grid: int, comm=None, method: str = "auto", margin: float = 0.0):
        self.comm = MPI.COMM_WORLD if comm is None else comm
        self.rank, self.size = self.comm.Get_rank(), self.comm.Get_size()
        self.n = int(n_grid)
        if self.n < 2:
            raise ValueError(f"grid N = {n_grid} must be at least 2")
        self.h = 1.0 / self.n
        self.x_start, self.nx = slab_range(self.n, self.rank, self.size)
        if method not in METHODS:
            raise ValueError(f"unknown sampling method {method!r}; choose one of {METHODS}")
        self.method = method
        if not margin >= 0:
            raise ValueError(f"margin = {margin!r} must be >= 0 (length units)")
        self.margin = float(margin)
        self._prepared = False

    # ------------------------------------------------------------------ prepare
    def prepare(self, positions: np.ndarray, diameters) -> None:
        """Build the stencils of this rank's particles (collective).

        ``positions`` : (n, 3) particle centres (length units; any periodic image).
        ``diameters`` : (n,) or scalar ``D_p`` (length units).
        """
        self._prepared = False
        try:
            pos, d, methods = self._checked_inputs(positions, diameters)
            error = None
        except ValueError as exc:   # raise on every rank, not only here (no deadlock)
            pos = d = methods = None
            error = f"rank {self.rank}: {exc}" if self.size > 1 else str(exc)
        errors = [e for e in self.comm.allgather(error) if e]
        if errors:
            raise ValueError(error or errors[0])
        rho = 0.5 * d / self.h
        half = stencil_half_width(methods, rho).max(initial=0.5)
        g_local = ghost_width(half, self.margin / self.h)
        self.g = int(self.comm.allreduce(g_local, op=MPI.MAX))
        if self.g > self.nx:
            raise ValueError(
                f"stencils reach {self.g} planes but each rank holds only {self.nx} "
                f"(N = {self.n}, P = {self.size}): use fewer ranks, a finer grid or a "
                f"smaller margin")

        xi, shift = self._node_coords(pos)
        fits = self._fits(xi, shift, methods, rho)
        foreign = np.flatnonzero(~fits)
        self._n_local = pos.shape[0]
        self._foreign = foreign
        self._routing = bool(self.comm.allreduce(foreign.size, op=MPI.SUM))
        if self._routing:
            owner = self._owner(xi[0, foreign])
            if np.any(owner == self.rank):
                raise RuntimeError("a particle in this rank's slab does not fit its ghost "
                                   "planes: ghost width computed too small (bug)")
            order = np.argsort(owner, kind="stable")
            self._foreign = foreign[order]
            counts = np.bincount(owner[order], minlength=self.size)
            splits = np.cumsum(counts)[:-1]
            out_pos = np.split(pos[self._foreign], splits)
            out_d = np.split(d[self._foreign], splits)
            got = self.comm.alltoall(list(zip(out_pos, out_d)))
            self._recv_counts = [p.shape[0] for p, _ in got]
            rpos = np.concatenate([p for p, _ in got]).reshape(-1, 3)
            rd = np.concatenate([q for _, q in got])
            rmethods = choose_methods(rd, self.h, self.method)
            rxi, rshift = self._node_coords(rpos)
            if not np.all(self._fits(rxi, rshift, rmethods, 0.5 * rd / self.h)):
                raise RuntimeError("a routed particle does not fit its owner's slab (bug)")
            keep = np.flatnonzero(fits)
            xi = np.concatenate([xi[:, keep], rxi], axis=1)
            shift = np.concatenate([shift[keep], rshift])
            methods = np.concatenate([methods[keep], rmethods])
            rho = np.concatenate([rho[keep], 0.5 * rd / self.h])
            self._rows_local = keep
        else:
            self._rows_local = np.arange(pos.shape[0])
        self._n_rows = xi.shape[1]
        self._groups = self._build_groups(xi, shift, methods, rho)
        self._prepared = True

    def _checked_inputs(self, positions, diameters):
        """Positions (n, 3), diameters (n,) and methods (n,), or a ValueError naming the
        problem."""
        pos = np.asarray(positions, dtype=float)
        if pos.ndim != 2 or pos.shape[1] != 3:
            raise ValueError(f"positions must have shape (n, 3), got {pos.shape}")
        if not np.all(np.isfinite(pos)):
            i = int(np.flatnonzero(~np.isfinite(pos).all(axis=1))[0])
            raise ValueError(f"particle {i} has a non-finite position {pos[i]} "
                             f"(particle integration blew up?)")
        d = np.asarray(diameters, dtype=float)
        if d.ndim and d.shape != (pos.shape[0],):
            raise ValueError(f"diameters have shape {d.shape}; expected a scalar or "
                             f"({pos.shape[0]},), one per particle")
        d = check_diameters(np.broadcast_to(d, (pos.shape[0],)))
        return pos, d, choose_methods(d, self.h, self.method)

    def _node_coords(self, pos: np.ndarray):
        """Node coordinates ``xi`` (3, n) wrapped into [0, N), and the integer ``shift``
        (n,) that takes global x node indices to this slab's local ones for the periodic
        image closest to the slab's centre. The stencil geometry uses the global ``xi``
        only, so every rank computes bitwise the same weights for a particle."""
        xi = np.mod(pos / self.h, self.n).T.copy()
        xi[xi >= self.n] = 0.0                   # mod of a tiny negative can round to N
        c = 0.5 * (self.nx - self.n)
        shift = self.x_start + self.n * np.floor((xi[0] - self.x_start - c) / self.n)
        return xi, shift.astype(np.int64)

    def _fits(self, xi, shift, methods, rho) -> np.ndarray:
        """True where a particle's stencil stays inside the slab plus ghost planes."""
        first, last = stencil_extent(methods, xi[0], rho)
        return (first - shift >= -self.g) & (last - shift <= self.nx - 1 + self.g)

    def _owner(self, xi0: np.ndarray) -> np.ndarray:
        """Rank whose slab holds each wrapped x node coordinate (from :meth:`_node_coords`,
        so that owner and stencil agree even where a wrap rounds)."""
        return np.minimum(np.floor(xi0).astype(np.int64) // self.nx, self.size - 1)

    def _build_groups(self, xi, shift, methods, rho) -> list[_Group]:
        """Stencils grouped by method and, for the volume average, by widths (mx, my, mz):
        at D_p/h = 1.024 most spheres meet 2 x 2 x 2 cells, a few 3 along some axis."""
        groups = []
        for m in (VOLUME, TRILINEAR, NEAREST):
            sel = np.flatnonzero(methods == m)
            if not sel.size:
                continue
            if m == TRILINEAR:
                groups.append(self._trilinear_group(sel, xi[:, sel], shift[sel]))
                continue
            if m == VOLUME:
                widths = volume_stencil_widths(xi[:, sel], rho[sel])
                base = widths.max() + 1
                key = (widths[0] * base + widths[1]) * base + widths[2]
                parts = [(sel[key == kv], tuple(widths[:, np.argmax(key == kv)]))
                         for kv in np.unique(key)]
            else:
                parts = [(sel, None)]
            for rows, widths in parts:
                start, w = build_stencil(m, xi[:, rows], rho[rows], widths)
                start[0] -= shift[rows]                      # slab-local x nodes
                groups.append(self._gather_plan(m, rows, start, w))
        return groups

    def _trilinear_group(self, rows, xi, shift) -> _Group:
        """Trilinear stencils in one compiled pass, particles sorted by address as in
        :meth:`_gather_plan` (same weights as ``trilinear_stencil``, bit for bit)."""
        n, nx = self.n, self.nx
        key = (np.clip(np.floor(xi[0]).astype(np.int64) - shift, 0, nx - 1) * n
               + np.floor(xi[1]).astype(np.int64)) * n + np.floor(xi[2]).astype(np.int64)
        order = np.argsort(key)
        addr = np.empty((rows.size, 8), dtype=np.int64)
        weights = np.empty((rows.size, 8))
        trilinear_plan(np.ascontiguousarray(xi[:, order]), shift[order], n, nx, self.g, addr,
                       weights)
        return _Group(TRILINEAR, (2, 2, 2), rows[order], addr, weights)

    def _gather_plan(self, method, rows, start, w) -> _Group:
        """Node addresses (k, S), particles sorted by address so that the gather walks
        the slab in memory order (about 2x faster than random order at 128^3)."""
        mx, my, mz, k = w.shape
        n, nx = self.n, self.nx
        sx, sy, sz = start[0], np.mod(start[1], n), np.mod(start[2], n)
        order = np.argsort((np.clip(sx, 0, nx - 1) * n + sy) * n + sz)
        addr = np.empty((k, mx * my * mz), dtype=np.int64)
        node_addresses(sx[order], sy[order], sz[order], mx, my, mz, n, nx, self.g, addr)
        weights = np.ascontiguousarray(w.reshape(-1, k)[:, order].T)      # (k, S)
        return _Group(str(method), (mx, my, mz), rows[order], addr, weights)

    # ------------------------------------------------------------------ sample
    def sample(self, u_local: np.ndarray) -> np.ndarray:
        """Field values at this rank's particles (collective).

        ``u_local`` : (C, nx, N, N) float64 slab, ``[component, x, y, z]``; C = 3 for the
        velocity (velocity units), any C for other fields (vorticity, gradients).
        Returns (n, C) in the order of the positions given to :meth:`prepare`.
        """
        if not self._prepared:
            raise RuntimeError("SlabSampler.sample called before prepare()")
        u_local = np.asarray(u_local)
        expect = (self.nx, self.n, self.n)
        if u_local.ndim != 4 or u_local.shape[1:] != expect:
            raise ValueError(f"field slab has shape {u_local.shape}, expected "
                             f"(C, {self.nx}, {self.n}, {self.n}) ([component, x, y, z] "
                             f"with N/P = {self.nx} x planes on this rank)")
        c = u_local.shape[0]
        uf = np.ascontiguousarray(u_local, dtype=float).reshape(c, -1)
        ghost = exchange_ghost_planes(uf.reshape(u_local.shape), self.g, self.comm) \
            .reshape(c, -1)
        vals = np.empty((c, self._n_rows))
        for grp in self._groups:
            weighted_gather(uf, ghost, grp.addr, grp.weights, grp.rows, vals)
        out = np.empty((self._n_local, c))
        nkeep = self._rows_local.size
        out[self._rows_local] = vals[:, :nkeep].T
        if self._routing:
            back = np.split(vals[:, nkeep:].T, np.cumsum(self._recv_counts)[:-1])
            got = self.comm.alltoall(back)
            out[self._foreign] = np.concatenate(got).reshape(-1, c)
        return out

    @property
    def summary(self) -> dict:
        """What the last :meth:`prepare` built on this rank: ghost planes per side, particles
        routed away to other ranks, and particles per stencil (method, mx, my, mz)."""
        if not self._prepared:
            raise RuntimeError("SlabSampler.summary read before prepare()")
        groups = {}
        for grp in self._groups:
            key = (grp.method,) + grp.shape
            groups[key] = groups.get(key, 0) + grp.rows.size
        return {"ghost_planes": self.g, "routed_away": int(self._foreign.size),
                "stencils": groups}


def sample_velocity(u: np.ndarray, positions, diameters, method: str = "auto") -> np.ndarray:
    """Serial convenience: sample a whole-domain field ``u`` (C, N, N, N) at positions.

    Positions and diameters in L0, as for :class:`SlabSampler`; returns (n, C).
    """
    sampler = SlabSampler(u.shape[1], comm=MPI.COMM_SELF, method=method)
    sampler.prepare(positions, diameters)
    return sampler.sample(u)
