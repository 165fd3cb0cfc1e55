"""Pseudo-spectral Navier-Stokes in the periodic unit box with Eswaran-Pope forcing.

    du/dt = P[ u x omega ] + nu lap u + F_tur,     div u = 0
(paper eqs. fluid mass/momentum conservation in rotational form; P projects onto
divergence-free fields and absorbs the pressure and the gradient of |u|^2/2).

* Nonlinear term: rotational form u x omega evaluated in physical space, 2/3-rule
  dealiasing (cubic truncation) of the product, exact projection.
* Time: Heun's third-order Runge-Kutta (c = 0, 1/3, 2/3; b = 1/4, 0, 3/4) with the exact
  integrating factor exp(-nu k^2 t) for the viscous term; all stage exponentials are
  powers of g = exp(-nu k^2 dt/3), formed per mode as the product of three 1-D factors
  exp(-nu k_i^2 dt/3) (3 N exps per step, no full-size array). The forcing is
  held at its value at the start of the step and the OU amplitudes advance once per step.
* dt from CFL = dt max(|u|+|v|+|w|) / h <= cfl (paper: 0.5), capped by dt_max.

A step is 27 dealiasing-pruned scalar 3-D FFTs (3 stages x [3 for u, 3 for omega back,
3 for the product forth], :mod:`coupler.fluid.fft`) and two fused passes per stage
(:mod:`coupler.fluid.kernels`): u x omega with the CFL maximum in physical space, and
projection + Runge-Kutta combination + the next stage's curl in spectral space, which
writes the next backward inputs directly. The last pass also prepares the new state's
transforms, so :meth:`TurbulenceSolver.velocity` or the next step starts from them.
"""
from __future__ import annotations

import math
import os

import numpy as np

from .fft import SlabFFT
from .forcing import EswaranPopeForcing
from . import io as fluid_io
from . import kernels
from .wavenumbers import Wavenumbers

RK3_STABLE_CFL = math.sqrt(3.0)
"""Heun RK3 is stable on the imaginary axis up to |lambda dt| = sqrt(3)."""


class FluidBlowUp(RuntimeError):
    """The fluid state became non-finite or its energy exploded (CFL violated)."""


