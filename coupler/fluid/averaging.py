"""Time averages over a stationary window and their standard errors."""
from __future__ import annotations

import numpy as np


def window_average(t: np.ndarray, y: np.ndarray, t0: float,
                   t1: float) -> tuple[float, float, int]:
    """Time average of samples ``y(t)`` over ``[t0, t1]`` and its standard error.

    The average is the trapezoidal time integral divided by the span (samples may be
    unevenly spaced: adaptive dt). The standard error accounts for correlation:
    SE = s sqrt(2 tau / T), s the standard deviation, T the span and tau the integral
    time scale, the autocorrelation (on a uniform resampling) summed up to its first
    zero crossing (Sokal's window; Bayley & Hammersley 1946 for the variance of a time
    mean). With a window only a few tau long this is itself uncertain by tens of
    percent. Returns ``(mean, standard error, number of samples)``; NaNs if fewer than
    3 samples.
    """
    sel = (t >= t0) & (t <= t1) & np.isfinite(y)
    ts, ys = t[sel], y[sel]
    if ts.size < 3:
        return float("nan"), float("nan"), int(ts.size)
    span = ts[-1] - ts[0]
    mean = float(np.trapezoid(ys, ts) / span)
    tu = np.linspace(ts[0], ts[-1], ts.size)
    d = np.interp(tu, ts, ys) - mean
    var = float(np.mean(d * d))
    if var == 0.0:
        return mean, 0.0, int(ts.size)
    tau = integral_time_scale(tu, d)
    return mean, float(np.sqrt(var * min(1.0, 2.0 * tau / span))), int(ts.size)


def integral_time_scale(t: np.ndarray, d: np.ndarray) -> float:
    """Integral time scale (units of ``t``) of fluctuations ``d`` sampled at the evenly
    spaced times ``t``: their autocorrelation summed up to its first zero crossing
    (Sokal's window), ``h (1/2 + sum_k rho_k)``. About ``h/2`` for white noise, so that
    ``T / (2 tau)`` counts the independent samples in a span T. 0 for constant ``d``."""
    d = np.asarray(d, dtype=float) - np.mean(d)
    var = float(np.mean(d * d))
    if var == 0.0:
        return 0.0
    m = d.size
    spec = np.fft.rfft(d, 2 * m)
    acf = np.fft.irfft(spec * np.conj(spec))[:m] / (var * m)
    first_neg = np.nonzero(acf <= 0.0)[0]
    cut = first_neg[0] if first_neg.size else m
    return (t[1] - t[0]) * (0.5 + float(np.sum(acf[1:cut])))
