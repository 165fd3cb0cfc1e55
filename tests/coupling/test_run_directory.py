"""The run directory of `coupler run`: ownership, resume and extend, checkpoints that do not
change trajectories, and one-line errors for what users get wrong."""
import json
import os
import stat
import subprocess
import sys

import numpy as np
import pytest
from mpi4py import MPI

from coupler.cli import main
from coupler.runs.coupled import run_case
from coupler.particles.lammps_instance import new_lammps
from coupler.runs import RunDirError
from test_coupled_run import read_dumps, write_case

TURB = {"Re": 5000.0, "D_s": 50000.0, "grid": 16, "seed": 3, "init": "random",
        "init_urms": 0.03, "dt_max": 1.0}        # steps set by the CFL rule: all different
UNIFORM = {"flow": "uniform", "flow_amplitude": 0.05, "flow_dt": 0.045, "flow_grid": 16,
           "duration": 0.45, "dump_every": 0.045, "checkpoint_every": 0.18}


def uniform_case(tmp_path, name="u", co=0.0, **coupling):
    return write_case(tmp_path / f"{name}.toml", {"N": 30, "rho_s": 2.65, "Co": co},
                      {**UNIFORM, **coupling})


def turbulent_case(tmp_path, name, checkpoint_every=0.0, duration=6.0):
    """2000 cohesive particles colliding and flocculating in a 16^3 flow (lubrication,
    contacts with tangential history, drag): every state LAMMPS carries matters."""
    return write_case(tmp_path / f"{name}.toml", {"N": 2000, "rho_s": 2.65, "Co": 1.2e-6},
                      {"duration": duration, "dump_every": 3.0, "spinup": 0.0,
                       "checkpoint_every": checkpoint_every, "progress_every": 1000}, TURB)


def final_state(run_dir):
    """x, v, omega of every atom (by id) in the newest checkpoint, to the last bit."""
    ck = os.path.join(run_dir, "checkpoints")
    with open(os.path.join(ck, "latest")) as fh:
        path = os.path.join(ck, fh.read().strip(), "lammps.restart")
    lmp = new_lammps(comm=MPI.COMM_SELF)
    try:
        lmp.command(f"read_restart {path}")
        n = lmp.extract_global("nlocal")
        order = np.argsort(np.array(lmp.numpy.extract_atom("id")[:n]))
        return np.hstack([np.array(lmp.numpy.extract_atom(k)[:n])[order]
                          for k in ("x", "v", "omega")])
    finally:
        lmp.close()


def coupler_run(*args):
    return main(["run", "--quiet"] + [str(a) for a in args])


# ---- checkpoints do not change trajectories ------------------------------------------------

def test_checkpoints_and_interruptions_leave_the_trajectory_bit_for_bit(tmp_path):
    """The same run (i) with a checkpoint at the end only, (ii) with one after every fluid
    step, (iii) stopped at fluid step 37 (no scheduled checkpoint there) and resumed, and
    (iv) ended at t = 3 and extended to 6: identical positions, velocities and spins to the
    last bit. The restart carries the forces of the last step and the neighbor lists are
    rebuilt on a fixed grid of steps, so a restart's setup changes nothing; the extension
    continues from the checkpoint before the step that landed on t = 3, which the longer
    run takes in full."""
    ref = turbulent_case(tmp_path, "ref")
    every = turbulent_case(tmp_path, "every", checkpoint_every=1e-6)
    short = turbulent_case(tmp_path, "short", duration=3.0)
    assert coupler_run(ref, "--out", tmp_path / "ref") == 0
    assert coupler_run(every, "--out", tmp_path / "every") == 0
    assert coupler_run(ref, "--out", tmp_path / "cut", "--max-steps", 17) == 0
    assert coupler_run(ref, "--out", tmp_path / "cut", "--resume") == 0
    assert coupler_run(short, "--out", tmp_path / "ext") == 0
    assert coupler_run(short, "--out", tmp_path / "ext", "--extend", 6.0) == 0
    a = final_state(tmp_path / "ref")
    assert np.abs(a[:, 3:6]).max() > 1e-3                     # the flow moved them
    for other in ("every", "cut", "ext"):
        b = final_state(tmp_path / other)
        assert np.array_equal(a, b), f"{other}: max difference {np.abs(a - b).max():.3e}"
    summary = json.loads((tmp_path / "cut" / "summary.json").read_text())
    assert summary["segments"] == 2 and summary["fluid_steps"] == json.loads(
        (tmp_path / "ref" / "summary.json").read_text())["fluid_steps"]
    log = (tmp_path / "cut" / "log.lammps").read_text()
    assert log.count("Created orthogonal box") == 1 and log.count("Reading restart file") == 1


