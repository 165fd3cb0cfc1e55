"""Eswaran & Pope (1988) stochastic forcing, as used by Chouippe & Uhlmann (2015) and the
paper (eq. fluid momentum conservation, F_tur; Eswaran and Pope 1988).

Each Cartesian component of a complex amplitude b(n) is an Ornstein-Uhlenbeck process of
time scale T_L and stationary variance <|b_j|^2> = 2 sigma^2, for the half-space integer
wave vectors 0 < |n| <= k_f (n in units of k_0 = 2 pi). The force is
    F_tur(x) = 2 Re sum_{n in half space} f_hat(n) exp(i 2 pi n.x),
    f_hat = b - n (n.b) / |n|^2   (projection onto the divergence-free plane),
so the full-space set of N_F modes (56 for k_f = 2.3) is forced with b(-n) = conj(b(n)).
sigma^2 = D_s nu^3 / (T_L L0^4) = D_s / (T_L Re^3) (paper's definition of D_s).

This convention was checked without the solver against Eswaran & Pope's estimate of the
dissipation, eq. (:func:`eswaran_pope_epsilon`), which gives epsilon within 2-6% of the
value implied by table 2's eta (benchmarks/fluid_forcing_convention.py); counting only
half the modes would halve it.

The OU process is advanced with its exact transition
    b <- b a + sqrt(sigma^2 (1 - a^2)) (N_1 + i N_2),  a = exp(-dt / T_L),
N_1, N_2 standard normal per component: the stationary variance is 2 sigma^2 for any
dt, unlike the Euler form b (1 - dt) + sqrt(2 sigma^2 dt)(...) of the group's code,
which it matches to O(dt). Every rank draws the same numbers from one seeded
generator, so the force does not depend on the rank count.
"""
from __future__ import annotations

import json

import numpy as np

from .wavenumbers import Wavenumbers


def forced_modes(k_f: float) -> np.ndarray:
    """Half-space integer wave vectors n with 0 < |n| <= k_f, shape (M, 3).

    Half space: nz > 0, or nz = 0 and ny > 0, or nz = ny = 0 and nx > 0.
    """
    m = int(np.floor(k_f))
    r = np.arange(-m, m + 1)
    n = np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(-1, 3)
    n2 = (n ** 2).sum(axis=1)
    half = (n[:, 2] > 0) | ((n[:, 2] == 0) & (n[:, 1] > 0)) | (
        (n[:, 2] == 0) & (n[:, 1] == 0) & (n[:, 0] > 0))
    return n[(n2 > 0) & (n2 <= k_f ** 2 + 1e-12) & half]


def eswaran_pope_epsilon(sigma2: float, t_l: float, n_forced: int,
                         k0: float = 2.0 * np.pi) -> float:
    """Eswaran & Pope (1988) estimate of the dissipation rate (units U0^3/L0):
    eps_T = 4 sigma^2 T_L N_F / (1 + T_L* N_F^(1/3) / 0.8),
    T_L* = T_L (sigma^2 T_L)^(1/3) k0^(2/3). ``n_forced`` counts full-space modes."""
    t_star = t_l * (sigma2 * t_l) ** (1.0 / 3.0) * k0 ** (2.0 / 3.0)
    return 4.0 * sigma2 * t_l * n_forced / (1.0 + t_star * n_forced ** (1.0 / 3.0) / 0.8)


class EswaranPopeForcing:
    """OU forcing amplitudes and their placement in the local spectral slab.

    ``re``, ``d_s``: the paper's Re and D_s; ``t_l``: OU time scale (T0); ``k_f``:
    cut-off in units of k_0; ``seed``: RNG seed; ``wn``: the local :class:`Wavenumbers`.
    """

    def __init__(self, re: float, d_s: float, t_l: float, k_f: float, seed: int,
                 wn: Wavenumbers):
        self.t_l = t_l
        self.sigma2 = d_s / (t_l * re ** 3)
        self.modes = forced_modes(k_f)                       # (M, 3) half space
        self.n_forced = 2 * len(self.modes)                  # full space (N_F)
        self.rng = np.random.Generator(np.random.PCG64(seed))
        nn = self.modes.astype(np.float64)
        self._proj = np.eye(3)[None] - nn[:, :, None] * nn[:, None, :] / (
            (nn ** 2).sum(axis=1)[:, None, None])           # (M, 3, 3)
        # start from the stationary distribution: variance 2 sigma^2 per component
        self.b = self._noise(np.sqrt(self.sigma2))
        self._place(wn)

    def _noise(self, std: float) -> np.ndarray:
        z = self.rng.standard_normal((len(self.modes), 3, 2))
        return std * (z[..., 0] + 1j * z[..., 1])

    def _place(self, wn: Wavenumbers) -> None:
        """Index arrays of the stored entries of this rank that carry a forced mode.

        A mode with nz > 0 is stored once; one with nz = 0 is stored at n and at -n,
        the latter carrying the complex conjugate."""
        n, ny_local = wn.n, wn.ny.ravel()
        y_of = {int(v): j for j, v in enumerate(ny_local)}
        ix, iy, iz, src, conj = [], [], [], [], []
        for m, (a, b_, c) in enumerate(self.modes):
            for sign in ((1,) if c > 0 else (1, -1)):
                j = y_of.get(int(sign * b_))
                if j is None:
                    continue
                ix.append(int(sign * a) % n)
                iy.append(j)
                iz.append(int(sign * c))
                src.append(m)
                conj.append(sign < 0)
        self.index = (np.array(ix, dtype=np.intp), np.array(iy, dtype=np.intp),
                      np.array(iz, dtype=np.intp))
        self._src = np.array(src, dtype=np.intp)
        self._conj = np.array(conj, dtype=bool)
        self._weight = np.where(self.index[2] == 0, 1.0, 2.0)

    def f_hat_modes(self) -> np.ndarray:
        """Solenoidal Fourier coefficients f_hat (M, 3) of the half-space modes (U0/T0)."""
        return np.einsum("mij,mj->mi", self._proj, self.b)

    def local_values(self) -> np.ndarray:
        """f_hat at this rank's stored entries :attr:`index`, shape (3, m_local)."""
        f = self.f_hat_modes()[self._src]
        f[self._conj] = np.conj(f[self._conj])
        return np.ascontiguousarray(f.T)

    def advance(self, dt: float) -> None:
        """Advance every amplitude by ``dt`` (T0) with the exact OU transition."""
        a = np.exp(-dt / self.t_l)
        self.b *= a
        self.b += self._noise(np.sqrt(self.sigma2 * (1.0 - a * a)))

    def local_power(self, u_hat: np.ndarray, f_local: np.ndarray) -> float:
        """This rank's share of the injected power <u . F_tur> (U0^3/L0); sum over ranks."""
        u = u_hat[(slice(None),) + self.index]
        return float(np.sum(self._weight * np.real(np.conj(u) * f_local)))

    def local_force_square(self, f_local: np.ndarray) -> float:
        """This rank's share of <|F_tur|^2> (U0^2/T0^2); sum over ranks."""
        return float(np.sum(self._weight * np.abs(f_local) ** 2))

    # -- checkpointing --------------------------------------------------------------
    def rng_state_json(self) -> str:
        """State of the generator as JSON (goes into checkpoints)."""
        return json.dumps(self.rng.bit_generator.state)

    def set_rng_state_json(self, text: str) -> None:
        """Restore the generator from :meth:`rng_state_json` output."""
        self.rng.bit_generator.state = json.loads(text)
