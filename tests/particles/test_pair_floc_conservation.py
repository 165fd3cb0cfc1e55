"""Momentum conservation of pair_style floc in a dense colliding cluster (all forces on)."""
import numpy as np
import pytest

from coupler.particles.floc_system import FlocPairStyle, build_spheres, gather_by_id, sphere_mass
from coupler.particles.lammps_instance import new_lammps
from floc_scenes import D_P, RHO_S, random_cluster


@pytest.mark.parametrize("lubrication", ["stable", "explicit", "off"])
def test_linear_and_angular_momentum(lubrication):
    pair = FlocPairStyle(mu=1 / 5000, tc=0.015, co=2e-6, lubrication=lubrication)
    x, v, omega = random_cluster(150, seed=5)
    lmp = new_lammps()
    # closed (non-periodic) box: angular momentum about the origin is then well defined
    build_spheres(lmp, x, D_P, RHO_S, pair, pair.tc / 150, v=v, omega=omega, periodic=False)
    m = sphere_mass(D_P, RHO_S)
    inertia = 0.4 * m * (D_P / 2) ** 2

    def momenta():
        xs, vs, ws = (gather_by_id(lmp, k) for k in ("x", "v", "omega"))
        return m * vs.sum(0), m * np.cross(xs, vs).sum(0) + inertia * ws.sum(0)

    p0, l0 = momenta()
    lmp.command("run 1500")
    p1, l1 = momenta()
    scale_p = m * np.abs(v).sum()
    scale_l = m * np.abs(np.cross(x, v)).sum()
    assert np.abs(p1 - p0).max() < 1e-12 * scale_p
    assert np.abs(l1 - l0).max() < 1e-12 * scale_l
    # contacts and bonds really happened: kinetic energy was dissipated
    assert (gather_by_id(lmp, "v") ** 2).sum() < 0.9 * (v**2).sum()
    lmp.close()
