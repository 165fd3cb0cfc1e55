"""Planning a coupled run without running it (`coupler plan`): the fluid step and
Kolmogorov scale it will see, its stability numbers, its cost on this machine, and the
cheapest rung of the fidelity ladder that meets an error tolerance.

* Fluid estimate: from a ``[coupling] fluid_checkpoint`` (exact), else from the paper's
  table 2 when (Re, D_s) is one of its rows, else from the Eswaran & Pope (1988) dissipation
  estimate with ``k = 1.6 (epsilon / k_0)^(2/3)`` (calibrated on Tur5 and Tur8, +-20%). The
  fluid step is ``dt = min(dt_max, CFL h / (7 u_rms))``: the solver's CFL speed is the grid
  maximum of |u|+|v|+|w|, which the runs measure at about 7 times the table's u_rms.
* Cost: a short calibration on this machine -- a few fluid steps on the case's grid, 50
  LAMMPS steps of the N particles, dilute and in flocs, one sampling call -- combined as
  ``cost per unit time = (t_fluid + t_sampling + n_sub t_lammps) / dt``: the dilute start
  and the flocculated bound of a run's cost.
* Ladder: the errors of each rung against the most faithful one, measured by
  ``benchmarks/fidelity.py`` and shipped as ``coupler/scenes/fidelity_ladder.csv``.
"""
from __future__ import annotations

import csv
import math
import os
import time

import numpy as np

from . import preflight

LADDER_CSV = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                          "scenes", "fidelity_ladder.csv")
K_FROM_EPSILON = 1.6        # k = C (epsilon/k_0)^(2/3); C = 1.37 (Tur5) .. 2.0 (Tur8)
# max(|u|+|v|+|w|) over the grid, the speed in the solver's CFL number, per u_rms of the
# fluid estimate: 6.8-7.6 in the Flo6-8 runs at 48^3 (their fluid_stats.csv, mean of
# CFL h / dt against table 2's u_rms) and at most 7.5 for Flo9 at 64^3. A Gaussian field
# gives about sqrt(3) sqrt(2 ln(8 N_independent)), 7-8 for 10^3-10^4 independent points.
CFL_SPEED_PER_U_RMS = 7.0
# The flocculated particles of the cost calibration: flocs of 8, about the mean N_p at
# equilibrium of Flo8 (10,000 / 1,428 flocs = 7.0) and Flo9 (9.2), bonded at the roughness
# zeta_min, where cohesion holds touching spheres and the lubrication resistance is largest.
# The implicit solve's iterations, not the floc size, set the cost: flocs of 32-300 took
# the same time per step within the noise; bonds at 0.01 D_p instead took half of it.
FLOC_CALIBRATION_SIZE = 8


def fluid_estimate(case, comm=None) -> dict:
    """u_rms, eta, epsilon and the fluid step dt expected at particle insertion.

    Returns a dict with ``u_rms, eta, epsilon, dt, source`` (a sentence)."""
    c = case["coupling"]
    if c["flow"] != "turbulence":
        return {"u_rms": c["flow_amplitude"], "eta": None, "epsilon": None,
                "dt": c["flow_dt"], "re": c["flow_Re"], "grid": c["flow_grid"],
                "source": f"frozen {c['flow']} flow, fixed step"}
    fl = case["fluid"]
    re, d_s, n = fl["Re"], fl["D_s"], fl["grid"]
    h = 1.0 / n
    if c["fluid_checkpoint"]:
        from mpi4py import MPI

        from ..fluid import TurbulenceSolver, statistics
        solver = TurbulenceSolver.from_case(case, comm=comm or MPI.COMM_WORLD,
                                            effort="FFTW_ESTIMATE")
        solver.load_checkpoint(c["fluid_checkpoint"])
        st = statistics(solver)
        u_rms, eta, eps = st["u_rms"], st["eta"], st["epsilon"]
        source = f"fluid checkpoint {c['fluid_checkpoint']}"
    else:
        from ..models.paper_cases import TURBULENCE
        row = next((v for v in TURBULENCE.values()
                    if math.isclose(v[0], re, rel_tol=1e-9) and math.isclose(v[1], d_s, rel_tol=1e-9)),
                   None)
        if row is not None:
            eta, u_rms = row[3], row[4]
            eps = 1.0 / (re**3 * eta**4)            # eta = (nu^3/epsilon)^(1/4)
            source = "paper table tab:single-phase turbulence simulations"
        else:
            from ..fluid.forcing import eswaran_pope_epsilon, forced_modes
            sigma2 = d_s / (fl["T_L"] * re**3)
            eps = eswaran_pope_epsilon(sigma2, fl["T_L"], 2 * len(forced_modes(fl["k_f"])))
            u_rms = math.sqrt(2.0 / 3.0 * K_FROM_EPSILON * (eps / (2 * math.pi)) ** (2.0 / 3.0))
            eta = (1.0 / (re**3 * eps)) ** 0.25
            source = "Eswaran-Pope estimate (+-20%); run `coupler turbulence` for exact numbers"
    dt = (min(fl["dt_max"], fl["cfl"] * h / (CFL_SPEED_PER_U_RMS * u_rms))
          if fl["dt_fixed"] is None else fl["dt_fixed"])
    return {"u_rms": u_rms, "eta": eta, "epsilon": eps, "dt": dt, "re": re, "grid": n,
            "source": source}


