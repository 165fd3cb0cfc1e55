"""Coupled runs in forced turbulence against physical limits: Stokes particles with
St << 1 lag the fluid by tau_p Du/Dt, and particles without cohesion do not flocculate."""
import csv

import numpy as np
import pytest
from mpi4py import MPI

from coupler.analysis.flocs import find_flocs
from coupler.coupling.run import run_case
from test_coupled_run import read_dumps, write_case

# a small forced flow (16^3, Re = 5000, G ~ 0.6 after the spin-up): cheap, yet turbulent
FLOW = {"Re": 5000.0, "D_s": 50000.0, "grid": 16, "seed": 3, "init": "random",
        "init_urms": 0.03}
D_P, RE = 0.008, 5000.0


def slip_fit(run_dir, tau, t_from=2.0):
    """Least-squares coefficient k of slip = v - u_f against -Du/Dt along the particle paths
    (central differences of the dumped u_f), and their correlation."""
    t, frames = read_dumps(run_dir)
    f = np.array(frames)
    v, uf = f[:, :, 6:9], f[:, :, 9:12]
    dudt = (uf[2:] - uf[:-2]) / (t[2:] - t[:-2])[:, None, None]
    sel = t[1:-1] > t_from
    a, s = -dudt[sel].ravel(), (v - uf)[1:-1][sel].ravel()
    return (a @ s) / (a @ a), np.corrcoef(a, s)[0, 1]


@pytest.mark.parametrize("interp,low,high", [("linear", 0.97, 1.05), ("held", 0.4, 0.7)])
def test_small_stokes_number_particles_lag_by_tau_p_du_dt(tmp_path, interp, low, high):
    """Maxey & Riley to first order in St: v - u_f = -tau_p Du/Dt + O(tau_p^2). The paper's
    particles (tau_p = 0.047, St = tau_p G ~ 0.03) in turbulence: the slip against the fluid
    acceleration along the path has slope tau_p. The first-order remainder is tau_p / T_a
    (acceleration time T_a ~ 2/G = 3), so within 2-3%; measured 1.016. With u_f held over
    the fluid step (dt = 0.05 ~ tau_p) the particle sees the flow half a step late and half a
    step behind its position: the slope comes out 0.57 (the cheap rung's error)."""
    tau = 2.65 * D_P**2 * RE / 18
    case = write_case(tmp_path / f"track_{interp}.toml",
                      {"N": 300, "rho_s": 2.65, "Co": 0.0, "lubrication": "off"},
                      {"spinup": 20.0, "duration": 10.0, "dump_every": 0.05,
                       "checkpoint_every": 0.0, "time_interpolation": interp,
                       "progress_every": 1000}, FLOW)
    run_case(case, str(tmp_path / interp), MPI.COMM_WORLD, quiet=True)
    k, corr = slip_fit(tmp_path / interp, tau)
    print(f"{interp}: slip / (-tau_p Du/Dt) = {k / tau:.4f}, correlation {corr:.4f}")
    assert corr > 0.95
    assert low < k / tau < high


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
    lubrication lowers the capture efficiency (Brunk, Koch & Lion 1998), measured 0.65.
    Without cohesion, pairs closer than h_co/2 are only the particles meeting at that moment:
    a steady handful (measured 7-12 of 5000) instead of a growing count."""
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
    half = t >= t[-1] / 2
    assert control.max() < 20                          # a few meeting pairs, not flocs
    assert abs(np.polyfit(t[half], control[half], 1)[0]) * t[-1] < 10    # and no growth
