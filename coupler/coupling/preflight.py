"""Stability numbers of a coupled run, checked before it starts (SPEC.md section 4,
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
* ``T_c/dt_p``                 steps per contact (paper: 150); below 10 a collision is not
                               resolved
* ``D_p/h``                    particle diameter over grid spacing: volume averaging needs >= 1
* ``k_max eta``                resolution of the turbulence (2/3 rule), when eta is known
"""
from __future__ import annotations

import math
from dataclasses import dataclass

# Forward Euler on the squeeze force: an isolated pair is stable for gamma dt/m_eff <= 2; a
# sphere with its 12 close-packed neighbours (every bond at the roughness) only for
# gamma dt/m_eff <= 4/lambda_max of the cluster's bond matrix = 0.7289 (measured and derived
# in benchmarks/stability_maps.py). Cohesive suspensions form such flocs, so the pre-flight
# uses the floc limit.
EXPLICIT_LUBRICATION_PAIR_LIMIT = 2.0
EXPLICIT_LUBRICATION_LIMIT = 0.7289
MIN_CONTACT_STEPS = 10.0             # T_c / dt_p below which contacts are unresolved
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
    """tau_p (T0), m_p, m_eff and gamma_lub dt_p / m_eff of equal spheres (SPEC.md table)."""
    mu = 1.0 / re
    m_p = math.pi * rho_s * d_p**3 / 6.0
    m_eff = m_p / 2.0
    gamma = 6.0 * math.pi * mu * (d_p / 4.0) ** 2 / (zmin * d_p)
    return {"tau_p": rho_s * d_p**2 * re / 18.0, "m_p": m_p, "m_eff": m_eff,
            "gamma_lub_dt_over_m": gamma * dt_p / m_eff}


def stability_numbers(case, dt: float, n_grid: int, re: float, cfl: float | None = None,
                      eta: float | None = None, t_c: float | None = None) -> list[Number]:
    """The numbers of the module docstring for a validated coupled case at fluid step dt."""
    p, c = case["particles"], case["coupling"]
    dt_p = dt / c["n_sub"]
    t_c = t_c if t_c is not None else (c["T_c"] if c["T_c"] is not None else 10.0 * dt)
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
        note = "explicit lubrication"
    else:
        status, note = "ok", f"lubrication {p['lubrication']}: no limit"
    out.append(Number("gamma_lub dt_p/m_eff", g, f"<= {EXPLICIT_LUBRICATION_LIMIT:g} (explicit)",
                      status, note + (" (a compact floc; an isolated pair holds to 2)"
                                      if status == "fail" else "")))
    r = t_c / dt_p
    out.append(Number("T_c/dt_p", r, f">= {MIN_CONTACT_STEPS:g}",
                      "ok" if r >= MIN_CONTACT_STEPS else "fail", "steps per contact (paper 150)"))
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
