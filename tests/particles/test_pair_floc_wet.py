"""Cohesion and lubrication of pair_style floc (paper eq. cohesive force; Cox 1974 lubrication)."""
import numpy as np
import pytest

from coupler.particles.floc_system import FlocPairStyle, build_spheres, gather_by_id, sphere_mass
from coupler.particles.lammps_instance import new_lammps
from floc_scenes import D_P, RHO_S, collide, fcc_cluster

MU = 1 / 5000          # Flo9: Re = 5000
DT_P = 0.003           # Flo9 particle time step (fluid dt / 15 substeps)


def pair_force(gap, rel_v=(0.0, 0.0, 0.0), d=(D_P, D_P), dt=1e-4, **pair_kw):
    """Force on sphere 1 (at the origin side) and torques, for sphere 2 at surface gap ``gap``
    along +x and relative velocity ``rel_v`` (of 1 with respect to 2)."""
    pair_kw.setdefault("tc", 0.015)
    pair = FlocPairStyle(**pair_kw)
    x = [[0.3, 0.5, 0.5], [0.3 + 0.5 * (d[0] + d[1]) + gap, 0.5, 0.5]]
    v = [list(rel_v), [0.0, 0.0, 0.0]]
    lmp = new_lammps()
    build_spheres(lmp, x, np.array(d), RHO_S, pair, dt, v=v, skin=0.5 * max(d))
    lmp.command("run 0")
    f, tq = gather_by_id(lmp, "f"), gather_by_id(lmp, "torque")
    lmp.close()
    return f, tq


@pytest.mark.parametrize("frac", [0.0005, 0.0014, 0.0016, 0.003, 0.0125, 0.025, 0.0375, 0.05, 0.06])
def test_cohesion_profile(frac):
    """F_coh = 4 Co (h zeta - zeta^2)/h^2 towards the partner for zmin < zeta <= hco, else 0."""
    co, h, zmin = 1e-6, 0.05 * D_P, 0.0015 * D_P
    zeta = frac * D_P
    f, _ = pair_force(zeta, mu=0.0, co=co)
    expected = 4 * co * (h * zeta - zeta**2) / h**2 if zmin < zeta <= h else 0.0
    # the gap r - (R1 + R2) is computed by cancellation: relative error ~ 1e-16 r / zeta
    assert f[0, 0] == pytest.approx(expected, rel=1e-9, abs=1e-20)      # +x: towards sphere 2
    np.testing.assert_array_equal(f[0], -f[1])
    if frac == 0.025:
        assert f[0, 0] == pytest.approx(co, rel=1e-9)                   # maximum Co at hco/2


@pytest.mark.parametrize("d", [(D_P, D_P), (D_P, 2 * D_P)], ids=["equal", "ratio2"])
@pytest.mark.parametrize("frac", [0.001, 0.01, 0.05, 0.09])
def test_lubrication_matches_resistance_asymptotics(d, frac):
    """Explicit lubrication equals Cox / Jeffrey & Onishi leading terms: squeeze
    6 pi mu R_eff^2 g_n / gap and shear 6 pi mu a1 g2(beta) ln(1/xi) g_t, gap >= zmin."""
    a1, a2 = 0.5 * d[0], 0.5 * d[1]
    zeta = frac * (a1 + a2)
    gap = max(zeta, 0.0015 * (a1 + a2))
    u_n, u_t = -0.01, 0.004                       # approaching, sliding along y
    f, tq = pair_force(zeta, rel_v=(-u_n, u_t, 0.0), d=d, mu=MU, lubrication="explicit")
    # sphere 1 is on the -x side: its approach velocity is +x, so g_n = -(+u) along n = -x
    r_eff = a1 * a2 / (a1 + a2)
    squeeze = 6 * np.pi * MU * r_eff**2 / gap
    beta = a2 / a1
    g2 = 4 * beta * (2 + beta + 2 * beta**2) / (15 * (1 + beta) ** 3)
    shear = 6 * np.pi * MU * a1 * g2 * np.log((a1 + a2) / (2 * gap))
    assert f[0, 0] == pytest.approx(-squeeze * (-u_n), rel=1e-10)
    assert f[0, 1] == pytest.approx(-shear * u_t, rel=1e-10)
    np.testing.assert_allclose(f[0], -f[1], rtol=1e-14)
    # the tangential force acts at the gap point: torques -l n x F_t with l1 + l2 = r
    r = a1 + a2 + zeta
    l1, l2 = a1 * r / (a1 + a2), a2 * r / (a1 + a2)
    n = np.array([-1.0, 0.0, 0.0])
    assert tq[0] == pytest.approx(-l1 * np.cross(n, [0, f[0, 1], 0]), rel=1e-10)
    assert tq[1] == pytest.approx(-l2 * np.cross(n, [0, f[0, 1], 0]), rel=1e-10)


