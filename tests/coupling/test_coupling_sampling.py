"""Sampling a grid field at particles: convergence, periodic wrap, MPI, bad inputs."""
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from mpi4py import MPI

from coupler.coupling.frozen_flows import ShearWave, UniformFlow, sphere_average_factor
from coupler.coupling.sampling import SlabSampler, exchange_ghost_planes, sample_velocity, \
    slab_range

CHILD = os.path.join(os.path.dirname(__file__), "coupling_mpi_sampling_child.py")
WAVE = ShearWave(n=(2, 1, 1), phase=0.3)          # |k| = 2 pi sqrt(6)
RNG = np.random.default_rng(1)
POS = RNG.uniform(0, 1, (300, 3))


def _max_err(method, n_grid, diameter, reference):
    return np.abs(sample_velocity(WAVE.on_grid(n_grid), POS, diameter, method)
                  - reference).max()


def test_volume_average_converges_to_the_sphere_average():
    """At fixed D_p the volume average tends to the exact sphere average S(kR) u(x_p). The
    leading error is the cells' own averaging, a factor prod_j sinc(k_j h/2) ~ 1 - (|k|h)^2/24
    (the aliasing terms carry S(2 pi R/h) ~ (h/R)^2 and fall faster), so the error ratio
    per halving of h tends to 4 and the error to (|k|h)^2/24."""
    D = 0.1
    exact = WAVE.sphere_average(POS, D / 2)
    errs = [_max_err("volume", n, D, exact) for n in (16, 32, 64)]
    assert errs[0] / errs[1] > 3.5 and errs[1] / errs[2] > 3.8
    k2h2 = np.sum(WAVE.kvec ** 2) / 64 ** 2
    assert errs[2] == pytest.approx(k2h2 / 24, rel=0.1)


def test_interpolation_converges_to_the_point_value_not_the_sphere_average():
    D = 0.1
    point, avg = WAVE.velocity(POS), WAVE.sphere_average(POS, D / 2)
    e32, e64 = (_max_err("trilinear", n, D, point) for n in (32, 64))
    assert e32 / e64 == pytest.approx(4.0, rel=0.15)            # second order
    # against the sphere average it stalls at |1 - S(kR)| max|u|: the particle's finite size
    plateau = np.abs(point - avg).max()
    assert _max_err("trilinear", 64, D, avg) == pytest.approx(plateau, rel=0.15)
    assert _max_err("nearest", 64, D, point) > 10 * e64         # first order, much worse


def test_sampler_equals_the_reference_stencils():
    """The sampler's compiled paths (the fused trilinear one included) give what the
    numpy stencils of coupler.coupling.stencils give, node by node."""
    from coupler.coupling.stencils import nearest_stencil, trilinear_stencil, volume_stencil
    n = 16
    u = RNG.standard_normal((3, n, n, n))
    xi = (POS * n).T
    for method, (start, w) in (("trilinear", trilinear_stencil(xi)),
                               ("nearest", nearest_stencil(xi)),
                               ("volume", volume_stencil(xi, np.full(xi.shape[1], 0.8)))):
        mx, my, mz, k = w.shape
        ix = [np.mod(start[a][None, :] + np.arange(m)[:, None], n)
              for a, m in enumerate((mx, my, mz))]
        nodes = u[:, ix[0][:, None, None], ix[1][None, :, None], ix[2][None, None, :]]
        ref = np.sum(w * nodes, axis=(1, 2, 3)).T
        got = sample_velocity(u, POS, 1.6 / n, method)
        assert np.allclose(got, ref, atol=1e-14, rtol=0), method


def test_uniform_flow_is_sampled_exactly_by_every_method():
    u = UniformFlow((0.4, -1.0, 2.0)).on_grid(8)
    pos = RNG.uniform(-1, 2, (50, 3))
    for method in ("volume", "trilinear", "nearest"):
        got = sample_velocity(u, pos, 0.3, method)
        assert np.allclose(got, [0.4, -1.0, 2.0], atol=1e-14, rtol=0)


@pytest.mark.parametrize("method", ["volume", "trilinear", "nearest"])
def test_periodic_wrap_at_the_box_faces(method):
    """Particles at the faces and corners, and their periodic images, sample the same value,
    as accurately as interior particles do."""
    n_grid, D = 32, 0.1
    u = WAVE.on_grid(n_grid)
    pos = np.array([[0.0, 0.0, 0.0], [1 - 1e-13, 0.5, 0.999], [0.01, 0.99, 0.02],
                    [0.5, 1 - 1e-9, 0.0], [0.998, 0.003, 0.5]])
    base = sample_velocity(u, pos, D, method)
    for shift in ([1, 0, 0], [-1, 2, -3], [0, -1, 1]):
        assert np.allclose(sample_velocity(u, pos + shift, D, method), base, atol=1e-12,
                           rtol=0)
    ref = WAVE.sphere_average(pos, D / 2) if method == "volume" else WAVE.velocity(pos)
    interior = _max_err(method, n_grid, D, WAVE.sphere_average(POS, D / 2) if method ==
                        "volume" else WAVE.velocity(POS))
    assert np.abs(base - ref).max() <= 1.5 * interior


