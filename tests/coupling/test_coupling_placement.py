"""Initial placement: minimum gap under periodic images, seeds, refusals, LAMMPS data file."""
import itertools

import numpy as np
import pytest
from mpi4py import MPI

from coupler.config import constants

from coupler.particles.placement import count_for_volume_fraction, floc_positions, \
    min_surface_gap, place_particles, volume_fraction, write_lammps_data


def _brute_force_min_gap(pos, d):
    """All pairs against all 27 periodic images (independent of cKDTree)."""
    best = np.inf
    for shift in itertools.product((-1, 0, 1), repeat=3):
        diff = pos[:, None, :] - (pos[None, :, :] + np.array(shift))
        dist = np.sqrt(np.sum(diff ** 2, axis=-1))
        gap = dist - 0.5 * (d[:, None] + d[None, :])
        if shift == (0, 0, 0):
            np.fill_diagonal(gap, np.inf)
        best = min(best, gap.min())
    return best


def test_minimum_gap_respected_under_periodic_images():
    """A dense monodisperse set (solid fraction 0.25): many near misses across the faces."""
    d = np.full(count_for_volume_fraction(0.25, 0.1), 0.1)
    pos = place_particles(d, min_gap=0.004, seed=3)
    assert np.all((pos >= 0) & (pos < 1))
    assert _brute_force_min_gap(pos, d) >= 0.004
    assert min_surface_gap(pos, d) == pytest.approx(_brute_force_min_gap(pos, d), abs=1e-14)
    near_face = np.any((pos < 0.06) | (pos > 0.94), axis=1)
    assert near_face.sum() > 50          # the periodic checks were really exercised


def test_polydisperse_and_default_gap_is_h_co():
    rng = np.random.default_rng(0)
    d = rng.uniform(0.03, 0.09, 800)
    pos = place_particles(d, seed=11)
    assert _brute_force_min_gap(pos, d) >= 0.05 * d.mean()     # h_co = 0.05 mean(D)


def test_reproducible_by_seed():
    d = np.full(500, 0.02)
    a, b, c = (place_particles(d, seed=s) for s in (7, 7, 8))
    assert np.array_equal(a, b) and not np.allclose(a, c)


def test_paper_count():
    assert count_for_volume_fraction(0.00268, 0.008) == 9997   # 10,000 at phi_p = 0.268%
    assert volume_fraction(np.full(10000, 0.008)) == pytest.approx(0.00268, rel=1e-3)


def test_bad_inputs_and_impossible_packings_are_refused():
    with pytest.raises(ValueError, match="positive and finite"):
        place_particles([0.01, -0.01])
    with pytest.raises(ValueError, match="min_gap"):
        place_particles([0.01, 0.01], min_gap=-1.0)
    with pytest.raises(ValueError, match="< box/2"):
        place_particles([0.6])
    with pytest.raises(ValueError, match="jamming fraction"):
        place_particles(np.full(count_for_volume_fraction(0.40, 0.1), 0.1), min_gap=0.0)
    # below jamming but too slow for the bound on proposals: a clear RuntimeError
    d = np.full(count_for_volume_fraction(0.33, 0.1), 0.1)
    with pytest.raises(RuntimeError, match="too dense for random placement"):
        place_particles(d, min_gap=0.0, seed=1, max_proposals=3 * d.size)


def test_flocs_for_the_cost_calibration_are_connected_trees_apart_from_each_other():
    """floc_positions: flocs of 6 (and one of 2) whose members are bonded at the gap, no
    two spheres closer than that, and flocs no closer than h_co to each other."""
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree
    d_p, gap = 0.05, 0.0015 * 0.05
    pos = floc_positions(32, d_p, 6, gap, seed=4)
    assert pos.shape == (32, 3) and np.all((pos >= 0) & (pos < 1))
    assert _brute_force_min_gap(pos, np.full(32, d_p)) >= gap * (1 - 1e-9)
    labels = np.repeat(np.arange(6), 6)[:32]
    tree = cKDTree(pos, boxsize=1.0)
    bonds = tree.sparse_distance_matrix(tree, (d_p + gap) * (1 + 1e-9), output_type="coo_matrix")
    n, comp = connected_components(bonds, directed=False)
    assert n == 6 and all(len(set(comp[labels == k])) == 1 for k in range(6))
    apart = tree.sparse_distance_matrix(tree, d_p * (1 + constants.H_CO), output_type="ndarray")
    assert np.all(labels[apart["i"]] == labels[apart["j"]])       # no pair across flocs
    assert np.array_equal(pos, floc_positions(32, d_p, 6, gap, seed=4))
    with pytest.raises(ValueError, match="per_floc = 0 must be >= 1"):
        floc_positions(10, d_p, 0, gap)


def test_lammps_reads_the_data_file(tmp_path):
    from coupler.particles.lammps_instance import new_lammps
    d = np.array([0.008, 0.01, 0.012, 0.008])
    pos = place_particles(d, seed=2)
    path = tmp_path / "particles.data"
    write_lammps_data(str(path), pos, d, density=2.65, types=[1, 2, 1, 2])
    lmp = new_lammps(comm=MPI.COMM_SELF)
    try:
        for cmd in ("units lj", "atom_style sphere", "atom_modify map array",
                    f"read_data {path}"):
            lmp.command(cmd)
        ids = lmp.numpy.extract_atom("id").copy()
        order = np.argsort(ids)
        x = lmp.numpy.extract_atom("x")[order]
        radius = lmp.numpy.extract_atom("radius")[order]
        rmass = lmp.numpy.extract_atom("rmass")[order]
        types = lmp.numpy.extract_atom("type")[order]
        assert lmp.get_natoms() == 4
        assert np.allclose(x, pos, atol=1e-15, rtol=0)
        assert np.allclose(radius, d / 2, rtol=1e-15)
        assert np.allclose(rmass, np.pi * 2.65 * d ** 3 / 6, rtol=1e-14)
        assert list(types) == [1, 2, 1, 2]
    finally:
        lmp.close()
    with pytest.raises(ValueError, match="types"):
        write_lammps_data(str(path), pos, d, density=1.0, types=0)
