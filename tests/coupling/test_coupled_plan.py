"""`coupler plan`: estimates, refusals and the ladder choice."""
import os

import pytest

from coupler.config import load_case
from coupler.cli import main
from coupler.coupling import planner

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_paper_case_estimate_uses_table_2():
    est = planner.fluid_estimate(load_case(os.path.join(REPO, "cases", "Flo9.toml")))
    assert est["u_rms"] == 0.022 and est["eta"] == 0.018
    assert est["dt"] == pytest.approx(0.5 / 128 / (7 * 0.022))


def test_fluid_step_estimate_is_the_step_the_solver_takes(tmp_path):
    """The plan's fluid step CFL h / (7 u_rms), from a checkpoint of forced turbulence
    (Tur2's Re and D_s on 32^3, spun up to t = 15 from a random field), against the step
    the solver then takes. Its CFL speed max(|u|+|v|+|w|) is 5.9-6.9 u_rms over t = 15-20
    here (6.3 on average in the Flo6-8 runs at 48^3), so the estimate lies within 25% of
    it, on the safe side; the old u_max = 4 u_rms overestimated the step by 50-70%."""
    from mpi4py import MPI

    from coupler.fluid import TurbulenceSolver
    fluid = TurbulenceSolver(32, 2000.0, 5.5e4, comm=MPI.COMM_SELF, init="random",
                             init_urms=0.05, seed=2, effort="FFTW_ESTIMATE")
    while fluid.time < 15.0:
        fluid.step()
    checkpoint = str(tmp_path / "fluid.h5")
    fluid.save_checkpoint(checkpoint)
    case = load_case(os.path.join(REPO, "cases", "Flo6_48_linear.toml"))
    case["fluid"]["grid"], case["fluid"]["seed"] = 32, 2
    case["coupling"]["fluid_checkpoint"] = checkpoint
    est = planner.fluid_estimate(case, comm=MPI.COMM_SELF)
    fluid.step()
    assert fluid.cfl == pytest.approx(0.5) and fluid.dt < case["fluid"]["dt_max"]
    assert 0.75 * fluid.dt <= est["dt"] <= fluid.dt


def test_eswaran_pope_estimate_is_close_to_table_2(tmp_path):
    """A case whose (Re, D_s) is not a paper row: the E-P estimate, checked here on Tur6's
    parameters slightly perturbed, lands within 25% of the table's u_rms and eta."""
    text = open(os.path.join(REPO, "cases", "Flo10.toml")).read().replace("D_s = 100000.0",
                                                                           "D_s = 100001.0")
    path = tmp_path / "c.toml"
    path.write_text(text)
    est = planner.fluid_estimate(load_case(str(path)))
    assert est["u_rms"] == pytest.approx(3.2e-2, rel=0.25)
    assert est["eta"] == pytest.approx(1.48e-2, rel=0.1)


def test_plan_refuses_explicit_lubrication_at_flo9(tmp_path, capsys):
    text = open(os.path.join(REPO, "cases", "Flo9.toml")).read().replace(
        "seed = 1\n", 'seed = 1\nlubrication = "explicit"\n', 1)
    path = tmp_path / "explicit.toml"
    path.write_text(text)
    assert main(["plan", str(path), "--no-calibrate"]) == 2
    out = capsys.readouterr().out
    assert "gamma_lub dt_p/m_eff = 5.982 violates <= 0.7289 (explicit lubrication" in out


def test_plan_accepts_the_paper_case(capsys):
    assert main(["plan", os.path.join(REPO, "cases", "Flo9.toml"), "--no-calibrate"]) == 0
    assert "tau_p/dt_p" in capsys.readouterr().out


