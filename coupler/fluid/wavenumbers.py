"""Wavenumbers of the local spectral slab, the 2/3-rule dealiasing mask and the weights
that turn half-space (r2c) sums into full-space sums.

Spectral coefficients are Fourier coefficients, u(x) = sum_k u_hat(k) exp(i k.x) with
k = 2 pi n (box edge 1), so box averages are Parseval sums:
<f g> = sum_k Re(conj(f_hat) g_hat) over the full k space
      = sum over stored kz >= 0 of weight(kz) Re(conj(f_hat) g_hat),
weight = 1 on the kz = 0 plane (both +-(kx, ky) are stored there) and 2 elsewhere; the
Nyquist plane kz = N/2 is zeroed by the dealiasing mask.
"""
from __future__ import annotations

import numpy as np

TWO_PI = 2.0 * np.pi


def integer_wavenumbers(n: int) -> np.ndarray:
    """Signed integer wavenumbers 0, 1, ..., N/2-1, -N/2, ..., -1 (FFT order)."""
    return np.fft.fftfreq(n, 1.0 / n).astype(np.int64)


class Wavenumbers:
    """Wavenumber arrays of the spectral layout (3, N, N/P, N/2+1) held by one rank.

    Attributes (k in units of 1/L0, i.e. k = 2 pi n):
    ``nx, ny, nz`` integer wavenumbers broadcastable to (N, nyl, nzh);
    ``kx, ky, kz`` the same times 2 pi (float); ``k2`` = |k|^2 (full size);
    ``dealias`` 1.0 where |n_i| < N/3 for every i (2/3 rule, cubic truncation), 0.0
    elsewhere and at k = 0; ``k1d``, ``mask1d`` the 1-D wavenumbers and masks per axis;
    ``weight`` (1, 1, nzh) half-space weights.
    """

    def __init__(self, n: int, y_start: int, nyl: int):
        nint = integer_wavenumbers(n)
        self.n = n
        self.nx = nint.reshape(n, 1, 1)
        self.ny = nint[y_start:y_start + nyl].reshape(1, nyl, 1)
        self.nz = np.arange(n // 2 + 1, dtype=np.int64).reshape(1, 1, n // 2 + 1)
        self.kx = TWO_PI * self.nx.astype(np.float64)
        self.ky = TWO_PI * self.ny.astype(np.float64)
        self.kz = TWO_PI * self.nz.astype(np.float64)
        self.k2 = self.kx ** 2 + self.ky ** 2 + self.kz ** 2
        # 2/3 rule: products of two retained modes alias only onto discarded ones.
        keep = ((3 * np.abs(self.nx) < n) & (3 * np.abs(self.ny) < n)
                & (3 * self.nz < n))
        self.dealias = np.broadcast_to(keep, self.k2.shape).astype(np.float64)
        # 1-D factors of the same (for the fused kernels): k and mask per axis
        self.k1d = tuple(np.ascontiguousarray(a.ravel()) for a in (self.kx, self.ky, self.kz))
        self.mask1d = tuple((3 * np.abs(a.ravel()) < n).astype(np.float64)
                            for a in (self.nx, self.ny, self.nz))
        self.dealias[self.k2 == 0.0] = 0.0  # the mean flow is not evolved (stays zero)
        self.weight = np.where(self.nz == 0, 1.0, 2.0)
        self.k_max = TWO_PI * n / 3.0  # resolution measure k_max eta (2/3-rule cut-off)
