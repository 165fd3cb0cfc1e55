"""The campaign plan: the reproduction's runs in the order they are made, each continued
from its last checkpoint until it is finished, then collected into the results folder.

A plan (``results/campaign.toml``) lists runs::

    [[run]]
    case = "cases/Flo9_64_seeds.toml"   # relative to the plan's directory's parent
    role = "campaign"                   # campaign | ladder | context (default campaign)

    [[run]]
    case = "cases/Flo9_48_nsub12.toml"
    seeds = [1, 2, 3]                   # one run per placement seed: RUNS/<stem>_seed<k>

An entry with ``seeds`` (a case without ``[ensemble]``) stands for one run per seed, its
``[particles] seed`` replaced, made one after the other: each takes a fraction of an
ensemble's wall time, so it can finish within one working session. The runs of an entry form one
*series*: the report pools their realisations as one ensemble's.

:func:`run_campaign` takes them in order: a finished run is collected (if its results are
older than it) and skipped (a run collected to its end counts as finished, also where its
run directory is gone), the first unfinished one is resumed (or started) in
``RUNS/<case file stem>`` and run to its end, collected, and the next one follows. Killed at
any moment, it continues where it stopped when started again, so a long campaign is split
into as many sessions as it takes. A run stopped before its end (a time limit) is
collected part-way, so the results keep what a session got where the machine is not kept.
:func:`campaign_status` says where each run stands.

Several campaigns may work through one plan at once, for example one per core on a
machine where a run gains little from a second rank: each holds a lock on the run it makes
(``RUNS/.locks/run-<name>``, an advisory ``flock`` that the system drops when the process
ends, killed or not) and passes over the runs that another one holds. Collections and
reports take turns under ``RUNS/.locks/collect``, so a report never reads a half-collected
run.
"""
from __future__ import annotations

import contextlib
import fcntl
import glob
import os
import sys
import tomllib
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..config import CaseError, load_case
from .collect import ROLES, _progress, collect_run, paper_case_of, progress_table
from .results import collected_summaries, collected_summary, read_columns


@dataclass(frozen=True)
class PlannedRun:
    """One run of the plan: its case file, its directory name, its role, the placement
    seed that replaces the case's (None: the case's own) and its series (the plan entry's
    name: the case file's stem)."""

    case: str
    name: str
    role: str
    seed: int | None = None
    series: str | None = None

    def overrides(self) -> dict | None:
        """Case overrides of this run (its placement seed), or None."""
        return None if self.seed is None else {"particles": {"seed": self.seed}}


def load_plan(path: str) -> list[PlannedRun]:
    """The runs of a plan file, case paths made absolute (relative ones are taken from the
    repository root: the plan's directory's parent). Raises ValueError naming the problem."""
    try:
        with open(path, "rb") as fh:
            plan = tomllib.load(fh)
    except FileNotFoundError:
        raise ValueError(f"{path}: no such plan file") from None
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{path}: not TOML ({err})") from None
    unknown = set(plan) - {"run"}
    if unknown:
        raise ValueError(f"{path}: unknown table(s) {', '.join(sorted(unknown))}; a plan "
                         "holds [[run]] entries")
    root = os.path.dirname(os.path.dirname(os.path.abspath(path)))
    runs, names = [], set()
    for i, entry in enumerate(plan.get("run", []), 1):
        extra = set(entry) - {"case", "role", "seeds"}
        if "case" not in entry or extra:
            raise ValueError(f"{path}: run {i}: needs case = \"...\" (and optionally role, "
                             f"seeds); got {', '.join(sorted(entry)) or 'nothing'}")
        role = entry.get("role", "campaign")
        if role not in ROLES:
            raise ValueError(f"{path}: run {i}: role {role!r}, expected one of "
                             f"{', '.join(ROLES)}")
        case = entry["case"] if os.path.isabs(entry["case"]) else os.path.join(root,
                                                                               entry["case"])
        if not os.path.isfile(case):
            raise ValueError(f"{path}: run {i}: case file {entry['case']} not found")
        stem = os.path.splitext(os.path.basename(case))[0]
        seeds = _seeds(path, i, entry, case)
        for seed in seeds:
            name = stem if seed is None else f"{stem}_seed{seed}"
            if name in names:
                raise ValueError(f"{path}: run {i}: {name} appears twice")
            names.add(name)
            runs.append(PlannedRun(case, name, role, seed, stem))
    if not runs:
        raise ValueError(f"{path}: no [[run]] entries")
    return runs


