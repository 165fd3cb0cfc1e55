"""`coupler compare`: realisations combined into mean and spread, cases side by side."""
import csv

import h5py
import numpy as np
import pytest

from coupler.analysis.ensemble_stats import combine, equilibrium_table, realisations
from coupler.cli import main


def fake_analysis(folder, n_f, d_f, reached, n_f_eq=np.nan, t_eq=np.nan):
    """An analysis/ folder with frames.csv (times 0, 1, 2, ...) and the stage of analysis.h5."""
    folder.mkdir(parents=True)
    with open(folder / "frames.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "N_f", "D_f_mean", "n_f_lar_mean", "theta_big"])
        for t, (n, d) in enumerate(zip(n_f, d_f)):
            w.writerow([t, n, d, "nan" if t == 0 else 1.5, 0.0])
    with h5py.File(folder / "analysis.h5", "w") as h:
        g = h.create_group("stage")
        g.attrs.update({"reached": reached, "N_f_eq": n_f_eq, "t_eq": t_eq})
    return folder


def test_mean_and_spread_over_realisations(tmp_path):
    dirs = [fake_analysis(tmp_path / f"m{i}" / "analysis", [100, 90 - i, 80 - 2 * i],
                          [1.0, 1.1, 1.2 + 0.1 * i], reached=i < 2, n_f_eq=80.0 - 2 * i,
                          t_eq=2.0) for i in range(3)]
    c = combine(dirs)
    np.testing.assert_allclose(c["time"], [0, 1, 2])
    np.testing.assert_allclose(c["N_f_mean"], [100, 89, 78])
    np.testing.assert_allclose(c["N_f_std"], [0, 1, 2])            # sample std, ddof 1
    np.testing.assert_allclose(c["D_f_mean_std"][-1], 0.1)
    assert np.isnan(c["n_f_lar_mean_mean"][0]) and c["n_f_lar_mean_mean"][1] == 1.5
    row, = equilibrium_table({"case": dirs})
    assert (row["members"], row["reached"]) == (3, 2)              # the third: no plateau
    assert row["N_f_eq_mean"] == pytest.approx(79.0)
    assert row["N_f_eq_std"] == pytest.approx(np.sqrt(2.0))


def test_solo_runs_whose_frame_times_differ_by_a_fluid_step_are_combined(tmp_path):
    """Solo runs dump at the first fluid step past each dump time: frames 0.03 apart are the
    same frame; a frame with no partner within half the frame interval is left out."""
    a = fake_analysis(tmp_path / "a", [100, 90, 80, 70], [1.0, 1.1, 1.2, 1.3], reached=False)
    b = fake_analysis(tmp_path / "b", [100, 92, 82], [1.0, 1.1, 1.2], reached=False)
    with open(b / "frames.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    for row in rows[1:]:
        row[0] = str(float(row[0]) + 0.03)
    with open(b / "frames.csv", "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    c = combine([a, b])
    np.testing.assert_allclose(c["time"], [0, 1, 2])             # t = 3: b has none near
    np.testing.assert_allclose(c["N_f_mean"], [100, 91, 81])


def test_realisations_of_an_ensemble_are_its_members(tmp_path):
    for name in ("b", "a"):
        (tmp_path / "ens" / "members" / name).mkdir(parents=True)
    (tmp_path / "solo").mkdir()
    assert realisations(str(tmp_path / "ens")) == [str(tmp_path / "ens" / "members" / n)
                                                   for n in ("a", "b")]
    assert realisations(str(tmp_path / "solo")) == [str(tmp_path / "solo")]


def test_compare_command_writes_tables_and_figure(tmp_path, capsys):
    for case, shift in (("low", 0), ("high", 5)):
        for i in range(2):
            fake_analysis(tmp_path / case / "members" / f"s{i}" / "analysis",
                          [100, 90 - i - shift, 85 - i - shift], [1.0, 1.1, 1.2],
                          reached=True, n_f_eq=85.0 - i - shift, t_eq=2.0)
    out = tmp_path / "cmp"
    assert main(["compare", str(tmp_path / "low"), str(tmp_path / "high"), "--out", str(out),
                 "--label", "Co low", "--label", "Co high"]) == 0
    assert "Co high: 2 realisation(s)" in capsys.readouterr().out
    with open(out / "compare_equilibrium.csv", newline="") as fh:
        rows = {r["case"]: r for r in csv.DictReader(fh)}
    assert float(rows["Co low"]["N_f_eq_mean"]) == pytest.approx(84.5)
    assert float(rows["Co high"]["N_f_eq_mean"]) == pytest.approx(79.5)
    assert (out / "compare.png").stat().st_size > 10_000
    assert main(["compare", str(tmp_path / "low"), "--label", "a", "--label", "b"]) == 2
