"""The run directory of a run (``coupler run``, ``coupler turbulence``): its identity, its
outputs and its checkpoints.

A run records its identity in ``run.json``: the physics of the case (every key that changes
the trajectory, with defaults filled in), its SHA-256 and the start time. With it:

* a fresh run into a directory that holds a run (or any other file) is refused; the
  message names ``--resume``, ``--extend T`` and ``--overwrite``;
* ``--overwrite`` removes the old run's outputs (the names in :data:`OUTPUTS`) first;
* ``--resume`` continues the recorded physics only: a case whose physics differs is
  refused with the list of changed keys; the run-control keys of :data:`CONTROL_KEYS`
  (duration, output intervals, progress, threads) may change;
* checkpoints are ``checkpoints/ckpt_<fluid step>``; :meth:`RunDirectory.checkpoints`
  lists the complete ones newest first, so a damaged newest one falls back to the last.

Directories written before ``run.json`` existed are adopted from their ``case.toml``.
"""
from __future__ import annotations

import datetime
import glob
import hashlib
import json
import os
import shutil

from ..atomic_files import write_text_atomic
from ..config import CaseError

#: Keys that do not change a trajectory: a resumed run may change them.
CONTROL_KEYS = {
    "case": {"name", "description", "reference"},
    "coupling": {"duration", "dump_every", "stats_every", "snapshot_every",
                 "checkpoint_every", "progress_every", "threads", "member_threads",
                 "fluid_ahead"},
    "run": {"t_end", "t_average_start", "stats_every", "checkpoint_every", "snapshot_every",
            "threads", "mean_window"},
}

#: What runs write into their directory (names or glob patterns; removed by --overwrite):
#: coupler run's, then coupler turbulence's.
OUTPUTS = ("run.json", "case.toml", "coupler.log", "log.lammps", "fluid_stats.h5",
           "fluid_stats.csv", "summary.json", "dumps", "snapshots", "checkpoints", "analysis",
           "members",
           "stats.h5", "checkpoint.h5", "snapshot_*.h5", "snapshot_*.xmf", "snapshots.xmf",
           "grid_*.h5", "stats_timeseries.png", "spectra.png", "vorticity_slice.png")

IDENTITY = "run.json"


class RunDirError(CaseError):
    """The run directory cannot be used as asked (exit status 2, one line)."""


def physics_of(case) -> dict:
    """The case without its run-control keys: ``{table: {key: value}}``, JSON-ready."""
    out = {}
    for table, values in case.items():
        keep = {k: v for k, v in values.items() if k not in CONTROL_KEYS.get(table, ())}
        if keep:
            out[table] = keep
    return json.loads(json.dumps(out))


def case_hash(physics: dict) -> str:
    return hashlib.sha256(json.dumps(physics, sort_keys=True).encode()).hexdigest()


def changed_keys(old: dict, new: dict) -> list[str]:
    """``table.key: old -> new`` for every physics key that differs (missing: unset)."""
    out = []
    for table in sorted(set(old) | set(new)):
        a, b = old.get(table, {}), new.get(table, {})
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                out.append(f"[{table}] {key}: {a.get(key, 'unset')!r} -> {b.get(key, 'unset')!r}")
    return out


