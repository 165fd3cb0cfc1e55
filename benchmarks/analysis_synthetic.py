"""Synthetic particle configurations and dump trajectories for the analysis benchmarks.

Not physics: flocs are grown by random attachment (each new particle touches a random
member, no overlap inside the floc) and then moved rigidly with a random velocity per floc
plus a tiny jitter per particle, so that floc membership is mostly constant over a
trajectory while D_f changes a little from frame to frame. Lengths in simulation units.
"""
from __future__ import annotations

import numpy as np

D_P = 0.008
N_PAPER = 10_000          # phi_p = N pi D^3 / 6 = 0.268% in the unit box (paper section 4.1)


def dilute_frame(n: int = N_PAPER, seed: int = 0) -> np.ndarray:
    """Uniformly random particle centres in the unit box."""
    return np.random.default_rng(seed).random((n, 3))


def flocculated_frame(n: int = N_PAPER, mean_size: float = 10.0, seed: int = 0,
                      gap: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """Particle centres grouped into random-attachment flocs with geometric sizes of mean
    ``mean_size``; surface gaps inside a floc uniform in ``[0, gap D_p]`` (bonded for
    gap < 0.025). Returns (positions wrapped into the unit box, floc index per particle)."""
    rng = np.random.default_rng(seed)
    x = np.empty((n, 3))
    owner = np.empty(n, dtype=np.int64)
    i = floc = 0
    while i < n:
        size = min(int(rng.geometric(1.0 / mean_size)), n - i)
        members = [rng.random(3)]
        while len(members) < size:
            v = rng.normal(size=3)
            cand = members[rng.integers(len(members))] + D_P * (1 + gap * rng.random()) * v / np.linalg.norm(v)
            if np.min(np.linalg.norm(np.asarray(members) - cand, axis=1)) > 0.999 * D_P:
                members.append(cand)
        x[i:i + size] = members
        owner[i:i + size] = floc
        i += size
        floc += 1
    return np.mod(x, 1.0), owner


def write_trajectory(path: str, n_frames: int, n: int = N_PAPER, dt: float = 0.5,
                     seed: int = 0) -> str:
    """A LAMMPS ``dump custom`` file in the coupler's layout (``ITEM: TIME`` headers, columns
    ``id type radius x y z vx vy vz d_ufx d_ufy d_ufz``, ``%.8g``) of a flocculated scene."""
    rng = np.random.default_rng(seed)
    x0, owner = flocculated_frame(n, seed=seed)
    n_floc = owner.max() + 1
    vel = 0.002 * rng.normal(size=(n_floc, 3))[owner]
    uf = vel + 0.001 * rng.normal(size=(n, 3))
    ids = np.arange(1, n + 1)
    fmt = "%d 1 %.8g %.8g %.8g %.8g %.8g %.8g %.8g %.8g %.8g %.8g\n"
    with open(path, "w") as f:
        for k in range(n_frames):
            t = k * dt
            x = np.mod(x0 + vel * t + 1e-6 * rng.normal(size=(n, 3)), 1.0)
            f.write(f"ITEM: TIME\n{t!r}\nITEM: TIMESTEP\n{k * 1000}\nITEM: NUMBER OF ATOMS\n{n}\n"
                    "ITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
                    "ITEM: ATOMS id type radius x y z vx vy vz d_ufx d_ufy d_ufz\n")
            table = np.column_stack([ids, np.full(n, D_P / 2), x, vel, uf]).tolist()
            f.writelines(fmt % tuple(r) for r in table)
    return path
