"""Cost of one fluid step against its FFT-bound minimum and a plain numpy.fft step.

For each grid N (default 64 and 128), serial, in one process:
* ``step``: best of R timed solver steps (coupler.fluid, pyfftw + numba kernels);
* ``fft_min``: the transforms a step needs, 9 real-to-complex + 18 complex-to-real
  scalar N^3 transforms (3 stages x [u and omega back, u x omega forth]), each timed as
  one plain ``pyfftw.builders.rfftn/irfftn`` of the full box with the same threads,
  repeated back to back on the same array (warm cache: the FFT-bound minimum);
* ``fft_cold``: the same, each transform timed right after a solver step (its data no
  longer in cache, as inside a step);
* ``fft_pruned``: the 27 transforms as the solver's own unblocked calls do them
  (``SlabFFT.backward/forward`` on 3-component fields: 2/3-rule pruned 1-D passes);
* ``numpy``: the same IF-RK3 step written with numpy.fft and numpy ufuncs (the obvious
  implementation), checked to give the same new state to 1e-10;
and the ratios step/fft_min, numpy/step. Peak memory (max RSS) of a 128^3 run (solver,
3 steps, statistics, spectra, checkpoint) is measured in a child process.

Writes docs/fluid_step_cost.csv. Run: python benchmarks/fluid_step_cost.py [--grids 64,128]
[--threads 1] [--repeats 5]. Timings on a shared 2-core machine are noisy: the best of
R is reported, and the load average at the time is printed.
"""
import argparse
import csv
import os
import subprocess
import sys
import time

import numpy as np
import pyfftw
from mpi4py import MPI

from coupler.fluid import TurbulenceSolver

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def best(f, repeats):
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return min(out)


def numpy_step(s, uh, dt):
    """The solver's step (Heun RK3, integrating factor, 2/3 rule, forcing) in plain
    numpy.fft; returns the new u_hat. Serial only."""
    n, wn = s.n, s.wn
    k = np.array(np.broadcast_arrays(wn.kx, wn.ky, wn.kz))
    k2 = wn.k2
    inv_k2 = np.where(k2 > 0, 1.0 / np.where(k2 > 0, k2, 1.0), 0.0)
    mask = wn.dealias
    f = np.zeros_like(uh)
    f[(slice(None),) + s.forcing.index] = s._f_local

    def to_phys(a):  # spectral layout (3, kx, ky, kz) -> physical (3, x, y, z)
        return np.fft.irfftn(a, s=(n, n, n), axes=(1, 2, 3)) * n ** 3

    def rhs(a):
        u = to_phys(a)
        w = to_phys(1j * np.cross(k, a, axis=0))
        nl = np.fft.rfftn(np.cross(u, w, axis=0), axes=(1, 2, 3)) / n ** 3
        nl = mask * (nl - k * (np.sum(k * nl, axis=0) * inv_k2))
        return nl + f

    e = np.exp(-s.nu * k2 * dt / 3.0)
    k1 = rhs(uh)
    k2_ = rhs(e * (uh + dt / 3.0 * k1))
    k3 = rhs(e ** 2 * uh + 2.0 * dt / 3.0 * e * k2_)
    return e * (e ** 2 * (uh + dt / 4.0 * k1) + 0.75 * dt * k3)


