"""Cost and accuracy of sampling the fluid velocity at particles (coupler.coupling).

Cost: 10,000 particles of D_p = 0.008 (the paper's, placed with the h_co gap) on 128^3
(D_p/h = 1.024, volume average by the default rule) and 64^3 (D_p/h = 0.512, trilinear),
serial: time of ``SlabSampler.prepare`` (stencils, once per fluid step) and ``sample``
(three components), against one 128^3 pyfftw r2c transform measured in the same run
(2 threads, FFTW_MEASURE; timed in the same loop, best of R) and a fluid step taken
as 27 such transforms. The coupled-run
goal is sampling + injection <= 20% of a fluid step at 128^3.

Accuracy: errors of the three methods against the exact sphere average of a Fourier mode,
``S(|k|R) u(x_p)``, S(q) = 3 (sin q - q cos q)/q^3: (a) refining the grid at fixed D_p;
(b) the paper's grid and D_p, against the mode's wavenumber. Writes
docs/images/coupling_sampling_error.png and docs/coupling_sampling_timing.csv.

Run: nice -n 10 python benchmarks/coupling_sampling.py [--skip-chart] [--repeat 15]
"""
import argparse
import csv
import os
import time

import numpy as np
from mpi4py import MPI

from coupler.coupling.frozen_flows import ShearWave
from coupler.coupling.sampling import SlabSampler
from coupler.particles.placement import place_particles

DOCS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs")


