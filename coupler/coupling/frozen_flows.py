"""Analytic velocity fields for scenes that need no fluid solver.

Each flow is divergence-free and periodic in the unit box (except that the uniform flow's
streamfunction is not periodic), evaluated either at points (``velocity(points)``, (n, 3))
or on the team's grid (``on_grid(N, x_start, nx)``, (3, nx, N, N), node ``(i, j, k)`` at
``(i, j, k) / N``). Velocities are in units of ``U0``, lengths of ``L0`` (box edge 1).

Flows with ``w = 0`` have a streamfunction ``psi`` with ``u = d psi/dy``, ``v = -d psi/dx``;
tracers keep ``psi`` constant (in each plane ``z = const``, for the frozen Taylor--Green
vortex), which is what tracer tests check.

* :class:`UniformFlow` -- ``u = U`` (Stokes relaxation scenes).
* :class:`TaylorGreen` -- the 3-D Taylor--Green vortex, frozen at its initial form
  ``(A sin kx cos ky cos kz, -A cos kx sin ky cos kz, 0)``, ``k = 2 pi n``. Not a steady
  solution of Navier--Stokes (it decays and, in 3-D, develops ``w``); frozen on purpose.
* :class:`CellularFlow` -- the 2-D cellular flow ``psi = (U/k) sin kx sin ky``: a steady
  Euler solution (its vorticity is a function of ``psi``), the kind of frozen cellular
  flow of the group's earlier flocculation study (Zhao et al. 2020).
* :class:`ShearWave` -- one Fourier mode ``u = a cos(k.x + phase)``, ``a . k = 0``, whose
  exact average over a sphere of radius ``R`` is ``S(|k| R)`` times its value at the centre,
  ``S(q) = 3 (sin q - q cos q)/q^3`` (the sampling tests' known answer).
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


def _points(points) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {p.shape}")
    return p


def grid_coordinates(n_grid: int, x_start: int = 0, nx: int | None = None):
    """Node coordinates ``X, Y, Z`` (each (nx, N, N)) of a slab of the N^3 grid."""
    nx = n_grid - x_start if nx is None else nx
    h = 1.0 / n_grid
    x = (x_start + np.arange(nx)) * h
    y = np.arange(n_grid) * h
    return np.meshgrid(x, y, y, indexing="ij")


def sphere_average_factor(q) -> np.ndarray:
    """``S(q) = 3 (sin q - q cos q) / q^3``: the average of ``exp(i k.x)`` over a ball of
    radius R divided by its value at the centre, ``q = |k| R`` (dimensionless); S(0) = 1."""
    q = np.asarray(q, dtype=float)
    small = np.abs(q) < 1e-3
    qs = np.where(small, 1.0, q)
    exact = 3.0 * (np.sin(qs) - qs * np.cos(qs)) / qs ** 3
    return np.where(small, 1.0 - q ** 2 / 10.0 + q ** 4 / 280.0, exact)


class _Flow(ABC):
    """Common interface: ``velocity(points)`` and ``on_grid(N, x_start, nx)``."""

    @abstractmethod
    def velocity(self, points) -> np.ndarray:
        """Velocity (U0) at points (n, 3) in L0; returns (n, 3)."""

    def on_grid(self, n_grid: int, x_start: int = 0, nx: int | None = None) -> np.ndarray:
        """Velocity on the nodes of a slab, shape (3, nx, N, N), C order, float64."""
        X, Y, Z = grid_coordinates(n_grid, x_start, nx)
        pts = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
        return np.ascontiguousarray(self.velocity(pts).T.reshape((3,) + X.shape))


class UniformFlow(_Flow):
    """``u = U`` everywhere (``U`` a 3-vector, units of U0)."""

    def __init__(self, U=(1.0, 0.0, 0.0)):
        self.U = np.asarray(U, dtype=float).reshape(3)

    def velocity(self, points) -> np.ndarray:
        return np.broadcast_to(self.U, _points(points).shape).copy()

    def streamfunction(self, points) -> np.ndarray:
        """``psi = U_x y - U_y x`` (exists only for ``U_z = 0``; not periodic)."""
        if self.U[2] != 0.0:
            raise ValueError("a uniform flow with U_z != 0 has no streamfunction "
                             "psi(x, y) in the (x, y) plane")
        p = _points(points)
        return self.U[0] * p[:, 1] - self.U[1] * p[:, 0]


class TaylorGreen(_Flow):
    """Frozen 3-D Taylor--Green vortex, amplitude ``A`` (U0), ``n`` periods per box edge.

    ``u = A sin kx cos ky cos kz``, ``v = -A cos kx sin ky cos kz``, ``w = 0``, ``k = 2 pi n``.
    """

    def __init__(self, A: float = 1.0, n: int = 1):
        if int(n) != n or n < 1:
            raise ValueError(f"TaylorGreen needs a whole number of periods n >= 1, got {n}")
        self.A, self.k = float(A), 2.0 * np.pi * int(n)

    def velocity(self, points) -> np.ndarray:
        p = _points(points)
        sx, sy = np.sin(self.k * p[:, 0]), np.sin(self.k * p[:, 1])
        cx, cy, cz = (np.cos(self.k * p[:, a]) for a in range(3))
        return self.A * np.stack([sx * cy * cz, -cx * sy * cz, np.zeros_like(sx)], axis=1)

    def streamfunction(self, points) -> np.ndarray:
        """``psi = (A/k) sin kx sin ky cos kz`` (``u = d psi/dy``, ``v = -d psi/dx``)."""
        p = _points(points)
        return (self.A / self.k) * np.sin(self.k * p[:, 0]) * np.sin(self.k * p[:, 1]) \
            * np.cos(self.k * p[:, 2])


class CellularFlow(TaylorGreen):
    """2-D cellular flow ``psi = (U/k) sin kx sin ky``, ``k = 2 pi n`` (U0; n periods per box,
    i.e. 2n x 2n counter-rotating cells of side 1/(2n)). Steady Euler solution, ``w = 0``."""

    def velocity(self, points) -> np.ndarray:
        p = _points(points)
        sx, sy = np.sin(self.k * p[:, 0]), np.sin(self.k * p[:, 1])
        cx, cy = np.cos(self.k * p[:, 0]), np.cos(self.k * p[:, 1])
        return self.A * np.stack([sx * cy, -cx * sy, np.zeros_like(sx)], axis=1)

    def streamfunction(self, points) -> np.ndarray:
        """``psi = (U/k) sin kx sin ky``."""
        p = _points(points)
        return (self.A / self.k) * np.sin(self.k * p[:, 0]) * np.sin(self.k * p[:, 1])


class ShearWave(_Flow):
    """One real Fourier mode ``u = a cos(k.x + phase)``, ``k = 2 pi n`` (n integer 3-vector).

    ``a`` (U0) must be perpendicular to ``n`` (divergence-free).
    """

    def __init__(self, n=(1, 2, 3), a=None, phase: float = 0.0):
        self.n = np.asarray(n, dtype=int).reshape(3)
        if not np.any(self.n):
            raise ValueError("ShearWave needs a non-zero wave vector n")
        self.kvec = 2.0 * np.pi * self.n
        if a is None:  # a unit vector perpendicular to k
            trial = np.eye(3)[np.argmin(np.abs(self.n))]
            a = np.cross(self.kvec, trial)
            a /= np.linalg.norm(a)
        self.a = np.asarray(a, dtype=float).reshape(3)
        if abs(self.a @ self.kvec) > 1e-12 * np.linalg.norm(self.a) * np.linalg.norm(self.kvec):
            raise ValueError("ShearWave amplitude a must be perpendicular to k (div u = 0)")
        self.phase = float(phase)

    def velocity(self, points) -> np.ndarray:
        p = _points(points)
        return np.cos(p @ self.kvec + self.phase)[:, None] * self.a[None, :]

    def sphere_average(self, points, radius) -> np.ndarray:
        """Exact average of the velocity over spheres of ``radius`` (L0) centred at points."""
        return sphere_average_factor(np.linalg.norm(self.kvec) * np.asarray(radius))[..., None] \
            * self.velocity(points)
