"""The compact statistics of a run, kept in the repository's results folder.

A run directory holds gigabytes of dumps; what the reproduction needs of it is a few
hundred kilobytes per realisation. :func:`collect_run` analyses every realisation of a run
(the members of an ensemble, or the run itself) with ``coupler analyse`` where that has not
been done, and writes into ``RESULTS/<label>/<realisation>/``:

* ``frames.csv`` -- per dumped frame: N_f, the counts by N_p, mean D_f, D_g, n_f, n_f,lar,
  D_f,max, theta_big, contacts and overlaps (``coupler analyse``'s frames table);
* ``transitions.csv`` -- per interval Delta T: theta_id, _ad, _br, _id,gro, _id,shr and the
  big-floc versions (paper eq:PDF flocs 1 and 2);
* ``big_growth.csv`` -- every episode of continuous growth of a floc larger than eta;
* ``size_distribution.csv`` -- the D_f/D_p histogram over the equilibrium window;
* ``alignment.csv`` -- the PDFs of |cos| between floc and flow directions, per size class;
* ``progress.csv`` -- the wall time at each progress line of the run (summed over its
  segments: the cost of reaching each time);
* ``summary.json`` -- the paper case, the fidelity rung, the run's extent and wall time,
  the equilibrium stage, the eq:fitting_Df fit and the flow's measured statistics
  (:func:`flow_summary`).

A run's analysis (``coupler analyse``) is reused where it is newer than the run's dumps
and gives the plateau verdict of today's rule; otherwise the run is analysed again.

:mod:`coupler.reproduction.report` builds every table and figure of docs/reproduction.md
from these files alone.
"""
from __future__ import annotations

import csv
import glob
import json
import os
import re
import warnings

import h5py
import numpy as np

from ..analysis.ensemble_stats import realisations as realisation_dirs
from ..analysis.stages import equilibrium_stage
from ..atomic_files import replace_atomically, write_text_atomic
from ..config import load_case
from ..models.paper_cases import FLOCCULATION
from ..runs.directory import RunDirectory

#: Files of a realisation in the results folder.
FILES = ("frames.csv", "transitions.csv", "big_growth.csv", "size_distribution.csv",
         "alignment.csv", "progress.csv", "summary.json")
_PROGRESS = re.compile(r"^t =\s*([-\d.eE+]+) / \S+\s+step\s+(\d+).*\bwall (\d+):(\d\d):(\d\d)")


def progress_table(log_path: str) -> list[tuple[float, int, float]]:
    """``(t, fluid step, wall s)`` of the progress lines of a run's coupler.log, the wall
    time summed over the segments: each resumed segment's clock restarts at 0 and its
    steps from the checkpoint on replace the lines the stopped segment had written past it
    (the time between a segment's last line and its stop is not known and not counted). A
    line whose step is less than half the last one starts the run afresh (a directory
    reused by an older version): the lines before it are dropped."""
    rows, offset, last = [], 0.0, 0.0
    if not os.path.isfile(log_path):
        return rows
    with open(log_path) as fh:
        for line in fh:
            m = _PROGRESS.match(line)
            if not m:
                continue
            t, step = float(m.group(1)), int(m.group(2))
            wall = int(m.group(3)) * 3600 + int(m.group(4)) * 60 + int(m.group(5))
            if rows and step < 0.5 * rows[-1][1]:
                rows, offset, last = [], 0.0, 0.0
            if wall < last:
                offset += last
            last = wall
            while rows and rows[-1][0] >= t:
                rows.pop()
            rows.append((t, step, offset + wall))
    return rows


def realisations(run_dir: str) -> list[tuple[str, str]]:
    """``(name, directory)`` of every realisation of a run: an ensemble's members, or the
    run itself (named ``run``)."""
    return [("run" if d == run_dir else os.path.basename(d), d)
            for d in realisation_dirs(run_dir)]


def paper_case_of(name: str) -> str | None:
    """The paper's case label (``Flo1`` ... ``Flo15``) in a case name, or None."""
    m = re.match(r"(?i)(flo\d+)(?!\d)", name)
    return "Flo" + m.group(1)[3:] if m else None


#: What a run's summary.json, or its newest checkpoint's totals, say of all its segments.
RUN_TOTALS = ("wall_s", "segments", "cpus")


