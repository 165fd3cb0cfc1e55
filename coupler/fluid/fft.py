"""Distributed real-to-complex 3-D FFT of vector fields on x slabs (pyfftw + mpi4py).

Layouts (P ranks, rank r, N^3 grid, ``nzh = N/2 + 1``):

* physical: ``(3, N/P, N, N)`` float64, [component, x, y, z], rank r holds global
  x indices ``[r N/P, (r+1) N/P)`` (the project convention);
* spectral: ``(3, N, N/P, nzh)`` complex128, [component, kx, ky, kz], rank r holds
  global ky indices ``[r N/P, (r+1) N/P)``, all kx, the kz >= 0 half.

Forward: r2c over (y, z) on the slab, all-to-all transpose, c2c over x in place.
Backward is the reverse. With P = 1 the transpose is the identity, so the three stages
are one scalar FFTW plan over (x, y, z) applied to each component; the layouts and
everything the solver does are the same for any P.

Transforms are unnormalised (FFTW convention): backward(forward(u)) = N^3 u. The solver
folds the 1/N^3 into the operators that follow the forward transform.

Plans are made once with FFTW_MEASURE; FFTW wisdom is cached on disk
(``$COUPLER_FFTW_WISDOM`` or ``~/.cache/coupler/fftw_wisdom.pickle``) so a resumed run
plans the same algorithms and reproduces an uninterrupted run bit for bit.
"""
from __future__ import annotations

import os
import pickle
import tempfile

import numpy as np
import pyfftw

_WISDOM_LOADED = False


def _wisdom_path() -> str:
    return os.environ.get("COUPLER_FFTW_WISDOM",
                          os.path.join(os.path.expanduser("~"), ".cache", "coupler",
                                       "fftw_wisdom.pickle"))


def _load_wisdom() -> None:
    global _WISDOM_LOADED
    if _WISDOM_LOADED:
        return
    _WISDOM_LOADED = True
    try:
        with open(_wisdom_path(), "rb") as fh:
            pyfftw.import_wisdom(pickle.load(fh))
    except (OSError, pickle.UnpicklingError, EOFError, ValueError, TypeError):
        pass  # no or unreadable cache: plan afresh


def _save_wisdom() -> None:
    path = _wisdom_path()
    try:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), prefix=".wisdom")
        with os.fdopen(fd, "wb") as fh:
            pickle.dump(pyfftw.export_wisdom(), fh)
        os.replace(tmp, path)
    except OSError:
        pass  # the cache is an optimisation only


