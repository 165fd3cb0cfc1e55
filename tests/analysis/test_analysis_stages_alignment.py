"""Stage detection, eq:fitting_Df, size distributions and the alignment tensors."""
import numpy as np
import pytest
from analysis_dumpwriter import write_dump

from coupler.analysis import FlocAlignment, find_flocs, open_dumps
from coupler.analysis.alignment import PAIRS, floc_tensors, size_class
from coupler.analysis.dump import DumpFormatError
from coupler.analysis.stages import (equilibrium_stage, fit_early_growth, growth_rate,
                                     size_distribution)

D = 0.008


def test_equilibrium_stage_of_a_relaxing_series():
    t = np.linspace(0, 300, 301)
    n_f = 1500 + 8500 * np.exp(-t / 15.0)
    st = equilibrium_stage(t, n_f)
    assert st["reached"] and st["N_f_eq"] == pytest.approx(1500, rel=1e-5)  # exp(-200/15) tail
    # First time N_f <= N_f,eq (N_f,eq is the window mean, a hair above 1500).
    assert st["t_eq"] == t[np.flatnonzero(n_f <= st["N_f_eq"])[0]]
    with pytest.warns(UserWarning, match="no equilibrium"):
        st = equilibrium_stage(t, 10000 * np.exp(-t / 300.0))
    assert not st["reached"]
    # A plateau of a few dozen flocs fluctuating by 10% is an equilibrium.
    noisy = 42 + 4 * np.random.default_rng(1).normal(size=t.size)
    assert equilibrium_stage(t, noisy)["reached"]


def _ar1(rng, n, rho, sd):
    """AR(1) noise of lag-1 correlation ``rho`` and standard deviation ``sd``."""
    e = rng.normal(scale=sd * np.sqrt(1 - rho ** 2), size=n)
    x = np.empty(n)
    x[0] = rng.normal(scale=sd)
    for i in range(1, n):
        x[i] = rho * x[i - 1] + e[i]
    return x


def test_the_drift_error_is_the_spread_of_drifts_of_correlated_fluctuations():
    """Flat N_f with AR(1) fluctuations like Flo9's at equilibrium (1.2% about 1100 flocs,
    lag-1 correlation 0.96 between frames 1 T0 apart): the reported drift error matches the
    spread of the drifts over 300 realisations within 30% (measured: 0.79 of it; the
    integral time scale summed to the first zero of the sampled autocorrelation comes
    out short, and the spread itself is known to 4%), where an error that took the frames
    as independent would be sqrt(1.96 / 0.04) = 7 times too small (measured 0.16 of it).
    White fluctuations keep the plain error (measured 0.96 of the spread)."""
    rng = np.random.default_rng(7)
    t = np.arange(4001.0)
    drifts, errs = [], []
    for _ in range(300):
        st = equilibrium_stage(t, 1100 * (1 + _ar1(rng, t.size, 0.96, 0.012)))
        drifts.append(st["drift"])
        errs.append(st["drift_err"])
    assert np.median(errs) == pytest.approx(np.std(drifts), rel=0.3)
    white = [equilibrium_stage(t, 1100 * (1 + 0.012 * rng.normal(size=t.size)))
             for _ in range(300)]
    assert (np.median([w["drift_err"] for w in white])
            == pytest.approx(np.std([w["drift"] for w in white]), rel=0.15))


def test_a_slowing_decline_is_not_taken_for_correlated_noise():
    """A smooth decline with white noise of 3 flocs: the autocorrelation is read about a
    quadratic fit, so the curve itself does not widen the error (measured 0.00048, the
    plain error 0.00046; read about the straight line, the curve would pass for
    correlated noise and give 0.008), and a decline of 13% across the window is no
    plateau."""
    t = np.arange(4001.0)
    n_f = (1100 * (1 + 1.5 * np.exp(-t / 1500.0))
           + 3 * np.random.default_rng(3).normal(size=t.size))
    with pytest.warns(UserWarning, match="no equilibrium"):
        st = equilibrium_stage(t, n_f)
    assert st["drift"] < -0.12 and st["drift_err"] < 0.001 and not st["reached"]


