"""The Zhao et al. (2020) model, eq:new model with a constant fractal dimension."""
import numpy as np
import pytest

from coupler.models.parameters import FlocParameters
from coupler.models.zhao2020 import (equilibrium_np, equilibrium_np_uncapped, floc_diameter,
                                     growth_rate, mean_particles_per_floc, zhao2020_model)

# Re = 4000, eta = 0.02, G = 0.625: St_char = 2.65 * 0.16/72, Co_char = 25.6, D_p/eta = 0.4
PARAMS = FlocParameters(Re=4000.0, eta=0.02, G=0.625, rho_s=2.65, Co=1e-7)


def test_equilibrium_np_hand_value():
    # 8.5 * 5.8889e-3^0.65 * 25.6^0.58 * 0.4^-2.9 * 2.68e-3^0.39 * 2.65^-0.49 * 1^-0.38 = 1.73911
    assert equilibrium_np(PARAMS) == pytest.approx(1.7391134197, rel=1e-9)
    assert equilibrium_np(PARAMS, a1=8.0) == pytest.approx(8 * 1.7391134197, rel=1e-9)
    # (W + 1)^-0.38 with W = 1: a factor 2^-0.38
    assert equilibrium_np(PARAMS.replace(W=1.0)) == pytest.approx(1.7391134197 * 2 ** -0.38, rel=1e-9)


def test_equilibrium_np_is_capped_at_n():
    assert equilibrium_np_uncapped(PARAMS, a1=1e5) > PARAMS.N
    assert equilibrium_np(PARAMS, a1=1e5) == PARAMS.N
    small = PARAMS.replace(N=5)
    assert equilibrium_np(small, a1=8.0) == 5.0          # 13.9 > N = 5


def test_growth_rate_both_branches_hand_values():
    # St_char = 5.89e-3 <= 0.7: -0.7 * St^0.36 Co^-0.017 Dp^-0.36 phi^0.75 rho^-0.11 = -1.53523e-3
    assert growth_rate(PARAMS) == pytest.approx(-1.5352263745e-3, rel=1e-9)
    # rho_s = 500 -> St_char = 500 * 0.16/72 = 1.111 > 0.7:
    # -0.3 * St^-0.38 Co^0.0022 Dp^-0.61 phi^0.67 rho^0.033 = -1.17894e-2
    heavy = PARAMS.replace(rho_s=500.0)
    assert heavy.St_char > 0.7
    assert growth_rate(heavy) == pytest.approx(-1.1789388073e-2, rel=1e-9)
    assert growth_rate(heavy, a2=0.5) == pytest.approx(-0.5 * 1.1789388073e-2, rel=1e-9)


def test_np_starts_at_np_in_and_relaxes_to_np_eq():
    t = np.linspace(0.0, 3e4, 3001)
    N_p = mean_particles_per_floc(t, 1.0, 20.0, -1e-3)
    assert N_p[0] == pytest.approx(1.0, rel=1e-15)                    # N_p(0) = N_p,in
    assert N_p[-1] == pytest.approx(20.0, rel=1e-9)                   # e^-30 away from N_p,eq
    assert np.all(np.diff(N_p) > 0.0)
    # hand value at t = 1000: 1/((1 - 1/20) e^-1 + 1/20) = 1/(0.95 * 0.367879 + 0.05)
    assert mean_particles_per_floc(1000.0, 1.0, 20.0, -1e-3) == pytest.approx(
        1.0 / (0.95 * np.exp(-1.0) + 0.05), rel=1e-14)
    # N_p,in above N_p,eq (breakup towards equilibrium) also relaxes monotonically
    down = mean_particles_per_floc(t, 50.0, 20.0, -1e-3)
    assert down[0] == pytest.approx(50.0) and down[-1] == pytest.approx(20.0, rel=1e-9)


def test_floc_diameter_hand_value_and_single_particle():
    # D_f = N_p^(1/n_f) D_p: 27^(1/3) * 0.008 = 0.024 ; 1^(1/n) D_p = D_p
    assert floc_diameter(27.0, 3.0, 0.008) == pytest.approx(0.024, rel=1e-14)
    assert floc_diameter(1.0, 1.7, 0.008) == 0.008


@pytest.mark.parametrize("n_f", [0.99, 3.01, 0.0, -2.0, float("nan")])
def test_fractal_dimension_outside_one_to_three_is_refused(n_f):
    with pytest.raises(ValueError, match=r"n_f must lie in \[1, 3\]"):
        floc_diameter(10.0, n_f, 0.008)
    with pytest.raises(ValueError, match=r"n_f must lie in \[1, 3\]"):
        zhao2020_model(PARAMS, [0.0, 1.0], n_f=n_f)


def test_invalid_rate_times_and_coefficients_are_refused():
    with pytest.raises(ValueError, match="b must be <= 0"):
        mean_particles_per_floc([0.0, 1.0], 1.0, 20.0, 1e-3)
    with pytest.raises(ValueError, match="t must be"):
        mean_particles_per_floc([-1.0], 1.0, 20.0, -1e-3)
    with pytest.raises(ValueError, match="a1 must be"):
        equilibrium_np(PARAMS, a1=-8.0)
    with pytest.raises(ValueError, match="a2 must be"):
        growth_rate(PARAMS, a2=0.0)


def test_zhao2020_model_constant_fractal_dimension():
    t = np.array([0.0, 500.0, 1e5])
    pred = zhao2020_model(PARAMS, t, a1=8.0, a2=1.0)
    assert np.all(pred.n_f == 2.0)
    assert pred.D_f[0] == pytest.approx(PARAMS.D_p)
    assert pred.D_f[-1] == pytest.approx(np.sqrt(8 * 1.7391134197) * PARAMS.D_p, rel=1e-9)
    np.testing.assert_allclose(pred.D_f, np.sqrt(pred.N_p) * PARAMS.D_p, rtol=1e-14)


def test_growth_rate_branch_boundary_belongs_to_low_branch():
    # eq:Our new model b: "St_char <= 0.7" takes the first branch. St_char = rho_s (0.4)^2/72,
    # so rho_s = 315 sits on the boundary; the printed branches do not join there (b jumps
    # from -5.07e-3 to -1.38e-2), which the docs point out.
    below = PARAMS.replace(rho_s=315.0 * (1 - 1e-9))
    above = PARAMS.replace(rho_s=315.0 * (1 + 1e-9))
    st_lo, st_hi = below.St_char, above.St_char
    co, dp, phi = 25.6, 0.4, 2.68e-3
    low = -0.7 * st_lo ** 0.36 * co ** -0.017 * dp ** -0.36 * phi ** 0.75 * below.rho_s ** -0.11
    high = -0.3 * st_hi ** -0.38 * co ** 0.0022 * dp ** -0.61 * phi ** 0.67 * above.rho_s ** 0.033
    assert growth_rate(below) == pytest.approx(low, rel=1e-9)
    assert growth_rate(above) == pytest.approx(high, rel=1e-9)
