"""Flocculation and equilibrium stages, early-stage fit, size distributions (paper 4.2-4.4)
and the history of single flocs.

Pure functions of the per-frame and per-floc tables of
:class:`~coupler.analysis.statistics.FlocStatistics`. Times and lengths in simulation units.
"""
from __future__ import annotations

import warnings

import numpy as np
from scipy.optimize import curve_fit

from ..fluid.averaging import integral_time_scale

#: Bin width of the size distribution, Delta(D_f / D_p) (paper section 4.4).
SIZE_BIN = 0.7


def equilibrium_stage(time: np.ndarray, n_f: np.ndarray, window: float = 1.0 / 3.0,
                      drift_tol: float = 0.05, fall_share: float = 0.2) -> dict:
    """``N_f,eq`` and ``t_eq`` (paper section 4.2).

    ``N_f,eq`` is the mean of ``N_f`` over the last ``window`` fraction of the frames;
    ``t_eq`` is the first time ``N_f <= N_f,eq`` ("when N_f first equals N_f,eq"; N_f falls
    from N). The paper reads the plateau by eye; here the window is checked for a plateau:
    ``drift``, the least-squares trend of N_f across the window relative to N_f,eq, must
    be below ``drift_tol`` plus twice its standard error ``drift_err`` (the fluctuations of
    a few dozen flocs alone make trends of several percent; :func:`slope_with_error` corrects the
    error for the frames' autocorrelation), and the fall of N_f across the window must
    be at most ``fall_share`` of its whole fall from the first frame (a slow steady
    decline, a third of it in the last third of the run, is not a plateau however small
    the percentage). Otherwise ``reached`` is False and a warning says the run has not
    equilibrated (as the paper's Flo5 had not by t = 20,000).

    Returns dict ``N_f_eq, t_eq, reached, drift, drift_err, window_start``.
    """
    t = np.asarray(time, dtype=float)
    n = np.asarray(n_f, dtype=float)
    if t.size < 6:
        return {"N_f_eq": np.nan, "t_eq": np.nan, "reached": False, "drift": np.nan,
                "drift_err": np.nan, "window_start": np.nan}
    first = int(np.floor((1.0 - window) * t.size))
    tw, nw = t[first:], n[first:]
    n_eq = float(nw.mean())
    span = tw[-1] - tw[0]
    slope, slope_err = slope_with_error(tw, nw) if span > 0 and tw.size > 2 else (0.0, 0.0)
    drift = float(slope * span / n_eq)
    drift_err = float(slope_err * span / n_eq)
    fall = n[0] - n_eq
    window_fall = -slope * span
    reached = (abs(drift) < drift_tol + 2.0 * drift_err
               and window_fall <= fall_share * fall + 2.0 * slope_err * span)
    if not reached:
        warnings.warn(f"N_f still drifts by {100 * drift:.1f}% (+- {100 * drift_err:.1f}%) "
                      f"across the last {100 * window:.0f}% of the run: no equilibrium stage "
                      "yet, N_f,eq and t_eq are provisional", stacklevel=2)
    hit = np.flatnonzero(n <= n_eq)
    return {"N_f_eq": n_eq, "t_eq": float(t[hit[0]]) if hit.size else np.nan,
            "reached": bool(reached), "drift": drift, "drift_err": drift_err,
            "window_start": float(tw[0])}