def test_plan_reports_what_the_collected_runs_of_the_case_cost(tmp_path, capsys):
    """The calibration times the dilute start only: the plan also says what each collected
    run of the case took (its series, or an ensemble run of its name), once per run."""
    import json
    results = tmp_path / "results"

    def summary(folder, realisation, **kw):
        (results / folder / realisation).mkdir(parents=True)
        (results / folder / realisation / "summary.json").write_text(json.dumps(kw))
    summary("Flo9_a_seed1", "run", run="Flo9_a_seed1", series="Flo9_a", t_reached=4000.0,
            duration=4000.0, finished=True, wall_s=5400.0, segments=3, cpus=["CPU X"])
    summary("Flo9_a_seed2", "run", run="Flo9_a_seed2", series="Flo9_a", t_reached=1200.0,
            duration=4000.0, finished=False, wall_s=1800.0, segments=1, cpus=[])
    for k in (1, 2):                   # an ensemble: one run, two realisations
        summary("Flo9_a", f"seed{k}", run="Flo9_a", t_reached=300.0, duration=4000.0,
                finished=False, wall_s=3600.0, members_in_run=2)
    summary("Flo9_a_seed3", "run", run="Flo9_a_seed3", series="Flo9_a", t_reached=500.0,
            duration=500.0, finished=True, wall_s=900.0, segments=1, cpus=[])  # case longer now
    summary("Flo9_b", "run", run="Flo9_b", series="Flo9_b", wall_s=1.0)   # another case
    (results / "Flo9_a_seed2" / "half").mkdir()
    (results / "Flo9_a_seed2" / "half" / "summary.json").write_text('{"run": ')  # cut off
    case = tmp_path / "Flo9_a.toml"
    case.write_text(open(os.path.join(REPO, "cases", "Flo9.toml")).read().replace(
        'name = "Flo9"', 'name = "Flo9_a"', 1))
    assert main(["plan", str(case), "--no-calibrate", "--results", str(results)]) == 0
    out = capsys.readouterr().out.splitlines()
    i = out.index(f"measured ({results}/): 4 collected run(s) of Flo9_a, wall time:")
    assert out[i + 1:i + 5] == [
        "  Flo9_a: 1.00 h to t = 300 of 4000 (its last segment only; CPU not recorded, "
        "2 members in one fluid)",
        "  Flo9_a_seed1: 1.50 h to its end t = 4000 (3 segment(s); CPU X)",
        "  Flo9_a_seed2: 0.50 h to t = 1200 of 4000 (1 segment(s); CPU not recorded)",
        "  Flo9_a_seed3: 0.25 h to t = 500, its end then (the case now runs to 1000) "
        "(1 segment(s); CPU not recorded)"]
    assert main(["plan", str(case), "--no-calibrate", "--results", str(tmp_path)]) == 0
    assert f"measured ({tmp_path}/): no collected run of Flo9_a" in capsys.readouterr().out


def test_the_calibration_times_the_particles_dilute_and_in_bonded_flocs(tmp_path):
    """The flocculated timing has every bond of its flocs of 8 in the lubrication solve
    (7 per floc), and the cost takes the timing asked for. (What the timings are is for
    benchmarks.)"""
    text = open(os.path.join(REPO, "cases", "Flo9.toml")).read()
    text = text.replace("N = 10000", "N = 400", 1).replace("grid = 128", "grid = 16", 1)
    path = tmp_path / "small.toml"
    path.write_text(text)
    case = load_case(str(path))
    costs = planner.calibrate_costs(case, [16], mu=1 / 5000, dt_p=0.003, v_rel=0.005)
    assert set(costs) == {"fluid", "sampling", "lammps_step", "lammps_step_flocs",
                          "lubricated_pairs_flocs"}
    assert costs["lubricated_pairs_flocs"] >= 400 // 8 * 7
    assert costs["lammps_step"] > 0 and costs["lammps_step_flocs"] > 0
    fast = planner.cost_per_time(costs, 16, "trilinear", 10, 0.05)
    assert planner.cost_per_time(dict(costs, lammps_step_flocs=costs["lammps_step"]), 16,
                                 "trilinear", 10, 0.05, particles="lammps_step_flocs") == fast


@pytest.mark.mpi
def test_plan_under_mpirun_calibrates_on_both_ranks_and_prints_once(tmp_path, mpirun,
                                                                    child_env):
    import subprocess
    import sys
    text = open(os.path.join(REPO, "cases", "Flo9.toml")).read()
    path = tmp_path / "small.toml"
    path.write_text(text.replace("N = 10000", "N = 400", 1).replace("grid = 128", "grid = 16", 1))
    out = subprocess.run([mpirun, "-np", "2", sys.executable, "-m", "coupler", "plan",
                          str(path), "--results", str(tmp_path)], capture_output=True,
                         text=True, env=child_env, timeout=600, check=True).stdout
    assert out.count("estimated cost:") == 1 and out.count("case Flo9") == 1, out
    assert "(+ spin-up), 2 ranks" in out


