"""Calibration: fits recover known coefficients from noisy synthetic data made by the models."""
import numpy as np
import pytest

from coupler.models.calibration import (calibrate, fit_growth, fit_k2, fit_k2_char_law,
                                        fit_k2_law, fit_power_law, r_squared)
from coupler.models.fractal import k2_from_characteristic, k2_from_st_co_g
from coupler.models.frames_io import read_frames
from coupler.models.paper_cases import all_paper_cases, paper_case
from coupler.models.variable_nf import present_model

FLO4 = paper_case("Flo4")


def synthetic_frames(params, t, a1, a2, a3, noise=0.02, seed=0):
    """frames.csv-like columns from the present model, with multiplicative noise on the
    excess over the single-particle values (D_f > D_p, N_p > 1, n_f > 1 as in real data)."""
    rng = np.random.default_rng(seed)
    m = present_model(params, t, a1, a2, a3)
    jitter = lambda: 1.0 + noise * rng.standard_normal(t.size)  # noqa: E731
    return {"time": t, "N_p_mean": 1.0 + (m.N_p - 1.0) * jitter(),
            "D_f_mean": params.D_p * (1.0 + (m.D_f_over_D_p - 1.0) * jitter()),
            "n_f_mean": 1.0 + (m.n_f - 1.0) * jitter()}


def test_r_squared_definition():
    assert r_squared([1, 2, 3], [1, 2, 3]) == 1.0
    assert r_squared([1, 2, 3], [2, 2, 2]) == 0.0       # the mean explains nothing


def test_fit_k2_recovers_exponent():
    rng = np.random.default_rng(1)
    d = rng.uniform(1.0, 6.0, 400)
    n = d ** 0.45 + 0.02 * rng.standard_normal(d.size)
    fit = fit_k2(d, n)
    # standard deviation over seeds 3.7e-4; 0.005 is > 10 of them
    assert fit.k2 == pytest.approx(0.45, abs=0.005)
    assert fit.r_squared > 0.95 and fit.n_points == 400


