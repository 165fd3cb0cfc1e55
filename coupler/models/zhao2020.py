"""The Zhao et al. (2020) flocculation model (eq:new model with a constant fractal dimension).

``N_p(t)`` relaxes from ``N_p,in`` to ``N_p,eq`` at the rate ``|b|``; the mean floc size
follows from ``D_f = N_p^(1/n_f) D_p``. Time is in ``T0 = L0/U0`` as in the simulations.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .parameters import FlocParameters, require_positive

# eq:Our new model Np,local,max (uncapped branch): 8.5 a1 St_char^0.65 Co_char^0.58
# D_p,char^-2.9 phi_p^0.39 rho_s^-0.49 (W+1)^-0.38
NP_EQ_COEFFS = (8.5, 0.65, 0.58, -2.9, 0.39, -0.49, -0.38)
# eq:Our new model b: (prefactor, St_char, Co_char, D_p,char, phi_p, rho_s, W+1 exponents)
B_COEFFS_LOW_ST = (-0.7, 0.36, -0.017, -0.36, 0.75, -0.11, -1.4)    # St_char <= 0.7
B_COEFFS_HIGH_ST = (-0.3, -0.38, 0.0022, -0.61, 0.67, 0.033, -0.46)  # St_char > 0.7
B_BRANCH_ST_CHAR = 0.7


def _group(params: FlocParameters, coeffs) -> float:
    """``c St_char^e1 Co_char^e2 D_p,char^e3 phi_p^e4 rho_s^e5 (W+1)^e6`` for ``coeffs = (c, e1..e6)``."""
    c, e_st, e_co, e_dp, e_phi, e_rho, e_w = coeffs
    return (c * params.St_char ** e_st * params.Co_char ** e_co * params.D_p_char ** e_dp
            * params.phi_p ** e_phi * params.rho_s ** e_rho * (params.W + 1.0) ** e_w)


def equilibrium_np_uncapped(params: FlocParameters, a1: float = 1.0) -> float:
    """Second branch of eq:Our new model Np,local,max [-], before the cap at ``N``."""
    return require_positive("a1", a1) * _group(params, NP_EQ_COEFFS)


def equilibrium_np(params: FlocParameters, a1: float = 1.0) -> float:
    """Mean particles per floc at equilibrium ``N_p,eq = N/N_f,eq`` [-] (eq:Our new model Np,local,max).

    Capped at the total particle number ``N`` (one floc holds everything).
    """
    return min(equilibrium_np_uncapped(params, a1), float(params.N))


def growth_rate(params: FlocParameters, a2: float = 1.0) -> float:
    """Rate ``b`` [1/T0] of eq:Our new model b (negative: ``N_p`` grows towards ``N_p,eq``).

    Two branches: ``St_char <= 0.7`` and ``St_char > 0.7``.
    """
    coeffs = B_COEFFS_LOW_ST if params.St_char <= B_BRANCH_ST_CHAR else B_COEFFS_HIGH_ST
    return require_positive("a2", a2) * _group(params, coeffs)


def mean_particles_per_floc(t, N_p_in: float, N_p_eq: float, b: float) -> np.ndarray:
    """``N_p(t) = 1 / ((1/N_p,in - 1/N_p,eq) e^(b t) + 1/N_p,eq)`` [-] (eq:Our new model Np,local).

    ``t`` [T0] >= 0, ``b`` [1/T0] <= 0 (``b > 0`` would send ``N_p`` through a pole).
    """
    t = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t)) or np.any(t < 0.0):
        raise ValueError("times t must be finite and >= 0 (model time starts at particle release)")
    require_positive("N_p,in", N_p_in)
    require_positive("N_p,eq", N_p_eq)
    if not np.isfinite(b) or b > 0.0:
        raise ValueError(f"growth rate b must be <= 0 (the paper's N_p(t) model grows towards N_p,eq), got {b!r}")
    return 1.0 / ((1.0 / N_p_in - 1.0 / N_p_eq) * np.exp(b * t) + 1.0 / N_p_eq)


def check_fractal_dimension(n_f) -> np.ndarray:
    """``n_f`` as an array; ValueError unless every value lies in [1, 3]."""
    n_f = np.asarray(n_f, dtype=float)
    if not np.all(np.isfinite(n_f)) or np.any(n_f < 1.0) or np.any(n_f > 3.0):
        bad = n_f[~(np.isfinite(n_f) & (n_f >= 1.0) & (n_f <= 3.0))].ravel()[:3]
        raise ValueError(f"fractal dimension n_f must lie in [1, 3] (1: a chain, 3: compact), "
                         f"got {bad.tolist()}")
    return n_f


def floc_diameter(N_p, n_f, D_p: float) -> np.ndarray:
    """Mean floc size ``D_f = N_p^(1/n_f) D_p`` [units of ``D_p``] (eq:Our new model Df); ``1 <= n_f <= 3``."""
    N_p = np.asarray(N_p, dtype=float)
    if np.any(N_p < 1.0):
        raise ValueError("N_p must be >= 1 (particles per floc)")
    return N_p ** (1.0 / check_fractal_dimension(n_f)) * require_positive("D_p", D_p)


@dataclass(frozen=True)
class ModelPrediction:
    """Time series predicted by one model: ``t`` [T0], ``N_p`` [-], ``n_f`` [-], ``D_f`` [L0].

    ``coefficients`` records the calibration constants used (``a1``, ``a2``, ...).
    """

    name: str
    t: np.ndarray
    N_p: np.ndarray
    n_f: np.ndarray
    D_f: np.ndarray
    D_p: float
    coefficients: dict = field(default_factory=dict)

    @property
    def D_f_over_D_p(self) -> np.ndarray:
        """``D_f / D_p`` [-]."""
        return self.D_f / self.D_p

    @property
    def label(self) -> str:
        """Name with coefficients, for legends and tables."""
        coeffs = ", ".join(f"{k}={v:.3g}" for k, v in self.coefficients.items())
        return f"{self.name}: {coeffs}" if coeffs else self.name


def zhao2020_model(params: FlocParameters, t, a1: float = 1.0, a2: float = 1.0,
                   n_f: float = 2.0) -> ModelPrediction:
    """Zhao et al. (2020) model with a constant fractal dimension (eq:new model with a constant fractal dimension).

    ``t`` [T0]; default ``n_f = 2`` as assumed in that work. Returns ``N_p``, ``n_f`` and
    ``D_f`` [L0] at each time.
    """
    N_p = mean_particles_per_floc(t, params.N_p_in, equilibrium_np(params, a1), growth_rate(params, a2))
    n_f_arr = np.full_like(N_p, float(check_fractal_dimension(n_f)))
    return ModelPrediction("Zhao et al. (2020)", np.asarray(t, dtype=float), N_p, n_f_arr,
                           floc_diameter(N_p, n_f_arr, params.D_p), params.D_p,
                           {"a1": a1, "a2": a2, "n_f": float(n_f)})