def test_cheapest_rung_choice():
    ladder = [
        {"scene": "Flo9", "rung": "faithful", "settings": "", "status": "ok", "cost_ratio": "1",
         "err_N_f": "0", "err_D_f": "0", "err_n_f_lar": "0"},
        {"scene": "Flo9", "rung": "grid 64", "settings": "", "status": "ok", "cost_ratio": "0.2",
         "err_N_f": "0.05", "err_D_f": "0.02", "err_n_f_lar": "0.01"},
        {"scene": "Flo9", "rung": "grid 32", "settings": "", "status": "ok", "cost_ratio": "0.05",
         "err_N_f": "0.3", "err_D_f": "0.1", "err_n_f_lar": "0.1"},
        {"scene": "Flo9", "rung": "explicit", "settings": "", "status": "refused",
         "cost_ratio": "0.01", "err_N_f": "0", "err_D_f": "0", "err_n_f_lar": "0"},
    ]
    assert planner.cheapest_rung(ladder, "Flo9", 0.1)["rung"] == "grid 64"
    assert planner.cheapest_rung(ladder, "Flo9", 0.5)["rung"] == "grid 32"
    assert planner.cheapest_rung(ladder, "Flo9", 0.001)["rung"] == "faithful"
    assert planner.cheapest_rung(ladder, "Flo13", 0.5) is None


def test_scene_classes():
    assert planner.scene_for(load_case(os.path.join(REPO, "cases", "Flo9.toml"))) == "Flo9"
    assert planner.scene_for(load_case(os.path.join(REPO, "cases", "Flo13.toml"))) == "Flo13"


def test_disk_estimate_matches_a_run(tmp_path):
    """coupler plan's disk estimate against what a small turbulent run writes (moving
    particles, so full-length numbers in the dumps): within 25%."""
    import os

    from mpi4py import MPI

    from coupler.coupling.planner import disk_estimate
    from coupler.runs.coupled import run_case
    from test_coupled_run import write_case
    path = write_case(tmp_path / "d.toml", {"N": 2000, "rho_s": 2.65, "Co": 1.2e-7},
                      {"duration": 4.0, "dump_every": 1.0, "spinup": 2.0,
                       "checkpoint_every": 0.0, "snapshot_every": 2.0},
                      {"Re": 5000.0, "D_s": 50000.0, "grid": 16, "init": "random",
                       "init_urms": 0.03})
    run_case(path, str(tmp_path / "run"), MPI.COMM_WORLD, quiet=True)
    est = disk_estimate(load_case(path))

    def size(sub):
        root = tmp_path / "run" / sub
        return sum(os.path.getsize(os.path.join(d, f)) for d, _, fs in os.walk(root) for f in fs)
    late = os.path.getsize(sorted((tmp_path / "run" / "dumps").iterdir())[-1])
    assert abs(late * est["frames"] - est["dumps"]) < 0.25 * est["dumps"]
    assert abs(size("snapshots") - est["snapshots"]) < 0.25 * est["snapshots"]
    assert size("checkpoints") < 1.25 * est["checkpoints"]


def test_cost_of_an_ensemble_counts_the_fluid_once():
    from coupler.coupling.planner import cost_per_time
    costs = {"fluid": {64: 0.04}, "sampling": {(64, "trilinear"): 0.01}, "lammps_step": 0.002}
    one = cost_per_time(costs, 64, "trilinear", 15, 0.05)
    four = cost_per_time(costs, 64, "trilinear", 15, 0.05, members=4)
    assert one == pytest.approx((0.04 + 0.01 + 15 * 0.002) / 0.05)
    assert four == pytest.approx((0.04 + 4 * (0.01 + 15 * 0.002)) / 0.05)


def test_plan_checks_each_ensemble_member(tmp_path, capsys):
    """A member's own n_sub is checked like a case's: 10 substeps do not resolve Flo9's
    design impact (8.9 steps < 10), so plan names that member and exits with 2."""
    text = open(os.path.join(REPO, "cases", "Flo9_64_rungs.toml")).read()
    text = text.replace('{name = "nsub12_2", seed = 2, coupling = {n_sub = 12}}',
                        '{name = "nsub10_2", seed = 2, coupling = {n_sub = 10}}')
    path = tmp_path / "rungs.toml"
    path.write_text(text)
    assert main(["plan", str(path), "--no-calibrate"]) == 2
    out = capsys.readouterr().out
    assert "member 'nsub12_1': n_sub = 12, collision steps 10.7: ok" in out
    assert ("member 'nsub10_2': n_sub = 10, collision steps 8.9: coupler run would refuse it"
            in out)
    assert "n_sub >= 12 resolves it" in out
