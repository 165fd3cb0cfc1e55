"""Box-averaged turbulence statistics and one-dimensional spectra (paper section 3,
table tab:single-phase turbulence simulations; Pope 2000, ch. 6).

Sums over Fourier modes use Parseval with the half-space weights of
:mod:`coupler.fluid.wavenumbers`. Work arrays are borrowed from the solver (its
scratch, free between steps), so sampling statistics allocates no full-size array.
"""
from __future__ import annotations

import math

import numpy as np
from mpi4py import MPI

from . import kernels

STAT_KEYS = ("t", "step", "dt", "cfl", "k", "epsilon", "power", "eta", "u_rms",
             "lambda", "Re_lambda", "G", "k_max_eta", "mean_abs_u", "mean_abs_v",
             "mean_abs_w")
"""Names of the quantities returned by :func:`statistics`, in output order."""


def derived(k: float, epsilon: float, re: float) -> dict:
    """Paper's derived quantities from k (U0^2) and epsilon (U0^3/L0) at Reynolds re:
    eta = (Re^3 eps)^(-1/4) (L0), u_rms = (2k/3)^(1/2) (U0),
    lambda = sqrt(15) u_rms / (Re eps)^(1/2) (L0), Re_lambda = lambda u_rms Re,
    G = 1 / (Re eta^2) (1/T0) (eq. defination_G)."""
    if epsilon <= 0.0:
        nan = float("nan")
        return {"eta": nan, "u_rms": math.sqrt(2 * k / 3), "lambda": nan,
                "Re_lambda": nan, "G": nan}
    eta = (re ** 3 * epsilon) ** -0.25
    u_rms = math.sqrt(2.0 * k / 3.0)
    lam = math.sqrt(15.0) * u_rms / math.sqrt(re * epsilon)
    return {"eta": eta, "u_rms": u_rms, "lambda": lam, "Re_lambda": lam * u_rms * re,
            "G": 1.0 / (re * eta ** 2)}


def energy_and_dissipation(solver, uh: np.ndarray) -> tuple[float, float]:
    """k = <|u|^2>/2 (U0^2) and epsilon = nu <|grad u|^2> = nu sum k^2 |u_hat|^2
    (U0^3/L0) of the spectral field ``uh`` in the solver's layout (collective; uses the
    solver's scratch, free between steps)."""
    tot, tmp = solver._e1, solver._e2
    kernels.mode_energy(uh, tot)
    k_loc = 0.5 * (2.0 * float(tot.sum()) - float(tot[..., 0].sum()))
    np.multiply(tot, solver.wn.k2, out=tmp)
    eps_loc = solver.nu * (2.0 * float(tmp.sum()) - float(tmp[..., 0].sum()))
    return solver.comm.allreduce(k_loc), solver.comm.allreduce(eps_loc)


def statistics(solver) -> dict:
    """Instantaneous box averages at ``solver.time`` (same on every rank).

    k = <|u|^2>/2, epsilon = nu <|grad u|^2> = nu sum k^2 |u_hat|^2, power = <u.F_tur>,
    the :func:`derived` quantities, k_max eta and <|u|>, <|v|>, <|w|>.
    """
    wn, comm = solver.wn, solver.comm
    k, eps = energy_and_dissipation(solver, solver.u_hat)
    mean_abs_loc = kernels.abs_sums(solver.velocity())
    mean_abs = comm.allreduce(mean_abs_loc, op=MPI.SUM) / solver.n ** 3
    out = {"t": solver.time, "step": solver.step_count, "dt": solver.dt,
           "cfl": solver.cfl, "k": k, "epsilon": eps, "power": solver.injected_power()}
    out.update(derived(k, eps, solver.re))
    out["k_max_eta"] = wn.k_max * out["eta"]
    out["mean_abs_u"], out["mean_abs_v"], out["mean_abs_w"] = (float(v) for v in mean_abs)
    return out


def spectra(solver) -> dict:
    """One-dimensional longitudinal spectra E_11(k_1), E_22(k_2), E_33(k_3) at
    ``k`` = 2 pi n, n = 0..N/2, and the shell spectrum E at ``k_shell`` = 2 pi n, n up to
    the corner of the dealiased cube; spectral densities per unit k:
    sum_n E_ii 2 pi = <u_i^2>, sum_n E 2 pi = k (U0^2 L0). Same on every rank.
    """
    wn, n = solver.wn, solver.n
    w = wn.weight
    nbin = n // 2 + 1
    full = solver._e1.shape
    shell = np.rint(np.sqrt(wn.k2) / (2 * np.pi)).astype(np.intp)
    nshell = int(np.ceil(np.sqrt(3.0) * (n // 2))) + 1
    res = {}
    e, tot = solver._e1, solver._e2  # scratch, free between steps
    tot[...] = 0.0
    for i, (name, ni) in enumerate((("E11", wn.nx), ("E22", wn.ny), ("E33", wn.nz))):
        np.abs(solver.u_hat[i], out=e)
        np.square(e, out=e)
        tot += e
        idx = np.broadcast_to(np.abs(ni), full).ravel()
        res[name] = np.bincount(idx, weights=(e * w).ravel(), minlength=nbin)[:nbin]
    res["E"] = 0.5 * np.bincount(shell.ravel(), weights=(tot * w).ravel(),
                                 minlength=nshell)[:nshell]
    for key in res:
        res[key] = solver.comm.allreduce(res[key]) / (2 * np.pi)
    res["k"] = 2 * np.pi * np.arange(nbin)
    res["k_shell"] = 2 * np.pi * np.arange(nshell)
    return res
