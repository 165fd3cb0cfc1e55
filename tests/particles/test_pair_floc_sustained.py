"""Rigid wet spheres under sustained forces (docs/pair_floc.md): lubrication and drag that
drift at the right rate, and contacts that stay small under load.

References are independent of the implicit scheme: the same scenes integrated with the
explicit squeeze force at a resolved step (dt = 2e-5, where gamma dt/m_eff = 0.07 at the
roughness gap, i.e. stable and accurate), Stokes' terminal velocity, and Hertz's static
overlap. The particle step of the implicit runs is the paper's Flo9 one, dt_p = 0.003, where
gamma dt/m_eff reaches 10-19 and the explicit force is unstable.
"""
import math

import numpy as np
import pytest

from coupler.particles.floc_system import (FlocPairStyle, build_spheres, gather_by_id,
                                          resistance_diagnostics, sphere_mass)
from coupler.particles.lammps_instance import new_lammps
from floc_scenes import (CO, D_P, DT_P, DT_RESOLVED, MU, RHO_S, approach_under_cohesion,
                         chain, fcc_cluster, open_chain)

M_P = float(sphere_mass(D_P, RHO_S))


@pytest.fixture(scope="module")
def resolved_opening():
    return {n: open_chain(n, "explicit", DT_RESOLVED) for n in (2, 3, 5)}


@pytest.mark.parametrize("n", [2, 3, 5])
def test_pulled_chains_open_at_the_resolved_rate(n, resolved_opening):
    """A pair and straight chains of 3 and 5 spheres at gap 0.002 D_p, pulled apart by 1e-7:
    the implicit lubrication at dt_p = 0.003 opens them to 0.05 D_p within 5% of the resolved
    time (measured: +1.1 to +1.3%; the per-pair exponential scheme it replaced was 2.0x, 2.4x
    and 3.3x too fast). The Cox estimate of the pair, int gamma dzeta / F with a separation
    rate F/gamma_n: 6 pi mu R_eff^2 ln(0.05/0.002) / F = 0.485."""
    t = open_chain(n, "stable", DT_P)
    assert t == pytest.approx(resolved_opening[n], rel=0.05)


def test_cox_estimate_of_the_pair_opening(resolved_opening):
    """The resolved reference itself: two spheres pulled apart by +-F (relative force F on
    the reduced mass m/2) separate at d zeta/dt = F / gamma_n(zeta), gamma_n = 6 pi mu
    R_eff^2 / zeta (Cox 1967), so the gap goes from z0 to z1 in 6 pi mu R_eff^2 ln(z1/z0) / F
    = 0.485; inertia (the start from rest, m_eff/gamma ~ 0.002-0.05) adds 2%."""
    r_eff = D_P / 4
    t_cox = 6 * math.pi * MU * r_eff**2 * math.log(0.05 / 0.002) / 1e-7
    assert resolved_opening[2] == pytest.approx(t_cox, rel=0.03)


def test_pull_defined_after_the_first_run_is_still_seen(resolved_opening):
    """A fix added after pair floc created its resistance fix is moved behind by the next
    run's init: the lubrication still sees the pulling force."""
    t = open_chain(3, "stable", DT_P, late_pull=True)
    assert t == pytest.approx(resolved_opening[3], rel=0.05)


def test_chain_across_the_periodic_boundary(resolved_opening):
    """The same 3-chain straddling x = 0 = 1: its lubricated pairs join an atom and a ghost
    image, so the solve goes through the forward communication; same result."""
    t = open_chain(3, "stable", DT_P, start=(1.0 - 1.5 * D_P, 0.5, 0.5))
    assert t == pytest.approx(resolved_opening[3], rel=0.05)


def test_cohesive_approach_at_the_resolved_rate():
    """The cohesive force pulls the pair in from 0.02 to 0.003 D_p against the squeeze flow:
    the implicit step at dt_p = 0.003 takes the resolved time within 5% (the per-pair
    exponential scheme closed the gap too fast, by up to gamma dt/m_eff / (1 - e^-x))."""
    resolved = approach_under_cohesion("explicit", DT_RESOLVED)
    assert approach_under_cohesion("stable", DT_P) == pytest.approx(resolved, rel=0.05)


