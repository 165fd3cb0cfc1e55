"""Coupled runs: drag against analytic solutions, 1 vs 2 ranks, resume after a
kill, refusal of bad cases."""
import glob
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from mpi4py import MPI

from coupler.config import CaseError
from coupler.coupling.frozen_flows import CellularFlow
from coupler.coupling.preflight import PreflightError
from coupler.runs.coupled import run_case


def write_case(path, particles, coupling, fluid=None):
    lines = ["[case]", f'name = "{os.path.basename(path)[:-5]}"', "[particles]"]
    lines += [f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"' for k, v in particles.items()]
    lines += ["[coupling]"]
    lines += [f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"' for k, v in coupling.items()]
    if fluid:
        lines += ["[fluid]"] + [f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"'
                                for k, v in fluid.items()]
    with open(path, "w") as fh:
        fh.write("\n".join(l.replace("True", "true").replace("False", "false") for l in lines) + "\n")
    return str(path)


def read_dumps(run_dir):
    """(times, frames) with frames[i] an (N, 12) array sorted by id."""
    times, frames = [], []
    for f in sorted(glob.glob(os.path.join(run_dir, "dumps", "dump.*.lammpstrj"))):
        with open(f) as fh:
            lines = fh.read().splitlines()
        times.append(float(lines[lines.index("ITEM: TIME") + 1]))
        n = int(lines[lines.index("ITEM: NUMBER OF ATOMS") + 1])
        start = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
        frames.append(np.loadtxt(lines[start:start + n]))
    return np.array(times), frames


def test_stokes_relaxation_in_uniform_flow(tmp_path):
    """Particles released at rest in u_f = U: u_p = U (1 - exp(-t/tau_p)) to 1e-3 (the drag
    is integrated exactly over each substep; Flo9 numbers tau_p/dt_p ~ 16)."""
    U, re, rho, d = 0.05, 5000.0, 2.65, 0.008
    case = write_case(tmp_path / "stokes.toml", {"N": 30, "rho_s": rho, "Co": 0.0},
                      {"flow": "uniform", "flow_amplitude": U, "flow_dt": 0.045, "flow_Re": re,
                       "flow_grid": 16, "duration": 0.45, "dump_every": 0.045,
                       "checkpoint_every": 0.0})
    run_case(case, str(tmp_path / "out"), MPI.COMM_WORLD, quiet=True)
    tau = rho * d**2 * re / 18
    times, frames = read_dumps(tmp_path / "out")
    assert len(times) == 11
    for t, fr in zip(times[1:], frames[1:]):
        expected = U * (1 - np.exp(-t / tau))
        np.testing.assert_allclose(fr[:, 6], expected, rtol=1e-3)
        np.testing.assert_allclose(fr[:, 9], U)            # sampled fluid velocity dumped
        assert np.abs(fr[:, 7:9]).max() == 0.0


def test_tracers_follow_cellular_streamlines(tmp_path):
    """St -> 0 (tau_p = 4e-4 against a cell time of 10): particles keep the streamfunction
    of the frozen cellular flow, to 2% of its amplitude over half a cell turnover."""
    U = 0.05
    case = write_case(tmp_path / "tracers.toml",
                      {"N": 40, "rho_s": 1.0, "Co": 0.0, "lubrication": "off"},
                      {"flow": "cellular", "flow_amplitude": U, "flow_dt": 0.01, "flow_Re": 100.0,
                       "flow_grid": 64, "duration": 5.0, "dump_every": 1.0,
                       "checkpoint_every": 0.0, "progress_every": 1000})
    run_case(case, str(tmp_path / "out"), MPI.COMM_WORLD, quiet=True)
    times, frames = read_dumps(tmp_path / "out")
    flow = CellularFlow(A=U)
    psi0 = flow.streamfunction(frames[0][:, 3:6])
    amp = U / (2 * np.pi)
    for fr in frames[1:]:
        assert np.abs(flow.streamfunction(fr[:, 3:6]) - psi0).max() < 0.02 * amp
    moved = np.linalg.norm(frames[-1][:, 3:5] - frames[0][:, 3:5], axis=1)
    assert np.median(moved) > 0.05           # they really travelled along the cells


TURB = {"Re": 5000.0, "D_s": 50000.0, "grid": 16, "seed": 3, "init": "random", "init_urms": 0.03}


def turbulent_case(tmp_path, name, duration=1.0, checkpoint_every=0.0, n=200):
    return write_case(tmp_path / f"{name}.toml", {"N": n, "rho_s": 2.65, "Co": 1.2e-6},
                      {"duration": duration, "dump_every": duration, "spinup": 0.0,
                       "checkpoint_every": checkpoint_every, "progress_every": 10}, TURB)


@pytest.mark.mpi
def test_one_vs_two_ranks(tmp_path, mpirun, child_env):
    case = turbulent_case(tmp_path, "ranks")
    outs = {}
    for np_ in (1, 2):
        out = tmp_path / f"out{np_}"
        cmd = [sys.executable, "-m", "coupler", "run", case, "--out", str(out), "--quiet"]
        if np_ > 1:
            cmd = [mpirun, "-np", str(np_)] + cmd
        subprocess.run(cmd, check=True, env=child_env, timeout=600, cwd=tmp_path)
        outs[np_] = read_dumps(out)
    (t1, f1), (t2, f2) = outs[1], outs[2]
    np.testing.assert_allclose(t1, t2, rtol=1e-12)
    diff = np.abs(f1[-1][:, 3:9] - f2[-1][:, 3:9]).max()
    print(f"1 vs 2 ranks after t = {t1[-1]:.3f}: max |dx|, |dv| = {diff:.2e}")
    assert diff < 1e-9
    assert np.abs(f1[-1][:, 6:9]).max() > 1e-3           # the fluid moved the particles
    for np_ in (1, 2):                                  # run directory contents
        out = tmp_path / f"out{np_}"
        for name in ("case.toml", "coupler.log", "log.lammps", "fluid_stats.h5",
                     "fluid_stats.csv", "summary.json", "snapshots/snapshots.xmf",
                     "checkpoints/latest"):
            assert (out / name).exists(), name


def test_resume_after_kill_equals_uninterrupted(tmp_path, child_env):
    case = turbulent_case(tmp_path, "resume", duration=6.0, checkpoint_every=1.0, n=2000)
    ref = tmp_path / "ref"
    subprocess.run([sys.executable, "-m", "coupler", "run", case, "--out", str(ref), "--quiet"],
                   check=True, env=child_env, timeout=600, cwd=tmp_path)
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "coupler", "run", case, "--out", str(out),
                             "--quiet"], env=child_env, cwd=tmp_path)
    latest = out / "checkpoints" / "latest"
    deadline = time.time() + 300
    while not latest.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    killed = proc.poll() is None
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert killed, "the run finished before it could be killed; make it longer"
    subprocess.run([sys.executable, "-m", "coupler", "run", case, "--out", str(out), "--quiet",
                    "--resume"], check=True, env=child_env, timeout=600, cwd=tmp_path)
    (ta, fa), (tb, fb) = read_dumps(ref), read_dumps(out)
    assert ta[-1] == pytest.approx(6.0) and tb[-1] == pytest.approx(6.0)
    diff = np.abs(fa[-1][:, 3:9] - fb[-1][:, 3:9]).max()
    print(f"resumed vs uninterrupted at t = 6: {diff:.2e}")
    assert diff < 1e-9


