"""Stability numbers of a coupled run, checked before it starts (docs/stability_maps.md,
"Stability facts"). One place for the limits; `coupler run` and `coupler plan` use it.

Numbers, for a particle step dt_p = dt / n_sub:

* ``CFL``                      fluid Courant number of the adaptive step (<= 0.5 by design)
* ``tau_p/dt_p``               drag response time tau_p = rho_s D_p^2 Re / 18 per particle step;
                               the default drag is integrated exactly (exponential), so this
                               sets accuracy, not stability; explicit drag needs >= 0.5
* ``gamma_lub dt_p/m_eff``     squeeze resistance at the roughness, gamma = 6 pi mu R_eff^2 /
                               zeta_min, R_eff = D_p/4, m_eff = m_p/2: explicit lubrication
                               is unstable above 2 for a pair and above 0.729 in a compact
                               floc (stable lubrication holds at any value)
* ``T_c/dt_p``                 steps of the longest contact (paper: 150); below 10 a
                               collision is not resolved
* ``collision steps``          steps of the shortest contact to expect: rigid contacts
                               (``contact = "rigid"``) are stiffer than Biegert et al.'s
                               calibration and last less than T_c; at the design impact speed
                               (:func:`design_impact_speed`) a collision must still take >= 10
                               steps. ``n_sub`` (default: automatic) is chosen for that.
* ``overlap at F = Co``        static overlap (fraction of D_p) of a slow contact pressed by the
                               cohesive force: 0.4-0.9 with the paper's calibration alone
* ``D_p/h``                    particle diameter over grid spacing: volume averaging needs >= 1
* ``k_max eta``                resolution of the turbulence (2/3 rule), when eta is known
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..particles import contact_model

# Forward Euler on the squeeze force: an isolated pair is stable for gamma dt/m_eff <= 2; a
# sphere with its 12 close-packed neighbours (every bond at the roughness) only for
# gamma dt/m_eff <= 4/lambda_max of the cluster's bond matrix = 0.7289 (measured and derived
# in benchmarks/stability_maps.py). Cohesive suspensions form such flocs, so the pre-flight
# uses the floc limit.
EXPLICIT_LUBRICATION_PAIR_LIMIT = 2.0
EXPLICIT_LUBRICATION_LIMIT = 0.7289
MIN_CONTACT_STEPS = contact_model.MIN_CONTACT_STEPS   # steps per resolved collision
PAPER_SUBSTEPS = 15                  # the paper's n_sub, the smallest automatic choice
MIN_DRAG_STEPS = 2.0                 # tau_p / dt_p below which the drag's time dependence is lost
EXPLICIT_DRAG_LIMIT = 0.5            # tau_p / dt_p below which forward-Euler drag is unstable


class PreflightError(ValueError):
    """A combination of parameters known to fail; the message names the number and limit."""


@dataclass
class Number:
    name: str
    value: float
    limit: str
    status: str       # "ok", "warn" or "fail"
    note: str

    def line(self) -> str:
        return f"  {self.name:24s} {self.value:12.4g}   {self.limit:18s} {self.status:4s}  {self.note}"


def particle_numbers(re: float, rho_s: float, d_p: float, dt_p: float, zmin: float) -> dict:
    """tau_p (T0), m_p, m_eff and gamma_lub dt_p / m_eff of equal spheres."""
    mu = 1.0 / re
    m_p = math.pi * rho_s * d_p**3 / 6.0
    m_eff = m_p / 2.0
    gamma = 6.0 * math.pi * mu * (d_p / 4.0) ** 2 / (zmin * d_p)
    return {"tau_p": rho_s * d_p**2 * re / 18.0, "m_p": m_p, "m_eff": m_eff,
            "gamma_lub_dt_over_m": gamma * dt_p / m_eff}


def shear_rate(re: float, eta: float | None, frozen_rate: float | None = None) -> float:
    """Velocity gradient G (1/T0) of the carrier flow: 1/(Re eta^2) for turbulence (the
    paper's G), the frozen flow's largest gradient otherwise (0 for a uniform flow)."""
    if eta is not None:
        return 1.0 / (re * eta**2)
    return frozen_rate or 0.0


def reference_load(case, re: float, g: float) -> float:
    """Sustained load (force units) of the stiffness floor of rigid contacts: the case's
    ``contact_load``, else Co plus the strain-rate drag pulling a doublet apart,
    3 pi mu D_p (G D_p / 2)."""
    p = case["particles"]
    if p["contact_load"] is not None:
        return p["contact_load"]
    return p["Co"] + 3.0 * math.pi * p["D_p"] / re * g * p["D_p"] / 2.0


def design_impact_speed(case, re: float, g: float, eta: float | None, f_ref: float) -> float:
    """Fastest impact (U0) the contacts are sized for: the flow's relative velocity across a
    diameter, G D_p + u_eta min(1, St_eta) (u_eta = G eta, St_eta = tau_p G), and, with
    lubrication, the speed at which the reference load squeezes a pair through the roughness
    gap, F_ref / (6 pi mu R_eff^2 / zeta_min). The run reports the fastest impact it met
    (summary.json); faster ones are softened to stay resolved."""
    p = case["particles"]
    tau_p = p["rho_s"] * p["D_p"] ** 2 * re / 18.0
    u = g * p["D_p"]
    if eta is not None:
        u += g * eta * min(1.0, tau_p * g)
    if p["lubrication"] != "off":
        gamma = 6.0 * math.pi / re * (p["D_p"] / 4.0) ** 2 / (p["zmin"] * p["D_p"])
        u = max(u, f_ref / gamma)
    return u


@dataclass
class ContactPlan:
    """How contacts will be calibrated and resolved (see the module docstring)."""
    model: str            # "rigid" or "paper"
    t_c: float            # T_c (T0), the longest contact
    f_ref: float          # reference load of the static floor (0 for the paper's model)
    u_design: float       # design impact speed (U0)
    shortest: float       # duration (T0) of a collision at u_design
    n_sub: int            # particle substeps per fluid step
    n_sub_needed: int     # fewest substeps resolving the collision at u_design
    overlap_at_co: float  # static overlap under F = Co of a slow contact (fraction of D_p)


def plan_contacts(case, dt: float, re: float, g: float, eta: float | None,
                  t_c: float | None = None) -> ContactPlan:
    """The contact model of a coupled case at fluid step ``dt``: its stiffness floor, the
    shortest collision to expect and the particle substeps ``n_sub`` (the case's, or the
    smallest >= 15 that resolves that collision by MIN_CONTACT_STEPS steps)."""
    p, c = case["particles"], case["coupling"]
    t_c = t_c if t_c is not None else (c["T_c"] if c["T_c"] is not None else 10.0 * dt)
    rigid = p["contact"] == "rigid"
    f_ref = reference_load(case, re, g) if rigid else 0.0
    m_eff = math.pi * p["rho_s"] * p["D_p"] ** 3 / 12.0
    u = design_impact_speed(case, re, g, eta, f_ref)
    common = dict(m_eff=m_eff, d_mean=p["D_p"], t_c=t_c, dt=0.0, mu=1.0 / re, rho_p=p["rho_s"],
                  e_dry=p["edry"], overlap=p["overlap"] if rigid else 0.0, f_ref=f_ref)
    k = contact_model.calibrate(u_in=u, **common).k_n
    shortest = contact_model.duration(m_eff, u, k, p["edry"])
    needed = max(1, math.ceil(MIN_CONTACT_STEPS * dt / shortest - 1e-9))
    n_sub = c["n_sub"] if c["n_sub"] is not None else max(PAPER_SUBSTEPS, needed)
    k_slow = contact_model.calibrate(u_in=0.0, **common).k_n
    overlap_co = contact_model.static_overlap(p["Co"], k_slow) / p["D_p"] if p["Co"] > 0 else 0.0
    return ContactPlan(p["contact"], t_c, f_ref, u, shortest, n_sub, needed, overlap_co)


def stability_numbers(case, dt: float, n_grid: int, re: float, cfl: float | None = None,
                      eta: float | None = None, plan: ContactPlan | None = None) -> list[Number]:
    """The numbers of the module docstring for a validated coupled case at fluid step dt
    (``plan``: the contacts' plan, default :func:`plan_contacts` for a quiescent flow)."""
    p, c = case["particles"], case["coupling"]
    plan = plan or plan_contacts(case, dt, re, shear_rate(re, eta), eta)
    dt_p = dt / plan.n_sub
    t_c = plan.t_c
    pn = particle_numbers(re, p["rho_s"], p["D_p"], dt_p, p["zmin"])
    h = 1.0 / n_grid
    out = []
    if cfl is not None:
        out.append(Number("CFL", cfl, "<= 0.5", "ok" if cfl <= 0.5 + 1e-12 else "fail",
                          "fluid step"))
    r = pn["tau_p"] / dt_p
    if c["drag"] == "explicit":
        out.append(Number("tau_p/dt_p", r, f">= {EXPLICIT_DRAG_LIMIT:g} (explicit)",
                          "ok" if r >= EXPLICIT_DRAG_LIMIT else "fail",
                          "explicit drag: forward Euler"))
    else:
        out.append(Number("tau_p/dt_p", r, f">= {MIN_DRAG_STEPS:g}",
                          "ok" if r >= MIN_DRAG_STEPS else "warn",
                          "drag integrated exactly; accuracy of the sampled u_f history"))
    g = pn["gamma_lub_dt_over_m"]
    if p["lubrication"] == "explicit":
        status = "ok" if g <= EXPLICIT_LUBRICATION_LIMIT else "fail"
        limit, note = f"<= {EXPLICIT_LUBRICATION_LIMIT:g}", "explicit lubrication" + (
            " (a compact floc; an isolated pair holds to 2)" if status == "fail" else "")
    else:
        status, limit = "ok", "none (implicit)"
        note = (f"lubrication {p['lubrication']} (explicit would need <= "
                f"{EXPLICIT_LUBRICATION_LIMIT:g})")
    out.append(Number("gamma_lub dt_p/m_eff", g, limit, status, note))
    r = t_c / dt_p
    out.append(Number("T_c/dt_p", r, f">= {MIN_CONTACT_STEPS:g}",
                      "ok" if r >= MIN_CONTACT_STEPS else "fail",
                      "steps of the longest contact (paper 150)"))
    r = plan.shortest / dt_p
    out.append(Number("collision steps", r, f">= {MIN_CONTACT_STEPS:g}",
                      "ok" if r >= MIN_CONTACT_STEPS - 1e-9 else "fail",
                      f"impact at {plan.u_design:.3g} U0 ({plan.model} contacts); "
                      + (f"n_sub >= {plan.n_sub_needed} resolves it" if r < MIN_CONTACT_STEPS
                         else f"n_sub = {plan.n_sub}")))
    if p["Co"] > 0:
        out.append(Number("overlap at F = Co", plan.overlap_at_co, "(fraction of D_p)",
                          "ok" if plan.overlap_at_co <= 0.05 else "warn",
                          "static, slow contact" + ("" if plan.model == "rigid" else
                                                    ": the paper's calibration alone")))
    r = p["D_p"] / h
    method = c["sampling"]
    if method == "volume":
        status, note = ("ok" if r >= 1.0 else "fail"), "volume average needs D_p >= h"
    else:
        resolved = "volume average" if r >= 1.0 else "trilinear interpolation"
        status, note = "ok", (f"auto: {resolved}" if method == "auto" else method)
    out.append(Number("D_p/h", r, ">= 1 (volume)", status, note))
    if eta is not None:
        kmax_eta = 2.0 * math.pi * n_grid / 3.0 * eta
        out.append(Number("k_max eta", kmax_eta, ">= 1", "ok" if kmax_eta >= 1.0 else "warn",
                          "fluid resolution (2/3 rule)"))
    return out


def report(numbers: list[Number]) -> str:
    """A printable table of the numbers."""
    head = f"  {'number':24s} {'value':>12s}   {'limit':18s} {'':4s}  note"
    return "\n".join([head] + [n.line() for n in numbers])


def check(numbers: list[Number]) -> None:
    """Raise :class:`PreflightError` naming every number that is known to fail."""
    bad = [n for n in numbers if n.status == "fail"]
    if bad:
        raise PreflightError("refusing to run: " + "; ".join(
            f"{n.name} = {n.value:.4g} violates {n.limit} ({n.note})" for n in bad))


def initial_positions(case) -> np.ndarray:
    """The random placement of the case's particles (L0, (N, 3)): no two surfaces closer than
    ``min_gap`` (default ``hco``) D_p. Done before anything else runs, so that a packing
    too dense for random placement is a case error, not a failure after the spin-up."""
    from ..config import CaseError
    from ..particles.placement import place_particles
    p = case["particles"]
    gap = (p["min_gap"] if p["min_gap"] is not None else p["hco"]) * p["D_p"]
    try:
        return place_particles(np.full(p["N"], p["D_p"]), min_gap=gap, seed=p["seed"])
    except (ValueError, RuntimeError) as exc:
        raise CaseError(f"{case.path or 'case'}: [particles] N = {p['N']}, D_p = {p['D_p']:g}: "
                        f"{exc}") from None