def pressed_overlaps(x, force=CO, steps=3000, dt=DT_P):
    """Spheres at ``x`` (Flo9, Co = 1.2e-7, lubrication and drag on) pressed towards the first
    one, which is held in place, by ``force`` each; returns the largest overlap (fraction of
    D_p) over the last third of the run and the final kinetic energy."""
    pair = FlocPairStyle(mu=MU, tc=150 * dt, co=CO, drag=True)
    lmp = new_lammps(["-screen", "none"])
    build_spheres(lmp, x, D_P, RHO_S, pair, dt, skin=0.5 * D_P)
    c = x[0]
    lmp.commands_list([
        f"variable rx atom x-{c[0]:.17g}", f"variable ry atom y-{c[1]:.17g}",
        f"variable rz atom z-{c[2]:.17g}",
        "variable r atom sqrt(v_rx^2+v_ry^2+v_rz^2)+1e-300",
        f"variable fx atom -{force:.17g}*v_rx/v_r", f"variable fy atom -{force:.17g}*v_ry/v_r",
        f"variable fz atom -{force:.17g}*v_rz/v_r",
        "group shell id > 1", "unfix integrate", "fix integrate shell nve/sphere",
        "fix press shell addforce v_fx v_fy v_fz",
        "run 0"])
    worst = 0.0
    for k in range(30):
        lmp.command(f"run {steps // 30} pre no post no")
        if k >= 20:
            xs = gather_by_id(lmp, "x")
            d = np.linalg.norm(xs[:, None, :] - xs[None, :, :], axis=2)
            np.fill_diagonal(d, np.inf)
            worst = max(worst, (D_P - d.min()) / D_P)
    ke = 0.5 * M_P * (gather_by_id(lmp, "v") ** 2).sum()
    lmp.close()
    return worst, ke


def test_pressed_doublet_stays_rigid():
    """A sphere pressed onto a fixed one by F = Co: Hertz's static overlap (F/k_n)^(2/3) with
    the stiffness floor k_n >= F_ref / (0.01 D_p)^1.5 (F_ref = Co) is 1% of D_p: below 2%.
    With the paper's calibration alone (k_n ~ 1e-4) the same load sinks it by ~0.7 D_p."""
    worst, _ = pressed_overlaps(chain(2, 0.0005))
    assert 0.0 < worst <= 0.02
    assert worst == pytest.approx(0.01, rel=0.1)


def test_pressed_fcc_cluster_stays_rigid():
    """The 12 neighbours of a fixed sphere pressed onto it by F = Co each (their mutual
    contacts close as the shell shrinks): every overlap stays below 2% of D_p, and the
    cluster comes to rest (no energy source in the stiff contacts, the implicit resistance or
    the drag)."""
    worst, ke = pressed_overlaps(fcc_cluster(0.0005))
    assert worst <= 0.02
    assert ke < 1e-14                         # rest: speeds below ~1e-4 (G D_p ~ 5e-3)


def test_stokes_drag_terminal_velocity_under_a_sustained_force():
    """`drag yes` integrates m dv/dt = -3 pi mu D v + F exactly: terminal velocity
    F / (3 pi mu D) to round-off at dt_p/tau_p = 1/16 (Flo9); the free relaxation factor per
    step is exp(-dt_p/tau_p). The exponential coefficient m (1 - e^-h)/dt applied alone
    drifts too fast by h / (1 - e^-h) = 3% here."""
    force = 1e-8
    gamma = 3 * math.pi * MU * D_P
    tau = M_P / gamma
    pair = FlocPairStyle(mu=MU, tc=150 * DT_P, drag=True)
    lmp = new_lammps(["-screen", "none"])
    build_spheres(lmp, [[0.3, 0.5, 0.5], [0.7, 0.5, 0.5]], D_P, RHO_S, pair, DT_P,
                  v=[[0.0, 0.0, 0.0], [1e-3, 0.0, 0.0]], skin=0.5 * D_P)
    lmp.commands_list(["group one id 1", f"fix push one addforce {force:.17g} 0 0", "run 0"])
    v_free = []
    for _ in range(3):
        lmp.command("run 1 pre no post no")
        v_free.append(gather_by_id(lmp, "v")[1, 0])
    lmp.command(f"run {int(40 * tau / DT_P)} pre no post no")
    v = gather_by_id(lmp, "v")
    lmp.close()
    assert v[0, 0] == pytest.approx(force / gamma, rel=1e-10)
    assert v_free[2] / v_free[1] == pytest.approx(math.exp(-DT_P / tau), rel=1e-12)


