"""The findings of the paper's sections 4 and 5, and how each is judged on our results.

Every :class:`Claim` carries the paper's statement (section and figure labels as in the
paper), the cases it concerns and an ``evaluate`` function that measures the same
statistic on the realisations of :func:`coupler.reproduction.results.load_results` and
returns an :class:`~coupler.reproduction.rules.Outcome`: our value with its seed spread,
and a verdict. The statistics and verdict rules are in :mod:`coupler.reproduction.rules`
(section 4) and :mod:`coupler.reproduction.model_rules` (section 5).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..models.paper_cases import FLOCCULATION
from .model_rules import (a1_robustness, calibrated, k2_differs, k2_law_refit, k2_power_law,
                          nf_relation_within)
from .rules import (SWEEPS, Outcome, ad_vs_br, alignment, approx, big_growth_mean, co_rise,
                    condition, gro_over_shr, guarded, n_f_eq, needs,
                    no_plateau_by, not_judged, over_eta, plateau, psd_shape, rate_crossover,
                    rise_and_fall, shape_change_balance, size_decay,
                    still_changing_slowly, stokes_rate, t_eq,
                    transient_inversion, transitions_mean, trend, window_mean)


@dataclass(frozen=True)
class Claim:
    """One finding of the paper."""

    id: str
    section: str
    refs: str
    cases: str
    statement: str
    paper: str
    evaluate: Callable[[dict], Outcome]


def all_of(ids: list[str]) -> Callable[[dict], Outcome]:
    """The findings ``ids`` (of :data:`CLAIMS`) taken together: reproduced when every one
    is, not when every one is not, pending while one is, else partly."""
    def evaluate(data):
        parts = [(c.id, c.evaluate(data).verdict) for c in CLAIMS if c.id in ids]
        verdicts = {v for _, v in parts}
        ours = "; ".join(f"{i} {v}" for i, v in parts)
        if "pending" in verdicts:
            return Outcome(ours, "pending", "judged through its parts, not all judged yet")
        verdict = (verdicts.pop() if len(verdicts) == 1 else "partly")
        return Outcome(ours, verdict, "judged through its parts")
    return evaluate


G, ST, CO = SWEEPS["shear rate"], SWEEPS["Stokes"], SWEEPS["cohesion"]
EQ = "sec. 4.2 (Two stages of flocculation: development and equilibrium)"
SIZE = "sec. 4.3 (Temporal evolution of the size of flocs)"
PSD = "sec. 4.4 (Floc size distribution)"
DEF = "sec. 4.5 (Deformation of flocs)"
ORI = "sec. 4.5, orientation of elongated flocs"
CON = "sec. 4.6 (Constraint on flocs)"
MOD = "sec. 5 (A new flocculation model with variable fractal dimension)"

CLAIMS: list[Claim] = [
    Claim("nf_plateau", EQ, "fig:Nf_t", "Flo9",
          "N_f falls fast from 10,000, then levels off at a constant N_f,eq: a flocculation "
          "stage, then an equilibrium stage of aggregation-breakage balance", "qualitative",
          plateau("Flo9")),
    Claim("np23_rise_fall", EQ, "fig:Nf_t_varying_Nplocal", "Flo9",
          "the numbers of flocs with N_p = 2 and 3 grow quickly, peak, then decline as larger "
          "flocs form", "qualitative", rise_and_fall("Flo9")),
    Claim("np_dist_drift", EQ, "fig:Nf_t_varying_Nplocal", "Flo9",
          "near the end of the flocculation stage the N_p distribution is still changing "
          "slowly", "qualitative", still_changing_slowly("Flo9")),
    Claim("theta_id_majority", EQ, "fig:PDF_Nplocal, eq:PDF flocs 1", "Flo9",
          "after a transient, theta_id, theta_ad, theta_br are statistically steady; over "
          "Delta T = 3 most flocs keep their identity", "theta_id > 0.5",
          condition("Flo9", transitions_mean("theta_id"), lambda v: v > 0.5,
                    "theta_id over the equilibrium window")),
    Claim("theta_ad_ne_br", EQ, "fig:PDF_Nplocal", "Flo9",
          "at equilibrium theta_ad differs from theta_br although N_f is constant",
          "theta_ad != theta_br", ad_vs_br("Flo9")),
    Claim("single_floc_cycle", SIZE, "fig:typical_maintain_floc_evolution", "Flo10",
          "one floc of 7 particles compacts over t = 200-210 and is stretched near t = 240",
          "anecdote", not_judged("an anecdote of one floc")),
    Claim("G_t_eq", SIZE, "fig:Nplocal_t_varying_G", "Flo6-9",
          "the smaller G, the longer the transient", "t_eq falls with G",
          trend(G, "G", t_eq, -1)),
    Claim("G_N_f_eq", SIZE, "fig:Nplocal_t_varying_G", "Flo6-9",
          "the smaller G, the fewer flocs with more particles at equilibrium",
          "N_f,eq grows with G", trend(G, "G", n_f_eq, +1)),
    Claim("G_D_f", SIZE, "fig:Df_t_varying_G, fig:Dg_t_varying_G", "Flo6-9",
          "D_f and D_g at equilibrium increase as G decreases", "D_f,eq falls with G",
          trend(G, "G", window_mean("D_f_mean"), -1)),
    Claim("G_below_eta", SIZE, "fig:Df_t_varying_G", "Flo6-9",
          "D_f and D_g stay below eta in all four cases", "max_t D_f/eta < 1",
          needs(G, condition("Flo9", lambda r: np.nanmax(r.frames["D_f_mean"]) / r.eta,
                             lambda v: v < 1.0, "largest mean D_f/eta over the run, Flo9"))),
    Claim("G_n_f_lar", SIZE, "fig:nnf_more_t_varying_G", "Flo6-9",
          "n_f,lar increases as G decreases (more compact flocs in weaker turbulence)",
          "n_f,lar falls with G", trend(G, "G", window_mean("n_f_lar_mean"), -1)),
    Claim("early_exp_fit", SIZE, "eq:fitting_Df, fig:ExpDecay_Fit", "Flo6-9",
          "the early D_f(t) is closely fitted by b_1 (e^{b_2 t} - 1) + D_p", "close fit",
          needs(G, condition("Flo9", lambda r: float(r.summary["fit"].get("r2", np.nan)),
                             lambda v: v >= 0.95, "R^2 of the fit up to t_eq >= 0.95, Flo9; "
                                                  "the paper shows Flo6"))),
    Claim("G_rate_crossover", SIZE, "fig:Df_speed_t_varying_G", "Flo6-9",
          "for t < 5 stronger turbulence grows faster; later the order reverses",
          "crossover near t = 5", rate_crossover(G, 5.0)),
    Claim("St_size", SIZE, "fig:Nplocal_t_varying_St, fig:Df_t_varying_St", "Flo10-13",
          "N_p,eq and D_f,eq increase as St decreases", "D_f,eq falls with St",
          trend(ST, "St", window_mean("D_f_mean"), -1)),
    Claim("St_rate", SIZE, "fig:Df_speed_t_varying_St", "Flo10-13",
          "at first intermediate St of O(1) grows fastest; the order changes for t > 20",
          "crossover t > 20", stokes_rate(ST, 20.0)),
    Claim("St_t_eq", SIZE, "fig:Df_speed_t_varying_St", "Flo10-13",
          "small St gives a later onset of equilibrium", "t_eq falls with St",
          trend(ST, "St", t_eq, -1)),
    Claim("St_n_f_lar", SIZE, "fig:nnf_more_t_varying_St", "Flo10-13",
          "smaller St gives more compact flocs", "n_f,lar falls with St",
          trend(ST, "St", window_mean("n_f_lar_mean"), -1)),
    Claim("Co_slow", SIZE, "fig:temporal evolution of floc Co", "Flo1-5",
          "equilibrium takes longer at small St and G; Flo5 has none by t = 20,000",
          "no plateau in Flo5 by t = 20,000", no_plateau_by("Flo5", 20000.0)),
    Claim("Co_N_p", SIZE, "fig:Nplocal_t_varying_Co", "Flo1-5",
          "higher Co gives larger N_p in all phases", "N_p grows with Co",
          trend(CO, "Co", window_mean("N_p_mean"), +1)),
    Claim("Co_transient_inversion", SIZE, "fig:Df_t_varying_Co, fig:nnf_t_varying_Co",
          "Flo4, Flo5", "in the transient Flo4 has larger D_f than Flo5 with fewer particles "
          "per floc, because Flo5's flocs are more compact", "qualitative",
          transient_inversion("Flo4", "Flo5")),
    Claim("Co_size", SIZE, "fig:temporal evolution of floc Co", "Flo1-4",
          "higher Co gives larger flocs with more particles at equilibrium",
          "D_f,eq grows with Co", trend(CO[:4], "Co", window_mean("D_f_mean"), +1)),
    Claim("summary_trends", SIZE, "sec. 4.3 figures", "Flo1-13",
          "at equilibrium, weaker turbulence, lower St and higher Co all give larger, more "
          "compact flocs", "qualitative",
          all_of(["G_D_f", "G_n_f_lar", "St_size", "St_n_f_lar", "Co_size"])),
    Claim("psd_shape", PSD, "fig:floc_size_distribution_varying_G_log", "Flo6-9",
          "for every G the size distribution peaks in the smallest bin and decays "
          "exponentially with D_f", "qualitative", psd_shape(G)),
    Claim("psd_G_decay", PSD, "fig:floc_size_distribution_varying_G_log", "Flo6-9",
          "the decay is fastest in the strongest turbulence (Flo6)", "decay rate grows with G",
          trend(G, "G", lambda r: size_decay(r)[0], +1)),
    Claim("psd_St", PSD, "(not shown)", "Flo10-13",
          "the size distributions follow a similar trend with St", "decay rate grows with St",
          trend(ST, "St", lambda r: size_decay(r)[0], +1,
                "the paper gives no direction; taken as: larger St, faster decay")),
    Claim("psd_Co", PSD, "fig:floc_size_distribution_varying_Co_log", "Flo1-4",
          "larger Co lowers the peak, moves it to larger flocs and slows the decay",
          "decay rate falls with Co", trend(CO[:4], "Co", lambda r: size_decay(r)[0], -1)),
    Claim("gro_much_larger_shr", DEF, "eq:PDF flocs 2, fig:PDF_Re2e3_Ds5.5e4", "Flo6",
          "theta_id,gro is consistently much larger than theta_id,shr: turbulence stretches "
          "flocs before it breaks them", "theta_id,gro >> theta_id,shr",
          gro_over_shr(["Flo6", "Flo9"])),
    Claim("stretch_then_break", DEF, "eq:PDF flocs 3", "Flo6",
          "compact-to-elongated changes are much more common than the reverse, so elongated "
          "flocs must eventually break: turbulence stretches flocs before it breaks them",
          "theta_id,gro >> theta_id,shr for flocs of N_p >= 2", shape_change_balance("Flo6")),
    Claim("gro_shr_G", DEF, "fig:theta_mai_gro_varing_G", "Flo6-9",
          "larger G raises theta_id,gro and lowers theta_id,shr", "theta_id,gro grows with G",
          trend(G, "G", transitions_mean("theta_id_gro"), +1)),
    Claim("gro_shr_St", DEF, "fig:theta_mai_gro_varing_St", "Flo10-13",
          "larger St raises theta_id,gro and lowers theta_id,shr",
          "theta_id,gro grows with St", trend(ST, "St", transitions_mean("theta_id_gro"), +1)),
    Claim("gro_shr_Co", DEF, "fig:theta_mai_gro_varing_Co", "Flo1-5",
          "smaller Co raises theta_id,gro and lowers theta_id,shr",
          "theta_id,gro falls with Co", trend(CO, "Co", transitions_mean("theta_id_gro"), -1)),
    Claim("omega_e2", ORI, "fig:Flo9_0.8eta_1.2eta", "Flo9",
          "the modified vorticity is always aligned with e_2 (exactly so by construction: "
          "the paper's A = a b^T has rank one, its vorticity lies along a x b, which is the "
          "null eigenvector e_2 of its symmetric part)", "aligned",
          alignment("Flo9", "medium", "eomega_e2", True)),
    Claim("medium_e2", ORI, "fig:Flo9_0.8eta_1.2eta", "Flo9",
          "flocs of 0.8-1.2 eta align with e_2 (and with the vorticity)", "aligned",
          alignment("Flo9", "medium", "xf_e2", True)),
    Claim("small_e1", ORI, "fig:Flo9_0.4eta_0.8eta", "Flo9",
          "flocs below 0.8 eta align with the extensional direction e_1", "aligned",
          alignment("Flo9", "small", "xf_e1", True)),
    Claim("large_none", ORI, "(not shown)", "Flo9",
          "flocs above 1.2 eta have no preferred alignment", "no preference",
          alignment("Flo9", "large", "xf_e1", False)),
    Claim("floc_eL1", ORI, "fig:Flo9_All_Linear_Flocs_Aligement", "Flo9",
          "elongated flocs line up perfectly with e_L1 (as the paper defines B, exactly so "
          "by construction)", "aligned", alignment("Flo9", "medium", "xf_eL1", True)),
    Claim("omega_eL1", ORI, "fig:Flo9_Vorticity_Aligement", "Flo9",
          "the modified vorticity aligns strongly with e_L1", "aligned",
          alignment("Flo9", "medium", "eomega_eL1", True)),
    Claim("mean_D_f_below_eta", CON, "fig:Re5e3_Ds5e4_Dfmax", "Flo9",
          "the mean D_f stays below eta at all times", "mean D_f/eta < 1",
          condition("Flo9", lambda r: np.nanmax(r.frames["D_f_mean"]) / r.eta,
                    lambda v: v < 1.0, "largest mean D_f/eta over the run")),
    Claim("D_f_max_several_eta", CON, "fig:Re5e3_Ds5e4_Dfmax", "Flo9",
          "at any time the largest floc is several eta across", "D_f,max/eta >= 2",
          condition("Flo9", over_eta("D_f_max"), lambda v: v >= 2.0,
                    "D_f,max/eta, equilibrium window mean")),
    Claim("theta_big", CON, "fig:Re5e3_Ds5e4_theta_big", "Flo9",
          "about 20% of the flocs are larger than eta", "0.2",
          approx("Flo9", window_mean("theta_big"), 0.2)),
    Claim("theta_big_id_shr", CON, "fig:Re5e3_Ds5e4_theta_big", "Flo9",
          "a substantial share of the big flocs compact while keeping their identity",
          "0.1", approx("Flo9", transitions_mean("theta_big_id_shr"), 0.1)),
    Claim("big_br_ratio", CON, "fig:Re5e3_Ds5e4_theta_ratio", "Flo9",
          "about 60% of the breaking flocs are big", "0.6",
          approx("Flo9", lambda r: r.transitions_ratio("theta_big_br", "theta_br"), 0.6)),
    Claim("big_gro_ratio", CON, "fig:Re5e3_Ds5e4_theta_ratio", "Flo9",
          "only about 20% of the stretching, identity-keeping flocs are big", "0.2",
          approx("Flo9", lambda r: r.transitions_ratio("theta_big_id_gro", "theta_id_gro"),
                 0.2)),
    Claim("dt_big_gro", CON, "fig:Re5e3_Ds5e4_grow_flocs_continue_time", "Flo9",
          "big flocs keep growing only briefly: mean Delta t_big,gro about 4.8", "4.8",
          approx("Flo9", big_growth_mean, 4.8)),
    Claim("dt_big_gro_Flo14", CON, "fig:Re5e3_Ds1e6_grow_flocs_continue_time", "Flo14, Flo9",
          "Delta t_big,gro is shorter in Flo14 than in Flo9", "Flo14 < Flo9",
          trend(["Flo14", "Flo9"], None, big_growth_mean, +1,
                "mean Delta t_big,gro over the equilibrium window")),
    Claim("dt_big_gro_Flo15", CON, "fig:Re5e3_Ds1e7_grow_flocs_continue_time", "Flo15",
          "Delta t_big,gro about 20.5 in Flo15 (eta < D_p)", "20.5",
          approx("Flo15", big_growth_mean, 20.5)),
    Claim("D_f_n_f_rise", MOD, "sec. 4.3 figures", "Flo9",
          "D_f and n_f both rise during flocculation and are constant at equilibrium: larger "
          "flocs are more compact", "qualitative", co_rise("Flo9")),
    Claim("k2_power_law", MOD, "eq:power_nf_Df, fig:typical_fitting_Df_nf", "Flo1-15",
          "n_f = k_1 (D_f/D_p)^k_2 with k_1 = 1 fits every case; k_2 depends on St, Co, G",
          "good fit", guarded(k2_power_law(list(FLOCCULATION)))),
    Claim("k2_law", MOD, "eq:fitting_k2", "Flo1-15",
          "k_2 = 0.44 St^-0.018 Co^0.096 G^-1.5 over the 15 cases", "R^2 = 0.97",
          guarded(k2_law_refit(list(FLOCCULATION), "St_Co_G", 0.97))),
    Claim("k2_char_law", MOD, "eq:fitting_k2_char", "Flo1-15",
          "k_2 = St_char^-1.9 Co_char^0.1 / 1.3e5", "R^2 = 0.86",
          guarded(k2_law_refit(list(FLOCCULATION), "char", 0.86))),
    Claim("a3", MOD, "eq:fitting_nf", "Flo1-15",
          "with a_3 = 1 eq:fitting_nf matches the simulations within 30%", "a_3 = 1",
          guarded(nf_relation_within(list(FLOCCULATION), 0.3))),
    Claim("a1_a2_present", MOD, "fig:Comparsion_Df, tab:model list", "Flo4",
          "the present model fitted to Flo4's D_f(t): a_1 = 8, a_2 = 0.5 (a_3 = 1)",
          "a_1 = 8, a_2 = 0.5", guarded(calibrated("Flo4", "present", 8.0, 0.5))),
    Claim("k2_Flo4_Flo5", MOD, "fig:typical_fitting_Df_nf, eq:k2_Khelifa", "Flo4, Flo5",
          "n_f = 2 is reached at different D_f/D_p in Flo4 and Flo5, so one constant k_2 "
          "(Khelifa and Hill) does not fit both", "qualitative",
          guarded(k2_differs("Flo4", "Flo5"))),
    Claim("maggi_a3", MOD, "fig:nf_models_comparison", "Maggi (2007) experiments",
          "with a_3 = 4e-6 (G = 5/s) and 4e-5 (G = 40/s) the new n_f relation covers the "
          "experiments", "a_3 = 4e-6, 4e-5",
          not_judged("experimental data, not a simulation: `coupler model maggi` "
                     "(docs/models.md) reproduces the conversion and the curves")),
    Claim("a1_robust", MOD, "fig:new_model_comparsion", "Flo4",
          "the present model's prediction is reasonably robust to a_1 = 2 ... 32",
          "qualitative", guarded(a1_robustness("Flo4"))),
    Claim("a1_a2_combined", MOD, "fig:Comparsion_Df, tab:model list", "Flo4",
          "the combined model fitted to Flo4: a_1 = 2, a_2 = 0.5, k_1 = 1",
          "a_1 = 2, a_2 = 0.5", guarded(calibrated("Flo4", "combined", 2.0, 0.5))),
]


def evaluate_all(data: dict) -> list[tuple[Claim, Outcome]]:
    """Every claim judged on ``data`` (:func:`coupler.reproduction.results.load_results`)."""
    return [(c, c.evaluate(data)) for c in CLAIMS]