def _seeds(path: str, i: int, entry: dict, case: str) -> list[int | None]:
    """The placement seeds of a plan entry ([None]: the case's own), checked."""
    if "seeds" not in entry:
        return [None]
    seeds = entry["seeds"]
    if (not isinstance(seeds, list) or not seeds or len(set(seeds)) != len(seeds)
            or not all(isinstance(k, int) and not isinstance(k, bool) and k >= 0
                       for k in seeds)):
        raise ValueError(f"{path}: run {i}: seeds must be a list of distinct integers >= 0, "
                         f"got {seeds!r}")
    try:
        has_ensemble = "ensemble" in load_case(case)
    except CaseError as err:           # the case's own error, named with the plan entry
        raise ValueError(f"{path}: run {i}: {err}") from None
    if has_ensemble:
        raise ValueError(f"{path}: run {i}: seeds with an [ensemble] case: its members set "
                         "their own seeds")
    return list(seeds)


def _collected_time(results_dir: str, name: str) -> float | None:
    """The time the run's results were collected at (the least over its realisations)."""
    times = [float(s["t_reached"]) for _, s in collected_summaries(results_dir, name)]
    return min(times) if times else None


def _where(run_dir: str) -> float | None:
    """Particle time a run directory has reached (its summary or newest checkpoint)."""
    if not os.path.isdir(run_dir):
        return None
    from .collect import realisations
    directory = realisations(run_dir)[0][1]     # an ensemble's first member holds the clock
    return _progress(directory).get("t")


def _lock_path(runs_dir: str, name: str) -> str:
    """The lock of the planned run ``name`` (``name`` None: of collecting and reporting)."""
    return os.path.join(runs_dir, ".locks", "collect" if name is None else f"run-{name}")


@contextlib.contextmanager
def _locked(path: str, wait: bool):
    """Hold an exclusive ``flock`` on ``path`` (made if missing); yields False, holding
    nothing, where another process holds it and ``wait`` is False."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "a") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def held_elsewhere(runs_dir: str, name: str) -> bool:
    """Whether a campaign process holds the run ``name`` (is making it now). Reads only:
    works on a runs folder one may not write to."""
    try:
        fh = open(_lock_path(runs_dir, name))
    except FileNotFoundError:
        return False
    with fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(fh, fcntl.LOCK_UN)
        return False


def _state(p: PlannedRun, runs_dir: str, results_dir: str):
    """``duration, t, finished, collected, grid`` of a planned run: its case's duration, the
    particle time its directory reached (None: not started), whether it is finished (also
    where it is collected to its end and its run directory is gone), the time its results
    were collected at (None: never) and its case's fluid grid (points per side)."""
    case = load_case(p.case)
    duration = case["coupling"]["duration"]
    t = _where(os.path.join(runs_dir, p.name))
    collected = _collected_time(results_dir, p.name)
    finished = any(x is not None and x >= duration * (1 - 1e-9) for x in (t, collected))
    return duration, t, finished, collected, case["fluid"]["grid"]


