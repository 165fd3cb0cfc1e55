"""Reproduce the paper's table 2 (tab:single-phase turbulence simulations).

Runs ``coupler turbulence`` for each case (one process at a time, ``nice``), then
writes ``docs/table2.md`` and ``docs/table2.csv`` comparing eta, u_rms, Re_lambda and G
(window averages, correlation-aware standard errors) with the paper, relative error and a
10% verdict. Existing summaries in the run directories are reused (``--collect`` only
rebuilds the table).

Full table as in the paper (128^3, all cases; hours of CPU on 2 cores):
    python benchmarks/fluid_table2.py --grid 128
What was run for docs/table2.md is recorded in its header.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)
PAPER = {  # Re_lambda, eta, u_rms, G from the paper's table 2
    "Tur1": (9.72, 2.64e-2, 1.2e-2, 0.29), "Tur2": (16.05, 1.83e-2, 5.56e-2, 1.49),
    "Tur3": (16.97, 1.8e-2, 3.88e-2, 1.03), "Tur4": (17.25, 1.79e-2, 2.94e-2, 0.78),
    "Tur5": (15.21, 1.8e-2, 2.2e-2, 0.62), "Tur6": (21.83, 1.48e-2, 3.2e-2, 0.91),
    "Tur7": (34.65, 8.6e-3, 6.88e-2, 2.7), "Tur8": (50.34, 5.2e-3, 1.38e-1, 7.4)}
KEYS = ("Re_lambda", "eta", "u_rms", "G")


def run_case(name, grid, until, avg_from, out_root):
    out = os.path.join(out_root, f"{name}_N{grid}")
    summary = os.path.join(out, "summary.json")
    if os.path.exists(summary):
        with open(summary) as fh:
            s = json.load(fh)
        if (until is None or s["t_end"] >= until - 1e-9) and s["grid"] == grid:
            return s
    cmd = ["nice", "-n", "10", sys.executable, "-m", "coupler", "turbulence",
           os.path.join(REPO, "cases", f"{name}.toml"), "--grid", str(grid), "--out", out,
           "--quiet", "--resume"]
    if until is not None:
        cmd += ["--until", str(until)]
    if avg_from is not None:
        cmd += ["--average-from", str(avg_from)]
    env = dict(os.environ, PYTHONPATH=REPO, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    t0 = time.time()
    subprocess.run(cmd, check=True, env=env)
    print(f"{name} N={grid}: {time.time() - t0:.0f} s wall", flush=True)
    with open(summary) as fh:
        return json.load(fh)


def resummarise(summary, run_dir):
    """Recompute the window averages and standard errors from the run's stats.h5 with
    the current coupler.fluid.averaging (runs made by older code stay comparable)."""
    import h5py

    from coupler.fluid.averaging import window_average
    with h5py.File(os.path.join(run_dir, "stats.h5"), "r") as f:
        series = {k: f["series"][k][...] for k in ("t",) + KEYS + ("k_max_eta",)}
    for k in KEYS + ("k_max_eta",):
        summary[k], summary[k + "_se"], _ = window_average(
            series["t"], series[k], summary["t_start"], summary["t_end"])
    return summary


def write_table(rows, path_md, path_csv, note):
    with open(path_csv, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", "grid", "t_start", "t_end"] + [
            f"{k}{s}" for k in KEYS for s in ("", "_se", "_paper", "_relerr")] +
            ["k_max_eta", "wall_s_per_step"])
        for s in rows:
            p = PAPER[s["case"]]
            vals = []
            for k, ref in zip(KEYS, p):
                vals += [s[k], s[k + "_se"], ref, s[k] / ref - 1.0]
            w.writerow([s["case"], s["grid"], s["t_start"], s["t_end"]] + vals +
                       [s["k_max_eta"], s["wall_s_per_step"]])
    lines = ["# Table 2 reproduction (paper tab:single-phase turbulence simulations)", "",
             note, "",
             "Each cell: this code (standard error) / paper, relative deviation. "
             "**bold**: outside 10%.", "",
             "| case | N | window | Re_lambda | eta | u_rms | G | k_max eta |",
             "|---|---|---|---|---|---|---|---|"]
    for s in rows:
        p = PAPER[s["case"]]
        cells = []
        for k, ref in zip(KEYS, p):
            rel = s[k] / ref - 1.0
            txt = f"{s[k]:.4g} ({s[k + '_se']:.2g}) / {ref:g}, {100 * rel:+.1f}%"
            cells.append(f"**{txt}**" if abs(rel) > 0.10 else txt)
        lines.append(f"| {s['case']} | {s['grid']} | [{s['t_start']:g}, {s['t_end']:g}] | "
                     + " | ".join(cells) + f" | {s['k_max_eta']:.2f} |")
    with open(path_md, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(PAPER))
    ap.add_argument("--grids", default=None,
                    help="per-case grids, e.g. 64,64,64,64,64,64,128,128 (default --grid)")
    ap.add_argument("--grid", type=int, default=128)
    ap.add_argument("--until", type=float, default=None, help="override [run] t_end")
    ap.add_argument("--average-from", type=float, default=None)
    ap.add_argument("--out-root", default=os.path.join(REPO, "runs", "table2"))
    ap.add_argument("--md", default=os.path.join(REPO, "docs", "table2.md"))
    ap.add_argument("--note", default="", help="text (markdown) put above the table")
    ap.add_argument("--note-file", help="file whose text is put above the table")
    ap.add_argument("--collect", action="store_true", help="only tabulate existing runs")
    a = ap.parse_args()
    rows = []
    names = a.cases.split(",")
    grids = [int(g) for g in a.grids.split(",")] if a.grids else [a.grid] * len(names)
    for name, grid in zip(names, grids):
        if a.collect:
            path = os.path.join(a.out_root, f"{name}_N{grid}", "summary.json")
            if not os.path.exists(path):
                continue
            with open(path) as fh:
                rows.append(resummarise(json.load(fh), os.path.dirname(path)))
        else:
            rows.append(run_case(name, grid, a.until, a.average_from, a.out_root))
    note = open(a.note_file).read().strip() if a.note_file else a.note
    write_table(rows, a.md, os.path.splitext(a.md)[0] + ".csv", note)
    print(open(a.md).read())


if __name__ == "__main__":
    main()
