"""The fidelity ladder: cost against accuracy of the model choices of a coupled run.

    python benchmarks/fidelity.py [--scenes Flo9 Flo13] [--duration 10] [--spinup 20]
                                  [--N 10000] [--out docs]

For each scene (the paper's case file with its particles, early stage), the fluid is spun
up once on the faithful grid and every rung starts from that field (regridded spectrally)
with the same particle placement. The most faithful rung: 128^3, volume average, u_f linear
in time over a fluid step, n_sub automatic (the smallest >= 15 that resolves the rigid
contacts), T_c = 10 dt, rigid contacts, stable lubrication, tangential contact force on. Each other rung changes one choice. Measured per rung: wall seconds per unit
simulated time (cost_ratio = relative to the faithful rung) and the errors against the
faithful rung over the frames t = 0 .. duration:

    err_N_f     = rms_t |N_f - N_f*| / rms_t (N - N_f*)      (relative to the aggregation)
    err_D_f     = rms_t |D_f - D_f*| / rms_t (D_f* - D_p)    (mean Feret diameter growth)
    err_n_f_lar = rms_t |n_lar - n_lar*| / mean_t n_lar*     (frames with flocs N_p >= 3)

(* = faithful). Particle trajectories are chaotic, so these errors include the statistical
scatter of one realisation. A rung the pre-flight refuses is reported with status
"refused"; the LIGGGHTS peer (another model, not a fidelity choice) has status "peer".
Writes docs/fidelity.csv, coupler/scenes/fidelity_ladder.csv (read by
`coupler plan --tolerance`) and docs/fidelity_pareto.png. With ``--rungs NAME ...`` only
those rungs (and the faithful one, their reference) run: their rows replace the old ones,
every other row of the scene is kept, the faithful row too (its re-run serves only as the
reference of the new rows, measured under the same load).
"""
import argparse
import csv
import os
import shutil
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from mpi4py import MPI

from coupler.config import load_case, validate
from coupler.cli import main as coupler_main
from coupler.coupling.preflight import PreflightError
from coupler.runs.coupled import cfl_step, run_case
from coupler.fluid import TurbulenceSolver
from coupler.particles import liggghts_instance

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
FAITHFUL = {"coupling": {"sampling": "volume", "time_interpolation": "linear"},
            "fluid": {"grid": 128},
            "particles": {"lubrication": "stable", "friction": 0.15, "contact": "rigid"}}
RUNGS = [
    ("faithful", {}),
    ("held u_f", {"coupling": {"time_interpolation": "held"}}),
    ("trilinear", {"coupling": {"sampling": "trilinear"}}),
    ("nearest", {"coupling": {"sampling": "nearest"}}),
    ("grid 96", {"fluid": {"grid": 96}, "coupling": {"sampling": "trilinear"}}),
    ("grid 64", {"fluid": {"grid": 64}, "coupling": {"sampling": "trilinear"}}),
    ("grid 48", {"fluid": {"grid": 48}, "coupling": {"sampling": "trilinear"}}),
    ("grid 32", {"fluid": {"grid": 32}, "coupling": {"sampling": "trilinear"}}),
    ("n_sub 10", {"coupling": {"n_sub": 10}}),
    ("n_sub 5", {"coupling": {"n_sub": 5}}),
    ("T_c 5 dt", {"coupling": {"T_c_factor": 0.5}}),
    ("explicit lubrication", {"particles": {"lubrication": "explicit"}}),
    ("no tangential contact", {"particles": {"friction": 0.0}}),
    ("paper contacts", {"particles": {"contact": "paper"}}),
    # the peer: LIGGGHTS' stock granular model in place of the paper's interactions
    # (docs/liggghts.md; skipped where the LIGGGHTS engine is not installed)
    ("LIGGGHTS stock granular", {"particles": {"engine": "liggghts", "pair": "stock"},
                                 "coupling": {"drag": "explicit"}}),
]


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    return f'"{v}"' if isinstance(v, str) else repr(v)


def write_case(path, data):
    with open(path, "w") as fh:
        for table, kv in data.items():
            fh.write(f"[{table}]\n")
            for k, v in kv.items():
                if v is not None:
                    fh.write(f"{k} = {toml_value(v)}\n")
    return path


