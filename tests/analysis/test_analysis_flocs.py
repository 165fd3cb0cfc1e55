"""Floc detection and geometry on hand-built configurations with known answers."""
import numpy as np
import pytest

from coupler.analysis.flocs import bonded_pairs, find_flocs

D = 0.008          # the paper's primary diameter
R = D / 2


def chain(n, start=(0.3, 0.4, 0.5), direction=(1.0, 0.0, 0.0), gap=0.0):
    d = np.asarray(direction) / np.linalg.norm(direction)
    return np.asarray(start) + np.arange(n)[:, None] * (D + gap) * d


def cuboctahedron(centre=(0.5, 0.5, 0.5)):
    """A centre sphere and its 12 FCC neighbours, all at centre distance D (touching)."""
    v = [(a, b, 0) for a in (-1, 1) for b in (-1, 1)]
    v += [(a, 0, b) for a in (-1, 1) for b in (-1, 1)]
    v += [(0, a, b) for a in (-1, 1) for b in (-1, 1)]
    v = np.array(v, dtype=float) * D / np.sqrt(2)
    return np.vstack([[0, 0, 0], v]) + np.asarray(centre)


@pytest.mark.parametrize("n", [2, 3, 7, 25])
def test_straight_chain_of_touching_spheres(n):
    f = find_flocs(chain(n), np.full(n, R), [1, 1, 1])
    assert f.n_flocs == 1 and f.n_p[0] == n
    assert f.d_f[0] == pytest.approx(n * D, rel=1e-12)          # D_f = N D_p
    assert f.n_f[0] == pytest.approx(1.0, rel=1e-12)            # n_f = 1
    if n > 2:   # D_g = 2 sqrt(var) with var = D^2 (n^2 - 1)/12 for equally spaced centres
        assert f.d_g[0] == pytest.approx(2 * D * np.sqrt((n * n - 1) / 12), rel=1e-12)
    else:
        assert f.d_g[0] == pytest.approx(np.sqrt(1.6) * D, rel=1e-12)  # paper's N_p = 2 value


def test_single_particle_conventions():
    f = find_flocs(np.array([[0.5, 0.5, 0.5]]), np.array([R]), [1, 1, 1])
    assert (f.n_flocs, f.d_f[0], f.d_g[0], f.n_f[0]) == (1, D, D, 1.0)


def test_compact_cluster():
    x = cuboctahedron()
    f = find_flocs(x, np.full(13, R), [1, 1, 1])
    assert f.n_flocs == 1
    assert f.d_f[0] == pytest.approx(3 * D, rel=1e-12)                  # 2 D + D_p
    assert f.d_g[0] == pytest.approx(2 * D * np.sqrt(12 / 13), rel=1e-12)
    assert f.n_f[0] == pytest.approx(np.log(13) / np.log(3), rel=1e-12)  # 2.335: compact
    np.testing.assert_allclose(f.centre[0], [0.5, 0.5, 0.5], atol=1e-15)


@pytest.mark.parametrize("shape", ["chain", "cluster"])
def test_floc_across_periodic_boundary_matches_unwrapped(shape):
    base = chain(9, direction=(1, 2, 2)) if shape == "chain" else cuboctahedron()
    radii = np.full(len(base), R)
    ref = find_flocs(base, radii, [1, 1, 1])
    # Move it so that it straddles the corner of the box (all three faces), then wrap.
    shift = np.array([1.0, 1.0, 1.0]) - base.mean(axis=0)
    wrapped = np.mod(base + shift, 1.0)
    assert np.ptp(wrapped, axis=0).min() > 0.5                        # really split
    f = find_flocs(wrapped, radii, [1, 1, 1])
    assert f.n_flocs == 1 and not f.percolating[0]
    for attr in ("d_f", "d_g", "n_f"):
        assert getattr(f, attr)[0] == pytest.approx(getattr(ref, attr)[0], rel=1e-10)
    np.testing.assert_allclose(f.centre[0], np.mod(ref.centre[0] + shift, 1.0), atol=1e-12)
    # Without periodic boundaries the pieces are separate flocs.
    assert find_flocs(wrapped, radii, None, periodic=False).n_flocs > 1


def test_threshold_exactly_at_half_cohesive_range():
    # Exactly representable numbers: R = 1, hco = 0.5 -> h_co = hco (R_i + R_j) = 1, so the
    # bond threshold is a centre distance of 2 + 0.5 = 2.5 (box 16: minimum image is exact).
    box = np.array([16.0, 16.0, 16.0])
    radii = np.array([1.0, 1.0])
    at = np.array([[1.0, 1.0, 1.0], [3.5, 1.0, 1.0]])
    assert bonded_pairs(at, radii, box, hco=0.5).shape[0] == 0        # strict: gap < h_co/2
    below = at.copy()
    below[1, 0] = np.nextafter(3.5, 0.0)
    assert bonded_pairs(below, radii, box, hco=0.5).shape[0] == 1


@pytest.mark.parametrize("side, bonded", [(-1, True), (+1, False)])
def test_threshold_both_sides_at_paper_scale(side, bonded):
    h_half = 0.5 * 0.05 * D                                           # h_co/2 = 2e-4
    gap = h_half * (1 + side * 1e-9)
    x = np.array([[0.999 - R, 0.2, 0.7], [0.999 + R + gap, 0.2, 0.7]]) % 1.0   # across x = 1
    f = find_flocs(x, np.full(2, R), [1, 1, 1], hco=0.05)
    assert (f.n_flocs == 1) is bonded