def calibrate_costs(case, grids, mu: float, dt_p: float, v_rel: float, comm=None) -> dict:
    """Measured seconds per fluid step on each grid (``fluid``), per sampling call (volume
    and trilinear, ``sampling``) and per LAMMPS step of the case's N particles, on this
    machine: ``lammps_step`` for the dilute particles of the start, ``lammps_step_flocs``
    for the same particles in random flocs of :data:`FLOC_CALIBRATION_SIZE` bonded at the
    roughness ``zmin`` (``lubricated_pairs_flocs`` pairs in the implicit lubrication
    solve), each particle moving relative to its floc at a random velocity of rms ``v_rel``
    per component (L0/T0; the shear across a particle, G D_p). Both at fluid viscosity
    ``mu`` (1/Re) and particle step ``dt_p`` (T0)."""
    from mpi4py import MPI

    from ..fluid import TurbulenceSolver
    from ..particles.floc_system import FlocPairStyle, build_spheres, resistance_diagnostics
    from ..particles.lammps_instance import new_lammps
    from ..particles.placement import floc_positions, place_particles
    from .sampling import SlabSampler

    comm = comm or MPI.COMM_WORLD
    fl, p = case.get("fluid"), case["particles"]
    out = {"fluid": {}, "sampling": {}}
    for n in grids:
        if fl is None:
            out["fluid"][n] = 0.0
            continue
        solver = TurbulenceSolver(n, fl["Re"], fl["D_s"], comm=comm, seed=fl["seed"],
                                  init="random", init_urms=0.02, effort="FFTW_ESTIMATE")
        solver.step()                        # first step: JIT compilation, plan warm-up
        t0 = time.perf_counter()
        for _ in range(3):
            solver.step()
        out["fluid"][n] = (time.perf_counter() - t0) / 3
        u = np.array(solver.velocity())
        x = np.random.default_rng(0).random((p["N"], 3))
        for method in ("volume", "trilinear"):
            if method == "volume" and p["D_p"] * n < 1.0:
                continue
            s = SlabSampler(n, comm=comm, method=method)
            s.prepare(x, p["D_p"])           # first call: JIT compilation
            s.sample(u)
            t0 = time.perf_counter()
            s.prepare(x, p["D_p"])
            s.sample(u)
            out["sampling"][(n, method)] = time.perf_counter() - t0
    n = p["N"]
    dilute = place_particles(np.full(n, p["D_p"]), min_gap=p["hco"] * p["D_p"], seed=0)
    flocs = floc_positions(n, p["D_p"], FLOC_CALIBRATION_SIZE, p["zmin"] * p["D_p"], seed=0)
    rng = np.random.default_rng(1)
    # dilute: 0.02 (about u_rms) per component; in flocs: one such velocity per floc and
    # the shear's v_rel per particle
    v_floc = (np.repeat(0.02 * rng.standard_normal((-(-n // FLOC_CALIBRATION_SIZE), 3)),
                        FLOC_CALIBRATION_SIZE, axis=0)[:n]
              + v_rel * rng.standard_normal((n, 3)))
    pair = FlocPairStyle(mu=mu, tc=0.5, co=p["Co"])
    for key, pos, v in (("lammps_step", dilute, 0.02 * rng.standard_normal((n, 3))),
                        ("lammps_step_flocs", flocs, v_floc)):
        lmp = new_lammps(comm=comm)
        build_spheres(lmp, pos, p["D_p"], p["rho_s"], pair, dt_p, v=v,
                      skin=0.5 * p["D_p"], processors=f"{comm.size} 1 1")
        lmp.command("run 10")
        t0 = time.perf_counter()
        lmp.command("run 50 pre no post no")
        out[key] = (time.perf_counter() - t0) / 50
        if key == "lammps_step_flocs":
            out["lubricated_pairs_flocs"] = int(resistance_diagnostics(lmp)["lubricated_pairs"])
        lmp.close()
    return out


def calibrate_case(case, est: dict, grids, dt_p: float, comm=None) -> dict:
    """:func:`calibrate_costs` in the case's own flow: viscosity 1/Re and the relative
    velocity G D_p of the shear across a particle, from ``est`` (:func:`fluid_estimate`);
    particle step ``dt_p`` (T0)."""
    g = preflight.shear_rate(est["re"], est["eta"])
    return calibrate_costs(case, grids, mu=1.0 / est["re"], dt_p=dt_p,
                           v_rel=g * case["particles"]["D_p"], comm=comm)


def cost_per_time(costs: dict, grid: int, method: str, n_sub: int, dt: float,
                  members: int = 1, particles: str = "lammps_step") -> float:
    """Wall seconds per unit simulated time of a configuration: the fluid step once, and
    per member (an ensemble's ``members``) one sampling (held or linear u_f alike: the
    linear start value is carried by the atoms) and ``n_sub`` LAMMPS steps, of the dilute
    particles (``particles = "lammps_step"``) or in flocs (``"lammps_step_flocs"``)."""
    sampling = costs["sampling"].get((grid, method), costs["sampling"].get((grid, "trilinear"), 0.0))
    per_step = costs["fluid"][grid] + members * (sampling + n_sub * costs[particles])
    return per_step / dt


#: Bytes per atom of a dump frame (13 columns at 10 significant digits; the Flo9 run of
#: docs/flo9_equilibrium.md: 140 with 12; a Flo9 run at 48^3 to t = 4000: 156) and of a LAMMPS
#: restart (positions, velocities, the contact history and resistance values; measured on
#: Flo9 flocs: 305-350 bytes), for :func:`disk_estimate`.
DUMP_BYTES_PER_ATOM = 160
RESTART_BYTES_PER_ATOM = 400


def disk_estimate(case) -> dict:
    """Bytes a coupled run of ``case`` writes: ``dumps`` (and ``frames``), ``snapshots``,
    ``checkpoints`` (the two kept) and ``total``; an ensemble's members each write as
    much as a solo run (``members``: their number)."""
    c, p = case["coupling"], case["particles"]
    k = len(case["ensemble"]["members"]) if "ensemble" in case else 1
    n = case["fluid"]["grid"] if c["flow"] == "turbulence" else c["flow_grid"]
    frames = int(c["duration"] / c["dump_every"]) + 1 if c["dump_every"] > 0 else 0
    dumps = frames * (p["N"] * DUMP_BYTES_PER_ATOM + 400)
    snaps = 0
    if c["flow"] == "turbulence":
        every = c["snapshot_every"]
        scheduled = math.floor(c["duration"] / every + 1e-9) if every > 0 else 0
        end_extra = every <= 0 or abs(scheduled * every - c["duration"]) > 1e-9 * every
        count = scheduled + int(end_extra)           # the end state, unless scheduled then
        snaps = count * n**3 * 4 * 8                # velocity (3) and |omega|, float64
    fluid_ckpt = 3 * n * n * (n // 2 + 1) * 16 if c["flow"] == "turbulence" else 0
    ckpts = 2 * (fluid_ckpt + p["N"] * RESTART_BYTES_PER_ATOM)
    return {"dumps": k * dumps, "frames": frames, "snapshots": k * snaps,
            "checkpoints": k * ckpts, "total": k * (dumps + snaps + ckpts), "members": k}


def disk_still_needed(case, t_done: float = 0.0) -> float:
    """Bytes a run of ``case`` still writes from particle time ``t_done`` (T0) on: the
    dumps and fluid snapshots of the rest of its duration, and a full set of checkpoints."""
    est = disk_estimate(case)
    left = max(0.0, 1.0 - t_done / case["coupling"]["duration"])
    return left * (est["dumps"] + est["snapshots"]) + est["checkpoints"]


def byte_size(nbytes: float) -> str:
    """``nbytes`` in B, kB, MB, GB or TB (powers of 1000), three digits."""
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if nbytes < 1000 or unit == "TB":
            return f"{nbytes:.3g} {unit}"
        nbytes /= 1000


def read_ladder(path: str = LADDER_CSV) -> list[dict]:
    """Measured ladder rows (scene, rung, settings, cost ratio, errors); [] if absent."""
    if not os.path.exists(path):
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def cheapest_rung(ladder: list[dict], scene: str, tolerance: float) -> dict | None:
    """The rung of ``scene`` with the smallest measured cost whose largest relative error
    (N_f, mean D_f, n_f,lar) is within ``tolerance``; None when no measurement fits."""
    ok = [r for r in ladder if r["scene"] == scene and r["status"] == "ok"
          and max(float(r["err_N_f"]), float(r["err_D_f"]), float(r["err_n_f_lar"])) <= tolerance]
    return min(ok, key=lambda r: float(r["cost_ratio"])) if ok else None


def scene_for(case) -> str:
    """Which measured ladder applies: the Flo13-like (St ~ 2) or the Flo9-like (St << 1) one."""
    est = fluid_estimate(case)
    p = case["particles"]
    if est["eta"] is None:
        return "Flo9"
    tau_p = p["rho_s"] * p["D_p"] ** 2 * est["re"] / 18.0
    tau_eta = est["eta"] ** 2 * est["re"]                  # (nu/epsilon)^(1/2) = Re eta^2
    return "Flo13" if tau_p / tau_eta > 0.5 else "Flo9"


def stability(case, est) -> list:
    """Pre-flight numbers at the estimated insertion step."""
    return preflight.stability_numbers(case, est["dt"], est["grid"], est["re"],
                                       cfl=None, eta=est["eta"])
