"""Snapshots open in an XDMF reader with the right grid and values; checkpoints refuse
bad files with a message naming the problem."""
import os

import meshio
import numpy as np
import pytest
from mpi4py import MPI

from coupler.fluid import CheckpointError, TurbulenceSolver, write_snapshot


def test_snapshot_xdmf_opens_in_meshio_with_right_grid_and_values(tmp_path):
    s = TurbulenceSolver(8, 2000.0, 5.5e4, comm=MPI.COMM_SELF, init="random")
    s.step()
    xmf = write_snapshot(s, str(tmp_path), 3)
    assert os.path.basename(xmf) == "snapshot_0003.xmf"
    mesh = meshio.read(xmf)
    n, h = 8, 1.0 / 8
    assert mesh.points.shape == (n ** 3, 3)
    assert mesh.cells[0].type == "hexahedron" and len(mesh.cells[0].data) == (n - 1) ** 3
    u = s.velocity()
    rng = np.random.default_rng(0)
    for p in rng.integers(0, n ** 3, 20):
        i, j, k = np.unravel_index(p, (n, n, n))
        assert np.allclose(mesh.points[p], (i * h, j * h, k * h), rtol=0, atol=1e-15)
        assert np.array_equal(mesh.point_data["velocity"][p], u[:, i, j, k])
    w = s.vorticity()
    wmag = np.sqrt((w ** 2).sum(axis=0)).ravel()
    assert np.allclose(mesh.point_data["vorticity_magnitude"], wmag, rtol=1e-14)
    # every hexahedron spans one grid cell: corner 0 at the origin corner, 6 opposite
    hexa = mesh.cells[0].data
    assert np.allclose(mesh.points[hexa[:, 6]] - mesh.points[hexa[:, 0]], h, atol=1e-15)


def test_truncated_checkpoint_is_refused(tmp_path):
    s = TurbulenceSolver(8, 2000.0, 5.5e4, comm=MPI.COMM_SELF)
    path = tmp_path / "c.h5"
    s.save_checkpoint(str(path))
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="truncated"):
        s.load_checkpoint(str(path))


def test_checkpoint_of_another_run_is_refused(tmp_path):
    s = TurbulenceSolver(8, 2000.0, 5.5e4, comm=MPI.COMM_SELF)
    s.save_checkpoint(str(tmp_path / "c.h5"))
    other = TurbulenceSolver(8, 3000.0, 5.5e4, comm=MPI.COMM_SELF)
    with pytest.raises(CheckpointError, match="re = 2000"):
        other.load_checkpoint(str(tmp_path / "c.h5"))


def test_checkpoint_write_is_atomic(tmp_path, monkeypatch):
    s = TurbulenceSolver(8, 2000.0, 5.5e4, comm=MPI.COMM_SELF)
    path = tmp_path / "c.h5"
    s.save_checkpoint(str(path))
    before = path.read_bytes()
    s.step()

    def fail(*args, **kw):
        raise OSError("disk full")
    monkeypatch.setattr(os, "fsync", fail)
    with pytest.raises(OSError):
        s.save_checkpoint(str(path))
    assert path.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["c.h5"]  # no temporary left behind


def test_regridded_checkpoint_keeps_the_common_modes(tmp_path):
    fine = TurbulenceSolver(32, 2000.0, 5.5e4, comm=MPI.COMM_SELF, init="random")
    fine.step()
    fine.save_checkpoint(str(tmp_path / "fine.h5"))
    coarse = TurbulenceSolver(16, 2000.0, 5.5e4, comm=MPI.COMM_SELF)
    with pytest.raises(CheckpointError, match="n = 32"):
        coarse.load_checkpoint(str(tmp_path / "fine.h5"))
    coarse.load_checkpoint(str(tmp_path / "fine.h5"), regrid=True)
    coarse.save_checkpoint(str(tmp_path / "coarse.h5"))
    back = TurbulenceSolver(32, 2000.0, 5.5e4, comm=MPI.COMM_SELF)
    back.load_checkpoint(str(tmp_path / "coarse.h5"), regrid=True)
    # modes with |n_i| <= 5 (16^3 keeps |n_i| < 16/3) survive both ways unchanged
    for s in (coarse, back):
        keep = ((np.abs(s.wn.nx) <= 5) & (np.abs(s.wn.ny) <= 5) & (s.wn.nz <= 5))
        assert np.all(s.u_hat[:, ~np.broadcast_to(keep, s.wn.k2.shape)] == 0)
    sel = np.broadcast_to((np.abs(back.wn.nx) <= 5) & (np.abs(back.wn.ny) <= 5)
                          & (back.wn.nz <= 5), back.wn.k2.shape)
    assert np.array_equal(back.u_hat[:, sel], fine.u_hat[:, sel])
    assert back.time == fine.time and np.array_equal(back.forcing.b, fine.forcing.b)
