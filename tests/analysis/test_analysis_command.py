"""``coupler analyse`` end to end on a small hand-made run directory."""
import csv

import h5py
import numpy as np
import pytest
from analysis_dumpwriter import write_dump

from coupler.cli import main

D = 0.008
COLS = ("id", "type", "radius", "x", "y", "z", "vx", "vy", "vz", "d_ufx", "d_ufy", "d_ufz")


def chains(n, size, rng):
    """n particles in straight chains of ``size`` (random directions), chains far apart."""
    x = np.zeros((n, 3))
    for c, start in enumerate(range(0, n, size)):
        origin = np.array([0.1 + 0.2 * (c % 5), 0.1 + 0.2 * ((c // 5) % 5), 0.1 + 0.2 * (c // 25)])
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        for k, i in enumerate(range(start, min(start + size, n))):
            x[i] = origin + k * D * 1.001 * d
    return np.mod(x, 1.0)


@pytest.fixture
def run_dir(tmp_path):
    rng = np.random.default_rng(0)
    n = 60
    sizes = [1, 1, 2, 2, 3, 3, 4, 5, 6, 6, 6, 6, 6]          # aggregation, then a plateau
    frames = [{"positions": chains(n, s, rng), "time": 0.5 * k,
               "u_f": rng.normal(size=(n, 3))} for k, s in enumerate(sizes)]
    write_dump(tmp_path / "dump.lammpstrj", frames, columns=COLS)
    with open(tmp_path / "fluid_stats.csv", "w") as f:
        f.write("time,k,epsilon,eta\n0,1,1,0.020\n3,1,1,0.016\n")
    return tmp_path, n, sizes


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_analyse_run_directory_writes_every_output(run_dir, capsys):
    path, n, sizes = run_dir
    out = path / "out"
    assert main(["analyse", str(path), "--out", str(out), "--dT", "1.5", "--quiet",
                 "--flocs-csv"]) == 0
    stdout = capsys.readouterr().out
    assert "eta = 0.018" in stdout and "fluid_stats.csv" in stdout   # mean of the file
    frames = read_csv(out / "frames.csv")
    for col in ("time", "N_f", "N_p_mean", "D_f_mean", "D_g_mean", "n_f_mean",
                "n_f_lar_mean", "D_f_max", "theta_big"):
        assert col in frames[0]
    n_f = [int(r["N_f"]) for r in frames]
    assert n_f == [-(-n // s) for s in sizes]                         # ceil(n / size)
    assert float(frames[-1]["N_p_mean"]) == pytest.approx(n / n_f[-1])
    assert float(frames[0]["D_f_max"]) == pytest.approx(D)
    flocs = read_csv(out / "flocs.csv")
    assert list(flocs[0]) == ["frame", "time", "floc", "N_p", "D_f", "D_g", "n_f",
                              "x_c", "y_c", "z_c"]
    assert len(flocs) == sum(n_f)
    tr = read_csv(out / "transitions.csv")
    assert len(tr) == len(sizes) - 3                                   # dT = 3 frames
    for r in tr:
        assert float(r["theta_id"]) + float(r["theta_ad"]) + float(r["theta_br"]) == \
            pytest.approx(1.0)
    with h5py.File(out / "analysis.h5") as h:
        assert h["labels"].shape == (len(sizes), n)
        assert h["flocs/D_f"].shape == (sum(n_f),)
        assert h.attrs["eta"] == pytest.approx(0.018)
        assert "alignment/pdf" in h and "big_growth/duration" in h
        assert h["stage"].attrs["N_f_eq"] > 0
        assert h["fit/dDf_dt"].shape == h["fit/time"].shape
    for png in ("N_f", "N_p_classes", "theta", "sizes", "size_distribution", "alignment",
                "big_growth", "floc_history"):
        assert (out / f"{png}.png").stat().st_size > 1000


def test_history_of_the_largest_floc_follows_its_particles(run_dir):
    """Chains grow 1, 1, 2, 2, 3, 3, 4, 5, 6, ...: the largest final chain, followed back
    through its particles, had exactly those sizes."""
    from coupler.analysis import FlocStatistics, open_dumps
    from coupler.analysis.stages import floc_history
    path, n, sizes = run_dir
    res = FlocStatistics(open_dumps(str(path))).run().results
    h = floc_history(res.labels, res.flocs)
    assert h["N_p"].tolist() == sizes
    np.testing.assert_allclose(h["share"] * 6, np.minimum(sizes, 6))


def test_a_single_frame_writes_no_empty_transition_figure(tmp_path):
    write_dump(tmp_path / "a.lammpstrj", [{"positions": chains(30, 3, np.random.default_rng(0)),
                                           "time": 0.0}])
    assert main(["analyse", str(tmp_path / "a.lammpstrj"), "--out", str(tmp_path / "o"),
                 "--eta", "0.02", "--quiet"]) == 0
    assert (tmp_path / "o" / "N_f.png").exists() and not (tmp_path / "o" / "theta.png").exists()


def test_analyse_stride_keeps_transitions(run_dir):
    path, n, sizes = run_dir
    out = path / "strided"
    assert main(["analyse", str(path), "--out", str(out), "--dT", "1.0", "--stride", "2",
                 "--quiet", "--no-plots"]) == 0
    frames = read_csv(out / "frames.csv")
    assert [float(r["time"]) for r in frames] == [0.5 * k for k in range(0, len(sizes), 2)]
    tr = read_csv(out / "transitions.csv")
    assert [float(r["t_end"]) - float(r["t_start"]) for r in tr] == [1.0] * (len(frames) - 1)


def test_analyse_without_eta_gives_the_floc_counts(tmp_path, capsys):
    write_dump(tmp_path / "a.lammpstrj", [{"positions": np.full((3, 3), 0.5) + np.eye(3) * 0.1,
                                           "time": 0.0}])
    assert main(["analyse", str(tmp_path / "a.lammpstrj"), "--out", str(tmp_path / "o"),
                 "--quiet"]) == 0
    assert "eta unknown" in capsys.readouterr().out
    frames = read_csv(tmp_path / "o" / "frames.csv")
    assert frames[0]["N_f"] == "3" and frames[0]["theta_big"] == "nan"
    assert not (tmp_path / "o" / "flocs.csv").exists()             # opt-in (in analysis.h5)


def test_frames_written_twice_are_named(tmp_path, capsys):
    # a frame 0.05 after each of t = 2 and 3 (dumps due every 1 written twice)
    times = [0.0, 1.0, 2.0, 2.05, 3.0, 3.05, 4.0, 5.0]
    x = np.full((3, 3), 0.5) + np.eye(3) * 0.1
    write_dump(tmp_path / "a.lammpstrj", [{"positions": x, "time": t} for t in times])
    assert main(["analyse", str(tmp_path / "a.lammpstrj"), "--out", str(tmp_path / "o"),
                 "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "2 frame(s) follow the one before" in out and "t = 2.05 .. 3.05" in out
    write_dump(tmp_path / "b.lammpstrj", [{"positions": x, "time": t} for t in range(6)])
    assert main(["analyse", str(tmp_path / "b.lammpstrj"), "--out", str(tmp_path / "p"),
                 "--quiet"]) == 0
    assert "written twice" not in capsys.readouterr().out


def test_dumps_inside_a_run_directory_find_its_eta(run_dir, capsys):
    """A dump file (or a glob of them) given by path inside a run directory: eta from the
    run's fluid_stats.csv, outputs in the run's analysis/."""
    path, n, sizes = run_dir
    (path / "dumps").mkdir()
    (path / "dump.lammpstrj").rename(path / "dumps" / "dump.lammpstrj")
    assert main(["analyse", str(path / "dumps" / "*.lammpstrj"), "--quiet", "--no-plots"]) == 0
    out = capsys.readouterr().out
    assert "eta = 0.018" in out and (path / "analysis" / "frames.csv").exists()


def test_several_run_directories_are_analysed_each_on_its_own(run_dir, tmp_path):
    path, n, sizes = run_dir
    other = tmp_path / "other"
    other.mkdir()
    write_dump(other / "dump.lammpstrj", [{"positions": chains(n, 2, np.random.default_rng(1)),
                                           "time": 0.0}])
    assert main(["analyse", str(path), str(other), "--eta", "0.02", "--quiet",
                 "--no-plots"]) == 0
    assert len(read_csv(path / "analysis" / "frames.csv")) == len(sizes)
    assert read_csv(other / "analysis" / "frames.csv")[0]["N_f"] == str(n // 2)


def test_particles_with_their_flocs_for_ovito_and_paraview(run_dir):
    """--particles dump: a LAMMPS dump with floc, floc_N_p, floc_D_f per atom (OVITO reads
    LAMMPS dumps); --particles xdmf: an XDMF temporal collection of Polyvertex grids (one
    per frame: the particles move, so meshio's fixed-mesh time series does not apply) whose
    every DataItem resolves into particles.h5 with the same values."""
    import xml.etree.ElementTree as ET
    path, n, sizes = run_dir
    out = path / "vis"
    assert main(["analyse", str(path), "--out", str(out), "--quiet", "--no-plots",
                 "--particles", "dump", "--particles", "xdmf"]) == 0
    from coupler.analysis import open_dumps
    u = open_dumps(str(out / "particles.lammpstrj"))
    assert u.trajectory.n_frames == len(sizes)
    last = u.trajectory[-1].data
    np.testing.assert_array_equal(np.unique(last["floc_N_p"]), [6])   # chains of 6 at the end
    np.testing.assert_allclose(last["floc_D_f"], last["floc_D_f"][0])
    grids = ET.parse(out / "particles.xmf").getroot().find("Domain/Grid").findall("Grid")
    assert len(grids) == len(sizes)
    g = grids[-1]
    assert float(g.find("Time").get("Value")) == pytest.approx(0.5 * (len(sizes) - 1))
    assert g.find("Topology").get("TopologyType") == "Polyvertex"
    with h5py.File(out / "particles.h5", "r") as h:
        def item(elem):
            fname, dataset = elem.text.strip().split(":")
            assert fname == "particles.h5"
            data = h[dataset][...]
            assert list(data.shape) == [int(v) for v in elem.get("Dimensions").split()]
            return data
        np.testing.assert_allclose(item(g.find("Geometry/DataItem")), u.trajectory[-1].data["positions"],
                                   atol=1e-9)
        attrs = {a.get("Name"): item(a.find("DataItem")) for a in g.findall("Attribute")}
    np.testing.assert_array_equal(attrs["floc_N_p"], last["floc_N_p"])
    np.testing.assert_array_equal(attrs["floc"], last["floc"])


def test_analyse_names_the_missing_radius_column(tmp_path, capsys):
    write_dump(tmp_path / "a.lammpstrj", [{"positions": np.full((3, 3), 0.5) + np.eye(3) * 0.1,
                                           "time": 0.0}], columns=("id", "type", "x", "y", "z"))
    rc = main(["analyse", str(tmp_path / "a.lammpstrj"), "--eta", "0.02", "--quiet",
               "--out", str(tmp_path / "o")])
    assert rc == 2
    err = capsys.readouterr().err
    assert "'radius'" in err and "id type x y z" in err


def test_analyse_refuses_bad_options(tmp_path, capsys):
    assert main(["analyse", str(tmp_path), "--eta", "0.02", "--hco", "-1"]) == 2
    assert "--hco" in capsys.readouterr().err
    assert main(["analyse", str(tmp_path / "none.lammpstrj"), "--eta", "0.02"]) == 2
    assert "no such dump file" in capsys.readouterr().err


def test_csv_writer_chunks_keep_every_row(tmp_path):
    from coupler.analysis.output import write_csv
    n = 250_001                                       # more than two 100,000-row chunks
    write_csv(str(tmp_path / "x.csv"), {"frame": np.arange(n) % 7, "D_f": np.linspace(0, 1, n)},
              ("frame", "D_f"))
    rows = read_csv(tmp_path / "x.csv")
    assert len(rows) == n and rows[-1] == {"frame": str((n - 1) % 7), "D_f": "1"}


def test_eta_from_the_fluid_series_of_a_run_still_going(run_dir, capsys):
    """Without fluid_stats.csv (written at the end of a coupled run) eta comes from
    fluid_stats.h5: the mean of its last stretch as long as the dumps span (its clock
    starts at the spin-up, 10 time units before the dumps' here)."""
    path, n, sizes = run_dir
    (path / "fluid_stats.csv").unlink()
    t = np.arange(0.0, 16.01, 0.5)                      # spin-up 0..10, dumps span 6 after it
    with h5py.File(path / "fluid_stats.h5", "w") as f:
        f["series/t"] = t
        f["series/eta"] = np.where(t < 10.0 - 1e-9, 0.05, 0.017)
    assert main(["analyse", str(path), "--out", str(path / "o"), "--quiet", "--no-plots"]) == 0
    stdout = capsys.readouterr().out
    assert "eta = 0.017 " in stdout and "fluid_stats.h5" in stdout
    with h5py.File(path / "fluid_stats.h5", "a") as f:     # a coupled run's file: its origin
        f.attrs["insert_time"] = 9.0
        f["series/eta"][...] = np.where(t < 9.0 - 1e-9, 0.05, 0.021)
    assert main(["analyse", str(path), "--out", str(path / "o"), "--quiet", "--no-plots"]) == 0
    assert "eta = 0.021 " in capsys.readouterr().out
