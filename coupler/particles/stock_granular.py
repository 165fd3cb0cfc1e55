"""LIGGGHTS' stock granular model as the peer of pair floc: what a DEM user would set up
without the paper's wet-cohesive physics.

``pair_style gran model hertz tangential history cohesion sjkr`` (LIGGGHTS 3.8): a Hertz
spring with a viscoelastic dashpot set by the restitution coefficient, a Coulomb-capped
tangential spring with history (Mindlin), and the simplified JKR cohesion F = k_c A acting
only in contact (A the area of the spheres' intersection circle). No lubrication and no
cohesion range beyond contact. Chosen to match pair floc's rigid contacts where a single
set of material constants can:

* stiffness: Young's modulus E such that the Hertz stiffness 4/3 E* sqrt(R*) equals the
  rigid contacts' static floor F_ref / (delta_ref D_p)^(3/2) (a reference load compresses a
  contact by delta_ref D_p, as in pair floc), with E* = E / (2 (1 - nu^2)) for equal spheres,
  R* = D_p/4 and Poisson's ratio nu = 0.22 (Biegert et al. 2017);
* restitution e_dry and friction coefficient as pair floc's;
* cohesion: the cohesion energy density k_c whose pull-off force equals Co. In contact the
  attraction is F(delta) = k_c A(delta) - k_n delta^(3/2), with the intersection area
  A = pi (R delta - delta^2/4) of equal spheres of radius R; its largest value is Co. To
  first order in delta/R (A = pi R delta) that maximum is 4 a^3 / (27 k_n^2) with
  a = k_c pi R, so k_c ~ (27 k_n^2 Co / 4)^(1/3) / (pi R); the exact k_c is found from there
  by root finding (0.7% higher for the paper's parameters).

Used with ``[particles] engine = "liggghts"`` and ``pair = "stock"``; the drag is then
explicit (``fix viscous``), as no pair floc integrates it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq, minimize_scalar

POISSON = 0.22


@dataclass
class StockGranular:
    """LIGGGHTS' hertz/history/sjkr model with constants matched to pair floc's rigid contacts.

    d_p : particle diameter; f_ref : reference load of the stiffness (force units);
    overlap : delta_ref, its overlap as a fraction of d_p; co : pull-off force (Co);
    edry, friction : restitution and Coulomb friction coefficients.
    """

    d_p: float
    f_ref: float
    overlap: float
    co: float
    edry: float
    friction: float
    drag: bool = False          # never: the drag of this model is fix viscous

    @property
    def k_n(self) -> float:
        """Hertz stiffness (force = k_n delta^(3/2)) of the rigid contacts' static floor."""
        delta = self.overlap * self.d_p
        return self.f_ref / delta**1.5

    @property
    def youngs_modulus(self) -> float:
        """E with 4/3 E* sqrt(R*) = k_n, E* = E / (2 (1 - nu^2)), R* = d_p / 4."""
        e_star = 0.75 * self.k_n / math.sqrt(self.d_p / 4.0)
        return 2.0 * (1.0 - POISSON**2) * e_star

    def attraction(self, delta: float, k_c: float | None = None) -> float:
        """Net attraction (force units) of two spheres overlapping by ``delta``:
        k_c pi (R delta - delta^2/4) - k_n delta^(3/2), R = d_p/2."""
        k_c = self.cohesion_energy_density if k_c is None else k_c
        radius = 0.5 * self.d_p
        return k_c * math.pi * (radius * delta - 0.25 * delta * delta) - self.k_n * delta**1.5

    def pull_off(self, k_c: float | None = None) -> float:
        """Largest attraction (force units) of a contact over its overlap (= co by design)."""
        first_order = (2.0 * (k_c or self._first_order_k_c()) * math.pi * 0.5 * self.d_p
                       / (3.0 * self.k_n)) ** 2
        best = minimize_scalar(lambda d: -self.attraction(d, k_c), bounds=(0.0, 4.0 * first_order),
                               method="bounded", options={"xatol": 1e-12 * self.d_p})
        return -best.fun

    def _first_order_k_c(self) -> float:
        """k_c for A = pi R delta: (27 k_n^2 co / 4)^(1/3) / (pi R)."""
        return (27.0 * self.k_n**2 * self.co / 4.0) ** (1.0 / 3.0) / (math.pi * 0.5 * self.d_p)

    @property
    def cohesion_energy_density(self) -> float:
        """k_c (force per area) whose largest attraction in contact (:meth:`pull_off`) is co;
        0 without cohesion."""
        if self.co <= 0.0:
            return 0.0
        k0 = self._first_order_k_c()
        return brentq(lambda k: self.pull_off(k) - self.co, 0.5 * k0, 2.0 * k0, xtol=1e-14 * k0)

    def commands(self) -> list[str]:
        """LIGGGHTS' material properties and the pair style (its tangential history needs
        ``newton off`` for pairs; bonds keep their setting, which LIGGGHTS cannot change once
        the box exists)."""
        return ["newton off on",
            f"fix m1 all property/global youngsModulus peratomtype {self.youngs_modulus:.17g}",
            f"fix m2 all property/global poissonsRatio peratomtype {POISSON:.17g}",
            f"fix m3 all property/global coefficientRestitution peratomtypepair 1 {self.edry:.17g}",
            f"fix m4 all property/global coefficientFriction peratomtypepair 1 {self.friction:.17g}",
            f"fix m5 all property/global cohesionEnergyDensity peratomtypepair 1 "
            f"{self.cohesion_energy_density:.17g}",
            "pair_style gran model hertz tangential history cohesion sjkr",
            "pair_coeff * *",
        ]

    def cutoff(self, d_max: float) -> float:
        """Contact only: the interaction range is the contact distance."""
        return d_max
