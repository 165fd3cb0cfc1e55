"""The contact calibration of ``pair_style floc`` in Python, for planning and checking runs.

These functions mirror ``custom_pairstyle/floc_forces.h`` (the pair style itself computes in
C++); the pre-flight of coupled runs uses them to predict contact durations and static
overlaps before anything runs, and the tests check the C++ collisions against them.
Equations: Biegert, Vowinckel & Meiburg (2017) eqs. 17-26 with the explicit fit of Ray,
Kempe & Froehlich (2015); the overlap bounds are Hertz's static and impact solutions (Johnson
1985, ch. 11). Units: the paper's (``units lj``: box 1, fluid density 1, ``mu = 1/Re``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import constants

MIN_CONTACT_STEPS = 10.0
"""Particle time steps per resolved collision (the pair style's MIN_CONTACT_STEPS)."""

ST_CRIT = 5.0
"""Critical collision Stokes number of Biegert et al.'s velocity floor (their eq. 23)."""


def ray_fit(e_dry: float) -> tuple[float, float]:
    """Ray et al.'s fit: (lambda, t*/T_c) of a Hertz spring + linear dashpot contact with
    restitution ``e_dry``."""
    a, b, c, alpha, tau0 = 0.716, 0.830, 0.744, 1.111, 3.218
    eta = math.log(e_dry) ** 2
    at2 = alpha**2 * tau0**2
    lam = (-c * eta / 2 + math.sqrt(c**2 * eta**2 / 4 + at2 * eta)) / at2
    return lam, math.sqrt(1 - a * lam - b * lam**2) / tau0


def impact_velocity_floor(mu: float, rho_p: float, d_p: float) -> float:
    """Biegert et al. eq. 23: u_crit = 9 St_crit mu / (rho_p D_p), the slowest calibration
    speed (U0)."""
    return 9.0 * ST_CRIT * mu / (rho_p * d_p)


def stiffness_for_duration(m_eff: float, u: float, t_c: float, e_dry: float) -> float:
    """Hertz stiffness k_n (force = k_n delta^1.5) whose collision at impact speed ``u``
    lasts ``t_c``: m_eff / sqrt(u t*^5)."""
    tstar = ray_fit(e_dry)[1] * t_c
    return m_eff / math.sqrt(u * tstar**5)


def duration(m_eff: float, u: float, k_n: float, e_dry: float) -> float:
    """Duration (T0) of a collision at impact speed ``u`` with stiffness ``k_n``."""
    if u <= 0.0:
        return math.inf
    return (m_eff**2 / (k_n**2 * u)) ** 0.2 / ray_fit(e_dry)[1]


def static_overlap(force: float, k_n: float) -> float:
    """Overlap (L0) of a Hertz contact under a sustained load: (F / k_n)^(2/3)."""
    return (force / k_n) ** (2.0 / 3.0)


def peak_overlap(m_eff: float, u: float, k_n: float) -> float:
    """Largest overlap (L0) of an undamped Hertz collision at impact speed ``u``:
    (5 m_eff u^2 / (4 k_n))^(2/5)."""
    return (1.25 * m_eff * u**2 / k_n) ** 0.4


@dataclass
class Contact:
    """Coefficients of one contact as the pair style sets them at its first overlap."""
    k_n: float
    duration: float      # T0, of a collision at the calibration speed
    capped: bool         # stiffness lowered to keep the collision resolved


def calibrate(m_eff: float, u_in: float, d_mean: float, t_c: float, dt: float, mu: float,
              rho_p: float, e_dry: float = constants.E_DRY, overlap: float = constants.OVERLAP,
              f_ref: float = 0.0) -> Contact:
    """The stiffness the pair style gives a collision at impact speed ``u_in`` (pair floc's
    rule, docs/pair_floc.md): Biegert et al.'s calibration at max(u_in, u_crit) and ``t_c``;
    with ``overlap`` > 0 (a fraction of the mean diameter ``d_mean``) raised to the static
    floor f_ref / delta^1.5 and the impact floor 5 m u^2 / (4 delta^2.5); lowered to keep the
    collision at u_in resolved by MIN_CONTACT_STEPS steps of ``dt`` (``dt = 0``: not
    lowered)."""
    u_cal = max(u_in, impact_velocity_floor(mu, rho_p, d_mean), 1e-6 * d_mean / t_c)
    k = stiffness_for_duration(m_eff, u_cal, t_c, e_dry)
    if overlap > 0:
        delta = overlap * d_mean
        k = max(k, f_ref / delta**1.5, 1.25 * m_eff * u_in**2 / delta**2.5)
    capped = False
    if u_in > 0 and dt > 0:
        k_res = stiffness_for_duration(m_eff, u_in, MIN_CONTACT_STEPS * dt, e_dry)
        if k > k_res:
            k, capped = k_res, True
    return Contact(k, duration(m_eff, u_cal, k, e_dry), capped)