def test_exponential_fit_recovers_eq_fitting_df():
    t = np.linspace(2.0, 40.0, 60)
    b1, b2 = -0.006, -0.09
    d_f = b1 * (np.exp(b2 * (t - 2.0)) - 1) + D
    fit = fit_early_growth(t, d_f, D)
    assert fit["b1"] == pytest.approx(b1, rel=1e-6) and fit["b2"] == pytest.approx(b2, rel=1e-6)
    assert fit["r2"] == pytest.approx(1.0)
    assert growth_rate(fit, [2.0])[0] == pytest.approx(b1 * b2, rel=1e-6)
    assert "fewer than 4" in fit_early_growth(t[:3], d_f[:3], D)["message"]
    # An accelerating early stage (b1, b2 > 0) is found as well.
    up = fit_early_growth(t, 0.001 * (np.exp(0.05 * (t - 2.0)) - 1) + D, D)
    assert (up["b1"], up["b2"]) == pytest.approx((0.001, 0.05), rel=1e-6)


def test_size_distribution_bins_of_0_7_dp():
    d_f = np.array([1, 1, 1, 2.0, 2.05, 3.0, 3.1, 5.0]) * D
    sd = size_distribution(d_f, D)
    np.testing.assert_allclose(sd["edges"][:4], [1.0, 1.7, 2.4, 3.1])
    assert sd["count"][:6].tolist() == [3, 2, 1, 1, 0, 1]          # 3.1 is a left edge
    assert sd["fraction"].sum() == pytest.approx(1.0)
    assert (sd["pdf"] * 0.7).sum() == pytest.approx(1.0)


def two_particle_floc(direction, shear=1.0):
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    x = np.array([[0.5, 0.5, 0.5], [0.5, 0.5, 0.5] + D * d])
    u = np.column_stack([shear * x[:, 1], np.zeros(2), np.zeros(2)])   # u = (G y, 0, 0)
    return find_flocs(x, np.full(2, D / 2), [1, 1, 1]), u


def test_paper_tensors_are_rank_one_with_the_identities_spec_notes():
    f, u = two_particle_floc([1.0, 2.0, 0.5])
    out = floc_tensors(f, u, dt=0.01)
    assert out["floc"].tolist() == [0] and out["skipped"] == 0
    A = out["A"][0]
    assert np.linalg.matrix_rank(A) == 1
    r = out["r"][0]
    assert r[1] == pytest.approx(0.0, abs=1e-12 * abs(r).max())     # r_2 = 0
    cos = dict(zip(PAIRS, out["cos"][0]))
    assert cos["eomega_e2"] == pytest.approx(1.0)                    # e_omega || e_2
    assert cos["xf_eL1"] == pytest.approx(1.0)                       # x_f || e_L1
    assert np.isnan(cos["xf_eL2"]) and np.isnan(cos["xf_eL3"])       # degenerate C


def test_paper_tensor_guard_for_vanishing_separation_component():
    f, u = two_particle_floc([1.0, 0.0, 1.0])                        # dx_y = 0
    out = floc_tensors(f, u, dt=0.01)
    assert out["skipped"] == 1 and out["floc"].size == 0


def test_coarse_gradient_recovers_a_linear_flow():
    # A compact cluster in u = G x with a full gradient: least squares is exact.
    rng = np.random.default_rng(2)
    grad = rng.normal(size=(3, 3))                                   # grad[m, n] = du_n/dx_m
    v = np.array([(a, b, 0) for a in (-1, 1) for b in (-1, 1)]
                 + [(a, 0, b) for a in (-1, 1) for b in (-1, 1)]
                 + [(0, a, b) for a in (-1, 1) for b in (-1, 1)], float) * D / np.sqrt(2)
    x = np.vstack([[0, 0, 0], v]) + 0.5
    u = (x - 0.5) @ grad + 0.3
    f = find_flocs(x, np.full(13, D / 2), [1, 1, 1])
    out = floc_tensors(f, u, dt=0.01, gradient="coarse", select=[0])
    np.testing.assert_allclose(out["A"][0], grad, atol=1e-9)
    np.testing.assert_allclose(out["B"][0], np.eye(3) + 0.01 * grad.T, atol=1e-11)


def test_size_classes():
    assert size_class(np.array([0.5, 0.8, 1.0, 1.2, 1.3]), 1.0).tolist() == [0, 1, 1, 1, 2]


def test_alignment_analysis_and_missing_fluid_velocity(tmp_path):
    f, u = two_particle_floc([1.0, 2.0, 0.5])
    x = np.vstack([f.unwrapped, [[0.1, 0.1, 0.1]]])
    uf = np.vstack([u, [[0, 0, 0]]])
    frames = [{"positions": x, "u_f": uf, "time": float(k)} for k in range(3)]
    cols = ("id", "type", "radius", "x", "y", "z", "d_ufx", "d_ufy", "d_ufz")
    un = open_dumps(str(write_dump(tmp_path / "a.lammpstrj", frames, columns=cols)))
    res = FlocAlignment(un, eta=2.2 * D).run().results
    assert res.counts.tolist() == [0, 3, 0]          # D_f = 2 D = 0.91 eta: medium
    q = PAIRS.index("xf_eL1")
    assert res.pdf[1, q, -1] == pytest.approx(20.0)      # all mass in the last bin of |cos|
    plain = open_dumps(str(write_dump(tmp_path / "b.lammpstrj", frames)))
    with pytest.raises(DumpFormatError, match="'d_ufx'.*alignment"):
        FlocAlignment(plain, eta=2.5 * D).run()