def test_a_run_resumed_on_another_machine_names_both_cpus(tmp_path, monkeypatch):
    """Wall times of segments on different CPUs do not compare: summary.json lists each
    kind of CPU the run's segments ran on, once, in order."""
    import coupler.runs.coupled as coupled
    case = turbulent_case(tmp_path, "cpus", duration=1.0)
    assert coupled.this_cpu().endswith(f", {os.cpu_count()} cores")
    for cpu, extra in (("CPU A, 2 cores", ("--max-steps", 3)), ("CPU B, 16 cores", ("--resume",))):
        monkeypatch.setattr(coupled, "this_cpu", lambda cpu=cpu: cpu)
        assert coupler_run(case, "--out", tmp_path / "cpus", *extra) == 0
    summary = json.loads((tmp_path / "cpus" / "summary.json").read_text())
    assert summary["segments"] == 2 and summary["cpus"] == ["CPU A, 2 cores", "CPU B, 16 cores"]


def test_the_fluid_ahead_of_the_particles_changes_no_bit(tmp_path):
    """[coupling] fluid_ahead = true: the fluid computes its next step in a thread while
    LAMMPS takes the particles' substeps. With checkpoints every 0.5, a stop at fluid step
    17 and a resume, a resume from a checkpoint taken mid-run (the newest one damaged), and
    an extension from t = 3 to 6 (each keeps the fluid in step at an output, a stop or the
    landing), every bit is as in the plain run, and the fluid did run ahead on most
    steps."""
    ref = turbulent_case(tmp_path, "ref")
    assert coupler_run(ref, "--out", tmp_path / "ref") == 0
    a = final_state(tmp_path / "ref")
    for name, duration, every in (("ahead", 6.0, 0.5), ("short", 3.0, 0.0)):
        path = turbulent_case(tmp_path, name, checkpoint_every=every, duration=duration)
        with open(path) as fh:
            text = fh.read().replace("[coupling]\n", "[coupling]\nfluid_ahead = true\n")
        with open(path, "w") as fh:
            fh.write(text)
    ahead, short = tmp_path / "ahead.toml", tmp_path / "short.toml"
    assert coupler_run(ahead, "--out", tmp_path / "ahead") == 0
    assert coupler_run(ahead, "--out", tmp_path / "cut", "--max-steps", 17) == 0
    assert coupler_run(ahead, "--out", tmp_path / "cut", "--resume") == 0
    assert coupler_run(short, "--out", tmp_path / "ext") == 0
    assert coupler_run(short, "--out", tmp_path / "ext", "--extend", 6.0) == 0
    # a resume from a checkpoint taken mid-run (t ~ 3, where the fluid runs ahead on the
    # steps around it): the newest (at the stop) damaged, the run goes on from the one before
    assert coupler_run(ahead, "--out", tmp_path / "mid", "--max-steps", 20) == 0
    ck = tmp_path / "mid" / "checkpoints"
    with open(ck / (ck / "latest").read_text().strip() / "fluid.h5", "r+b") as fh:
        fh.truncate(100)
    assert coupler_run(ahead, "--out", tmp_path / "mid", "--resume") == 0
    for other in ("ahead", "cut", "ext", "mid"):
        b = final_state(tmp_path / other)
        assert np.array_equal(a, b), f"{other}: max difference {np.abs(a - b).max():.3e}"
    summary = json.loads((tmp_path / "ahead" / "summary.json").read_text())
    assert json.loads((tmp_path / "ref" / "summary.json").read_text())["fluid_ahead_steps"] == 0
    assert summary["fluid_ahead_steps"] > 0.5 * summary["fluid_steps"]
    stats = [np.loadtxt(tmp_path / d / "fluid_stats.csv", delimiter=",", skiprows=1)
             for d in ("ref", "ahead")]
    assert np.array_equal(*stats)          # taken before the fluid moved on


