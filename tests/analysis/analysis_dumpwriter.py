"""Test helper: write small LAMMPS ``dump custom`` files exactly as LAMMPS lays them out
(``ITEM: TIME`` before ``ITEM: TIMESTEP`` as with ``dump_modify time yes``)."""
from __future__ import annotations

import numpy as np


def write_dump(path, frames, box=1.0, columns=("id", "type", "radius", "x", "y", "z"),
               shuffle_seed=None):
    """Write ``frames`` (dicts with ``positions`` (N,3), ``radius`` (N,) or scalar,
    optional ``time``, ``step``, ``velocity`` (N,3), ``u_f`` (N,3), ``ids`` (N,), ``mass``
    (N,) or scalar) to ``path``.

    Coordinates are written with 17 significant digits (exact float64 round trip). With
    ``shuffle_seed`` the atom lines are written in a random order (LAMMPS does not sort).
    """
    rng = np.random.default_rng(shuffle_seed)
    lo, hi = (0.0, float(box)) if np.isscalar(box) else box
    with open(path, "w") as f:
        for k, fr in enumerate(frames):
            x = np.asarray(fr["positions"], dtype=float)
            n = len(x)
            rad = np.broadcast_to(np.asarray(fr.get("radius", 0.004), dtype=float), (n,))
            cols = {"id": np.asarray(fr.get("ids", np.arange(1, n + 1))), "type": np.ones(n, dtype=int), "radius": rad,
                    "x": x[:, 0], "y": x[:, 1], "z": x[:, 2],
                    "mass": np.broadcast_to(np.asarray(fr.get("mass", 1.0), dtype=float), (n,))}
            for name, key in ((("vx", "vy", "vz"), "velocity"),
                              (("d_ufx", "d_ufy", "d_ufz"), "u_f")):
                v = np.asarray(fr.get(key, np.zeros((n, 3))), dtype=float)
                cols.update(zip(name, v.T))
            if "time" in fr:
                f.write(f"ITEM: TIME\n{fr['time']!r}\n")
            f.write(f"ITEM: TIMESTEP\n{fr.get('step', k)}\nITEM: NUMBER OF ATOMS\n{n}\n")
            f.write("ITEM: BOX BOUNDS pp pp pp\n" + f"{lo!r} {hi!r}\n" * 3)
            f.write("ITEM: ATOMS " + " ".join(columns) + "\n")
            order = rng.permutation(n) if shuffle_seed is not None else range(n)
            for i in order:
                f.write(" ".join(repr(int(cols[c][i])) if c in ("id", "type")
                                 else repr(float(cols[c][i])) for c in columns) + "\n")
    return path
