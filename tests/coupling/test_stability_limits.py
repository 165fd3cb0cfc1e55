"""The analytic stability limits of the particle-side terms (derived in the
docstrings below and in docs/stability_maps.md), pinned by short runs, and the pre-flight refusing exactly the
combinations beyond them. The maps around these limits: benchmarks/stability_maps.py,
docs/stability_maps.md.

Velocity Verlet applies a velocity-linear force F = -gamma x (x a slip or a relative
velocity) on the half-step velocities, so x_{k+1/2} = r x_{k-1/2} with r = 1 - gamma dt/m
for the explicit force (forward Euler: unstable for gamma dt/m > 2), r = exp(-gamma dt/m)
for the exact drag and r = 1/(1 + gamma dt/m) for the implicit (backward Euler) lubrication.
The full-step velocities LAMMPS reports follow the same ratio after the first step.
"""
import math
import os

import numpy as np
import pytest
from mpi4py import MPI

from coupler.coupling.preflight import EXPLICIT_LUBRICATION_LIMIT, PreflightError
from coupler.runs.coupled import run_case
from coupler.particles.collisions import collide
from coupler.particles.drag_system import DragParticles
from coupler.particles.floc_system import FlocPairStyle, build_spheres, gather_by_id
from coupler.particles.lammps_instance import new_lammps

D_P, RHO_S, ZMIN, RE = 0.008, 2.65, 0.0015, 5000.0     # the paper's Flo9 particles
CO_FLO9 = 1.2e-7
M_P = math.pi * RHO_S * D_P**3 / 6.0
TAU_P = RHO_S * D_P**2 * RE / 18.0                       # Stokes response time
# squeeze resistance at the roughness over the reduced mass of equal spheres (Cox 1967):
# gamma = 6 pi mu R_eff^2 / zeta_min, R_eff = D_p/4, zeta_min = zmin D_p, m_eff = m_p/2
GAMMA_OVER_M = 6.0 * math.pi / RE * (D_P / 4.0) ** 2 / (ZMIN * D_P) / (M_P / 2.0)


def ratios(series):
    """Per-step ratios x_{k+1}/x_k after the first (half-kick) step."""
    s = np.asarray(series)
    with np.errstate(invalid="ignore", divide="ignore"):      # 0/0 once decayed to zero
        return s[2:] / s[1:-1]


def drag_slip(h, drag, steps=40, U=1e-9):
    """Slip v - U of a particle released at rest in a uniform flow U, at every particle step
    dt_p = h tau_p. Two particles far apart: a lone atom loses the fix-external force at the
    first setup (docs/stability_maps.md)."""
    dt_p = h * TAU_P
    lmp = new_lammps()
    part = DragParticles(lmp, FlocPairStyle(mu=1 / RE, tc=150 * dt_p, lubrication="off"),
                         D_P, RHO_S, 1 / RE, 1, drag=drag)
    part.create(np.array([[0.25, 0.5, 0.5], [0.75, 0.5, 0.5]]), dt_p)
    part.set_fluid_velocity(np.full((2, 3), [U, 0.0, 0.0]), dt_p)
    w = [-U]
    for _ in range(steps):
        part.advance(1)
        w.append(part.gather("v")[0, 0] - U)
    lmp.close()
    return np.array(w)


@pytest.mark.parametrize("h", [1.9, 2.1])
def test_explicit_drag_growth_factor_is_one_minus_dt_over_tau(h):
    w = drag_slip(h, "explicit")
    # the recurrence is exact up to round-off of the velocity updates (~1e-15 per step)
    np.testing.assert_allclose(ratios(w), 1.0 - h, rtol=0, atol=1e-9)
    if h < 2:      # |r| = 0.9: decays (with a sign flip every step)
        assert abs(w[-1]) < 0.02 * abs(w[1])
    else:          # |r| = 1.1: 1.1^39 = 41-fold growth
        assert abs(w[-1]) > 30 * abs(w[1])


