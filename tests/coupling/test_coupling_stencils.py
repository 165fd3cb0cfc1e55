"""Sampling stencils: weights, what each method reproduces exactly, and the method rule."""
import numpy as np
import pytest

from coupler.coupling.frozen_flows import sphere_average_factor
from coupler.coupling.stencils import choose_methods, nearest_stencil, trilinear_stencil, \
    volume_stencil, volume_stencil_widths


def _apply(start, w, field):
    """sum_k w_k field(node_k) for a stencil; field takes node coordinates (3, ...)."""
    mx, my, mz, n = w.shape
    ax = [start[a][None, :] + np.arange(m)[:, None] for a, m in enumerate((mx, my, mz))]
    X, Y, Z = ax[0][:, None, None], ax[1][None, :, None], ax[2][None, None, :]
    return np.sum(w * field(X, Y, Z), axis=(0, 1, 2))


def _first_moment_offset(x, rho, terms=20000):
    """Poisson summation: sum_k phi_k x_k - x = (1/pi) sum_m (-1)^m S(2 pi m rho)
    sin(2 pi m x)/m (node units; x from a node). Truncation error < S-tail ~ 1e-9."""
    m = np.arange(1, terms + 1)
    return np.sum((-1.0) ** m * sphere_average_factor(2 * np.pi * m * rho)
                  * np.sin(2 * np.pi * m * np.asarray(x)[:, None]) / m, axis=1) / np.pi


RNG = np.random.default_rng(7)
XI = RNG.uniform(-3, 40, (3, 300))


@pytest.mark.parametrize("rho", [0.5, 0.512, 0.8, 1.7, 3.2])
def test_volume_weights_sum_to_one_and_are_nonnegative(rho):
    start, w = volume_stencil(XI, np.full(XI.shape[1], rho))
    # normalised: the sum is 1 up to the round-off of summing S = m^3 terms, S * eps
    assert np.allclose(w.sum(axis=(0, 1, 2)), 1.0, atol=w[..., 0].size * 2.3e-16, rtol=0)
    assert w.min() >= -1e-15
    # every stencil node's cell meets the sphere: widths as small as possible per axis
    assert w.shape[0] == volume_stencil_widths(XI, np.full(XI.shape[1], rho)).max()


def test_volume_weights_do_not_depend_on_the_company_they_keep():
    """A particle's weights are bitwise the same alone, in a subset or in another order
    (needed for 1 vs 2 ranks and resumed runs to agree exactly)."""
    rho = np.full(XI.shape[1], 0.512)
    start, w = volume_stencil(XI, rho, (3, 3, 3))
    for sub in (slice(4, 5), slice(7, 200, 3), np.arange(XI.shape[1])[::-1]):
        s2, w2 = volume_stencil(XI[:, sub], rho[sub], (3, 3, 3))
        assert np.array_equal(w2, w[..., sub]) and np.array_equal(s2, start[:, sub])


def test_trilinear_and_nearest_weights_sum_to_one():
    for start, w in (trilinear_stencil(XI), nearest_stencil(XI)):
        assert np.allclose(w.sum(axis=(0, 1, 2)), 1.0, atol=1e-15, rtol=0)
        assert w.min() >= 0


@pytest.mark.parametrize("rho", [0.512, 1.3])
def test_volume_average_reproduces_uniform_field(rho):
    start, w = volume_stencil(XI, np.full(XI.shape[1], rho))
    assert np.allclose(_apply(start, w, lambda X, Y, Z: 0 * X + 2.5), 2.5, atol=1e-14, rtol=0)


@pytest.mark.parametrize("rho", [0.512, 1.3])
def test_volume_average_linear_field_exact_at_symmetric_centres(rho):
    """Centres on a node or midway between nodes (each axis): the weights are mirror
    symmetric about the centre, so a linear field's volume average is its centre value."""
    half = RNG.integers(0, 2, (3, 50)) * 0.5
    xi = RNG.integers(-5, 30, (3, 50)) + half
    start, w = volume_stencil(xi, np.full(50, rho))
    g = np.array([0.3, -1.7, 2.2])
    lin = _apply(start, w, lambda X, Y, Z: 1.0 + g[0] * X + g[1] * Y + g[2] * Z)
    assert np.allclose(lin, 1.0 + g @ xi, atol=1e-12, rtol=0)


@pytest.mark.parametrize("rho", [0.512, 0.8, 1.7])
def test_volume_average_linear_field_offset_is_the_poisson_series(rho):
    """At general centres the volume average of ``x`` is ``x + delta(x)`` with delta the
    Poisson series of the module docstring -- not exact, up to 0.09 h at D_p/h = 1.024;
    agreement to 1e-9 is a sharp check of every weight's exactness."""
    start, w = volume_stencil(XI, np.full(XI.shape[1], rho))
    for axis in range(3):
        avg = _apply(start, w, lambda *XYZ: XYZ[axis] + 0.0)
        frac = XI[axis] - np.floor(XI[axis])
        assert np.allclose(avg - XI[axis], _first_moment_offset(frac, rho), atol=1e-9, rtol=0)
    if rho == 0.512:
        assert np.abs(avg - XI[2]).max() > 0.08          # the bias is real at the paper's D/h


def test_trilinear_exact_for_linear_and_multilinear_fields():
    start, w = trilinear_stencil(XI)
    f = lambda X, Y, Z: 1.5 - 0.4 * X + 2.0 * Y + 0.7 * Z + 0.1 * X * Y * Z  # noqa: E731
    assert np.allclose(_apply(start, w, f), f(*XI), atol=1e-10, rtol=1e-13)


def test_nearest_picks_the_nearest_node():
    nodes = RNG.integers(-4, 20, (3, 40)).astype(float)
    start, w = nearest_stencil(nodes)
    assert np.array_equal(start, nodes.astype(np.int64)) and np.all(w == 1)
    off = nodes + RNG.uniform(-0.49, 0.49, nodes.shape)
    assert np.array_equal(nearest_stencil(off)[0], nodes.astype(np.int64))


def test_method_rule_and_refusals():
    h = 1 / 128
    d = np.array([0.008, 0.004, h])
    assert list(choose_methods(d, h)) == ["volume", "trilinear", "volume"]
    assert list(choose_methods(d, h, "nearest")) == ["nearest"] * 3
    with pytest.raises(ValueError, match=r"D_p >= h.*trilinear"):
        choose_methods(d, h, "volume")
    with pytest.raises(ValueError, match="positive and finite"):
        choose_methods([0.008, -0.001], h)
    with pytest.raises(ValueError, match="positive and finite"):
        choose_methods([np.nan], h)
    with pytest.raises(ValueError, match="unknown sampling method"):
        choose_methods(d, h, "spline")
    with pytest.raises(ValueError, match="R/h >= 1/2"):
        volume_stencil(XI[:, :3], np.full(3, 0.3))
