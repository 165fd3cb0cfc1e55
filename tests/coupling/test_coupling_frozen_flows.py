"""Frozen analytic flows: streamfunctions, incompressibility, grid layout, sphere averages."""
import numpy as np
import pytest
from scipy import integrate

from coupler.coupling.frozen_flows import CellularFlow, ShearWave, TaylorGreen, UniformFlow, \
    grid_coordinates, sphere_average_factor

RNG = np.random.default_rng(5)
PTS = RNG.uniform(0, 1, (200, 3))


def _grad(f, p, eps=1e-5):
    """Central differences of a scalar/vector function of points; error O(eps^2 f''')."""
    out = []
    for a in range(3):
        e = np.zeros(3)
        e[a] = eps
        out.append((f(p + e) - f(p - e)) / (2 * eps))
    return out


@pytest.mark.parametrize("flow", [TaylorGreen(A=1.3, n=2), CellularFlow(A=0.7, n=1),
                                  UniformFlow((0.5, -2.0, 0.0))])
def test_streamfunction_gives_the_velocity(flow):
    dpsi = _grad(flow.streamfunction, PTS)
    u = flow.velocity(PTS)
    # eps = 1e-5 and |psi'''| <= A k^2 ~ 200: truncation ~ 1e-8, round-off ~ 1e-11
    assert np.allclose(u[:, 0], dpsi[1], atol=1e-7) and np.allclose(u[:, 1], -dpsi[0], atol=1e-7)
    assert np.all(u[:, 2] == 0)


@pytest.mark.parametrize("flow", [TaylorGreen(n=1), CellularFlow(n=3), ShearWave((1, -2, 2))])
def test_divergence_free(flow):
    du = _grad(flow.velocity, PTS)
    div = du[0][:, 0] + du[1][:, 1] + du[2][:, 2]
    assert np.abs(div).max() < 1e-6


def test_uniform_flow_streamfunction_needs_planar_flow():
    with pytest.raises(ValueError, match="no streamfunction"):
        UniformFlow((1, 0, 1)).streamfunction(PTS)


def test_on_grid_follows_the_slab_convention():
    flow = TaylorGreen(A=1.0, n=1)
    N, x0, nx = 8, 4, 2
    u = flow.on_grid(N, x0, nx)
    assert u.shape == (3, nx, N, N) and u.dtype == np.float64 and u.flags.c_contiguous
    X, Y, Z = grid_coordinates(N, x0, nx)
    i, j, k = 1, 3, 6
    node = np.array([[X[i, j, k], Y[i, j, k], Z[i, j, k]]])
    assert node[0] == pytest.approx([(x0 + i) / N, j / N, k / N])
    assert np.allclose(u[:, i, j, k], flow.velocity(node)[0], atol=0)


def test_sphere_average_factor_is_the_ball_average_of_a_plane_wave():
    for q in (1e-4, 0.3, 1.7, 4.4, 12.0):
        # <cos(k.x)>_ball = (3/R^3) int_0^R r^2 sin(kr)/(kr) dr, radial quadrature
        ref = 3 * integrate.quad(lambda r: r * r * np.sinc(q * r / np.pi), 0, 1,
                                 epsabs=1e-14)[0]
        assert sphere_average_factor(q) == pytest.approx(ref, abs=1e-12)


def test_shear_wave_refuses_compressible_amplitude():
    with pytest.raises(ValueError, match="perpendicular"):
        ShearWave(n=(1, 0, 0), a=(1, 0, 0))
    with pytest.raises(ValueError, match="whole number"):
        TaylorGreen(n=1.5)


def test_both_carrier_flows_offer_the_fluid_source_interface():
    """The coupled run drives a FluidSource; the turbulence solver and the frozen flows
    both have every member it declares."""
    from mpi4py import MPI

    from coupler.coupling.fluid_source import FluidSource
    from coupler.coupling.frozen_source import FrozenFlowSource, frozen_flow
    from coupler.fluid import TurbulenceSolver
    frozen = FrozenFlowSource(frozen_flow("uniform", 0.05), 16, 0.05, 100.0, MPI.COMM_WORLD)
    turbulence = TurbulenceSolver(16, re=100.0, d_s=1.0, comm=MPI.COMM_WORLD)
    for source in (frozen, turbulence):
        assert isinstance(source, FluidSource), type(source).__name__
