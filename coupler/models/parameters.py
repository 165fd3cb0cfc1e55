"""Parameters of a flocculation case and the characteristic numbers built from them.

Everything here is in the paper's dimensionless units (length ``L0`` = box edge, velocity
``U0``, fluid density ``rho_f``; time ``T0 = L0/U0``), exactly as the model formulas of
section 5 are written. :func:`from_dimensional` converts laboratory values (SI) into
these units, e.g. for the experiments of Maggi (2007).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..config import constants

# eq:Co_definition: the cohesive range and the characteristic distance, both in units of D_p.
H_CO_OVER_DP = constants.H_CO
ZETA0_OVER_DP = 0.00025


def require_positive(name: str, value: float) -> float:
    """Return ``float(value)``; raise ValueError naming ``name`` unless it is finite and > 0."""
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def shear_rate(Re: float, eta: float) -> float:
    """Turbulent shear rate ``G = 1/(Re eta^2)`` [1/T0] (eq:defination_G).

    ``Re`` is the Reynolds number ``U0 L0/nu`` [-], ``eta`` the Kolmogorov length [L0].
    """
    return 1.0 / (require_positive("Re", Re) * require_positive("eta", eta) ** 2)


def kolmogorov_stokes(rho_s: float, D_p: float, eta: float, u_rms: float, Re: float) -> float:
    """Kolmogorov-scale Stokes number ``St = rho_s/18 (D_p/eta)^2 Re_eta`` [-] (eq:defination_St).

    ``Re_eta = eta u_rms Re``. Lengths in [L0], ``u_rms`` in [U0], ``rho_s = rho_p/rho_f``.
    """
    re_eta = require_positive("eta", eta) * require_positive("u_rms", u_rms) * require_positive("Re", Re)
    return require_positive("rho_s", rho_s) / 18.0 * (require_positive("D_p", D_p) / eta) ** 2 * re_eta


def characteristic_velocity(G: float, Re: float) -> float:
    """Characteristic fluid velocity ``u_char = 0.25 (G/Re)^0.5`` [U0] (text above eq:St_char).

    With ``G = 1/(Re eta^2)`` this is a quarter of the Kolmogorov velocity ``nu/eta``.
    """
    return 0.25 * math.sqrt(require_positive("G", G) / require_positive("Re", Re))


def characteristic_stokes(rho_s: float, D_p: float, eta: float, Re: float, G: float) -> float:
    """``St_char = rho_s D_p^2 u_char Re / (18 eta)`` [-] (eq:St_char).

    The right-hand form of eq:St_char is used, so no ``u_rms`` is needed. Lengths in [L0].
    """
    u_char = characteristic_velocity(G, Re)
    return (require_positive("rho_s", rho_s) * require_positive("D_p", D_p) ** 2 * u_char * Re
            / (18.0 * require_positive("eta", eta)))


def characteristic_cohesion(Co: float, eta: float, G: float, Re: float) -> float:
    """``Co_char = Co / (eta^2 u_char^2)`` [-] (eq:Co_char); ``eta`` in [L0]."""
    u_char = characteristic_velocity(G, Re)
    return require_positive("Co", Co) / (require_positive("eta", eta) ** 2 * u_char ** 2)


@dataclass(frozen=True)
class FlocParameters:
    """One flocculation case in the paper's dimensionless units.

    Attributes
    ----------
    Re : Reynolds number ``U0 L0 / nu`` [-].
    eta : Kolmogorov length [L0].
    G : shear rate [1/T0] (eq:defination_G); table values of the paper, which agree with
        ``1/(Re eta^2)`` to their rounding.
    rho_s : density ratio ``rho_p / rho_f`` [-].
    Co : cohesive number [-] (eq:Co_definition).
    St : Kolmogorov Stokes number [-] (eq:defination_St); only eq:fitting_k2 needs it.
    D_p : primary particle diameter [L0] (paper: 0.008).
    N : number of primary particles in the system [-] (the cap of eq:Our new model Np,local,max).
    phi_p : particle volume fraction [-].
    W : Stokes settling velocity [U0] entering ``(W + 1)`` in eq:new model with a constant
        fractal dimension; 0 for the paper's gravity-free runs.
    N_p_in : mean number of particles per floc at ``t = 0`` [-] (1: all primary particles).
    name : label used in tables and plots.
    """

    Re: float
    eta: float
    G: float
    rho_s: float
    Co: float
    St: float | None = None
    D_p: float = 0.008
    N: int = 10_000
    phi_p: float = 2.68e-3
    W: float = 0.0
    N_p_in: float = 1.0
    name: str = ""

    def __post_init__(self) -> None:
        for key in ("Re", "eta", "G", "rho_s", "Co", "D_p"):
            require_positive(key, getattr(self, key))
        if self.St is not None:
            require_positive("St", self.St)
        if not (0.0 < float(self.phi_p) < 1.0):
            raise ValueError(f"phi_p must lie in (0, 1), got {self.phi_p!r}")
        if int(self.N) != self.N or self.N < 1:
            raise ValueError(f"N must be a positive integer, got {self.N!r}")
        if not math.isfinite(float(self.W)) or self.W < 0.0:
            raise ValueError(f"W (settling velocity) must be finite and >= 0, got {self.W!r}")
        if not (1.0 <= float(self.N_p_in) <= self.N):
            raise ValueError(f"N_p_in must lie in [1, N={self.N}], got {self.N_p_in!r}")

    @property
    def u_char(self) -> float:
        """Characteristic velocity [U0] (``u_char = 0.25 (G/Re)^0.5``)."""
        return characteristic_velocity(self.G, self.Re)

    @property
    def St_char(self) -> float:
        """Characteristic Stokes number [-] (eq:St_char)."""
        return characteristic_stokes(self.rho_s, self.D_p, self.eta, self.Re, self.G)

    @property
    def Co_char(self) -> float:
        """Characteristic cohesive number [-] (eq:Co_char)."""
        return characteristic_cohesion(self.Co, self.eta, self.G, self.Re)

    @property
    def D_p_char(self) -> float:
        """Characteristic particle diameter ``D_p / eta`` [-] (below eq:Our new model b)."""
        return self.D_p / self.eta

    def replace(self, **changes) -> "FlocParameters":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


def from_dimensional(*, D_p: float, rho_p: float, rho_f: float, mu: float, G: float,
                     A_H: float, phi_p: float, N: int = 10_000, W: float = 0.0,
                     L0: float | None = None, U0: float = 8.0, name: str = "") -> FlocParameters:
    """Parameters of a laboratory experiment, converted to the paper's dimensionless units.

    Inputs in SI: ``D_p`` [m], ``rho_p``, ``rho_f`` [kg/m^3], ``mu`` [Pa s], ``G`` [1/s],
    Hamaker constant ``A_H`` [J], ``W`` [m/s]. As in section 5 for the Maggi (2007) data,
    the Kolmogorov length is ``eta = (mu/(rho_f G))^0.5`` [m]. The reference scales default
    to those of tab:table1 (``L0 = 125 D_p``, ``U0 = 8 m/s``); ``St_char``, ``Co_char`` and
    ``D_p/eta`` do not depend on that choice (tested), only ``Re``, ``Co`` and ``G`` do.
    """
    for key, value in (("D_p", D_p), ("rho_p", rho_p), ("rho_f", rho_f), ("mu", mu),
                       ("G", G), ("A_H", A_H), ("U0", U0)):
        require_positive(key, value)
    L0 = 125.0 * D_p if L0 is None else require_positive("L0", L0)
    eta = math.sqrt(mu / (rho_f * G))
    Re = rho_f * U0 * L0 / mu
    # eq:Co_definition: Co = A_H D_p / (16 h_co zeta_0) / (U0^2 L0^2 rho_f)
    Co = A_H * D_p / (16.0 * H_CO_OVER_DP * D_p * ZETA0_OVER_DP * D_p) / (U0 ** 2 * L0 ** 2 * rho_f)
    return FlocParameters(Re=Re, eta=eta / L0, G=G * L0 / U0, rho_s=rho_p / rho_f, Co=Co,
                          D_p=D_p / L0, N=N, phi_p=phi_p, W=W / U0, name=name)
