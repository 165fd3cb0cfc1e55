"""Fractal relations: eq:power_nf_Df, eq:k2_Khelifa, eq:fitting_k2, eq:fitting_k2_char, eq:fitting_nf."""
import math

import numpy as np
import pytest

from coupler.models.fractal import (k2_from_characteristic, k2_from_st_co_g, khelifa_k2,
                                    new_relation_nf, power_law_nf)
from coupler.models.paper_cases import all_paper_cases
from coupler.models.parameters import from_dimensional


def test_single_particle_has_nf_one():
    # k_1 = 1: n_f = 1 at D_f = D_p for any exponent (the paper's convention).
    for k2 in (0.0, 0.1, 0.6, 2.0):
        assert power_law_nf(1.0, k2) == 1.0
    assert new_relation_nf(1.0, St_char=0.0034, Co_char=23.7) == 1.0


def test_power_law_hand_value():
    # 3 * 4^0.5 = 6 ; 1 * 8^(1/3) = 2
    assert power_law_nf(4.0, 0.5, k1=3.0) == pytest.approx(6.0, rel=1e-15)
    assert power_law_nf(8.0, 1.0 / 3.0) == pytest.approx(2.0, rel=1e-15)


def test_khelifa_k2_hand_values():
    # eq:k2_Khelifa with n_f,char = 2 at 2000 um, D_p = 5 um: ln 2 / ln 400 = 0.6931/5.9915
    assert khelifa_k2() == pytest.approx(0.1156891066, rel=1e-9)
    # Khelifa & Hill's own k_1 = 3: ln(2/3)/ln 400 < 0 (n_f falls from 3 with size)
    assert khelifa_k2(k1=3.0) == pytest.approx(-0.0676737891, rel=1e-9)
    # The relation passes through its characteristic point.
    assert power_law_nf(400.0, khelifa_k2()) == pytest.approx(2.0, rel=1e-13)
    assert power_law_nf(50.0, khelifa_k2(50.0, 2.4, 3.0), k1=3.0) == pytest.approx(2.4, rel=1e-13)


def test_fitting_k2_hand_value():
    # eq:fitting_k2 at St = 0.05, Co = 1e-7, G = 0.625:
    # 0.44 * 0.05^-0.018 * (1e-7)^0.096 * 0.625^-1.5 = 0.2000098
    assert float(k2_from_st_co_g(0.05, 1e-7, 0.625)) == pytest.approx(0.2000097608, rel=1e-9)


def test_fitting_k2_char_and_new_relation_hand_value():
    # eq:fitting_k2_char at St_char = 2.65*0.16/72, Co_char = 25.6:
    # (5.8889e-3)^-1.9 * 25.6^0.1 / 1.3e5 = 0.1835766
    st_c, co_c = 2.65 * 0.16 / 72, 25.6
    assert float(k2_from_characteristic(st_c, co_c)) == pytest.approx(0.1835765737, rel=1e-9)
    assert float(k2_from_characteristic(st_c, co_c, a3=2.5)) == pytest.approx(2.5 * 0.1835765737, rel=1e-9)
    # eq:fitting_nf at D_f/D_p = 5: 5^0.1835766 = exp(0.1835766 * ln 5)
    assert float(new_relation_nf(5.0, st_c, co_c)) == pytest.approx(math.exp(0.1835765737 * math.log(5)), rel=1e-9)


@pytest.mark.parametrize("bad", [0.5, -1.0, float("nan")])
def test_size_below_one_particle_is_refused(bad):
    with pytest.raises(ValueError, match="D_f/D_p must be"):
        power_law_nf(bad, 0.3)


def test_negative_inputs_are_refused():
    with pytest.raises(ValueError, match="G must be"):
        k2_from_st_co_g(0.02, 6e-8, -0.29)
    with pytest.raises(ValueError, match="St_char must be"):
        k2_from_characteristic(-1.0, 10.0)
    with pytest.raises(ValueError, match="a3 must be"):
        k2_from_characteristic(0.01, 10.0, a3=0.0)
    with pytest.raises(ValueError, match="D_f,char/D_p must be > 1"):
        khelifa_k2(1.0)


def test_fitting_k2_char_reproduces_the_papers_r_squared():
    """eq:fitting_k2_char vs eq:fitting_k2 over Flo1-15 gives the paper's R^2 = 0.86.

    Both laws were fitted to the same 15 k_2 values; eq:fitting_k2 reproduces them with
    R^2 = 0.97, so we use it as a stand-in for the data. By the triangle inequality on the
    residual norms, sqrt(1 - R^2_char,data) lies within sqrt(1 - R^2_char,proxy) +-
    sqrt(1 - 0.97); the paper's 0.86 must fall in that window. This checks St_char and
    Co_char as implemented: a factor 4 in u_char (e.g. the Kolmogorov velocity itself)
    changes k_2 by 4^1.9 = 14 and R^2 by far more. R^2 is in k_2 itself (in ln k_2 it is
    negative), which fixes the paper's convention.
    """
    cases = all_paper_cases()
    proxy = np.array([float(k2_from_st_co_g(p.St, p.Co, p.G)) for p in cases])
    char = np.array([float(k2_from_characteristic(p.St_char, p.Co_char)) for p in cases])
    ss_tot = np.sum((proxy - proxy.mean()) ** 2)
    r2 = 1.0 - np.sum((proxy - char) ** 2) / ss_tot
    lo = 1.0 - (math.sqrt(1.0 - r2) + math.sqrt(0.03)) ** 2
    hi = 1.0 - max(math.sqrt(1.0 - r2) - math.sqrt(0.03), 0.0) ** 2
    assert lo <= 0.86 <= hi, (r2, lo, hi)
    # 0.884, computed by hand from the two printed laws and tables 2 and 3
    assert r2 == pytest.approx(0.884, abs=0.005)


def test_maggi_recalibration_brackets_khelifa():
    """Section 5: with a_3 = 4e-6 (G = 5/s) and 4e-5 (G = 40/s) the new relation spans the
    converted Maggi data, and k_2 decreases with G, while Khelifa & Hill's constant k_2 lies
    in between (it cannot follow G)."""
    kw = dict(D_p=5e-6, rho_p=2650.0, rho_f=1000.0, mu=1e-3, A_H=1e-20, phi_p=0.5 / 2650.0)
    p5, p40 = from_dimensional(G=5.0, **kw), from_dimensional(G=40.0, **kw)
    k5 = float(k2_from_characteristic(p5.St_char, p5.Co_char, 4e-6))
    k40 = float(k2_from_characteristic(p40.St_char, p40.Co_char, 4e-5))
    assert k40 < khelifa_k2() < k5
    # hand values: St_char = 2.65 (D_p/eta)^2/72 with eta^2 = 1e-6/G; Co_char = 0.16
    for G, k, a3 in ((5.0, k5, 4e-6), (40.0, k40, 4e-5)):
        st_c = 2.65 * (5e-6) ** 2 * G / 1e-6 / 72
        assert k == pytest.approx(a3 * st_c ** -1.9 * 0.16 ** 0.1 / 1.3e5, rel=1e-9)
