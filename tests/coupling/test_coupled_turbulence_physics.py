"""Coupled runs in forced turbulence against physical limits: Stokes particles with
St << 1 lag the fluid by tau_p Du/Dt, and particles without cohesion do not flocculate."""
import csv
import glob
import os

import h5py
import numpy as np
import pytest
from mpi4py import MPI

from coupler.analysis.flocs import find_flocs
from coupler.analysis.stages import equilibrium_stage
from coupler.cli import main
from coupler.runs.coupled import run_case
from coupler.coupling.sampling import sample_velocity
from test_coupled_run import read_dumps, write_case

# a small forced flow (16^3, Re = 5000, G ~ 0.6 after the spin-up): cheap, yet turbulent
FLOW = {"Re": 5000.0, "D_s": 50000.0, "grid": 16, "seed": 3, "init": "random",
        "init_urms": 0.03}
D_P, RE = 0.008, 5000.0


def true_fluid_velocity(run_dir, spinup):
    """(times, frames, u) with u[i] the fluid velocity at the particles of dump frame i,
    sampled from the fluid snapshot of the same instant (trilinear, as the run samples at
    D_p < h), independently of what the coupler injected."""
    t, frames = read_dumps(run_dir)
    snaps = {}
    for path in glob.glob(os.path.join(run_dir, "snapshots", "snapshot_*.h5")):
        with h5py.File(path, "r") as f:
            # stored [k, j, i, component]; the sampler takes [component, i, j, k]
            snaps[round(float(f.attrs["time"]) - spinup, 6)] = f["velocity"][...].transpose(
                3, 2, 1, 0)
    keep = [i for i, ti in enumerate(t) if round(ti, 6) in snaps]    # snapshots from t = dt
    u = [sample_velocity(snaps[round(t[i], 6)], frames[i][:, 3:6], D_P, "trilinear")
         for i in keep]
    return t[keep], [frames[i] for i in keep], np.array(u)


def slip_fit(run_dir, spinup, t_from=1.0):
    """Least-squares coefficient k of the slip v - u(x_p, t) against -Du/Dt along the
    particle paths (central differences), and their correlation."""
    t, frames, u = true_fluid_velocity(run_dir, spinup)
    v = np.array(frames)[:, :, 6:9]
    dudt = (u[2:] - u[:-2]) / (t[2:] - t[:-2])[:, None, None]
    sel = t[1:-1] > t_from
    a, s = -dudt[sel].ravel(), (v - u)[1:-1][sel].ravel()
    return (a @ s) / (a @ a), np.corrcoef(a, s)[0, 1]


@pytest.mark.parametrize("interp", ["linear", "held"])
def test_small_stokes_number_particles_lag_by_tau_p_du_dt(tmp_path, interp):
    """Maxey & Riley to first order in St: v - u(x_p, t) = -tau_p Du/Dt + O(tau_p^2), u the
    fluid velocity at the particle (from the fluid snapshots, not from the coupler). The
    paper's particles (tau_p = 0.047, St = tau_p G ~ 0.03) in turbulence: the slip against
    the fluid acceleration along the path has slope tau_p, up to the first-order remainder
    tau_p / T_a (acceleration time T_a ~ 2/G = 3), 2-3%. With u_f held over the fluid step
    (dt = 0.05 ~ tau_p) the particle sees the flow half a step late and half a step behind
    its position: an error of the order of the slip itself, which leaves the slip correlated
    with tau_p Du/Dt by only 0.79 (slope 1.12). Measured with linear: slope 1.015,
    correlation 0.986."""
    tau, spinup = 2.65 * D_P**2 * RE / 18, 20.0
    case = write_case(tmp_path / f"track_{interp}.toml",
                      {"N": 300, "rho_s": 2.65, "Co": 0.0, "lubrication": "off"},
                      {"spinup": spinup, "duration": 6.0, "dump_every": 0.05,
                       "snapshot_every": 0.05, "checkpoint_every": 0.0,
                       "time_interpolation": interp, "progress_every": 1000}, FLOW)
    run_case(case, str(tmp_path / interp), MPI.COMM_WORLD, quiet=True)
    k, corr = slip_fit(str(tmp_path / interp), spinup)
    print(f"{interp}: slip / (-tau_p Du/Dt) = {k / tau:.4f}, correlation {corr:.4f}")
    if interp == "linear":
        assert 0.97 < k / tau < 1.05 and corr > 0.97
    else:
        assert corr < 0.9            # the cheap rung's error, shown rather than hidden


def aggregated_links(run_dir):
    """(times, N - N_f) from the dumps: the number of bonds of the floc forest, gap < h_co/2."""
    t, frames = read_dumps(run_dir)
    links = [f.shape[0] - find_flocs(f[:, 3:6], f[:, 2], np.ones(3)).n_flocs for f in frames]
    return t, np.array(links)


