"""Time averages over a stationary window with batch-means standard errors."""
from __future__ import annotations

import numpy as np


def window_average(t: np.ndarray, y: np.ndarray, t0: float, t1: float,
                   n_batches: int = 10) -> tuple[float, float, int]:
    """Time average of samples ``y(t)`` over ``[t0, t1]`` and its standard error.

    The average is the trapezoidal time integral divided by the span (samples may be
    unevenly spaced: adaptive dt). The standard error comes from ``n_batches`` equal
    sub-windows: std(batch means) / sqrt(n_batches), fewer batches if there are few
    samples. It is honest only if a batch is longer than the correlation time (a few
    large-eddy times); with short windows it underestimates. Returns
    ``(mean, standard error, number of samples)``; NaNs if fewer than 2 samples.
    """
    sel = (t >= t0) & (t <= t1)
    ts, ys = t[sel], y[sel]
    if ts.size < 2:
        return float("nan"), float("nan"), int(ts.size)
    mean = float(np.trapezoid(ys, ts) / (ts[-1] - ts[0]))
    nb = int(min(n_batches, ts.size // 2))
    if nb < 2:
        return mean, float("nan"), int(ts.size)
    edges = np.linspace(ts[0], ts[-1], nb + 1)
    means = []
    for a, b in zip(edges[:-1], edges[1:]):
        m = (ts >= a) & (ts <= b)
        if m.sum() >= 2:
            means.append(np.trapezoid(ys[m], ts[m]) / (ts[m][-1] - ts[m][0]))
        elif m.sum() == 1:
            means.append(ys[m][0])
    return mean, float(np.std(means, ddof=1) / np.sqrt(len(means))), int(ts.size)
