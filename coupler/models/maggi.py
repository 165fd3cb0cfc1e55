"""Conversion of the Maggi (2007) experimental data to the ``n_f = 1`` convention (appendix A).

Maggi set ``n_f = 3`` for a single particle (``k_1,ori = 3``); the paper sets ``n_f = 1``
(``k_1 = 1``). For each measured pair (``D_f/D_p``, ``n_f,ori``):

1. ``k_2,ori = log(n_f,ori/k_1,ori) / log(D_f/D_p)``              (eq:conversion_k2,ori)
2. ``D_f,char = D_p 10^(log(n_f,char/k_1,ori) / k_2,ori)``         (eq:conversion_Df,char)
3. ``k_2 = log(n_f,char/k_1) / log(D_f,char/D_p)``                 (eq:conversion_k2)
4. ``n_f = k_1 (D_f/D_p)^k_2``                                      (eq:conversion_nf)

``log`` is base 10 as the ``10^`` in step 2 shows. The map ``n_f,ori -> n_f`` is
invertible (:func:`invert_maggi`) wherever every step is finite: ``D_f > D_p``,
``n_f,ori != k_1,ori`` (else ``k_2,ori = 0`` and ``D_f,char`` is infinite) and
``n_f != k_1`` on the way back.
"""
from __future__ import annotations

import numpy as np

N_F_CHAR = 2.0
K1_ORI = 3.0
K1 = 1.0


def _ratio(D_f_over_D_p) -> np.ndarray:
    d = np.asarray(D_f_over_D_p, float)
    if np.any(~np.isfinite(d)) or np.any(d <= 1.0):
        raise ValueError("D_f/D_p must be > 1: at D_f = D_p the exponent k_2 (a ratio of logs) "
                         "is undefined (appendix A)")
    return d


def _positive(name, value) -> np.ndarray:
    v = np.asarray(value, float)
    if np.any(~np.isfinite(v)) or np.any(v <= 0.0):
        raise ValueError(f"{name} must be finite and > 0")
    return v


def k2_original(D_f_over_D_p, n_f_ori, k1_ori: float = K1_ORI) -> np.ndarray:
    """``k_2,ori = log(n_f,ori/k_1,ori) / log(D_f/D_p)`` [-] (eq:conversion_k2,ori)."""
    return np.log10(_positive("n_f,ori", n_f_ori) / k1_ori) / np.log10(_ratio(D_f_over_D_p))


def characteristic_size(k2_ori, n_f_char: float = N_F_CHAR, k1_ori: float = K1_ORI) -> np.ndarray:
    """``D_f,char / D_p = 10^(log(n_f,char/k_1,ori) / k_2,ori)`` [-] (eq:conversion_Df,char)."""
    k2_ori = np.asarray(k2_ori, float)
    if np.any(k2_ori == 0.0):
        raise ValueError("exponent k_2 = 0 (the fractal dimension equals its single-particle "
                         "value k_1): D_f,char is infinite, no conversion")
    return 10.0 ** (np.log10(n_f_char / k1_ori) / k2_ori)


def converted_k2(D_f_char_over_D_p, n_f_char: float = N_F_CHAR, k1: float = K1) -> np.ndarray:
    """``k_2 = log(n_f,char/k_1) / log(D_f,char/D_p)`` [-] (eq:conversion_k2)."""
    return np.log10(n_f_char / k1) / np.log10(_positive("D_f,char/D_p", D_f_char_over_D_p))


def convert_maggi(D_f_over_D_p, n_f_ori, n_f_char: float = N_F_CHAR, k1_ori: float = K1_ORI,
                  k1: float = K1) -> np.ndarray:
    """Fractal dimension ``n_f`` [-] in the ``n_f(D_p) = 1`` convention from Maggi's ``n_f,ori`` [-].

    Appendix A, eq:conversion_k2,ori -> eq:conversion_Df,char -> eq:conversion_k2 ->
    eq:conversion_nf. ``D_f/D_p`` [-] > 1.
    """
    d = _ratio(D_f_over_D_p)
    if n_f_char == k1_ori:
        raise ValueError("n_f,char = k_1,ori makes D_f,char = D_p: the conversion is singular")
    k2 = converted_k2(characteristic_size(k2_original(d, n_f_ori, k1_ori), n_f_char, k1_ori),
                      n_f_char, k1)
    return k1 * d ** k2      # eq:conversion_nf


def invert_maggi(D_f_over_D_p, n_f, n_f_char: float = N_F_CHAR, k1_ori: float = K1_ORI,
                 k1: float = K1) -> np.ndarray:
    """Maggi's original ``n_f,ori`` [-] from a converted ``n_f`` [-]: the inverse of :func:`convert_maggi`.

    The same four steps with the roles of ``(k_1, n_f)`` and ``(k_1,ori, n_f,ori)`` swapped.
    """
    d = _ratio(D_f_over_D_p)
    if n_f_char == k1:
        raise ValueError("n_f,char = k_1 makes D_f,char = D_p: the inversion is singular")
    k2 = k2_original(d, n_f, k1)                     # eq:conversion_nf solved for k_2
    D_char = characteristic_size(k2, n_f_char, k1)   # eq:conversion_k2 solved for D_f,char
    k2_ori = converted_k2(D_char, n_f_char, k1_ori)  # eq:conversion_Df,char solved for k_2,ori
    return k1_ori * d ** k2_ori                      # eq:conversion_k2,ori solved for n_f,ori