def test_lubrication_range_and_contact_switch():
    v = (0.01, 0.0, 0.0)
    assert pair_force(0.101 * D_P, rel_v=v, mu=MU, lubrication="explicit")[0][0, 0] == 0.0
    assert pair_force(-0.0001 * D_P, rel_v=(0, 0, 0), mu=MU, lubrication="explicit",
                      co=0.0)[0][0, 0] < 0.0      # in contact: only the Hertz repulsion
    # below the roughness zmin the squeeze resistance is held at its zmin value
    f1 = pair_force(0.0005 * D_P, rel_v=v, mu=MU, lubrication="explicit")[0][0, 0]
    f2 = pair_force(0.0015 * D_P, rel_v=v, mu=MU, lubrication="explicit")[0][0, 0]
    assert f1 == pytest.approx(f2, rel=1e-12)


def test_stable_lubrication_is_backward_euler_for_an_isolated_pair():
    """Stable mode takes the squeeze force at the end of the step, (m/dt + gamma) g' = m g/dt:
    F = -gamma g / (1 + gamma dt/m), equal to the explicit force when gamma dt/m << 1 and
    bounded by removing g in one step when it is large (Flo9's dt_p: gamma dt/m = 5.9)."""
    v = (0.01, 0.0, 0.0)
    m_eff = sphere_mass(D_P, RHO_S) / 2
    for dt in (1e-6, DT_P):
        f_exp = pair_force(0.002 * D_P, rel_v=v, mu=MU, dt=dt, lubrication="explicit")[0][0, 0]
        f_stb = pair_force(0.002 * D_P, rel_v=v, mu=MU, dt=dt, lubrication="stable")[0][0, 0]
        gamma = -f_exp / 0.01
        x = gamma * dt / m_eff
        assert f_stb == pytest.approx(f_exp / (1 + x), rel=1e-3)     # the solver's tolerance
    assert x > 5                 # the paper's regime: explicit is unstable


def pull_off(force_over_co, steps=6000):
    co = 1e-6
    pair = FlocPairStyle(mu=MU, tc=150 * 1e-4, co=co)
    x = [[0.3, 0.5, 0.5], [0.3 + D_P * (1 + 0.025), 0.5, 0.5]]
    lmp = new_lammps()
    build_spheres(lmp, x, D_P, RHO_S, pair, 1e-4, skin=0.5 * D_P)
    f = force_over_co * co
    lmp.commands_list(["group one id 1", "group two id 2",
                       f"fix pull1 one addforce {-f:.17g} 0 0", f"fix pull2 two addforce {f:.17g} 0 0",
                       f"run {steps}"])
    xs = gather_by_id(lmp, "x")
    lmp.close()
    return (xs[1, 0] - xs[0, 0] - D_P) / D_P


def test_pull_off_threshold_is_co():
    """Two particles at rest at gap hco/2 pulled apart by opposite forces F: bound for
    F = 0.9 Co (settling where the cohesive force balances F), free for F = 1.1 Co."""
    assert pull_off(0.9) < 0.025                    # still a floc (gap < hco/2)
    assert pull_off(1.1) > 0.05                     # beyond the cohesion range


def two_particle_energy_history(lubrication, steps=400, co=0.0, u=0.01, gap=0.003):
    """Flo9 particles approaching at relative speed u from surface gap ``gap`` (fraction of
    D_p; 0.003 = 2 zmin); returns the total energy (kinetic + rotational + pair potential)
    at every step."""
    pair = FlocPairStyle(mu=MU, tc=150 * DT_P, co=co, lubrication=lubrication)
    x = [[0.3, 0.5, 0.5], [0.3 + D_P * (1 + gap), 0.5, 0.5]]
    v = [[u / 2, 0, 0], [-u / 2, 0, 0]]
    lmp = new_lammps()
    build_spheres(lmp, x, D_P, RHO_S, pair, DT_P, v=v, skin=0.5 * D_P)
    lmp.commands_list(["compute rot all erotate/sphere", "thermo_style custom step ke c_rot pe",
                       "run 0"])
    energy = []
    with np.errstate(all="ignore"):
        for _ in range(steps):
            lmp.command("run 1 pre no post no")
            energy.append(lmp.get_thermo("ke") + lmp.get_thermo("c_rot") + lmp.get_thermo("pe"))
    lmp.close()
    return np.array(energy)


def test_explicit_lubrication_blows_up_where_stable_holds():
    """gamma_lub dt_p / m_eff = 10 at zmin (Flo9): the explicit squeeze force reverses and
    amplifies the relative velocity; the stable scheme only removes energy."""
    explicit = two_particle_energy_history("explicit")
    assert not np.all(np.isfinite(explicit)) or explicit.max() > 10 * explicit[0]
    stable = two_particle_energy_history("stable")
    assert np.all(np.isfinite(stable))
    assert np.all(np.diff(stable) <= 1e-12 * stable[0])


def test_stable_lubrication_with_cohesion_never_gains_energy():
    e = two_particle_energy_history("stable", co=1.2e-7, u=0.01, gap=0.04, steps=2000)
    assert np.all(np.isfinite(e))
    assert np.all(np.diff(e) <= 1e-9 * abs(e[0]))


