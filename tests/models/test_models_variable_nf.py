"""The present and the combined model: the fixed point for n_f and the paper's Flo4 numbers."""
import math

import numpy as np
import pytest
from scipy.special import lambertw

from coupler.models.fractal import khelifa_k2
from coupler.models.paper_cases import paper_case
from coupler.models.variable_nf import (MODEL_LIST, FractalConvergenceError,
                                        FractalDimensionError, combined_model, present_model,
                                        solve_fractal_dimension)

FLO4 = paper_case("Flo4")


@pytest.mark.parametrize("k1", [1.0, 1.5])
def test_fixed_point_satisfies_both_equations(k1):
    N_p = np.geomspace(1.0, 1e4, 60)[:, None]
    k2 = np.linspace(0.0, 0.45, 10)[None, :]
    n = solve_fractal_dimension(N_p, k2, k1, clip_to_compact=True)
    inside = n < 3.0
    D = N_p ** (1.0 / n)                                      # eq:Our new model Df (D_f/D_p)
    resid_relation = np.abs(n - k1 * D ** k2)                 # eq:power_nf_Df
    assert np.max(resid_relation[inside]) < 1e-10
    np.testing.assert_allclose(np.broadcast_to(N_p, n.shape)[inside], (D ** n)[inside], rtol=1e-10)
    assert np.all((n >= 1.0) & (n <= 3.0))


def test_fixed_point_matches_lambert_w():
    # k_1 = 1: n ln n = k2 ln N_p, so ln n = W(k2 ln N_p) exactly.
    N_p = np.geomspace(1.0, 500.0, 40)
    for k2 in (0.05, 0.3, 0.52):
        c = k2 * np.log(N_p)
        exact = np.exp(lambertw(c).real)
        ok = exact <= 3.0
        np.testing.assert_allclose(solve_fractal_dimension(N_p[ok], k2), exact[ok], rtol=1e-12)


def test_plain_substitution_would_diverge_near_three():
    # Why the iteration is relaxed: n <- (N_p^(1/n))^k2 has slope -ln n at the root, so it
    # leaves a root above e. Root n = 2.9 (c = 2.9 ln 2.9), start 1e-3 away.
    c = 2.9 * math.log(2.9)
    n = 2.9 + 1e-3
    for _ in range(200):
        n = math.exp(c / n)
    assert abs(n - 2.9) > 0.1
    assert solve_fractal_dimension(math.exp(c / 0.6), 0.6) == pytest.approx(2.9, rel=1e-12)


def test_khelifa_k1_three_with_negative_k2():
    # Khelifa & Hill's original k1 = 3: n = 3 exp(k2 ln N_p / n) with k2 < 0 decreases from 3.
    k2 = khelifa_k2(k1=3.0)
    N_p = np.array([1.0, 10.0, 1e3])
    n = solve_fractal_dimension(N_p, k2, k1=3.0)
    assert n[0] == pytest.approx(3.0)
    assert np.all(np.diff(n) < 0)
    np.testing.assert_allclose(n, 3.0 * (N_p ** (1.0 / n)) ** k2, rtol=1e-12)


def test_single_particles_have_nf_one():
    assert solve_fractal_dimension(1.0, 0.7) == 1.0
    pred = present_model(FLO4, [0.0])
    assert pred.n_f[0] == 1.0 and pred.D_f[0] == pytest.approx(FLO4.D_p) and pred.N_p[0] == 1.0


def test_root_above_three_is_an_error_or_clipped():
    with pytest.raises(FractalDimensionError, match=r"n_f > 3 for N_p = 10000.*clip_to_compact"):
        solve_fractal_dimension(1e4, 0.6)
    assert solve_fractal_dimension(1e4, 0.6, clip_to_compact=True) == 3.0
    with pytest.raises(FractalDimensionError, match="n_f > 3"):
        present_model(FLO4, [0.0, 1e5], a1=8.0, a3=5.0)


def test_root_below_one_is_an_error():
    with pytest.raises(FractalDimensionError, match="n_f < 1"):
        solve_fractal_dimension(10.0, -0.2, k1=1.0)