class _Pace:
    """The wall time a run took over particle time, from its progress lines: measured where
    it ran, extrapolated beyond at the rate of its last quarter (a run gets slower as its
    flocs grow: more contacts per step)."""

    def __init__(self, rows, cpus=()):
        self.t = [float(r[0]) for r in rows]
        self.wall_h = [float(r[2]) / 3600.0 for r in rows]
        self.cpus = tuple(cpus)

    @classmethod
    def of_run(cls, name: str, runs_dir: str, results_dir: str) -> "_Pace":
        """From the progress lines of the run directory's coupler.log, else (a machine
        without the directory) from the progress.csv that its collection kept; with the
        CPUs it recorded (its summary or newest checkpoint, else the collected summary)."""
        run_dir = os.path.join(runs_dir, name)
        log = os.path.join(run_dir, "coupler.log")
        if os.path.isfile(log):
            return cls(progress_table(log), _progress(run_dir).get("cpus") or ())
        kept = sorted(glob.glob(os.path.join(results_dir, name, "*", "progress.csv")))
        if not kept:
            return cls([])
        p, directory = read_columns(kept[0]), os.path.dirname(kept[0])
        summary = collected_summary(directory) or {}
        return cls(list(zip(p["time"], p["fluid_step"], p["wall_s"])), summary.get("cpus") or ())

    @property
    def known(self) -> bool:
        return len(self.t) >= 2 and self.t[-1] > self.t[0]

    def _last_quarter(self) -> int:
        """Index of the first progress line of the last quarter of the run's time."""
        k = next(i for i, ti in enumerate(self.t) if ti >= self.t[-1]
                 - 0.25 * (self.t[-1] - self.t[0]))
        return min(k, len(self.t) - 2)

    def at(self, t: float) -> float:
        """Wall hours at particle time ``t`` (requires :attr:`known`)."""
        if t <= self.t[-1]:
            return float(np.interp(t, [0.0] + self.t, [0.0] + self.wall_h))
        k = self._last_quarter()
        rate = (self.wall_h[-1] - self.wall_h[k]) / (self.t[-1] - self.t[k])
        return self.wall_h[-1] + (t - self.t[-1]) * rate

    def speed_against(self, guide: "_Pace") -> float:
        """This run's wall time over ``guide``'s across this run's last quarter: the
        machine and the load it runs with now, against the guide's at the same times."""
        k = self._last_quarter()
        theirs = guide.at(self.t[-1]) - guide.at(self.t[k])
        return (self.wall_h[-1] - self.wall_h[k]) / theirs if theirs > 0 else 1.0


class _Record(NamedTuple):
    """What a run's record is matched on when it guides another run's estimate."""

    series: str
    case: str
    grid: int
    reached: float
    pace: _Pace


