"""1 vs 2 MPI ranks (x slabs) give the same fields, under a real mpirun."""
import os
import subprocess
import sys

import numpy as np
import pytest
from mpi4py import MPI

from coupler.fluid import TurbulenceSolver

DRIVER = os.path.join(os.path.dirname(__file__), "fluid_mpi_driver.py")


@pytest.mark.mpi
def test_two_ranks_match_one_rank(tmp_path, mpirun, child_env):
    subprocess.run([mpirun, "-np", "2", sys.executable, DRIVER, str(tmp_path)],
                   env=child_env, check=True, timeout=300)
    subprocess.run([sys.executable, DRIVER, str(tmp_path)], env=child_env, check=True,
                   timeout=300)
    u1, u2 = np.load(tmp_path / "u_np1.npy"), np.load(tmp_path / "u_np2.npy")
    assert u1.shape == u2.shape == (3, 16, 16, 16)
    # same forcing on every rank, dt from a global max: only FFT round-off differs
    assert np.max(np.abs(u1 - u2)) <= 1e-12 * np.max(np.abs(u1))
    assert np.load(tmp_path / "t_np1.npy")[0] == pytest.approx(
        np.load(tmp_path / "t_np2.npy")[0], rel=1e-13)
    # a checkpoint written by 2 ranks restores the same state on 1 rank
    a = TurbulenceSolver(16, 2000.0, 5.5e4, comm=MPI.COMM_SELF)
    b = TurbulenceSolver(16, 2000.0, 5.5e4, comm=MPI.COMM_SELF)
    a.load_checkpoint(str(tmp_path / "ckpt_np1.h5"))
    b.load_checkpoint(str(tmp_path / "ckpt_np2.h5"))
    assert a.step_count == b.step_count == 10
    assert np.max(np.abs(a.u_hat - b.u_hat)) <= 1e-12 * np.max(np.abs(a.u_hat))
    assert np.array_equal(a.forcing.b, b.forcing.b)
