"""Appendix A: conversion of Maggi (2007) data (n_f = 3 for one particle) to n_f = 1."""
import math

import numpy as np
import pytest

from coupler.models.maggi import (characteristic_size, convert_maggi, converted_k2,
                                  invert_maggi, k2_original)


def test_conversion_hand_value():
    # D_f/D_p = 100, n_f,ori = 2.2:
    # k2,ori = log(2.2/3)/log(100) = -0.134699/2 = -0.0673497
    # D_f,char/D_p = 10^(log(2/3)/k2,ori) = 10^(-0.176091/-0.0673497) = 10^2.614583 = 411.7
    # k2 = log 2 / 2.614583 = 0.115133 ; n_f = 100^0.115133 = 1.699
    k2_ori = k2_original(100.0, 2.2)
    assert k2_ori == pytest.approx(math.log10(2.2 / 3) / 2, rel=1e-12)
    D_char = characteristic_size(k2_ori)
    assert math.log10(D_char) == pytest.approx(math.log10(2 / 3) / k2_ori, rel=1e-12)
    assert converted_k2(D_char) == pytest.approx(math.log10(2) / math.log10(D_char), rel=1e-12)
    expected = 100.0 ** (math.log10(2) / (math.log10(2 / 3) / (math.log10(2.2 / 3) / 2)))
    assert convert_maggi(100.0, 2.2) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(1.699, abs=1e-3)


def test_conversion_closed_form():
    # Eliminating D_f,char: n_f = k1 (n_f,ori/k1,ori)^(log(n_char/k1)/log(n_char/k1,ori)),
    # independent of D_f; with the paper's constants n_f = (3/n_f,ori)^(ln 2/ln 1.5).
    d = np.array([2.0, 10.0, 50.0, 300.0])
    n_ori = np.array([2.8, 2.3, 1.9, 1.4])
    np.testing.assert_allclose(convert_maggi(d, n_ori), (3.0 / n_ori) ** (math.log(2) / math.log(1.5)),
                               rtol=1e-12)
    # the characteristic point maps to itself: n_f,ori = 2 -> n_f = 2
    assert convert_maggi(40.0, 2.0) == pytest.approx(2.0, rel=1e-12)


def test_conversion_is_invertible_where_defined():
    rng = np.random.default_rng(0)
    d = rng.uniform(1.5, 400.0, 200)
    n_ori = rng.uniform(1.2, 2.95, 200)
    n = convert_maggi(d, n_ori)
    np.testing.assert_allclose(invert_maggi(d, n), n_ori, rtol=1e-10)
    np.testing.assert_allclose(convert_maggi(d, invert_maggi(d, n)), n, rtol=1e-10)
    # other constants (n_f,char = 2.5) also round-trip
    np.testing.assert_allclose(invert_maggi(d, convert_maggi(d, n_ori, n_f_char=2.5), n_f_char=2.5),
                               n_ori, rtol=1e-10)


def test_conversion_fails_clearly_where_it_is_not_defined():
    with pytest.raises(ValueError, match="D_f/D_p must be > 1"):
        convert_maggi(1.0, 2.5)                   # log(D_f/D_p) = 0
    with pytest.raises(ValueError, match="D_f,char is infinite"):
        convert_maggi(20.0, 3.0)                  # n_f,ori = k1,ori: k2,ori = 0
    with pytest.raises(ValueError, match="D_f,char is infinite"):
        invert_maggi(20.0, 1.0)                   # n_f = k1: k2 = 0
    with pytest.raises(ValueError, match="n_f,ori must be"):
        convert_maggi(20.0, -1.0)
    with pytest.raises(ValueError, match="singular"):
        convert_maggi(20.0, 2.0, n_f_char=3.0)