def run_cluster(lubrication, steps, seed=0):
    pair = FlocPairStyle(mu=MU, tc=150 * DT_P, co=1.2e-7, lubrication=lubrication)
    rng = np.random.default_rng(seed)
    x = fcc_cluster(0.01)
    v = 0.005 * rng.standard_normal(x.shape)
    lmp = new_lammps()
    build_spheres(lmp, x, D_P, RHO_S, pair, DT_P, v=v, skin=0.5 * D_P)
    lmp.commands_list(["thermo_style custom step ke", "thermo_modify norm no", "run 0"])
    speeds = []
    with np.errstate(all="ignore"):
        for _ in range(steps // 1000):
            try:
                lmp.command("run 1000 pre no post no")
            except Exception:           # LAMMPS stops on lost atoms once the cluster explodes
                speeds.append(np.inf)
                break
            speeds.append(np.abs(gather_by_id(lmp, "v")).max())
    lmp.close()
    return np.array(speeds), np.abs(v).max()


def test_dense_cohesive_cluster_stable_for_1e5_steps():
    """A centre with 12 close lubricated neighbours: a per-pair exact decay alone would
    over-correct where the pairs share atoms; the implicit solve over the whole network
    keeps 1e5 Flo9 steps finite and the speeds below their initial value (no energy
    source)."""
    speeds, v0 = run_cluster("stable", 100_000)
    assert np.all(np.isfinite(speeds))
    assert speeds.max() <= v0


def test_dense_cluster_explicit_lubrication_fails():
    speeds, v0 = run_cluster("explicit", 10_000)
    # explicit: the lubrication becomes an energy source (speeds grow tenfold or diverge)
    assert not np.all(np.isfinite(speeds)) or speeds.max() > 5 * v0


def wet_restitution(stokes, u=0.05, tc=0.015):
    """e_wet / e_dry of a head-on collision at collision Stokes number St = rho D u/(9 mu),
    the spheres starting beyond the lubrication range."""
    mu = RHO_S * D_P * u / (9 * stokes)
    out = collide(u, tc=tc, mu=mu, gap0=0.11 * D_P, until_gap=0.11 * D_P, max_steps=30_000)
    return -(out["v"][0, 0] - out["v"][1, 0]) / u / 0.97


@pytest.mark.parametrize("stokes", [20.0, 50.0, 100.0, 1000.0])
def test_wet_restitution_matches_the_lubrication_impulse(stokes):
    """Above the rebound threshold the squeeze force removes, on the way in and again on the
    way out, the impulse int gamma_n dzeta = 6 pi mu R_eff^2 (1 + ln(h_lub/zeta_min)) (Cox's
    1/zeta law down to zeta_min, held there to contact), and the dry contact keeps e_dry in
    between: e_wet/e_dry = 1 - (1 + 1/e_dry)(1 + ln(h_lub/zeta_min)) / (2 St), St = rho D u /
    (9 mu). The runs follow it within 0.4% (the step's discretisation of the squeeze
    impulse, largest at St = 20 where the contact speed is smallest); a factor 2 in the
    squeeze coefficient would move it by 5.6% (St = 100) to 36% (St = 20)."""
    predicted = 1 - (1 + 1 / 0.97) * (1 + np.log(0.1 / 0.0015)) / (2 * stokes)
    assert wet_restitution(stokes) == pytest.approx(predicted, rel=5e-3)


def test_wet_restitution_increases_with_stokes_number():
    """e_wet/e_dry rises monotonically with St, approaches 1 for large St and vanishes (no
    rebound) at small St, the behaviour measured by Joseph et al. (2001) and Gondret et al.
    (2002) that lubrication models reproduce."""
    st = [2.0, 20.0, 100.0, 1000.0, 1e4]
    e = np.array([wet_restitution(s) for s in st])
    assert e[0] <= 1e-3                               # no rebound
    assert np.all(np.diff(e) > 0)
    assert e[-1] > 0.95


def test_single_serves_compute_pair_local():
    """compute pair/local calls single(): force and energy of a cohesive pair at rest."""
    co, h = 1e-6, 0.05 * D_P
    pair = FlocPairStyle(mu=MU, tc=0.015, co=co)
    x = [[0.3, 0.5, 0.5], [0.3 + D_P + h / 2, 0.5, 0.5]]
    lmp = new_lammps()
    build_spheres(lmp, x, D_P, RHO_S, pair, 1e-4, skin=0.5 * D_P)
    lmp.commands_list(["compute pl all pair/local dist eng force", "run 0"])
    row = lmp.numpy.extract_compute("pl", 2, 2)[0]       # local array: dist, eng, force
    assert row[0] == pytest.approx(D_P + h / 2, rel=1e-12)
    assert row[2] == pytest.approx(-co, rel=1e-9)           # attractive: negative
    # energy: -int_{h/2}^{h} 4 Co (h z - z^2)/h^2 dz = -Co h / 3
    expected = -co * h / 3
    assert row[1] == pytest.approx(expected, rel=1e-9)
    lmp.close()