def measure(n, threads, repeats):
    s = TurbulenceSolver(n, 5000.0, 5e4, comm=MPI.COMM_SELF, init="random",
                         init_urms=0.03, threads=threads)
    s.step()
    # equivalence of the numpy step (same dt, same forcing, same start state)
    uh0 = s.u_hat.copy()
    b0, rng0 = s.forcing.b.copy(), s.forcing.rng_state_json()
    s.velocity()
    dt = s.step()
    ref = s.u_hat.copy()
    t_numpy = best(lambda: numpy_step(s, uh0, dt), max(1, repeats // 2))
    # s.step() advanced the forcing: restore the force of that step for the comparison
    s.forcing.b[...] = b0
    s.forcing.set_rng_state_json(rng0)
    s._f_local = s.forcing.local_values()
    new = numpy_step(s, uh0, dt)
    dev = np.max(np.abs(new - ref)) / np.max(np.abs(ref))
    t_step = best(s.step, repeats)
    a = pyfftw.empty_aligned((n, n, n), dtype=np.float64)
    a[...] = np.random.default_rng(0).standard_normal(a.shape)
    r2c = pyfftw.builders.rfftn(a, threads=threads, planner_effort="FFTW_MEASURE")
    c = r2c().copy()
    c2r = pyfftw.builders.irfftn(c, s=(n, n, n), threads=threads,
                                 planner_effort="FFTW_MEASURE")
    t_r2c = best(r2c, 3 * repeats)
    t_c2r = best(c2r, 3 * repeats)
    fft_min = 9 * t_r2c + 18 * t_c2r
    cold_r2c, cold_c2r = [], []
    for _ in range(repeats):
        s.step()
        cold_r2c.append(best(r2c, 1))
        s.step()
        cold_c2r.append(best(c2r, 1))
    fft_cold = 9 * min(cold_r2c) + 18 * min(cold_c2r)
    # the solver's own unblocked transforms of 3-component fields (the backward input is
    # refilled, untimed, before each call: the transform overwrites it)
    tb = []
    for _ in range(2 * repeats):
        s._state_inputs()
        t0 = time.perf_counter()
        s.fft.backward(s._s, s._u)
        tb.append(time.perf_counter() - t0)
    t_vf = best(lambda: s.fft.forward(s._u, s._nl), 2 * repeats)
    fft_pruned = 6 * min(tb) + 3 * t_vf
    s.mark_state_changed()
    return dict(grid=n, threads=threads, step_s=t_step, fft_r2c_s=t_r2c, fft_c2r_s=t_c2r,
                fft_min_s=fft_min, ratio_fft=t_step / fft_min, fft_cold_s=fft_cold,
                ratio_fft_cold=t_step / fft_cold, fft_pruned_s=fft_pruned,
                ratio_fft_pruned=t_step / fft_pruned, numpy_s=t_numpy,
                ratio_numpy=t_numpy / t_step, numpy_dev=dev)


CHILD = """
import resource, sys
from mpi4py import MPI
from coupler.fluid import TurbulenceSolver, statistics, spectra
s = TurbulenceSolver(128, 5000.0, 5e4, comm=MPI.COMM_SELF, init="random", init_urms=0.03)
for _ in range(3):
    s.step()
statistics(s); spectra(s); s.save_checkpoint(sys.argv[1])
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def peak_memory_128(tmpdir):
    env = dict(os.environ, PYTHONPATH=REPO)
    out = subprocess.run([sys.executable, "-c", CHILD, os.path.join(tmpdir, "c.h5")],
                         env=env, capture_output=True, text=True, check=True)
    return int(out.stdout.split()[-1]) / 1024.0 ** 2  # KiB -> GiB


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--grids", default="64,128")
    ap.add_argument("--threads", default="1")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--csv", default=os.path.join(REPO, "docs", "fluid_step_cost.csv"))
    a = ap.parse_args()
    print(f"load average: {os.getloadavg()}")
    rows = []
    for n in map(int, a.grids.split(",")):
        for th in map(int, a.threads.split(",")):
            r = measure(n, th, a.repeats)
            rows.append(r)
            print(f"N={n:4d} threads={th}: step {1e3 * r['step_s']:8.1f} ms | FFT-bound "
                  f"{1e3 * r['fft_min_s']:7.1f} ms (r2c {1e3 * r['fft_r2c_s']:.2f}, c2r "
                  f"{1e3 * r['fft_c2r_s']:.2f} ms) -> ratio {r['ratio_fft']:.2f} | cold "
                  f"{1e3 * r['fft_cold_s']:.1f} ms -> {r['ratio_fft_cold']:.2f} | solver's "
                  f"pruned FFTs {1e3 * r['fft_pruned_s']:.1f} ms -> "
                  f"{r['ratio_fft_pruned']:.2f} | numpy "
                  f"{1e3 * r['numpy_s']:8.1f} ms -> {r['ratio_numpy']:.1f}x slower "
                  f"(same state to {r['numpy_dev']:.1e})", flush=True)
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        gib = peak_memory_128(d)
    print(f"peak memory (max RSS) of a 128^3 run: {gib:.2f} GiB")
    print(f"load average: {os.getloadavg()}")
    with open(a.csv, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]) + ["peak_rss_gib_128"])
        w.writeheader()
        for r in rows:
            w.writerow(dict(r, peak_rss_gib_128=round(gib, 3)))


if __name__ == "__main__":
    main()
