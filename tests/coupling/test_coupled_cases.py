"""Every shipped case file validates; the pre-flight numbers of the paper's cases are those
computed from their parameters (docs/stability_maps.md, "Paper cases")."""
import glob
import os

import pytest

from coupler.config import load_case
from coupler.coupling.preflight import stability_numbers
from coupler.models.paper_cases import TURBULENCE

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASES = sorted(glob.glob(os.path.join(REPO, "cases", "*.toml"))) + [
    os.path.join(REPO, "coupler", "scenes", "demo.toml")]


@pytest.mark.parametrize("path", CASES, ids=[os.path.basename(p) for p in CASES])
def test_case_file_validates(path):
    load_case(path)


def _campaign_cases():
    import tomllib
    with open(os.path.join(REPO, "results", "campaign.toml"), "rb") as f:
        return [r["case"] for r in tomllib.load(f)["run"]]


@pytest.mark.parametrize("rel", _campaign_cases())
def test_every_member_of_the_campaign_passes_the_preflight(rel):
    """Each run of the campaign, and each ensemble member with its own substeps or contacts,
    passes the pre-flight at the planner's estimate of the flow (the paper's table 2): a
    refused member would stop the campaign at its insertion."""
    from coupler.config.tables import member_cases
    from coupler.coupling import planner, preflight

    case = load_case(os.path.join(REPO, rel))
    est = planner.fluid_estimate(case)
    members = member_cases(case) if "ensemble" in case else [("", case)]
    for name, member in members:
        preflight.check(planner.stability(member, est))


# dt from CFL 0.5 with u_max ~ 4 u_rms, dt_p = dt/15 (the paper's substeps, which the
# automatic n_sub keeps in a quiescent fluid)
@pytest.mark.parametrize("name, tau_ratio, gamma_ratio", [
    ("Flo1", 8.7, 19), ("Flo5", 8.7, 19), ("Flo9", 16, 10), ("Flo10", 23, 7.2),
    ("Flo13", 437, 0.38), ("Flo15", 100, 1.7)])
def test_paper_case_stability_numbers(name, tau_ratio, gamma_ratio):
    case = load_case(os.path.join(REPO, "cases", f"{name}.toml"))
    tur = {"Flo1": "Tur1", "Flo5": "Tur1", "Flo9": "Tur5", "Flo10": "Tur6", "Flo13": "Tur6",
           "Flo15": "Tur8"}[name]
    u_rms = TURBULENCE[tur][4]
    n = case["fluid"]["grid"]
    dt = 0.5 * (1.0 / n) / (4.0 * u_rms)
    nums = {x.name: x for x in stability_numbers(case, dt, n, case["fluid"]["Re"])}
    # the table's figures are rounded to two digits
    assert nums["tau_p/dt_p"].value == pytest.approx(tau_ratio, rel=0.06)
    assert nums["gamma_lub dt_p/m_eff"].value == pytest.approx(gamma_ratio, rel=0.06)
    assert nums["T_c/dt_p"].value == pytest.approx(150)
    assert nums["D_p/h"].value == pytest.approx(1.024)


@pytest.mark.parametrize("name, n_sub", [("Flo9", 15), ("Flo12", 16), ("Flo13", 24), ("Flo15", 22)])
def test_paper_cases_get_the_substeps_their_rigid_contacts_need(name, n_sub):
    """In the paper's turbulence (table 2's eta and G), the design impact speed G D_p +
    u_eta min(1, St_eta) of the inertial cases Flo12, Flo13 and Flo15 needs more than the
    paper's 15 substeps to resolve a rigid contact by 10 steps; the automatic n_sub provides
    them, and every case then passes the pre-flight."""
    from coupler.coupling import preflight
    from coupler.models.paper_cases import FLOCCULATION

    case = load_case(os.path.join(REPO, "cases", f"{name}.toml"))
    tur = FLOCCULATION[name][0]
    re, eta, u_rms = TURBULENCE[tur][0], TURBULENCE[tur][3], TURBULENCE[tur][4]
    n = case["fluid"]["grid"]
    dt = 0.5 * (1.0 / n) / (4.0 * u_rms)
    plan = preflight.plan_contacts(case, dt, re, preflight.shear_rate(re, eta), eta)
    assert plan.n_sub == n_sub
    nums = preflight.stability_numbers(case, dt, n, re, eta=eta, plan=plan)
    preflight.check(nums)
    steps = {x.name: x.value for x in nums}["collision steps"]
    assert 10.0 <= steps < 10.0 * (n_sub / (n_sub - 1)) or n_sub == 15
