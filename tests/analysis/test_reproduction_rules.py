"""The rules that judge the paper's growth-rate, cohesion-sweep and section-5 findings, on
synthetic realisations whose answer is known: rate curves that cross where we put the
crossing, n_f series made by the paper's own laws and model."""
import csv

import numpy as np
import pytest

from coupler.models.fractal import k2_from_characteristic, k2_from_st_co_g
from coupler.models.paper_cases import FLOCCULATION, paper_case
from coupler.models.variable_nf import present_model
from coupler.reproduction.rules import PARAM
from test_reproduction import D_P, outcome, realisation

G_CASES = ("Flo9", "Flo8", "Flo7", "Flo6")          # G rising


def rate_fit(r0: float, b2: float) -> dict:
    """eq:fitting_Df coefficients whose growth rate b_1 b_2 e^{b_2 t} starts at r0."""
    return {"b1": r0 / b2, "b2": b2}


@pytest.mark.parametrize("t_cross,early,verdict", [
    (5.0, True, "reproduced"),
    (50.0, True, "partly"),            # they cross, but ten times later than the paper's t = 5
    (None, True, "not"),               # the same decay: the early order never reverses
    (5.0, False, "not"),               # weaker turbulence faster from the start
])
def test_growth_rates_that_cross_after_the_early_stage(tmp_path, t_cross, early, verdict):
    for k, case in enumerate(G_CASES):
        r0 = 1e-4 * 1.2 ** (k if early else -k)
        b2 = -0.01 - (k * np.log(1.2) / t_cross if t_cross else 0.0)
        for i in range(2):
            realisation(tmp_path, f"{case}_s", f"seed{i}", case, fit=rate_fit(r0, b2))
    o = outcome(tmp_path, "G_rate_crossover")
    assert o.verdict == verdict, o
    if t_cross:
        assert f"crossings at t = {t_cross:.3g}" in o.ours or not early


def test_a_growth_rate_finding_waits_for_the_whole_sweep(tmp_path):
    for case in ("Flo9", "Flo6"):
        realisation(tmp_path, f"{case}_s", "run", case, fit=rate_fit(1e-4, -0.01))
    o = outcome(tmp_path, "G_rate_crossover")
    assert o.verdict == "pending" and "not run yet: Flo7, Flo8" in o.note


def test_a_growth_rate_finding_waits_for_every_plateau(tmp_path):
    """A run collected part-way has a provisional onset t_eq, the end of its fit."""
    for k, case in enumerate(G_CASES):
        realisation(tmp_path, f"{case}_s", "run", case, reached=case != "Flo6",
                    fit=rate_fit(1e-4 * 1.2 ** k, -0.01 - k * np.log(1.2) / 5.0))
    o = outcome(tmp_path, "G_rate_crossover")
    assert o.verdict == "pending", o
    assert "no plateau yet in some cases; so far it would be 'reproduced'" in o.note


@pytest.mark.parametrize("fastest,overtaken_at,verdict", [
    ("Flo12", 30.0, "reproduced"),     # St = 0.77, the nearest to 1, then overtaken
    ("Flo12", 10.0, "partly"),         # overtaken before t = 20
    ("Flo13", None, "not"),            # St = 1.92 fastest and never overtaken
])
def test_intermediate_stokes_numbers_grow_fastest_at_first(tmp_path, fastest, overtaken_at,
                                                            verdict):
    for case in ("Flo10", "Flo11", "Flo12", "Flo13"):
        if case == fastest:
            r0, b2 = 2e-4, -0.01 - (np.log(2.0) / overtaken_at if overtaken_at else 0.0)
        else:
            r0, b2 = 1e-4, -0.01
        realisation(tmp_path, f"{case}_s", "run", case, fit=rate_fit(r0, b2))
    o = outcome(tmp_path, "St_rate")
    assert o.verdict == verdict, o


def test_flo5_without_a_plateau_is_judged_only_at_the_papers_time(tmp_path):
    realisation(tmp_path / "short", "Flo5_s", "run", "Flo5", reached=False)
    o = outcome(tmp_path / "short", "Co_slow")
    assert o.verdict == "pending" and "about t = 20000" in o.note
    realisation(tmp_path / "plateau", "Flo5_s", "run", "Flo5", reached=True)
    assert outcome(tmp_path / "plateau", "Co_slow").verdict == "not"
    realisation(tmp_path / "long", "Flo5_s", "run", "Flo5", reached=False, t_end=20000.0)
    assert outcome(tmp_path / "long", "Co_slow").verdict == "reproduced"