def test_non_convergence_is_reported():
    with pytest.raises(FractalConvergenceError, match="did not converge in 1 steps"):
        solve_fractal_dimension(np.array([50.0, 200.0]), 0.4, max_iter=1)


def test_invalid_inputs_are_refused():
    with pytest.raises(ValueError, match="N_p must be"):
        solve_fractal_dimension(0.5, 0.3)
    with pytest.raises(ValueError, match="k1 must be"):
        solve_fractal_dimension(5.0, 0.3, k1=0.0)
    with pytest.raises(ValueError, match="G must be"):
        present_model(FLO4.replace(G=-0.29), [0.0])


def test_models_approach_their_equilibrium():
    t = np.array([0.0, 2e5])
    pres = present_model(FLO4, t)
    # Hand values for Flo4 (a1 = 8): St_char = 3.3976e-3, Co_char = 23.748, D_p/eta = 1/3.3
    st = 2.65 * 0.008 ** 2 * 0.25 * math.sqrt(0.29 / 5000) * 5000 / (18 * 0.0264)
    co = 6e-8 / (0.0264 ** 2 * (0.25 * math.sqrt(0.29 / 5000)) ** 2)
    dp = 0.008 / 0.0264
    N_eq = 8 * 8.5 * st ** 0.65 * co ** 0.58 * dp ** -2.9 * 2.68e-3 ** 0.39 * 2.65 ** -0.49
    k2 = st ** -1.9 * co ** 0.1 / 1.3e5
    n_eq = math.exp(lambertw(k2 * math.log(N_eq)).real)
    assert pres.N_p[-1] == pytest.approx(N_eq, rel=1e-9)
    assert pres.n_f[-1] == pytest.approx(n_eq, rel=1e-9)
    assert pres.D_f[-1] == pytest.approx(N_eq ** (1 / n_eq) * 0.008, rel=1e-9)


def test_flo4_present_and_combined_calibrations_agree_on_floc_size():
    """Section 5 calibrates both models on the same Flo4 D_f(t): a1 = 8 for the present
    model, a1 = 2 for the combined one (a2 = 0.5 for both). Then both must predict nearly the
    same equilibrium D_f. The paper's a1 come from the grid 2, 8, 32 (factors of 4); one grid
    step changes D_f,eq by about 4^(dlnD/dlna1) = 4^0.27 = 1.45, so agreement must be much
    better than 45 %; half a step in ln a1 is the tolerance (4^(0.27/2) - 1 = 20 %)."""
    t = [2e5]
    d_pres = present_model(FLO4, t, a1=8.0, a2=0.5, a3=1.0).D_f_over_D_p[0]
    d_comb = combined_model(FLO4, t, a1=2.0, a2=0.5, k1=1.0).D_f_over_D_p[0]
    assert d_comb == pytest.approx(d_pres, rel=0.2)
    assert abs(d_comb / d_pres - 1.0) < 0.05            # it is in fact 3.6 %


def test_sensitivity_to_a1_is_weak_as_the_paper_claims():
    """Robustness (a1 = 2, 8, 32): d ln D_eq / d ln a1 = 1 / (n_f (1 + ln n_f)) below the cap,
    from differentiating n ln n = k2 ln N_p and ln(D/D_p) = ln N_p / n."""
    t = [2e5]
    eps = 1e-4
    d_lo = present_model(FLO4, t, a1=8.0 * (1 - eps)).D_f[0]
    d_hi = present_model(FLO4, t, a1=8.0 * (1 + eps)).D_f[0]
    n = present_model(FLO4, t, a1=8.0).n_f[0]
    slope = (math.log(d_hi) - math.log(d_lo)) / (math.log(1 + eps) - math.log(1 - eps))
    assert slope == pytest.approx(1.0 / (n * (1.0 + math.log(n))), rel=1e-6)
    assert slope < 0.3


def test_model_list_is_table_model_list():
    names = [row[0] for row in MODEL_LIST]
    assert names == ["Khelifa & Hill relation", "New fractal relation", "Zhao et al. (2020) model",
                     "Present model", "Combined model"]