@pytest.mark.parametrize("h", [2.1, 20.0])
def test_exact_drag_decays_beyond_the_explicit_limit(h):
    w = drag_slip(h, "exact", steps=4)
    r = ratios(w)
    r = r[np.abs(w[1:-1]) > 1e-6 * abs(w[0])]            # before round-off is reached
    assert r.size >= 1
    # w ~ exp(-20) U is a difference of numbers ~U: relative round-off ~1e-16/exp(-20)
    np.testing.assert_allclose(r, math.exp(-h), rtol=1e-6)


def pair_relative_velocity(g_dt_over_m, mode, steps=40):
    """Relative normal velocity, per step, of two Flo9 spheres at surface gap zeta_min/2
    (squeeze resistance held at its zeta_min value) approaching slowly, with the particle
    step chosen so that gamma_lub dt_p / m_eff = g_dt_over_m. The relative velocity is tiny
    so that even a 1e12-fold growth leaves the gap in place."""
    dt_p = g_dt_over_m / GAMMA_OVER_M
    gap = 0.5 * ZMIN * D_P
    g0 = 1e-20 * gap / dt_p
    pair = FlocPairStyle(mu=1 / RE, tc=150 * dt_p, lubrication=mode, lubtangential=False)
    lmp = new_lammps()
    build_spheres(lmp, [[0.5, 0.5, 0.5], [0.5 + D_P + gap, 0.5, 0.5]], D_P, RHO_S, pair, dt_p,
                  v=[[0.5 * g0, 0, 0], [-0.5 * g0, 0, 0]], skin=0.5 * D_P)
    lmp.command("run 0")
    g = [g0]
    for _ in range(steps):
        lmp.command("run 1 pre no post no")
        v = gather_by_id(lmp, "v")
        g.append(v[0, 0] - v[1, 0])
    lmp.close()
    return np.array(g)


@pytest.mark.parametrize("G", [1.9, 2.1])
def test_explicit_lubrication_limit_is_two(G):
    g = pair_relative_velocity(G, "explicit")
    np.testing.assert_allclose(ratios(g), 1.0 - G, rtol=0, atol=1e-9)
    if G < 2:
        assert abs(g[-1]) < 0.02 * abs(g[1])
    else:
        assert abs(g[-1]) > 30 * abs(g[1])


def test_stable_lubrication_holds_far_beyond_the_explicit_limit():
    """gamma dt_p/m_eff = 20 (the paper's Flo1-5 have 19): the implicit squeeze force keeps
    1/(1 + 20) of the relative velocity per step, never a reversal."""
    g = pair_relative_velocity(20.0, "stable", steps=6)
    assert np.all(np.isfinite(g))
    np.testing.assert_allclose(ratios(g)[:3], 1.0 / 21.0, rtol=1e-3)
    assert np.all(g[1:] * g[0] > 0)


def fcc_cluster_and_limit():
    """A sphere and its 12 fcc neighbours at gap zeta_min/2 (36 bonds), and the analytic limit
    of explicit squeeze lubrication there: the update v <- v - (gamma dt/m) K v, K the bond
    Laplacian of the normal projections, is stable for
    (gamma dt/m) lambda_max(K) <= 2, i.e. gamma dt/m_eff <= 4/lambda_max (pair: 4/2 = 2)."""
    s = D_P * (1 + 0.5 * ZMIN) / math.sqrt(2)
    shell = [(a, b, 0) for a in (-s, s) for b in (-s, s)]
    shell += [(a, 0, b) for a in (-s, s) for b in (-s, s)]
    shell += [(0, a, b) for a in (-s, s) for b in (-s, s)]
    x = np.array([(0.0, 0.0, 0.0)] + shell) + 0.5
    k = np.zeros((39, 39))
    for i in range(13):
        for j in range(i + 1, 13):
            r = x[i] - x[j]
            if np.linalg.norm(r) < 1.1 * D_P:
                p = np.outer(r, r) / (r @ r)
                for a, b, sign in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
                    k[3 * a:3 * a + 3, 3 * b:3 * b + 3] += sign * p
    return x, k, 4.0 / np.linalg.eigvalsh(k).max()