def test_contact_storage_grows_past_any_fixed_limit():
    """A sphere of diameter 5 D_p touched by 40 spheres of D_p (more than any fixed table of
    partners): every contact is calibrated and pushes its small sphere radially out. The big
    sphere has the last atom ID, so its table grows while the contact of a small one is being
    created (both copies of the new contact must survive the reallocation)."""
    big, small = 5 * D_P, D_P
    k = np.arange(40) + 0.5
    polar, azim = np.arccos(1 - 2 * k / 40), np.pi * (1 + 5**0.5) * k
    dirs = np.stack([np.sin(polar) * np.cos(azim), np.sin(polar) * np.sin(azim), np.cos(polar)], 1)
    centre = np.array([0.5, 0.5, 0.5])
    x = np.vstack([centre + (0.5 * (big + small) - 1e-3 * small) * dirs, centre])
    d = np.array([small] * 40 + [big])
    pair = FlocPairStyle(mu=0.0, tc=0.015)
    lmp = new_lammps(["-screen", "none"])
    build_spheres(lmp, x, d, RHO_S, pair, 1e-4, skin=0.5 * small)
    lmp.command("run 1")
    f = gather_by_id(lmp, "f")
    collisions = resistance_diagnostics(lmp)["collisions"]
    lmp.close()
    radial = np.einsum("ij,ij->i", f[:40], dirs)
    assert np.all(radial > 0.9 * np.linalg.norm(f[:40], axis=1))
    np.testing.assert_allclose(radial, radial.mean(), rtol=1e-6)     # all alike
    assert collisions == 40


def resistance_matrix(x, d, mu, zmin=0.0015, hlub=0.1):
    """Gamma of equal spheres at centres x (open box): sum over pairs in the lubrication
    range of B_p^T G_p B_p (6 unknowns per sphere, velocity and angular velocity), written out
    from the force laws of docs/pair_floc.md: B_p q = v_a - v_b - (l_a w_a + l_b w_b) x n,
    G_p = gamma_n n n^T + gamma_t (1 - n n^T)."""
    n_at = len(x)
    a = 0.5 * d
    gam = np.zeros((6 * n_at, 6 * n_at))
    for i in range(n_at):
        for j in range(i + 1, n_at):
            r = x[i] - x[j]
            dist = np.linalg.norm(r)
            zeta = dist - d
            if not 0 < zeta <= hlub * d:
                continue
            n = r / dist
            gap = max(zeta, zmin * d)
            g_n = 6 * np.pi * mu * (a / 2) ** 2 / gap
            g_t = 6 * np.pi * mu * a * (1 / 6) * np.log(d / (2 * gap))
            skew = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
            b = np.zeros((3, 6 * n_at))
            b[:, 6 * i:6 * i + 3] = np.eye(3)
            b[:, 6 * i + 3:6 * i + 6] = 0.5 * dist * skew       # -(l w) x n = l [n]x w
            b[:, 6 * j:6 * j + 3] = -np.eye(3)
            b[:, 6 * j + 3:6 * j + 6] = 0.5 * dist * skew
            gp = g_n * np.outer(n, n) + g_t * (np.eye(3) - np.outer(n, n))
            gam += b.T @ gp @ b
    return gam