def test_a_wall_time_budget_stops_with_a_checkpoint_and_the_resume_changes_no_bit(tmp_path):
    """--max-hours: the run stops after the first fluid step past its budget (here at
    once, with the fluid ahead of the particles), leaves a checkpoint, and its resume ends
    as the uninterrupted run."""
    ref = turbulent_case(tmp_path, "ref")
    assert coupler_run(ref, "--out", tmp_path / "ref") == 0
    path = turbulent_case(tmp_path, "budget")
    with open(path) as fh:
        text = fh.read().replace("[coupling]\n", "[coupling]\nfluid_ahead = true\n")
    with open(path, "w") as fh:
        fh.write(text)
    assert coupler_run(path, "--out", tmp_path / "b", "--max-hours", 1e-9) == 0
    first = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert first["fluid_steps"] == 1 and first["t_end"] < 6.0
    assert coupler_run(path, "--out", tmp_path / "b", "--resume") == 0
    assert np.array_equal(final_state(tmp_path / "ref"), final_state(tmp_path / "b"))
    assert coupler_run(path, "--out", tmp_path / "c", "--max-hours", 0) == 2


# ---- ownership -------------------------------------------------------------------------------

def test_a_fresh_run_never_writes_into_another_runs_directory(tmp_path):
    out = tmp_path / "run"
    assert coupler_run(uniform_case(tmp_path), "--out", out) == 0
    first = sorted(os.listdir(out / "dumps"))
    with pytest.raises(RunDirError, match=r"--resume.*--extend T.*--overwrite"):
        run_case(uniform_case(tmp_path, "other", duration=0.18), str(out), MPI.COMM_WORLD,
                 quiet=True)
    assert sorted(os.listdir(out / "dumps")) == first              # nothing touched
    # --overwrite: the old run's outputs go first (no later dumps of the longer run remain)
    assert coupler_run(uniform_case(tmp_path, "other", duration=0.18), "--out", out,
                       "--overwrite") == 0
    times, _ = read_dumps(out)
    assert len(first) == 11 and len(times) == 5 and times[-1] == pytest.approx(0.18)
    ident = json.loads((out / "run.json").read_text())
    assert ident["case_file"].endswith("other.toml") and len(ident["case_sha256"]) == 64


