"""Two-sphere collision scenes with pair_style floc (no fluid solver needed).

:func:`collide` sets two spheres on a collision course in their centre-of-mass frame and
steps LAMMPS until they have separated, recording the contact duration (interpolated gap
zero crossings) and the force on sphere 1 at every contact step. Used by the tests, the
wet-restitution benchmark and the decks' documentation.
"""
from __future__ import annotations

import numpy as np

from .floc_system import (FlocPairStyle, build_spheres, gather_by_id, resistance_diagnostics,
                          sphere_mass)
from .engines import new_engine

D_P = 0.008      # the paper's particle diameter
RHO_S = 2.65     # the paper's density ratio


def collide(u_n, u_t=0.0, d=(D_P, D_P), rho=(RHO_S, RHO_S), tc=0.015, nsub=150, gap0=None,
            until_gap=0.0, max_steps=None, engine="lammps", **pair_kw):
    """Two spheres meeting with normal (x) relative speed u_n and tangential (y) relative
    speed u_t in their centre-of-mass frame, starting at surface gap ``gap0`` (default: 3.5
    steps of travel). Steps until they separate beyond ``until_gap`` and returns a dict:
    ``v``, ``omega``, ``x`` (after, by atom ID), ``v0`` (before), ``duration`` (contact time,
    None if they never touched), ``overlap_max`` (largest overlap, L0), ``capped`` (1 if the
    pair style softened the contact to keep it resolved), per contact step
    ``forces`` on sphere 1 and ``normals`` (unit vector from 2 to 1), ``dt``, ``m``, ``d``.
    ``engine``: "lammps" or "liggghts" (:mod:`coupler.particles.engines`). ``pair_kw`` go to
    FlocPairStyle (``mu`` defaults to 0, a dry collision)."""
    pair_kw.setdefault("mu", 0.0)
    pair = FlocPairStyle(tc=tc, **pair_kw)
    dt = tc / nsub
    m = sphere_mass(np.array(d), np.array(rho))
    gap0 = 3.5 * u_n * dt if gap0 is None else gap0
    x = [[0.3, 0.5, 0.5], [0.3 + 0.5 * (d[0] + d[1]) + gap0, 0.5, 0.5]]
    w = np.array([m[1], -m[0]]) / m.sum()          # centre-of-mass frame weights
    v = [[w[0] * u_n, w[0] * u_t, 0.0], [w[1] * u_n, w[1] * u_t, 0.0]]
    lmp = new_engine(engine)
    build_spheres(lmp, x, np.array(d), np.array(rho), pair, dt, v=v, skin=0.5 * max(d))
    lmp.command("run 0")
    radsum = 0.5 * (d[0] + d[1])
    gaps, forces, normals = [], [], []
    t, started, ended = 0.0, None, None
    gap_prev = gap0
    for step in range(1, max_steps or 20 * nsub):
        lmp.command("run 1 pre no post no")
        t = step * dt
        xs = gather_by_id(lmp, "x")
        gap = np.linalg.norm(xs[1] - xs[0]) - radsum
        if gap < 0:
            normals.append((xs[0] - xs[1]) / np.linalg.norm(xs[0] - xs[1]))
            forces.append(gather_by_id(lmp, "f")[0].copy())
        if started is None and gap < 0:
            started = t - dt * gap / (gap - gap_prev)
        if started is not None and gap >= 0 and ended is None:
            ended = t - dt * gap / (gap - gap_prev)
        gaps.append(gap)
        gap_prev = gap
        if ended is not None and t > ended + 2 * dt and gap > until_gap:
            break
    out = dict(v=gather_by_id(lmp, "v"), omega=gather_by_id(lmp, "omega"), x=gather_by_id(lmp, "x"),
               duration=None if ended is None else ended - started, dt=dt, m=m, d=np.array(d),
               overlap_max=max(0.0, -min(gaps)) if gaps else 0.0,
               capped=resistance_diagnostics(lmp)["collisions_capped"],
               forces=np.array(forces), normals=np.array(normals), u_n=u_n, u_t=u_t, v0=np.array(v))
    lmp.close()
    return out