def campaign_status(plan: list[PlannedRun], runs_dir: str, results_dir: str) -> list[dict]:
    """Per planned run: ``name, role, duration, t`` (None: not started), ``finished``,
    ``collected`` (time of the collected results, or None), ``wall_h`` (wall hours spent,
    None when unknown), ``left_h``: wall hours still needed (None when there is nothing to
    go by), ``guide``, ``scale``: the run whose record gave ``left_h`` and the factor
    applied to it, and ``again``: for a run to be made afresh, the time up to which its own
    collected record gave ``left_h`` (else None). The pace changes over a run (flocs
    grow), so the record of a run that went further beats a run's own rate. A run under
    way follows

    * the most advanced run of its series (a sibling seed) that went further;
    * else the most advanced run of its paper case on another rung that went further;
    * else the most advanced run of another case that went further (the first seed of a
      case: flocs grow and slow every run down, which its own rate does not foresee),
      one on the same grid where there is one (the fluid's share of the cost, largest
      early in a run, differs between grids, so another grid's pace scales differently
      later than where the scale was taken);
    * else its own rate over its last quarter, carried on.

    "Most advanced" counts up to this run's end: of the runs that qualify alike and reach
    it, one made on the CPU this run last ran on (this machine's, before it records one) is
    taken, since the scale then holds only the load beside it and not another CPU's speed.

    A guide's record is scaled by the ratio of the two runs' wall hours across this run's
    last quarter (:meth:`_Pace.speed_against`): another machine, another rung, or other
    work beside it. A run's record is read from its directory, or from its collected
    results where the directory is gone. A run not started here but collected part-way
    elsewhere starts afresh: its collected record up to where it got, then the record that
    would guide it there. Another run not started yet takes the whole estimated time of
    its series' most advanced run."""
    from ..runs.coupled import this_cpu

    rows, paces = [], {}
    for p in plan:
        duration, t, finished, collected, grid = _state(p, runs_dir, results_dir)
        reached = t if t is not None else collected
        pace = _Pace.of_run(p.name, runs_dir, results_dir) if reached is not None else None
        if pace is not None and pace.known:
            paces[p.name] = _Record(p.series, paper_case_of(p.name), grid, reached, pace)
        rows.append({"name": p.name, "role": p.role, "duration": duration, "t": t,
                     "finished": finished, "collected": collected,
                     # a run collected part-way elsewhere starts afresh here: no hours
                     "wall_h": pace.wall_h[-1] if pace is not None and pace.known
                     and (finished or t is not None) else None,
                     "left_h": 0.0 if finished else None, "guide": None, "scale": 1.0,
                     "again": None,
                     "busy": held_elsewhere(runs_dir, p.name)})

    def furthest(beyond: float, keep) -> str | None:
        """The run past ``beyond`` that went furthest among those ``keep(name, series,
        case)`` accepts."""
        found = [(g.reached, name) for name, g in paces.items()
                 if g.reached > beyond and keep(name, g.series, g.case)]
        return max(found)[1] if found else None

    def guide_of(p: PlannedRun, t: float, duration: float) -> str | None:
        """The run whose record guides ``p``, now at ``t``: the ranking above, as one key."""
        own = paces[p.name]
        cpu = own.pace.cpus[-1] if own.pace.cpus else this_cpu()  # none recorded yet
        ranked = [((g.series == own.series, g.case == own.case, g.grid == own.grid,
                    min(g.reached, duration), cpu in g.pace.cpus), name)
                  for name, g in paces.items() if g.reached > t and name != p.name]
        return max(ranked)[1] if ranked else None

    for p, row in zip(plan, rows):          # runs under way; theirs guide those not started
        if row["finished"] or p.name not in paces:
            continue
        # not started here but collected part-way elsewhere: it starts afresh, and its
        # collected record (same case and seed) is its estimate to where it got
        again = row["t"] is None
        t, own = paces[p.name].reached if again else row["t"], paces[p.name].pace
        guide = guide_of(p, t, row["duration"])
        if guide is None:
            guide = p.name
        else:
            row["scale"] = own.speed_against(paces[guide].pace)
        pace = paces[guide].pace
        row.update(guide=None if guide == p.name else guide, again=t if again else None,
                   left_h=row["scale"] * (pace.at(row["duration"]) - pace.at(t))
                   + (own.at(t) if again else 0.0))
    by_name = {row["name"]: row for row in rows}
    for p, row in zip(plan, rows):          # not started, without a record of its own
        if not row["finished"] and row["t"] is None and row["left_h"] is None:
            sibling = furthest(-1.0, lambda name, series, case: series == p.series
                               and name != p.name)
            if sibling is not None and by_name[sibling]["left_h"] is not None:
                # wall_h None: the sibling is made afresh too, and left_h is its whole time
                row.update(guide=sibling, left_h=(by_name[sibling]["wall_h"] or 0.0)
                           + by_name[sibling]["left_h"])
    return rows


def run_campaign(plan: list[PlannedRun], runs_dir: str, results_dir: str, comm,
                 quiet: bool = False, max_steps: int | None = None, report=None,
                 hours: float | None = None) -> bool:
    """Run the plan (module docstring); returns True when every run is finished and
    collected. ``max_steps``: stop the current run after that many fluid steps; ``hours``:
    stop the campaign after the first fluid step past that wall time, with a checkpoint
    (then the campaign is not finished). A run stopped before its end is collected
    part-way where that gets further than its collected results. ``report``: called after
    each collection (for example to regenerate docs/reproduction.md). A run that another
    campaign process holds is passed over (then this one returns False)."""
    import time

    deadline = (comm.bcast(time.time() + 3600.0 * hours if comm.rank == 0 else None)
                if hours is not None else None)
    passed_over = False
    for p in plan:
        with _claimed(comm, _lock_path(runs_dir, p.name)) as got:
            if not got:
                if comm.rank == 0 and not quiet:
                    print(f"campaign: {p.name} is being made by another campaign; passed "
                          "over", flush=True)
                passed_over = True
            elif not _advance(p, runs_dir, results_dir, comm, quiet, max_steps, report,
                              deadline):
                return False
    return not passed_over