def test_implicit_solve_of_a_compact_cluster_equals_the_dense_solve():
    """A sphere with its 12 fcc neighbours moved out radially to centre gaps between 0.2
    zeta_min and 0.03 D_p (36 lubricated pairs, normal and tangential lubrication, rotation)
    with random velocities and spins, at Flo9's dt_p: the resistance forces and torques pair
    floc applies equal -Gamma v', v' from a dense solve of (M/dt + Gamma) v' = M v/dt (no
    other force), to the solver's tolerance (set to 1e-12 here)."""
    rng = np.random.default_rng(4)
    x = fcc_cluster(0.0)
    out = x[1:] - x[0]
    x[1:] += rng.uniform(0.0003, 0.03, size=(12, 1)) * D_P * out / np.linalg.norm(out, axis=1,
                                                                                   keepdims=True)
    v = 1e-3 * rng.standard_normal((13, 3))
    w = 1e-3 / D_P * rng.standard_normal((13, 3))
    pair = FlocPairStyle(mu=MU, tc=150 * DT_P, tolerance=1e-12)
    lmp = new_lammps(["-screen", "none"])
    build_spheres(lmp, x, D_P, RHO_S, pair, DT_P, v=v, omega=w, skin=0.5 * D_P)
    lmp.command("run 0")
    f, tq = gather_by_id(lmp, "f"), gather_by_id(lmp, "torque")
    pairs = resistance_diagnostics(lmp)["lubricated_pairs"]
    lmp.close()
    gam = resistance_matrix(x, D_P, MU)
    inertia = 0.4 * M_P * (D_P / 2) ** 2
    mass = np.tile([M_P] * 3 + [inertia] * 3, 13) / DT_P
    q = np.hstack([v, w]).ravel()
    q_new = np.linalg.solve(np.diag(mass) + gam, mass * q)
    expected = -(gam @ q_new).reshape(13, 6)
    assert pairs == 36
    scale = np.abs(expected).max()
    np.testing.assert_allclose(f, expected[:, :3], rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(tq, expected[:, 3:], rtol=0, atol=1e-9 * scale * D_P)


def test_paper_calibration_at_production_settings_uses_the_velocity_floor():
    """The paper's calibration alone (overlap off) at Flo9's settings (mu = 2e-4, T_c = 150
    dt_p = 0.45): a slow contact is calibrated at Biegert et al.'s floor u_crit = 9 St_crit
    mu / (rho_p D_p) = 0.42 (their eq. 23), k_n = m_eff / sqrt(u_crit t*^5) ~ 8e-5, so a
    sustained load F sinks it by Hertz's (F/k_n)^(2/3): here F = 6.4e-10 gives 5% of D_p
    (F = Co would give 1.6 D_p). Measured within 2%."""
    from coupler.particles.contact_model import ray_fit

    lam, tstar_per_tc = ray_fit(0.97)
    m_eff = M_P / 2
    u_crit = 9 * 5.0 * MU / (RHO_S * D_P)
    assert u_crit == pytest.approx(0.4245, rel=1e-3)
    k_n = m_eff / math.sqrt(u_crit * (tstar_per_tc * 150 * DT_P) ** 5)
    force = 6.4e-10
    expected = (force / k_n) ** (2 / 3) / D_P
    pair = FlocPairStyle(mu=MU, tc=150 * DT_P, overlap=0.0, drag=True)
    lmp = new_lammps(["-screen", "none"])
    build_spheres(lmp, chain(2, 0.0005), D_P, RHO_S, pair, DT_P, skin=0.5 * D_P)
    lmp.commands_list(["group two id 2", "unfix integrate", "fix integrate two nve/sphere",
                       f"fix press two addforce {-force:.17g} 0 0", "run 20000"])
    xs = gather_by_id(lmp, "x")
    lmp.close()
    overlap = (D_P - (xs[1, 0] - xs[0, 0])) / D_P
    assert expected == pytest.approx(0.05, rel=0.05)
    assert overlap == pytest.approx(expected, rel=0.02)
