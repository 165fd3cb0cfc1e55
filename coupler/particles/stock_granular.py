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
  normal force is F(delta) = k_c pi R delta - k_n delta^(3/2) (A = pi (R delta - delta^2/4)
  for equal spheres of radius R, to first order), attractive at most
  F_max = 4 a^3 / (27 k_n^2) with a = k_c pi R, so k_c = (27 k_n^2 Co / 4)^(1/3) / (pi R).

Used with ``[particles] engine = "liggghts"`` and ``pair = "stock"``; the drag is then
explicit (``fix viscous``), as no pair floc integrates it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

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

    @property
    def cohesion_energy_density(self) -> float:
        """k_c whose largest attraction in contact, 4 (k_c pi R)^3 / (27 k_n^2), is Co."""
        a = (27.0 * self.k_n**2 * self.co / 4.0) ** (1.0 / 3.0)
        return a / (math.pi * self.d_p / 2.0)

    def pull_off(self) -> float:
        """Largest attraction of a contact, 4 (k_c pi R)^3 / (27 k_n^2) (= co by design)."""
        a = self.cohesion_energy_density * math.pi * self.d_p / 2.0
        return 4.0 * a**3 / (27.0 * self.k_n**2)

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