def test_fit_k2_errors():
    with pytest.raises(ValueError, match="no frame with D_f > D_p"):
        fit_k2([1.0, 1.0, 1.0], [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="below 1"):
        fit_k2([0.5, 2.0], [1.0, 1.3])


def test_fit_growth_recovers_np_eq_and_b():
    rng = np.random.default_rng(2)
    t = np.linspace(0.0, 8000.0, 600)
    N_p = 1.0 / ((1.0 - 1.0 / 20.0) * np.exp(-1e-3 * t) + 1.0 / 20.0)   # eq:Our new model Np,local
    fit = fit_growth(t, 1.0 + (N_p - 1.0) * (1.0 + 0.03 * rng.standard_normal(t.size)))
    assert fit.N_p_eq == pytest.approx(20.0, rel=0.02)
    assert fit.b == pytest.approx(-1e-3, rel=0.02)
    with pytest.raises(ValueError, match="no flocculation"):
        fit_growth(t, np.ones_like(t))


@pytest.mark.parametrize("target", ["Df", "Np"])
def test_calibrate_present_model_recovers_coefficients(target):
    t = np.arange(0.0, 15000.0, 20.0)
    frames = synthetic_frames(FLO4, t, a1=8.0, a2=0.5, a3=1.0, noise=0.02)
    cal = calibrate(frames, FLO4, "present", target)
    # 2 % noise on 750 frames: the coefficients are determined to ~0.3 %; 3 % is ~10 sigma.
    assert cal.coefficients["a1"] == pytest.approx(8.0, rel=0.03)
    assert cal.coefficients["a2"] == pytest.approx(0.5, rel=0.03)
    assert cal.coefficients["a3"] == pytest.approx(1.0, rel=0.03)
    assert cal.r_squared["D_f_mean"] > 0.98 and cal.r_squared["n_f_mean"] > 0.98


def test_calibrate_other_case_and_coefficients():
    p = paper_case("Flo9")
    t = np.arange(0.0, 8000.0, 10.0)
    frames = synthetic_frames(p, t, a1=3.0, a2=1.5, a3=2.0, noise=0.03, seed=5)
    cal = calibrate(frames, p, "present", "Df")
    # spread over noise seeds < 0.5 % for each coefficient; 5 % is > 10 of it
    for key, true in (("a1", 3.0), ("a2", 1.5), ("a3", 2.0)):
        assert cal.coefficients[key] == pytest.approx(true, rel=0.05), key
    assert cal.k2 == pytest.approx(2.0 * float(k2_from_characteristic(p.St_char, p.Co_char)), rel=0.05)


def test_combined_calibration_on_present_model_gives_papers_coefficients():
    """If Flo4's D_f(t) follows the present model with the paper's a1 = 8, a2 = 0.5, a3 = 1,
    calibrating the combined model on it (target D_f, as in section 5) must give the paper's
    combined a1 = 2, a2 = 0.5: equal to them at the one significant figure the paper gives
    (a1 in [1.5, 2.5), a2 in [0.45, 0.55)). Noise-free data over Flo4's t <= 20,000."""
    t = np.linspace(0.0, 20000.0, 500)
    m = present_model(FLO4, t, 8.0, 0.5, 1.0)
    frames = {"time": t, "N_p_mean": m.N_p, "D_f_mean": m.D_f, "n_f_mean": m.n_f}
    cal = calibrate(frames, FLO4, "combined", "Df")
    assert 1.5 <= cal.coefficients["a1"] < 2.5
    assert 0.45 <= cal.coefficients["a2"] < 0.55
    assert cal.r_squared["D_f_mean"] > 0.99


def test_calibrate_refuses_bad_options():
    t = np.linspace(0.0, 1e4, 50)
    frames = synthetic_frames(FLO4, t, 8.0, 0.5, 1.0)
    with pytest.raises(ValueError, match="model must be"):
        calibrate(frames, FLO4, "best")
    with pytest.raises(ValueError, match="target must be"):
        calibrate(frames, FLO4, "present", "D_g")
    with pytest.raises(ValueError, match="n_f_lar_mean"):
        calibrate(frames, FLO4, "present", nf_column="n_f_lar_mean")


def test_refit_k2_law_recovers_papers_exponents():
    cases = all_paper_cases()
    St, Co, G = (np.array([getattr(p, k) for p in cases]) for k in ("St", "Co", "G"))
    exact = k2_from_st_co_g(St, Co, G)
    for space in ("linear", "log"):
        law = fit_k2_law(St, Co, G, exact, space)
        assert law.prefactor == pytest.approx(0.44, rel=1e-6)
        for name, e in zip(("St", "Co", "G"), (-0.018, 0.096, -1.5)):
            assert law.exponents[name] == pytest.approx(e, abs=1e-6)
        assert law.r_squared == pytest.approx(1.0, abs=1e-10)
    rng = np.random.default_rng(3)
    noisy = exact * (1.0 + 0.02 * rng.standard_normal(exact.size))
    law = fit_k2_law(St, Co, G, noisy)
    # 2 % noise, 15 runs: exponent standard deviations (200 seeds) 0.006 (St), 0.0045 (Co),
    # 0.02 (G); the tolerances are 4-5 of them
    assert law.exponents["St"] == pytest.approx(-0.018, abs=0.03)
    assert law.exponents["Co"] == pytest.approx(0.096, abs=0.02)
    assert law.exponents["G"] == pytest.approx(-1.5, abs=0.08)
    assert law.r_squared > 0.97


def test_refit_k2_char_law_recovers_papers_coefficients():
    cases = all_paper_cases()
    st_c = np.array([p.St_char for p in cases])
    co_c = np.array([p.Co_char for p in cases])
    law = fit_k2_char_law(st_c, co_c, k2_from_characteristic(st_c, co_c))
    assert 1.0 / law.prefactor == pytest.approx(1.3e5, rel=1e-6)
    assert law.exponents == pytest.approx({"St_char": -1.9, "Co_char": 0.1}, abs=1e-6)


def test_refit_errors_are_clear():
    with pytest.raises(ValueError, match="need at least 5"):
        fit_k2_law([0.1, 0.2, 0.3, 0.4], [1e-8, 2e-8, 3e-8, 5e-8], [0.3, 0.5, 0.7, 0.1], [0.1, 0.2, 0.3, 0.4])
    with pytest.raises(ValueError, match="do not vary St, Co, G independently"):
        fit_k2_law([0.02] * 6, [1e-9, 1e-8, 2e-8, 3e-8, 6e-8, 1e-7], [0.29] * 6, np.linspace(0.2, 0.6, 6))
    with pytest.raises(ValueError, match="k2 must be finite and > 0"):
        fit_power_law({"x": [1, 2, 3]}, [0.1, -0.2, 0.3])
    with pytest.raises(ValueError, match="space must be"):
        fit_power_law({"x": [1, 2, 3]}, [0.1, 0.2, 0.3], space="loglog")


def _write(path, text):
    path.write_text(text)
    return path


def test_read_frames_columns_and_errors(tmp_path):
    head = "time,N_f,N_p_mean,D_f_mean,D_g_mean,n_f_mean,n_f_lar_mean,D_f_max,theta_big\n"
    good = _write(tmp_path / "frames.csv", "# from coupler analyse\n" + head +
                  "2,900,1.11,0.0085,0.008,1.01,,0.02,0\n0,10000,1,0.008,0.008,1,,0.008,0\n"
                  "4,800,1.25,0.009,0.0082,1.03,1.4,0.03,0.01\n")
    fr = read_frames(good, ("time", "N_p_mean", "D_f_mean", "n_f_mean", "n_f_lar_mean"))
    assert fr["time"].tolist() == [0.0, 2.0, 4.0]                  # sorted by time
    assert np.isnan(fr["n_f_lar_mean"][0]) and fr["n_f_lar_mean"][2] == 1.4
    with pytest.raises(FileNotFoundError, match="nope.csv"):
        read_frames(tmp_path / "nope.csv")
    with pytest.raises(ValueError, match="missing column.*n_f_mean"):
        read_frames(_write(tmp_path / "a.csv", "time,N_p_mean,D_f_mean\n0,1,1\n1,1,1\n2,1,1\n"))
    with pytest.raises(ValueError, match="row 3, column D_f_mean: not a number"):
        read_frames(_write(tmp_path / "b.csv", head + "0,1,1,0.008,0,1,,0,0\n1,1,1,abc,0,1,,0,0\n"
                                                      "2,1,1,0.008,0,1,,0,0\n"))
    with pytest.raises(ValueError, match="repeated time"):
        read_frames(_write(tmp_path / "c.csv", head + "0,1,1,0.008,0,1,,0,0\n0,1,1,0.008,0,1,,0,0\n"
                                                      "2,1,1,0.008,0,1,,0,0\n"))
    with pytest.raises(ValueError, match="empty file"):
        read_frames(_write(tmp_path / "d.csv", ""))
    with pytest.raises(ValueError, match="1 data row"):
        read_frames(_write(tmp_path / "e.csv", head + "0,1,1,0.008,0,1,,0,0\n"))


def test_refit_of_k2_char_law_on_papers_k2_reproduces_its_coefficients():
    """Section 5 fitted eq:fitting_k2 (R^2 0.97) and eq:fitting_k2_char (R^2 0.86) to the
    same 15 k_2 values. Taking eq:fitting_k2 as a stand-in for those values and refitting
    eq:fitting_k2_char by least squares in k_2 gives back St_char^-1.9 Co_char^0.1 / 1.3e5:
    exponents within the rounding of their printed digits (+-0.05), and C within 10 %,
    since C trades off against the St_char exponent (0.02 in it is 11 % in C at Flo1-5's
    St_char = 3.4e-3, which dominate a fit in k_2). A fit in ln k_2 does not (exponent
    -0.66): the paper's fit, and its R^2, are in k_2 itself."""
    cases = all_paper_cases()
    proxy = k2_from_st_co_g(*(np.array([getattr(p, k) for p in cases]) for k in ("St", "Co", "G")))
    st_c = np.array([p.St_char for p in cases])
    co_c = np.array([p.Co_char for p in cases])
    law = fit_k2_char_law(st_c, co_c, proxy, space="linear")
    assert law.exponents["St_char"] == pytest.approx(-1.9, abs=0.05)
    assert law.exponents["Co_char"] == pytest.approx(0.1, abs=0.05)
    assert 1.0 / law.prefactor == pytest.approx(1.3e5, rel=0.10)
    log_law = fit_k2_char_law(st_c, co_c, proxy, space="log")
    assert abs(log_law.exponents["St_char"] + 1.9) > 0.5
