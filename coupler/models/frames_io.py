"""Reading the per-frame floc statistics (``frames.csv``) written by ``coupler analyse``.

Columns used by the models (others, e.g. ``N_f``, ``D_g_mean``, ``D_f_max``,
``theta_big``, are ignored): ``time`` [T0], ``N_p_mean`` [-], ``D_f_mean`` [L0],
``n_f_mean`` [-] and, on request, ``n_f_lar_mean`` [-]. Comment lines start with ``#``.
"""
from __future__ import annotations

import csv
import os

import numpy as np

MODEL_COLUMNS = ("time", "N_p_mean", "D_f_mean", "n_f_mean")


def read_frames(path: str | os.PathLike, columns=MODEL_COLUMNS, min_rows: int = 3) -> dict:
    """The named ``columns`` of a ``frames.csv`` as float arrays, rows sorted by ``time``.

    Raises FileNotFoundError for a missing file and ValueError naming the problem for an
    empty file, missing columns, non-numeric cells, repeated times or fewer than
    ``min_rows`` rows. Rows where an optional column (``n_f_lar_mean``) is empty become NaN.
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"frames file not found: {path}")
    with open(path, newline="") as fh:
        rows = [row for row in csv.reader(line for line in fh if not line.lstrip().startswith("#"))
                if row]
    if not rows:
        raise ValueError(f"{path}: empty file (expected a header with {', '.join(columns)})")
    header = [name.strip() for name in rows[0]]
    missing = [name for name in columns if name not in header]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)}; found {', '.join(header)}")
    body = rows[1:]
    if len(body) < min_rows:
        raise ValueError(f"{path}: {len(body)} data row(s), at least {min_rows} needed")
    data = {}
    for name in columns:
        j = header.index(name)
        values = []
        for lineno, row in enumerate(body, start=2):
            cell = row[j].strip() if j < len(row) else ""
            try:
                values.append(float(cell) if cell else np.nan)
            except ValueError:
                raise ValueError(f"{path}: row {lineno}, column {name}: not a number: {cell!r}") from None
        data[name] = np.array(values)
    if np.any(~np.isfinite(data["time"])):
        raise ValueError(f"{path}: column time has empty or non-finite entries")
    order = np.argsort(data["time"], kind="stable")
    data = {k: v[order] for k, v in data.items()}
    if np.any(np.diff(data["time"]) <= 0.0):
        raise ValueError(f"{path}: repeated time values")
    return data
