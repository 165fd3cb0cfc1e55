"""Dry contact model of pair_style floc (SPEC.md section 4, Biegert et al. 2017)."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from floc_scenes import D_P, RHO_S, collide


def ray_lambda(e):
    """Ray et al. (2015) fit, written out independently of the C++ code."""
    A, B, C, alpha, tau0 = 0.716, 0.830, 0.744, 1.111, 3.218
    eta = np.log(e) ** 2
    lam = (-C * eta / 2 + np.sqrt(C**2 * eta**2 / 4 + alpha**2 * tau0**2 * eta)) / (alpha**2 * tau0**2)
    return lam, np.sqrt(1 - A * lam - B * lam**2) / tau0


@pytest.mark.parametrize("e", [0.97, 0.8, 0.5])
def test_ray_fit_against_exact_hertz_dashpot_ode(e):
    """The fit gives e and T_c of the scaled ODE xi'' = -xi^1.5 - 2 lambda xi' (time in t*)."""
    lam, tstar_per_tc = ray_lambda(e)
    ev = lambda t, y: y[0]
    ev.terminal, ev.direction = True, -1
    sol = solve_ivp(lambda t, y: [y[1], -max(y[0], 0) ** 1.5 - 2 * lam * y[1]], [0, 20], [0, 1],
                    events=ev, rtol=1e-11, atol=1e-13, first_step=1e-6)
    assert -sol.y_events[0][0][1] == pytest.approx(e, rel=0.02)
    assert sol.t_events[0][0] * tstar_per_tc == pytest.approx(1.0, rel=1e-4)


@pytest.mark.parametrize("u", [1e-3, 1e-2, 1e-1])
@pytest.mark.parametrize("d, rho", [((D_P, D_P), (RHO_S, RHO_S)), ((D_P, 1.5 * D_P), (RHO_S, 1.2))],
                         ids=["equal", "unequal"])
def test_head_on_restitution_and_duration(u, d, rho):
    """Restitution within 0.5% of edry and contact time within 3% of tc over three decades of
    impact speed (mu = 0, so Biegert's velocity floor does not apply)."""
    tc, edry = 0.015, 0.97
    out = collide(u, d=d, rho=rho, tc=tc, edry=edry)
    vrel_after = out["v"][0, 0] - out["v"][1, 0]
    assert -vrel_after / u == pytest.approx(edry, rel=5e-3)
    assert out["duration"] == pytest.approx(tc, rel=0.03)
    # head-on: no tangential motion or spin appears
    assert np.abs(out["omega"]).max() < 1e-12 * u / D_P


def test_restitution_other_edry():
    """Ray et al.'s fit is exact to 1e-5 near e = 1 but drifts for inelastic contacts: the
    exact scaled ODE gives e = 0.5960 for a requested 0.6 (checked with solve_ivp), so 1%."""
    out = collide(0.02, tc=0.006, edry=0.6, nsub=150)
    assert -(out["v"][0, 0] - out["v"][1, 0]) / 0.02 == pytest.approx(0.6, rel=1e-2)
    assert out["duration"] == pytest.approx(0.006, rel=0.03)


def surface_tangential_velocity(out):
    """y-component of the relative surface velocity at the contact point (1 minus 2)."""
    r = 0.5 * out["d"]
    v, w = out["v"], out["omega"]
    # contact point of 1 at +r1 x, of 2 at -r2 x: v + omega x r gives y: v_y + omega_z r_x
    return (v[0, 1] + w[0, 2] * r[0]) - (v[1, 1] - w[1, 2] * r[1])


def test_oblique_sliding_obeys_coulomb_cap():
    """Large tangential speed: the contact slides throughout, |F_t| = mu_c |F_n| at every
    contact step, and the spin follows from the tangential impulse (torque = R n x F_t)."""
    mu_c = 0.15
    # u_t/u_n = 2 > (7/2) mu_c (1 + e): Walton's criterion for sliding during the whole
    # contact; the normal turns by only u_t T_c / D = 0.02 rad, so y is the tangent direction
    u_n, u_t = 0.005, 0.01
    out = collide(u_n, u_t=u_t, friction=mu_c, tc=0.015)
    f, n = out["forces"], out["normals"]
    # decompose each contact-step force along the instantaneous normal
    fn_signed = np.einsum("ij,ij->i", f, n)
    fn = np.abs(fn_signed)
    ft = np.linalg.norm(f - fn_signed[:, None] * n, axis=1)
    inside = fn > 1e-3 * fn.max()
    np.testing.assert_allclose(ft[inside], mu_c * fn[inside], rtol=0.02)
    # the spin of sphere 1 is the time integral of the contact torque -R n x F_t
    m, r = out["m"], 0.5 * out["d"]
    f_t = f - fn_signed[:, None] * n
    torque_z = -r[0] * np.cross(n, f_t)[:, 2]
    inertia = 0.4 * m[0] * r[0] ** 2
    assert out["omega"][0, 2] * inertia == pytest.approx(torque_z.sum() * out["dt"], rel=0.01)
    # the tangential impulse is the Coulomb fraction of the normal one (Walton's sliding regime)
    assert ft.sum() == pytest.approx(mu_c * fn.sum(), rel=0.01)


def test_oblique_sticking_follows_tangential_oscillator():
    """Tiny tangential speed and a huge friction coefficient: the tangential spring-dashpot
    never slides and the post-collision surface velocity is that of the linear oscillator
    m_t s'' = -k_t s - d_t s' after the contact time (Biegert et al. eqs. 24-26)."""
    tc, e = 0.015, 0.97
    out = collide(0.05, u_t=1e-4, friction=1e4, tc=tc, edry=e)
    m = out["m"]
    m_eff = m[0] * m[1] / m.sum()
    nu = 0.22
    k_t = 2 * (1 - nu) / (2 - nu) * m_eff * np.pi**2 / tc**2
    d_t = 2 * np.sqrt(m_eff * k_t) * (-np.log(e)) / np.sqrt(np.pi**2 + np.log(e) ** 2)
    m_t = m_eff * 2 / 7                       # translation + rotation of two solid spheres
    w0 = np.sqrt(k_t / m_t)
    z = d_t / (2 * np.sqrt(k_t * m_t))
    wd = w0 * np.sqrt(1 - z**2)
    T = out["duration"]
    expected = np.exp(-z * w0 * T) * (np.cos(wd * T) - z * w0 / wd * np.sin(wd * T))
    assert surface_tangential_velocity(out) / 1e-4 == pytest.approx(expected, abs=0.02)