def _advance(p: PlannedRun, runs_dir: str, results_dir: str, comm, quiet: bool,
             max_steps: int | None, report, deadline: float | None) -> bool:
    """Make the run ``p`` (its lock held) to its end and collect it; False where it stopped
    before its end (``max_steps``, the ``deadline``: wall-clock seconds since the epoch),
    then collected part-way."""
    import time

    from ..runs.coupled import run_case
    out = os.path.join(runs_dir, p.name)
    duration, t, finished, collected, _ = _state(p, runs_dir, results_dir)  # now, held
    if not finished:
        left = None
        if deadline is not None:
            left = comm.bcast((deadline - time.time()) / 3600.0 if comm.rank == 0 else None)
            if left <= 0:
                return False
        if comm.rank == 0 and not quiet:
            print(f"campaign: {p.name} ({p.role}) "
                  + (f"from t = {t:.6g}" if t is not None else "from the start")
                  + f" to t = {duration:g}", flush=True)
        run_case(p.case, out, comm, resume=True, quiet=quiet, max_steps=max_steps,
                 max_hours=left, overrides=p.overrides())
        duration, t, finished, collected, _ = _state(p, runs_dir, results_dir)
    # a run stopped before its end (a session's time limit) is collected part-way, so that
    # the results keep what it got even where its directory does not survive the machine;
    # never over a collection that went further (an earlier start)
    if collected is None or collected < (t or 0.0) - 1e-9:
        _collect(p, out, runs_dir, results_dir, comm, quiet, report, part_way=not finished)
    return finished


def _collect(p: PlannedRun, out: str, runs_dir: str, results_dir: str, comm, quiet: bool,
             report, part_way: bool = False) -> None:
    """Collect the run directory ``out`` of ``p`` on rank 0 (collections take turns) and
    call ``report``; every rank raises rank 0's error, so none waits for it. ``part_way``:
    a run stopped before its end, which may be too early to collect (no fluid statistics
    yet): then it says so and the campaign stops cleanly."""
    from ..commands import serial_section
    failure = None
    if comm.rank == 0:
        try:
            with _locked(_lock_path(runs_dir, None), wait=True), serial_section():
                _collect_here(p, out, results_dir, quiet, report, part_way)
        except Exception as err:        # noqa: BLE001 -- raised on every rank below
            failure = err
    failure = comm.bcast(failure)
    if failure is not None:
        raise failure


def _collect_here(p: PlannedRun, out: str, results_dir: str, quiet: bool, report,
                  part_way: bool) -> None:
    """The work of :func:`_collect`, in this process."""
    if part_way and not quiet:
        print(f"campaign: {p.name} stopped before its end; collecting it part-way",
              flush=True)
    try:
        collect_run(out, results_dir, label=p.name, quiet=True, role=p.role,
                    series=p.series)
    except (FileNotFoundError, ValueError, RuntimeError) as err:
        if not part_way:
            raise
        # too early for its statistics: collected at a later stop or at its end
        print(f"campaign: {p.name} not collected part-way: {err}", file=sys.stderr,
              flush=True)
        return
    if report is not None:
        report()


@contextlib.contextmanager
def _claimed(comm, path: str):
    """:func:`_locked` without waiting, on rank 0; its answer on every rank of ``comm``."""
    if comm.rank == 0:
        with _locked(path, wait=False) as got:
            yield comm.bcast(got)
    else:
        yield comm.bcast(None)
