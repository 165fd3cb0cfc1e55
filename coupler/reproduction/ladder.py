"""The fidelity ladder in the equilibrium stage: each rung of a case against its most
faithful rung in the results, judged against the seed spread, with its cost.

A rung is a set of model choices (grid, sampling, u_f in time, contacts, substeps:
``summary["rung"]``). Its realisations come from one series (a run, or a campaign entry's
runs with one placement seed each), so they share a flow and a stage. Rungs are compared
over common times: where all their realisations are at equilibrium, from the latest onset
t_eq among them to the end of the shorter run (the statistics still drift slowly in the
equilibrium stage, so windows that start at different onsets would differ by their start
alone); else over the shorter run's last third. A rung is
**adequate** where every difference from the reference rung lies within twice the combined
seed spread, 2 hypot(sd, sd_ref), and the comparison is **judged** only with at least
three realisations per rung, all at equilibrium in finished runs (the plateau of a run
under way may still move). The **bound** of a difference is
(|difference| + 2 hypot(sd, sd_ref)) / |reference|: the largest relative error the seeds
admit. ``coupler plan --tolerance`` takes the cheapest judged rung whose bound meets the
tolerance.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .results import Realisation, Spread, rung_key, spread

# (label, frames.csv column) of the statistics a rung is compared in
LADDER_STATS = (("N_f", "N_f"), ("mean D_f", "D_f_mean"), ("n_f,lar", "n_f_lar_mean"),
                ("theta_big", "theta_big"))
MIN_REALISATIONS = 3


def rung_label(rung: dict) -> str:
    return (f"{rung['grid']}^3 {rung['sampling']}, u_f {rung['time_interpolation']}, "
            f"{rung['contact']} contacts" + (f", n_sub {rung['n_sub']}" if rung.get("n_sub")
                                             else ""))


def _faithfulness(rung: dict) -> tuple:
    """Order of rungs, most faithful last: finer grid, volume sampling, u_f linear, rigid
    contacts, automatic substeps."""
    return (rung["grid"] or 0, rung["sampling"] in ("volume", "auto"),
            rung["time_interpolation"] == "linear", rung["contact"] == "rigid",
            rung.get("n_sub") is None)


def ladder_rungs(realisations: list[Realisation]) -> dict[str, tuple[str, dict]]:
    """Per case with at least two fidelity rungs in the results (context runs left out): the
    key of its most faithful rung (:func:`_faithfulness`) and, per rung key, the
    realisations of one series (the series with most of them, then the longest)."""
    cases: dict[str, dict[str, dict[str, list[Realisation]]]] = {}
    for r in realisations:
        if r.role == "context":
            continue
        cases.setdefault(r.case, {}).setdefault(rung_key(r), {}).setdefault(
            r.series, []).append(r)
    out = {}
    for case in sorted(cases, key=lambda c: int(c[3:])):
        rungs = {k: max(runs.values(), key=lambda rs: (len(rs), min(r.t_end for r in rs)))
                 for k, runs in cases[case].items()}
        if len(rungs) >= 2:
            out[case] = (max(rungs, key=lambda k: _faithfulness(rungs[k][0].summary["rung"])),
                         rungs)
    return out


def run_cost(rs: list[Realisation], t: float) -> Spread:
    """Wall hours per 1000 T0 and realisation from insertion to ``t`` (or to a run's last
    progress line before it), one value per run of the series (an ensemble's members share
    one run and its wall clock), their mean and spread. A run slows as its flocs grow, so
    rungs are costed over the same times."""
    per_run = {}
    for r in rs:
        t_r = min(t, float(r.progress["time"][-1])) if r.progress else float("nan")
        members = int(r.summary.get("members_in_run") or 1)
        per_run[r.summary["run"]] = r.wall_at(t_r) / 3600.0 / (t_r / 1000.0) / members
    return spread(list(per_run.values()), rs)


@dataclass
class RungComparison:
    """One rung of a case against the case's reference (most faithful) rung, over one
    window: ``stats`` and ``ref_stats`` are the window means with their seed spread, per
    :data:`LADDER_STATS` label."""

    case: str
    rung: dict
    series: str
    realisations: list
    reference: bool
    at_equilibrium: bool         # every realisation of both rungs at equilibrium
    window: str                  # the times compared, as a label
    stats: dict
    ref_stats: dict
    cost: Spread                 # wall hours per 1000 T0 and realisation (:func:`run_cost`)
    ref_cost: Spread             # the reference's, to the same time
    reference_of: list           # the reference rung's realisations

    @property
    def label(self) -> str:
        return rung_label(self.rung)

    @property
    def judged(self) -> bool:
        """At least three realisations per rung, every one of both rungs at equilibrium (in
        a finished run: :attr:`coupler.reproduction.results.Realisation.reached`)."""
        return (self.at_equilibrium and len(self.realisations) >= MIN_REALISATIONS
                and len(self.reference_of) >= MIN_REALISATIONS)

    def difference(self, stat: str) -> float:
        """(mean - reference mean) / reference mean."""
        ref = self.ref_stats[stat].mean
        return (self.stats[stat].mean - ref) / ref if ref else float("nan")

    def allowed(self, stat: str) -> float:
        """Twice the combined seed spread, relative to the reference mean."""
        ref = self.ref_stats[stat]
        return 2.0 * float(np.hypot(self.stats[stat].sd, ref.sd)) / abs(ref.mean)

    def bound(self) -> float:
        """The largest relative error the seeds admit, over the statistics:
        max (|difference| + twice the combined spread) / |reference|."""
        return max(abs(self.difference(s)) + self.allowed(s) for s, _ in LADDER_STATS)

    @property
    def cost_ratio(self) -> float:
        return self.cost.mean / self.ref_cost.mean

    @property
    def verdict(self) -> str:
        if self.reference:
            return "reference"
        if not self.judged:
            under_way = not all(r.summary["finished"]
                                for r in self.realisations + self.reference_of)
            return ("pending (a run has not reached its end)" if under_way else
                    f"pending (fewer than {MIN_REALISATIONS} realisations per rung at "
                    f"equilibrium)")
        ok = all(abs(self.difference(s)) <= self.allowed(s) for s, _ in LADDER_STATS)
        return "adequate" if ok else "differs"


def compare_rungs(realisations: list[Realisation]) -> dict[str, list[RungComparison]]:
    """Per case of :func:`ladder_rungs`: its reference rung first, then the others. Where
    both rungs of a comparison are at equilibrium, both are averaged from the latest t_eq
    among their realisations to the end of the shorter run (each over its own equilibrium
    window where that leaves no time); else both over the window of the shorter run (the
    longer one's frames at those times)."""
    out = {}
    for case, (ref_key, rungs) in ladder_rungs(realisations).items():
        ref = rungs[ref_key]
        rows = []
        for key in [ref_key] + sorted(k for k in rungs if k != ref_key):
            rs = rungs[key]
            pair = ref + rs
            final = all(r.reached for r in pair)
            short = min(pair, key=lambda r: r.t_end)
            if final:
                onset = max(r.window[0] for r in pair)
                window = (onset, short.t_end) if onset < short.t_end else None
                label = "equilibrium, " + (f"t = {onset:.0f}-{short.t_end:.0f}" if window
                                           else "each its own window")
            else:
                window = short.window
                label = f"t = {window[0]:.0f}-{window[1]:.0f}"

            def means(group):
                return {name: _window_mean(group, col, window) for name, col in LADDER_STATS}

            rows.append(RungComparison(
                case, rs[0].summary["rung"], rs[0].series, rs, key == ref_key, final, label,
                means(rs), means(ref), run_cost(rs, short.t_end),
                run_cost(ref, short.t_end), ref))
        out[case] = rows
    return out


def _window_mean(rs: list[Realisation], column: str, window) -> Spread:
    """Seed mean and spread of a frames.csv column, each realisation averaged over its own
    equilibrium window (``window`` None) or over ``window`` = (t0, t1)."""
    vals = []
    for r in rs:
        t0, t1 = window or r.window
        m = (r.frames["time"] >= t0 - 1e-9) & (r.frames["time"] <= t1 + 1e-9)
        vals.append(float(np.nanmean(r.frames[column][m])) if m.any() else np.nan)
    return spread(vals, rs)


def cheapest_within(rows: list[RungComparison], tolerance: float) -> RungComparison | None:
    """The judged rung (or the reference) of least cost relative to the reference (each
    costed over the times of its comparison) whose :meth:`RungComparison.bound` is within
    ``tolerance``; None when no rung is judged against the reference yet."""
    if not any(r.judged for r in rows if not r.reference):
        return None
    ok = [r for r in rows if r.reference or (r.judged and r.bound() <= tolerance)]
    return min(ok, key=lambda r: r.cost_ratio if np.isfinite(r.cost_ratio) else np.inf)