def _default_threads(comm) -> int:
    """Cores per rank (threads = 0)."""
    return max(1, (os.cpu_count() or 1) // comm.size)


class TurbulenceSolver:
    """Forced homogeneous isotropic turbulence on an N^3 grid, x-slab MPI decomposition.

    Parameters (the paper's dimensionless units, section 2: lengths L0, velocities U0, times L0/U0):
    ``n`` grid nodes per edge; ``re`` Reynolds number (nu = 1/re); ``d_s`` forcing
    parameter D_s (0: unforced); ``comm`` mpi4py communicator (default COMM_WORLD);
    ``t_l`` OU time scale (T0); ``k_f`` forcing cut-off (units of k_0 = 2 pi); ``cfl``
    target CFL number; ``dt_max`` step cap (T0); ``dt_fixed`` fixed step instead of
    the CFL rule; ``seed`` RNG seed; ``init`` "rest" or "random" (solenoidal field of
    rms ``init_urms`` peaked at |n| = 2); ``threads`` FFTW threads on this rank (0: cores
    per rank); ``effort`` FFTW planner flag.
    """

    def __init__(self, n: int, re: float, d_s: float, *, comm=None, t_l: float = 1.0,
                 k_f: float = 2.3, cfl: float = 0.5, dt_max: float = 0.05,
                 dt_fixed: float | None = None, seed: int = 12345, init: str = "rest",
                 init_urms: float = 0.01, threads: int = 1, effort: str = "FFTW_MEASURE"):
        if comm is None:
            from mpi4py import MPI
            comm = MPI.COMM_WORLD
        if re <= 0 or d_s < 0 or cfl <= 0 or dt_max <= 0 or (dt_fixed is not None
                                                                 and dt_fixed <= 0):
            raise ValueError("need re > 0, d_s >= 0, cfl > 0, dt_max > 0, dt_fixed > 0")
        self.comm = comm
        self.n, self.re, self.nu, self.d_s = n, float(re), 1.0 / re, float(d_s)
        self.cfl_target, self.dt_max, self.dt_fixed = cfl, dt_max, dt_fixed
        self.t_l, self.k_f, self.seed = t_l, k_f, seed
        self.h = 1.0 / n
        self.fft = SlabFFT(n, comm, threads or _default_threads(comm), effort)
        nxl = self.fft.nxl
        self.x_slab = (comm.rank * nxl, (comm.rank + 1) * nxl)
        """Global x-index range [start, stop) of the physical slab held by this rank."""
        self.wn = Wavenumbers(n, comm.rank * self.fft.nyl, self.fft.nyl)
        self.forcing = EswaranPopeForcing(re, d_s, t_l, k_f, seed, self.wn)
        self._f_local = self.forcing.local_values()
        self.time, self.step_count, self.dt, self.cfl = 0.0, 0, 0.0, 0.0

        # state and work arrays, allocated once
        f = self.fft
        self.u_hat = f.empty_spec()
        # Runge-Kutta accumulator and the stage inputs of the backward transforms
        # (velocity, vorticity); zero outside the dealiased set, as the transforms need
        self._acc, self._s, self._om = (np.zeros_like(f.empty_spec()) for _ in range(3))
        self._nl = f.empty_spec()     # transformed product u x omega; scratch
        self._e1 = np.empty(f.spec_shape[1:], dtype=np.float64)  # diagnostics scratch
        self._e2 = np.empty(f.spec_shape[1:], dtype=np.float64)  # diagnostics scratch
        self._u = f.empty_phys()      # u(x) at self.time when _u_is_current
        self._energy_now = None       # k at self.time if known (from the last step)
        # which transforms of the current state are held (see mark_state_changed):
        # u in self._u, its backward inputs in self._s (velocity) and self._om (vorticity)
        self._u_is_current = self._s_ready = self._om_ready = False
        self.u_hat[...] = 0.0
        if init == "random":
            self._random_initial_field(init_urms)
        elif init != "rest":
            raise ValueError(f"init = {init!r}: must be 'rest' or 'random'")

    @classmethod
    def from_case(cls, case, comm=None, **kw) -> "TurbulenceSolver":
        """Build from a validated case (:func:`coupler.config.load_case`), table [fluid]."""
        fl = case["fluid"]
        threads = case.get("run", {}).get("threads", 1)
        kw.setdefault("threads", threads)
        return cls(fl["grid"], fl["Re"], fl["D_s"], comm=comm, t_l=fl["T_L"],
                   k_f=fl["k_f"], cfl=fl["cfl"], dt_max=fl["dt_max"],
                   dt_fixed=fl["dt_fixed"], seed=fl["seed"], init=fl["init"],
                   init_urms=fl["init_urms"], **kw)

    # -- state access ---------------------------------------------------------------
    def velocity(self) -> np.ndarray:
        """Physical-space velocity u(x, t) at :attr:`time` (U0), read-only view of shape
        (3, nx_local, N, N), [component, x, y, z]; node (i, j, k) is at (i, j, k) h with
        i global in :attr:`x_slab`. Valid until the next :meth:`step`."""
        if not self._u_is_current:
            if not self._s_ready:
                self._state_inputs()
            self.fft.backward(self._s, self._u)
            self._s_ready, self._u_is_current = False, True
        view = self._u.view()
        view.flags.writeable = False
        return view

    def vorticity(self, out: np.ndarray | None = None) -> np.ndarray:
        """Physical-space vorticity omega = curl u at :attr:`time` (1/T0), shape
        (3, nx_local, N, N); written into ``out`` if given."""
        kernels.curl(self.u_hat, *self.wn.k1d, self._nl)
        w = self.fft.empty_phys()
        self.fft.backward(self._nl, w)
        if out is None:
            return w
        np.copyto(out, w)
        return out

    def set_velocity(self, u: np.ndarray) -> None:
        """Set the state from a physical-space velocity (3, nx_local, N, N) (U0); it is
        dealiased and projected onto divergence-free fields, the mean is removed."""
        aligned = self.fft.empty_phys()  # the plans need aligned arrays
        np.copyto(aligned, u)
        self._project(self.fft.forward(aligned, self._nl), self.u_hat)
        self.mark_state_changed()

    def mark_state_changed(self) -> None:
        """Declare that :attr:`u_hat` was written from outside the step (checkpoint load,
        regridding): the cached transforms of the state are dropped."""
        self._u_is_current = self._s_ready = self._om_ready = False
        self._energy_now = None

    def save_checkpoint(self, path: str, extra: dict | None = None) -> None:
        """Write state, time, step, forcing and RNG state (and ``extra`` spectral
        arrays with attributes) to ``path`` atomically (collective;
        :func:`coupler.fluid.io.save_checkpoint`)."""
        fluid_io.save_checkpoint(self, path, extra)

    def load_checkpoint(self, path: str, regrid: bool = False) -> dict:
        """Restore a checkpoint written by :meth:`save_checkpoint` (any rank count);
        ``regrid``: accept another grid's checkpoint (spectral truncation/padding).
        Returns its extra entries {name: (local array, dict)}."""
        return fluid_io.load_checkpoint(self, path, regrid)

    # -- the right-hand side --------------------------------------------------------
    def _project(self, nh: np.ndarray, out: np.ndarray) -> None:
        """out = dealias * (nh - k (k.nh)/k^2) / N^3 (solenoidal, dealiased)."""
        kernels.project(nh, *self.wn.k1d, *self.wn.mask1d, 1.0 / self.n ** 3, out)

    def _product(self, s: np.ndarray, u_known: bool = False) -> float:
        """From the stage velocity ``s`` (spectral; or self._u if ``u_known``) and its
        vorticity self._om: the forward transform of u x omega plus N^3 F_tur in self._nl;
        returns max(|u|+|v|+|w|) (U0) on this rank."""
        speed = self.fft.product(s, self._om, self._u if u_known else None,
                                 kernels.cross_max, self._nl)
        # the force is solenoidal and inside the dealiased band: adding it before the
        # projection (which divides by N^3) adds exactly F_tur to the right-hand side
        self._nl[(slice(None),) + self.forcing.index] += self.n ** 3 * self._f_local
        return speed

    def _state_inputs(self) -> None:
        """self._s, self._om = backward-transform inputs of the current state."""
        kernels.state_and_curl(self.u_hat, *self.wn.k1d, *self.wn.mask1d, self._s,
                               self._om)
        self._s_ready = self._om_ready = True

    def _product_of_state(self) -> float:
        """:meth:`_product` at the current state (stage 1), reusing what is held."""
        if not (self._om_ready and (self._s_ready or self._u_is_current)):
            self._state_inputs()
        speed = self._product(self._s, u_known=self._u_is_current)
        self._s_ready = self._om_ready = False
        return speed

    def nonlinear_term(self, out: np.ndarray) -> np.ndarray:
        """out = P[u x omega] + F_tur of the current state (spectral, U0/T0): the
        right-hand side of the step without the viscous term. Returns ``out``."""
        self._product_of_state()
        self._project(self._nl, out)
        return out

    # -- time stepping --------------------------------------------------------------
    def step(self, max_dt: float | None = None) -> float:
        """Advance one RK3 step; returns dt (T0). The step is the CFL step (or
        ``dt_fixed``), shortened to ``max_dt`` if given (to land on output times).
        Raises :class:`FluidBlowUp` if the new state is non-finite or its energy grew
        faster than the forcing can supply; the state is then left unusable."""
        from mpi4py import MPI
        wn, scale = self.wn, 1.0 / self.n ** 3
        if self._energy_now is None:
            self._energy_now = self._energy()
        rms_before = math.sqrt(2.0 * self._energy_now)
        force_rms = math.sqrt(self._force_square())
        # stage 1 at t_n: r1 does not depend on dt, so the CFL maximum comes with it
        speed = self.comm.allreduce(self._product_of_state(), op=MPI.MAX)
        if not math.isfinite(speed):
            raise FluidBlowUp(f"non-finite velocity at t = {self.time:.6g} "
                              f"(step {self.step_count}); CFL condition violated?")
        if self.dt_fixed is not None:
            dt = self.dt_fixed
        else:
            dt = self.dt_max if speed == 0.0 else min(self.dt_max,
                                                      self.cfl_target * self.h / speed)
        if max_dt is not None:
            dt = min(dt, max_dt)
        self.cfl = dt * speed / self.h
        # integrating factor exp(-nu k^2 dt/3) as a product of 1-D factors per axis
        g1d = [np.exp(-self.nu * dt / 3.0 * k * k) for k in wn.k1d]
        args = (self._nl, self.u_hat, self._acc, *g1d, *wn.k1d, *wn.mask1d, scale, dt,
                self._s, self._om)
        # stages at t_n (product above), t_n + dt/3, t_n + 2 dt/3; the last one also
        # writes the new state and its transform inputs
        for stage in (1, 2, 3):
            if stage > 1:
                self._product(self._s)
            energy = kernels.rk_stage(stage, *args)
        self._energy_now = self.comm.allreduce(float(energy))
        self._s_ready = self._om_ready = True
        self._u_is_current = False

        self.forcing.advance(dt)
        self._f_local = self.forcing.local_values()
        self.time += dt
        self.step_count += 1
        self.dt = dt
        self._check_blow_up(rms_before, force_rms, dt)
        return dt

    def _check_blow_up(self, rms_before: float, force_rms: float, dt: float) -> None:
        # sqrt(<|u|^2>) can grow at most by dt sqrt(<|F|^2>) per step: the dealiased
        # nonlinear term conserves energy and viscosity dissipates it. 1% slack covers
        # the RK3 time-discretisation error at stable CFL numbers.
        energy = self._energy_now
        rms_after = math.sqrt(energy) if energy >= 0 else float("nan")
        rms_after *= math.sqrt(2.0)
        bound = 1.01 * (rms_before + dt * force_rms) + 1e-300
        if not math.isfinite(energy) or rms_after > bound:
            what = "non-finite velocity" if not math.isfinite(energy) else (
                f"energy explosion (rms velocity {rms_before:.3e} -> {rms_after:.3e}, "
                f"more than the forcing can supply)")
            raise FluidBlowUp(
                f"{what} at t = {self.time:.6g} (step {self.step_count}, dt = {dt:.3e}): "
                f"CFL = {self.cfl:.3f} exceeds the stable limit (use CFL <= 0.5; RK3 "
                f"is unstable beyond ~{RK3_STABLE_CFL:.2f})")

    # -- cheap global sums (Parseval, wavenumbers.py) --------------------------------
    def _energy(self) -> float:
        """Kinetic energy k = <|u|^2>/2 (U0^2), all ranks."""
        return self.comm.allreduce(float(kernels.half_space_energy(self.u_hat)))

    def _force_square(self) -> float:
        return self.comm.allreduce(self.forcing.local_force_square(self._f_local))

    def injected_power(self) -> float:
        """Power injected by the forcing, <u . F_tur> at the current time (U0^3/L0)."""
        return self.comm.allreduce(self.forcing.local_power(self.u_hat, self._f_local))

    # -- initial condition ----------------------------------------------------------
    def _random_initial_field(self, urms: float) -> None:
        """Solenoidal random field, E(k) ~ k^4 exp(-2 (k/k_p)^2), k_p = 2 k_0, rms
        ``urms``; drawn from a generator seeded with ``seed + 1`` over the global
        low-mode cube, so it is the same for any rank count."""
        wn, m = self.wn, min(6, self.n // 3 - 1)
        rng = np.random.Generator(np.random.PCG64(self.seed + 1))
        a = rng.standard_normal((3, 2 * m + 1, 2 * m + 1, 2 * m + 1, 2))
        a = a[..., 0] + 1j * a[..., 1]
        # Hermitian: c(n) = a(n) + conj(a(-n)) makes the field real
        c = a + np.conj(a[:, ::-1, ::-1, ::-1])
        nx, ny, nz = np.broadcast_arrays(wn.nx, wn.ny, wn.nz)
        sel = (np.abs(nx) <= m) & (np.abs(ny) <= m) & (nz <= m)
        idx = np.nonzero(sel)
        nmag = np.sqrt(nx[idx] ** 2 + ny[idx] ** 2 + nz[idx] ** 2)
        amp = np.where(nmag > 0, nmag * np.exp(-(nmag / 2.0) ** 2), 0.0)
        # E ~ n^4 exp(-2 (n/2)^2) spread over a shell of area ~ n^2: |u_hat| ~ n e^{-.}
        vals = c[:, nx[idx] + m, ny[idx] + m, nz[idx] + m] * amp
        spec = self._nl
        spec[...] = 0.0
        spec[(slice(None),) + idx] = vals * self.n ** 3  # _project divides by N^3
        self._project(spec, self.u_hat)
        self.u_hat *= urms / math.sqrt(2.0 * self._energy() / 3.0)
        self.mark_state_changed()
