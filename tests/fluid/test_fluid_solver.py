"""Correctness of the spectral solver: invariants, analytic solutions, budgets."""
import math

import numpy as np
import pytest
from mpi4py import MPI

from coupler.fluid import FluidBlowUp, TurbulenceSolver, spectra, statistics

COMM = MPI.COMM_SELF


def solver(n=16, re=2000.0, d_s=5.5e4, **kw):
    kw.setdefault("init", "random")
    kw.setdefault("init_urms", 0.05)
    return TurbulenceSolver(n, re, d_s, comm=COMM, **kw)


def test_divergence_free_to_round_off():
    s = solver()
    for _ in range(10):
        s.step()
    wn, uh = s.wn, s.u_hat
    div = wn.kx * uh[0] + wn.ky * uh[1] + wn.kz * uh[2]
    scale = np.sqrt(wn.k2) * np.sqrt((np.abs(uh) ** 2).sum(axis=0))
    assert np.max(np.abs(div)) <= 1e-13 * np.max(scale)


def test_forcing_only_in_forced_band_solenoidal_and_real():
    s = solver(n=16)
    f = np.zeros_like(s.u_hat)
    f[(slice(None),) + s.forcing.index] = s._f_local
    wn = s.wn
    nmag2 = np.broadcast_to(wn.nx ** 2 + wn.ny ** 2 + wn.nz ** 2, wn.k2.shape)
    band = (nmag2 > 0) & (nmag2 <= 2.3 ** 2)
    nonzero = np.any(f != 0, axis=0)
    assert np.all(band[nonzero]) and np.all(nonzero[band])
    # 28 half-space modes: 28 - 4 with nz = 0 stored once more as -n (conjugate)
    n_zero_plane = int(np.sum(s.forcing.modes[:, 2] == 0))
    assert nonzero.sum() == len(s.forcing.modes) + n_zero_plane
    assert np.max(np.abs(wn.kx * f[0] + wn.ky * f[1] + wn.kz * f[2])) < 1e-12 * np.abs(f).max()
    # the stored kz = 0 plane is Hermitian, so F_tur(x) is real: f(-n) = conj f(n)
    plane = f[..., 0]
    mirrored = np.roll(plane[:, ::-1, ::-1], 1, axis=(1, 2))
    assert np.allclose(plane, np.conj(mirrored), rtol=0, atol=1e-15)


def test_forcing_variance_matches_convention():
    s = solver(n=16, re=5000.0, d_s=5e4)
    acc, m = 0.0, 0
    for i in range(4000):
        s.forcing.advance(0.05)
        if i >= 100:
            acc += np.mean(np.abs(s.forcing.b) ** 2)
            m += 1
    # <|b_j|^2> = 2 sigma^2, sigma^2 = D_s / Re^3 (T_L = 1, docs/fluid.md); 3900 correlated
    # samples of 84 processes: the mean is good to a few percent
    assert acc / m == pytest.approx(2.0 * 5e4 / 5000.0 ** 3, rel=0.05)


@pytest.mark.parametrize("t_l", [0.5, 2.0])
def test_forcing_variance_and_correlation_time_scale_with_t_l(t_l):
    """The paper's D_s = sigma^2 T_L L0^4 / nu^3 fixes sigma^2 = D_s / (T_L Re^3): at T_L =
    0.5 and 2 the stationary <|b_j|^2> is 2 sigma^2 (4x apart), and the OU amplitudes
    decorrelate as exp(-tau/T_L) (measured at lags T_L/2 and T_L: exp(-1/2), exp(-1)). 84
    processes over 400 correlation times: the estimates hold to a few percent."""
    s = solver(n=16, re=5000.0, d_s=5e4, t_l=t_l)
    dt = 0.05 * t_l
    lag_half, lag_one = 10, 20                                  # T_L/2 and T_L in steps
    series = []
    for _ in range(8000):
        s.forcing.advance(dt)
        series.append(s.forcing.b.copy())
    b = np.array(series[200:])                                  # (T, modes, 3)
    var = np.mean(np.abs(b) ** 2)
    assert var == pytest.approx(2.0 * 5e4 / (t_l * 5000.0 ** 3), rel=0.05)
    for lag, expected in ((lag_half, math.exp(-0.5)), (lag_one, math.exp(-1.0))):
        corr = np.mean(np.real(b[lag:] * np.conj(b[:-lag]))) / var
        assert corr == pytest.approx(expected, abs=0.03)


def taylor_green(s, amplitude):
    i0, i1 = s.x_slab
    x = np.arange(i0, i1)[:, None, None] / s.n
    y = np.arange(s.n)[None, :, None] / s.n
    z = np.arange(s.n)[None, None, :] / s.n
    c = 2 * np.pi
    u = np.zeros((3, i1 - i0, s.n, s.n))
    u[0] = amplitude * np.sin(c * x) * np.cos(c * y) * np.cos(c * z)
    u[1] = -amplitude * np.cos(c * x) * np.sin(c * y) * np.cos(c * z)
    return u


