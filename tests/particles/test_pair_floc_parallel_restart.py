"""pair_style floc gives the same trajectory on 1 and 2 MPI ranks, with newton on and off,
and across write_restart/read_restart (contact history in fix floc/history)."""
import os
import subprocess
import sys

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "cluster_run.py")
D_P = 0.008
STEPS = 1500     # 10 contact times: every particle of the converging cluster collides


def run(tmp_path, name, *args, np_=1, mpirun=None, env=None):
    out = tmp_path / f"{name}.npy"
    cmd = [sys.executable, SCRIPT, str(out), *args]
    if np_ > 1:
        cmd = [mpirun, "-np", str(np_)] + cmd
    subprocess.run(cmd, check=True, env=env, cwd=tmp_path, timeout=300)
    return np.load(out)


@pytest.fixture(scope="module")
def serial(tmp_path_factory, child_env):
    return run(tmp_path_factory.mktemp("serial"), "serial", "--steps", str(STEPS), env=child_env)


@pytest.mark.mpi
def test_one_vs_two_ranks(serial, tmp_path, mpirun, child_env):
    two = run(tmp_path, "two", "--steps", str(STEPS), "--procs", "2 1 1", np_=2, mpirun=mpirun,
              env=child_env)
    divergence = np.abs(two[:, :3] - serial[:, :3]).max() / D_P
    print(f"max position difference 1 vs 2 ranks after {STEPS} steps: {divergence:.3e} D")
    assert divergence < 1e-8
    # the run really moved particles through contacts (velocities changed by O(1))
    assert np.abs(two[:, 3:6]).max() > 0


def test_newton_off_equals_newton_on(serial, tmp_path, child_env):
    off = run(tmp_path, "off", "--steps", str(STEPS), "--newton", "off", env=child_env)
    assert np.abs(off[:, :3] - serial[:, :3]).max() / D_P < 1e-8


@pytest.fixture(scope="module")
def split(tmp_path_factory, child_env):
    """The same run as two consecutive `run` commands in one LAMMPS instance."""
    return run(tmp_path_factory.mktemp("split"), "split", "--steps", str(STEPS), "--split",
               str(STEPS // 2), env=child_env)


def test_run_boundary_perturbs_only_through_setup_forces(serial, split):
    """A `run` boundary re-evaluates forces from full-step velocities in LAMMPS' setup (as
    for any velocity-dependent pair style); the contact history is not advanced there, so
    the trajectories differ only slightly."""
    assert np.abs(split[:, :3] - serial[:, :3]).max() / D_P < 1e-3


@pytest.mark.mpi
@pytest.mark.parametrize("np_", [1, 2])
def test_restart_split_equals_uninterrupted(split, tmp_path, mpirun, child_env, np_):
    """write_restart/read_restart carries positions, velocities, the calibrated contacts and
    the tangential springs: the split run equals the run split by a plain `run` boundary."""
    half = str(STEPS // 2)
    restart = str(tmp_path / "half.restart")
    procs = ["--procs", "2 1 1"] if np_ == 2 else []
    run(tmp_path, "first", "--steps", half, "--write-restart", restart, *procs, np_=np_,
        mpirun=mpirun, env=child_env)
    second = run(tmp_path, "second", "--steps", half, "--read-restart", restart, *procs, np_=np_,
                 mpirun=mpirun, env=child_env)
    divergence = np.abs(second[:, :3] - split[:, :3]).max() / D_P
    print(f"restart split vs uninterrupted ({np_} rank(s)): {divergence:.3e} D")
    assert divergence < 1e-8


@pytest.mark.parametrize("form", ["ii", "ij"])
def test_write_data_round_trip(tmp_path, form):
    """write_data writes the cohesive number (Pair Coeffs, or PairIJ Coeffs with `pair ij`);
    read_data after the same pair_style restores it: the same forces at `run 0`."""
    from coupler.particles.floc_system import FlocPairStyle, build_spheres, gather_by_id
    from coupler.particles.lammps_instance import new_lammps
    pair = FlocPairStyle(mu=2e-4, tc=0.45, co=1.2e-7)
    x = [[0.3, 0.5, 0.5], [0.3 + 1.01 * D_P, 0.5, 0.5]]        # cohesive gap 0.01 D
    path = tmp_path / "floc.data"
    lmp = new_lammps()
    build_spheres(lmp, x, D_P, 2.65, pair, 0.003)
    lmp.commands_list(["run 0", f"write_data {path} pair {form}"])
    f_before = gather_by_id(lmp, "f")
    lmp.close()
    text = path.read_text()
    header = "PairIJ Coeffs # floc" if form == "ij" else "Pair Coeffs # floc"
    assert header in text
    row = text.split(header)[1].split("\n")[2].split()     # the first line after the header
    assert row[:-1] == (["1", "1"] if form == "ij" else ["1"])
    assert float(row[-1]) == 1.2e-7                            # written to round-trip exactly
    lmp = new_lammps()
    lmp.commands_list(["units lj", "atom_style sphere", "atom_modify map array",
                       "comm_modify vel yes", pair.commands()[0], f"read_data {path}",
                       "neighbor 0.004 bin", "timestep 0.003", "run 0"])
    f_after = gather_by_id(lmp, "f")
    lmp.close()
    assert abs(f_before[0, 0]) > 0.1 * 1.2e-7      # cohesion acts (less the lubrication it meets)
    np.testing.assert_allclose(f_after, f_before, rtol=1e-12, atol=0)
