"""Every shipped case file validates; the pre-flight numbers of the paper's cases are those
of SPEC.md's stability table."""
import glob
import os

import pytest

from coupler.cases import load_case
from coupler.coupling.preflight import stability_numbers
from coupler.models.paper_cases import TURBULENCE

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASES = sorted(glob.glob(os.path.join(REPO, "cases", "*.toml"))) + [
    os.path.join(REPO, "coupler", "scenes", "demo.toml")]


@pytest.mark.parametrize("path", CASES, ids=[os.path.basename(p) for p in CASES])
def test_case_file_validates(path):
    load_case(path)


# SPEC.md "Stability facts": dt from CFL 0.5 with u_max ~ 4 u_rms, dt_p = dt/15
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