def spin_up(case, t_spin, path):
    """Spin the fluid up once per scene (reused when ``path`` already holds t_spin)."""
    import json
    meta = path + ".json"
    if os.path.exists(path) and os.path.exists(meta):
        with open(meta) as fh:
            info = json.load(fh)
        if info["t"] == t_spin and info["grid"] == case["fluid"]["grid"]:
            print(f"  reusing the spun-up field {path}", flush=True)
            return info["dt"]
    fluid = TurbulenceSolver.from_case(case, comm=MPI.COMM_WORLD)
    t0 = time.perf_counter()
    while fluid.time < t_spin - 1e-12:
        fluid.step()
    fluid.save_checkpoint(path)
    dt = cfl_step(fluid, MPI.COMM_WORLD)       # the step the coupled runs start with
    with open(meta, "w") as fh:
        json.dump({"t": t_spin, "grid": case["fluid"]["grid"], "dt": dt}, fh)
    print(f"  spun up to t = {fluid.time:g} in {time.perf_counter() - t0:.0f} s "
          f"(insertion dt = {dt:.4g})", flush=True)
    return dt


def frames(run_dir):
    coupler_main(["analyse", run_dir, "--out", os.path.join(run_dir, "analysis"),
                  "--no-plots", "--quiet"])
    with open(os.path.join(run_dir, "analysis", "frames.csv"), newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r[k]) if r[k] not in ("", "nan") else np.nan for r in rows])
            for k in ("time", "N_f", "D_f_mean", "n_f_lar_mean")}


