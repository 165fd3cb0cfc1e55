"""Coupled runs on the LIGGGHTS engine (`[particles] engine = "liggghts"`).

The particles of one case on LAMMPS and on LIGGGHTS, as two members of one ensemble (the
same fluid, seed and every other key): pair floc is the same code on both engines and the
coupler drives both through the same calls, so the dumps must be the same files, also when
the run is stopped and resumed from its checkpoints. Skipped where the LIGGGHTS engine is
not installed (docs/liggghts.md).
"""
import pytest

from coupler.config import CaseError, load_case
from coupler.particles import liggghts_instance
from test_ensemble import ensemble_case, run
from test_coupled_run import write_case

REASON = liggghts_instance.available()
BOTH = '[{name = "lammps", engine = "lammps"}, {name = "liggghts", engine = "liggghts"}]'


@pytest.mark.skipif(REASON is not None, reason=f"LIGGGHTS engine: {REASON}")
def test_the_same_run_on_both_engines_also_when_resumed(tmp_path):
    ens = ensemble_case(tmp_path, members=BOTH)
    assert run(ens, "--out", tmp_path / "whole") == 0
    assert run(ens, "--out", tmp_path / "cut", "--max-steps", 9) == 0
    assert run(ens, "--out", tmp_path / "cut", "--resume") == 0
    lammps_dumps = sorted((tmp_path / "whole" / "members" / "lammps" / "dumps").iterdir())
    assert len(lammps_dumps) == 3
    for d in lammps_dumps:
        for run_dir in ("whole", "cut"):
            other = tmp_path / run_dir / "members" / "liggghts" / "dumps" / d.name
            assert other.read_bytes() == d.read_bytes(), f"{run_dir}: {d.name}"
    # the resumed LIGGGHTS member restored its clock and its contacts from the checkpoint
    log = (tmp_path / "cut" / "members" / "liggghts" / "coupler.log").read_text()
    assert "resumed from" in log


@pytest.mark.skipif(REASON is not None, reason=f"LIGGGHTS engine: {REASON}")
def test_the_stock_granular_peer_flocculates_and_resumes_exactly(tmp_path):
    """LIGGGHTS' own granular model (pair = "stock", docs/liggghts.md) in the same run: it
    forms flocs, and a stop and resume continues it to the bit."""
    stock = '[{name = "stock", engine = "liggghts", pair = "stock", coupling = {drag = "explicit"}}]'
    ens = ensemble_case(tmp_path, members=stock)
    assert run(ens, "--out", tmp_path / "whole") == 0
    assert run(ens, "--out", tmp_path / "cut", "--max-steps", 9) == 0
    assert run(ens, "--out", tmp_path / "cut", "--resume") == 0
    dumps = sorted((tmp_path / "whole" / "members" / "stock" / "dumps").iterdir())
    for d in dumps:
        assert (tmp_path / "cut" / "members" / "stock" / "dumps" / d.name).read_bytes() == d.read_bytes()
    log = (tmp_path / "whole" / "members" / "stock" / "coupler.log").read_text()
    n_f = int(log.rsplit("N_f = ", 1)[1].split(",")[0])
    assert n_f < 2000                       # contacts stuck by the sjkr cohesion


def liggghts_case(tmp_path, particles=None, **coupling):
    return write_case(tmp_path / "lig.toml",
                      {"N": 100, "rho_s": 2.65, "Co": 1.2e-6, "engine": "liggghts",
                       **(particles or {})},
                      {"duration": 1.0, **coupling},
                      {"Re": 5000.0, "D_s": 50000.0, "grid": 16})


def test_liggghts_runs_on_one_rank_in_one_thread(tmp_path):
    with pytest.raises(CaseError, match="runs on one MPI rank"):
        load_case(liggghts_case(tmp_path), n_ranks=2)
    with pytest.raises(CaseError, match="member_threads = 1"):
        load_case(liggghts_case(tmp_path, member_threads=2))


def test_the_stock_peer_needs_liggghts_rigid_contacts_and_explicit_drag(tmp_path):
    with pytest.raises(CaseError, match="needs engine"):
        load_case(liggghts_case(tmp_path, {"pair": "stock", "engine": "lammps"}, drag="explicit"))
    with pytest.raises(CaseError, match="drag"):
        load_case(liggghts_case(tmp_path, {"pair": "stock"}))
    with pytest.raises(CaseError, match="contact"):
        load_case(liggghts_case(tmp_path, {"pair": "stock", "contact": "paper"}, drag="explicit"))
    load_case(liggghts_case(tmp_path, {"pair": "stock"}, drag="explicit"))


def test_unknown_engine_is_refused(tmp_path):
    path = write_case(tmp_path / "x.toml", {"N": 100, "rho_s": 2.65, "Co": 1.2e-6,
                                            "engine": "hoomd"}, {"duration": 1.0},
                      {"Re": 5000.0, "D_s": 50000.0, "grid": 16})
    with pytest.raises(CaseError, match="engine"):
        load_case(path)
