"""Reading LAMMPS dumps through MDAnalysis: headers, columns, ordering, errors."""
import numpy as np
import pytest
from analysis_dumpwriter import write_dump

from coupler.analysis import FlocStatistics, open_dumps
from coupler.analysis.dump import DumpFormatError


def frames(n_frames=3, n=5, seed=0, time=True):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n_frames):
        fr = {"positions": rng.random((n, 3)), "step": 100 * k,
              "u_f": rng.normal(size=(n, 3))}
        if time:
            fr["time"] = 0.25 * k
        out.append(fr)
    return out


def test_time_header_extra_columns_and_id_order(tmp_path):
    fr = frames()
    cols = ("id", "type", "radius", "x", "y", "z", "vx", "vy", "vz", "d_ufx", "d_ufy", "d_ufz")
    path = write_dump(tmp_path / "a.lammpstrj", fr, columns=cols, shuffle_seed=1)
    u = open_dumps(str(path))
    assert u.trajectory.n_frames == 3 and u.atoms.n_atoms == 5
    np.testing.assert_array_equal(u.atoms.ids, np.arange(1, 6))
    np.testing.assert_allclose(u.atoms.radii, 0.004)
    assert u.trajectory.dt == pytest.approx(0.25)              # median frame interval
    for k, ts in enumerate(u.trajectory):
        assert ts.time == pytest.approx(0.25 * k)
        assert ts.data["step"] == 100 * k
        # float64 to within two ulps (dump_parse), not float32 as MDAnalysis' own reader
        np.testing.assert_allclose(ts.data["positions"], fr[k]["positions"], rtol=4.5e-16)
        np.testing.assert_allclose(ts.data["d_ufy"], fr[k]["u_f"][:, 1], rtol=4.5e-16)


def test_time_without_header_from_step_dt(tmp_path):
    path = write_dump(tmp_path / "a.dump", frames(time=False))
    u = open_dumps(str(path), step_dt=1e-3)
    assert [ts.time for ts in u.trajectory] == pytest.approx([0.0, 0.1, 0.2])
    with pytest.warns(UserWarning, match="ITEM: TIME"):
        open_dumps(str(path))


def test_several_files_in_time_order_and_repeated_step_skipped(tmp_path):
    fr = frames(4)
    write_dump(tmp_path / "b.lammpstrj", fr[2:])
    write_dump(tmp_path / "a.lammpstrj", fr[:3])          # frame 2 is in both (restart)
    u = open_dumps(str(tmp_path))                          # run directory
    assert u.trajectory.n_frames == 4
    np.testing.assert_allclose(u.trajectory.times, [0, 0.25, 0.5, 0.75])


def test_run_directory_with_one_file_per_frame(tmp_path):
    """The coupler's layout: dumps/dump.NNNNNNNNNN.lammpstrj, one frame per file."""
    (tmp_path / "dumps").mkdir()
    fr = frames(30)
    for k, f in enumerate(fr):
        write_dump(tmp_path / "dumps" / f"dump.{100 * k:010d}.lammpstrj", [f])
    u = open_dumps(str(tmp_path))
    assert u.trajectory.n_frames == 30
    for k, ts in enumerate(u.trajectory):
        np.testing.assert_allclose(ts.data["positions"], fr[k]["positions"], rtol=4.5e-16)
    np.testing.assert_allclose(u.trajectory[7].data["positions"], fr[7]["positions"],
                               rtol=4.5e-16)


def test_scaled_coordinates_and_box_origin(tmp_path):
    fr = frames(1)
    box = (-0.5, 1.5)                                     # edge 2, origin -0.5
    path = tmp_path / "s.lammpstrj"
    write_dump(path, [{**fr[0], "positions": fr[0]["positions"] * 2 - 0.5}], box=box)
    ts = open_dumps(str(path)).trajectory[0]
    np.testing.assert_allclose(ts.data["positions"], fr[0]["positions"] * 2, atol=1e-15)
    text = path.read_text().replace("ATOMS id type radius x y z", "ATOMS id type radius xs ys zs")
    scaled = tmp_path / "scaled.lammpstrj"
    scaled.write_text(text)
    ts = open_dumps(str(scaled)).trajectory[0]
    assert ts.dimensions[0] == 2.0