def test_bad_cases_are_refused(tmp_path):
    bad_key = write_case(tmp_path / "k.toml", {"N": 10, "rho_s": 2.65, "Co": 0.0, "diameter": 1},
                         {"flow": "uniform", "duration": 1.0})
    with pytest.raises(CaseError, match=r"\[particles\] diameter"):
        run_case(bad_key, str(tmp_path / "o1"), MPI.COMM_WORLD, quiet=True)
    negative = write_case(tmp_path / "n.toml", {"N": 10, "rho_s": 2.65, "Co": 0.0, "D_p": -0.008},
                          {"flow": "uniform", "duration": 1.0})
    with pytest.raises(CaseError, match=r"D_p"):
        run_case(negative, str(tmp_path / "o2"), MPI.COMM_WORLD, quiet=True)
    volume = write_case(tmp_path / "v.toml", {"N": 10, "rho_s": 2.65, "Co": 0.0},
                        {"flow": "uniform", "duration": 1.0, "sampling": "volume", "flow_grid": 32})
    with pytest.raises(PreflightError, match=r"D_p/h = 0.256"):
        run_case(volume, str(tmp_path / "o3"), MPI.COMM_WORLD, quiet=True)
    explicit = write_case(tmp_path / "e.toml", {"N": 10, "rho_s": 2.65, "Co": 0.0,
                                                "lubrication": "explicit"},
                          {"flow": "uniform", "duration": 1.0, "flow_dt": 0.045})
    with pytest.raises(PreflightError, match=r"gamma_lub dt_p/m_eff = 10.6"):
        run_case(explicit, str(tmp_path / "o4"), MPI.COMM_WORLD, quiet=True)
    contact = write_case(tmp_path / "c.toml", {"N": 10, "rho_s": 2.65, "Co": 0.0},
                         {"flow": "uniform", "duration": 1.0, "T_c": 0.01, "flow_dt": 0.045})
    with pytest.raises(PreflightError, match=r"T_c/dt_p = 3.33"):
        run_case(contact, str(tmp_path / "o5"), MPI.COMM_WORLD, quiet=True)


