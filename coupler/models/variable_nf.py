"""Flocculation models with a variable fractal dimension: the present and the combined model.

Both join a fractal relation ``n_f = k_1 (D_f/D_p)^k_2`` (eq:power_nf_Df) with the Zhao
et al. (2020) model ``D_f = N_p^(1/n_f) D_p`` (eq:Our new model Df). Eliminating ``D_f``
leaves one equation for ``n_f`` at each time::

    n_f = g(n_f) = k_1 exp(c / n_f),    c = k_2 ln N_p,

solved by :func:`solve_fractal_dimension` in ``1 <= n_f <= 3``. The present model takes
``k_2`` from the new relation (eq:fitting_nf), the combined model from Khelifa & Hill
(eq:k2_Khelifa); see tab:model list and :data:`MODEL_LIST`.
"""
from __future__ import annotations

import numpy as np

from .fractal import KHELIFA_DF_CHAR_OVER_DP, KHELIFA_NF_CHAR, k2_from_characteristic, khelifa_k2
from .parameters import FlocParameters
from .zhao2020 import (ModelPrediction, equilibrium_np, floc_diameter, growth_rate,
                       mean_particles_per_floc)

N_F_MIN, N_F_MAX = 1.0, 3.0

# tab:model list: (terminology, composition of models, predicts the evolution of)
# (the paper's equations in words: n_f = k1 (D_f/D_p)^k2, eq:power_nf_Df; Khelifa & Hill's
# k2, eq:k2_Khelifa; the new n_f(D_f) relation, eq:fitting_nf; the N_p(t) model with a
# constant n_f, eq:new model with a constant fractal dimension)
MODEL_LIST = (
    ("Khelifa & Hill relation", "n_f = k1 (D_f/D_p)^k2 with Khelifa & Hill's k2", "n_f(D_f)"),
    ("New fractal relation", "the new n_f(D_f) relation", "n_f(D_f)"),
    ("Zhao et al. (2020) model", "the N_p(t) model with a constant fractal dimension",
     "D_f(t)"),
    ("Present model", "the new n_f(D_f) relation and the N_p(t) model",
     "D_f(t) and n_f(t)"),
    ("Combined model", "n_f = k1 (D_f/D_p)^k2, Khelifa & Hill's k2 and the N_p(t) model",
     "D_f(t) and n_f(t)"),
)


class FractalDimensionError(ValueError):
    """The fractal relation and ``D_f = N_p^(1/n_f) D_p`` have no common root in [1, 3]."""


class FractalConvergenceError(RuntimeError):
    """The fixed-point iteration for ``n_f`` did not converge."""