@pytest.mark.parametrize("d_f4,verdict", [(0.014, "reproduced"), (0.010, "not")])
def test_the_transient_inversion_of_flo4_and_flo5(tmp_path, d_f4, verdict):
    # Flo4: more flocs (fewer particles each), looser (k2 0.1); Flo5: compact (k2 0.3);
    # two seeds each, alike, so that the seed spread is known (and nil)
    for seed in ("seed1", "seed2"):
        realisation(tmp_path, "Flo4_s", seed, "Flo4", d_f=d_f4, n_f_eq=1500.0, k2=0.1)
        realisation(tmp_path, "Flo5_s", seed, "Flo5", d_f=0.012, n_f_eq=1000.0, k2=0.3)
    o = outcome(tmp_path, "Co_transient_inversion")
    assert o.verdict == verdict, o
    assert "t <= 100" in o.note                 # the onset of equilibrium ends the transient


def test_big_flocs_grow_for_less_time_in_flo14(tmp_path):
    for i in range(2):
        realisation(tmp_path / "yes", "Flo9_s", f"seed{i}", "Flo9", growth=4.8)
        realisation(tmp_path / "yes", "Flo14_s", f"seed{i}", "Flo14", growth=2.0)
    assert outcome(tmp_path / "yes", "dt_big_gro_Flo14").verdict == "reproduced"
    for i in range(2):
        realisation(tmp_path / "no", "Flo9_s", f"seed{i}", "Flo9", growth=2.0)
        realisation(tmp_path / "no", "Flo14_s", f"seed{i}", "Flo14", growth=4.8)
    assert outcome(tmp_path / "no", "dt_big_gro_Flo14").verdict == "not"
    # one seed each: the spread is unknown, so the reversal is not resolved either
    realisation(tmp_path / "one", "Flo9_s", "run", "Flo9", growth=2.0)
    realisation(tmp_path / "one", "Flo14_s", "run", "Flo14", growth=4.8)
    assert outcome(tmp_path / "one", "dt_big_gro_Flo14").verdict == "partly"


# ---- section 5 ---------------------------------------------------------------------------------