def errors(f, ref, n, d_p):
    m = min(len(f["time"]), len(ref["time"]))
    rms = lambda a: float(np.sqrt(np.nanmean(np.square(a[:m])))) if m else np.nan
    ratio = lambda num, den: num / den if den > 0 else np.nan   # nan: no aggregation yet
    e_nf = ratio(rms(f["N_f"][:m] - ref["N_f"][:m]), rms(n - ref["N_f"][:m]))
    e_df = ratio(rms(f["D_f_mean"][:m] - ref["D_f_mean"][:m]), rms(ref["D_f_mean"][:m] - d_p))
    nl, nr = f["n_f_lar_mean"][:m], ref["n_f_lar_mean"][:m]
    both = np.isfinite(nl) & np.isfinite(nr)
    e_nl = (float(np.sqrt(np.mean((nl[both] - nr[both]) ** 2)) / np.mean(nr[both]))
            if both.any() else np.nan)
    return e_nf, e_df, e_nl


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", nargs="+", default=["Flo9", "Flo13"])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--spinup", type=float, default=20.0)
    ap.add_argument("--N", type=int, default=10000)
    ap.add_argument("--faithful-grid", type=int, default=128)
    ap.add_argument("--rungs", nargs="*", default=None, help="subset of rung names")
    ap.add_argument("--work", default=os.path.join("runs", "fidelity"))
    ap.add_argument("--out", default=os.path.join(REPO, "docs"))
    args = ap.parse_args()
    FAITHFUL["fluid"]["grid"] = args.faithful_grid
    os.makedirs(args.work, exist_ok=True)
    rows = []
    liggghts_missing = liggghts_instance.available()
    for scene in args.scenes:
        base = load_case(os.path.join(REPO, "cases", f"{scene}.toml"))
        data = {t: {k: x for k, x in v.items() if x is not None} for t, v in base.items()}
        data["fluid"]["grid"] = args.faithful_grid
        data["particles"]["N"] = args.N
        if data["particles"]["D_p"] * args.faithful_grid < 1.0:   # volume average undefined
            FAITHFUL["coupling"]["sampling"] = "trilinear"
        ckpt = os.path.abspath(os.path.join(args.work, f"{scene}_fluid.h5"))
        print(f"{scene}: spin-up", flush=True)
        spin_case = validate(data)
        dt_spin = spin_up(spin_case, args.spinup, ckpt)
        ref = None
        for name, over in RUNGS:
            if args.rungs and name not in args.rungs and name != "faithful":
                continue
            if over.get("particles", {}).get("engine") == "liggghts" and liggghts_missing:
                print(f"  {name:24s} skipped: {liggghts_missing}", flush=True)
                continue
            d = {t: dict(v) for t, v in data.items()}
            for table in ("fluid", "coupling", "particles"):
                d[table].update(FAITHFUL.get(table, {}))
                d[table].update({k: v for k, v in over.get(table, {}).items() if k != "T_c_factor"})
            d["coupling"].update({"fluid_checkpoint": ckpt, "spinup": 0.0,
                                  "duration": args.duration, "dump_every": 0.5,
                                  "checkpoint_every": 0.0, "progress_every": 10**6})
            d["coupling"]["T_c"] = 10.0 * dt_spin * over.get("coupling", {}).get("T_c_factor", 1.0)
            run_dir = os.path.join(args.work, f"{scene}_{name.replace(' ', '_')}")
            shutil.rmtree(run_dir, ignore_errors=True)
            path = write_case(os.path.join(args.work, f"{scene}_{name.replace(' ', '_')}.toml"), d)
            settings = "; ".join(f"{k}={v}" for t in over.values() for k, v in t.items()) or "faithful"
            try:
                summary = run_case(path, run_dir, MPI.COMM_WORLD, quiet=True)
            except PreflightError as exc:
                print(f"  {name:24s} refused: {exc}", flush=True)
                if name == "faithful":
                    raise
                rows.append({"scene": scene, "rung": name, "settings": settings, "status": "refused",
                             "cost_ratio": "nan", "seconds_per_time": "nan", "err_N_f": "nan",
                             "err_D_f": "nan", "err_n_f_lar": "nan"})
                continue
            cost = summary["wall_s"] / summary["t_end"]
            f = frames(run_dir)
            if name == "faithful":
                ref, ref_cost = f, cost
            e = errors(f, ref, args.N, base["particles"]["D_p"])
            # a peer model is not a fidelity choice: `coupler plan` never proposes it
            status = "peer" if over.get("particles", {}).get("pair") == "stock" else "ok"
            rows.append({"scene": scene, "rung": name, "settings": settings, "status": status,
                         "cost_ratio": f"{cost / ref_cost:.4g}", "seconds_per_time": f"{cost:.4g}",
                         "err_N_f": f"{e[0]:.4g}", "err_D_f": f"{e[1]:.4g}",
                         "err_n_f_lar": f"{e[2]:.4g}"})
            print(f"  {name:24s} {cost:8.2f} s/T0 (x{cost / ref_cost:5.2f})  err N_f {e[0]:.3f}  "
                  f"D_f {e[1]:.3f}  n_f,lar {e[2]:.3f}  final N_f {f['N_f'][-1]:.0f}", flush=True)
    os.makedirs(args.out, exist_ok=True)
    ladder_csv = os.path.join(REPO, "coupler", "scenes", "fidelity_ladder.csv")
    if os.path.exists(ladder_csv):        # keep the measurements of the other scenes
        with open(ladder_csv, newline="") as fh:
            old = list(csv.DictReader(fh))
        if args.rungs:                    # a subset: keep the scene's other rows
            new = {(r["scene"], r["rung"]) for r in rows if r["rung"] != "faithful"}
            kept = [r for r in old if (r["scene"], r["rung"]) not in new]
            rows = kept + [r for r in rows if r["rung"] != "faithful"]
            order = {name: i for i, (name, _) in enumerate(RUNGS)}
            scenes = {s: i for i, s in enumerate(dict.fromkeys(r["scene"] for r in old + rows))}
            rows.sort(key=lambda r: (scenes[r["scene"]], order.get(r["rung"], len(order))))
        else:
            rows = [r for r in old if r["scene"] not in args.scenes] + rows
    for path in (os.path.join(args.out, "fidelity.csv"), ladder_csv):
        with open(path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    plot_pareto(rows, os.path.join(args.out, "fidelity_pareto.png"), args.N)
    print("wrote", os.path.join(args.out, "fidelity.csv"), "and fidelity_pareto.png")


FLOOR = 1e-4    # errors below this are drawn on it, with one shared label


def plot_pareto(rows, path, n_particles):
    """Error against cost of every rung that ran, one panel per scene."""
    scenes = sorted({r["scene"] for r in rows})
    fig, axes = plt.subplots(1, len(scenes), figsize=(6 * len(scenes), 4.5), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        floor = []
        for r in rows:
            if r["scene"] != scene or r["status"] not in ("ok", "peer"):
                continue
            err = max(float(r["err_N_f"]), float(r["err_D_f"]), np.nan_to_num(float(r["err_n_f_lar"])))
            cost = float(r["cost_ratio"])
            peer = r["status"] == "peer"        # another model (red square), not a rung
            ax.loglog(cost, max(err, FLOOR), "s" if peer else "o", color="C3" if peer else None)
            if err < FLOOR:
                floor.append(r["rung"])
            else:
                ax.annotate(r["rung"], (cost, err), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
        if floor:
            ax.annotate(f"error < {FLOOR:g}: " + ", ".join(floor), (0.02, FLOOR),
                        xycoords=("axes fraction", "data"), xytext=(0, 6),
                        textcoords="offset points", fontsize=7)
        ax.set_xlabel("cost relative to the most faithful rung")
        ax.set_ylabel("largest relative error (N_f, mean D_f, n_f,lar)")
        ax.set_title(f"{scene}: early stage, N = {n_particles}")
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)

if __name__ == "__main__":
    main()
