"""Ensemble runs: members in one fluid equal the same particle systems run alone."""
import json
import subprocess
import sys

import numpy as np
import pytest

from coupler.cli import main
from coupler.config import CaseError, load_case
from coupler.config.tables import member_cases
from test_coupled_run import write_case
from test_run_directory import final_state

TURB = {"Re": 5000.0, "D_s": 50000.0, "grid": 16, "seed": 3, "init": "random",
        "init_urms": 0.03, "dt_max": 1.0}


def ensemble_case(tmp_path, name="ens", members='[{name = "a", seed = 1}, '
                  '{name = "b", seed = 2, Co = 2.4e-6}]', duration=6.0):
    path = write_case(tmp_path / f"{name}.toml", {"N": 2000, "rho_s": 2.65, "Co": 1.2e-6},
                      {"duration": duration, "dump_every": 3.0, "spinup": 1.0,
                       "checkpoint_every": 0.0, "progress_every": 1000}, TURB)
    with open(path, "a") as fh:
        fh.write(f"[ensemble]\nmembers = {members}\n")
    return path


def solo_case(tmp_path, name, **particles):
    return write_case(tmp_path / f"{name}.toml",
                      {"N": 2000, "rho_s": 2.65, "Co": 1.2e-6, **particles},
                      {"duration": 6.0, "dump_every": 3.0, "spinup": 1.0,
                       "checkpoint_every": 0.0, "progress_every": 1000}, TURB)


def run(*args):
    return main(["run", "--quiet"] + [str(a) for a in args])


def test_members_equal_solo_runs_bit_for_bit_also_when_resumed(tmp_path):
    """Two members (other seed, other Co) in one fluid against each run alone: the same
    positions, velocities and spins to the last bit; so too after a stop at fluid step 9
    and a resume, and the dumps are the same files."""
    ens = ensemble_case(tmp_path)
    assert run(ens, "--out", tmp_path / "ens") == 0
    assert run(ens, "--out", tmp_path / "cut", "--max-steps", 9) == 0
    assert run(ens, "--out", tmp_path / "cut", "--resume") == 0
    assert run(solo_case(tmp_path, "a", seed=1), "--out", tmp_path / "a") == 0
    assert run(solo_case(tmp_path, "b", seed=2, Co=2.4e-6), "--out", tmp_path / "b") == 0
    for name in ("a", "b"):
        solo = final_state(tmp_path / name)
        for ensemble in ("ens", "cut"):
            member = final_state(tmp_path / ensemble / "members" / name)
            assert np.array_equal(solo, member), f"{ensemble}/{name}"
        dumps = sorted((tmp_path / name / "dumps").iterdir())
        assert [d.read_bytes() for d in dumps] == [
            (tmp_path / "ens" / "members" / name / "dumps" / d.name).read_bytes() for d in dumps]
    assert not np.array_equal(final_state(tmp_path / "a"), final_state(tmp_path / "b"))
    summary = json.loads((tmp_path / "cut" / "summary.json").read_text())
    assert summary["segments"] == 2 and summary["wall_s"] > summary["segment_wall_s"]


@pytest.mark.parametrize("members,message", [
    ('[{name = "a", seed = 1}, {name = "a", seed = 2}]', "the name 'a' appears twice"),
    ('[{seed = 1}]', "needs a name"),
    ('[{name = "a", grid = 32}]', "members may change [particles] keys"),
    ('[{name = "a", coupling = {duration = 2.0}}]', "coupling.duration"),
    ('[{name = "a", D_p = -1.0}]', "member 'a': [particles] D_p = -1.0"),
    ('[]', "members is empty"),
])
def test_bad_ensembles_are_refused(tmp_path, members, message):
    with pytest.raises(CaseError) as err:
        load_case(ensemble_case(tmp_path, members=members))
    assert message in str(err.value)


def test_a_member_case_is_the_case_with_its_particles(tmp_path):
    case = load_case(ensemble_case(tmp_path))
    (name_a, a), (name_b, b) = member_cases(case)
    assert (name_a, a["particles"]["seed"], a["particles"]["Co"]) == ("a", 1, 1.2e-6)
    assert (name_b, b["particles"]["seed"], b["particles"]["Co"]) == ("b", 2, 2.4e-6)
    assert "ensemble" not in a and a["fluid"] == case["fluid"]