def cluster_growth(g_dt_over_m, mode, steps=100):
    """|v(2 steps)| / |v(steps)| of the cluster from tiny velocities in the range of K (no
    rigid-body or gap-preserving motion, which lubrication does not damp; only its round-off
    residue, which holds a decayed ratio at 1 + O(1e-16))."""
    x, k, _ = fcc_cluster_and_limit()
    dt_p = g_dt_over_m / GAMMA_OVER_M
    v = k @ np.random.default_rng(1).standard_normal(39)
    pair = FlocPairStyle(mu=1 / RE, tc=150 * dt_p, lubrication=mode, lubtangential=False)
    lmp = new_lammps()
    build_spheres(lmp, x, D_P, RHO_S, pair, dt_p, v=1e-20 * v.reshape(13, 3) / np.abs(v).max(),
                  skin=0.5 * D_P)
    norms = []
    for run in ("run 0", f"run {steps} pre no post no", f"run {steps} pre no post no"):
        lmp.command(run)
        norms.append(np.linalg.norm(gather_by_id(lmp, "v")))
    lmp.close()
    return norms[2] / norms[1]


def test_explicit_lubrication_limit_in_a_compact_floc():
    """In a sphere with 12 close neighbours the explicit limit drops from 2 to
    4/lambda_max = 0.729: stable at 0.95 of it, growing at 1.05 of it (|1 - 1.05 x 2| = 1.1
    per step: 1e4 over 100 steps, still far from moving the spheres)."""
    _, _, limit = fcc_cluster_and_limit()
    assert limit == pytest.approx(0.7289, abs=1e-4)
    assert cluster_growth(0.95 * limit, "explicit") <= 1.0 + 1e-9
    assert cluster_growth(1.05 * limit, "explicit") > 1e3


def test_stable_lubrication_holds_in_a_compact_floc():
    """The stable scheme at Flo1-5's gamma dt_p/m_eff = 19, and at 1.9 (within an isolated
    pair's explicit limit) where the explicit update blows up in the cluster."""
    assert cluster_growth(19.0, "stable") <= 1.0 + 1e-9
    assert cluster_growth(1.9, "stable") <= 1.0 + 1e-9
    with np.errstate(all="ignore"):
        try:
            grew = cluster_growth(1.9, "explicit", steps=20) > 1e3
        except Exception:                      # lost atoms: blown up
            grew = True
    assert grew


def restitution_over_phases(steps_per_contact, edry=0.97, u=0.01, tc=0.015):
    """Restitution e = -u_n,after/u_n,before of dry head-on collisions at T_c/dt_p =
    steps_per_contact for five phases of the first overlap within a step, and durations."""
    es, ts = [], []
    for phase in (0.1, 0.3, 0.5, 0.7, 0.9):
        dt = tc / steps_per_contact
        out = collide(u, tc=tc, nsub=steps_per_contact, edry=edry, gap0=(3 + phase) * u * dt,
                      max_steps=int(max(200, 20 * steps_per_contact)))
        es.append(-(out["v"][0, 0] - out["v"][1, 0]) / u)
        ts.append(out["duration"] / tc)
    return np.array(es), np.array(ts)


@pytest.mark.parametrize("steps", [10, 15, 150])
def test_resolved_contacts_keep_restitution(steps):
    """T_c/dt_p >= 10 (the pre-flight limit): restitution within 1% of e_dry and duration
    within 2% of T_c for every impact phase. Velocity Verlet is second order, its error
    ~ (omega_max dt_p)^2 with omega_max T_c = 4.03 (Hertz at the largest overlap): 0.16 at
    10 steps; measured 0.27% (e) and 0.7% (duration) there, so 1% / 2% leave a factor ~3
    (benchmarks/stability_maps.py, docs/stability_map_contact.csv)."""
    e, t = restitution_over_phases(steps)
    np.testing.assert_allclose(e, 0.97, rtol=0.01)
    np.testing.assert_allclose(t, 1.0, atol=0.02)


