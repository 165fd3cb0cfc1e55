"""Exact sphere/cell overlap volumes against independent adaptive quadrature."""
import numpy as np
import pytest
from scipy import integrate

from coupler.coupling.sphere_cell_overlap import BALL_VOLUME, cell_fractions, corner_volume, \
    cumulative_volume


def _corner_by_quadrature(a, b, c):
    """|B ∩ {X>=a, Y>=b, Z>=c}| as the z-integral of the exact quadrant area of the disk."""
    def quadrant(t):
        r2 = 1.0 - t * t
        if r2 <= a * a + b * b:
            return 0.0
        r = np.sqrt(r2)
        xa, yb = np.sqrt(r2 - b * b), np.sqrt(r2 - a * a)
        return 0.5 * r2 * (np.arccos(b / r) - np.arcsin(a / r)) - 0.5 * (xa * b + yb * a) + a * b
    top = np.sqrt(max(0.0, 1.0 - a * a - b * b))
    if c >= top:
        return 0.0
    return integrate.quad(quadrant, c, top, epsabs=1e-14, epsrel=1e-13, limit=200)[0]


def _box_by_quadrature(x0, x1, y0, y1, z0, z1):
    """|B ∩ box| by nested adaptive quadrature of chord lengths (break points given)."""
    def area(z):          # disk of radius s at height z intersected with [x0,x1]x[y0,y1]
        s2 = 1.0 - z * z
        if s2 <= 0:
            return 0.0
        s = np.sqrt(s2)

        def chord(x):
            c2 = s2 - x * x
            if c2 <= 0:
                return 0.0
            c = np.sqrt(c2)
            return max(0.0, min(y1, c) - max(y0, -c))
        lo, hi = max(x0, -s), min(x1, s)
        if hi <= lo:
            return 0.0
        pts = [p for y in (y0, y1) if y * y < s2 for p in (np.sqrt(s2 - y * y),
                                                           -np.sqrt(s2 - y * y))]
        pts = [p for p in pts if lo < p < hi]
        return integrate.quad(chord, lo, hi, points=pts or None, epsabs=1e-14,
                              epsrel=1e-13, limit=200)[0]
    kinks = {np.sqrt(max(0.0, 1.0 - v)) * sg for v in
             [x * x for x in (x0, x1)] + [y * y for y in (y0, y1)]
             + [x * x + y * y for x in (x0, x1) for y in (y0, y1)] for sg in (1, -1)}
    lo, hi = max(z0, -1.0), min(z1, 1.0)
    pts = sorted(p for p in kinks if lo < p < hi)
    return integrate.quad(area, lo, hi, points=pts or None, epsabs=1e-13, epsrel=1e-12,
                          limit=400)[0]


def test_corner_volume_matches_quadrature():
    rng = np.random.default_rng(3)
    for a, b, c in list(rng.uniform(0, 0.75, (12, 3))) + [(0.0, 0.3, 0.2), (0.0, 0.0, 0.5)]:
        assert corner_volume(a, b, c) == pytest.approx(_corner_by_quadrature(a, b, c),
                                                       abs=1e-13)


def test_corner_volume_special_values():
    assert corner_volume(0, 0, 0) == pytest.approx(BALL_VOLUME / 8, abs=1e-15)
    assert corner_volume(0.6, 0.6, 0.6) == 0.0          # corner outside the ball
    # one constraint only: a quarter of the cap {X >= a}, pi (1-a)^2 (2+a) / 12
    a = 0.37
    assert corner_volume(a, 0, 0) == pytest.approx(np.pi * (1 - a) ** 2 * (2 + a) / 12, abs=1e-15)
    with pytest.raises(ValueError, match=">= 0"):
        corner_volume(-0.1, 0, 0)


def test_cumulative_volume_signs_and_limits():
    assert cumulative_volume(1, 1, 1) == pytest.approx(BALL_VOLUME, abs=1e-15)
    assert cumulative_volume(-1, 0.3, 0.9) == 0.0
    assert cumulative_volume(0, 0, 0) == pytest.approx(BALL_VOLUME / 8, abs=1e-15)
    for x in (-0.7, -0.2, 0.0, 0.4, 0.95):   # a half-space: the cap below x
        below = np.pi * (1 + x) ** 2 * (2 - x) / 3
        assert cumulative_volume(x, 5, 5) == pytest.approx(below, abs=1e-14)
    # mirror symmetry F(x,y,z) + F(-x,y,z) = F(inf,y,z)
    x, y, z = 0.31, -0.22, 0.45
    assert cumulative_volume(x, y, z) + cumulative_volume(-x, y, z) == \
        pytest.approx(cumulative_volume(1, y, z), abs=1e-14)


@pytest.mark.parametrize("case", range(4))
def test_cell_fractions_match_quadrature(case):
    """Fractions of a ball in the cells of a 3 x 2 x 3 stencil (faces in units of R)."""
    rng = np.random.default_rng(10 + case)
    fx = np.array([-1.2, rng.uniform(-0.9, -0.1), rng.uniform(0.1, 0.9), 1.1])
    fy = np.array([-1.0, rng.uniform(-0.8, 0.8), 1.5])
    fz = np.array([-1.3, rng.uniform(-0.9, -0.1), rng.uniform(0.1, 0.9), 1.0])
    w = cell_fractions(fx[:, None], fy[:, None], fz[:, None])[..., 0]
    assert w.shape == (3, 2, 3)
    assert w.sum() == pytest.approx(1.0, abs=1e-14)
    i, j, k = rng.integers(0, 3), rng.integers(0, 2), rng.integers(0, 3)
    ref = _box_by_quadrature(fx[i], fx[i + 1], fy[j], fy[j + 1], fz[k], fz[k + 1])
    assert w[i, j, k] * BALL_VOLUME == pytest.approx(ref, abs=1e-11)


def test_cell_fractions_symmetric_and_refuse_uncovered():
    f = np.array([-1.0, -0.25, 0.25, 1.0])[:, None]
    w = cell_fractions(f, f, f)[..., 0]
    assert np.allclose(w, w[::-1], atol=1e-15) and np.allclose(w, w.transpose(1, 0, 2),
                                                              atol=1e-15)
    with pytest.raises(ValueError, match="does not cover"):
        cell_fractions(np.array([-0.9, 1.0])[:, None], f, f)