class RunDirectory:
    """The run directory ``path`` (rank-0 file-system work; see :func:`coupler.runs.on_root`
    to call these methods collectively)."""

    def __init__(self, path: str):
        self.path = path
        self.checkpoint_dir = os.path.join(path, "checkpoints")

    # ---- identity ----------------------------------------------------------------
    def identity(self) -> dict | None:
        """The recorded identity, or None when the directory holds no run. A directory of an
        older version (``case.toml`` but no ``run.json``) is adopted from its case.toml."""
        path = os.path.join(self.path, IDENTITY)
        if os.path.exists(path):
            try:
                with open(path) as fh:
                    ident = json.load(fh)
                ident["physics"], ident["case_sha256"]
            except (OSError, ValueError, KeyError, TypeError) as exc:
                raise RunDirError(f"{path}: not a readable run identity ({exc}); move the "
                                  f"directory aside or use --overwrite") from None
            return ident
        recorded = os.path.join(self.path, "case.toml")
        has_checkpoint = (os.path.isdir(self.checkpoint_dir) or
                          os.path.exists(os.path.join(self.path, "checkpoint.h5")))
        if os.path.exists(recorded) and has_checkpoint:
            from ..config import load_case
            return self._identity_of(load_case(recorded), adopted=True)
        return None

    @staticmethod
    def _identity_of(case, adopted: bool = False) -> dict:
        physics = physics_of(case)
        return {"case_sha256": case_hash(physics), "physics": physics,
                "started": None if adopted else
                datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                "case_file": case.path}

    def contents(self) -> list[str]:
        try:
            return sorted(os.listdir(self.path))
        except FileNotFoundError:
            return []
        except NotADirectoryError:
            raise RunDirError(f"run directory {self.path}: is a file or lies below one") from None

    # ---- claiming ------------------------------------------------------------------
    def claim_fresh(self, case, overwrite: bool, subdirs: tuple[str, ...] = ()) -> None:
        """Prepare the directory for a fresh run of ``case``: refuse a directory that holds
        anything (unless ``overwrite``: remove the outputs of the run there), create it with
        ``subdirs`` and record the identity."""
        names = self.contents()
        if names and not overwrite:
            ident = self.identity()
            what = (f"holds a run of case {ident['case_file'] or '?'}" if ident else
                    f"is not empty ({', '.join(names[:4])}{', ...' if len(names) > 4 else ''})")
            raise RunDirError(f"run directory {self.path} {what}: use --resume to continue "
                              f"it, --extend T to run a finished run on to time T, or "
                              f"--overwrite to delete its outputs and start over")
        if names:
            for pattern in OUTPUTS:
                for p in glob.glob(os.path.join(glob.escape(self.path), pattern)):
                    if os.path.isdir(p) and not os.path.islink(p):
                        shutil.rmtree(p)
                    else:
                        os.unlink(p)
        self._makedirs(subdirs)
        write_text_atomic(os.path.join(self.path, IDENTITY),
                          json.dumps(self._identity_of(case), indent=1) + "\n")

    def check_resume(self, case) -> dict:
        """The identity of the run to resume, after checking that ``case`` has its physics;
        raises RunDirError naming the changed keys otherwise. Records the identity of an
        adopted older directory."""
        ident = self.identity()
        if ident is None:
            raise RunDirError(f"--resume: {self.path} holds no run")
        new = physics_of(case)
        changes = changed_keys(ident["physics"], new)
        if changes:
            raise RunDirError(
                f"--resume: the case changes the physics of the run in {self.path} ("
                + "; ".join(changes) + "). Only run-control keys may change ("
                + ", ".join(sorted(CONTROL_KEYS["coupling"])) + "); start a new run "
                "directory for new physics")
        if not os.path.exists(os.path.join(self.path, IDENTITY)):
            write_text_atomic(os.path.join(self.path, IDENTITY), json.dumps(ident, indent=1) + "\n")
        return ident

    def _makedirs(self, subdirs: tuple[str, ...] = ()) -> None:
        try:
            for d in (self.path,) + tuple(os.path.join(self.path, s) for s in subdirs):
                os.makedirs(d, exist_ok=True)
            probe = os.path.join(self.path, ".write_test")
            with open(probe, "w"):
                pass
            os.unlink(probe)
        except OSError as exc:
            raise RunDirError(f"run directory {self.path}: cannot write there "
                              f"({exc.strerror or exc})") from None

    def prepare_resume(self, subdirs: tuple[str, ...] = ()) -> None:
        """Check that the directory can still be written (and has ``subdirs``)."""
        self._makedirs(subdirs)

    # ---- checkpoints ---------------------------------------------------------------
    def checkpoints(self) -> list[str]:
        """Complete checkpoint directories, newest first: the one ``latest`` names, then the
        others by fluid step (a checkpoint is complete once renamed from its temporary
        name, which happens after all its files are written)."""
        try:
            names = [n for n in os.listdir(self.checkpoint_dir) if n.startswith("ckpt_")]
        except FileNotFoundError:
            return []
        names.sort(reverse=True)
        latest = os.path.join(self.checkpoint_dir, "latest")
        try:
            with open(latest) as fh:
                first = fh.read().strip()
            if first in names:
                names.remove(first)
                names.insert(0, first)
        except OSError:
            pass
        return [os.path.join(self.checkpoint_dir, n) for n in names]

    def prune_checkpoints(self, keep: int = 2) -> None:
        """Remove all but the ``keep`` newest checkpoints (by fluid step)."""
        names = sorted(n for n in os.listdir(self.checkpoint_dir) if n.startswith("ckpt_"))
        for old in names[:-keep]:
            shutil.rmtree(os.path.join(self.checkpoint_dir, old), ignore_errors=True)

    def discard_outputs_after(self, timestep: int, snapshot_index: int) -> None:
        """Remove the dumps of LAMMPS timesteps after ``timestep`` and the snapshots numbered
        from ``snapshot_index`` on: the abandoned future of a run resumed from an earlier
        checkpoint (the resumed run writes them again)."""
        for sub, prefix, first in (("dumps", "dump.", timestep + 1),
                                   ("snapshots", "snapshot_", snapshot_index)):
            d = os.path.join(self.path, sub)
            if not os.path.isdir(d):
                continue
            for name in os.listdir(d):
                stem = name[len(prefix):].split(".")[0] if name.startswith(prefix) else ""
                if stem.isdigit() and int(stem) >= first:
                    os.unlink(os.path.join(d, name))
