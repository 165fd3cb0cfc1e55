"""Dry contact model of pair_style floc (Biegert et al. 2017; Ray et al. 2015)."""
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
    """The fit against the scaled ODE xi'' = -xi^1.5 - 2 lambda xi' (time in t*): T_c within
    2.1e-4 and e within 1.3e-5 (0.97), 2.6e-4 (0.8), 1.2% (0.5; 0.4940), the accuracy
    documented in floc_forces.h."""
    lam, tstar_per_tc = ray_lambda(e)
    ev = lambda t, y: y[0]
    ev.terminal, ev.direction = True, -1
    sol = solve_ivp(lambda t, y: [y[1], -max(y[0], 0) ** 1.5 - 2 * lam * y[1]], [0, 20], [0, 1],
                    events=ev, rtol=1e-11, atol=1e-13, first_step=1e-6)
    expected = {0.97: (0.969999, 2e-6), 0.8: (0.79979, 2e-5), 0.5: (0.49396, 2e-5)}[e]
    assert -sol.y_events[0][0][1] == pytest.approx(expected[0], rel=expected[1])
    assert sol.t_events[0][0] * tstar_per_tc == pytest.approx(1.0, abs=2.5e-4)


@pytest.mark.parametrize("u", [1e-3, 1e-2])
@pytest.mark.parametrize("d, rho", [((D_P, D_P), (RHO_S, RHO_S)), ((D_P, 1.5 * D_P), (RHO_S, 1.2))],
                         ids=["equal", "unequal"])
def test_head_on_restitution_and_duration(u, d, rho):
    """Biegert et al.'s calibration where it keeps overlaps small (peak below the 1% bound
    of rigid contacts): restitution e_dry and contact time T_c. At 150 steps per contact
    velocity Verlet reproduces both to 1e-5 and 1e-4 (the fit itself: 1e-6 and 1.4e-5), so
    the tolerances 5e-5 and 3e-4 catch a 0.1% error in the damping or the stiffness."""
    tc, edry = 0.015, 0.97
    out = collide(u, d=d, rho=rho, tc=tc, edry=edry)
    vrel_after = out["v"][0, 0] - out["v"][1, 0]
    assert -vrel_after / u == pytest.approx(edry, rel=5e-5)
    assert out["duration"] == pytest.approx(tc, rel=3e-4)
    assert out["overlap_max"] < 0.01 * 0.5 * (d[0] + d[1])
    # head-on: no tangential motion or spin appears
    assert np.abs(out["omega"]).max() < 1e-12 * u / D_P


def hertz_impact_duration(overlap, u, e):
    """Duration of a Hertz + dashpot collision whose undamped peak overlap at impact speed u
    is ``overlap``: k = 5 m u^2 / (4 overlap^(5/2)) in t* = (m^2/(k^2 u))^(1/5), T = t* tau0 /
    sqrt(1 - A lambda - B lambda^2) (Johnson 1985, ch. 11; Ray et al. 2015)."""
    lam, tstar_per_tc = ray_lambda(e)
    return overlap / (1.25 ** 0.4 * u) / tstar_per_tc


def test_fast_impact_is_stiffened_to_bound_its_overlap():
    """At u = 0.1 the paper's calibration (T_c = 150 steps) would sink the spheres by 6.3% of
    D_p; rigid contacts raise k_n until the peak overlap is 1%: the collision is shorter than
    T_c by the Hertz impact relation, and still rebounds with e_dry (0.1% off at its 24
    steps per contact)."""
    u, tc = 0.1, 0.015
    paper = collide(u, tc=tc, overlap=0.0)
    assert paper["overlap_max"] / D_P == pytest.approx(0.063, abs=0.002)
    assert paper["duration"] == pytest.approx(tc, rel=3e-4)
    rigid = collide(u, tc=tc)
    assert rigid["overlap_max"] / D_P == pytest.approx(0.01, rel=0.02)
    assert rigid["duration"] == pytest.approx(hertz_impact_duration(0.01 * D_P, u, 0.97), rel=0.01)
    assert -(rigid["v"][0, 0] - rigid["v"][1, 0]) / u == pytest.approx(0.97, rel=2e-3)


def test_unresolvable_impact_is_softened_to_ten_steps():
    """An impact so fast that the overlap bound would need fewer than 10 steps (u = 2 at
    dt = 1e-4: 1.2 steps): the stiffness is lowered until the collision takes 10 steps (the
    overlap bound is then missed: 8.5% of D_p), and the pair style counts it."""
    u, tc, nsub = 2.0, 0.015, 150
    out = collide(u, tc=tc, nsub=nsub, max_steps=400)
    steps = out["duration"] / (tc / nsub)
    assert steps == pytest.approx(10.0, rel=0.05)
    assert -(out["v"][0, 0] - out["v"][1, 0]) / u == pytest.approx(0.97, rel=0.01)
    assert out["overlap_max"] > 0.05 * D_P
    assert out["capped"] == 1


def test_restitution_other_edry():
    """Ray et al.'s fit is exact to 1e-5 near e = 1 but drifts for inelastic contacts: the
    exact ODE of the fitted coefficients gives e = 0.5973 for a requested 0.6 (0.44% low;
    test_ray_fit_against_exact_hertz_dashpot_ode), and 150 steps per contact 0.5960."""
    out = collide(0.02, tc=0.006, edry=0.6, nsub=150)
    assert -(out["v"][0, 0] - out["v"][1, 0]) / 0.02 == pytest.approx(0.5973, rel=3e-3)
    assert out["duration"] == pytest.approx(0.006, rel=2e-3)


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


@pytest.mark.parametrize("overlap", [0.0, 0.01], ids=["paper", "rigid"])
def test_oblique_sticking_follows_tangential_oscillator(overlap):
    """Tiny tangential speed and a huge friction coefficient: the tangential spring-dashpot
    never slides and the post-collision surface velocity is that of the linear oscillator
    m_t s'' = -k_t s - d_t s' after the contact time (Biegert et al. eqs. 24-26), with the
    spring period tied to the collision's duration: T_c with the paper's calibration, the
    shorter Hertz impact duration when the overlap bound stiffens the contact."""
    tc, e, u = 0.015, 0.97, 0.05
    out = collide(u, u_t=1e-4, friction=1e4, tc=tc, edry=e, overlap=overlap)
    m = out["m"]
    m_eff = m[0] * m[1] / m.sum()
    nu = 0.22
    t_t = tc if overlap == 0.0 else hertz_impact_duration(overlap * D_P, u, e)
    assert t_t < tc or overlap == 0.0
    k_t = 2 * (1 - nu) / (2 - nu) * m_eff * np.pi**2 / t_t**2
    d_t = 2 * np.sqrt(m_eff * k_t) * (-np.log(e)) / np.sqrt(np.pi**2 + np.log(e) ** 2)
    m_t = m_eff * 2 / 7                       # translation + rotation of two solid spheres
    w0 = np.sqrt(k_t / m_t)
    z = d_t / (2 * np.sqrt(k_t * m_t))
    wd = w0 * np.sqrt(1 - z**2)
    T = out["duration"]
    expected = np.exp(-z * w0 * T) * (np.cos(wd * T) - z * w0 / wd * np.sin(wd * T))
    # the spring accumulates whole steps from the first overlap on: an error of order one
    # step over the contact (150 steps paper, 47 rigid; measured 0.006 and 0.030, converging
    # to the oscillator as the step is refined)
    tol = 0.02 if overlap == 0.0 else 0.04
    assert surface_tangential_velocity(out) / 1e-4 == pytest.approx(expected, abs=tol)
