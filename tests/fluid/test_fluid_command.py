"""`coupler turbulence`: outputs, resume after a kill, blow-up handling, bad input."""
import json
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from coupler.cli import main

CASE = """
[case]
name = "mini"
[fluid]
Re = 2000.0
D_s = 5.5e4
grid = 16
init = "random"
init_urms = 0.05
{extra}
[run]
t_end = 2.0
t_average_start = 1.0
stats_every = 5
checkpoint_every = 0.5
"""


def case_file(tmp_path, extra="", name="mini.toml"):
    p = tmp_path / name
    p.write_text(CASE.format(extra=extra))
    return str(p)


def run(args):
    return main(["turbulence", "--quiet"] + [str(a) for a in args])


def u_hat(path):
    with h5py.File(path, "r") as f:
        return f["u_hat"][...], f.attrs["time"]


def test_outputs_summary_and_pngs(tmp_path):
    out = tmp_path / "run"
    assert run([case_file(tmp_path), "--out", out, "--summary-json",
                tmp_path / "s.json"]) == 0
    s = json.loads((tmp_path / "s.json").read_text())
    assert (s["t_start"], s["t_end"], s["grid"]) == (1.0, 2.0, 16)
    with h5py.File(out / "stats.h5", "r") as f:
        series = {k: f["series/" + k][...] for k in ("t", "k", "epsilon", "power", "eta",
                                                       "u_rms", "Re_lambda", "G")}
    t = series["t"]
    window = (t >= 1.0) & (t <= 2.0)
    for key in ("eta", "u_rms", "Re_lambda", "G", "epsilon", "k"):
        # the summary is the time average of the stored series over the window
        y = series[key][window]
        expected = np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t[window])) / np.ptp(t[window])
        assert s[key] == pytest.approx(expected, rel=1e-12), key
        assert 0 < s[key + "_se"] < 0.5 * abs(s[key]), key
    # the stored series close the energy budget dk/dt = P - epsilon (trapezoid rule; the
    # budget itself is exact in the solver, test_fluid_solver.py); sampled every 5 steps the
    # quadrature leaves 1.6% of the injected energy, a mislabelled series ~100%
    gain = np.cumsum(0.5 * np.diff(t) * ((series["power"] - series["epsilon"])[1:]
                                          + (series["power"] - series["epsilon"])[:-1]))
    scale = np.abs(series["power"]).max() * np.ptp(t)
    assert np.abs(series["k"][1:] - series["k"][0] - gain).max() < 0.05 * scale
    # and the Kolmogorov scales follow from epsilon and nu = 1/Re (paper section 3)
    nu = 1.0 / 2000.0
    np.testing.assert_allclose(series["eta"], (nu**3 / series["epsilon"]) ** 0.25, rtol=1e-12)
    np.testing.assert_allclose(series["G"], np.sqrt(series["epsilon"] / nu), rtol=1e-12)
    for png in ("stats_timeseries.png", "spectra.png", "vorticity_slice.png"):
        assert (out / png).stat().st_size > 10_000
    with h5py.File(out / "stats.h5", "r") as f:
        t = f["series/t"][...]
        assert t[0] == 0.0 and t[-1] == pytest.approx(2.0) and np.all(np.diff(t) > 0)
        assert f["spectra/E11"].shape[1] == 9
    assert (out / "snapshot_0000.xmf").exists() and (out / "case.toml").exists()


