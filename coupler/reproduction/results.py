"""Reading the results folder: the realisations of every paper case and the statistics
the claims are judged on (window means over the equilibrium stage, seed mean and spread).

The equilibrium window of a realisation is ``[t_eq, t_end]`` when its N_f has reached a
plateau (:func:`coupler.analysis.stages.equilibrium_stage`); otherwise it is the last third
of the run, and everything measured in it is provisional.
"""
from __future__ import annotations

import csv
import glob
import json
import os
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..analysis.stages import slope_with_error
from .collect import FILES


def read_columns(path: str) -> dict[str, np.ndarray]:
    """A CSV file as float columns (non-numeric columns kept as strings)."""
    if not os.path.isfile(path):
        return {}
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = {}
    for key in (rows[0].keys() if rows else []):
        col = [r[key] for r in rows]
        try:
            out[key] = np.array([float(v) if v != "" else np.nan for v in col])
        except ValueError:
            out[key] = np.array(col)
    return out


@dataclass
class Realisation:
    """One particle system's compact results (``RESULTS/<run>/<name>/``)."""

    path: str
    summary: dict
    frames: dict = field(repr=False)
    transitions: dict = field(repr=False)
    big_growth: dict = field(repr=False)
    sizes: dict = field(repr=False)
    alignment: dict = field(repr=False)
    progress: dict = field(repr=False)

    @classmethod
    def load(cls, path: str) -> "Realisation":
        with open(os.path.join(path, "summary.json")) as fh:
            summary = json.load(fh)
        # the tables in the order of FILES, which is that of the fields above
        return cls(path, summary, *(read_columns(os.path.join(path, f))
                                    for f in FILES if f.endswith(".csv")))

    def wall_at(self, t: float) -> float:
        """Wall time (s) of the run when it reached ``t`` (from its progress lines; NaN
        outside them)."""
        p = self.progress
        if not p or p["time"].size == 0 or not np.isfinite(t) or t > p["time"][-1]:
            return float("nan")
        return float(np.interp(t, p["time"], p["wall_s"]))

    @property
    def role(self) -> str:
        """campaign, ladder or context (:data:`coupler.reproduction.collect.ROLES`)."""
        return self.summary.get("role", "campaign")

    @property
    def case(self) -> str:
        return self.summary["paper_case"]

    @property
    def name(self) -> str:
        return f"{self.summary['run']}/{self.summary['realisation']}"

    @property
    def series(self) -> str:
        """The runs this realisation is pooled with: its run, or the campaign entry whose
        runs (one per placement seed) it belongs to."""
        return self.summary.get("series") or self.summary["run"]

    @property
    def label(self) -> str:
        """Its name within the series: the member's name, or its run's for a solo run."""
        name = self.summary["realisation"]
        return self.summary["run"] if name == "run" and self.series != self.summary["run"] else name

    @property
    def eta(self) -> float:
        return float(self.summary["eta"])

    @property
    def d_p(self) -> float:
        return float(self.summary["d_p"])

    @property
    def reached(self) -> bool:
        """Has N_f reached its plateau (equilibrium stage) in a finished run? A run
        collected part-way may show a plateau that its continuation moves (the test looks
        at the last third of the run), so its values stay provisional."""
        return bool(self.summary["stage"].get("reached")) and bool(
            self.summary.get("finished", True))

    @property
    def t_end(self) -> float:
        return float(self.frames["time"][-1])

    @property
    def window(self) -> tuple[float, float]:
        """The equilibrium window (T0): from t_eq when reached, else the last third."""
        st = self.summary["stage"]
        start = float(st["t_eq"]) if self.reached else float(st["window_start"])
        return start, self.t_end

    def in_window(self, times) -> np.ndarray:
        t0, t1 = self.window
        times = np.asarray(times, float)
        return (times >= t0 - 1e-9) & (times <= t1 + 1e-9)

    def frames_mean(self, column: str) -> float:
        """Mean of a frames.csv column over the equilibrium window."""
        m = self.in_window(self.frames["time"])
        with warnings.catch_warnings():        # a column without values (n_f,lar): NaN
            warnings.simplefilter("ignore", RuntimeWarning)
            return float(np.nanmean(self.frames[column][m]))

    def frames_drift(self, column: str) -> tuple[float, float]:
        """Trend of a frames.csv column across the equilibrium window, relative to its mean,
        per 1000 T0, and its standard error for correlated frames
        (:func:`coupler.analysis.stages.slope_with_error`); NaN where the window has too
        few frames."""
        m = self.in_window(self.frames["time"]) & np.isfinite(self.frames[column])
        t, y = self.frames["time"][m], self.frames[column][m]
        if t.size < 4 or not np.ptp(t) > 0:
            return float("nan"), float("nan")
        slope, err = slope_with_error(t, y)
        return 1000.0 * slope / y.mean(), 1000.0 * err / y.mean()

    def transitions_mean(self, column: str) -> float:
        """Mean of a transitions.csv column over the intervals that start in the window."""
        m = self.in_window(self.transitions["t_start"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return float(np.nanmean(self.transitions[column][m]))

    def transitions_ratio(self, num: str, den: str) -> float:
        """Window sum of ``num`` over window sum of ``den`` (fractions of N_f)."""
        m = self.in_window(self.transitions["t_start"])
        d = np.nansum(self.transitions[den][m])
        return float(np.nansum(self.transitions[num][m]) / d) if d > 0 else float("nan")


@dataclass(frozen=True)
class Spread:
    """Mean, sample standard deviation over the realisations and their number; ``final``:
    every realisation at equilibrium."""

    mean: float
    sd: float
    n: int
    final: bool

    def __str__(self) -> str:
        if self.n == 0 or not np.isfinite(self.mean):
            return "-"
        text = _num(self.mean) + (f" ± {_num(self.sd)}" if self.n > 1 else "")
        return text + f" ({self.n})"


def _num(v: float) -> str:
    return f"{v:.0f}" if abs(v) >= 100 else f"{v:.3g}"


def spread(values, realisations) -> Spread:
    """:class:`Spread` of per-realisation values (NaN ones left out)."""
    v = np.array([x for x in values if np.isfinite(x)], float)
    final = bool(realisations) and all(r.reached for r in realisations)
    if v.size == 0:
        return Spread(float("nan"), float("nan"), 0, final)
    return Spread(float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0, int(v.size),
                  final)


def collected_summary(directory: str) -> dict | None:
    """The summary.json of a collected realisation, or None where it cannot be read: a
    collection under way writes it last."""
    try:
        with open(os.path.join(directory, "summary.json")) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def collected_summaries(results_dir: str, run: str = "*") -> list[tuple[str, dict]]:
    """``(realisation directory, its summary)`` for every realisation of ``run`` (default:
    of every run) under ``results_dir`` whose summary can be read, in the order of their
    paths."""
    found = (os.path.dirname(p) for p in
             sorted(glob.glob(os.path.join(results_dir, run, "*", "summary.json"))))
    return [(d, s) for d in found if (s := collected_summary(d)) is not None]


def measured_runs(results_dir: str, case_name: str) -> list[dict]:
    """The collected runs of the case named ``case_name`` in a campaign's results folder
    (the runs of its ``series``, or the run of that name: an ensemble's members are one
    run, docs/reproduction.md): per run ``run, t_reached, duration, finished, wall_h``
    (all ``segments``; where that is None, a run made before the run layer counted them,
    the last segment's only), ``cpus`` and ``members``, in the order of their names; []
    when there are none. What a run of the case really cost, its flocs as they came."""
    found = {}
    for directory, s in collected_summaries(results_dir):
        run = s.get("run") or os.path.basename(os.path.dirname(directory))
        if (s.get("series") or run) != case_name or s.get("wall_s") is None or run in found:
            continue
        found[run] = {"run": run, "t_reached": s.get("t_reached"),
                      "duration": s.get("duration"), "finished": bool(s.get("finished")),
                      "wall_h": s["wall_s"] / 3600.0, "cpus": s.get("cpus") or [],
                      "members": s.get("members_in_run", 1), "segments": s.get("segments")}
    return list(found.values())


def load_all(results_dir: str) -> list[Realisation]:
    """Every realisation under ``results_dir`` (``<run>/<realisation>/summary.json``)."""
    out = []
    for path in sorted(glob.glob(os.path.join(results_dir, "*", "*", "summary.json"))):
        directory = os.path.dirname(path)
        missing = [f for f in FILES if f != "alignment.csv"
                   and not os.path.isfile(os.path.join(directory, f))]
        if missing:
            raise ValueError(f"{directory}: missing {', '.join(missing)}")
        out.append(Realisation.load(directory))
    return out


def rung_key(r: Realisation) -> str:
    return json.dumps(r.summary["rung"], sort_keys=True)


def campaign_by_case(realisations: list[Realisation]) -> dict[str, list[Realisation]]:
    """The campaign's realisations by paper case (role "campaign": fidelity comparisons
    and reference runs do not count). Those of one series (a run, or a campaign entry's
    runs with several seeds) at one fidelity rung are judged together; a case with several
    keeps the one with most realisations (ties: the finer grid, u_f linear in time, the
    default, then more of them at equilibrium, then the one that went furthest)."""
    found: dict[str, dict[tuple, list[Realisation]]] = {}
    for r in realisations:
        if r.role != "campaign":
            continue
        found.setdefault(r.case, {}).setdefault((rung_key(r), r.series), []).append(r)
    return {case: max(groups.values(), key=lambda g: (
                len(g), g[0].summary["rung"]["grid"] or 0,
                g[0].summary["rung"]["time_interpolation"] == "linear",
                sum(r.reached for r in g), min(r.t_end for r in g)))
            for case, groups in found.items()}


def load_results(results_dir: str) -> dict[str, list[Realisation]]:
    """:func:`campaign_by_case` of everything under ``results_dir``."""
    return campaign_by_case(load_all(results_dir))