def test_unresolved_contacts_are_lengthened_to_ten_steps():
    """T_c/dt_p = 2 is the analytic limit omega_max dt_p = 2 of the Hertz oscillator, where
    velocity Verlet creates energy (e > 1; benchmarks/stability_maps.py charted it before the
    guard). Pair floc softens every contact whose collision would take fewer than 10 steps,
    so the requested T_c of 2 steps becomes 10 and the restitution stays within 1%."""
    e, t = restitution_over_phases(2)
    np.testing.assert_allclose(e, 0.97, rtol=0.01)
    np.testing.assert_allclose(t, 5.0, rtol=0.02)          # 10 steps of T_c/2


# --------------------------------------------------------------------------- pre-flight
def frozen_case(path, particles, coupling):
    """A small uniform-flow case (no fluid solver): 10 particles, 3 fluid steps, no output."""
    p = {"N": 10, "rho_s": RHO_S, "Co": 0.0, **particles}
    c = {"flow": "uniform", "flow_amplitude": 0.01, "flow_Re": RE, "flow_grid": 16,
         "dump_every": 0.0, "checkpoint_every": 0.0, **coupling}
    c.setdefault("duration", 3 * c["flow_dt"])
    fmt = lambda v: f'"{v}"' if isinstance(v, str) else repr(v)      # noqa: E731
    lines = ["[case]", f'name = "{os.path.basename(str(path))[:-5]}"', "[particles]"]
    lines += [f"{k} = {fmt(v)}" for k, v in p.items()] + ["[coupling]"]
    lines += [f"{k} = {fmt(v)}" for k, v in c.items()]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def run_or_refusal(tmp_path, name, particles, coupling):
    """None if the case ran to its end, else the pre-flight's message."""
    case = frozen_case(tmp_path / f"{name}.toml", particles, coupling)
    try:
        summary = run_case(case, str(tmp_path / name), MPI.COMM_WORLD, quiet=True)
    except PreflightError as exc:
        return str(exc)
    assert summary["fluid_steps"] == 3
    return None


def test_preflight_refuses_explicit_drag_beyond_dt_p_2_tau_p(tmp_path):
    # n_sub = 2, T_c = 20 dt_p, so only the drag is at stake
    for ratio, refused in ((0.45, True), (0.55, False)):
        dt_p = TAU_P / ratio
        msg = run_or_refusal(tmp_path, f"drag{ratio}", {}, {
            "drag": "explicit", "flow_dt": 2 * dt_p, "n_sub": 2, "T_c": 20 * dt_p})
        if refused:
            assert msg is not None and f"tau_p/dt_p = {ratio:g} violates >= 0.5 (explicit)" in msg
        else:
            assert msg is None
    # the default exact drag has no such limit
    assert run_or_refusal(tmp_path, "exact", {}, {
        "flow_dt": 2 * TAU_P / 0.45, "n_sub": 2, "T_c": 40 * TAU_P / 0.45}) is None


def test_preflight_refuses_explicit_lubrication_beyond_the_floc_limit(tmp_path):
    """The pre-flight refuses explicit lubrication beyond the compact-floc limit 0.7289
    (test_explicit_lubrication_cluster_boundary), below the isolated pair's 2."""
    assert EXPLICIT_LUBRICATION_LIMIT == pytest.approx(fcc_cluster_and_limit()[2], abs=1e-4)
    for g, refused in ((0.75, True), (0.70, False)):
        dt_p = g / GAMMA_OVER_M
        msg = run_or_refusal(tmp_path, f"lub{g}", {"lubrication": "explicit"},
                             {"flow_dt": 15 * dt_p, "n_sub": 15})
        if refused:
            assert msg is not None
            assert f"gamma_lub dt_p/m_eff = {g:g} violates <= 0.7289 (explicit lubrication" in msg
        else:
            assert msg is None
    # stable lubrication at the same step as Flo1-5 (gamma dt_p/m_eff = 19) is accepted
    assert run_or_refusal(tmp_path, "stable", {}, {"flow_dt": 15 * 19 / GAMMA_OVER_M,
                                                   "n_sub": 15}) is None