def test_extended_and_killed_runs_equal_the_uninterrupted_one(tmp_path, child_env):
    """A run to t = 1 extended to 2 (--resume with the case's t_end) continues from the
    state before its landing step and equals the run straight to 2, bit for bit; so does a
    run killed after its first checkpoint and resumed."""
    path = case_file(tmp_path)
    ref, ext, killed = tmp_path / "ref", tmp_path / "ext", tmp_path / "killed"
    assert run([path, "--out", ref]) == 0
    assert run([path, "--out", ext, "--until", "1.0", "--average-from", "0.5"]) == 0
    assert run([path, "--out", ext, "--resume"]) == 0
    proc = subprocess.Popen([sys.executable, "-m", "coupler", "turbulence", path, "--out",
                             str(killed), "--quiet", "--until", "30"], env=child_env)
    deadline = time.time() + 120
    while not (killed / "checkpoint.json").exists() and time.time() < deadline:
        time.sleep(0.02)
    alive = proc.poll() is None
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert alive, "the run finished before it could be killed"
    assert run([path, "--out", killed, "--resume"]) == 0          # the case's t_end = 2
    a, ta = u_hat(ref / "checkpoint.h5")
    for other in (ext, killed):
        b, tb = u_hat(other / "checkpoint.h5")
        assert ta == tb and np.array_equal(a, b), other.name
        with h5py.File(ref / "stats.h5", "r") as f, h5py.File(other / "stats.h5", "r") as g:
            assert np.array_equal(f["series/t"][...], g["series/t"][...])
            assert np.array_equal(f["series/k"][...], g["series/k"][...])


def test_blow_up_names_cfl_and_keeps_last_checkpoint(tmp_path, capsys):
    """dt_fixed = 0.5 (CFL ~ 3 at first, growing): the field grows for 17 steps, with
    checkpoints every 0.5, and explodes at t = 8.5; the checkpoint of t = 8 stays."""
    out = tmp_path / "run"
    bad = tmp_path / "bad.toml"
    bad.write_text(CASE.format(extra="dt_fixed = 0.5"))
    capsys.readouterr()
    assert run([bad, "--out", out, "--until", "30.0"]) == 3
    err = capsys.readouterr().err
    assert "CFL" in err and "untouched" in err and "t = 8.5" in err
    a, t = u_hat(out / "checkpoint.h5")
    assert t == 8.0 and np.all(np.isfinite(a))


def test_the_run_directory_is_owned_by_one_run(tmp_path, capsys):
    path = case_file(tmp_path)
    out = tmp_path / "run"
    assert run([path, "--out", out, "--until", "0.5", "--average-from", "0.2"]) == 0
    capsys.readouterr()
    assert run([path, "--out", out]) == 2                       # a second fresh run
    assert "--resume" in capsys.readouterr().err
    other = case_file(tmp_path, extra="seed = 7", name="other.toml")
    assert run([other, "--out", out, "--resume"]) == 2          # other physics
    assert "[fluid] seed: 12345 -> 7" in capsys.readouterr().err
    assert run([other, "--out", out, "--overwrite", "--until", "0.5",
                "--average-from", "0.2"]) == 0
    assert json.loads((out / "run.json").read_text())["physics"]["fluid"]["seed"] == 7


def test_bad_case_exits_with_message(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text(CASE.format(extra="").replace("Re = 2000.0", "Re = -1.0"))
    assert run([p, "--out", tmp_path / "x"]) == 2
    assert "[fluid] Re = -1.0: must be > 0" in capsys.readouterr().err


def test_window_mean_statistics_survive_a_resume(tmp_path):
    path = case_file(tmp_path)
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    opts = ["--mean-window", "0.4", "--summary-json"]
    assert run([path, "--out", ref] + opts + [tmp_path / "ref.json"]) == 0
    # killed at t = 1.5, inside the second window [1.4, 1.8]; resumed
    assert run([path, "--out", cut, "--until", "1.5", "--mean-window", "0.4"]) == 0
    assert run([path, "--out", cut, "--resume"] + opts + [tmp_path / "cut.json"]) == 0
    a = json.loads((tmp_path / "ref.json").read_text())
    b = json.loads((tmp_path / "cut.json").read_text())
    assert a["mean_window_blocks"] == b["mean_window_blocks"] == 2   # [1, 1.4], [1.4, 1.8]
    for key in ("u_rms_fluct", "Re_lambda_fluct", "eta_fluct", "mean_field_k_fraction"):
        assert a[key] == b[key]
    assert 0 < a["mean_field_k_fraction"] < 1 and a["u_rms_fluct"] < a["u_rms"]