def _progress(run_dir: str) -> dict:
    """How far a run got and its wall time: summary.json when the run ended there, else
    the newest checkpoint's state (a run still under way or stopped)."""
    out = {}
    summary = os.path.join(run_dir, "summary.json")
    if os.path.isfile(summary):
        with open(summary) as fh:
            s = json.load(fh)
        out = {"t": s["t_end"], "fluid_steps": s["fluid_steps"],
               **{k: s.get(k) for k in RUN_TOTALS}}
    newest = RunDirectory(run_dir).checkpoints()
    if newest:
        state_path = os.path.join(newest[0], "state.json")
        if os.path.isfile(state_path):
            with open(state_path) as fh:
                st = json.load(fh)
            if st.get("t", -1.0) > out.get("t", -1.0):
                totals = st.get("totals", {})
                out = {"t": st["t"], "fluid_steps": st["fluid_steps"],
                       **{k: totals.get(k) for k in RUN_TOTALS}}
    return out


def _write_csv(path: str, header: list[str], rows) -> None:
    def write(tmp):
        with open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            w.writerows(rows)
    replace_atomically(path, write)


def _fmt(v) -> str:
    return f"{v:.10g}" if isinstance(v, (float, np.floating)) else str(v)


#: What a run is for: the claims are judged on "campaign" runs only; "ladder" runs compare
#: fidelity rungs, "context" runs are kept for reference (for example an earlier version).
ROLES = ("campaign", "ladder", "context")


def collect_realisation(run_dir: str, analysis_dir: str, dest: str, paper_case: str,
                        run_label: str, name: str, members: int,
                        role: str = "campaign", series: str | None = None) -> dict:
    """Write the compact files of one analysed realisation into ``dest``; returns its
    summary (also ``dest/summary.json``). ``series``: the runs it is pooled with (default:
    its own run, ``run_label``)."""
    tables = {fname: os.path.join(analysis_dir, fname)
              for fname in ("frames.csv", "transitions.csv", "big_growth.csv")}
    for src in tables.values():     # all there before anything is written
        if not os.path.isfile(src):
            raise FileNotFoundError(f"{src}: missing (was the run analysed with eta known?)")
    os.makedirs(dest, exist_ok=True)
    for fname, src in tables.items():
        with open(src) as fh:
            write_text_atomic(os.path.join(dest, fname), fh.read())
    with h5py.File(os.path.join(analysis_dir, "analysis.h5"), "r") as h:
        attrs = dict(h.attrs)
        stage = {k: v.item() if hasattr(v, "item") else v for k, v in h["stage"].attrs.items()}
        fit = {k: v.item() if hasattr(v, "item") else v for k, v in h["fit"].attrs.items()}
        sd = {k: h["size_distribution"][k][()] for k in h["size_distribution"]}
        align = None
        if "alignment" in h:
            g = h["alignment"]
            align = {"pdf": g["pdf"][()], "edges": g["bin_edges"][()], "counts": g["counts"][()],
                     "pairs": g.attrs["pairs"].split(","),
                     "classes": g.attrs["size_classes"].split(",")}
        big = dict(h["big_growth"].attrs) if "big_growth" in h else {}
    edges = sd.get("edges", np.zeros(0))
    _write_csv(os.path.join(dest, "size_distribution.csv"),
               ["Df_over_Dp_lo", "Df_over_Dp_hi", "count", "pdf"],
               [[_fmt(edges[i]), _fmt(edges[i + 1]), int(sd["count"][i]), _fmt(sd["pdf"][i])]
                for i in range(len(sd.get("count", [])))])
    if align is not None:
        rows = []
        for c, cls in enumerate(align["classes"]):
            for p, pair in enumerate(align["pairs"]):
                for b in range(len(align["edges"]) - 1):
                    rows.append([cls, int(align["counts"][c]), pair, _fmt(align["edges"][b]),
                                 _fmt(align["edges"][b + 1]), _fmt(align["pdf"][c, p, b])])
        _write_csv(os.path.join(dest, "alignment.csv"),
                   ["size_class", "samples", "pair", "abs_cos_lo", "abs_cos_hi", "pdf"], rows)
    _write_csv(os.path.join(dest, "progress.csv"), ["time", "fluid_step", "wall_s"],
               [[_fmt(t), n, _fmt(w)] for t, n, w in
                progress_table(os.path.join(run_dir, "coupler.log"))])
    case = load_case(os.path.join(run_dir, "case.toml"))
    p, c, fl = case["particles"], case["coupling"], case.get("fluid", {})
    progress = _progress(run_dir)
    summary = {
        "paper_case": paper_case, "run": run_label, "realisation": name, "role": role,
        "series": series or run_label, "members_in_run": members,
        "rung": {"grid": fl.get("grid"), "sampling": c["sampling"],
                 "time_interpolation": c["time_interpolation"], "contact": p["contact"],
                 "lubrication": p["lubrication"], "n_sub": c.get("n_sub")},
        "particles": {k: p[k] for k in ("N", "D_p", "rho_s", "Co", "seed")},
        "fluid": {k: fl.get(k) for k in ("Re", "D_s", "seed")},
        "duration": c["duration"], "t_reached": progress.get("t"),
        "finished": bool(progress.get("t") is not None
                         and progress["t"] >= c["duration"] * (1 - 1e-9)),
        "fluid_steps": progress.get("fluid_steps"), "wall_s": progress.get("wall_s"),
        "segments": progress.get("segments"), "cpus": progress.get("cpus"),
        "eta": float(attrs["eta"]) if "eta" in attrs else None, "d_p": float(attrs["d_p"]),
        "dT": float(attrs["dT"]), "stage": stage, "fit": fit,
        "big_growth_mean_growth": float(big.get("mean_growth", float("nan"))),
        "big_growth_mean_duration": float(big.get("mean_duration", float("nan"))),
        "flow": flow_summary(run_dir),
    }
    write_text_atomic(os.path.join(dest, "summary.json"),
                      json.dumps(summary, indent=1, default=_fmt) + "\n")
    return summary