def test_preflight_refuses_fewer_than_ten_steps_per_contact(tmp_path):
    dt_p = 0.003
    for steps, refused in ((9.5, True), (10.5, False)):
        msg = run_or_refusal(tmp_path, f"tc{steps}", {},
                             {"flow_dt": 15 * dt_p, "n_sub": 15, "T_c": steps * dt_p})
        if refused:
            assert msg is not None and f"T_c/dt_p = {steps:g} violates >= 10" in msg
        else:
            assert msg is None


def test_preflight_plans_substeps_for_the_shortest_collision(tmp_path):
    """Rigid contacts are stiffer than Biegert et al.'s: the pre-flight sizes them for the
    design impact speed (here the frozen Taylor-Green flow's G D_p = A k D_p) and picks the
    smallest n_sub >= 15 whose step resolves that collision by 10 steps; an explicit n_sub
    below it is refused with the number it needs."""
    from coupler.config import load_case
    from coupler.coupling import preflight
    from coupler.particles import contact_model

    amplitude, dt = 1.0, 0.05
    path = frozen_case(tmp_path / "tg.toml", {"Co": CO_FLO9},
                       {"flow": "taylor_green", "flow_amplitude": amplitude, "flow_dt": dt})
    case = load_case(path, require=("particles", "coupling"))
    g = amplitude * 2 * math.pi
    plan = preflight.plan_contacts(case, dt, RE, g, None)
    u = g * D_P
    assert plan.u_design == pytest.approx(u, rel=1e-12)
    # Hertz impact with a 1% peak overlap: duration 0.01 D / (1.0934 u t*/T_c)
    tstar_per_tc = contact_model.ray_fit(0.97)[1]
    assert plan.shortest == pytest.approx(0.01 * D_P / (1.25 ** 0.4 * u) / tstar_per_tc, rel=1e-9)
    assert plan.n_sub_needed == math.ceil(10 * dt / plan.shortest)
    assert plan.n_sub == max(15, plan.n_sub_needed) > 15
    msg = run_or_refusal(tmp_path, "tg_nsub", {"Co": CO_FLO9},
                         {"flow": "taylor_green", "flow_amplitude": amplitude, "flow_dt": dt,
                          "n_sub": 15})
    assert msg is not None and "collision steps" in msg
    assert f"n_sub >= {plan.n_sub_needed} resolves it" in msg
    assert run_or_refusal(tmp_path, "tg_auto", {"Co": CO_FLO9},
                          {"flow": "taylor_green", "flow_amplitude": amplitude,
                           "flow_dt": dt}) is None


def test_preflight_static_overlap_at_co(tmp_path):
    """The pre-flight's overlap under F = Co: Hertz's (Co/k_n)^(2/3) with the slow-contact
    stiffness -- 1.6 D_p with the paper's calibration (k_n = 8e-5 from u_crit = 0.42 and
    T_c = 10 dt = 0.44: the Hertz law far outside its range; the loads of a flocculating run
    sink such contacts by 0.4-0.9 D_p), below the 1% bound with rigid contacts (k_n >=
    F_ref / (0.01 D_p)^1.5, F_ref >= Co)."""
    from coupler.config import load_case
    from coupler.coupling import preflight

    dt = 0.044                                 # Flo9's fluid step at 128^3
    for contact, low, high in (("paper", 1.5, 1.8), ("rigid", 0.005, 0.01)):
        path = frozen_case(tmp_path / f"{contact}.toml", {"Co": CO_FLO9, "contact": contact},
                           {"flow_dt": dt})
        case = load_case(path, require=("particles", "coupling"))
        plan = preflight.plan_contacts(case, dt, RE, 0.62, 0.018)
        assert low <= plan.overlap_at_co <= high
