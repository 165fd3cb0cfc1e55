"""Measured stability maps of the three stiff particle-side terms, against their analytic
limits, with the paper's cases Flo1-Flo15 marked (docs/stability_maps.md).

    nice -n 10 python benchmarks/stability_maps.py [--out docs]

(a) Drag, (dt_p, tau_p) plane: the slip w of one of the paper's particles relaxing towards
    the fluid velocity (a fluid at rest, Galilean-equivalent to a particle released in a
    uniform flow; DragParticles, the coupled run's LAMMPS side), ``drag = "explicit"``
    (forward Euler, gamma = m/tau_p) and ``"exact"`` (pair floc's exact exponential update).
    The slip w = v - U obeys w_{k+1} = r w_k; the measured r is compared with 1 - dt_p/tau_p
    (explicit) and exp(-dt_p/tau_p) (exact). Analytic limit of explicit drag: |1 - dt_p/tau_p| <= 1, i.e.
    dt_p/tau_p <= 2 (overshoot, r < 0, already beyond dt_p/tau_p = 1).
(b) Lubrication, (dt_p, gamma_lub/m_eff) plane: two of the paper's spheres at surface gap
    zeta_min/2, where the squeeze resistance gamma_lub = 6 pi mu R_eff^2 / zeta_min is held
    constant (docs/pair_floc.md), approaching slowly; gamma_lub/m_eff is set through mu. The
    relative normal velocity obeys g_{k+1} = r g_k: r = 1 - gamma dt_p/m_eff (explicit),
    1/(1 + gamma dt_p/m_eff) (stable: backward Euler). Analytic limit of the explicit update:
    gamma dt_p/m_eff <= 2. The same in a compact floc (a sphere with its 12 fcc neighbours,
    every bond at gap zeta_min/2): 4/lambda_max of the bond Laplacian (0.729), measured by
    the growth of random velocities between steps 1000 and 2000.
(c) Contact, T_c/dt_p: dry head-on collisions at 1..300 steps per contact, for several phases
    of the first overlap within a step; restitution and duration error. Velocity Verlet on
    the calibrated Hertz + dashpot law (the same law, integrated here without pair floc's
    guard) against pair floc (collide()), which lengthens a collision of fewer than 10 steps
    to 10. Analytic stability estimate (velocity Verlet on the Hertz oscillator at its
    stiffest point, the largest overlap): omega_max dt_p < 2 with omega_max^2 = (3/2) k_n
    delta_max^{1/2} / m_eff, i.e. T_c/dt_p > omega_max T_c / 2 ~ 2.0 (derived in
    :func:`contact_stability_steps`). Accuracy criterion: T_c/dt_p >= 10.

Paper cases: dt = CFL h / u_max with CFL 0.5, u_max = 4 u_rms, 128^3, dt_p = dt/n_sub with
the substeps the pre-flight plans in the paper's turbulence (table 2's eta and G; 15 but for
Flo12, 13, 15), T_c = 10 dt (numbers from coupler.coupling.preflight).

Writes docs/stability_map_{drag,lubrication,contact}.png and .csv and
docs/stability_map_cases.csv; prints a summary table. About a minute on one loaded core.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from coupler.config import load_case
from coupler.coupling.preflight import (EXPLICIT_DRAG_LIMIT, EXPLICIT_LUBRICATION_PAIR_LIMIT,
                                        MIN_CONTACT_STEPS, particle_numbers, plan_contacts,
                                        shear_rate, stability_numbers)
from coupler.particles import contact_model
from coupler.models.paper_cases import FLOCCULATION, TURBULENCE
from coupler.particles.collisions import collide
from coupler.particles.drag_system import DragParticles
from coupler.particles.floc_system import FlocPairStyle, build_spheres, gather_by_id, sphere_mass
from coupler.particles.lammps_instance import new_lammps

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
D_P, RHO_S, ZMIN = 0.008, 2.65, 0.0015      # the paper's particles (zeta_min = 0.0015 D_p)
GROWTH_TOL = 1e-9     # |r| > 1 + this is growth (r is measured to round-off, ~1e-12)


# --------------------------------------------------------------------------- helpers
def step_ratio(series):
    """Per-step ratio r of a geometric series x_{k+1} = r x_k of full-step velocities
    (median of the ratios with a non-zero denominator). The first step is skipped:
    velocity Verlet starts with a half kick, x_1 = (1 - c/2)^2 x_0 for x_{k+1} = (1 - c) x_k
    on the half steps. NaN when the series is non-finite."""
    s = np.asarray(series, dtype=float)
    if not np.all(np.isfinite(s)):
        return math.nan
    a, b = s[1:-1], s[2:]
    ok = a != 0.0
    if not ok.any():                     # removed within one step
        return 0.0
    return float(np.median(b[ok] / a[ok]))


def classify(r):
    """'unstable' (|r| > 1 or non-finite), 'overshoot' (-1 <= r < 0: the sign of the slip
    flips every step, which the exact solution never does) or 'monotone'. A ratio within
    GROWTH_TOL of zero is round-off of a slip removed in one step (stable lubrication at
    large gamma dt/m), not an overshoot."""
    if not math.isfinite(r) or abs(r) > 1.0 + GROWTH_TOL:
        return "unstable"
    return "overshoot" if r < -GROWTH_TOL else "monotone"


# --------------------------------------------------------------------------- (a) drag
def drag_ratio(dt_p, tau_p, drag, steps=12, w0=1e-12):
    """Measured slip ratio r per particle step of a particle with slip w0 (U0) in a fluid at
    rest, response time tau_p (T0), step dt_p (T0). The fluid at rest keeps the slip free of
    cancellation (the full-step slip vanishes as (1 - dt_p/2tau_p)^2 near the limit), and
    the tiny w0 lets it grow 1e12-fold without the particle moving far. Two particles far
    apart (a lone atom loses the fix external force at the first setup, docs/stability_maps.md)."""
    m = float(sphere_mass(D_P, RHO_S))
    mu = m / (3.0 * math.pi * D_P * tau_p)          # tau_p = m / (3 pi D_p mu)
    lmp = new_lammps()
    try:
        part = DragParticles(lmp, FlocPairStyle(mu=mu, tc=150 * dt_p, lubrication="off"),
                             D_P, RHO_S, mu, 1, drag=drag)
        part.create(np.array([[0.25, 0.5, 0.5], [0.75, 0.5, 0.5]]), dt_p)
        lmp.numpy.extract_atom("v")[:2] = [[w0, 0.0, 0.0], [w0, 0.0, 0.0]]
        part.set_fluid_velocity(np.zeros((2, 3)), dt_p)
        w = [w0]
        for _ in range(steps):
            try:
                part.advance(1)
            except Exception:            # lost atoms after a blow-up
                return math.nan
            w.append(part.gather("v")[0, 0])
            if not math.isfinite(w[-1]) or (len(w) > 3 and abs(w[-1]) > 1e12 * w0):
                break
        return step_ratio(w)
    finally:
        lmp.close()


# --------------------------------------------------------------------------- (b) lubrication
def lubrication_ratio(dt_p, gamma_over_m, mode, steps=12):
    """Measured ratio r per step of the relative normal velocity of two of the paper's
    spheres at surface gap zeta_min/2 (squeeze resistance held at its zeta_min value),
    gamma_lub/m_eff in 1/T0, step dt_p (T0), ``mode`` "explicit" or "stable"."""
    m_eff = float(sphere_mass(D_P, RHO_S)) / 2.0
    r_eff, zeta_min = D_P / 4.0, ZMIN * D_P
    mu = gamma_over_m * m_eff * zeta_min / (6.0 * math.pi * r_eff**2)   # Cox squeeze law
    gap = 0.5 * zeta_min
    g0 = 1e-20 * gap / dt_p          # linear recurrence: tiny g keeps the gap in place
    pair = FlocPairStyle(mu=mu, tc=150 * dt_p, lubrication=mode, lubtangential=False)
    x = [[0.5, 0.5, 0.5], [0.5 + D_P + gap, 0.5, 0.5]]
    v = [[0.5 * g0, 0, 0], [-0.5 * g0, 0, 0]]
    lmp = new_lammps()
    try:
        build_spheres(lmp, x, D_P, RHO_S, pair, dt_p, v=v, skin=0.5 * D_P)
        lmp.command("run 0")
        g = [g0]
        for _ in range(steps):
            try:
                lmp.command("run 1 pre no post no")
            except Exception:
                return math.nan
            vs = gather_by_id(lmp, "v")
            g.append(vs[0, 0] - vs[1, 0])
            if not math.isfinite(g[-1]) or (len(g) > 3 and abs(g[-1]) > 1e12 * g0):
                break
        return step_ratio(g)
    finally:
        lmp.close()


def fcc_cluster(gap_frac):
    """Centres (13, 3) of a sphere and its 12 face-centred-cubic neighbours (a cuboctahedron:
    12 centre bonds and 24 shell bonds), all at surface gap gap_frac D_p."""
    s = D_P * (1 + gap_frac) / math.sqrt(2)
    shell = [(a, b, 0) for a in (-s, s) for b in (-s, s)]
    shell += [(a, 0, b) for a in (-s, s) for b in (-s, s)]
    shell += [(0, a, b) for a in (-s, s) for b in (-s, s)]
    return np.array([(0.0, 0.0, 0.0)] + shell) + 0.5


def bond_laplacian(x, bond=1.1 * D_P):
    """Bond Laplacian of the normal projections of equal spheres at centres x (n, 3):
    K = sum over bonds (centre distance < ``bond``) of (e_i - e_j)(e_i - e_j)^T x n n^T,
    (3n, 3n). The explicit squeeze update of a cluster is v <- v - (gamma dt_p/m) K v
    Returns (K, number of bonds)."""
    n = len(x)
    k = np.zeros((3 * n, 3 * n))
    bonds = 0
    for i in range(n):
        for j in range(i + 1, n):
            r = x[i] - x[j]
            dist = np.linalg.norm(r)
            if dist < bond:
                bonds += 1
                p = np.outer(r, r) / dist**2
                for a, b, sign in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
                    k[3 * a:3 * a + 3, 3 * b:3 * b + 3] += sign * p
    return k, bonds


def cluster_limit(x):
    """Analytic limit of explicit squeeze lubrication in a cluster of equal spheres, in the
    pair number gamma dt_p/m_eff: stable for (gamma dt_p/m) lambda_max(K) <= 2, i.e.
    gamma dt_p/m_eff <= 4/lambda_max (m_eff = m/2; an isolated pair has lambda_max = 2,
    limit 2). Returns (4/lambda_max, number of bonds)."""
    k, bonds = bond_laplacian(x)
    return 4.0 / np.linalg.eigvalsh(k).max(), bonds


def cluster_growth(dt_p, g_dt_over_m, mode, steps=1000, seed=0):
    """Growth |v(2 steps)| / |v(steps)| (inf once 1e10) of the 13-sphere cluster at gap
    zeta_min/2 (every bond at the held squeeze resistance) from tiny random velocities that
    change gaps; gamma dt_p/m_eff = g_dt_over_m is set through mu. The ratio between two
    late times removes the factor (1 - c lambda/2) by which the full-step velocities
    suppress the critical mode near the limit. Stable: < 1 (or 1 once only the round-off
    residue of undamped, gap-preserving motion is left); unstable: > 1."""
    m_eff = float(sphere_mass(D_P, RHO_S)) / 2.0
    mu = g_dt_over_m / dt_p * m_eff * ZMIN * D_P / (6.0 * math.pi * (D_P / 4.0) ** 2)
    x = fcc_cluster(0.5 * ZMIN)
    # velocities in the range of K: no rigid-body or floppy (gap-preserving) motion, which
    # lubrication leaves undamped and which would mask the decay or growth
    k, _ = bond_laplacian(x)
    v = k @ np.random.default_rng(seed).standard_normal(3 * len(x))
    v = 1e-20 * v.reshape(x.shape) / np.abs(v).max()
    pair = FlocPairStyle(mu=mu, tc=150 * dt_p, lubrication=mode, lubtangential=False)
    lmp = new_lammps()
    try:
        build_spheres(lmp, x, D_P, RHO_S, pair, dt_p, v=v, skin=0.5 * D_P)
        lmp.command("run 0")
        v0 = np.linalg.norm(gather_by_id(lmp, "v"))
        norms, chunk = [], 50
        for k in range(2 * steps // chunk):
            try:
                lmp.command(f"run {chunk} pre no post no")
            except Exception:
                return math.inf
            norms.append(np.linalg.norm(gather_by_id(lmp, "v")))
            if not math.isfinite(norms[-1]) or norms[-1] > 1e10 * v0:
                return math.inf       # blown up (before the positions change)
        a, b = norms[steps // chunk - 1], norms[-1]
        return b / a if a > 0 else 0.0
    finally:
        lmp.close()


# --------------------------------------------------------------------------- (c) contact
RAY = dict(A=0.716, B=0.830, C=0.744, alpha=1.111, tau0=3.218)     # Ray et al. 2015 fit


def contact_stability_steps(edry):
    """T_c/dt_p at which velocity Verlet on the calibrated Hertz contact reaches
    omega_max dt_p = 2 (the linear stability limit), omega_max the frequency at the largest
    overlap: with k_n = m/sqrt(u t*^5) (Biegert et al. eq. 21) the undamped Hertz collision
    lasts T_H = tau0 t* and omega_max T_H = sqrt(3/2) (5/4)^{1/10} tau0 = 4.03 (energy
    balance m u^2/2 = (2/5) k_n delta_max^{5/2}); t* = sqrt(1 - A lam - B lam^2) T_c/tau0."""
    eta = math.log(edry) ** 2
    a2 = (RAY["alpha"] * RAY["tau0"]) ** 2
    lam = (-RAY["C"] * eta / 2 + math.sqrt(RAY["C"] ** 2 * eta**2 / 4 + a2 * eta)) / a2
    t_h_over_tc = math.sqrt(1 - RAY["A"] * lam - RAY["B"] * lam**2)
    omega_th = math.sqrt(1.5) * 1.25**0.1 * RAY["tau0"]
    return omega_th / t_h_over_tc / 2.0


def verlet_collision(u, tc, nsub, edry, phase):
    """A dry head-on collision of two of the paper's spheres integrated by velocity Verlet
    in the relative coordinate with Biegert et al.'s calibration at u (k_n for duration tc),
    without any guard: m_eff x'' = -k_n delta^(3/2) + d_n delta' on overlap delta = -x,
    starting (3 + phase) steps of travel apart. Returns (e, duration) as pair floc's
    collide() would, the duration from interpolated zero crossings of the gap."""
    m_eff = float(sphere_mass(D_P, RHO_S)) / 2.0
    k = contact_model.stiffness_for_duration(m_eff, u, tc, edry)
    lam, tstar_per_tc = contact_model.ray_fit(edry)
    d = 2.0 * lam * m_eff / (tstar_per_tc * tc)
    dt = tc / nsub

    def force(x, v):
        return k * (-x) ** 1.5 - d * v if x < 0 else 0.0  # on the relative coordinate

    x, v = (3 + phase) * u * dt, -u
    f = force(x, v)
    started = ended = None
    for step in range(1, int(max(200, 40 * nsub))):
        v += 0.5 * dt * f / m_eff
        x_new = x + dt * v
        f = force(x_new, v)
        v += 0.5 * dt * f / m_eff
        t = step * dt
        if started is None and x_new < 0 <= x:
            started = t - dt * x_new / (x_new - x)
        if started is not None and ended is None and x_new >= 0 > x:
            ended = t - dt * x_new / (x_new - x)
            return v / u, ended - started
        x = x_new
        if not math.isfinite(x) or abs(v) > 1e6 * u:
            break
    return math.inf, math.inf


def contact_errors(nsub, edry, u=0.01, tc=0.015, phases=(0.1, 0.3, 0.5, 0.7, 0.9),
                   guarded=True):
    """Dry head-on collisions at T_c/dt_p = ``nsub`` (need not be an integer) for several
    phases of the first overlap within a step (starting gap (3 + phase) steps of travel), by
    pair floc (``guarded``: collisions of fewer than 10 steps are lengthened to 10) or by
    :func:`verlet_collision` (the same law, unguarded). Returns the worst relative
    restitution error (against e_dry), the worst relative duration error (against T_c), and
    the smallest and largest restitution e_min, e_max; e_max > 1 means the integrated
    contact created energy (the unstable regime of the discrete oscillator). A collision
    that never ends counts as e = inf."""
    e_err, t_err, e_min, e_max = 0.0, 0.0, math.inf, 0.0
    for ph in phases:
        dt = tc / nsub
        if not guarded:
            e, duration = verlet_collision(u, tc, nsub, edry, ph)
            if not math.isfinite(e):
                return (math.inf,) * 4
            e_err = max(e_err, abs(e / edry - 1.0))
            t_err = max(t_err, abs(duration / tc - 1.0))
            e_min, e_max = min(e_min, e), max(e_max, e)
            continue
        with np.errstate(all="ignore"):
            try:
                out = collide(u, tc=tc, nsub=nsub, edry=edry, gap0=(3 + ph) * u * dt,
                              max_steps=int(max(200, 20 * nsub)), overlap=0.0)
            except Exception:            # lost atoms
                return (math.inf,) * 4
        e = -(out["v"][0, 0] - out["v"][1, 0]) / u
        if out["duration"] is None or not np.isfinite(e):
            return (math.inf,) * 4
        e_err = max(e_err, abs(e / edry - 1.0))
        t_err = max(t_err, abs(out["duration"] / tc - 1.0))
        e_min, e_max = min(e_min, e), max(e_max, e)
    return e_err, t_err, e_min, e_max


# --------------------------------------------------------------------------- paper cases
def paper_case_numbers():
    """Per paper case: dt_p, tau_p, gamma_lub/m_eff and the pre-flight numbers."""
    rows = []
    for name, (tur, *_rest) in FLOCCULATION.items():
        case = load_case(os.path.join(REPO, "cases", f"{name}.toml"))
        n, re = case["fluid"]["grid"], case["fluid"]["Re"]
        dt = 0.5 * (1.0 / n) / (4.0 * TURBULENCE[tur][4])
        eta = TURBULENCE[tur][3]
        plan = plan_contacts(case, dt, re, shear_rate(re, eta), eta)
        nums = {x.name: x.value for x in stability_numbers(case, dt, n, re, eta=eta, plan=plan)}
        dt_p = dt / plan.n_sub
        p = case["particles"]
        pn = particle_numbers(re, p["rho_s"], p["D_p"], dt_p, p["zmin"])
        rows.append(dict(case=name, dt_p=dt_p, tau_p=pn["tau_p"],
                         gamma_over_m=pn["gamma_lub_dt_over_m"] / dt_p,
                         tau_over_dt=nums["tau_p/dt_p"],
                         gamma_dt_over_m=nums["gamma_lub dt_p/m_eff"],
                         tc_over_dt=nums["T_c/dt_p"], n_sub=plan.n_sub,
                         collision_steps=nums["collision steps"]))
    return rows


def mark_cases(ax, xs, ys, names):
    ax.plot(xs, ys, "k*", ms=9, zorder=5, label="paper cases Flo1-15")
    seen = {}
    for x, y, nm in zip(xs, ys, names):
        key = (round(math.log10(x), 2), round(math.log10(y), 2))
        seen.setdefault(key, []).append(nm[3:])
    for (lx, ly), nms in seen.items():
        ax.annotate("Flo" + ",".join(nms), (10**lx, 10**ly), fontsize=6,
                    xytext=(4, 3), textcoords="offset points")


COLORS = {"monotone": "tab:green", "overshoot": "tab:orange", "unstable": "tab:red"}


def draw_map(ax, xs, ys, classes, title):
    for cls, col in COLORS.items():
        sel = [i for i, c in enumerate(classes) if c == cls]
        if sel:
            ax.scatter(np.array(xs)[sel], np.array(ys)[sel], c=col, s=22, marker="s",
                       alpha=0.55, label=f"measured: {cls}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_title(title, fontsize=9)


# --------------------------------------------------------------------------- main
def bisect_boundary(fail, lo, hi, rel=1e-7):
    """Smallest x in [lo, hi] with fail(x) (fail(lo) False, fail(hi) True), geometric."""
    while hi / lo > 1 + rel:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if fail(mid) else (mid, hi)
    return math.sqrt(lo * hi)


def drag_map(out, cases_rows):
    tau = np.logspace(-3, 0, 7)
    dtp = np.logspace(-4, -1, 13)
    rows = []
    for mode in ("explicit", "exact"):
        for t in tau:
            for d in dtp:
                r = drag_ratio(d, t, mode)
                rows.append((mode, d, t, d / t, r, classify(r)))
    # measured boundary of explicit drag: bisection in dt_p at each tau_p that has one
    bnd = []
    for t in tau[:4]:
        crit = bisect_boundary(lambda d: classify(drag_ratio(d, t, "explicit")) == "unstable",
                               1.0 * t, 4.0 * t)
        bnd.append((t, crit))
    exact_fail = [r for r in rows if r[0] == "exact" and r[5] == "unstable"]
    exact_max = max(r[3] for r in rows if r[0] == "exact")
    with open(os.path.join(out, "stability_map_drag.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["drag", "dt_p", "tau_p", "dt_p_over_tau_p", "measured_ratio", "class"])
        w.writerows(rows)
        w.writerow([])
        w.writerow(["explicit_boundary_tau_p", "measured_dt_p_crit", "dt_p_crit_over_tau_p"])
        w.writerows([(t, c, c / t) for t, c in bnd])
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.8), sharey=True)
    for ax, mode in zip(axs, ("explicit", "exact")):
        sel = [r for r in rows if r[0] == mode]
        draw_map(ax, [r[1] for r in sel], [r[2] for r in sel], [r[5] for r in sel],
                 f"drag = \"{mode}\"")
        line = np.logspace(-4.5, 0.5, 10)
        ax.plot(line, line * EXPLICIT_DRAG_LIMIT, "r-", lw=1.5,
                label="analytic: dt_p/tau_p = 2 (pre-flight refuses beyond)")
        ax.plot(line, line, "--", color="tab:orange", lw=1, label="dt_p/tau_p = 1 (overshoot)")
        if mode == "explicit":
            ax.plot([c for _, c in bnd], [t for t, _ in bnd], "kx", ms=8, mew=2,
                    label="measured boundary (bisection)")
        mark_cases(ax, [c["dt_p"] for c in cases_rows], [c["tau_p"] for c in cases_rows],
                   [c["case"] for c in cases_rows])
        ax.set_xlim(5e-5, 0.2)
        ax.set_ylim(5e-4, 2)
        ax.set_xlabel("particle step dt_p [T0]")
    axs[0].set_ylabel("drag response time tau_p [T0]")
    fig.legend(*axs[0].get_legend_handles_labels(), loc="lower center", ncol=4, fontsize=7)
    fig.suptitle("Stokes drag: the slip of a particle relaxing in a uniform flow", fontsize=10)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.savefig(os.path.join(out, "stability_map_drag.png"), dpi=130)
    plt.close(fig)
    ratio_err = max(abs(r[4] - (1 - r[3])) for r in rows
                    if r[0] == "explicit" and math.isfinite(r[4]) and r[3] < 2)
    return dict(boundary=[c / t for t, c in bnd], exact_fail=len(exact_fail),
                exact_max=exact_max, ratio_err=ratio_err)


def lubrication_map(out, cases_rows):
    gm = np.logspace(1, 5, 9)
    dtp = np.logspace(-5, -1, 13)
    rows = []
    for mode in ("explicit", "stable"):
        for g in gm:
            for d in dtp:
                r = lubrication_ratio(d, g, mode)
                rows.append((mode, d, g, g * d, r, classify(r)))
    bnd = []
    for d in (1e-4, 1e-3, 1e-2):
        crit = bisect_boundary(
            lambda g: classify(lubrication_ratio(d, g, "explicit")) == "unstable",
            1.0 / d, 4.0 / d)
        bnd.append((d, crit))
    stable_fail = [r for r in rows if r[0] == "stable" and r[5] == "unstable"]
    g_cluster, n_bonds = cluster_limit(fcc_cluster(0.5 * ZMIN))
    cbnd = []
    for d in (1e-4, 1e-3, 1e-2):
        crit = bisect_boundary(lambda g: cluster_growth(d, g, "explicit") > 1.0 + GROWTH_TOL,
                               0.25 * g_cluster, 2.0, rel=1e-6)
        cbnd.append((d, crit))
    cluster_gs = [0.1, 0.5, 2.0, 20.0, 200.0, 2000.0]
    cluster_stable = [(g, cluster_growth(1e-3, g, "stable")) for g in cluster_gs]
    cluster_explicit = [(g, cluster_growth(1e-3, g, "explicit")) for g in cluster_gs]
    with open(os.path.join(out, "stability_map_lubrication.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["lubrication", "dt_p", "gamma_lub_over_m_eff", "gamma_dt_over_m",
                    "measured_ratio", "class"])
        w.writerows(rows)
        w.writerow([])
        w.writerow(["explicit_boundary_dt_p", "measured_gamma_over_m_crit", "gamma_dt_over_m_crit"])
        w.writerows([(d, c, c * d) for d, c in bnd])
        w.writerow([])
        w.writerow(["cluster13_explicit_boundary_dt_p", "measured_gamma_over_m_crit",
                    "gamma_dt_over_m_crit", "analytic_4_over_lambda_max"])
        w.writerows([(d, c / d, c, g_cluster) for d, c in cbnd])
        w.writerow([])
        w.writerow(["cluster13_gamma_dt_over_m", "growth_stable", "growth_explicit"])
        w.writerows([(g, rs, re) for (g, rs), (_, re) in zip(cluster_stable, cluster_explicit)])
    fig, axs = plt.subplots(1, 2, figsize=(10, 5.0), sharey=True)
    for ax, mode in zip(axs, ("explicit", "stable")):
        sel = [r for r in rows if r[0] == mode]
        draw_map(ax, [r[1] for r in sel], [r[2] for r in sel], [r[5] for r in sel],
                 f"lubrication {mode}")
        line = np.logspace(-5.5, -0.5, 10)
        ax.plot(line, EXPLICIT_LUBRICATION_PAIR_LIMIT / line, "r-", lw=1.5,
                label="analytic: gamma dt_p/m_eff = 2 (isolated pair)")
        ax.plot(line, 1 / line, "--", color="tab:orange", lw=1,
                label="gamma dt_p/m_eff = 1 (reversal)")
        if mode == "explicit":
            ax.plot([d for d, _ in bnd], [c for _, c in bnd], "kx", ms=8, mew=2,
                    label="measured boundary (bisection)")
            ax.plot(line, g_cluster / line, "m-", lw=1.2,
                    label=f"13-sphere cluster: 4/lambda_max = {g_cluster:.3f}")
            ax.plot([d for d, _ in cbnd], [c / d for d, c in cbnd], "m+", ms=10, mew=2,
                    label="13-sphere cluster, measured")
        else:
            g_ok = max(g for g, r in cluster_stable if r <= 1.0 + GROWTH_TOL)
            ax.text(1e-5, 8, f"13-sphere cluster: no growth up to gamma dt_p/m_eff = {g_ok:g} "
                    "(measured)", fontsize=7, color="m")
        mark_cases(ax, [c["dt_p"] for c in cases_rows], [c["gamma_over_m"] for c in cases_rows],
                   [c["case"] for c in cases_rows])
        ax.set_xlim(5e-6, 0.2)
        ax.set_ylim(5, 2e5)
        ax.set_xlabel("particle step dt_p [T0]")
    axs[0].set_ylabel("gamma_lub / m_eff at zeta_min [1/T0]")
    fig.legend(*axs[0].get_legend_handles_labels(), loc="lower center", ncol=4, fontsize=7)
    fig.suptitle("Squeeze lubrication at gap zeta_min/2: an isolated pair (squares), a sphere "
                 "with its 12 fcc neighbours (magenta)", fontsize=10)
    fig.tight_layout(rect=(0, 0.13, 1, 1))
    fig.savefig(os.path.join(out, "stability_map_lubrication.png"), dpi=130)
    plt.close(fig)
    return dict(boundary=[c * d for d, c in bnd], stable_fail=len(stable_fail),
                cluster=g_cluster, bonds=n_bonds, cluster_boundary=[c for _, c in cbnd],
                cluster_stable=cluster_stable)


def contact_map(out, cases_rows):
    steps = [1, 1.25, 1.5, 1.75, 2, 2.25, 2.5, 2.75, 3, 3.5, 4, 5, 6, 8, 10, 12, 15, 20, 30,
             50, 75, 100, 150, 300]
    rows = []
    for integrator, guarded in (("verlet", False), ("pair floc", True)):
        for edry in (0.97, 0.5):
            sel = [(integrator, edry, n) + contact_errors(n, edry, guarded=guarded)
                   for n in steps]
            # discretisation error: against the finest step (Ray's fit itself is off by 1.2%
            # at e_dry = 0.5, docs/pair_floc.md), e_ref = mean restitution at the finest step
            e_ref = 0.5 * (sel[-1][5] + sel[-1][6])
            rows += [r[:5] + (max(abs(r[5] - e_ref), abs(r[6] - e_ref)) / e_ref, r[6])
                     for r in sel]
    with open(os.path.join(out, "stability_map_contact.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["integrator", "edry", "Tc_over_dt_p", "max_rel_restitution_error",
                    "max_rel_duration_error", "max_rel_error_vs_finest_step", "max_restitution"])
        w.writerows(rows)
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.2), sharex=True)
    for integrator, lw in (("verlet", 1.6), ("pair floc", 0.9)):
        for edry, mk, col in ((0.97, "o-", "tab:blue"), (0.5, "s--", "tab:orange")):
            sel = [r for r in rows if r[0] == integrator and r[1] == edry]
            n = np.array([r[2] for r in sel], dtype=float)
            kw = dict(color=col if integrator == "verlet" else "k", ms=4 if lw > 1 else 2, lw=lw,
                      label=f"{integrator}, e_dry = {edry}")
            axs[0].loglog(n, np.clip([r[3] for r in sel], 1e-6, 1e2), mk, **kw)
            axs[1].loglog(n, np.clip([r[4] for r in sel], 1e-6, 1e2), mk, **kw)
            gain = [(r[2], r[3]) for r in sel if r[6] > 1.0]
            if gain:
                axs[0].plot(*zip(*gain), "rx", ms=8, mew=2,
                            label=f"energy gain e > 1 ({integrator}, e_dry {edry})")
    tcs = sorted({round(c["tc_over_dt"], 6) for c in cases_rows})
    for ax in axs:
        ax.axvline(contact_stability_steps(0.97), color="r", lw=1.5,
                   label=f"analytic: omega_max dt_p = 2 ({contact_stability_steps(0.97):.2f})")
        ax.axvline(MIN_CONTACT_STEPS, color="k", ls="--", lw=1,
                   label=f"pair floc's floor: {MIN_CONTACT_STEPS:g} steps")
        for t in tcs:
            ax.axvline(t, color="k", ls=":", lw=1.5, label=f"paper Flo1-15: {t:g}")
        ax.set_xlabel("steps per contact T_c/dt_p")
    axs[0].axhline(0.01, color="gray", lw=0.8)
    axs[0].set_ylabel("max relative restitution error (5 impact phases)")
    axs[1].set_ylabel("max |duration/T_c - 1|")
    axs[0].legend(fontsize=5.5)
    fig.suptitle("Dry head-on contact (Hertz + dashpot calibrated per collision), u_in = 0.01: "
                 "velocity Verlet unguarded, and pair floc", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "stability_map_contact.png"), dpi=130)
    plt.close(fig)

    def resolved_from(integrator, edry, tol, col):
        """Smallest T_c/dt_p from which on every larger one has error < tol."""
        sel = [r for r in rows if r[0] == integrator and r[1] == edry]
        ok = [r[2] for i, r in enumerate(sel) if all(s[col] < tol for s in sel[i:])]
        return ok[0] if ok else math.nan

    def gain_up_to(integrator, edry):
        sel = [r[2] for r in rows if r[0] == integrator and r[1] == edry and r[6] > 1.0]
        return max(sel) if sel else math.nan
    return dict(e1=resolved_from("verlet", 0.97, 0.01, 3),
                e1_05=resolved_from("verlet", 0.5, 0.01, 5),
                t5=resolved_from("verlet", 0.97, 0.05, 4), gain=gain_up_to("verlet", 0.97),
                gain05=gain_up_to("verlet", 0.5), gain_floc=gain_up_to("pair floc", 0.97),
                e_floc=max(r[3] for r in rows if r[0] == "pair floc" and r[1] == 0.97),
                at=[r for r in rows if r[2] in (2, 10, 150)])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=os.path.join(REPO, "docs"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    t0 = time.perf_counter()
    cases_rows = paper_case_numbers()
    with open(os.path.join(args.out, "stability_map_cases.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(cases_rows[0]))
        w.writeheader()
        w.writerows(cases_rows)
    drag = drag_map(args.out, cases_rows)
    t1 = time.perf_counter()
    lub = lubrication_map(args.out, cases_rows)
    t2 = time.perf_counter()
    con = contact_map(args.out, cases_rows)
    t3 = time.perf_counter()

    print("paper cases (dt = 0.5 h / (4 u_rms), 128^3, dt_p = dt/n_sub, T_c = 10 dt):")
    print(f"  {'case':6s} {'n_sub':>5s} {'dt_p':>9s} {'tau_p/dt_p':>11s} {'gamma dt_p/m_eff':>17s} "
          f"{'T_c/dt_p':>9s} {'collision':>9s}  explicit lubrication")
    for c in cases_rows:
        verdict = "UNSTABLE" if c["gamma_dt_over_m"] > EXPLICIT_LUBRICATION_PAIR_LIMIT else (
            "reverses g_n" if c["gamma_dt_over_m"] > 1 else "ok")
        print(f"  {c['case']:6s} {c['n_sub']:5d} {c['dt_p']:9.3g} {c['tau_over_dt']:11.3g} "
              f"{c['gamma_dt_over_m']:17.3g} {c['tc_over_dt']:9.3g} {c['collision_steps']:9.3g}"
              f"  {verdict}")
    print()

    def row(term, analytic, measured, seconds=None):
        print(f"{term:12s} {analytic:30s} {measured:40s}" + (
            f" {seconds:5.1f} s" if seconds is not None else ""))
    fmt = lambda xs, d: ", ".join(f"{x:.{d}f}" for x in xs)       # noqa: E731
    row("term", "analytic limit", "measured")
    row("drag expl.", "dt_p/tau_p <= 2", "dt_p/tau_p = " + fmt(drag["boundary"], 7), t1 - t0)
    row("", "r = 1 - dt_p/tau_p", f"max |r - (1 - dt_p/tau_p)| = {drag['ratio_err']:.1e}")
    row("drag exact", "none", f"{drag['exact_fail']} unstable up to dt_p/tau_p = "
        f"{drag['exact_max']:.0f}")
    row("lub. expl.", "gamma dt_p/m_eff <= 2", "gamma dt_p/m_eff = " + fmt(lub["boundary"], 7),
        t2 - t1)
    row("", f"13-sphere cluster: {lub['cluster']:.6f}",
        "gamma dt_p/m_eff = " + fmt(lub["cluster_boundary"], 6))
    row("lub. stable", "none", f"{lub['stable_fail']} unstable on the map (pair)")
    row("", "13-sphere cluster: none", "growth over 1000 steps <= %.1g up to %g" % (
        max(r for _, r in lub["cluster_stable"]), max(g for g, _ in lub["cluster_stable"])))
    row("contact", f"T_c/dt_p > {contact_stability_steps(0.97):.2f} (Verlet)",
        f"e > 1 (energy gain) up to T_c/dt_p = {con['gain']:g}", t3 - t2)
    row("", f"e_dry 0.5: {contact_stability_steps(0.5):.2f}",
        f"e_dry 0.5: e > 1 up to {con['gain05']:g}")
    row("", f"pre-flight: T_c/dt_p >= {MIN_CONTACT_STEPS:g}",
        f"|e/e_dry - 1| < 1% from T_c/dt_p = {con['e1']:g}")
    row("", "", f"e_dry 0.5: 1% of the finest step from {con['e1_05']:g}")
    row("", "", f"|T/T_c - 1| < 5% from {con['t5']:g}")
    gain_floc = "never" if math.isnan(con["gain_floc"]) else f"up to {con['gain_floc']:g}"
    row("", "pair floc (guarded)", f"e > 1 {gain_floc}; |e/e_dry - 1| <= "
        f"{con['e_floc']:.3g} at every T_c/dt_p")
    for r in con["at"]:
        print(f"    {r[0]:9s} e_dry {r[1]:4.2f}, T_c/dt_p = {r[2]:3g}: |e/e_dry - 1| <= "
              f"{r[3]:.3g} ({r[5]:.3g} against the finest step), |T/T_c - 1| <= {r[4]:.3g}, "
              f"max e {r[6]:.3g}")
    print(f"wrote {args.out}/stability_map_{{drag,lubrication,contact,cases}}.csv and .png "
          f"({t3 - t0:.0f} s)")


if __name__ == "__main__":
    main()