def test_missing_radius_is_a_clear_error(tmp_path):
    path = write_dump(tmp_path / "nor.lammpstrj", frames(), columns=("id", "type", "x", "y", "z"))
    u = open_dumps(str(path))
    with pytest.raises(DumpFormatError, match="'radius'.*floc detection"):
        FlocStatistics(u).run()


def test_diameter_column_stands_in_for_radius(tmp_path):
    path = write_dump(tmp_path / "d.lammpstrj", frames(1))
    path.write_text(path.read_text().replace("ATOMS id type radius", "ATOMS id type diameter"))
    ts = open_dumps(str(path)).trajectory[0]
    np.testing.assert_allclose(ts.data["radius"], 0.002)


def test_truncated_and_foreign_files_are_refused(tmp_path):
    path = write_dump(tmp_path / "t.lammpstrj", frames())
    text = path.read_text().splitlines(keepends=True)
    (tmp_path / "cut.lammpstrj").write_text("".join(text[:-2]))
    with pytest.raises(DumpFormatError, match="truncated"):
        u = open_dumps(str(tmp_path / "cut.lammpstrj"))
        for _ in u.trajectory:
            pass
    (tmp_path / "x.dump").write_text("hello\nworld\n")
    with pytest.raises(DumpFormatError, match="ITEM: TIMESTEP"):
        open_dumps(str(tmp_path / "x.dump"))
    (tmp_path / "empty_run").mkdir()
    with pytest.raises(FileNotFoundError, match="no dump files"):
        open_dumps(str(tmp_path / "empty_run"))


def test_frames_of_other_atoms_are_refused(tmp_path):
    """Dumps of two runs in one list, or a frame with a repeated id, would make floc
    transitions follow the wrong atoms: refused, naming the file."""
    for name, ids, message in (("mixed", [1, 2, 3, 4, 6], "other atom ids than the first frame"),
                               ("dup", [1, 2, 3, 3, 5], "atom id 3 appears twice")):
        fr = frames(2)
        fr[1]["ids"] = np.array(ids)
        write_dump(tmp_path / f"{name}.lammpstrj", fr)
        with pytest.raises(DumpFormatError, match=message):
            for _ in open_dumps(str(tmp_path / f"{name}.lammpstrj")).trajectory:
                pass
    write_dump(tmp_path / "none.lammpstrj", [{"positions": np.zeros((0, 3)), "time": 0.0}])
    with pytest.raises(DumpFormatError, match="hold no atoms"):
        open_dumps(str(tmp_path / "none.lammpstrj"))


def test_reads_a_dump_written_by_lammps(tmp_path):
    """The layout LAMMPS itself writes with dump_modify time yes (ITEM: TIME first)."""
    from mpi4py import MPI  # noqa: F401  (before lammps, project convention)
    import lammps
    path = tmp_path / "lmp.lammpstrj"
    lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none"])
    lmp.commands_string(f"""
        units lj
        atom_style sphere
        region b block 0 1 0 1 0 1
        create_box 1 b
        create_atoms 1 random 20 7 NULL
        set type 1 diameter 0.008
        fix p all property/atom d_ufx d_ufy d_ufz
        velocity all create 1.0 4
        fix 1 all nve/sphere
        timestep 0.001
        dump d all custom 10 {path} id type radius x y z vx vy vz d_ufx d_ufy d_ufz
        dump_modify d time yes format float %.15g
        run 30
    """)
    x_last = np.array(lmp.numpy.extract_atom("x")[:20], dtype=float)
    ids = np.array(lmp.numpy.extract_atom("id")[:20])
    lmp.close()
    u = open_dumps(str(path))
    assert u.trajectory.n_frames == 4
    np.testing.assert_allclose(u.trajectory.times, [0, 0.01, 0.02, 0.03], atol=1e-12)
    ts = u.trajectory[-1]
    np.testing.assert_allclose(ts.data["positions"], np.mod(x_last[np.argsort(ids)], 1.0),
                               atol=1e-12)
    np.testing.assert_allclose(ts.data["radius"], 0.004)


