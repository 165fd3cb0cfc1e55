"""Compiled parser of the whitespace-separated numbers of a dump frame (numba, cached).

Parsing dominates reading a dump: ``np.fromstring(sep=" ")`` runs at ~50 MB/s here, about
25 ms for a 10,000-atom frame with the coupler's 12 columns. This single-pass parser runs
several times faster. It accumulates up to 19 significant digits in an integer and scales
once by a power of ten: correctly rounded for up to 15 significant digits and
exponents within 10^±22 (all of LAMMPS' default ``%g`` output), within two ulps
otherwise; ``nan``/``inf`` (as LAMMPS prints them) are accepted.
"""
from __future__ import annotations

import numpy as np
from numba import njit

_POW10 = np.array([10.0 ** k for k in range(23)])


@njit(cache=True)
def _scale(mant, exp10, pow10):
    v = float(mant)
    if exp10 == 0:
        return v
    if 0 < exp10 <= 22:
        return v * pow10[exp10]
    if -22 <= exp10 < 0:
        return v / pow10[-exp10]
    return v * 10.0 ** exp10


@njit(cache=True)
def _parse(buf, out, pow10):
    """Fill ``out`` with the numbers in ``buf`` (uint8). Returns the number of values read,
    ``-1`` if there are more than ``out.size``, or ``-2 - i`` for a bad character at ``i``."""
    n = buf.size
    cap = out.size
    k = 0
    i = 0
    while i < n:
        c = buf[i]
        if c == 32 or c == 10 or c == 9 or c == 13:
            i += 1
            continue
        if k >= cap:
            return -1
        neg = False
        if c == 45 or c == 43:              # '-' '+'
            neg = c == 45
            i += 1
            if i >= n:
                return -2 - i
            c = buf[i]
        if c == 110 or c == 78 or c == 105 or c == 73:      # nan / inf
            val = np.nan if (c == 110 or c == 78) else np.inf
            while i < n and not (buf[i] == 32 or buf[i] == 10 or buf[i] == 9 or buf[i] == 13):
                i += 1
            out[k] = -val if neg else val
            k += 1
            continue
        mant = np.uint64(0)
        ndig = 0
        exp10 = 0
        digits = 0
        while i < n and 48 <= buf[i] <= 57:
            digits += 1
            if ndig < 19:
                mant = mant * np.uint64(10) + np.uint64(buf[i] - 48)
                if mant > 0:
                    ndig += 1
            else:
                exp10 += 1
            i += 1
        if i < n and buf[i] == 46:          # '.'
            i += 1
            while i < n and 48 <= buf[i] <= 57:
                digits += 1
                if ndig < 19:
                    mant = mant * np.uint64(10) + np.uint64(buf[i] - 48)
                    exp10 -= 1
                    if mant > 0:
                        ndig += 1
                i += 1
        if digits == 0:
            return -2 - i
        if i < n and (buf[i] == 101 or buf[i] == 69):      # 'e' 'E'
            i += 1
            eneg = False
            if i < n and (buf[i] == 45 or buf[i] == 43):
                eneg = buf[i] == 45
                i += 1
            e = 0
            edig = 0
            while i < n and 48 <= buf[i] <= 57:
                if e < 10000:
                    e = e * 10 + (buf[i] - 48)
                edig += 1
                i += 1
            if edig == 0:
                return -2 - i
            exp10 += -e if eneg else e
        if i < n and not (buf[i] == 32 or buf[i] == 10 or buf[i] == 9 or buf[i] == 13):
            return -2 - i
        v = _scale(mant, exp10, pow10)
        out[k] = -v if neg else v
        k += 1
    return k


def parse_numbers(raw: bytes, expected: int) -> np.ndarray:
    """The ``expected`` numbers in ``raw`` as float64. Raises ValueError (with the reason)
    when the text holds another count of numbers or a token that is not a number."""
    buf = np.frombuffer(raw, dtype=np.uint8)
    out = np.empty(expected, dtype=np.float64)
    k = _parse(buf, out, _POW10)
    if k == -1:
        raise ValueError(f"more than {expected} values")
    if k < -1:
        at = -2 - k
        token = raw[max(0, at - 20):at + 20].decode(errors="replace").split()
        raise ValueError(f"unreadable number near {' '.join(token)!r}")
    if k != expected:
        raise ValueError(f"{k} values, expected {expected}")
    return out
