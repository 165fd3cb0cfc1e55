"""Case files: the paper's Tur cases load; bad files are refused naming the key."""
import os

import pytest

from coupler.config import CaseError, dump_case, load_case, schema_markdown

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TABLE2 = {"Tur1": (5.0e3, 1.0e4), "Tur2": (2.0e3, 5.5e4), "Tur3": (3.0e3, 5.1e4),
          "Tur4": (4.0e3, 5.05e4), "Tur5": (5.0e3, 5.0e4), "Tur6": (5.0e3, 1.0e5),
          "Tur7": (5.0e3, 1.0e6), "Tur8": (5.0e3, 1.0e7)}

GOOD = """
[fluid]
Re = 5000.0
D_s = 5.0e4
grid = 32
[run]
t_end = 10.0
t_average_start = 5.0
"""


def write(tmp_path, text, name="c.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("name", sorted(TABLE2))
def test_paper_cases_load_with_table2_parameters(name):
    case = load_case(os.path.join(REPO, "cases", f"{name}.toml"), require=("fluid",))
    assert (case["fluid"]["Re"], case["fluid"]["D_s"]) == TABLE2[name]
    assert case["fluid"]["grid"] == 128 and case["fluid"]["k_f"] == 2.3
    assert case.label() == name


def test_defaults_filled_and_round_trip(tmp_path):
    case = load_case(write(tmp_path, GOOD))
    assert case["fluid"]["T_L"] == 1.0 and case["fluid"]["cfl"] == 0.5
    again = load_case(write(tmp_path, dump_case(case), "again.toml"))
    assert again == case


@pytest.mark.parametrize("text, fragment", [
    (GOOD.replace("grid = 32", "grid = 32\nReynolds = 3.0"), "[fluid] Reynolds"),
    (GOOD.replace("Re = 5000.0", "Re = -5000.0"), "[fluid] Re = -5000.0: must be > 0"),
    (GOOD.replace("D_s = 5.0e4", "D_s = \"big\""), "[fluid] D_s = 'big': must be a number"),
    (GOOD.replace("grid = 32", "grid = 32.5"), "[fluid] grid = 32.5: must be an integer"),
    (GOOD.replace("grid = 32", "grid = 33"), "[fluid] grid = 33: must be even"),
    (GOOD.replace("D_s = 5.0e4\n", ""), "[fluid] D_s: required key missing"),
    (GOOD + "\n[fluids]\nRe = 1.0\n", "unknown table [fluids]"),
    (GOOD.replace("t_average_start = 5.0", "t_average_start = 12.0"),
     "[run] t_average_start = 12.0: must be < t_end"),
    (GOOD.replace("grid = 32", "grid = 32\ncfl = 0.8"), "[fluid] cfl = 0.8: must be (0, 0.5]"),
    (GOOD.replace("grid = 32", "grid = 32\ninit = \"noise\""), "[fluid] init = 'noise'"),
    ("[fluid\nRe = 1", "not valid TOML"),
])
def test_bad_case_is_refused_naming_the_key(tmp_path, text, fragment):
    with pytest.raises(CaseError) as exc:
        load_case(write(tmp_path, text))
    assert fragment in str(exc.value)


def test_grid_must_be_multiple_of_rank_count(tmp_path):
    path = write(tmp_path, GOOD.replace("grid = 32", "grid = 34"))
    load_case(path, n_ranks=2)
    with pytest.raises(CaseError, match=r"\[fluid\] grid = 34: must be a multiple of the "
                                        r"number of MPI ranks \(4\)"):
        load_case(path, n_ranks=4)


def test_missing_required_table(tmp_path):
    with pytest.raises(CaseError, match=r"missing table \[fluid\]"):
        load_case(write(tmp_path, "[run]\nt_end = 3.0\nt_average_start = 1.0\n"),
                  require=("fluid",))


def test_docs_case_format_is_generated_from_the_schema():
    with open(os.path.join(REPO, "docs", "case_format.md")) as fh:
        assert fh.read() == schema_markdown(), \
            "regenerate: python -m coupler.config > docs/case_format.md"
