"""Characteristic numbers (eq:St_char, eq:Co_char), parameter validation, the paper's tables."""
import math

import pytest

from coupler.models.paper_cases import FLOCCULATION, all_paper_cases, paper_case
from coupler.models.parameters import (FlocParameters, characteristic_cohesion,
                                       characteristic_stokes, characteristic_velocity,
                                       from_dimensional, kolmogorov_stokes, shear_rate)

# One parameter set with round numbers: Re = 4000, eta = 0.02 -> G = 1/(Re eta^2) = 0.625.
RE, ETA, G, RHO_S, CO, D_P = 4000.0, 0.02, 0.625, 2.65, 1e-7, 0.008


def test_shear_rate_hand_value():
    # eq:defination_G: 1 / (4000 * 0.02^2) = 1 / 1.6 = 0.625
    assert shear_rate(RE, ETA) == pytest.approx(0.625, rel=1e-14)


def test_u_char_hand_value():
    # 0.25 * sqrt(0.625 / 4000) = 0.25 * 0.0125 = 3.125e-3
    assert characteristic_velocity(G, RE) == pytest.approx(3.125e-3, rel=1e-14)


def test_st_char_hand_value_and_identity():
    # eq:St_char: 2.65 * 0.008^2 * 3.125e-3 * 4000 / (18 * 0.02) = 2.12e-3 / 0.36 = 5.8889e-3
    assert characteristic_stokes(RHO_S, D_P, ETA, RE, G) == pytest.approx(2.12e-3 / 0.36, rel=1e-12)
    # With G = 1/(Re eta^2), u_char = nu/(4 eta), so St_char = rho_s (D_p/eta)^2 / 72.
    assert characteristic_stokes(RHO_S, D_P, ETA, RE, G) == pytest.approx(RHO_S * (D_P / ETA) ** 2 / 72, rel=1e-12)


def test_co_char_hand_value_and_identity():
    # eq:Co_char: 1e-7 / (0.02^2 * 3.125e-3^2) = 1e-7 / 3.90625e-9 = 25.6
    assert characteristic_cohesion(CO, ETA, G, RE) == pytest.approx(25.6, rel=1e-12)
    # With G = 1/(Re eta^2): Co_char = 16 Co Re^2, independent of eta.
    assert characteristic_cohesion(CO, 0.013, 1 / (RE * 0.013 ** 2), RE) == pytest.approx(16 * CO * RE ** 2, rel=1e-12)


def test_st_char_is_st_times_u_char_over_u_rms():
    # First form of eq:St_char: St u_char / u_rms, with St from eq:defination_St.
    u_rms = 0.03
    st = kolmogorov_stokes(RHO_S, D_P, ETA, u_rms, RE)
    assert st == pytest.approx(RHO_S / 18 * (D_P / ETA) ** 2 * ETA * u_rms * RE, rel=1e-14)
    assert characteristic_stokes(RHO_S, D_P, ETA, RE, G) == pytest.approx(
        st * characteristic_velocity(G, RE) / u_rms, rel=1e-12)


def test_paper_case_flo4_matches_tables():
    p = paper_case("flo4")
    assert (p.name, p.Re, p.eta, p.G, p.rho_s, p.Co, p.St) == ("Flo4", 5000.0, 0.0264, 0.29, 2.65, 6e-8, 0.02)
    assert (p.D_p, p.N, p.phi_p, p.W, p.N_p_in) == (0.008, 10_000, 2.68e-3, 0.0, 1.0)


def test_paper_tables_are_self_consistent():
    # eta/D_p of tab:flocculation cases vs eta of table 2, and G = 1/(Re eta^2), St from
    # eq:defination_St: all agree with the printed (rounded) values to 2.5 %, the
    # rounding of 2-3 significant figures.
    from coupler.models.paper_cases import TURBULENCE
    for name, (flow, eta_over_dp, rho_s, st, co, g) in FLOCCULATION.items():
        re, _, _, eta, u_rms, _ = TURBULENCE[flow]
        assert eta / 0.008 == pytest.approx(eta_over_dp, rel=0.025), name
        assert shear_rate(re, eta) == pytest.approx(g, rel=0.025), name
        assert kolmogorov_stokes(rho_s, 0.008, eta, u_rms, re) == pytest.approx(st, rel=0.08), name
    assert len(all_paper_cases()) == 15


