"""The reproduction report: compact results of runs, the paper's claims judged on them, and
docs/reproduction.md regenerated from the results folder."""
import csv
import json
import os
import re
import shutil

import numpy as np
import pytest

from coupler.cli import main
from coupler.reproduction.claims import CLAIMS, evaluate_all
from coupler.reproduction.rules import Outcome, approx_verdict
from coupler.reproduction.collect import paper_case_of, progress_table
from coupler.reproduction.report import render, replace_block
from coupler.reproduction.results import Spread, load_results

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BLOCKS = "".join(f"<!-- BEGIN {b} -->\n<!-- END {b} -->\n"
                 for b in ("runs", "equilibrium", "constraint", "ladder", "models", "verdicts", "claims"))
ETA, D_P = 0.018, 0.008


def _csv(path, header, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def realisation(results, run, name, case, reached=True, theta_big=0.2, d_f=0.012,
                t_end=300.0, n_f_eq=1000.0, rung_grid=64, role="campaign", rng=None,
                interp="linear", series=None, k2=0.1, growth=4.8, fit=None, wall_rate=2.0,
                members=3, finished=True, np2=None, psd_peak_bin=0):
    """A synthetic realisation: N_f falls to n_f_eq by t = 100 and stays; mean D_f rises to
    ``d_f``, and n_f = (D_f/D_p)^k2; theta_big is ``theta_big`` from then on; big flocs
    grow for ``growth``; ``fit``: the eq:fitting_Df fit's entries; 1 frame per T0; its run
    of ``members`` realisations takes ``wall_rate`` wall seconds per T0; ``np2``: the
    (theta_id_gro, theta_id_shr) of its flocs of two or more particles, where its analysis
    splits them out; its size distribution decays at 1.5 per D_p from the bin
    ``psd_peak_bin``, where it peaks, and is 0.9 times the peak below it."""
    rng = rng or np.random.default_rng(0)
    d = results / run / name
    d.mkdir(parents=True)
    t = np.arange(0.0, t_end + 1)
    ramp = np.minimum(t / 100.0, 1.0)
    n_f = 10000 - (10000 - n_f_eq) * ramp
    df = D_P + (d_f - D_P) * ramp
    n2 = 3000 * np.sin(np.pi * np.minimum(t / 150.0, 1.0)) + 50
    _csv(d / "frames.csv", ["time", "N_f", "N_f_1", "N_f_2", "N_f_3", "N_f_gt3", "N_p_mean",
                            "D_f_mean", "n_f_mean", "n_f_lar_mean", "D_f_max", "theta_big",
                            "overlap_p99"],
         [[ti, n, max(0.5 * (n - 1.5 * n2i), 0.0), n2i, 0.5 * n2i,
           max(0.5 * (n - 1.5 * n2i), 0.0), 10000 / n,
           dfi, (dfi / D_P) ** k2, 1.5, 3 * ETA, theta_big * r, 0.005]
          for ti, n, n2i, dfi, r in zip(t, n_f, n2, df, ramp)])
    ts = np.arange(0.0, t_end - 3, 3.0)
    _csv(d / "transitions.csv", ["t_start", "t_end", "theta_id", "theta_ad", "theta_br",
                                 "theta_id_gro", "theta_id_shr", "theta_big_id_shr",
                                 "theta_big_br", "theta_big_id_gro"]
         + (["theta_id_gro_np2", "theta_id_shr_np2"] if np2 else []),
         [[a, a + 3, 0.9, 0.05 + 0.001 * rng.standard_normal(), 0.03, 0.8, 0.1, 0.1, 0.018,
           0.16] + (list(np2) if np2 else []) for a in ts])
    _csv(d / "big_growth.csv", ["start", "end", "duration", "reason", "censored", "growth",
                                "growth_censored"],
         [[a, a + 9.0, 9.0, "small", 0, growth, 0] for a in ts[::5]])
    edges = 1.0 + 0.7 * np.arange(8)
    pdf = np.exp(-1.5 * (edges[:-1] - edges[psd_peak_bin]))
    pdf[:psd_peak_bin] = 0.9
    _csv(d / "size_distribution.csv", ["Df_over_Dp_lo", "Df_over_Dp_hi", "count", "pdf"],
         [[edges[i], edges[i + 1], 100, pdf[i]] for i in range(7)])
    _csv(d / "progress.csv", ["time", "fluid_step", "wall_s"],
         [[ti, int(20 * ti), wall_rate * ti] for ti in t[::10]])
    stage = {"reached": reached, "N_f_eq": n_f_eq, "t_eq": 100.0,
             "window_start": 2 * t_end / 3, "drift": 0.0 if reached else -0.2}
    summary = {"paper_case": case, "run": run, "realisation": name, "role": role,
               "members_in_run": members, "rung": {"grid": rung_grid, "sampling": "trilinear",
                                             "time_interpolation": interp,
                                             "contact": "rigid", "lubrication": "stable",
                                             "n_sub": None},
               "duration": t_end, "t_reached": t_end, "finished": finished,
               "wall_s": wall_rate * t_end,
               "eta": ETA, "d_p": D_P, "dT": 3.0, "stage": stage,
               "fit": {"r2": 0.99, **(fit or {})},
               "big_growth_mean_duration": 4.8}
    if series is not None:
        summary["series"] = series
    (d / "summary.json").write_text(json.dumps(summary))
    return d


def outcome(results, claim_id) -> Outcome:
    data = load_results(str(results))
    return dict((c.id, o) for c, o in evaluate_all(data))[claim_id]


def test_about_x_is_reproduced_within_a_quarter_or_two_seed_spreads():
    assert approx_verdict(Spread(0.24, 0.0, 3, True), 0.2) == "reproduced"
    assert approx_verdict(Spread(0.26, 0.0, 3, True), 0.2) == "partly"
    assert approx_verdict(Spread(0.31, 0.0, 3, True), 0.2) == "not"
    assert approx_verdict(Spread(0.29, 0.05, 3, True), 0.2) == "reproduced"   # 2 sd = 0.1
    assert approx_verdict(Spread(float("nan"), 0.0, 0, True), 0.2) == "pending"


def test_stretching_is_judged_on_the_flocs_that_can_change_shape(tmp_path):
    """theta_id,gro / theta_id,shr is 8 over all flocs in these synthetic runs (single
    particles that stay single count as gro). Over flocs of N_p >= 2 the finding stands
    only where that ratio is large too; results without the split wait for a new
    collection."""
    realisation(tmp_path / "old", "Flo6_48", "seed1", "Flo6")
    o = outcome(tmp_path / "old", "stretch_then_break")
    assert o.verdict == "pending" and "collect its runs again" in o.note
    assert outcome(tmp_path / "old", "gro_much_larger_shr").verdict == "reproduced"
    for ratio, verdict in ((1.02, "not"), (2.0, "partly"), (4.0, "reproduced")):
        res = tmp_path / f"r{ratio}"
        realisation(res, "Flo6_48", "seed1", "Flo6", np2=(0.05 * ratio, 0.05))
        o = outcome(res, "stretch_then_break")
        assert o.verdict == verdict and o.ours.startswith(f"{ratio:g} (1)")
        assert "over all flocs 8 (1)" in o.note
        assert outcome(res, "gro_much_larger_shr").verdict == "reproduced"


def test_the_size_distribution_shape_needs_its_peak_in_the_smallest_bin(tmp_path):
    """Exponential decay with its peak in the smallest bin in every case of the shear-rate
    sweep: reproduced. Where two cases peak further up, as our Flo8 and Flo9 do: partly."""
    for case in ("Flo6", "Flo7", "Flo8", "Flo9"):
        realisation(tmp_path / "first", case, "seed1", case)
        realisation(tmp_path / "later", case, "seed1", case,
                    psd_peak_bin=1 if case in ("Flo8", "Flo9") else 0)
    o = outcome(tmp_path / "first", "psd_shape")
    assert o.verdict == "reproduced"
    assert "Flo6: decay 1.5 (1) per D_p, R^2 1.00-1.00, peak in the first bin in 1 of 1" in o.ours
    o = outcome(tmp_path / "later", "psd_shape")   # an exponential still (R^2 >= 0.9)
    assert o.verdict == "partly" and "Flo9: decay" in o.ours and "R^2 0.9" in o.ours
    assert o.ours.endswith("peak in the first bin in 0 of 1")


def test_a_plateau_value_is_judged_only_at_equilibrium(tmp_path):
    for i, tb in enumerate((0.19, 0.21, 0.20)):
        realisation(tmp_path / "res", "Flo9_seeds", f"seed{i}", "Flo9", theta_big=tb)
    o = outcome(tmp_path / "res", "theta_big")
    assert o.verdict == "reproduced" and o.ours.startswith("0.2 ± 0.01 (3)")
    assert outcome(tmp_path / "res", "nf_plateau").verdict == "reproduced"
    assert outcome(tmp_path / "res", "dt_big_gro").verdict == "reproduced"

    for i in range(3):
        realisation(tmp_path / "big", "Flo9_seeds", f"seed{i}", "Flo9", theta_big=0.45)
    assert outcome(tmp_path / "big", "theta_big").verdict == "not"

    realisation(tmp_path / "running", "Flo9_seeds", "seed1", "Flo9", reached=False)
    o = outcome(tmp_path / "running", "theta_big")
    assert o.verdict == "pending" and "would be 'reproduced'" in o.note
    assert outcome(tmp_path / "running", "nf_plateau").verdict == "pending"

    # a plateau in a run collected part-way: provisional until the run is finished
    realisation(tmp_path / "part", "Flo9_seeds", "seed1", "Flo9", finished=False)
    assert outcome(tmp_path / "part", "theta_big").verdict == "pending"


@pytest.mark.parametrize("sizes,verdict", [
    ((0.010, 0.011, 0.012, 0.013), "reproduced"),     # D_f grows as G falls (Flo6 -> Flo9)
    ((0.013, 0.012, 0.011, 0.010), "not"),
    ((0.0110, 0.01101, 0.01102, 0.01103), "partly"),  # ordered, within the seed spread
])
def test_a_sweep_trend(tmp_path, sizes, verdict):
    rng = np.random.default_rng(1)
    for case, d_f in zip(("Flo6", "Flo7", "Flo8", "Flo9"), sizes):
        for i, jitter in enumerate((-1, 0, 1)):
            realisation(tmp_path, f"{case}_seeds", f"seed{i}", case, d_f=d_f + 2e-5 * jitter,
                        rng=rng)
    assert outcome(tmp_path, "G_D_f").verdict == verdict


@pytest.mark.parametrize("sizes,verdict", [
    ((0.0110, 0.0120, 0.0130, 0.0140), "reproduced"),
    # Flo6-8 of one seed each, 1e-5 apart: within the spread they borrow from Flo9's three
    # seeds (2e-5 / 0.014 relative), so unresolved, though their own spread is nil
    ((0.01100, 0.01101, 0.01102, 0.0140), "partly"),
])
def test_a_case_of_one_seed_is_given_the_pooled_seed_spread(tmp_path, sizes, verdict):
    for case, d_f in zip(("Flo6", "Flo7", "Flo8"), sizes):
        realisation(tmp_path, f"{case}_seeds", "seed1", case, d_f=d_f)
    for i, jitter in enumerate((-1, 0, 1)):
        realisation(tmp_path, "Flo9_seeds", f"seed{i}", "Flo9", d_f=sizes[3] + 2e-5 * jitter)
    o = outcome(tmp_path, "G_D_f")
    assert o.verdict == verdict
    assert "one-seed cases given the pooled seed spread, 0.14% of the mean" in o.ours


def test_a_sweep_of_one_seed_per_case_is_at_most_partly(tmp_path):
    """No case has several realisations: the spread is unknown, so no order is resolved,
    however far apart the cases lie, and none is reversed."""
    for sizes, case_order in (((0.010, 0.011, 0.012, 0.013), "ordered"),
                              ((0.013, 0.012, 0.011, 0.010), "reversed")):
        for case, d_f in zip(("Flo6", "Flo7", "Flo8", "Flo9"), sizes):
            realisation(tmp_path / case_order, f"{case}_seeds", "seed1", case, d_f=d_f)
        o = outcome(tmp_path / case_order, "G_D_f")
        assert o.verdict == "partly", case_order
        assert "seed spread unknown" in o.ours


def test_a_sweep_with_cases_missing_is_pending(tmp_path):
    for case in ("Flo6", "Flo9"):
        realisation(tmp_path, f"{case}_seeds", "seed1", case)
    o = outcome(tmp_path, "G_D_f")
    assert o.verdict == "pending" and "Flo7, Flo8" in o.note


def test_only_campaign_runs_count_and_the_best_rung_is_kept(tmp_path):
    realisation(tmp_path, "ladder", "held", "Flo9", theta_big=0.9, role="ladder")
    realisation(tmp_path, "coarse", "seed1", "Flo9", theta_big=0.9, rung_grid=48)
    for i in range(2):
        realisation(tmp_path, "seeds", f"seed{i}", "Flo9", theta_big=0.2)
    data = load_results(str(tmp_path))
    assert [r.name for r in data["Flo9"]] == ["seeds/seed0", "seeds/seed1"]
    assert outcome(tmp_path, "theta_big").verdict == "reproduced"


def test_the_claims_take_one_series_of_a_rung_the_one_at_equilibrium(tmp_path):
    """An ensemble stopped before its plateau and a series of solo runs at the same rung
    that reached it: the claims are judged on the series, not on a mix of both."""
    for i in range(3):
        realisation(tmp_path, "ensemble", f"seed{i}", "Flo9", reached=False, t_end=200.0)
        realisation(tmp_path, f"solo_seed{i}", "run", "Flo9", series="solo")
    data = load_results(str(tmp_path))
    assert [r.name for r in data["Flo9"]] == [f"solo_seed{i}/run" for i in range(3)]


@pytest.mark.parametrize("offset,verdict", [(0.0, "adequate"), (80.0, "differs")])
def test_a_rung_is_adequate_only_within_the_seed_spread(tmp_path, offset, verdict):
    from coupler.reproduction.report import ladder_table
    from coupler.reproduction.results import load_all
    for i, jitter in enumerate((-10.0, 0.0, 10.0)):
        realisation(tmp_path, "ladder", f"linear{i}", "Flo9", n_f_eq=1000 + jitter)
        realisation(tmp_path, "ladder", f"held{i}", "Flo9", n_f_eq=1000 + jitter + offset,
                    interp="held")
    table = ladder_table(load_all(str(tmp_path)))
    held = next(line for line in table.splitlines() if "u_f held" in line)
    assert held.endswith(f"| {verdict} |")
    assert "reference |" in next(line for line in table.splitlines() if "u_f linear" in line)


def test_the_runs_of_one_series_are_pooled_as_one_ensemble(tmp_path):
    """Three solo runs of one campaign entry (one per placement seed) form one rung of the
    ladder and one row of the equilibrium table, like a three-member ensemble."""
    from coupler.reproduction.report import equilibrium_table, ladder_table
    from coupler.reproduction.results import load_all
    for i, jitter in enumerate((-10.0, 0.0, 10.0)):
        realisation(tmp_path, "ladder", f"linear{i}", "Flo9", n_f_eq=1000 + jitter,
                    role="ladder")
        realisation(tmp_path, f"solo_seed{i}", "run", "Flo9", n_f_eq=1000 + jitter,
                    interp="held", role="ladder", series="solo")
    found = load_all(str(tmp_path))
    held = next(line for line in ladder_table(found).splitlines() if "u_f held" in line)
    assert "| solo (3) |" in held and held.endswith("| adequate |")
    row = next(line for line in equilibrium_table(found).splitlines() if "| solo" in line)
    assert "solo (solo_seed0, solo_seed1, solo_seed2) (ladder)" in row and "(3)" in row


def test_every_table_names_a_pooled_series_by_its_series(tmp_path):
    """Two solo campaign runs of one entry: the section-4.6 and model tables pool them in
    one row named after the series, not after its first run."""
    from coupler.reproduction.report import constraint_table, models_table
    from coupler.reproduction.results import load_all
    for i in range(2):
        realisation(tmp_path, f"Flo9_solo_seed{i}", "run", "Flo9", series="Flo9_solo",
                    n_f_eq=1000 + 10 * i)
    found = load_all(str(tmp_path))
    for table in (constraint_table(found), models_table(found)):
        row = next(line for line in table.splitlines() if "Flo9_solo" in line)
        assert "Flo9_solo (campaign)" in row and "seed" not in row and "(2)" in row


def _two_rungs(tmp_path, offset=0.0, seeds=3, wall_rate=1.0, t_end=300.0):
    """The reference rung (u_f linear: a three-member ensemble at 2 wall s per T0, N_f,eq
    1000 +- 10) and a cheaper one (u_f held: solo seeds at ``wall_rate``, N_f,eq shifted by
    ``offset``)."""
    from coupler.reproduction.results import load_all
    for i, jitter in enumerate((-10.0, 0.0, 10.0)):
        realisation(tmp_path, "ensemble", f"seed{i}", "Flo9", n_f_eq=1000 + jitter,
                    role="ladder", t_end=t_end)
    for i, jitter in enumerate((-10.0, 0.0, 10.0)[:seeds]):
        realisation(tmp_path, f"held_seed{i}", "run", "Flo9", n_f_eq=1000 + jitter + offset,
                    interp="held", role="ladder", series="held", members=1,
                    wall_rate=wall_rate, t_end=t_end)
    return load_all(str(tmp_path))


def test_the_ladder_costs_each_realisation_over_the_same_times(tmp_path):
    """The ensemble's 3 members share 2 wall s per T0 (0.185 h per 1000 T0 each); a solo
    seed at 1 s per T0 costs 0.278 h, 1.5 times as much. Against a shorter run, both are
    costed to the shorter run's end."""
    from coupler.reproduction.ladder import compare_rungs
    ref, held = compare_rungs(_two_rungs(tmp_path))["Flo9"]
    assert ref.reference and held.series == "held"
    assert ref.cost.mean == pytest.approx(2.0 / 3 * 1000 / 3600, rel=1e-3)
    assert held.cost.mean == pytest.approx(1000 / 3600, rel=1e-3) and held.cost.n == 3
    assert held.cost_ratio == pytest.approx(1.5, rel=1e-3)


@pytest.mark.parametrize("tolerance,offset,seeds,verdict,chosen", [
    (0.05, 0.0, 3, "adequate", "held"),      # bound 0 + 2 hypot(10, 10) / 1000 = 2.8% <= 5%
    (0.02, 0.0, 3, "adequate", "ensemble"),  # 2.8% > 2%: the reference rung
    (0.05, 25.0, 3, "adequate", "ensemble"),  # 2.5% <= 2.8%, but the bound 5.3% > 5%
    (0.07, 40.0, 3, "differs", "held"),      # 4% > 2.8%, but the bound 6.8% <= 7%
    (0.05, 0.0, 2, "pending", None),         # two seeds: not judged
])
def test_plan_takes_the_cheapest_judged_rung_whose_bound_meets_the_tolerance(
        tmp_path, tolerance, offset, seeds, verdict, chosen):
    from coupler.reproduction.ladder import cheapest_within, compare_rungs
    rows = compare_rungs(_two_rungs(tmp_path, offset, seeds, wall_rate=0.5))["Flo9"]
    assert rows[1].verdict.startswith(verdict)
    best = cheapest_within(rows, tolerance)
    assert (best.series if best else None) == chosen


def test_rungs_at_equilibrium_are_compared_over_their_common_times(tmp_path):
    """theta_big still rises inside the equilibrium stage (Flo9: +3.5% per 1000 T0), here
    by 0.1 per 100 T0 alike in both rungs. The cheaper rung's plateau starts at t = 100, the
    reference's at 200: over their own windows the cheaper one would average 0.05 (6.7%)
    lower, a difference of the windows and not of the rungs. Both are averaged over
    t = 200-300."""
    from coupler.reproduction.ladder import compare_rungs
    from coupler.reproduction.results import load_all
    _two_rungs(tmp_path)
    for path in tmp_path.glob("*/*/summary.json"):
        summary = json.loads(path.read_text())
        summary["stage"]["t_eq"] = 200.0 if summary["run"] == "ensemble" else 100.0
        path.write_text(json.dumps(summary))
        frames = path.parent / "frames.csv"
        with open(frames) as fh:
            rows = list(csv.reader(fh))
        col = rows[0].index("theta_big")
        for row in rows[1:]:
            row[col] = str(0.5 + float(row[0]) / 1000.0)
        _csv(frames, rows[0], rows[1:])
    ref, held = compare_rungs(load_all(str(tmp_path)))["Flo9"]
    assert held.at_equilibrium and held.judged and held.window == "equilibrium, t = 200-300"
    assert held.ref_stats["theta_big"].mean == pytest.approx(0.75)
    assert held.difference("theta_big") == pytest.approx(0.0, abs=1e-12)
    assert held.verdict == "adequate"


def test_a_rung_with_a_run_under_way_is_not_judged(tmp_path):
    """A run collected before its end may have a plateau that its continuation moves."""
    from coupler.reproduction.ladder import compare_rungs
    from coupler.reproduction.results import load_all
    _two_rungs(tmp_path)
    realisation(tmp_path, "held_seed3", "run", "Flo9", n_f_eq=1000, interp="held",
                role="ladder", series="held", members=1, finished=False)
    held = compare_rungs(load_all(str(tmp_path)))["Flo9"][1]
    assert len(held.realisations) == 4 and held.window != "equilibrium"
    assert held.verdict == "pending (a run has not reached its end)"
    assert not any(r.reached for r in held.realisations if not r.summary["finished"])


def test_plan_prints_the_equilibrium_ladder_of_the_results_folder(tmp_path, capsys):
    _two_rungs(tmp_path / "results", wall_rate=0.5)
    case = os.path.join(REPO, "cases", "Flo9_48_nsub12.toml")
    assert main(["plan", case, "--no-calibrate", "--tolerance", "0.05",
                 "--results", str(tmp_path / "results")]) == 0
    out = capsys.readouterr().out
    assert ("cheapest Flo9 rung within 0.05 against 64^3 trilinear, u_f linear, rigid "
            "contacts (ensemble, 3 realisations): 64^3 trilinear, u_f held, rigid contacts "
            "(held, 3 realisations, adequate); cost 0.75 x the reference") in out
    assert main(["plan", case, "--no-calibrate", "--tolerance", "0.05",
                 "--results", str(tmp_path / "nowhere")]) == 0
    assert "no results folder" in capsys.readouterr().out


def test_a_ladder_figure_for_each_case_with_several_rungs(tmp_path):
    from coupler.reproduction.report import ladder_figures
    from coupler.reproduction.results import load_all
    for i in range(3):
        realisation(tmp_path, "ladder", f"linear{i}", "Flo9", n_f_eq=1000 + 10 * i)
        realisation(tmp_path, "ladder", f"held{i}", "Flo9", n_f_eq=1100, interp="held")
    realisation(tmp_path, "flo6", "seed1", "Flo6")      # one rung only: no figure
    written = ladder_figures(load_all(str(tmp_path)), str(tmp_path / "figures"))
    assert [os.path.basename(p) for p in written] == ["ladder_Flo9.png",
                                                      "ladder_pareto_Flo9.png"]
    assert all(os.path.getsize(p) > 10000 for p in written)


def test_every_claim_is_judged_without_any_run(tmp_path):
    (tmp_path / "empty").mkdir()
    results = evaluate_all(load_results(str(tmp_path / "empty")))
    assert len(results) == len(CLAIMS) and {o.verdict for _, o in results} == {"pending"}
    assert len({c.id for c in CLAIMS}) == len(CLAIMS)


def test_the_committed_plateau_verdicts_follow_the_current_rule(tmp_path):
    """Each collected summary's plateau verdict is what equilibrium_stage gives on its
    frames.csv today; after a change to the rule, `coupler results restage` (then
    `coupler results report`) brings them up to date."""
    from coupler.reproduction.collect import restage
    shutil.copytree(os.path.join(REPO, "results"), tmp_path / "results")
    assert restage(str(tmp_path / "results")) == [], "run `coupler results restage`"


def test_restage_rewrites_a_stale_verdict_and_refuses_a_moved_window(tmp_path):
    from coupler.reproduction.collect import restage
    real = tmp_path / "res" / "Flo9_48_nsub12_seed1" / "run"
    shutil.copytree(os.path.join(REPO, "results", "Flo9_48_nsub12_seed1", "run"), real)
    summary = json.loads((real / "summary.json").read_text())
    fresh = dict(summary["stage"])
    summary["stage"].update(reached=not fresh["reached"], drift_err=0.0)
    (real / "summary.json").write_text(json.dumps(summary))
    assert main(["results", "restage", "--results", str(tmp_path / "res")]) == 0
    assert json.loads((real / "summary.json").read_text())["stage"] == pytest.approx(fresh)
    summary["stage"] = dict(fresh, t_eq=fresh["t_eq"] + 5.0)
    (real / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(ValueError, match="Flo9_48_nsub12_seed1/run: collect them again"):
        restage(str(tmp_path / "res"))
    assert main(["results", "restage", "--results", str(tmp_path / "nowhere")]) == 2


def test_paper_cases_from_names_and_progress_over_segments(tmp_path):
    assert paper_case_of("Flo9_64_seeds") == "Flo9"
    assert paper_case_of("Flo11_seed2") == "Flo11"
    assert paper_case_of("flo10_13_64_seeds") == "Flo10"
    assert paper_case_of("seed1") is None
    log = tmp_path / "coupler.log"
    log.write_text("t =    10.000 / 100  step     200  N_f =  9000  wall 0:01:40  ETA 0:15:00\n"
                   "t =    20.000 / 100  step     400  N_f =  8000  wall 0:03:20  ETA 0:13:20\n"
                   "resumed from ckpt at t = 20\n"
                   "t =    30.000 / 100  step     600  N_f =  7000  wall 0:01:00  ETA 0:07:00\n")
    assert progress_table(str(log)) == [(10.0, 200, 100.0), (20.0, 400, 200.0),
                                        (30.0, 600, 260.0)]


def test_the_report_fills_every_block_and_names_what_is_missing(tmp_path):
    for i in range(2):
        realisation(tmp_path / "res", "Flo9_seeds", f"seed{i}", "Flo9")
    text = render(str(tmp_path / "res"), "# doc\n" + BLOCKS)
    assert "| Flo9_seeds | campaign | Flo9 | 64^3, trilinear, linear, rigid, automatic | 2 |" in text
    assert "findings:" in text and "`theta_big`" in text
    with pytest.raises(ValueError, match="BEGIN claims"):
        replace_block("no blocks here", "claims", "x", "doc.md")
    os.remove(tmp_path / "res" / "Flo9_seeds" / "seed0" / "frames.csv")
    with pytest.raises(ValueError, match="missing frames.csv"):
        load_results(str(tmp_path / "res"))
    (tmp_path / "doc.md").write_text(BLOCKS)
    assert main(["results", "report", "--results", str(tmp_path / "res"),
                 "--doc", str(tmp_path / "doc.md")]) == 2
    assert main(["results", "report", "--results", str(tmp_path / "nowhere"),
                 "--doc", str(tmp_path / "doc.md")]) == 2


def test_collect_a_coupled_run_and_report_it(tmp_path):
    """A short coupled run of 2000 Flo9-like particles in 16^3 turbulence: collected into a
    results folder (analysed on the way), then reported with figures."""
    case = tmp_path / "Flo9_small.toml"
    case.write_text('[case]\nname = "Flo9_small"\n'
                    "[fluid]\nRe = 5000.0\nD_s = 50000.0\ngrid = 16\nseed = 3\n"
                    'init = "random"\ninit_urms = 0.03\ndt_max = 1.0\n'
                    "[particles]\nN = 2000\nrho_s = 2.65\nCo = 1.2e-6\n"
                    "[coupling]\nduration = 12.0\ndump_every = 1.0\nspinup = 1.0\n"
                    "checkpoint_every = 0.0\nprogress_every = 20\n")
    assert main(["run", "--quiet", str(case), "--out", str(tmp_path / "run")]) == 0
    assert main(["results", "collect", str(tmp_path / "run"), "--results",
                 str(tmp_path / "results"), "--quiet"]) == 0
    d = tmp_path / "results" / "run" / "run"
    assert sorted(os.listdir(d)) == sorted(["alignment.csv", "big_growth.csv", "frames.csv",
                                            "progress.csv", "size_distribution.csv",
                                            "summary.json", "transitions.csv"])
    s = json.loads((d / "summary.json").read_text())
    assert (s["paper_case"], s["finished"], s["t_reached"]) == ("Flo9", True, 12.0)
    assert s["rung"]["grid"] == 16 and s["eta"] > 0 and s["wall_s"] > 0
    from coupler.runs.coupled import this_cpu
    assert s["cpus"] == [this_cpu()]
    with open(d / "frames.csv") as fh:
        assert sum(1 for _ in fh) == 14                   # header + t = 0 ... 12
    with open(d / "progress.csv") as fh:
        assert sum(1 for _ in fh) > 1
    shutil.copy(os.path.join(REPO, "docs", "reproduction.md"), tmp_path / "doc.md")
    assert main(["results", "report", "--results", str(tmp_path / "results"),
                 "--doc", str(tmp_path / "doc.md")]) == 0
    assert (tmp_path / "reproduction" / "sweep_shear_rate.png").stat().st_size > 10000
    assert "| run | campaign | Flo9 | 16^3" in (tmp_path / "doc.md").read_text()
    # the measured flow of the run, over the particles' time
    assert 0.5 < s["flow"]["G"] < 5.0 and s["flow"]["eta"] == pytest.approx(s["eta"], rel=0.1)
    assert len(s["flow"]["epsilon_halves"]) == 2
    # a cached analysis whose plateau verdict today's rule would not give (an older rule)
    # is made again, not copied: the summary has the rule's verdict
    import h5py
    with h5py.File(tmp_path / "run" / "analysis" / "analysis.h5", "r+") as h:
        h["stage"].attrs["reached"] = not s["stage"]["reached"]
        h["stage"].attrs["drift_err"] = 123.0
    assert main(["results", "collect", str(tmp_path / "run"), "--results",
                 str(tmp_path / "results"), "--quiet"]) == 0
    again = json.loads((d / "summary.json").read_text())
    assert again["stage"] == pytest.approx(s["stage"])
    assert main(["results", "collect", str(tmp_path / "run"), "--results",
                 str(tmp_path / "results"), "--case", "Flo99"]) == 2
    assert main(["results", "collect", str(tmp_path / "nowhere"), "--results",
                 str(tmp_path / "results")]) == 2


@pytest.mark.mpi
def test_results_commands_under_mpirun_work_on_rank_0_alone(tmp_path, mpirun, child_env):
    """Started under mpirun -np 2 (as the campaign is), collect (which analyses the run
    first) and report write the results folder once, from rank 0: what a single process
    writes, with no second writer of the analysis's HDF5 file, and their lines printed once."""
    import subprocess
    import sys
    _tiny_case(tmp_path / "Flo9_tiny.toml", "Flo9_tiny", 4.0)
    assert main(["run", "--quiet", str(tmp_path / "Flo9_tiny.toml"), "--out",
                 str(tmp_path / "run")]) == 0
    shutil.copy(os.path.join(REPO, "docs", "reproduction.md"), tmp_path / "doc.md")
    for command in (["collect", str(tmp_path / "run"), "--results", str(tmp_path / "mpi")],
                    ["report", "--results", str(tmp_path / "mpi"), "--doc",
                     str(tmp_path / "doc.md"), "--no-figures"],
                    ["collect", str(tmp_path / "nowhere"), "--results", str(tmp_path / "mpi")]):
        proc = subprocess.run([mpirun, "-np", "2", sys.executable, "-m", "coupler", "results",
                               *command], env=child_env, cwd=tmp_path, timeout=300,
                              capture_output=True, text=True)
        out = proc.stdout + proc.stderr
        if command[1].endswith("nowhere"):
            assert proc.returncode == 2 and out.count("nowhere") == 1, out
        else:
            assert proc.returncode == 0 and "Traceback" not in out, out
            assert out.count("run/run (Flo9)" if command[0] == "collect" else "wrote ") == 1, out
    assert main(["results", "collect", str(tmp_path / "run"), "--results",
                 str(tmp_path / "serial"), "--quiet"]) == 0
    for name in ("frames.csv", "size_distribution.csv", "transitions.csv"):
        assert ((tmp_path / "mpi" / "run" / "run" / name).read_text()
                == (tmp_path / "serial" / "run" / "run" / name).read_text())
    assert "| run | campaign | Flo9 | 16^3" in (tmp_path / "doc.md").read_text()


CAMPAIGN_SCRIPT = """
import sys
from mpi4py import MPI
from coupler.reproduction.campaign import load_plan, run_campaign

def report():
    raise ValueError("the report failed")

try:
    run_campaign(load_plan(sys.argv[1]), sys.argv[2], sys.argv[3], MPI.COMM_WORLD,
                 quiet=True, max_steps=int(sys.argv[4]), report=report)
except ValueError as err:
    print(f"rank {MPI.COMM_WORLD.rank}: {err}", flush=True)
"""


def test_a_campaign_under_mpirun_stops_on_every_rank_whatever_its_collection_does(
        tmp_path, mpirun, child_env):
    """The collection runs on rank 0 alone: a part-way collection too early to make, and an
    error in it, must not leave the other rank waiting for rank 0 (the run would hang)."""
    import subprocess
    import sys
    plan = _tiny_plan(tmp_path, {"Flo9_a": 4.0}, '[[run]]\ncase = "cases/Flo9_a.toml"\n')
    (tmp_path / "campaign_script.py").write_text(CAMPAIGN_SCRIPT)

    def campaign(steps):
        proc = subprocess.run([mpirun, "-np", "2", sys.executable, "campaign_script.py",
                               str(plan), "runs", "results", str(steps)], env=child_env,
                              cwd=tmp_path, timeout=300, capture_output=True, text=True)
        assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
        return proc.stdout, proc.stderr
    out, err = campaign(3)          # before the first fluid statistics: nothing to collect
    assert err.count("not collected part-way") == 1 and "rank" not in out, out + err
    out, err = campaign(12)         # collected part-way; then the report fails on rank 0
    # (the ranks' lines may run into each other in mpirun's merged output)
    assert [out.count(f"rank {r}: the report failed") for r in (0, 1)] == [1, 1], out + err
    assert (tmp_path / "results" / "Flo9_a" / "run" / "summary.json").is_file()


def test_a_campaign_under_mpirun_makes_its_runs_one_after_the_other_in_step(
        tmp_path, mpirun, child_env):
    """Between two runs rank 0 collects the first alone (its analysis included): the ranks
    must come out of that in step and make the second run together, as one run."""
    import subprocess
    import sys
    plan = _tiny_plan(tmp_path, {"Flo9_a": 2.0, "Flo4_b": 2.0},
                      '[[run]]\ncase = "cases/Flo9_a.toml"\n'
                      '[[run]]\ncase = "cases/Flo4_b.toml"\n')
    proc = subprocess.run([mpirun, "-np", "2", sys.executable, "-m", "coupler", "results",
                           "campaign", str(plan), "--runs", "runs", "--results", "results",
                           "--no-report", "--quiet"], env=child_env, cwd=tmp_path,
                          timeout=300, capture_output=True, text=True)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stdout + proc.stderr
    assert "every run finished and collected" in proc.stdout
    for name in ("Flo9_a", "Flo4_b"):
        summary = json.loads((tmp_path / "runs" / name / "summary.json").read_text())
        assert summary["ranks"] == 2 and summary["t_end"] == pytest.approx(2.0)
        assert json.loads((tmp_path / "results" / name / "run" / "summary.json")
                          .read_text())["finished"]


def test_the_reproduction_page_is_up_to_date_with_the_results_folder():
    """docs/reproduction.md is what `coupler results report` makes of results/."""
    doc = os.path.join(REPO, "docs", "reproduction.md")
    with open(doc) as fh:
        text = fh.read()
    assert render(os.path.join(REPO, "results"), text, doc) == text, (
        "docs/reproduction.md is stale: run `python -m coupler results report`")


def _tiny_case(path, name, duration):
    path.write_text(f'[case]\nname = "{name}"\n'
                    "[fluid]\nRe = 5000.0\nD_s = 50000.0\ngrid = 16\nseed = 3\n"
                    'init = "random"\ninit_urms = 0.03\ndt_max = 1.0\n'
                    "[particles]\nN = 500\nrho_s = 2.65\nCo = 1.2e-6\n"
                    f"[coupling]\nduration = {duration}\ndump_every = 1.0\nspinup = 0.5\n"
                    "checkpoint_every = 1.0\nprogress_every = 5\n")


def _tiny_plan(tmp_path, durations: dict, plan: str):
    """A repository in ``tmp_path``: a tiny case per ``{name: duration}`` in cases/, and
    results/campaign.toml holding ``plan``; returns the plan's path."""
    (tmp_path / "cases").mkdir()
    (tmp_path / "results").mkdir()
    for name, duration in durations.items():
        _tiny_case(tmp_path / "cases" / f"{name}.toml", name, duration)
    plan_path = tmp_path / "results" / "campaign.toml"
    plan_path.write_text(plan)
    return plan_path


def test_a_campaign_resumes_where_it_stopped_and_collects_each_finished_run(tmp_path,
                                                                            capsys):
    from mpi4py import MPI

    from coupler.reproduction.campaign import campaign_status, load_plan, run_campaign
    plan_path = _tiny_plan(tmp_path, {"Flo9_a": 4.0, "Flo4_b": 3.0},
                           '[[run]]\ncase = "cases/Flo9_a.toml"\n'
                           '[[run]]\ncase = "cases/Flo4_b.toml"\nrole = "ladder"\n')
    plan = load_plan(str(plan_path))
    runs, results = str(tmp_path / "runs"), str(tmp_path / "results")
    world = MPI.COMM_WORLD
    assert not run_campaign(plan, runs, results, world, quiet=True, hours=1e-9)
    assert campaign_status(plan, runs, results)[0]["t"] is None   # spent before it began
    # three steps: too early to collect (no fluid statistics yet), which the stop says
    assert not run_campaign(plan, runs, results, world, quiet=True, max_steps=3)
    assert "not collected part-way" in capsys.readouterr().err
    assert not (tmp_path / "results" / "Flo9_a").exists()      # nothing half-written
    first, second = campaign_status(plan, runs, results)
    assert 0 < first["t"] < 4.0 and not first["finished"] and first["collected"] is None
    assert second["t"] is None
    assert run_campaign(plan, runs, results, world, quiet=True)
    rows = campaign_status(plan, runs, results)
    assert [(r["finished"], r["collected"]) for r in rows] == [(True, 4.0), (True, 3.0)]
    summary = json.loads((tmp_path / "results" / "Flo4_b" / "run" / "summary.json").read_text())
    assert (summary["paper_case"], summary["role"]) == ("Flo4", "ladder")
    stamp = os.path.getmtime(tmp_path / "runs" / "Flo9_a" / "summary.json")
    assert run_campaign(plan, runs, results, world, quiet=True)     # nothing left to do
    assert os.path.getmtime(tmp_path / "runs" / "Flo9_a" / "summary.json") == stamp


def test_a_campaign_stopped_before_a_runs_end_collects_it_part_way(tmp_path):
    """A session's end: the results keep what the run got, since its directory may not
    survive the machine, but never replace a collection that went further."""
    from mpi4py import MPI

    from coupler.reproduction.campaign import campaign_status, load_plan, run_campaign
    plan = load_plan(str(_tiny_plan(tmp_path, {"Flo9_a": 4.0},
                                    '[[run]]\ncase = "cases/Flo9_a.toml"\n')))
    runs, results = str(tmp_path / "runs"), str(tmp_path / "results")
    reports = []
    assert not run_campaign(plan, runs, results, MPI.COMM_WORLD, quiet=True,
                            report=lambda: reports.append(1), max_steps=12)
    (row,) = campaign_status(plan, runs, results)
    assert 0 < row["t"] < 4.0 and not row["finished"]
    assert row["collected"] == pytest.approx(row["t"], rel=1e-9) and reports == [1]
    kept = tmp_path / "results" / "Flo9_a" / "run" / "summary.json"
    assert not json.loads(kept.read_text())["finished"]
    # an earlier start, collected further than this one gets: left as it is
    kept.write_text(json.dumps({"t_reached": 3.9}))
    assert not run_campaign(plan, runs, results, MPI.COMM_WORLD, quiet=True,
                            report=lambda: reports.append(2), max_steps=2)
    (row,) = campaign_status(plan, runs, results)
    assert row["t"] < 3.9 and row["collected"] == 3.9 and reports == [1]


def test_a_run_collected_to_its_end_is_not_made_again(tmp_path, capsys):
    """Its run directory may be gone (another machine, a bare one): the results stand."""
    from mpi4py import MPI

    from coupler.reproduction.campaign import load_plan, run_campaign
    plan_path = _tiny_plan(tmp_path, {"Flo9_a": 4.0}, '[[run]]\ncase = "cases/Flo9_a.toml"\n')
    done = tmp_path / "results" / "Flo9_a" / "run"
    done.mkdir(parents=True)
    (done / "summary.json").write_text(json.dumps({"t_reached": 4.0}))
    runs = tmp_path / "runs"
    assert run_campaign(load_plan(str(plan_path)), str(runs), str(tmp_path / "results"),
                        MPI.COMM_WORLD, quiet=True, max_steps=1)
    assert not (runs / "Flo9_a").exists()
    assert main(["results", "campaign", str(plan_path), "--runs", str(runs), "--results",
                 str(tmp_path / "results"), "--status"]) == 0
    assert "finished (to t = 4); collected at t = 4" in capsys.readouterr().out


def test_a_campaign_passes_over_the_run_another_campaign_holds(tmp_path, capsys):
    """Two campaigns on one plan (one per core) never make the same run: the one that
    finds a run locked goes on to the next, and the run is made once the lock is free."""
    from mpi4py import MPI

    from coupler.reproduction.campaign import (_lock_path, _locked, campaign_status,
                                               load_plan, run_campaign)
    plan_path = _tiny_plan(tmp_path, {"Flo9_a": 2.0, "Flo4_b": 2.0},
                           '[[run]]\ncase = "cases/Flo9_a.toml"\n'
                           '[[run]]\ncase = "cases/Flo4_b.toml"\n')
    plan = load_plan(str(plan_path))
    runs, results = str(tmp_path / "runs"), str(tmp_path / "results")
    status = ["results", "campaign", str(plan_path), "--runs", runs, "--results", results,
              "--status"]
    with _locked(_lock_path(runs, "Flo9_a"), wait=False) as got:      # the other campaign
        assert got
        assert not run_campaign(plan, runs, results, MPI.COMM_WORLD)
        assert "campaign: Flo9_a is being made by another campaign; passed over" in (
            capsys.readouterr().out)
        first, second = campaign_status(plan, runs, results)
        assert first["t"] is None and first["busy"]
        assert second["finished"] and second["collected"] == 2.0 and not second["busy"]
        assert main(status) == 0
        assert "not started, running (to t = 2)" in capsys.readouterr().out
    assert run_campaign(plan, runs, results, MPI.COMM_WORLD, quiet=True)
    assert [(r["collected"], r["busy"]) for r in campaign_status(plan, runs, results)] == [
        (2.0, False), (2.0, False)]


@pytest.mark.slow
def test_two_campaign_processes_share_a_plan(tmp_path, child_env):
    """The real thing: a second campaign started while the first makes a run makes the
    next one, and each run is made once, from the start to its end."""
    import subprocess
    import sys
    import time

    from coupler.reproduction.campaign import held_elsewhere
    _tiny_plan(tmp_path, {"Flo9_a": 40.0, "Flo4_b": 2.0},
               '[[run]]\ncase = "cases/Flo9_a.toml"\n[[run]]\ncase = "cases/Flo4_b.toml"\n')
    cmd = [sys.executable, "-m", "coupler", "results", "campaign", "--runs", "runs",
           "--no-report"]
    first = subprocess.Popen(cmd, cwd=tmp_path, env=child_env, stdout=subprocess.PIPE,
                             text=True)
    deadline = time.time() + 300
    while not held_elsewhere(str(tmp_path / "runs"), "Flo9_a") and time.time() < deadline:
        time.sleep(0.05)
    second = subprocess.run(cmd, cwd=tmp_path, env=child_env, capture_output=True, text=True,
                            timeout=600)
    still_running = first.poll() is None
    out_first = first.communicate(timeout=600)[0]
    assert still_running, "the first campaign ended before the second one; make Flo9_a longer"
    assert first.returncode == 0 and second.returncode == 0, second.stderr
    assert "Flo9_a is being made by another campaign; passed over" in second.stdout
    assert "campaign: Flo4_b (campaign) from the start" in second.stdout
    assert "campaign: Flo9_a (campaign) from the start" in out_first
    assert "campaign: Flo4_b" not in out_first.replace("Flo4_b is being made", "")
    for name, t_end in (("Flo9_a", 40.0), ("Flo4_b", 2.0)):
        log = (tmp_path / "runs" / name / "coupler.log").read_text()
        assert "resumed" not in log
        summary = json.loads((tmp_path / "results" / name / "run" / "summary.json").read_text())
        assert summary["t_reached"] == pytest.approx(t_end)


def _fake_run(run_dir, t_end, wall_h_of_t, times, cpus=None):
    """A run directory that reached ``t_end``, its coupler.log's progress lines at
    ``times`` taking ``wall_h_of_t(t)`` wall hours, made on ``cpus`` (None: unrecorded)."""
    run_dir.mkdir(parents=True)
    (run_dir / "summary.json").write_text(json.dumps({"t_end": t_end, "fluid_steps": 1,
                                                      "cpus": cpus}))
    lines = []
    for step, t in enumerate(times, 1):
        s = round(3600 * wall_h_of_t(t))
        lines.append(f"t = {t:9.3f} / 100  step {step:7d}  N_f = 9000  "
                     f"wall {s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}  ETA 0:00:01\n")
    (run_dir / "coupler.log").write_text("".join(lines))


def test_the_campaign_status_estimates_the_wall_time_left_from_the_series_pace(tmp_path,
                                                                              capsys):
    from coupler.reproduction.campaign import campaign_status, load_plan
    plan_path = _tiny_plan(tmp_path, {"Flo9_a": 100.0, "Flo4_b": 200.0, "Flo9_c": 100.0,
                                      "Flo6_d": 100.0, "Flo5_e": 110.0},
                           '[[run]]\ncase = "cases/Flo9_a.toml"\nseeds = [1, 2, 3]\n'
                           '[[run]]\ncase = "cases/Flo4_b.toml"\n'
                           '[[run]]\ncase = "cases/Flo9_c.toml"\nseeds = [1, 2]\n'
                           '[[run]]\ncase = "cases/Flo6_d.toml"\n'
                           '[[run]]\ncase = "cases/Flo5_e.toml"\n')
    other_grid = tmp_path / "cases" / "Flo5_e.toml"
    other_grid.write_text(other_grid.read_text().replace("grid = 16", "grid = 24"))
    runs = tmp_path / "runs"
    # seed 1 finished, slowing down as it went (2 h in all, 0.56 h to t = 40), and was
    # collected on another machine (no run directory here: its progress.csv is read);
    # seed 2 ran slower to t = 40, 1.03 times seed 1 over its last quarter (t = 30-40);
    # Flo4_b alone at a steady 0.01 h per unit time to t = 120, ahead of every other run;
    # Flo9_c, on another rung of the same paper case, 1.5 times slower than Flo9_a, to
    # t = 40; Flo6_d, the first run of its case, 2 times slower than Flo9_a, to t = 20,
    # on CPU "A" as Flo4_b; Flo5_e finished at t = 110 on a 24^3 grid, also on "A"
    def slowing(t):
        return (t + t * t / 100) / 100
    kept = tmp_path / "results" / "Flo9_a_seed1" / "run"
    kept.mkdir(parents=True)
    (kept / "summary.json").write_text(json.dumps({"t_reached": 100.0, "cpus": ["B"]}))
    _csv(kept / "progress.csv", ["time", "fluid_step", "wall_s"],
         [[t, t, 3600 * slowing(t)] for t in range(10, 101, 10)])
    _fake_run(runs / "Flo9_a_seed2", 40.0, lambda t: 0.7 * t / 40, range(10, 41, 10))
    _fake_run(runs / "Flo4_b", 120.0, lambda t: 0.01 * t, range(10, 121, 10), ["A"])
    _fake_run(runs / "Flo9_c_seed1", 40.0, lambda t: 1.5 * slowing(t), range(10, 41, 10))
    _fake_run(runs / "Flo6_d", 20.0, lambda t: 2.0 * slowing(t), range(4, 21, 4), ["A"])
    _fake_run(runs / "Flo5_e", 110.0, lambda t: 0.02 * t, range(10, 111, 10), ["A"])
    rows = {r["name"]: r for r in campaign_status(load_plan(str(plan_path)), str(runs),
                                                  str(tmp_path / "results"))}
    assert rows["Flo9_a_seed1"]["finished"] and rows["Flo9_a_seed1"]["left_h"] == 0.0
    assert rows["Flo9_a_seed1"]["wall_h"] == pytest.approx(2.0, abs=1e-3)
    assert rows["Flo9_a_seed2"]["wall_h"] == pytest.approx(0.7, abs=1e-3)
    # seed 1's record from t = 40 on, scaled to seed 2's recent pace, not seed 2's own rate
    assert rows["Flo9_a_seed2"]["scale"] == pytest.approx(0.175 / 0.17, rel=1e-3)
    assert rows["Flo9_a_seed2"]["left_h"] == pytest.approx(0.175 / 0.17 * (2.0 - 0.56),
                                                           abs=1e-3)
    assert rows["Flo9_a_seed3"]["left_h"] == pytest.approx(2.0, abs=1e-3)
    assert rows["Flo9_a_seed3"]["wall_h"] is None
    # no run went further: its own rate over its last quarter, carried on to t = 200
    assert rows["Flo4_b"]["left_h"] == pytest.approx(0.8, abs=1e-3)
    assert rows["Flo4_b"]["guide"] is None
    # no sibling ahead: the furthest run of its paper case on another rung, scaled
    assert rows["Flo9_c_seed1"]["guide"] == "Flo9_a_seed1"
    assert rows["Flo9_c_seed1"]["scale"] == pytest.approx(1.5, rel=1e-3)
    assert rows["Flo9_c_seed1"]["left_h"] == pytest.approx(1.5 * (2.0 - 0.56), abs=2e-3)
    # the first run of its case: a run of another case on its grid (not Flo5_e, on another
    # grid, which beats both by its name) to its end: Flo4_b (to t = 120, a steady pace)
    # on its CPU over Flo9_a_seed1 (to t = 100, on another CPU), scaled over Flo6_d's last
    # quarter (t = 16-20)
    scale = 2.0 * (slowing(20) - slowing(16)) / 0.04
    assert rows["Flo6_d"]["guide"] == "Flo4_b"
    assert rows["Flo6_d"]["scale"] == pytest.approx(scale, rel=2e-3)
    assert rows["Flo6_d"]["left_h"] == pytest.approx(scale * 0.8, rel=2e-3)
    # a run with no CPU recorded (before its first checkpoint) runs here
    from coupler.runs.coupled import this_cpu
    (runs / "Flo6_d" / "summary.json").write_text(json.dumps({"t_end": 20.0,
                                                              "fluid_steps": 1}))
    for name in ("Flo4_b", "Flo5_e"):
        summary = runs / name / "summary.json"
        summary.write_text(summary.read_text().replace('["A"]', json.dumps([this_cpu()])))
    again = {r["name"]: r for r in campaign_status(load_plan(str(plan_path)), str(runs),
                                                   str(tmp_path / "results"))}
    assert again["Flo6_d"]["guide"] == "Flo4_b"
    # not started: the whole estimated time of the series' furthest run
    assert rows["Flo9_c_seed2"]["guide"] == "Flo9_c_seed1"
    assert rows["Flo9_c_seed2"]["left_h"] == pytest.approx(3.0, abs=2e-3)
    assert main(["results", "campaign", str(plan_path), "--runs", str(runs), "--results",
                 str(tmp_path / "results"), "--status"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].endswith("finished (to t = 100); collected at t = 100; 2.00 h spent")
    assert lines[1].endswith("at t = 40 (to t = 100); not collected; 0.70 h spent; "
                             "about 1.48 h left (at the pace of Flo9_a_seed1 x 1.03)")
    assert lines[2].endswith("not started (to t = 100); not collected; about 2.00 h left "
                             "(at the pace of Flo9_a_seed1)")
    assert lines[3].endswith("about 0.80 h left")
    assert lines[4].endswith("about 2.16 h left (at the pace of Flo9_a_seed1 x 1.50)")
    assert lines[6].endswith("about 2.18 h left (at the pace of Flo4_b x 2.72)")
    # 1.48 + 2.00 + 0.80 + 2.16 + 3.00 + 2.18 h for the six runs still to go
    assert lines[-1] == "left: 6 of 8 runs; about 11.6 h for the 6 with an estimate"


def test_a_run_collected_part_way_elsewhere_is_estimated_from_its_own_record(tmp_path,
                                                                             capsys):
    """Its run directory is gone (a bare machine), so it is made afresh: its collected
    record gives the hours to where it got, the record of a run that went further the rest,
    and a sibling not started yet takes that whole estimate."""
    from coupler.reproduction.campaign import campaign_status, load_plan
    plan_path = _tiny_plan(tmp_path, {"Flo9_a": 100.0, "Flo4_c": 100.0},
                           '[[run]]\ncase = "cases/Flo9_a.toml"\nseeds = [1, 2]\n'
                           '[[run]]\ncase = "cases/Flo4_c.toml"\n')
    # seed 1 collected to t = 40 at 0.02 h per unit time; Flo4_c, another case on its grid,
    # finished at 0.01 h per unit time: twice as fast over seed 1's last quarter
    kept = tmp_path / "results" / "Flo9_a_seed1" / "run"
    kept.mkdir(parents=True)
    (kept / "summary.json").write_text(json.dumps({"t_reached": 40.0, "cpus": ["B"]}))
    _csv(kept / "progress.csv", ["time", "fluid_step", "wall_s"],
         [[t, t, 3600 * 0.02 * t] for t in range(10, 41, 10)])
    runs = tmp_path / "runs"
    _fake_run(runs / "Flo4_c", 100.0, lambda t: 0.01 * t, range(10, 101, 10), ["B"])
    rows = {r["name"]: r for r in campaign_status(load_plan(str(plan_path)), str(runs),
                                                  str(tmp_path / "results"))}
    first = rows["Flo9_a_seed1"]
    assert first["t"] is None and first["collected"] == 40.0 and first["wall_h"] is None
    assert (first["again"], first["guide"]) == (40.0, "Flo4_c")
    # 0.8 h to t = 40 as collected, then 2 x Flo4_c's 0.6 h from t = 40 to 100
    assert first["scale"] == pytest.approx(2.0, rel=1e-3)
    assert first["left_h"] == pytest.approx(0.8 + 2.0 * 0.6, abs=2e-3)
    assert rows["Flo9_a_seed2"]["guide"] == "Flo9_a_seed1"
    assert rows["Flo9_a_seed2"]["left_h"] == pytest.approx(first["left_h"], rel=1e-9)
    assert main(["results", "campaign", str(plan_path), "--runs", str(runs), "--results",
                 str(tmp_path / "results"), "--status"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].endswith("not started (to t = 100); collected at t = 40; about 2.00 h "
                             "left (its collected record to t = 40, then the pace of Flo4_c "
                             "x 2.00)")
    assert lines[1].endswith("about 2.00 h left (at the pace of Flo9_a_seed1)")


def test_a_campaign_entry_with_seeds_makes_one_run_per_seed(tmp_path):
    from mpi4py import MPI

    from coupler.config import load_case
    from coupler.reproduction.campaign import campaign_status, load_plan, run_campaign
    plan_path = _tiny_plan(tmp_path, {"Flo9_a": 2.0},
                           '[[run]]\ncase = "cases/Flo9_a.toml"\nseeds = [4, 7]\n')
    plan = load_plan(str(plan_path))
    assert [(p.name, p.seed, p.series) for p in plan] == [("Flo9_a_seed4", 4, "Flo9_a"),
                                                          ("Flo9_a_seed7", 7, "Flo9_a")]
    runs, results = str(tmp_path / "runs"), str(tmp_path / "results")
    assert run_campaign(plan, runs, results, MPI.COMM_WORLD, quiet=True)
    assert [r["collected"] for r in campaign_status(plan, runs, results)] == [2.0, 2.0]
    for name, seed in (("Flo9_a_seed4", 4), ("Flo9_a_seed7", 7)):
        assert load_case(os.path.join(runs, name, "case.toml"))["particles"]["seed"] == seed
        summary = json.loads((tmp_path / "results" / name / "run" / "summary.json").read_text())
        assert (summary["series"], summary["particles"]["seed"]) == ("Flo9_a", seed)
    first = open(os.path.join(runs, "Flo9_a_seed4", "dumps", "dump.0000000000.lammpstrj")).read()
    second = open(os.path.join(runs, "Flo9_a_seed7", "dumps", "dump.0000000000.lammpstrj")).read()
    assert first != second                                     # other placements


@pytest.mark.parametrize("text,message", [
    ("", "no [[run]] entries"),
    ('[[run]]\ncase = "cases/nowhere.toml"\n', "not found"),
    ('[[run]]\ncase = "cases/Flo9_a.toml"\nrole = "main"\n', "role 'main'"),
    ('[[run]]\ncase = "cases/Flo9_a.toml"\n[[run]]\ncase = "cases/Flo9_a.toml"\n',
     "appears twice"),
    ('[[run]]\ncase = "cases/Flo9_a.toml"\nduration = 3\n', "needs case"),
    ("[runs]\n", "unknown table"),
    ('[[run]]\ncase = "cases/Flo9_a.toml"\nseeds = [1, 1]\n', "distinct integers"),
    ('[[run]]\ncase = "cases/Flo9_a.toml"\nseeds = [-1]\n', "distinct integers"),
    ('[[run]]\ncase = "cases/Flo9_a.toml"\nseeds = 3\n', "distinct integers"),
    ('[[run]]\ncase = "cases/Flo9_ens.toml"\nseeds = [1, 2]\n', "their own seeds"),
])
def test_a_bad_plan_is_refused_with_its_problem(tmp_path, text, message):
    from coupler.reproduction.campaign import load_plan
    (tmp_path / "cases").mkdir()
    (tmp_path / "results").mkdir()
    _tiny_case(tmp_path / "cases" / "Flo9_a.toml", "Flo9_a", 4.0)
    _tiny_case(tmp_path / "cases" / "Flo9_ens.toml", "Flo9_ens", 4.0)
    with open(tmp_path / "cases" / "Flo9_ens.toml", "a") as fh:
        fh.write('[ensemble]\nmembers = [{name = "s1", seed = 1}, {name = "s2", seed = 2}]\n')
    (tmp_path / "results" / "campaign.toml").write_text(text)
    with pytest.raises(ValueError, match=re.escape(message)):
        load_plan(str(tmp_path / "results" / "campaign.toml"))
    assert main(["results", "campaign", str(tmp_path / "results" / "campaign.toml"),
                 "--status"]) == 2


def test_the_campaign_plan_of_the_repository_loads():
    from coupler.reproduction.campaign import load_plan
    plan = load_plan(os.path.join(REPO, "results", "campaign.toml"))
    assert [p.name for p in plan[:4]] == ["Flo9_48_nsub12_seed1", "Flo9_48_nsub12_seed2",
                                          "Flo9_48_nsub12_seed3", "Flo9_64_linear_seed1"]
    assert plan[3].role == "campaign" and plan[3].series == "Flo9_64_linear"
    # one placement of every sweep case before the seed spread of any
    first = [p.name for p in plan[6:18]]
    assert first[:3] == ["Flo8_48_linear_seed1", "Flo7_48_linear_seed1",
                         "Flo6_48_linear_seed1"]
    assert all(name.endswith("_seed1") for name in first)
    assert {name.split("_")[0] for name in first} == {f"Flo{i}" for i in range(1, 14)} - {"Flo9"}
    assert [p.series for p in plan[18:20]] == ["Flo8_48_linear", "Flo8_48_linear"]
    assert {p.role for p in plan} == {"campaign", "ladder"}


def test_a_sweep_finding_judged_on_one_case_waits_for_the_others(tmp_path):
    for i in range(3):
        realisation(tmp_path, "Flo9_seeds", f"seed{i}", "Flo9", d_f=0.012)   # below eta
    o = outcome(tmp_path, "G_below_eta")
    assert o.verdict == "pending" and "Flo6, Flo7, Flo8" in o.note and "'reproduced'" in o.note
    for case in ("Flo6", "Flo7", "Flo8"):
        realisation(tmp_path, f"{case}_seeds", "seed1", case)
    assert outcome(tmp_path, "G_below_eta").verdict == "reproduced"


def test_the_equilibrium_table_gives_the_trend_left_in_the_window(tmp_path):
    """A slow rise at equilibrium (theta_big +3% per 1000 T0 from t_eq = 100, as in the
    Flo9 seeds), and a flat N_f, appear as such in the table's drift column."""
    from coupler.reproduction.report import equilibrium_table
    from coupler.reproduction.results import Realisation
    d = realisation(tmp_path, "Flo9_s", "run", "Flo9", t_end=2000.0, theta_big=0.5)
    with open(d / "frames.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    k = rows[0].index("theta_big")
    for row in rows[1:]:
        t = float(row[0])
        if t >= 100.0:
            row[k] = 0.5 * (1.0 + 0.03 * (t - 1050.0) / 1000.0)
    with open(d / "frames.csv", "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    r = Realisation.load(str(d))
    rise, err = r.frames_drift("theta_big")
    assert rise == pytest.approx(0.03, rel=1e-6) and err == pytest.approx(0.0, abs=1e-9)
    assert r.frames_drift("N_f")[0] == pytest.approx(0.0, abs=1e-12)
    assert equilibrium_table([r]).splitlines()[2].endswith("| +0.0%, +0.0%, +3.0% |")


def test_the_verdict_count_says_which_pending_findings_no_statistic_judges():
    from coupler.reproduction.report import verdict_counts
    from coupler.reproduction.rules import not_judged
    outcomes = [(None, Outcome("1.0 (3)", "reproduced")),
                (None, Outcome("-", "pending", "not run yet (Flo6)")),
                (None, not_judged("an anecdote of one floc")({}))]
    assert verdict_counts(outcomes) == ("3 findings: 1 reproduced, 0 partly, 0 not, 2 pending "
                                        "(1 of them for good: no statistic of ours judges "
                                        "them).")
    assert verdict_counts(outcomes[:2]).endswith("1 pending.")


def test_theta_ad_against_theta_br_counts_the_correlation_of_the_intervals(tmp_path):
    """theta_ad - theta_br wanders slowly (AR(1), lag-1 correlation 0.95 between the
    Delta T = 3 intervals) about a mean of 0.0015: 5 plain standard errors, but under one
    error of the window mean once the correlation is counted, so not significant. The
    same mean with white intervals is."""
    from test_analysis_stages_alignment import _ar1
    rng = np.random.default_rng(5)   # the error of window_average itself: tests/fluid
    for kind, rho in (("correlated", 0.95), ("white", 0.0)):
        d = realisation(tmp_path / kind, "Flo9_s", "run", "Flo9", t_end=3000.0)
        with open(d / "transitions.csv") as fh:
            rows = list(csv.reader(fh))
        header, rows = rows[0], rows[1:]
        t = np.array([float(r[0]) for r in rows])
        noise = _ar1(rng, t.size, rho, 0.01) if rho else 0.01 * rng.normal(size=t.size)
        window = t >= 100.0                        # from t_eq, as the realisation has it
        noise += 0.0015 - noise[window].mean()
        ad, br = header.index("theta_ad"), header.index("theta_br")
        for r, x in zip(rows, noise):
            r[ad] = f"{float(r[br]) + x:.17g}"
        _csv(d / "transitions.csv", header, rows)
    assert outcome(tmp_path / "correlated", "theta_ad_ne_br").verdict == "not"
    assert outcome(tmp_path / "white", "theta_ad_ne_br").verdict == "reproduced"
