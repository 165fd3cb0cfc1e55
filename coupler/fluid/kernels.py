"""Fused elementwise kernels of the spectral step (numba, compiled once and cached).

Done as chains of numpy ufuncs, the curl, cross product, projection and Runge-Kutta
combinations take ~40 passes over full-size arrays per stage and cost twice the FFTs
(benchmarks/fluid_step_cost.py); each kernel here is a single pass. Spectral arrays are
(3, N, nyl, nzh) complex, physical ones (3, nxl, N, N) float; ``kx, ky, kz`` are the 1-D
wavenumbers 2 pi n of the local slab (units 1/L0), ``mx, my, mz`` the 1-D 2/3-rule masks
(1.0 kept, 0.0 dropped).
"""
from __future__ import annotations

import numpy as np
from numba import njit

_OPTS = dict(cache=True, nogil=True, fastmath=False, boundscheck=False)


@njit(**_OPTS)
def curl(uh, kx, ky, kz, out):
    """out = i k x uh (spectral vorticity, 1/T0)."""
    for i in range(uh.shape[1]):
        for j in range(uh.shape[2]):
            for m in range(uh.shape[3]):
                u, v, w = uh[0, i, j, m], uh[1, i, j, m], uh[2, i, j, m]
                out[0, i, j, m] = 1j * (ky[j] * w - kz[m] * v)
                out[1, i, j, m] = 1j * (kz[m] * u - kx[i] * w)
                out[2, i, j, m] = 1j * (kx[i] * v - ky[j] * u)


@njit(**_OPTS)
def cross(u, w, out):
    """out = u x w in physical space."""
    for i in range(u.shape[1]):
        for j in range(u.shape[2]):
            for m in range(u.shape[3]):
                a0, a1, a2 = u[0, i, j, m], u[1, i, j, m], u[2, i, j, m]
                b0, b1, b2 = w[0, i, j, m], w[1, i, j, m], w[2, i, j, m]
                out[0, i, j, m] = a1 * b2 - a2 * b1
                out[1, i, j, m] = a2 * b0 - a0 * b2
                out[2, i, j, m] = a0 * b1 - a1 * b0


@njit(**_OPTS)
def project(nh, kx, ky, kz, mx, my, mz, scale, out):
    """out = scale * mask * (nh - k (k.nh) / k^2): dealiased solenoidal part of ``nh``
    (``scale`` = 1/N^3 normalises the forward FFT); k = 0 gives 0."""
    for i in range(nh.shape[1]):
        for j in range(nh.shape[2]):
            for m in range(nh.shape[3]):
                f = mx[i] * my[j] * mz[m] * scale
                k2 = kx[i] * kx[i] + ky[j] * ky[j] + kz[m] * kz[m]
                if f == 0.0 or k2 == 0.0:
                    out[0, i, j, m] = 0.0
                    out[1, i, j, m] = 0.0
                    out[2, i, j, m] = 0.0
                    continue
                a, b, c = nh[0, i, j, m], nh[1, i, j, m], nh[2, i, j, m]
                s = (kx[i] * a + ky[j] * b + kz[m] * c) / k2
                out[0, i, j, m] = f * (a - kx[i] * s)
                out[1, i, j, m] = f * (b - ky[j] * s)
                out[2, i, j, m] = f * (c - kz[m] * s)


@njit(**_OPTS)
def viscous_factor(nu_k2, dt3, out):
    """out = exp(-nu k^2 dt/3) (``dt3`` = dt/3)."""
    for i in range(nu_k2.shape[0]):
        for j in range(nu_k2.shape[1]):
            for m in range(nu_k2.shape[2]):
                out[i, j, m] = np.exp(-nu_k2[i, j, m] * dt3)


@njit(**_OPTS)
def rk_stage1(uh, k1, e, dt, acc, stage):
    """acc = e^2 (uh + dt/4 k1); stage = e (uh + dt/3 k1)  (Heun RK3, stage 2 input)."""
    for c in range(3):
        for i in range(uh.shape[1]):
            for j in range(uh.shape[2]):
                for m in range(uh.shape[3]):
                    x, f, g = uh[c, i, j, m], k1[c, i, j, m], e[i, j, m]
                    acc[c, i, j, m] = g * g * (x + 0.25 * dt * f)
                    stage[c, i, j, m] = g * (x + dt / 3.0 * f)


@njit(**_OPTS)
def rk_stage2(uh, k2, e, dt, stage):
    """stage = e^2 uh + 2 dt/3 e k2  (Heun RK3, stage 3 input)."""
    for c in range(3):
        for i in range(uh.shape[1]):
            for j in range(uh.shape[2]):
                for m in range(uh.shape[3]):
                    g = e[i, j, m]
                    stage[c, i, j, m] = g * g * uh[c, i, j, m] + (2.0 * dt / 3.0) * g * k2[c, i, j, m]


@njit(**_OPTS)
def rk_final(acc, k3, e, dt, uh):
    """uh = e (acc + 3 dt/4 k3)  (Heun RK3 update)."""
    for c in range(3):
        for i in range(uh.shape[1]):
            for j in range(uh.shape[2]):
                for m in range(uh.shape[3]):
                    uh[c, i, j, m] = e[i, j, m] * (acc[c, i, j, m] + 0.75 * dt * k3[c, i, j, m])


@njit(**_OPTS)
def max_speed_sum(u):
    """max over the slab of |u| + |v| + |w| (U0)."""
    best = 0.0
    for i in range(u.shape[1]):
        for j in range(u.shape[2]):
            for m in range(u.shape[3]):
                s = abs(u[0, i, j, m]) + abs(u[1, i, j, m]) + abs(u[2, i, j, m])
                if s > best:
                    best = s
                elif s != s:  # NaN: report it
                    return s
    return best


@njit(**_OPTS)
def half_space_energy(uh):
    """sum over stored modes of weight |uh|^2 / 2, weight 1 at kz = 0 and 2 elsewhere
    (this rank's share of k = <|u|^2>/2, U0^2)."""
    tot = 0.0
    for c in range(3):
        for i in range(uh.shape[1]):
            for j in range(uh.shape[2]):
                for m in range(uh.shape[3]):
                    x = uh[c, i, j, m]
                    e = x.real * x.real + x.imag * x.imag
                    tot += e if m == 0 else 2.0 * e
    return 0.5 * tot
