"""Coupled runs on the LIGGGHTS engine (`[particles] engine = "liggghts"`).

The particles of one case on LAMMPS and on LIGGGHTS, as two members of one ensemble (the
same fluid, seed and every other key): pair floc is the same code on both engines and the
coupler drives both through the same calls, so the dumps must be the same files, also when
the run is stopped and resumed from its checkpoints, and with the fluid a step ahead. Skipped where the LIGGGHTS engine is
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
    # the fluid a step ahead in its own thread (MPICH) beside LIGGGHTS (OpenMPI)
    ahead = tmp_path / "ahead.toml"
    ahead.write_text(open(ens).read().replace("[coupling]\n", "[coupling]\nfluid_ahead = true\n"))
    assert run(ahead, "--out", tmp_path / "ahead") == 0
    lammps_dumps = sorted((tmp_path / "whole" / "members" / "lammps" / "dumps").iterdir())
    assert len(lammps_dumps) == 3
    for d in lammps_dumps:
        for run_dir in ("whole", "cut", "ahead"):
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


def test_stock_peer_constants_follow_from_the_rigid_contacts():
    """The peer's material constants (no LIGGGHTS needed): Hertz's 4/3 E* sqrt(R*) is the
    rigid contacts' static floor F_ref/(delta_ref D_p)^(3/2), the largest attraction of a
    contact is Co, and without cohesion there is no cohesion energy."""
    from coupler.particles.stock_granular import POISSON, StockGranular
    d = 0.008
    m = StockGranular(d_p=d, f_ref=1.59e-7, overlap=0.01, co=1.2e-7, edry=0.97, friction=0.15)
    e_star = m.youngs_modulus / (2 * (1 - POISSON**2))
    assert 4 / 3 * e_star * (d / 4) ** 0.5 == pytest.approx(1.59e-7 / (0.01 * d) ** 1.5, rel=1e-12)
    assert m.pull_off() == pytest.approx(1.2e-7, rel=1e-9)
    # the exact intersection area needs a slightly larger k_c than the first-order estimate
    k_first = (27 * m.k_n**2 * 1.2e-7 / 4) ** (1 / 3) / (3.141592653589793 * d / 2)
    assert 1.0 < m.cohesion_energy_density / k_first < 1.01
    dry = StockGranular(d_p=d, f_ref=1.59e-7, overlap=0.01, co=0.0, edry=0.97, friction=0.15)
    assert dry.cohesion_energy_density == 0.0 and dry.pull_off() == 0.0


def test_check_reports_the_liggghts_engine(capsys):
    """`coupler check` says whether the optional engine can be used, and why not."""
    from coupler.cli import main
    assert main(["check"]) == 0
    out = capsys.readouterr().out
    assert "pair_style floc registered: yes" in out
    line = next(l for l in out.splitlines() if l.startswith("LIGGGHTS engine:"))
    assert ("not available (" in line) == (REASON is not None)