def model_realisation(results, run, case, a1, a2, noise=0.0, t_end=2000.0):
    """A realisation whose N_p, n_f and D_f follow the present model (a_3 = 1) exactly,
    or with relative noise of ``noise`` on n_f."""
    d = realisation(results, run, "run", case, t_end=t_end)
    t = np.arange(0.0, t_end + 1)
    pred = present_model(paper_case(case), t, a1, a2, 1.0, clip_to_compact=True)
    n_f = pred.n_f * (1.0 + noise * np.random.default_rng(3).standard_normal(t.size))
    with open(d / "frames.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    col = {name: k for k, name in enumerate(rows[0])}
    for row, n, nf, df in zip(rows[1:], pred.N_p, n_f, pred.D_f):
        row[col["N_p_mean"]], row[col["n_f_mean"]], row[col["D_f_mean"]] = n, nf, df
    with open(d / "frames.csv", "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    return d


@pytest.mark.parametrize("a1,verdict", [(8.0, "reproduced"), (20.0, "not")])
def test_the_present_model_calibrated_on_flo4_recovers_its_coefficients(tmp_path, a1, verdict):
    model_realisation(tmp_path, "Flo4_s", "Flo4", a1, 0.5)
    o = outcome(tmp_path, "a1_a2_present")
    assert o.verdict == verdict, o
    assert o.ours.startswith(f"a_1 {a1:.3g} (1), a_2 0.5 (1)"), o.ours


def test_the_robustness_to_a1_is_the_models_own_change_of_d_f(tmp_path):
    from coupler.reproduction.model_rules import a1_robustness
    from coupler.reproduction.results import load_results
    model_realisation(tmp_path, "Flo4_s", "Flo4", 8.0, 0.5)
    data = load_results(str(tmp_path))
    assert a1_robustness("Flo4", (8.0,))(data).verdict == "reproduced"   # no change at all
    t = np.arange(0.0, 2001)
    ref = present_model(paper_case("Flo4"), t, 8.0, 0.5, clip_to_compact=True).D_f
    change = max(np.max(np.abs(present_model(paper_case("Flo4"), t, a, 0.5,
                                             clip_to_compact=True).D_f / ref - 1))
                 for a in (2.0, 32.0))
    o = outcome(tmp_path, "a1_robust")
    assert o.ours == f"largest change of D_f {change:.3g} (1)", o.ours
    assert o.verdict == ("reproduced" if change <= 0.25 else
                         "partly" if change <= 0.5 else "not")


@pytest.mark.parametrize("k2_5,verdict", [(0.3, "reproduced"), (0.1, "not")])
def test_one_constant_k2_for_flo4_and_flo5(tmp_path, k2_5, verdict):
    rng = np.random.default_rng(5)
    realisation(tmp_path, "Flo4_s", "run", "Flo4", k2=0.1, rng=rng)
    realisation(tmp_path, "Flo5_s", "run", "Flo5", k2=k2_5, rng=rng)
    # a little scatter about each power law, so that each case's own misfit is not zero
    for case in ("Flo4", "Flo5"):
        path = tmp_path / f"{case}_s" / "run" / "frames.csv"
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
        k = rows[0].index("n_f_mean")
        for j, row in enumerate(rows[1:]):
            row[k] = float(row[k]) * (1.0 + 0.002 * np.sin(1.7 * j))
        with open(path, "w", newline="") as fh:
            csv.writer(fh).writerows(rows)
    o = outcome(tmp_path, "k2_Flo4_Flo5")
    assert o.verdict == verdict, o
    assert "n_f = 2 at D_f/D_p Flo4 1024 (1)" in o.ours      # 2^(1/k2), k2 = 0.1


def all_cases(results, k2_of, flocless=(), d_f_flocless=D_P):
    """One realisation per paper case whose n_f = (D_f/D_p)^k2 with k2 = ``k2_of(case)``;
    in the cases ``flocless`` the mean D_f rises only to ``d_f_flocless`` (default: every
    particle stays single)."""
    for case in FLOCCULATION:
        realisation(results, f"{case}_s", "run", case, t_end=150.0,
                    d_f=d_f_flocless if case in flocless else 0.02, k2=float(k2_of(case)))


def test_the_k2_law_refitted_on_data_that_follow_it(tmp_path):
    all_cases(tmp_path, lambda c: k2_from_st_co_g(PARAM[c]["St"], PARAM[c]["Co"], PARAM[c]["G"]),
              flocless=("Flo1",))
    o = outcome(tmp_path, "k2_law")
    assert o.verdict == "reproduced", o
    assert "G -1.5" in o.ours and "R^2 1.00 (14 cases)" in o.ours
    assert "left out: Flo1 (mean D_f at most 1 D_p (needs > 1.2)" in o.note


def test_a_case_with_hardly_any_flocs_has_no_k2_and_no_n_f_to_match(tmp_path):
    """Flo1's weak cohesion: mean D_f at most 1.1 D_p, n_f near 1 whatever k_2 (flocs of
    one or two particles have n_f = 1). Its k_2 is left out of the power-law verdict and
    the refit, and eq:fitting_nf is not judged on it (not counted as a miss)."""
    all_cases(tmp_path, lambda c: k2_from_st_co_g(PARAM[c]["St"], PARAM[c]["Co"], PARAM[c]["G"]),
              flocless=("Flo1",), d_f_flocless=1.1 * D_P)
    o = outcome(tmp_path, "k2_law")
    assert o.verdict == "reproduced" and "R^2 1.00 (14 cases)" in o.ours, o
    assert "left out: Flo1 (mean D_f at most 1.1 D_p (needs > 1.2)" in o.note
    o = outcome(tmp_path, "k2_power_law")
    assert o.ours.startswith("Flo1: k_2 undetermined (mean D_f at most 1.1 D_p"), o
    assert o.verdict == "reproduced", o          # the 14 cases with flocs all fit
    o = outcome(tmp_path, "a3")
    assert "Flo1 no flocs (mean D_f <= 1.2 D_p)" in o.ours and o.verdict != "pending", o


def test_the_characteristic_law_and_a3_on_data_that_follow_them(tmp_path):
    def k2(c):
        p = paper_case(c)
        return k2_from_characteristic(p.St_char, p.Co_char)
    all_cases(tmp_path, k2)
    o = outcome(tmp_path, "k2_char_law")
    assert o.verdict == "reproduced" and "St_char -1.9" in o.ours, o
    o = outcome(tmp_path, "a3")
    assert o.verdict == "reproduced", o


def test_a_law_refit_waits_for_cases_that_vary_every_parameter(tmp_path):
    for case in ("Flo6", "Flo7", "Flo8", "Flo9", "Flo10", "Flo11"):
        realisation(tmp_path, f"{case}_s", "run", case, k2=0.3)
    o = outcome(tmp_path, "k2_law")
    assert o.verdict == "pending" and "do not vary" in o.note, o


def test_a_case_without_flocs_leaves_a_model_finding_pending(tmp_path):
    realisation(tmp_path, "Flo4_s", "run", "Flo4", d_f=D_P)     # D_f = D_p throughout
    o = outcome(tmp_path, "a1_a2_present")
    assert o.verdict == "pending" and o.note.startswith("no fit: "), o


def test_the_summary_of_section_4_3_is_judged_through_its_parts(tmp_path):
    from coupler.reproduction import claims
    from coupler.reproduction.rules import Outcome
    parts = ["G_D_f", "G_n_f_lar", "St_size", "St_n_f_lar", "Co_size"]
    summary = claims.all_of(parts)

    def judged(verdicts):
        saved = list(claims.CLAIMS)
        try:
            claims.CLAIMS[:] = [claims.Claim(i, "", "", "", "", "", lambda d, v=v: Outcome("x", v))
                                for i, v in zip(parts, verdicts)]
            return summary({}).verdict
        finally:
            claims.CLAIMS[:] = saved
    assert judged(["reproduced"] * 5) == "reproduced"
    assert judged(["not"] * 5) == "not"
    assert judged(["reproduced"] * 4 + ["not"]) == "partly"
    assert judged(["reproduced"] * 4 + ["pending"]) == "pending"
    assert outcome(tmp_path, "summary_trends").verdict == "pending"     # nothing run


@pytest.mark.parametrize("late_rate,verdict", [
    (0.02, "reproduced"),   # the shares still move, at a tenth of their early rate
    (0.0, "not"),           # frozen before t_eq: no longer changing
    (0.5, "not"),           # as fast as early on: not slowly
])
def test_the_np_distribution_still_changing_slowly_before_t_eq(tmp_path, late_rate, verdict):
    """Shares of the N_p classes that move at 0.2 per 100 T0 over the first tenth of the
    flocculation stage (t_eq = 100) and at ``late_rate`` times that over its last tenth."""
    d = realisation(tmp_path, "Flo9_s", "run", "Flo9", t_end=300.0)
    with open(d / "frames.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    col = {name: k for k, name in enumerate(rows[0])}
    for row in rows[1:]:
        t = float(row[0])
        rate = 0.002 if t <= 10.0 else (0.002 * late_rate if t >= 90.0 else 0.0)
        share2 = 0.3 + rate * (t - (10.0 if t <= 10.0 else 90.0))
        n_f = float(row[col["N_f"]])
        row[col["N_f_2"]] = share2 * n_f
        row[col["N_f_1"]] = (1.0 - share2) * n_f
        row[col["N_f_3"]] = row[col["N_f_gt3"]] = 0.0
    with open(d / "frames.csv", "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    o = outcome(tmp_path, "np_dist_drift")
    assert o.verdict == verdict, o


def test_a_fit_over_runs_without_a_plateau_is_provisional(tmp_path):
    realisation(tmp_path, "Flo4_s", "run", "Flo4", k2=0.1, reached=False)
    realisation(tmp_path, "Flo5_s", "run", "Flo5", k2=0.3)
    o = outcome(tmp_path, "k2_Flo4_Flo5")
    assert o.verdict == "pending" and "so far it would be 'reproduced'" in o.note, o