def doublet_in_strain(direction, rate=1.0):
    """Two touching spheres along ``direction`` in the planar strain u = (G x, -G y, 0)
    (extension along x, compression along y), sampled at the sphere centres."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    x = np.array([[0.5, 0.5, 0.5], [0.5, 0.5, 0.5] + D * d])
    u = rate * np.column_stack([x[:, 0] - 0.5, -(x[:, 1] - 0.5), np.zeros(2)])
    return find_flocs(x, np.full(2, D / 2), [1, 1, 1]), u, d


@pytest.mark.parametrize("direction", [(1.0, 0.4, 0.2), (0.3, 1.0, 0.5)])
def test_paper_strain_eigenvectors_follow_the_flow_direction(direction):
    """The paper's A(m,n) = du_n/dx_m is the outer product a b^T of a = 1/dx (elementwise) and
    b = du, so S = (a b^T + b a^T)/2 has r_1 = (a.b + |a||b|)/2 with e_1 along a/|a| + b/|b|
    and r_3 = (a.b - |a||b|)/2 with e_3 along a/|a| - b/|b|. In the strain u = (G x, -G y, 0),
    du = (G dx_x, -G dx_y, 0), worked out here by hand: a sign error in du or in S swaps e_1
    and e_3 and fails (for these directions |cos| differs between the two)."""
    f, u, d = doublet_in_strain(direction)
    out = floc_tensors(f, u, dt=0.01)
    dx = -0.5 * D * d                      # x_c - x_j, j the far end (particle 2)
    du = np.array([dx[0], -dx[1], 0.0])   # u(x_c) - u(x_j) of the linear flow
    a, b = 1.0 / dx, du
    e1 = a / np.linalg.norm(a) + b / np.linalg.norm(b)
    e3 = a / np.linalg.norm(a) - b / np.linalg.norm(b)
    cos = dict(zip(PAIRS, out["cos"][0]))
    expected_1 = abs(d @ e1) / np.linalg.norm(e1)
    expected_3 = abs(d @ e3) / np.linalg.norm(e3)
    assert abs(expected_1 - expected_3) > 0.05          # the two are distinguishable
    assert cos["xf_e1"] == pytest.approx(expected_1, rel=1e-9)
    assert cos["xf_e3"] == pytest.approx(expected_3, rel=1e-9)
    r = out["r"][0]
    assert r[0] == pytest.approx(0.5 * (a @ b + np.linalg.norm(a) * np.linalg.norm(b)), rel=1e-9)
    assert r[2] == pytest.approx(0.5 * (a @ b - np.linalg.norm(a) * np.linalg.norm(b)), rel=1e-9)


def test_coarse_gradient_finds_the_extension_axis():
    """A flat 5 x 2 patch of spheres, long along x, in u = (G x, -G y, 0) with the
    coarse-grained gradient: S = diag(G, -G, 0) on the patch's plane, so e_1 is x (extension)
    and e_3 is y (compression); the patch's orientation x_f (centre to farthest sphere, a
    corner at (2, 0.5) D) has |cos| = 2/sqrt(4.25) with e_1 and 0.5/sqrt(4.25) with e_3; the
    vorticity vanishes. A sign error in du swaps the two."""
    x = np.array([[0.5 + i * D, 0.5 + j * D, 0.5] for i in range(5) for j in range(2)])
    u = np.column_stack([x[:, 0] - 0.5, -(x[:, 1] - 0.5), np.zeros(len(x))])
    f = find_flocs(x, np.full(len(x), D / 2), [1, 1, 1])
    out = floc_tensors(f, u, dt=0.01, gradient="coarse", select=[0])
    cos = dict(zip(PAIRS, out["cos"][0]))
    assert cos["xf_e1"] == pytest.approx(2 / np.sqrt(4.25), rel=1e-9)
    assert cos["xf_e3"] == pytest.approx(0.5 / np.sqrt(4.25), rel=1e-9)
    np.testing.assert_allclose(out["r"][0], [1.0, 0.0, -1.0], atol=1e-9)
