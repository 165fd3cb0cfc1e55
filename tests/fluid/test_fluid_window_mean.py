"""Fluctuations about finite-window time means (coupler.fluid.window_mean)."""
import math

import numpy as np
import pytest
from mpi4py import MPI

from coupler.fluid import TurbulenceSolver
from coupler.fluid.diagnostics import derived
from coupler.fluid.window_mean import WindowMean, summarise_blocks


def decaying_shear(dt):
    """u = A sin(2 pi y) x: the nonlinear term is a pure gradient, so the IF-RK3 step is
    exact, u_i = A exp(-lambda i dt), lambda = nu (2 pi)^2."""
    s = TurbulenceSolver(16, 100.0, 0.0, comm=MPI.COMM_SELF, dt_fixed=dt)
    x0, x1 = s.x_slab
    y = np.arange(16) / 16.0
    u = np.zeros((3, x1 - x0, 16, 16))
    u[0] = 0.3 * np.sin(2 * np.pi * y)[None, :, None]
    s.set_velocity(u)
    return s, 0.3, s.nu * (2 * np.pi) ** 2


def test_mean_field_energy_and_dissipation_of_a_decaying_mode():
    dt, n_steps = 0.01, 100
    s, a, lam = decaying_shear(dt)
    wm = WindowMean(s, length=n_steps * dt, t_start=0.0)
    for _ in range(2 * n_steps):
        wm.add(s, s.step())
    assert len(wm.blocks) == 2
    for b, (t0, t1, k_m, eps_m) in enumerate(wm.blocks):
        # block mean of A exp(-lambda t) over its steps (rectangle rule, end states)
        i = np.arange(b * n_steps + 1, (b + 1) * n_steps + 1)
        m = a * np.exp(-lam * i * dt).mean()
        assert (t0, t1) == pytest.approx((b * n_steps * dt, (b + 1) * n_steps * dt))
        assert k_m == pytest.approx(m ** 2 / 4, rel=1e-10)          # <(m sin)^2>/2
        assert eps_m == pytest.approx(s.nu * (2 * np.pi) ** 2 * m ** 2 / 2, rel=1e-10)


def test_summary_subtracts_the_mean_field_from_the_series():
    t = np.linspace(0.0, 2.0, 201)
    k = 1e-3 * (1 + 0.1 * np.sin(3 * t))
    eps = 1e-4 * (1 + 0.1 * np.cos(3 * t))
    blocks = [(0.0, 1.0, 2e-4, 1e-6), (1.0, 2.0, 3e-4, 2e-6)]
    out = summarise_blocks(blocks, {"t": t, "k": k, "epsilon": eps}, 5000.0)
    want = []
    for t0, t1, k_m, e_m in blocks:
        sel = (t > t0) & (t <= t1)
        want.append(derived(k[sel].mean() - k_m, eps[sel].mean() - e_m, 5000.0))
    assert out["blocks"] == 2
    assert out["u_rms_fluct"] == pytest.approx(np.mean([w["u_rms"] for w in want]))
    assert out["Re_lambda_fluct"] == pytest.approx(np.mean([w["Re_lambda"] for w in want]))
    frac = np.mean([2e-4 / k[(t > 0) & (t <= 1)].mean(), 3e-4 / k[t > 1].mean()])
    assert out["mean_field_k_fraction"] == pytest.approx(frac)
    assert math.isfinite(out["u_rms_fluct_se"])


def test_restore_refuses_another_window_length():
    s, _, _ = decaying_shear(0.01)
    acc, attrs = WindowMean(s, 1.0, 0.0).state()
    with pytest.raises(ValueError, match="windows of 1.0 T0"):
        WindowMean(s, 2.0, 0.0).restore(acc, attrs)