def test_a_directory_with_foreign_files_is_refused(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    assert coupler_run(uniform_case(tmp_path), "--out", out) == 2
    assert "is not empty (notes.txt)" in capsys.readouterr().out
    assert coupler_run(uniform_case(tmp_path), "--out", out, "--overwrite") == 0
    assert (out / "notes.txt").read_text() == "keep me"             # only run outputs go


# ---- resume and extend -----------------------------------------------------------------------

def test_resume_refuses_new_physics_and_accepts_new_output_intervals(tmp_path, capsys):
    out = tmp_path / "run"
    assert coupler_run(uniform_case(tmp_path), "--out", out, "--max-steps", 5) == 0
    changed = uniform_case(tmp_path, "changed", co=1e-7, flow_amplitude=0.04)
    assert coupler_run(changed, "--out", out, "--resume") == 2
    msg = capsys.readouterr().out
    assert "[particles] Co: 0.0 -> 1e-07" in msg and "[coupling] flow_amplitude: 0.05 -> 0.04" in msg
    assert msg.count("\n") == 1                                     # one line
    control = uniform_case(tmp_path, "control", dump_every=0.09, checkpoint_every=0.09)
    assert coupler_run(control, "--out", out, "--resume") == 0
    times, _ = read_dumps(out)
    # dumps every 0.045 up to the stop at step 5 (t = 0.225), then every 0.09
    np.testing.assert_allclose(times, [0, .045, .09, .135, .18, .225, .27, .36, .45], atol=1e-9)


def test_resume_of_a_finished_run_says_so_and_extend_needs_a_later_time(tmp_path, capsys):
    out = tmp_path / "run"
    case = uniform_case(tmp_path)
    assert coupler_run(case, "--out", out) == 0
    capsys.readouterr()
    assert main(["run", case, "--out", str(out), "--resume"]) == 0
    assert "is finished: it is at t = 0.45" in capsys.readouterr().out
    assert coupler_run(case, "--out", out, "--extend", 0.3) == 2
    assert "already at t = 0.45" in capsys.readouterr().out
    assert coupler_run(case, "--out", out, "--extend", 0.9) == 0
    times, _ = read_dumps(out)
    assert len(times) == 21 and times[-1] == pytest.approx(0.9)


def test_resume_without_a_checkpoint_starts_afresh(tmp_path, capsys):
    """What a requeue script that always passes --resume needs."""
    out = tmp_path / "new"
    assert main(["run", uniform_case(tmp_path), "--out", str(out), "--resume"]) == 0
    assert "no checkpoint" in capsys.readouterr().out
    assert len(read_dumps(out)[0]) == 11


def test_a_damaged_newest_checkpoint_falls_back_to_the_previous_one(tmp_path, capsys):
    ref, out = tmp_path / "ref", tmp_path / "run"
    case = uniform_case(tmp_path, checkpoint_every=0.09)
    assert coupler_run(case, "--out", ref) == 0
    assert coupler_run(case, "--out", out, "--max-steps", 5) == 0   # checkpoints at 4, 5
    ck = out / "checkpoints"
    newest = ck / (ck / "latest").read_text().strip()
    with open(newest / "fluid.h5", "r+b") as fh:                     # truncated by a crash
        fh.truncate(100)
    assert main(["run", case, "--out", str(out), "--resume"]) == 0
    assert "is damaged (fluid.h5 has 100 bytes" in capsys.readouterr().out
    assert "resumed from" in (out / "coupler.log").read_text()
    assert np.array_equal(final_state(ref), final_state(out))


# ---- errors users make: one line, exit 2 ------------------------------------------------------

@pytest.mark.parametrize("problem,expected", [
    ("binary case", "not a text (UTF-8 TOML) file"),
    ("directory case", "is a directory, not a TOML file"),
    ("out is a file", "is a file or lies below one"),
    ("out below a file", "is a file or lies below one"),
    ("max steps 0", "--max-steps 0: must be at least 1"),
    ("missing fluid checkpoint", "fluid_checkpoint = 'nowhere.h5': no such file"),
    ("over-full packing", "beyond the jamming fraction"),
])
def test_user_errors_exit_2_with_one_line(tmp_path, capsys, problem, expected):
    case, out, extra = uniform_case(tmp_path), tmp_path / "out", []
    if problem == "binary case":
        case = tmp_path / "b.toml"
        case.write_bytes(bytes(range(256)))
    elif problem == "directory case":
        case = tmp_path
    elif problem == "out is a file":
        out.write_text("x")
    elif problem == "out below a file":
        out.write_text("x")
        out = out / "sub"
    elif problem == "max steps 0":
        extra = ["--max-steps", 0]
    elif problem == "missing fluid checkpoint":
        case = write_case(tmp_path / "f.toml", {"N": 30, "rho_s": 2.65, "Co": 0.0},
                          {"duration": 1.0, "fluid_checkpoint": "nowhere.h5"}, TURB)
    elif problem == "over-full packing":
        case = write_case(tmp_path / "p.toml", {"N": 2_000_000, "rho_s": 2.65, "Co": 0.0},
                          {**UNIFORM})
    assert main(["run", str(case), "--out", str(out)] + [str(e) for e in extra]) == 2
    msg = capsys.readouterr().out
    assert expected in msg and msg.count("\n") == 1, msg


def test_a_run_that_would_fill_the_disk_is_refused_at_the_start(tmp_path, capsys, monkeypatch):
    """The free space is checked against what is still to be written: a resume needs less."""
    import shutil

    from coupler.config import load_case
    from coupler.coupling.planner import disk_still_needed
    case, out = uniform_case(tmp_path), tmp_path / "out"
    assert coupler_run(case, "--out", out, "--max-steps", 5) == 0      # to t = 0.225 of 0.45
    fresh, rest = disk_still_needed(load_case(case)), disk_still_needed(load_case(case), 0.225)
    assert rest < 0.75 * fresh                  # the dumps, not the checkpoints, dominate
    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage._replace(free=(fresh + rest) / 2))
    assert main(["run", str(case), "--out", str(tmp_path / "new")]) == 2
    msg = capsys.readouterr().out
    assert "the run would write about" in msg and "free: free some space" in msg, msg
    assert msg.count("\n") == 1 and not list((tmp_path / "new" / "dumps").iterdir())
    assert coupler_run(case, "--out", out, "--resume") == 0
    assert len(read_dumps(out)[0]) == 11