#: The fluid statistics of fluid_stats.csv that a summary keeps as means over the run.
FLOW_STATS = ("G", "eta", "u_rms", "epsilon", "Re_lambda", "k_max_eta")


def flow_summary(run_dir: str) -> dict | None:
    """Means of :data:`FLOW_STATS` over the particles' time (t >= 0) of a realisation's
    fluid_stats.csv, and epsilon's means over the first and the second half of that time
    (their ratio shows whether the turbulence stayed stationary); None without the file."""
    path = os.path.join(run_dir, "fluid_stats.csv")
    if not os.path.isfile(path):
        return None
    with open(path, newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if float(r["time"]) >= 0.0]
    if not rows:
        return None
    col = {k: np.array([float(r[k]) for r in rows]) for k in ("time",) + FLOW_STATS}
    half = col["time"] < 0.5 * col["time"][-1]
    out = {k: float(col[k].mean()) for k in FLOW_STATS}
    # a run of one fluid-statistics row has an empty first half: NaN, not a warning
    out["epsilon_halves"] = [float(e.mean()) if e.size else float("nan")
                             for e in (col["epsilon"][half], col["epsilon"][~half])]
    return out


STAGE_KEYS = ("N_f_eq", "t_eq", "window_start", "reached", "drift", "drift_err")


def stage_of_frames(frames_csv: str) -> dict:
    """The equilibrium stage (:func:`~coupler.analysis.stages.equilibrium_stage`, today's
    rule) of the N_f series in a frames.csv."""
    with open(frames_csv, newline="") as fh:
        rows = list(csv.DictReader(fh))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")            # "no plateau yet" is recorded, not shown
        return equilibrium_stage(np.array([float(r["time"]) for r in rows]),
                                 np.array([float(r["N_f"]) for r in rows]))


def _same(old: dict, new: dict, keys) -> bool:
    return all(bool(old[k]) == bool(new[k]) if k == "reached" else
               np.isclose(float(old[k]), float(new[k]), rtol=1e-8, equal_nan=True)
               for k in keys)


def _stale(analysis_dir: str, run_dir: str) -> bool:
    """No analysis yet, one from an older version (without some table, or with a plateau
    verdict that today's rule would not give), or a dump newer than it (the run went on)."""
    h5 = os.path.join(analysis_dir, "analysis.h5")
    tables = ("frames.csv", "transitions.csv", "big_growth.csv")
    if not os.path.isfile(h5) or not all(os.path.isfile(os.path.join(analysis_dir, f))
                                         for f in tables):
        return True
    with open(os.path.join(analysis_dir, "big_growth.csv")) as fh:
        if "growth_censored" not in fh.readline():     # written before growth was recorded
            return True
    with open(os.path.join(analysis_dir, "transitions.csv")) as fh:
        if "theta_id_gro_np2" not in fh.readline():    # written before the split by N_p
            return True
    with h5py.File(h5, "r") as h:
        cached = dict(h["stage"].attrs)
    if not _same(cached, stage_of_frames(os.path.join(analysis_dir, "frames.csv")), STAGE_KEYS):
        return True
    dumps = glob.glob(os.path.join(run_dir, "dumps", "dump.*"))
    return bool(dumps) and max(os.path.getmtime(d) for d in dumps) > os.path.getmtime(h5)


