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


@pytest.mark.parametrize("lubrication", ["stable", "explicit"])
def test_virial_is_the_sum_of_pair_forces_times_separations(lubrication):
    """The global virial (compute pressure ... virial, and the sum of compute stress/atom)
    equals sum over pairs of r_ab . F_ab: a contact pair (Hertz + cohesion-free), a cohesive
    pair at rest and an approaching lubricated pair, each far from the others, so the force
    on each pair's first atom is its pair force. The implicit lubrication's part is tallied
    by fix floc/resistance from the end-of-step velocities."""
    pair = FlocPairStyle(mu=1 / 5000, tc=0.015, co=1e-6, lubrication=lubrication)
    d = D_P
    x = [[0.2, 0.5, 0.5], [0.2 + 0.999 * d, 0.5, 0.5],               # contact
         [0.5, 0.2, 0.5], [0.5, 0.2 + d * 1.02, 0.5],                 # cohesion at rest
         [0.5, 0.7, 0.3], [0.5 + 0.6 * d * 1.01, 0.7 + 0.8 * d * 1.01, 0.3]]   # lubricated
    v = np.zeros((6, 3))
    v[4] = [0.002, 0.004, 0.001]
    lmp = new_lammps()
    build_spheres(lmp, x, d, RHO_S, pair, pair.tc / 150, v=v)
    lmp.commands_list(["compute pv all pressure NULL virial",
                       "compute sa all stress/atom NULL virial",
                       "thermo_style custom step c_pv", "run 0"])
    xs, f = gather_by_id(lmp, "x"), gather_by_id(lmp, "f")
    expected = sum(float(np.dot(xs[a] - xs[a + 1], f[a])) for a in (0, 2, 4))
    assert all(abs(np.dot(xs[a] - xs[a + 1], f[a])) > 0 for a in (0, 2, 4))
    volume = 1.0
    pressure = lmp.extract_compute("pv", 0, 0)                  # global scalar
    assert pressure * 3 * volume == pytest.approx(expected, rel=1e-9)
    stress = lmp.numpy.extract_compute("sa", 1, 2)[: lmp.extract_global("nlocal")]
    assert -stress[:, :3].sum() == pytest.approx(expected, rel=1e-9)   # stress/atom = -r.F
    np.testing.assert_allclose(f[0::2], -f[1::2], rtol=1e-12, atol=1e-25)
    lmp.close()