def test_read_only_run_directory(tmp_path, capsys):
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only directories")
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        assert main(["run", uniform_case(tmp_path), "--out", str(out)]) == 2
        assert "cannot write there" in capsys.readouterr().out
    finally:
        out.chmod(stat.S_IRWXU)


def test_outputs_have_the_users_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        assert coupler_run(uniform_case(tmp_path), "--out", tmp_path / "run") == 0
    finally:
        os.umask(old)
    for rel in ("run.json", "case.toml", "summary.json", "checkpoints/latest"):
        assert stat.S_IMODE(os.stat(tmp_path / "run" / rel).st_mode) == 0o644, rel


@pytest.mark.mpi
def test_an_error_on_rank_0_alone_stops_both_ranks(tmp_path, mpirun, child_env):
    """The run directory lies below a file: only rank 0 touches the file system, and the
    error reaches rank 1 instead of leaving it at a barrier."""
    (tmp_path / "file").write_text("x")
    proc = subprocess.run([mpirun, "-np", "2", sys.executable, "-m", "coupler", "run",
                           uniform_case(tmp_path), "--out", str(tmp_path / "file" / "run")],
                          env=child_env, cwd=tmp_path, timeout=120, capture_output=True,
                          text=True)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert proc.stdout.count("is a file or lies below one") == 1


def test_resume_never_starts_over_on_top_of_damaged_checkpoints(tmp_path, capsys):
    out = tmp_path / "run"
    case = uniform_case(tmp_path, checkpoint_every=0.0)
    assert coupler_run(case, "--out", out, "--max-steps", 3) == 0   # one checkpoint
    ck = out / "checkpoints"
    (ck / (ck / "latest").read_text().strip() / "state.json").write_text("{ not json")
    dumps = sorted(os.listdir(out / "dumps"))
    assert main(["run", case, "--out", str(out), "--resume"]) == 2
    msg = capsys.readouterr().out
    assert "no readable checkpoint" in msg and "is damaged" in msg and msg.count("\n") == 1
    assert sorted(os.listdir(out / "dumps")) == dumps                # nothing deleted