def test_taylor_green_low_re_decays_as_analytic():
    # Low Re: nu = 1, amplitude A = 0.01. The viscous decay exp(-3 nu (2 pi)^2 t) of the
    # Taylor-Green mode is integrated exactly by the integrating factor; the nonlinear
    # term feeds other modes at first order (bounded by A |k| t relative, Picard) and the
    # Taylor-Green mode itself only at second order, (A |k| t)^2 ~ 5e-6.
    s = TurbulenceSolver(16, 1.0, 0.0, comm=COMM, dt_max=0.002)
    a0 = 0.01
    u0 = taylor_green(s, a0)
    s.set_velocity(u0)
    while s.time < 0.02 - 1e-12:
        s.step(max_dt=0.02 - s.time)
    assert s.time == pytest.approx(0.02, rel=1e-14)
    u = s.velocity()
    amp = np.sum(u * u0) / np.sum(u0 * u0)
    decay = math.exp(-3.0 * (2 * np.pi) ** 2 * s.time)
    first_order = a0 * 2 * np.pi * math.sqrt(3.0) * s.time
    assert abs(amp / decay - 1.0) < first_order ** 2
    rest = np.max(np.abs(u - amp * u0)) / (a0 * decay)
    assert 0 < rest < first_order


def test_inviscid_taylor_green_conserves_energy():
    # Re = 1e9: the dealiased rotational nonlinear term conserves energy exactly; what is
    # left is the RK3 error, O((CFL)^4) per step, ~1e-7 over this run at CFL 0.5.
    s = TurbulenceSolver(32, 1e9, 0.0, comm=COMM)
    s.set_velocity(taylor_green(s, 1.0))
    k0 = statistics(s)["k"]
    assert k0 == pytest.approx(1.0 / 8.0, rel=1e-12)  # <u^2 + v^2>/2 of Taylor-Green
    while s.time < 0.5:
        s.step()
    st = statistics(s)
    assert abs(st["k"] / k0 - 1.0) < 1e-5
    # vortex stretching: the enstrophy (epsilon / nu) grows from its initial
    # 3 (2 pi)^2 2 k0 (2.6x by t = 0.5 here); a broken nonlinear term leaves it constant
    assert st["epsilon"] / s.nu > 2.0 * 3 * (2 * np.pi) ** 2 * 2 * k0


def test_energy_budget_closes():
    # dk/dt = P - epsilon (paper eq. fluid momentum conservation dotted with u). The
    # force is constant over a step, so integrate P(t) = <u(t).F_n> and epsilon over each
    # step with the trapezoidal rule; with dt = 2e-3 its error is ~1e-5 of the terms.
    s = solver(n=16, re=500.0, d_s=5.5e4, dt_fixed=2e-3, init_urms=0.1)
    st = statistics(s)
    k_start, integral, eps_int = st["k"], 0.0, 0.0
    for _ in range(150):
        f_old = s._f_local.copy()
        p0, e0 = st["power"], st["epsilon"]
        dt = s.step()
        st = statistics(s)
        p1 = s.comm.allreduce(s.forcing.local_power(s.u_hat, f_old))
        integral += 0.5 * dt * ((p0 - e0) + (p1 - st["epsilon"]))
        eps_int += 0.5 * dt * (e0 + st["epsilon"])
    assert abs((st["k"] - k_start) - integral) < 1e-3 * eps_int


def test_statistics_consistent_with_spectra_and_definitions():
    s = solver(n=16)
    for _ in range(5):
        s.step()
    st, sp = statistics(s), spectra(s)
    dk = 2 * np.pi
    assert np.sum(sp["E"]) * dk == pytest.approx(st["k"], rel=1e-12)
    assert (np.sum(sp["E11"]) + np.sum(sp["E22"]) + np.sum(sp["E33"])) * dk / 2 == \
        pytest.approx(st["k"], rel=1e-12)
    eps_shell = 2 * s.nu * np.sum(sp["k_shell"] ** 2 * sp["E"]) * dk  # shell-centre k: approximate
    assert eps_shell == pytest.approx(st["epsilon"], rel=0.2)
    u = s.velocity()
    assert st["k"] == pytest.approx(0.5 * np.mean(np.sum(u ** 2, axis=0)), rel=1e-12)
    assert st["mean_abs_u"] == pytest.approx(np.mean(np.abs(u[0])), rel=1e-12)
    assert st["eta"] == pytest.approx((s.re ** 3 * st["epsilon"]) ** -0.25)
    assert st["Re_lambda"] == pytest.approx(
        math.sqrt(15.0) * st["u_rms"] ** 2 * math.sqrt(s.re / st["epsilon"]))
    assert st["G"] == pytest.approx(1 / (s.re * st["eta"] ** 2))


