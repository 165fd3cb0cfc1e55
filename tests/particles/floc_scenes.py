"""Small LAMMPS scenes with pair_style floc shared by the particle tests."""
from __future__ import annotations

import numpy as np

from coupler.particles.collisions import D_P, RHO_S, collide  # noqa: F401  (re-exported)
from coupler.particles.engines import new_engine
from coupler.particles.floc_system import FlocPairStyle, build_spheres, gather_by_id

MU = 2e-4                   # Flo9: Re = 5000
DT_P = 0.003                # Flo9 particle step
DT_RESOLVED = 2e-5          # resolves the explicit squeeze force (gamma dt/m_eff = 0.07)
CO = 1.2e-7                 # Flo9 cohesive number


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


def open_chain(n, lubrication, dt, force=1e-7, gap0=0.002, target=0.05, t_max=2.0,
               late_pull=False, start=(0.3, 0.5, 0.5), engine="lammps"):
    """Time for a straight chain of n Flo9 spheres (no cohesion), gaps gap0 D_p, pulled at its
    ends by -force / +force, to open to a mean gap of ``target`` D_p (interpolated between
    steps). ``late_pull``: the pulling fixes are defined after a first run (they then come
    after pair floc's own fix in LAMMPS' list). ``engine``: "lammps" or "liggghts"."""
    pair = FlocPairStyle(mu=MU, tc=150 * DT_P, lubrication=lubrication)
    lmp = new_engine(engine)
    build_spheres(lmp, chain(n, gap0, start=start), D_P, RHO_S, pair, dt, skin=0.5 * D_P)
    pull = ["group first id 1", f"group last id {n}", f"fix pull1 first addforce {-force:.17g} 0 0",
            f"fix pull2 last addforce {force:.17g} 0 0"]
    if late_pull:
        lmp.command("run 0")
    lmp.commands_list(pull + ["run 0"])
    t, prev = 0.0, gap0
    while t < t_max:
        lmp.command("run 1 pre no post no")
        t += dt
        xs = gather_by_id(lmp, "x")[:, 0]
        span = (xs[-1] - xs[0]) % 1.0
        gap = (span - (n - 1) * D_P) / (n - 1) / D_P
        if gap >= target:
            lmp.close()
            return t - dt * (gap - target) / (gap - prev)
        prev = gap
    lmp.close()
    raise AssertionError(f"chain of {n} did not open within t = {t_max}")


def approach_under_cohesion(lubrication, dt, gap0=0.02, target=0.003, t_max=3.0,
                            engine="lammps"):
    """Two Flo9 spheres at rest at gap gap0 D_p (inside h_co = 0.05 D_p), attracted by
    cohesion alone through the lubrication: time to reach a gap of ``target`` D_p."""
    pair = FlocPairStyle(mu=MU, tc=150 * DT_P, co=CO, lubrication=lubrication)
    lmp = new_engine(engine)
    build_spheres(lmp, chain(2, gap0), D_P, RHO_S, pair, dt, skin=0.5 * D_P)
    lmp.command("run 0")
    t, prev = 0.0, gap0
    while t < t_max:
        lmp.command("run 1 pre no post no")
        t += dt
        xs = gather_by_id(lmp, "x")[:, 0]
        gap = (xs[1] - xs[0] - D_P) / D_P
        if gap <= target:
            lmp.close()
            return t - dt * (target - gap) / (prev - gap)
        prev = gap
    lmp.close()
    raise AssertionError("the pair did not close")


def pull_off(ratio, steps=3000, dt=1e-4, engine="lammps"):
    """Two Flo9 spheres at rest at surface gap h_co/2 (where cohesion is largest, Co), pulled
    apart by -+ratio Co through the lubrication: their gap (in D_p) after ``steps`` steps of
    ``dt``. They stay bound (gap < h_co/2) for ratio < 1 and separate for ratio > 1."""
    pair = FlocPairStyle(mu=MU, tc=150 * dt, co=CO)
    lmp = new_engine(engine)
    build_spheres(lmp, chain(2, 0.025), D_P, RHO_S, pair, dt, skin=0.5 * D_P)
    lmp.commands_list(["group one id 1", "group two id 2",
                       f"fix pull1 one addforce {-ratio * CO:.17g} 0 0",
                       f"fix pull2 two addforce {ratio * CO:.17g} 0 0", f"run {steps}"])
    xs = gather_by_id(lmp, "x")[:, 0]
    lmp.close()
    return (xs[1] - xs[0] - D_P) / D_P


def write_sphere_data(path, x, v, omega, d=D_P, rho=RHO_S, box=1.0):
    """An atom_style sphere data file (Atoms: id type diameter density x y z; Velocities:
    id vx vy vz wx wy wz) of the spheres x, v, omega in a periodic cube of edge ``box``."""
    lines = ["spheres for pair floc", "", f"{len(x)} atoms", "1 atom types",
             f"0 {box!r} xlo xhi", f"0 {box!r} ylo yhi", f"0 {box!r} zlo zhi", "", "Atoms", ""]
    lines += [f"{i + 1} 1 {float(d)!r} {float(rho)!r} " + " ".join(repr(float(c)) for c in p)
              for i, p in enumerate(x)]
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} " + " ".join(repr(float(c)) for c in (*v[i], *omega[i]))
              for i in range(len(x))]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
