"""Child of test_coupling_sampling.py: sample a frozen flow on x slabs under mpirun.

Every rank builds the same global particle set and keeps the particles a ``processors P 1
1`` LAMMPS run would give it (x in its slab), except that a few are deliberately handed to
the wrong rank, as a differently decomposed LAMMPS would, to exercise routing. Writes
``{out}/uf_{method}_np{P}.npy`` (rank 0, rows in particle-ID order).
"""
import os
import sys

import numpy as np
from mpi4py import MPI

from coupler.coupling.frozen_flows import TaylorGreen
from coupler.coupling.sampling import SlabSampler, slab_range

N = 16


def particles():
    """Global ids, positions and diameters: a mix of volume-averaged (D = 0.1 > h) and
    interpolated (D = 0.04 < h) particles, some right at the slab edges and box faces."""
    rng = np.random.default_rng(42)
    pos = rng.uniform(0, 1, (400, 3))
    edges = np.array([0.0, 0.5, 1.0 - 1e-12, 0.5 - 1e-9, 0.03, 0.97, -1e-17, 1.0, 0.5 - 1e-17])
    pos[:edges.size, 0] = edges
    pos[edges.size:2 * edges.size, 0] = edges - 1.0        # another periodic image
    d = np.where(np.arange(400) % 3 == 0, 0.04, 0.1)
    return np.arange(400), pos, d


def main(out: str) -> None:
    comm = MPI.COMM_WORLD
    rank, size = comm.Get_rank(), comm.Get_size()
    ids, pos, d = particles()
    x0, nx = slab_range(N, rank, size)
    owner = np.minimum((np.mod(pos[:, 0], 1.0) * N).astype(int) // nx, size - 1)
    misassigned = ids % 37 == 5                              # handed to the next rank
    holder = np.where(misassigned, (owner + 1) % size, owner)
    mine = holder == rank
    u = TaylorGreen(A=1.3, n=1).on_grid(N, x0, nx)
    u[2] += 0.2 * np.sin(2 * np.pi * (np.arange(x0, x0 + nx) / N))[:, None, None]
    for method in ("auto", "volume", "nearest"):
        sel = mine if method != "volume" else mine & (d > 1.0 / N)
        sampler = SlabSampler(N, comm=comm, method=method)
        sampler.prepare(pos[sel], d[sel])
        uf = sampler.sample(u)
        got = comm.gather((ids[sel], uf), root=0)
        if rank == 0:
            all_ids = np.concatenate([g[0] for g in got])
            vals = np.concatenate([g[1] for g in got])
            np.save(os.path.join(out, f"uf_{method}_np{size}.npy"), vals[np.argsort(all_ids)])
            np.save(os.path.join(out, f"ids_{method}_np{size}.npy"), np.sort(all_ids))
    # all particles of x < 1/2 plus the misassigned ones on rank 0: with 2 ranks, rank 1
    # has none of its own while rank 0 routes some to it
    sel = (np.mod(pos[:, 0], 1.0) < 0.5) | misassigned if rank == 0 else \
        np.zeros(ids.size, dtype=bool)
    sampler = SlabSampler(N, comm=comm)
    sampler.prepare(pos[sel], d[sel])
    got = comm.gather((ids[sel], sampler.sample(u)), root=0)
    if rank == 0:
        np.save(os.path.join(out, f"uf_empty_np{size}.npy"),
                np.concatenate([g[1] for g in got])[np.argsort(np.concatenate(
                    [g[0] for g in got]))])
    # bad input on one rank only: every rank raises instead of hanging in a collective
    bad = pos[sel].copy()
    if rank == size - 1:
        bad = np.vstack([bad, [[np.nan, 0.5, 0.5]]])
    try:
        sampler.prepare(bad, 0.1)
    except ValueError as exc:
        if rank == 0:
            print("bad input refused everywhere:", exc)
    # atoms 0.06 outside their slab (LAMMPS between re-neighbourings): with a margin
    # they are sampled from the ghost planes, without one they are routed
    drift = np.where(ids % 2, 0.06, -0.06)
    held = (np.floor(np.mod(pos[:, 0] - drift, 1.0) * size).astype(int) == rank)
    for margin in (0.0, 0.07):
        sampler = SlabSampler(N, comm=comm, margin=margin)
        sampler.prepare(pos[held], d[held])
        routed = comm.allreduce(sampler.summary["routed_away"])
        got = comm.gather((ids[held], sampler.sample(u)), root=0)
        if rank == 0:
            print(f"margin {margin}: routed {routed}, ghost planes "
                  f"{sampler.summary['ghost_planes']}")
            np.save(os.path.join(out, f"uf_margin{margin}_np{size}.npy"),
                    np.concatenate([g[1] for g in got])[np.argsort(np.concatenate(
                        [g[0] for g in got]))])
    if rank == 0 and size > 1:
        print("routed particles:", int(misassigned.sum()))


if __name__ == "__main__":
    main(sys.argv[1])