def slope_with_error(t: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Least-squares slope of ``y(t)`` (evenly spaced frames) and its standard error, the
    error widened for autocorrelated residuals (flocs live for tens of T0, frames are a
    few T0 apart) by ``sqrt((n - 2) / (n_eff - 2))``, with ``n_eff = T / (2 tau)`` the
    independent samples in the span T (Santer et al. 2008, Int. J. Climatol. 28, 1703,
    eqs. 4-6, there with the AR(1) ``n_eff``). The integral time scale ``tau``
    (:func:`~coupler.fluid.averaging.integral_time_scale`) is taken from the residuals
    about a quadratic fit, so that a curved mean (a decline that is slowing) does not
    count as correlated noise; ``n_eff`` is kept between 3 and n."""
    x = t - t[0]
    (slope, icpt), cov = np.polyfit(x, y, 1, cov="unscaled")
    resid = y - (slope * x + icpt)
    n = y.size
    slope_err = float(np.sqrt(cov[0, 0] * resid @ resid / (n - 2)))
    tau = integral_time_scale(x, y - np.polyval(np.polyfit(x, y, 2), x))
    n_eff = min(max(x[-1] / (2.0 * tau), 3.0), n) if tau > 0 else n
    return float(slope), slope_err * float(np.sqrt((n - 2) / (n_eff - 2)))


def _exp_model(t, b1, b2, d_p):
    return b1 * (np.exp(b2 * t) - 1.0) + d_p


def fit_early_growth(time: np.ndarray, d_f_mean: np.ndarray, d_p: float,
                     t_max: float | None = None) -> dict:
    """Least-squares fit of eq:fitting_Df, ``D_f_mean = b1 (exp(b2 t) - 1) + D_p``, over
    ``t0 <= t <= t_max`` (t measured from the first frame, t0; default t_max: the last
    frame). ``d_p`` primary diameter (simulation units). Returns dict
    ``b1, b2, t0, t_max, r2, n_points, message``; the growth rate is
    ``dD_f/dt = b1 b2 exp(b2 (t - t0))`` (fig:Df_speed_t_varying_G).
    """
    t = np.asarray(time, dtype=float)
    y = np.asarray(d_f_mean, dtype=float)
    t0 = float(t[0]) if t.size else np.nan
    sel = np.isfinite(y) & (t <= (t_max if t_max is not None else np.inf))
    out = {"b1": np.nan, "b2": np.nan, "t0": t0,
           "t_max": float(t[sel][-1]) if sel.any() else np.nan,
           "r2": np.nan, "n_points": int(sel.sum()), "message": ""}
    if sel.sum() < 4:
        out["message"] = "fewer than 4 frames in the fit window"
        return out
    ts, ys = t[sel] - t0, y[sel]
    span = max(ts[-1], 1e-300)
    rise = ys[-1] - d_p
    model = lambda tt, b1, b2: _exp_model(tt, b1, b2, d_p)  # noqa: E731
    # Two starts: a saturating curve (b1, b2 < 0; the paper's fig:ExpDecay_Fit) reaching 95%
    # of the rise at the end of the window, and an accelerating one (b1, b2 > 0).
    best, errors = None, []
    for p0 in ((-1.05 * rise if rise != 0 else -d_p, -3.0 / span),
               (rise / (np.e - 1.0) if rise != 0 else d_p, 1.0 / span)):
        try:
            p, _ = curve_fit(model, ts, ys, p0=p0, maxfev=20000)
        except (RuntimeError, ValueError) as exc:
            errors.append(str(exc))
            continue
        sse = float(np.sum((ys - model(ts, *p)) ** 2))
        if best is None or sse < best[0]:
            best = (sse, p)
    if best is None:
        out["message"] = f"fit did not converge: {'; '.join(errors)}"
        return out
    b1, b2 = best[1]
    resid = ys - _exp_model(ts, b1, b2, d_p)
    ss = np.sum((ys - ys.mean()) ** 2)
    out.update(b1=float(b1), b2=float(b2), r2=float(1.0 - resid @ resid / ss) if ss > 0 else np.nan)
    return out


def growth_rate(fit: dict, time: np.ndarray) -> np.ndarray:
    """``dD_f/dt`` of the eq:fitting_Df fit at ``time`` (simulation units)."""
    t = np.asarray(time, dtype=float) - fit["t0"]
    return fit["b1"] * fit["b2"] * np.exp(fit["b2"] * t)


def size_distribution(d_f: np.ndarray, d_p: float, bin_width: float = SIZE_BIN) -> dict:
    """Histogram of ``D_f / D_p`` in bins of width 0.7 starting at 1 (paper section 4.4).

    ``d_f``: Feret diameters of all flocs pooled over the frames of interest (simulation
    units). Returns dict ``edges, count, fraction, pdf`` (pdf: fraction per unit of
    D_f/D_p).
    """
    x = np.asarray(d_f, dtype=float) / d_p
    if x.size == 0:
        raise ValueError("size distribution of an empty set of flocs")
    top = max(np.nanmax(x), 1.0 + bin_width)
    edges = 1.0 + bin_width * np.arange(int(np.ceil((top - 1.0) / bin_width)) + 2)
    # Rounding can put a singleton (D_f/D_p = 1 - 1e-16) below the first edge: clip to it.
    count, _ = np.histogram(np.clip(x, 1.0, None), bins=edges)
    fraction = count / x.size
    return {"edges": edges, "count": count, "fraction": fraction,
            "pdf": fraction / bin_width}


def floc_history(labels: np.ndarray, flocs: dict, frame: int | None = None) -> dict:
    """History of one floc, followed backwards through its particles: the largest floc of
    the last frame (or of ``frame``), and at every earlier frame the floc that holds most
    of its particles. Returns dict of arrays ``frame, N_p, D_f, share`` (share: the
    fraction of the final floc's particles in that floc)."""
    n_frames = labels.shape[0]
    last = n_frames - 1 if frame is None else frame
    sel = flocs["frame"] == last
    target = flocs["floc"][sel][np.argmax(flocs["N_p"][sel])]
    members = np.flatnonzero(labels[last] == target)
    out = {"frame": np.arange(last + 1), "N_p": np.zeros(last + 1, np.int64),
           "D_f": np.zeros(last + 1), "share": np.zeros(last + 1)}
    starts = np.searchsorted(flocs["frame"], np.arange(n_frames + 1))
    for k in range(last + 1):
        lab = np.bincount(labels[k, members])
        main = int(np.argmax(lab))
        row = starts[k] + main                  # flocs are stored by frame, then label
        out["N_p"][k], out["D_f"][k] = flocs["N_p"][row], flocs["D_f"][row]
        out["share"][k] = lab[main] / members.size
    return out
