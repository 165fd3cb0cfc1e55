"""Snapshots open in an XDMF reader with the right grid and values; checkpoints refuse
bad files with a message naming the problem."""
import os

import numpy as np
import pytest
from mpi4py import MPI

from coupler.fluid import CheckpointError, TurbulenceSolver, write_snapshot


def test_snapshot_xdmf_is_a_corectmesh_with_the_right_nodes_and_values(tmp_path):
    """The XDMF of a snapshot describes a 3DCoRectMesh (origin 0, spacing h) whose data,
    read where the XDMF points (h5 path, dimensions), hold u at node (i, j, k) at index
    [k, j, i] (x fastest: the XDMF/VTK layout ParaView reads as image data)."""
    import xml.etree.ElementTree as ET

    import h5py
    s = TurbulenceSolver(8, 2000.0, 5.5e4, comm=MPI.COMM_SELF, init="random")
    s.step()
    xmf = write_snapshot(s, str(tmp_path), 3, time_origin=0.25)
    assert os.path.basename(xmf) == "snapshot_0003.xmf"
    n, h = 8, 1.0 / 8
    grid = ET.parse(xmf).getroot().find("Domain/Grid")
    topo = grid.find("Topology")
    assert topo.get("TopologyType") == "3DCoRectMesh" and topo.get("Dimensions") == "8 8 8"
    origin, spacing = [np.array(d.text.split(), float) for d in grid.find("Geometry")]
    assert np.array_equal(origin, [0, 0, 0]) and np.allclose(spacing, h, rtol=1e-15)

    def item(attr):
        elem = grid.find(f"Attribute[@Name='{attr}']/DataItem")
        fname, dataset = elem.text.strip().split(":")
        with h5py.File(tmp_path / fname, "r") as f:
            data = f[dataset][...]
            assert f.attrs["run_time"] == pytest.approx(f.attrs["time"] - 0.25)
        assert list(data.shape) == [int(v) for v in elem.get("Dimensions").split()]
        return data
    vel, wmag = item("velocity"), item("vorticity_magnitude")
    u = s.velocity()
    w = s.vorticity()
    w_expected = np.sqrt((w ** 2).sum(axis=0))
    rng = np.random.default_rng(0)
    for i, j, k in rng.integers(0, n, (20, 3)):
        assert np.array_equal(vel[k, j, i], u[:, i, j, k])
        assert wmag[k, j, i] == pytest.approx(w_expected[i, j, k], rel=1e-14)
    collection = ET.parse(tmp_path / "snapshots.xmf").getroot().find("Domain/Grid")
    assert collection.get("CollectionType") == "Temporal"
    assert float(collection.find("Grid/Time").get("Value")) == pytest.approx(s.time - 0.25)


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