def test_small_scale_statistics_from_physical_space_gradients():
    """eta, G, lambda and Re_lambda recomputed from the physical-space velocity alone:
    velocity gradients by numpy's FFT on the grid (an implementation independent of the
    solver's pyfftw slabs and spectral sums), epsilon = nu <du_i/dx_j du_i/dx_j> (equal to
    2 nu <s_ij s_ij> in a periodic box), and the textbook definitions eta = (nu^3/eps)^(1/4),
    G = (eps/nu)^(1/2), u' = (<u_i u_i>/3)^(1/2), lambda = (15 nu u'^2/eps)^(1/2),
    Re_lambda = u' lambda/nu (Pope 2000, ch. 5-6). The field is dealiased, so the spectral
    gradients are exact and the agreement is to round-off."""
    s = solver(n=16)
    for _ in range(5):
        s.step()
    st, u = statistics(s), np.array(s.velocity())
    n, nu = u.shape[-1], 1.0 / s.re
    k = 2 * np.pi * np.fft.fftfreq(n, d=1.0 / n)
    kvec = np.meshgrid(k, k, k, indexing="ij")
    grad_sq = 0.0
    for i in range(3):
        ui = np.fft.fftn(u[i])
        for j in range(3):
            grad_sq += np.mean(np.real(np.fft.ifftn(1j * kvec[j] * ui)) ** 2)
    eps = nu * grad_sq
    u_prime = math.sqrt(np.mean(np.sum(u ** 2, axis=0)) / 3)
    lam = math.sqrt(15 * nu * u_prime ** 2 / eps)
    assert st["epsilon"] == pytest.approx(eps, rel=1e-10)
    assert st["eta"] == pytest.approx((nu ** 3 / eps) ** 0.25, rel=1e-10)
    assert st["G"] == pytest.approx(math.sqrt(eps / nu), rel=1e-10)
    assert st["u_rms"] == pytest.approx(u_prime, rel=1e-10)
    assert st["lambda"] == pytest.approx(lam, rel=1e-10)
    assert st["Re_lambda"] == pytest.approx(u_prime * lam / nu, rel=1e-10)


def test_cfl_adaptive_dt():
    s = solver(n=16, init_urms=0.5)
    s.step()
    assert s.cfl == pytest.approx(0.5, rel=1e-12)
    assert s.dt < s.dt_max


def test_fixed_dt_far_above_cfl_is_detected():
    s = solver(n=16, init_urms=1.0, dt_fixed=0.05, re=1e5)  # CFL ~ 4
    with pytest.raises(FluidBlowUp, match="CFL"):
        for _ in range(300):
            s.step()


def test_checkpoint_resume_is_bit_for_bit(tmp_path):
    a = solver(n=16)
    for _ in range(12):
        a.step()
    b = solver(n=16)
    for _ in range(6):
        b.step()
    b.save_checkpoint(str(tmp_path / "c.h5"))
    c = solver(n=16, seed=12345, init="rest")
    c.load_checkpoint(str(tmp_path / "c.h5"))
    for _ in range(6):
        c.step()
    assert c.time == a.time and c.step_count == a.step_count
    assert np.array_equal(c.u_hat, a.u_hat)
    assert np.array_equal(c.forcing.b, a.forcing.b)


def test_rotational_nonlinear_term_equals_projected_convective_form():
    # P[u x omega] = P[-(u . grad) u] (they differ by grad |u|^2/2). The convective form
    # is computed here independently (spectral gradients, products in physical space);
    # with the 2/3 rule both quadratic products are exact on the retained modes, so
    # they agree to round-off. This fixes the magnitude of the nonlinear term, which
    # energy conservation alone cannot (any multiple of it conserves energy).
    s = solver(n=16, d_s=0.0, init_urms=0.3)
    n, wn, uh = s.n, s.wn, s.u_hat.copy()
    rot = np.empty_like(uh)
    s.nonlinear_term(rot)
    k = (wn.kx, wn.ky, wn.kz)

    def phys(a):
        return np.fft.irfftn(a, s=(n, n, n), axes=(0, 1, 2)) * n ** 3

    u = [phys(uh[i]) for i in range(3)]
    conv = np.zeros_like(uh)
    for i in range(3):
        adv = sum(u[j] * phys(1j * k[j] * uh[i]) for j in range(3))
        conv[i] = -np.fft.rfftn(adv, axes=(0, 1, 2)) / n ** 3
    div = (k[0] * conv[0] + k[1] * conv[1] + k[2] * conv[2]) / np.where(wn.k2 > 0, wn.k2, 1)
    proj = np.array([wn.dealias * (conv[i] - k[i] * div) for i in range(3)])
    assert np.max(np.abs(rot - proj)) < 1e-12 * np.max(np.abs(proj))
    assert np.max(np.abs(proj)) > 0.1 * 0.3 ** 2 * 2 * np.pi  # a non-trivial check


def test_step_allocates_no_full_size_array():
    import tracemalloc
    s = solver(n=32)
    s.step()
    s.step()  # plans, kernels compiled, caches warm
    tracemalloc.start()
    try:
        for _ in range(3):
            s.step()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 32 ** 3 * 8 / 4  # a quarter of one real scalar field