@pytest.mark.mpi
def test_an_ensemble_under_two_ranks(tmp_path, mpirun, child_env):
    """Under mpirun -np 2 each member agrees with the serial ensemble to round-off, as a
    single run does on 1 and 2 ranks."""
    ens = ensemble_case(tmp_path, duration=2.0)
    assert run(ens, "--out", tmp_path / "serial") == 0
    subprocess.run([mpirun, "-np", "2", sys.executable, "-m", "coupler", "run", ens, "--out",
                    str(tmp_path / "mpi"), "--quiet"], check=True, env=child_env,
                   cwd=tmp_path, timeout=600)
    for name in ("a", "b"):
        a = final_state(tmp_path / "serial" / "members" / name)
        b = final_state(tmp_path / "mpi" / "members" / name)
        assert np.abs(a - b).max() < 1e-9


@pytest.mark.mpi
def test_threads_under_two_ranks(tmp_path, mpirun, child_env):
    """Under mpirun -np 2, members in two threads and the fluid a step ahead in a third
    (each on a communicator of its own, MPI_THREAD_MULTIPLE) give every bit of the plain
    two-rank run."""
    ens = ensemble_case(tmp_path, duration=2.0)
    with open(ens) as fh:
        text = fh.read().replace("[coupling]\n",
                                 "[coupling]\nmember_threads = 2\nfluid_ahead = true\n")
    threaded = tmp_path / "threaded.toml"
    threaded.write_text(text)
    for case, out in ((ens, "plain"), (threaded, "threads")):
        subprocess.run([mpirun, "-np", "2", sys.executable, "-m", "coupler", "run", str(case),
                        "--out", str(tmp_path / out), "--quiet"], check=True, env=child_env,
                       cwd=tmp_path, timeout=600)
    for name in ("a", "b"):
        assert np.array_equal(final_state(tmp_path / "plain" / "members" / name),
                              final_state(tmp_path / "threads" / "members" / name))


@pytest.mark.parametrize("threading", ["member_threads = 2", "member_threads = 2\nfluid_ahead = true"])
def test_members_in_concurrent_threads_give_the_same_runs(tmp_path, threading):
    """[coupling] member_threads = 2: the members' LAMMPS steps run in two threads (each
    instance on its own communicator), and with fluid_ahead the fluid steps in a third
    meanwhile; every bit of every member is as in one thread."""
    ens = ensemble_case(tmp_path, duration=3.0)
    assert run(ens, "--out", tmp_path / "one") == 0
    with open(ens) as fh:
        text = fh.read().replace("[coupling]\n", f"[coupling]\n{threading}\n")
    threaded = tmp_path / "threaded.toml"
    threaded.write_text(text)
    assert run(threaded, "--out", tmp_path / "two") == 0
    for name in ("a", "b"):
        assert np.array_equal(final_state(tmp_path / "one" / "members" / name),
                              final_state(tmp_path / "two" / "members" / name))


def test_a_member_may_change_the_particle_side_of_the_coupling(tmp_path):
    """A member with coupling = {time_interpolation = "held"} in the same fluid as one with
    the default linear u_f: each equals its solo run (a fidelity rung that shares the
    fluid with the faithful one)."""
    ens = ensemble_case(tmp_path, members='[{name = "linear", seed = 1}, '
                        '{name = "held", seed = 1, coupling = {time_interpolation = "held"}}]',
                        duration=3.0)
    assert run(ens, "--out", tmp_path / "ens") == 0
    held = write_case(tmp_path / "held.toml", {"N": 2000, "rho_s": 2.65, "Co": 1.2e-6, "seed": 1},
                      {"duration": 3.0, "dump_every": 3.0, "spinup": 1.0, "checkpoint_every": 0.0,
                       "progress_every": 1000, "time_interpolation": "held"}, TURB)
    assert run(held, "--out", tmp_path / "solo_held") == 0
    assert np.array_equal(final_state(tmp_path / "solo_held"),
                          final_state(tmp_path / "ens" / "members" / "held"))
    assert not np.array_equal(final_state(tmp_path / "ens" / "members" / "linear"),
                              final_state(tmp_path / "ens" / "members" / "held"))
