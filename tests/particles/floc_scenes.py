"""Small LAMMPS scenes with pair_style floc shared by the particle tests."""
from __future__ import annotations

import numpy as np

from coupler.particles.collisions import D_P, RHO_S, collide  # noqa: F401  (re-exported)


def random_cluster(n, d=D_P, phi=0.3, centre=(0.5, 0.5, 0.5), seed=1, speed=0.05):
    """n non-overlapping spheres of diameter d in a cube around ``centre`` at volume
    fraction ~phi, with random velocities converging on the centre (so that they collide)."""
    rng = np.random.default_rng(seed)
    side = d * (n * np.pi / 6 / phi) ** (1 / 3)
    pts = []
    while len(pts) < n:
        p = np.asarray(centre) + (rng.random(3) - 0.5) * side
        if all(np.linalg.norm(p - q) > 1.02 * d for q in pts):
            pts.append(p)
    x = np.array(pts)
    inward = -(x - centre) / side
    v = speed * (inward + 0.5 * rng.standard_normal((n, 3)))
    omega = 0.1 * speed / d * rng.standard_normal((n, 3))
    return x, v, omega