@pytest.mark.parametrize("fmt", ["%g", "%.8g", "%.15g", "%.17g", "%.6e", "%d"])
def test_compiled_number_parser_matches_python_float(fmt):
    from coupler.analysis.dump_parse import parse_numbers
    rng = np.random.default_rng(4)
    vals = np.concatenate([rng.random(2000), rng.normal(size=2000) * 1e-7,
                           rng.normal(size=200) * 1e30, [0.0, -0.0, 1.0, 123456789.0]])
    if fmt == "%d":
        vals = np.round(vals * 1e6)
    text = "\n".join(fmt % v for v in vals).encode()
    ref = np.array([float(t) for t in text.split()])
    got = parse_numbers(text, ref.size)
    np.testing.assert_allclose(got, ref, rtol=4.5e-16, atol=0)      # within two ulps


def test_compiled_number_parser_specials_and_errors():
    from coupler.analysis.dump_parse import parse_numbers
    got = parse_numbers(b" 1\t-2.5E-3\r\nnan -inf +4 ", 5)
    assert got[0] == 1 and got[1] == -2.5e-3 and np.isnan(got[2]) and got[3] == -np.inf
    for bad, msg in ((b"1 2 x", "unreadable"), (b"1 2.3.4", "unreadable"),
                     (b"1 e5 3", "unreadable"), (b"1 2", "2 values"), (b"1 2 3 4", "more")):
        with pytest.raises(ValueError, match=msg):
            parse_numbers(bad, 3)


def test_analyses_also_run_on_mdanalysis_own_lammpsdump_reader(tmp_path):
    """Dumps without ITEM: TIME can go through MDAnalysis' LAMMPSDUMP reader too (float32
    positions, radius via additional_columns)."""
    import warnings

    import MDAnalysis as mda
    d = 0.008
    x = np.array([[0.5, 0.5, 0.5], [0.5 + d, 0.5, 0.5], [0.2, 0.2, 0.2]])
    path = write_dump(tmp_path / "m.lammpstrj", [{"positions": x, "step": 0},
                                                 {"positions": x, "step": 10}])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")            # guessed masses, no dt: not ours
        u = mda.Universe(str(path), topology_format="LAMMPSDUMP", format="LAMMPSDUMP",
                         additional_columns=["radius"])
        fr = FlocStatistics(u).run().results.frames
    assert fr["N_f"].tolist() == [2, 2]
    np.testing.assert_allclose(fr["D_f_max"], 2 * d, rtol=1e-5)      # float32 positions


def test_mdanalysis_opens_the_dumps_by_format_and_extension(tmp_path):
    """``import coupler.analysis`` registers the reader and topology parser: a dump opens
    with ``mda.Universe``, with ids, types, radii and masses from the columns."""
    import MDAnalysis as mda
    fr = frames(3)
    for k, f in enumerate(fr):
        f["time"], f["mass"] = 0.1 * k + 1e-15 * k, 0.25     # times with round-off
    cols = ("id", "type", "radius", "x", "y", "z", "mass")
    path = write_dump(tmp_path / "a.lammpstrj", fr, columns=cols)
    for u in (mda.Universe(str(path)), mda.Universe(str(path), format="FLOCDUMP"),
              mda.Universe(str(tmp_path), format="FLOCDUMP")):
        assert u.atoms.n_atoms == 5 and u.trajectory.n_frames == 3
        np.testing.assert_array_equal(u.atoms.ids, np.arange(1, 6))
        np.testing.assert_allclose(u.atoms.radii, 0.004)
        np.testing.assert_allclose(u.atoms.masses, 0.25)
        assert u.trajectory.dt == 0.1                          # exact, not 0.1000000000000001
        u.atoms.center_of_mass()


def test_analyses_take_an_atom_group(tmp_path):
    """FlocStatistics of an AtomGroup sees only those atoms: two touching pairs, one of
    them outside the group."""
    x = np.array([[0.1, 0.1, 0.1], [0.108, 0.1, 0.1], [0.5, 0.5, 0.5], [0.508, 0.5, 0.5],
                  [0.8, 0.8, 0.8]])
    write_dump(tmp_path / "g.lammpstrj", [{"positions": x, "time": 0.0}])
    u = open_dumps(str(tmp_path / "g.lammpstrj"))
    whole = FlocStatistics(u).run().results
    part = FlocStatistics(u.select_atoms("id 1:3")).run().results
    assert whole.frames["N_f"][0] == 3 and part.frames["N_f"][0] == 2
    assert part.labels.shape == (1, 3)
    with pytest.raises(ValueError, match="empty"):
        FlocStatistics(u.select_atoms("id 9"))