def test_linear_time_interpolation_and_explicit_drag_rungs(tmp_path):
    """Ladder rungs run: in a uniform (time-independent) flow, linear interpolation of u_f
    over the fluid step equals holding it, and explicit drag at tau_p/dt_p ~ 16 stays within
    the first-order error dt_p/(2 tau_p) of the exact relaxation."""
    U, re, rho, d = 0.05, 5000.0, 2.65, 0.008
    base = {"flow": "uniform", "flow_amplitude": U, "flow_dt": 0.045, "flow_Re": re,
            "flow_grid": 16, "duration": 0.27, "dump_every": 0.27, "checkpoint_every": 0.0}
    out = {}
    for name, extra in (("held", {"time_interpolation": "held"}), ("linear", {}),
                        ("explicit", {"drag": "explicit"})):
        case = write_case(tmp_path / f"{name}.toml", {"N": 10, "rho_s": rho, "Co": 0.0},
                          {**base, **extra})
        run_case(case, str(tmp_path / name), MPI.COMM_WORLD, quiet=True)
        out[name] = read_dumps(tmp_path / name)[1][-1]
    np.testing.assert_allclose(out["linear"][:, 3:9], out["held"][:, 3:9], rtol=0, atol=1e-12)
    tau = rho * d**2 * re / 18
    exact = U * (1 - np.exp(-0.27 / tau))
    err = np.abs(out["explicit"][:, 6] - exact).max() / U
    # forward Euler: (1 - h)^n against exp(-n h), h = dt_p/tau: error ~ exp(-t/tau) (t/tau) h/2
    h = 0.003 / tau
    bound = np.exp(-0.27 / tau) * (0.27 / tau) * h / 2
    assert 0.3 * bound < err < 2 * bound


def test_stokes_particles_in_an_oscillating_uniform_flow(tmp_path):
    """u_f = U cos(omega t): a Stokes particle follows v(t) = U [cos(omega t) + omega tau
    sin(omega t)] / (1 + (omega tau)^2) plus the transient of its initial slip, decaying as
    exp(-t/tau). Linear time interpolation of u_f over the fluid step (omega dt = 0.31 here,
    the substeps at their midpoints) is second order: its error is the chord's, at most
    U (omega dt)^2 / 8 = 1.2% of U. Holding the end-of-step value shifts the forcing by half
    a step, a first-order error of about U omega dt / 2 (16%)."""
    U, re, rho, d, period, dt = 0.05, 5000.0, 2.65, 0.008, 1.0, 0.05
    tau, omega = rho * d**2 * re / 18, 2 * np.pi / period
    base = {"flow": "uniform", "flow_amplitude": U, "flow_dt": dt, "flow_Re": re,
            "flow_grid": 16, "flow_period": period, "duration": 2.0, "dump_every": 0.1,
            "checkpoint_every": 0.0}
    err = {}
    for interp in ("held", "linear"):
        case = write_case(tmp_path / f"{interp}.toml", {"N": 10, "rho_s": rho, "Co": 0.0},
                          {**base, "time_interpolation": interp})
        run_case(case, str(tmp_path / interp), MPI.COMM_WORLD, quiet=True)
        times, frames = read_dumps(tmp_path / interp)
        steady = U * (np.cos(omega * times) + omega * tau * np.sin(omega * times)) / (1 + (omega * tau) ** 2)
        v0 = frames[0][:, 6].mean()
        expected = steady + (v0 - steady[0]) * np.exp(-(times - times[0]) / tau)
        measured = np.array([fr[:, 6].mean() for fr in frames])
        spread = max(np.ptp(fr[:, 6]) for fr in frames)
        assert spread < 1e-12 * U                     # a uniform flow: every particle alike
        err[interp] = np.abs(measured - expected)[1:].max() / U
    print(f"largest error / U over t = 0.1 .. 2: held {err['held']:.4f}, linear {err['linear']:.4f}")
    assert err["linear"] < 1.2 * (omega * dt) ** 2 / 8
    assert err["held"] > 5 * err["linear"]
    assert 0.3 < err["held"] / (omega * dt / 2) < 1.5
