"""Window averages and correlation-aware standard errors."""
import numpy as np
import pytest

from coupler.fluid.averaging import window_average


def test_time_average_of_unevenly_sampled_linear_signal():
    t = np.sort(np.random.default_rng(0).uniform(0, 10, 200))
    mean, _, m = window_average(t, 2.0 * t + 1.0, 2.0, 8.0)
    span = t[(t >= 2) & (t <= 8)]
    assert mean == pytest.approx(span[0] + span[-1] + 1.0, rel=1e-12)  # trapezoid exact
    assert m == span.size


def test_standard_error_matches_ar1_theory():
    # AR(1) with integral time tau: SE of the mean over T is sqrt(2 tau / T) (unit var)
    rng = np.random.default_rng(1)
    tau, h, n = 5.0, 0.5, 400
    a = np.exp(-h / tau)
    ses = []
    for _ in range(60):
        x = np.empty(n)
        x[0] = rng.standard_normal()
        for i in range(1, n):
            x[i] = a * x[i - 1] + np.sqrt(1 - a * a) * rng.standard_normal()
        ses.append(window_average(np.arange(n) * h, x, 0.0, 1e9)[1])
    assert np.mean(ses) == pytest.approx(np.sqrt(2 * tau / (n * h)), rel=0.25)


def test_too_few_samples_give_nan():
    mean, se, m = window_average(np.array([0.0, 1.0]), np.array([1.0, 2.0]), 0.0, 1.0)
    assert np.isnan(mean) and np.isnan(se) and m == 2
