"""Speed of the floc analysis against freud's cluster analysis (the
reference implementation of periodic cluster detection).

1. Floc detection + per-frame statistics for 10,000 particles, random dilute
   (phi = 0.268%, D_p = 0.008) and strongly flocculated, against freud's
   ``Cluster`` + ``ClusterProperties`` (connected components at one cut-off distance,
   centres, gyration tensors) on the same frame; the floc partitions are checked equal.
2. The whole ``coupler analyse`` on a synthetic trajectory of 1,000 frames x 10,000
   particles (goal: under 60 s on this machine).

Run: ``nice -n 10 .venv/bin/python benchmarks/analysis_speed.py [--frames 1000]``.
Prints the figures and writes docs/analysis_speed.csv.
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, REPO)
sys.path.insert(0, HERE)

import freud  # noqa: E402
from analysis_synthetic import D_P, dilute_frame, flocculated_frame, write_trajectory  # noqa: E402

from coupler.analysis.flocs import find_flocs  # noqa: E402
from coupler.analysis.statistics import frame_summary  # noqa: E402


def best_of(fn, repeat=7):
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def same_partition(a, b):
    """True when two label arrays define the same partition."""
    pairs = np.unique(np.stack([a, b]), axis=1)
    return pairs.shape[1] == len(np.unique(a)) == len(np.unique(b))


def frame_benchmark(name, x, rows):
    radii = np.full(len(x), D_P / 2)
    ours = lambda: frame_summary(find_flocs(x, radii, [1, 1, 1]), eta=0.018)  # noqa: E731
    box = freud.box.Box.cube(1.0)
    xf = (x - 0.5).astype(np.float32)
    cl = freud.cluster.Cluster()
    props = freud.cluster.ClusterProperties()
    r_max = D_P * (1 + 0.025)

    def theirs():
        cl.compute((box, xf), neighbors={"r_max": r_max})
        props.compute((box, xf), cl.cluster_idx)

    t_ours, t_freud = best_of(ours), best_of(theirs)
    flocs = find_flocs(x, radii, [1, 1, 1])
    cl.compute((box, xf), neighbors={"r_max": r_max})
    agree = same_partition(flocs.labels, cl.cluster_idx)
    print(f"{name:13s} N_f = {flocs.n_flocs:6d}: ours {1e3 * t_ours:6.1f} ms, freud "
          f"{1e3 * t_freud:6.1f} ms, ratio {t_ours / t_freud:4.2f}; same flocs: {agree}")
    rows.append((name, flocs.n_flocs, t_ours, t_freud, t_ours / t_freud, agree))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--workdir", default="/tmp/coupler_analysis_bench")
    args = ap.parse_args()
    print(f"freud {freud.__version__}; load average {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores")
    rows = []
    frame_benchmark("dilute", dilute_frame(), rows)
    frame_benchmark("flocculated", flocculated_frame()[0], rows)

    os.makedirs(args.workdir, exist_ok=True)
    dump = os.path.join(args.workdir, f"traj_{args.frames}.lammpstrj")
    if not os.path.exists(dump):
        t0 = time.perf_counter()
        write_trajectory(dump + ".part", args.frames)
        os.replace(dump + ".part", dump)
        print(f"wrote {dump} ({os.path.getsize(dump) / 1e9:.2f} GB) in "
              f"{time.perf_counter() - t0:.0f} s")
    env = dict(os.environ, PYTHONPATH=REPO)
    cmd = [sys.executable, "-m", "coupler", "analyse", dump, "--eta", "0.018", "--quiet",
           "--out", os.path.join(args.workdir, "out")]
    load0 = os.getloadavg()[0]
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    print(proc.stdout.strip())
    if proc.returncode:
        print(proc.stderr, file=sys.stderr)
        sys.exit(proc.returncode)
    print(f"coupler analyse, {args.frames} frames x 10,000 particles: {wall:.1f} s wall, "
          f"{cpu:.1f} s CPU (goal < 60 s); load average before {load0:.1f}, after "
          f"{os.getloadavg()[0]:.1f} (wall > CPU: the process waited for a core)")
    rows.append((f"analyse_{args.frames}_frames_wall", -1, wall, np.nan, np.nan, True))
    rows.append((f"analyse_{args.frames}_frames_cpu", -1, cpu, np.nan, np.nan, True))
    out = os.path.join(REPO, "docs", "analysis_speed.csv")
    with open(out, "w") as f:
        f.write("case,N_f,ours_s,freud_s,ratio,same_flocs\n")
        for r in rows:
            f.write("%s,%d,%.6g,%.6g,%.4g,%s\n" % r)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