def test_unequal_radii_threshold_uses_pair_mean_diameter():
    r1, r2 = 0.004, 0.002
    h_half = 0.5 * 0.05 * (r1 + r2)                    # 1.5e-4: neither 2e-4 nor 1e-4
    for gap, bonded in ((1.4e-4, True), (1.6e-4, False)):
        x = np.array([[0.5, 0.5, 0.5], [0.5 + r1 + r2 + gap, 0.5, 0.5]])
        assert (bonded_pairs(x, np.array([r1, r2]), np.ones(3)).shape[0] == 1) is bonded
        assert (gap < h_half) is bonded
    # Touching pair: centre of mass with weights R^3, D_f = 2 max(|x_i - x_c| + R_i).
    x = np.array([[0.5, 0.5, 0.5], [0.5 + r1 + r2, 0.5, 0.5]])
    f = find_flocs(x, np.array([r1, r2]), [1, 1, 1])
    xc = 0.5 + (r1 + r2) * r2 ** 3 / (r1 ** 3 + r2 ** 3)
    assert f.centre[0, 0] == pytest.approx(xc, rel=1e-14)
    assert f.d_f[0] == pytest.approx(2 * max(xc - 0.5 + r1, 0.5 + r1 + r2 - xc + r2), rel=1e-12)
    assert f.d_p[0] == pytest.approx(r1 + r2)           # mean primary diameter
    assert f.n_f[0] == 1.0


def test_many_flocs_labels_and_counts():
    parts = [chain(1, start=(0.1, 0.1, 0.1)), chain(2, start=(0.3, 0.1, 0.1)),
             chain(3, start=(0.6, 0.1, 0.1)), cuboctahedron((0.2, 0.6, 0.6))]
    x = np.vstack(parts)
    f = find_flocs(x, np.full(len(x), R), [1, 1, 1])
    assert sorted(f.n_p.tolist()) == [1, 2, 3, 13]
    sizes = np.bincount(f.labels)
    assert sizes[f.labels[0]] == 1 and sizes[f.labels[-1]] == 13


def test_box_spanning_floc_is_flagged():
    n = int(round(1.0 / D))          # 125 touching spheres close the loop around x
    x = np.column_stack([np.arange(n) * (1.0 / n), np.full(n, 0.5), np.full(n, 0.5)])
    f = find_flocs(x, np.full(n, R), [1, 1, 1])
    assert f.n_flocs == 1 and f.percolating[0]


def test_bad_radii_are_refused():
    with pytest.raises(ValueError, match="radii"):
        find_flocs(np.zeros((2, 3)) + 0.5, np.array([R, -R]), [1, 1, 1])


def test_frame_summary_of_a_known_frame():
    """One frame with a 3-chain, a touching pair, a 13-sphere cuboctahedron and 4 single
    spheres (far apart), eta = 2.5 D_p: every per-frame statistic of paper section 4 by hand.
    D_f: 3, 2, 3, 1 (x4) D; D_g: 2 D sqrt(8/12), sqrt(1.6) D (the paper's N_p = 2 value),
    2 D sqrt(12/13), D; n_f: 1, 1, ln 13/ln 3, 1; n_f,lar over N_p >= 3 only (the chain and
    the cluster); big flocs (D_f > eta): the chain and the cluster."""
    from coupler.analysis.statistics import frame_summary

    parts = [chain(3, start=(0.1, 0.1, 0.1)), chain(2, start=(0.1, 0.6, 0.1)),
             cuboctahedron(centre=(0.6, 0.6, 0.6))]
    singles = np.array([[0.1, 0.1, 0.8], [0.4, 0.1, 0.8], [0.7, 0.1, 0.8], [0.8, 0.8, 0.1]])
    x = np.vstack(parts + [singles])
    f = find_flocs(x, np.full(len(x), R), [1, 1, 1])
    s = frame_summary(f, eta=2.5 * D)
    nf_cluster = np.log(13) / np.log(3)
    assert (s["N"], s["N_f"], s["N_f_1"], s["N_f_2"], s["N_f_3"], s["N_f_gt3"]) == (22, 7, 4, 1, 1, 1)
    assert s["N_p_mean"] == pytest.approx(22 / 7, rel=1e-12)
    assert s["D_f_mean"] == pytest.approx(12 * D / 7, rel=1e-12)
    d_g = [2 * D * np.sqrt(8 / 12), np.sqrt(1.6) * D, 2 * D * np.sqrt(12 / 13)] + [D] * 4
    assert s["D_g_mean"] == pytest.approx(np.mean(d_g), rel=1e-12)
    assert s["n_f_mean"] == pytest.approx((6 + nf_cluster) / 7, rel=1e-12)
    assert s["n_f_lar_mean"] == pytest.approx((1 + nf_cluster) / 2, rel=1e-12)
    assert s["D_f_max"] == pytest.approx(3 * D, rel=1e-12)
    assert s["N_f_big"] == 2 and s["theta_big"] == pytest.approx(2 / 7, rel=1e-12)
    assert s["N_f_percolating"] == 0
