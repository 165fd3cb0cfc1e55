"""Fractal relations ``n_f(D_f)`` of section 5: Khelifa & Hill and the new relation.

All take the size ratio ``D_f/D_p`` [-] and return the mean fractal dimension ``n_f`` [-].
``log`` in the paper's formulas is a ratio of logarithms wherever it appears here, so the
base does not matter; natural logarithms are used.
"""
from __future__ import annotations

import numpy as np

# eq:fitting_k2: k_2 = 0.44 St^-0.018 Co^0.096 G^-1.5  (R^2 = 0.97 over Flo1-15)
K2_FIT_COEFFS = (0.44, -0.018, 0.096, -1.5)
# eq:fitting_k2_char: k_2 = St_char^-1.9 Co_char^0.1 / 1.3e5  (R^2 = 0.86)
K2_CHAR_COEFFS = (1.3e5, -1.9, 0.1)
# Khelifa & Hill's suggested constants (text below eq:k2_Khelifa): n_f,char = 2 at
# D_f,char = 2000 um; with the paper's D_p = 5 um that is D_f,char/D_p = 400.
KHELIFA_NF_CHAR = 2.0
KHELIFA_DF_CHAR_OVER_DP = 2000.0 / 5.0


def _size_ratio(D_f_over_D_p) -> np.ndarray:
    ratio = np.asarray(D_f_over_D_p, dtype=float)
    if not np.all(np.isfinite(ratio)) or np.any(ratio < 1.0):
        bad = ratio[~(np.isfinite(ratio) & (ratio >= 1.0))].ravel()[:3]
        raise ValueError(f"D_f/D_p must be finite and >= 1 (a floc is at least one primary "
                         f"particle, the Feret diameter's lower bound); got {bad.tolist()}")
    return ratio


def power_law_nf(D_f_over_D_p, k2: float, k1: float = 1.0) -> np.ndarray:
    """``n_f = k_1 (D_f/D_p)^k_2`` [-] (eq:power_nf_Df).

    ``k_1 = 1`` makes ``n_f = 1`` for a single primary particle (the paper's convention);
    Khelifa & Hill used ``k_1 = 3``.
    """
    return float(k1) * _size_ratio(D_f_over_D_p) ** float(k2)


def khelifa_k2(D_f_char_over_D_p: float = KHELIFA_DF_CHAR_OVER_DP,
               n_f_char: float = KHELIFA_NF_CHAR, k1: float = 1.0) -> float:
    """Khelifa & Hill exponent ``k_2 = log(n_f,char/k_1) / log(D_f,char/D_p)`` [-] (eq:k2_Khelifa).

    Defaults: ``n_f,char = 2`` at ``D_f,char = 2000 um`` for ``D_p = 5 um`` (ratio 400),
    with the paper's updated ``k_1 = 1``.
    """
    if not D_f_char_over_D_p > 1.0:
        raise ValueError(f"D_f,char/D_p must be > 1 (log of it divides), got {D_f_char_over_D_p!r}")
    if not (n_f_char > 0.0 and k1 > 0.0):
        raise ValueError(f"n_f,char and k1 must be > 0, got {n_f_char!r}, {k1!r}")
    return float(np.log(n_f_char / k1) / np.log(D_f_char_over_D_p))


def k2_from_st_co_g(St, Co, G, coeffs=K2_FIT_COEFFS) -> np.ndarray:
    """Exponent ``k_2 = c St^alpha Co^beta G^gamma`` [-] (eq:fitting_k2; ``coeffs = (c, alpha, beta, gamma)``).

    ``St`` (eq:defination_St), ``Co`` (eq:Co_definition) and ``G`` [1/T0] must be > 0.
    """
    c, alpha, beta, gamma = coeffs
    St, Co, G = (_positive_array(n, v) for n, v in (("St", St), ("Co", Co), ("G", G)))
    return c * St ** alpha * Co ** beta * G ** gamma


def k2_from_characteristic(St_char, Co_char, a3: float = 1.0, coeffs=K2_CHAR_COEFFS) -> np.ndarray:
    """Exponent ``k_2 = a_3 St_char^alpha Co_char^beta / C`` [-].

    eq:fitting_k2_char with ``coeffs = (C, alpha, beta) = (1.3e5, -1.9, 0.1)``; the factor
    ``a_3`` is the calibration constant of eq:fitting_nf (1 for the simulations'
    parameter range, 4e-6 ... 4e-5 for Maggi's experiments).
    """
    C, alpha, beta = coeffs
    St_char = _positive_array("St_char", St_char)
    Co_char = _positive_array("Co_char", Co_char)
    if not a3 > 0.0:
        raise ValueError(f"a3 must be > 0, got {a3!r}")
    return a3 * St_char ** alpha * Co_char ** beta / C


def new_relation_nf(D_f_over_D_p, St_char, Co_char, a3: float = 1.0) -> np.ndarray:
    """The new fractal relation ``n_f = (D_f/D_p)^(a_3 St_char^-1.9 Co_char^0.1 / 1.3e5)`` [-] (eq:fitting_nf)."""
    return power_law_nf(D_f_over_D_p, k2_from_characteristic(St_char, Co_char, a3), k1=1.0)


def _positive_array(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {arr.ravel()[:3].tolist()}")
    return arr