def collect_run(run_dir: str, results_dir: str, label: str | None = None,
                paper_case: str | None = None, quiet: bool = True,
                role: str = "campaign", series: str | None = None) -> list[dict]:
    """Analyse (where needed) and collect every realisation of ``run_dir`` into
    ``results_dir/<label>/`` (label: the run directory's name); ``paper_case``: the
    paper's case label, by default read from the case name; ``role``: one of
    :data:`ROLES`; ``series``: the name under which the report pools it with other runs
    (a campaign entry's seeds; default: the label). Returns the summaries."""
    if role not in ROLES:
        raise ValueError(f"role {role!r}: expected one of {', '.join(ROLES)}")
    if paper_case is not None and paper_case not in FLOCCULATION:
        raise ValueError(f"unknown paper case {paper_case!r}; known: {', '.join(FLOCCULATION)}")
    if not os.path.isdir(run_dir):
        raise FileNotFoundError(f"{run_dir}: not a run directory")
    label = label or os.path.basename(os.path.normpath(run_dir))
    case_name = load_case(os.path.join(run_dir, "case.toml"))["case"]["name"]
    paper_case = paper_case or paper_case_of(case_name) or paper_case_of(label)
    found = realisations(run_dir)
    unnamed = [name for name, _ in found if paper_case_of(name) is None]
    if paper_case is None and unnamed:
        raise ValueError(f"{run_dir}: no paper case (Flo1 ... Flo15) in the case name "
                         f"{case_name!r} or the realisation names; pass one")
    from ..cli import main as coupler_main
    summaries = []
    for name, directory in found:
        analysis = os.path.join(directory, "analysis")
        if _stale(analysis, directory):
            argv = ["analyse", directory, "--no-plots"] + (["--quiet"] if quiet else [])
            if coupler_main(argv) != 0:
                raise RuntimeError(f"the analysis of {directory} failed")
        # a member named after a paper case (Flo11_seed2) belongs to that case: one
        # ensemble may hold several cases of one flow (Flo10-13 all live in Tur6)
        summaries.append(collect_realisation(directory, analysis,
                                             os.path.join(results_dir, label, name),
                                             paper_case_of(name) or paper_case, label, name,
                                             len(found), role, series))
    return summaries


def restage(results_dir: str) -> list[str]:
    """Re-derive the plateau verdict of every collected realisation from its frames.csv
    with the current :func:`~coupler.analysis.stages.equilibrium_stage` (after a change to
    that rule): ``reached``, ``drift`` and ``drift_err`` in its summary.json are replaced
    where they differ. ``N_f,eq``, ``t_eq`` and the window must come out as they were
    (within the CSV's ten digits): the size distribution and the eq:fitting_Df fit start at
    t_eq and need the dumps, so a rule that moves them needs `coupler results collect`
    from the run directory, and ValueError names the realisation. Returns the summaries
    rewritten."""
    changed, moved = [], []
    for path in sorted(glob.glob(os.path.join(results_dir, "*", "*", "summary.json"))):
        directory = os.path.dirname(path)
        new = stage_of_frames(os.path.join(directory, "frames.csv"))
        with open(path) as fh:
            summary = json.load(fh)
        old = summary["stage"]
        if not _same(old, new, ("N_f_eq", "t_eq", "window_start")):
            moved.append(os.path.relpath(directory, results_dir))
            continue
        if not _same(old, new, ("reached", "drift", "drift_err")):
            old.update({k: new[k] for k in ("reached", "drift", "drift_err")})
            write_text_atomic(path, json.dumps(summary, indent=1, default=_fmt) + "\n")
            changed.append(path)
    if moved:
        raise ValueError(f"the equilibrium window moves for {', '.join(moved)}: collect "
                         "them again from their run directories (`coupler results collect`)")
    return changed