class SlabFFT:
    """Forward/backward 3-D FFT of 3-component fields, slab-decomposed along x.

    ``n``: grid points per edge; ``comm``: mpi4py communicator (``n % comm.size == 0``);
    ``threads``: FFTW threads on this rank. Buffers are allocated once here; no
    transform allocates a full-size array.
    """

    def __init__(self, n: int, comm, threads: int = 1, effort: str = "FFTW_MEASURE"):
        p = comm.size
        if n % p or n % 2:
            raise ValueError(f"grid {n} must be even and a multiple of the rank count {p}")
        self.n, self.comm, self.p = n, comm, p
        self.nxl = self.nyl = n // p
        self.nzh = n // 2 + 1
        phys_shape = (3, self.nxl, n, n)
        self.spec_shape = (3, n, self.nyl, self.nzh)
        # mid: after the (y, z) transform, x still distributed
        self._mid = pyfftw.empty_aligned((3, self.nxl, n, self.nzh), dtype=np.complex128)
        if p == 1:
            self.spec = self._mid
        else:
            self.spec = pyfftw.empty_aligned(self.spec_shape, dtype=np.complex128)
            blk = (p, 3, self.nxl, self.nyl, self.nzh)
            self._send = np.empty(blk, dtype=np.complex128)
            self._recv = np.empty(blk, dtype=np.complex128)
        self.phys = pyfftw.empty_aligned(phys_shape, dtype=np.float64)
        _load_wisdom()
        flags = (effort,)
        if p == 1:
            # No transpose: one scalar 3-D plan per direction, applied per component.
            # On the loaded machine FFTW_MEASURE was seen to pick 3-4x slower plans for
            # the 3-component ("howmany") transform than for the scalar one (64^3).
            self._fwd = pyfftw.FFTW(self.phys[0], self.spec[0], axes=(0, 1, 2),
                                    direction="FFTW_FORWARD", flags=flags, threads=threads)
            self._bwd = pyfftw.FFTW(self.spec[0], self.phys[0], axes=(0, 1, 2),
                                    direction="FFTW_BACKWARD",
                                    flags=flags + ("FFTW_DESTROY_INPUT",), threads=threads)
        else:
            self._fwd_yz = pyfftw.FFTW(self.phys, self._mid, axes=(2, 3),
                                       direction="FFTW_FORWARD", flags=flags,
                                       threads=threads)
            self._bwd_yz = pyfftw.FFTW(self._mid, self.phys, axes=(2, 3),
                                       direction="FFTW_BACKWARD",
                                       flags=flags + ("FFTW_DESTROY_INPUT",),
                                       threads=threads)
            self._fwd_x = pyfftw.FFTW(self.spec, self.spec, axes=(1,),
                                      direction="FFTW_FORWARD", flags=flags, threads=threads)
            self._bwd_x = pyfftw.FFTW(self.spec, self.spec, axes=(1,),
                                      direction="FFTW_BACKWARD", flags=flags,
                                      threads=threads)
        if comm.rank == 0:
            _save_wisdom()

    # -- transposes -----------------------------------------------------------------
    def _mid_to_spec(self) -> None:
        p, nyl = self.p, self.nyl
        m = self._mid.reshape(3, self.nxl, p, nyl, self.nzh)
        np.copyto(self._send, m.transpose(2, 0, 1, 3, 4))
        self.comm.Alltoall(self._send, self._recv)
        s = self.spec.reshape(3, p, self.nxl, nyl, self.nzh)
        np.copyto(s, self._recv.transpose(1, 0, 2, 3, 4))

    def _spec_to_mid(self) -> None:
        p, nyl = self.p, self.nyl
        s = self.spec.reshape(3, p, self.nxl, nyl, self.nzh)
        np.copyto(self._send, s.transpose(1, 0, 2, 3, 4))
        self.comm.Alltoall(self._send, self._recv)
        m = self._mid.reshape(3, self.nxl, p, nyl, self.nzh)
        np.copyto(m, self._recv.transpose(1, 2, 0, 3, 4))

    # -- transforms -----------------------------------------------------------------
    def forward(self, phys: np.ndarray) -> np.ndarray:
        """Unnormalised forward transform of ``phys`` (3, N/P, N, N), left unchanged.

        Returns :attr:`spec` (3, N, N/P, N/2+1), overwritten by the next transform.
        """
        if self.p == 1:
            for c in range(3):
                self._fwd.update_arrays(phys[c], self.spec[c])
                self._fwd.execute()
            return self.spec
        self._fwd_yz.update_arrays(phys, self._mid)
        self._fwd_yz.execute()
        self._mid_to_spec()
        self._fwd_x.execute()
        return self.spec

    def backward(self, phys_out: np.ndarray) -> np.ndarray:
        """Unnormalised inverse transform of the contents of :attr:`spec` into
        ``phys_out`` (3, N/P, N, N). :attr:`spec` is destroyed. Returns ``phys_out``.

        Fill :attr:`spec` first (e.g. ``np.copyto(fft.spec, u_hat)``, or compute the
        curl straight into it), which saves a copy.
        """
        if self.p == 1:
            for c in range(3):
                self._bwd.update_arrays(self.spec[c], phys_out[c])
                self._bwd.execute()
            return phys_out
        self._bwd_x.execute()
        self._spec_to_mid()
        self._bwd_yz.update_arrays(self._mid, phys_out)
        self._bwd_yz.execute()
        return phys_out

    def empty_phys(self) -> np.ndarray:
        """A new aligned physical-space vector field (allocate once, reuse)."""
        return pyfftw.empty_aligned(self.phys.shape, dtype=np.float64)

    def empty_spec(self) -> np.ndarray:
        """A new aligned spectral vector field (allocate once, reuse)."""
        return pyfftw.empty_aligned(self.spec_shape, dtype=np.complex128)