def solve_fractal_dimension(N_p, k2, k1: float = 1.0, *, clip_to_compact: bool = False,
                            tol: float = 1e-13, max_iter: int = 100) -> np.ndarray:
    """Mean fractal dimension ``n_f`` [-] satisfying eq:power_nf_Df and eq:Our new model Df together.

    Solves ``n = k_1 exp(k_2 ln(N_p) / n)`` elementwise for ``N_p`` [-] (>= 1) and exponent
    ``k_2`` [-] by a relaxed fixed-point iteration ``n <- n + (g(n) - n)/(1 - g'(n))``
    inside a bracket of [1, 3] (bisection where a step would leave it). Plain substitution
    ``n <- g(n)`` is not enough: with ``k_1 = 1`` its slope at the root is ``-ln n_f``, so
    it diverges for ``n_f > e``.

    A root above 3 (a floc more compact than space-filling) raises
    :class:`FractalDimensionError`, unless ``clip_to_compact`` sets ``n_f = 3`` there. A
    root below 1 always raises. Non-convergence within ``max_iter`` raises
    :class:`FractalConvergenceError`. Converged when ``|n - g(n)| <= tol``.
    """
    N_p, k2 = np.broadcast_arrays(np.asarray(N_p, dtype=float), np.asarray(k2, dtype=float))
    if not np.all(np.isfinite(N_p)) or np.any(N_p < 1.0):
        raise ValueError("N_p must be finite and >= 1")
    if not np.all(np.isfinite(k2)):
        raise ValueError("k2 must be finite")
    if not k1 > 0.0:
        raise ValueError(f"k1 must be > 0, got {k1!r}")
    c = k2 * np.log(N_p)

    def residual(n):                       # f(n) = n - g(n); a root is a solution
        return n - k1 * np.exp(c / n)

    f_lo, f_hi = residual(np.full_like(c, N_F_MIN)), residual(np.full_like(c, N_F_MAX))
    below = f_lo > 0.0                     # n - g(n) > 0 already at n = 1
    above = (f_hi < 0.0) & ~below          # still < 0 at n = 3
    if np.any(below):
        i = np.flatnonzero(below.ravel())[0]
        raise FractalDimensionError(
            f"n_f < 1 for N_p = {N_p.ravel()[i]:g}, k2 = {k2.ravel()[i]:g}, k1 = {k1:g}: "
            "the fractal relation gives n_f below the chain limit 1")
    if np.any(above) and not clip_to_compact:
        i = np.flatnonzero(above.ravel())[0]
        raise FractalDimensionError(
            f"n_f > 3 for N_p = {N_p.ravel()[i]:g}, k2 = {k2.ravel()[i]:g}, k1 = {k1:g}: the "
            "fractal relation asks for flocs denser than compact; lower a3/a1 or pass "
            "clip_to_compact=True to cap n_f at 3")

    lo, hi = np.full_like(c, N_F_MIN), np.full_like(c, N_F_MAX)
    n = np.where(above, N_F_MAX, np.clip(k1 * np.ones_like(c), N_F_MIN, N_F_MAX))
    active = ~above
    f = residual(n)
    for _ in range(max_iter):
        active &= np.abs(f) > tol
        if not active.any():
            break
        g = k1 * np.exp(c / n)
        slope = -c * g / n ** 2            # g'(n)
        with np.errstate(divide="ignore", invalid="ignore"):
            trial = n + (g - n) / (1.0 - slope)
        inside = (trial > lo) & (trial < hi) & np.isfinite(trial)
        trial = np.where(inside, trial, 0.5 * (lo + hi))
        f_trial = residual(trial)
        lo = np.where(active & (f_trial < 0.0), trial, lo)
        hi = np.where(active & (f_trial >= 0.0), trial, hi)
        n = np.where(active, trial, n)
        f = np.where(active, f_trial, f)
    else:
        active &= np.abs(f) > tol
    if active.any():
        i = np.flatnonzero(active.ravel())[0]
        raise FractalConvergenceError(
            f"n_f iteration did not converge in {max_iter} steps for N_p = {N_p.ravel()[i]:g}, "
            f"k2 = {k2.ravel()[i]:g} (residual {f.ravel()[i]:.3e} > tol {tol:g})")
    return n


def _variable_nf_prediction(name: str, params: FlocParameters, t, a1: float, a2: float,
                            k2: float, k1: float, clip_to_compact: bool, coefficients: dict):
    N_p = mean_particles_per_floc(t, params.N_p_in, equilibrium_np(params, a1), growth_rate(params, a2))
    n_f = solve_fractal_dimension(N_p, k2, k1, clip_to_compact=clip_to_compact)
    return ModelPrediction(name, np.asarray(t, dtype=float), N_p, n_f,
                           floc_diameter(N_p, n_f, params.D_p), params.D_p, coefficients)


def present_model(params: FlocParameters, t, a1: float = 8.0, a2: float = 0.5, a3: float = 1.0,
                  *, clip_to_compact: bool = False) -> ModelPrediction:
    """The present model: eq:fitting_nf with eq:new model with a constant fractal dimension.

    ``t`` [T0]. Defaults are the paper's calibration on Flo4 (``a1 = 8``, ``a2 = 0.5``,
    ``a3 = 1``). Returns ``N_p`` [-], ``n_f`` [-] and ``D_f`` [L0] at each time.
    """
    k2 = float(k2_from_characteristic(params.St_char, params.Co_char, a3))
    return _variable_nf_prediction("Present model", params, t, a1, a2, k2, 1.0, clip_to_compact,
                                   {"a1": a1, "a2": a2, "a3": a3})


def combined_model(params: FlocParameters, t, a1: float = 2.0, a2: float = 0.5, k1: float = 1.0,
                   n_f_char: float = KHELIFA_NF_CHAR,
                   D_f_char_over_D_p: float = KHELIFA_DF_CHAR_OVER_DP,
                   *, clip_to_compact: bool = False) -> ModelPrediction:
    """The combined model: eq:power_nf_Df and eq:k2_Khelifa with eq:new model with a constant fractal dimension.

    ``t`` [T0]. Defaults are the paper's (``a1 = 2``, ``a2 = 0.5``, ``k1 = 1``; Khelifa &
    Hill's ``n_f,char = 2`` at ``D_f,char/D_p = 400``). Returns ``N_p``, ``n_f``, ``D_f`` [L0].
    """
    k2 = khelifa_k2(D_f_char_over_D_p, n_f_char, k1)
    return _variable_nf_prediction("Combined model", params, t, a1, a2, k2, k1, clip_to_compact,
                                   {"a1": a1, "a2": a2, "k1": k1})