def test_cohesion_makes_flocs_and_its_absence_does_not(tmp_path):
    """5000 of the paper's particles in the same turbulence, with the paper's Co = 1.2e-7 and
    with Co = 0. The cohesive early stage aggregates at a constant rate below the
    Saffman & Turner (1956) collision rate of non-interacting particles,
    (8 pi/15)^(1/2) D^3 G n^2/2 per unit volume (J. Fluid Mech. 1, 16-30, eq. 5.7):
    lubrication lowers the capture efficiency (Brunk, Koch & Lion 1998), measured 0.57.
    Without cohesion, pairs closer than h_co/2 are only the particles meeting at that moment:
    a handful at any time (measured 0-13 of 5000, against 117 bonds of the cohesive run
    at t = 40)."""
    runs = {}
    for name, co in (("cohesive", 1.2e-7), ("control", 0.0)):
        case = write_case(tmp_path / f"{name}.toml", {"N": 5000, "rho_s": 2.65, "Co": co},
                          {"spinup": 20.0, "duration": 40.0, "dump_every": 2.0,
                           "checkpoint_every": 0.0, "progress_every": 1000}, FLOW)
        run_case(case, str(tmp_path / name), MPI.COMM_WORLD, quiet=True)
        runs[name] = aggregated_links(tmp_path / name)
    with open(tmp_path / "cohesive" / "fluid_stats.csv", newline="") as fh:
        g = np.mean([float(r["G"]) for r in csv.DictReader(fh)])
    t, cohesive = runs["cohesive"]
    _, control = runs["control"]
    rate = np.polyfit(t, cohesive, 1)[0]
    saffman_turner = np.sqrt(8 * np.pi / 15) * D_P**3 * g * 5000**2 / 2      # box volume 1
    print(f"cohesive: {rate:.3f} aggregations per T0 = {rate / saffman_turner:.3f} x "
          f"Saffman-Turner; control: N - N_f = {control.tolist()}")
    assert 0.3 < rate / saffman_turner < 1.0
    assert cohesive[-1] > 100
    assert control.max() < 20                          # a few meeting pairs, not flocs
    assert control[-1] < 0.15 * cohesive[-1]


@pytest.mark.long
def test_weak_cohesion_reaches_an_aggregation_breakage_equilibrium(tmp_path):
    """Paper section 4.2: N_f falls from N and levels off at N_f,eq where breakage balances
    aggregation. With a tenth of the paper's cohesion (Co = 1.2e-8) and twice its particle
    number in the 16^3 flow, the plateau comes early: measured N_f,eq = 17855 from
    t_eq = 168 (about 5 minutes on 2 cores). Checked: the plateau detector finds it, the
    late trend is under a tenth of the early one (measured -0.25 against -25.8 per T0), and
    the plateau is a dynamic balance, not a frozen state: flocs keep breaking there
    (measured 48 breakage events per T0, against a net aggregation of 16 per T0 at
    t = 30-60)."""
    case = write_case(tmp_path / "equilibrium.toml", {"N": 20000, "rho_s": 2.65, "Co": 1.2e-8},
                      {"spinup": 20.0, "duration": 240.0, "dump_every": 3.0,
                       "checkpoint_every": 0.0, "progress_every": 1000}, FLOW)
    run_case(case, str(tmp_path / "run"), MPI.COMM_WORLD, quiet=True)
    assert main(["analyse", str(tmp_path / "run"), "--no-plots", "--quiet"]) == 0
    with open(tmp_path / "run" / "analysis" / "frames.csv", newline="") as fh:
        frames = list(csv.DictReader(fh))
    t = np.array([float(r["time"]) for r in frames])
    n_f = np.array([float(r["N_f"]) for r in frames])
    eq = equilibrium_stage(t, n_f)
    early = np.polyfit(t[t <= 60], n_f[t <= 60], 1)[0]
    late = np.polyfit(t[t >= 160], n_f[t >= 160], 1)[0]
    print(f"N_f,eq = {eq['N_f_eq']:.0f}, t_eq = {eq['t_eq']:.0f}, drift {eq['drift']:.3g}; "
          f"slopes early {early:.2f}, late {late:.3f} per T0")
    assert eq["reached"] and 60 < eq["t_eq"] < 200
    assert early < 0 and abs(late) < 0.1 * abs(early)
    with open(tmp_path / "run" / "analysis" / "transitions.csv", newline="") as fh:
        tr = [r for r in csv.DictReader(fh) if float(r["t_start"]) >= 160]
    breakups = np.mean([float(r["theta_br"]) * float(r["N_f_start"]) /
                        (float(r["t_end"]) - float(r["t_start"])) for r in tr])
    aggregating = -np.polyfit(t[(t >= 30) & (t <= 60)], n_f[(t >= 30) & (t <= 60)], 1)[0]
    print(f"breakups per T0 in the plateau {breakups:.2f}; net aggregation per T0 at "
          f"t = 30..60: {aggregating:.2f}")
    assert breakups > 0.5 * aggregating