def _best_time(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def fft_plan(n: int, threads: int = 2):
    """A planned r2c 3-D transform of size n^3 (pyfftw, FFTW_MEASURE), ready to call."""
    import pyfftw
    a = pyfftw.empty_aligned((n, n, n), dtype="float64")
    a[:] = np.random.default_rng(0).standard_normal(a.shape)
    return pyfftw.builders.rfftn(a, threads=threads, planner_effort="FFTW_MEASURE")


def timing(repeat: int) -> list[dict]:
    """Best-of-``repeat`` times, the FFTs timed in the same loop as the sampling so that
    both see the same load from other users of the machine; ratios are of best times."""
    d = 0.008
    pos = place_particles(np.full(10_000, d), seed=0)
    ffts = {n: fft_plan(n) for n in (128, 64)}
    rows, t_fft = [], {128: np.inf, 64: np.inf}
    rng = np.random.default_rng(1)
    for n, methods in ((128, ("auto", "trilinear", "nearest")), (64, ("auto", "nearest"))):
        u = rng.standard_normal((3, n, n, n))
        for method in methods:
            s = SlabSampler(n, comm=MPI.COMM_SELF, method=method)
            s.prepare(pos, d)
            s.sample(u)
            t_prep = t_samp = np.inf
            for _ in range(repeat):
                for m in ffts:
                    t_fft[m] = min(t_fft[m], _best_time(ffts[m]))
                t_prep = min(t_prep, _best_time(lambda: s.prepare(pos, d)))
                t_samp = min(t_samp, _best_time(lambda: s.sample(u)))
            stencils = s.summary["stencils"]
            used = "+".join(sorted({k[0] for k in stencils}))
            nodes = sum(np.prod(k[1:]) * c for k, c in stencils.items()) / len(pos)
            rows.append(dict(N=n, method=method, used=used, nodes_per_particle=nodes,
                             prepare_ms=t_prep * 1e3, sample_ms=t_samp * 1e3,
                             total_ms=(t_prep + t_samp) * 1e3))
    for r in rows:
        total = r["total_ms"] / 1e3
        r.update(fft128_ms=t_fft[128] * 1e3, fftN_ms=t_fft[r["N"]] * 1e3,
                 per_fft128=total / t_fft[128], per_step128=total / (27 * t_fft[128]),
                 per_step_own_grid=total / (27 * t_fft[r["N"]]))
    for n, t in t_fft.items():
        print(f"one {n}^3 pyfftw r2c (2 threads, best of {len(rows) * repeat}): "
              f"{t * 1e3:.2f} ms; fluid step ~ 27 x = {27 * t * 1e3:.1f} ms")
    print(f"10,000 particles, D_p = 0.008, serial, best of {repeat}:")
    print(f"{'N':>4s} {'method':>10s} {'used':>10s} {'nodes':>6s} {'prepare':>9s} "
          f"{'sample':>8s} {'total':>8s} {'/FFT128':>8s} {'/step128':>9s} {'/stepN':>7s}")
    for r in rows:
        print(f"{r['N']:4d} {r['method']:>10s} {r['used']:>10s} {r['nodes_per_particle']:6.1f} "
              f"{r['prepare_ms']:7.2f}ms {r['sample_ms']:6.2f}ms {r['total_ms']:6.2f}ms "
              f"{r['per_fft128']:8.2f} {100 * r['per_step128']:8.1f}% "
              f"{100 * r['per_step_own_grid']:6.1f}%")
    print("(prepare = stencils, once per fluid step; sample = 3 components; /step = fraction "
          "of a fluid step of 27 FFTs on 128^3 or on the row's own grid)")
    return rows


def _errors(flow, pos, d, n, methods):
    u = flow.on_grid(n)
    exact = flow.sphere_average(pos, d / 2)
    scale = np.sqrt(np.mean(np.sum(exact ** 2, axis=1)))
    out = {}
    for m in methods:
        s = SlabSampler(n, comm=MPI.COMM_SELF, method=m)
        s.prepare(pos, d)
        out[m] = np.sqrt(np.mean(np.sum((s.sample(u) - exact) ** 2, axis=1))) / scale
    return out


def chart(path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from coupler.coupling.frozen_flows import sphere_average_factor
    pos = np.random.default_rng(2).uniform(0, 1, (2000, 3))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    # (a) fixed D_p = 0.05, mode n = (5, 4, 0): |k| R = 1.0
    d, flow = 0.05, ShearWave(n=(5, 4, 0), phase=0.4)
    grids = [12, 16, 24, 32, 48, 64, 96, 128]
    res = {m: [] for m in ("volume", "trilinear", "nearest")}
    for n in grids:
        e = _errors(flow, pos, d, n, [m for m in res if m != "volume" or d * n >= 1])
        for m in res:
            res[m].append(e.get(m, np.nan))
    kR = np.linalg.norm(flow.kvec) * d / 2
    for m, mk in zip(res, "osv"):
        ax1.loglog(grids, res[m], mk + "-", label=m)
    ax1.axhline(abs(1 - sphere_average_factor(kR)), color="gray", ls=":",
                label="|1 - S(kR)| (point value)")
    h = 1.0 / np.array(grids, dtype=float)
    ax1.loglog(grids, np.sum(flow.kvec ** 2) * h ** 2 / 24, "k--", lw=0.8,
               label=r"$(|k|h)^2/24$")
    ax1.axvline(1 / d, color="C0", lw=0.6, alpha=0.5, label="$D_p = h$ (volume needs N >= 20)")
    ax1.set_xlabel("grid N (h = 1/N)")
    ax1.set_ylabel("rms error / rms sphere average")
    ax1.set_title(f"(a) fixed $D_p$ = {d}, mode n = (5,4,0), |k|R = {kR:.2f}")
    ax1.legend(fontsize=8)
    # (b) the paper's grid N = 128 and D_p = 0.008 (D_p/h = 1.024), vs mode wavenumber
    d, n = 0.008, 128
    modes = [1, 2, 4, 6, 8, 12, 16, 20, 26, 32, 42]
    res = {m: [] for m in ("volume", "trilinear", "nearest")}
    for nm in modes:
        e = _errors(ShearWave(n=(nm, 0, 0), a=(0, 1, 0), phase=0.4), pos, d, n, list(res))
        for m in res:
            res[m].append(e[m])
    kk = 2 * np.pi * np.array(modes, dtype=float)
    for m, mk in zip(res, "osv"):
        ax2.loglog(kk, res[m], mk + "-", label=m)
    ax2.loglog(kk, np.abs(1 - sphere_average_factor(kk * d / 2)), "k:",
               label="|1 - S(kR)|: point value vs sphere average")
    ax2.set_xlabel("mode wavenumber |k| (k_max = 2 pi N/3 = 268)")
    ax2.set_title("(b) paper grid: N = 128, $D_p$ = 0.008 ($D_p/h$ = 1.024)")
    ax2.legend(fontsize=8)
    ax1.set_xticks(grids, [str(g) for g in grids])
    ax1.minorticks_off()
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")
    print("(b) rms relative error at the paper's grid:")
    for i, nm in enumerate(modes):
        print(f"  |k| = {kk[i]:6.1f}: " + ", ".join(f"{m} {res[m][i]:.2e}" for m in res))


def turbulence_like_errors(eta: float = 0.015, n_max: int = 21, per_shell: int = 16,
                           seed: int = 3) -> None:
    """Sampling errors for a frozen turbulence-like field resolved on 64^3.

    A sum of Fourier modes, ``per_shell`` random integer wave vectors on each shell
    ``|n| = 1 .. n_max`` (the 2/3-rule limit of 64^3), divergence-free random amplitudes
    and phases, shell energies from a model spectrum ``k^-5/3`` with an ``exp(-5.2 k eta)``
    dissipation range and a ``k^4`` large-scale start (Pope 2000, eq. 6.246, simplified).
    The field is put on the grid exactly (one inverse FFT); the references at the particles
    are the exact point value and the exact sphere average (each mode times S(|k|R)).
    """
    rng = np.random.default_rng(seed)
    modes, amps, phases = [], [], []
    for shell in range(1, n_max + 1):
        cand = np.array([(i, j, k) for i in range(-shell, shell + 1)
                         for j in range(-shell, shell + 1) for k in range(-shell, shell + 1)
                         if shell - 0.5 <= np.sqrt(i * i + j * j + k * k) < shell + 0.5])
        pick = cand[rng.choice(len(cand), size=min(per_shell, len(cand)), replace=False)]
        k = 2 * np.pi * shell
        energy = (k ** 4 / (1 + (k / (2 * np.pi * 2)) ** 2) ** (17 / 6)) * np.exp(-5.2 * k * eta)
        for n in pick:
            a = np.cross(n, rng.standard_normal(3))
            a *= np.sqrt(2 * energy / len(pick)) / np.linalg.norm(a)
            modes.append(n), amps.append(a), phases.append(rng.uniform(0, 2 * np.pi))
    modes, amps, phases = np.array(modes), np.array(amps), np.array(phases)
    kvec = 2 * np.pi * modes
    pos = place_particles(np.full(10_000, 0.008), seed=5)
    arg = pos @ kvec.T + phases                                       # (n_p, n_modes)
    point = np.cos(arg) @ amps
    R = 0.004
    from coupler.coupling.frozen_flows import sphere_average_factor
    sphere = (np.cos(arg) * sphere_average_factor(np.linalg.norm(kvec, axis=1) * R)) @ amps
    u_rms = np.sqrt(np.mean(np.sum(point ** 2, axis=1)) / 3)

    def on_grid(n):
        spec = np.zeros((3, n, n, n), dtype=complex)
        for m, a, ph in zip(modes, amps, phases):
            spec[(slice(None),) + tuple(m % n)] += 0.5 * a * np.exp(1j * ph)
            spec[(slice(None),) + tuple(-m % n)] += 0.5 * a * np.exp(-1j * ph)
        return np.ascontiguousarray(np.fft.ifftn(spec, axes=(1, 2, 3)).real * n ** 3)

    def rms(v):
        return np.sqrt(np.mean(np.sum(v ** 2, axis=1)) / 3) / u_rms

    print(f"turbulence-like field: {len(modes)} modes, |n| <= {n_max}, eta = {eta}, "
          f"D_p = 0.008; errors rms/u_rms over 10,000 particles")
    print(f"  point value vs sphere average (finite-size effect): {rms(point - sphere):.2e}")
    for n, methods in ((128, ("volume", "trilinear", "nearest")), (64, ("trilinear", "nearest"))):
        u = on_grid(n)
        for m in methods:
            got = SlabSampler(n, comm=MPI.COMM_SELF, method=m)
            got.prepare(pos, 0.008)
            v = got.sample(u)
            print(f"  {n:4d}^3 {m:>9s}: vs sphere average {rms(v - sphere):.2e}, "
                  f"vs point value {rms(v - point):.2e}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=15)
    p.add_argument("--skip-chart", action="store_true")
    args = p.parse_args()
    rows = timing(args.repeat)
    with open(os.path.join(DOCS, "coupling_sampling_timing.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    if not args.skip_chart:
        os.makedirs(os.path.join(DOCS, "images"), exist_ok=True)
        chart(os.path.join(DOCS, "images", "coupling_sampling_error.png"))
        turbulence_like_errors()


if __name__ == "__main__":
    main()