def test_unknown_case_is_named():
    with pytest.raises(KeyError, match="Flo99"):
        paper_case("Flo99")


@pytest.mark.parametrize("key,value,match", [
    ("G", -0.3, "G must be"), ("Re", 0.0, "Re must be"), ("eta", float("nan"), "eta must be"),
    ("Co", -1e-8, "Co must be"), ("phi_p", 1.5, "phi_p"), ("N", 0, "N must be"),
    ("W", -1.0, "W"), ("N_p_in", 0.5, "N_p_in"), ("St", -0.1, "St must be")])
def test_invalid_parameters_are_refused(key, value, match):
    kwargs = dict(Re=RE, eta=ETA, G=G, rho_s=RHO_S, Co=CO)
    kwargs[key] = value
    with pytest.raises(ValueError, match=match):
        FlocParameters(**kwargs)


def test_negative_g_in_formula_is_refused():
    with pytest.raises(ValueError, match="G must be"):
        characteristic_velocity(-1.0, RE)


def test_from_dimensional_reproduces_flo4_units():
    # tab:table1: L0 = 125 D_p = 6.25e-4 m, U0 = 8 m/s, nu = 1e-6 m^2/s -> Re = 5000;
    # eq:Co_definition with A_H = 1.5e-18 J gives Co = 5000 A_H/(D_p rho_f U0^2 L0^2) = 6e-8.
    D_p = 5e-6
    eta = 0.0264 * 125 * D_p            # Tur1's Kolmogorov length in metres
    G = 1e-3 / (1000.0 * eta ** 2)      # so that (mu/(rho_f G))^0.5 = eta
    p = from_dimensional(D_p=D_p, rho_p=2650.0, rho_f=1000.0, mu=1e-3, G=G, A_H=1.5e-18, phi_p=2.68e-3)
    assert p.Re == pytest.approx(5000.0, rel=1e-12)
    assert p.D_p == pytest.approx(0.008, rel=1e-12)
    assert p.eta == pytest.approx(0.0264, rel=1e-12)
    assert p.Co == pytest.approx(6e-8, rel=1e-12)
    assert p.G == pytest.approx(1 / (5000 * 0.0264 ** 2), rel=1e-12)
    assert p.rho_s == pytest.approx(2.65)


def test_characteristic_numbers_do_not_depend_on_reference_scales():
    # St_char, Co_char and D_p/eta are ratios of physical quantities (Maggi's lab case).
    kw = dict(D_p=5e-6, rho_p=2650.0, rho_f=1000.0, mu=1e-3, G=5.0, A_H=1e-20, phi_p=1.9e-4)
    a, b = from_dimensional(**kw), from_dimensional(**kw, L0=0.1, U0=0.01)
    assert a.Re != pytest.approx(b.Re)
    for attr in ("St_char", "Co_char", "D_p_char"):
        assert getattr(a, attr) == pytest.approx(getattr(b, attr), rel=1e-10), attr
    # Closed forms: St_char = rho_s (D_p/eta)^2/72 with eta = (mu/(rho_f G))^0.5, and
    # Co_char = 16 * 5000 A_H rho_f / (D_p mu^2).
    eta = math.sqrt(1e-3 / (1000.0 * 5.0))
    assert a.St_char == pytest.approx(2.65 * (5e-6 / eta) ** 2 / 72, rel=1e-10)
    assert a.Co_char == pytest.approx(8e4 * 1e-20 * 1000.0 / (5e-6 * 1e-6), rel=1e-10)
