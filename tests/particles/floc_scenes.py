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


def fcc_cluster(gap_frac, d=D_P, centre=(0.5, 0.5, 0.5)):
    """A centre sphere and its 12 face-centred-cubic neighbours at surface gap gap_frac d
    (negative: overlapping)."""
    s = d * (1 + gap_frac) / np.sqrt(2)
    shell = [(a, b, 0) for a in (-s, s) for b in (-s, s)]
    shell += [(a, 0, b) for a in (-s, s) for b in (-s, s)]
    shell += [(0, a, b) for a in (-s, s) for b in (-s, s)]
    return np.array([(0.0, 0.0, 0.0)] + shell) + np.asarray(centre)


def chain(n, gap_frac, d=D_P, start=(0.3, 0.5, 0.5)):
    """n spheres in a straight line along x at surface gap gap_frac d."""
    return np.array([[start[0] + i * d * (1 + gap_frac), start[1], start[2]] for i in range(n)])