def test_any_number_of_components_and_the_summary():
    """One stencil serves any field: a scalar, or the 9 gradient components, sampled at
    once equal the components sampled one by one."""
    sampler = SlabSampler(32, comm=MPI.COMM_SELF)
    d = np.where(np.arange(POS.shape[0]) % 2, 0.05, 0.02)    # volume and trilinear
    sampler.prepare(POS, d)
    f = RNG.standard_normal((9, 32, 32, 32))
    f.setflags(write=False)                 # e.g. a frozen flow's read-only field
    together = sampler.sample(f)
    assert together.shape == (POS.shape[0], 9)
    for c in (0, 4, 8):
        assert np.array_equal(sampler.sample(f[c:c + 1])[:, 0], together[:, c])
    info = sampler.summary
    assert info["routed_away"] == 0 and info["ghost_planes"] >= 1
    assert sum(info["stencils"].values()) == POS.shape[0]
    assert {k[0] for k in info["stencils"]} == {"volume", "trilinear"}


def test_polydisperse_volume_average_is_per_particle():
    """Sizes needing different stencil widths, sampled together, give what each size gives
    alone (groups by width do not mix particles)."""
    d = np.array([0.07, 0.13, 0.2, 0.07, 0.31, 0.13] * 10)
    pos = RNG.uniform(0, 1, (d.size, 3))
    u = WAVE.on_grid(16)
    together = sample_velocity(u, pos, d, "volume")
    for size in np.unique(d):
        sel = d == size
        assert np.allclose(together[sel], sample_velocity(u, pos[sel], size, "volume"),
                           atol=1e-15, rtol=0)
    # and each is close to its own exact sphere average (h = 1/16, D/h = 1.1 to 5), within
    # the cell-averaging error (|k|h)^2/24 plus |k| times the largest first-moment offset,
    # |delta| <= sqrt(3) (h/pi) sum_m |S(2 pi m R/h)|/m (stencils module docstring)
    h, m = 1 / 16, np.arange(1, 4001)
    offset = max(np.sqrt(3) * h / np.pi * np.sum(np.abs(sphere_average_factor(
        2 * np.pi * m * r / h)) / m) for r in np.unique(d) / 2)
    k = np.linalg.norm(WAVE.kvec)
    bound = np.linalg.norm(WAVE.a) * ((k * h) ** 2 / 24 + k * offset)
    assert np.abs(together - WAVE.sphere_average(pos, d / 2)).max() < bound


def test_ghost_exchange_on_one_rank_is_the_periodic_wrap():
    u = RNG.standard_normal((3, 8, 8, 8))
    ghost = exchange_ghost_planes(u, 2, MPI.COMM_SELF)
    assert np.array_equal(ghost[:, :2], u[:, 6:]) and np.array_equal(ghost[:, 2:], u[:, :2])


@pytest.mark.mpi
def test_two_ranks_match_one_rank(tmp_path, mpirun, child_env):
    """Under a real mpirun -np 2: ghost planes and routing give the serial answer."""
    # -m mpi4py: an exception on one rank aborts the job instead of hanging the other
    run = subprocess.run([mpirun, "-np", "2", sys.executable, "-m", "mpi4py", CHILD,
                          str(tmp_path)], env=child_env, check=True, timeout=120,
                         capture_output=True, text=True)
    routed = re.search(r"routed particles: (\d+)", run.stdout)
    assert routed and int(routed.group(1)) > 0            # the routing path really ran
    subprocess.run([sys.executable, CHILD, str(tmp_path)], env=child_env, check=True,
                   timeout=120)
    assert "bad input refused everywhere: rank 1: particle" in run.stdout
    assert re.search(r"margin 0.0: routed [1-9]", run.stdout)
    assert "margin 0.07: routed 0, ghost planes 3" in run.stdout
    for method in ("auto", "volume", "nearest", "empty", "margin0.0", "margin0.07"):
        a, b = (np.load(tmp_path / f"uf_{method}_np{p}.npy") for p in (1, 2))
        if method in ("auto", "volume", "nearest"):
            assert np.array_equal(np.load(tmp_path / f"ids_{method}_np1.npy"),
                                  np.load(tmp_path / f"ids_{method}_np2.npy"))
        # each particle's weights come from its global node coordinates, one particle at a
        # time, and are summed in a fixed order: bitwise the same on 1 and 2 ranks
        assert np.array_equal(a, b), method


def test_bad_inputs_are_refused_with_clear_messages():
    sampler = SlabSampler(16, comm=MPI.COMM_SELF)
    with pytest.raises(RuntimeError, match="before prepare"):
        sampler.sample(np.zeros((3, 16, 16, 16)))
    with pytest.raises(ValueError, match="non-finite position"):
        sampler.prepare([[0.1, np.nan, 0.2]], 0.1)
    with pytest.raises(ValueError, match="positive and finite"):
        sampler.prepare([[0.1, 0.1, 0.2]], -0.1)
    with pytest.raises(ValueError, match="one per particle"):
        sampler.prepare(np.zeros((3, 3)), [0.1, 0.1])
    sampler.prepare([[0.1, 0.1, 0.2]], 0.1)
    with pytest.raises(ValueError, match=r"expected \(C, 16, 16, 16\)"):
        sampler.sample(np.zeros((3, 16, 16, 8)))
    with pytest.raises(ValueError, match="D_p >= h"):
        SlabSampler(16, comm=MPI.COMM_SELF, method="volume").prepare([[0.5, 0.5, 0.5]], 0.05)
    with pytest.raises(ValueError, match="unknown sampling method"):
        SlabSampler(16, comm=MPI.COMM_SELF, method="cubic")
    with pytest.raises(ValueError, match="multiple of the number of ranks"):
        slab_range(18, 0, 4)
    with pytest.raises(ValueError, match="ghost width"):
        exchange_ghost_planes(np.zeros((3, 2, 4, 4)), 3, MPI.COMM_SELF)
