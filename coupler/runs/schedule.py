"""When outputs are due and when a run is over: one rule for every run loop.

Times accumulate round-off over thousands of steps (t = 29.999999999999 after 600 steps of
0.05), so comparisons take a relative tolerance: an output or the end counts as reached
within ``TIME_TOL`` of its time, which ends runs without a sliver step of 1e-13.
"""
from __future__ import annotations

import math

#: Relative tolerance of time comparisons (of the compared time, at least 1 T0).
TIME_TOL = 1e-9


def reached(t: float, target: float) -> bool:
    """True when time ``t`` is at ``target`` or past it (T0)."""
    return t >= target - TIME_TOL * max(1.0, abs(target))


def next_after(t: float, every: float) -> float:
    """The first multiple of ``every`` after ``t`` (not ``t`` itself); inf when ``every``
    is 0 (the output is off)."""
    if every <= 0:
        return math.inf
    # the multiple that counts as reached at t (within the tolerance of `reached`) is
    # behind, not next: t = 1701.9999999990 after 34,040 steps of 0.05 has reached 1702
    k = math.floor(t / every) + 1
    while reached(t, k * every):
        k += 1
    return k * every
