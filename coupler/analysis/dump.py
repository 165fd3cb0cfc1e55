"""Reading LAMMPS ``dump custom`` trajectories into MDAnalysis.

MDAnalysis 2.11's own ``LAMMPSDUMP`` reader cannot read the coupler's dumps: it expects
``ITEM: TIMESTEP`` as the first header line, whereas ``dump_modify time yes`` writes
``ITEM: TIME`` before it (and ``dump_modify units yes`` an ``ITEM: UNITS``), it stores
positions in float32 (1e-7 of the box, i.e. 1e-5 D_p: too coarse for the ``h_co/2`` test
near its threshold), and it parses atoms one Python line at a time (about 1 s for 10,000
atoms x 100 frames; :mod:`.dump_parse` does it compiled). :class:`FlocDumpReader` is an MDAnalysis reader (format
``"FLOCDUMP"``) that

* accepts one file or several (frames are ordered by time; a frame whose timestep repeats
  one already read, e.g. at a restart, is skipped),
* reads the optional ``ITEM: UNITS`` and ``ITEM: TIME`` headers (time = ``ITEM: TIME`` when
  present, else ``timestep * step_dt``),
* keeps every per-atom column, sorted by atom ``id``, in float64 in ``ts.data[name]``
  (parsed to within two ulps, see :mod:`.dump_parse`), and
  the wrapped positions relative to the box origin in ``ts.data["positions"]`` (float64,
  shape ``(n_atoms, 3)``); ``ts.positions`` / ``ts.velocities`` hold the usual float32 copies,
* accepts ``x y z`` (unscaled), ``xs ys zs`` (scaled) or ``xu yu zu`` (unwrapped) positions,
  and a ``diameter`` column in place of ``radius``.

Lengths and times are in simulation units (the paper's: box edge 1, ``T0 = L0/U0``);
MDAnalysis' unit conversion is switched off (``units`` are None).
"""
from __future__ import annotations

import glob
import os
import warnings
from collections import deque
from dataclasses import dataclass
from itertools import islice

import MDAnalysis as mda
import numpy as np
from MDAnalysis.coordinates.base import ReaderBase
from MDAnalysis.core.topology import Topology
from MDAnalysis.core.topologyattrs import Atomids, Atomtypes, Masses, Radii, Resids, Resnums, Segids
from MDAnalysis.topology.base import TopologyReaderBase

from .dump_parse import parse_numbers

#: Globs tried, in this order, inside a run directory (then inside its ``dumps/`` folder).
RUN_DIR_GLOBS = ("*.lammpstrj", "*.dump", "dump.*.txt")

_COORDINATE_SETS = (("x", "y", "z", "unscaled"), ("xs", "ys", "zs", "scaled"),
                    ("xu", "yu", "zu", "unwrapped"))


class DumpFormatError(ValueError):
    """A dump file that cannot be read, with the file and the reason in the message."""


@dataclass(frozen=True)
class _FrameIndex:
    path: str
    step: int
    time: float | None
    n_atoms: int
    lo: tuple
    hi: tuple
    periodic: bool
    columns: tuple
    offset: int       # byte offset of the first atom line
    nbytes: int       # bytes of the atom lines


def _index_file(path: str) -> list[_FrameIndex]:
    """Scan one dump file: header values and the byte range of each frame's atom block."""
    frames = []
    with open(path, "rb") as f:
        while True:
            line = f.readline()
            if not line:
                return frames
            time = None
            units_or_time = True
            while units_or_time:
                tag = line.strip()
                if tag == b"ITEM: UNITS":
                    f.readline()
                    line = f.readline()
                elif tag == b"ITEM: TIME":
                    try:
                        time = float(f.readline())
                    except ValueError:
                        raise DumpFormatError(f"{path}: unreadable value after ITEM: TIME")
                    line = f.readline()
                else:
                    units_or_time = False
            if line.strip() != b"ITEM: TIMESTEP":
                raise DumpFormatError(f"{path}: expected 'ITEM: TIMESTEP', found "
                                      f"{line.strip()[:60]!r} (frame {len(frames)}); is this "
                                      "a LAMMPS dump custom file?")
            try:
                step = int(f.readline())
                if f.readline().strip() != b"ITEM: NUMBER OF ATOMS":
                    raise ValueError
                n_atoms = int(f.readline())
            except ValueError:
                raise DumpFormatError(f"{path}: malformed TIMESTEP / NUMBER OF ATOMS header "
                                      f"in frame {len(frames)}")
            box = f.readline().decode().split()
            if box[:3] != ["ITEM:", "BOX", "BOUNDS"]:
                raise DumpFormatError(f"{path}: expected 'ITEM: BOX BOUNDS' in frame {len(frames)}")
            flags = box[3:]
            if any(fl in ("xy", "xz", "yz") for fl in flags):
                raise DumpFormatError(f"{path}: triclinic boxes are not supported (orthogonal "
                                      "periodic boxes only)")
            lo, hi = [], []
            for _ in range(3):
                a, b = f.readline().split()[:2]
                lo.append(float(a))
                hi.append(float(b))
            periodic = [fl == "pp" for fl in flags] if len(flags) == 3 else [True] * 3
            if any(periodic) and not all(periodic):
                raise DumpFormatError(f"{path}: mixed boundaries {' '.join(flags)} are not "
                                      "supported (all 'pp' or none)")
            header = f.readline().decode().split()
            if header[:2] != ["ITEM:", "ATOMS"]:
                raise DumpFormatError(f"{path}: expected 'ITEM: ATOMS ...' in frame {len(frames)}")
            offset = f.tell()
            deque(islice(f, n_atoms), maxlen=0)      # skip the atom lines at C speed
            end = f.tell()
            frames.append(_FrameIndex(path, step, time, n_atoms, tuple(lo), tuple(hi),
                                      all(periodic), tuple(header[2:]), offset, end - offset))


#: MDAnalysis format names of the reader and topology parser: ``mda.Universe(path,
#: format="FLOCDUMP")``, and ``mda.Universe("x.lammpstrj")`` by the file extension.
FORMATS = ["FLOCDUMP", "LAMMPSTRJ"]


class FlocDumpReader(ReaderBase):
    """MDAnalysis reader for LAMMPS ``dump custom`` files with any extra per-atom columns.

    Parameters
    ----------
    filename : str or list of str
        One dump file, several (concatenated in time order) or a run directory (its dumps,
        :func:`dump_paths`): ``mda.Universe("runs/demo", format="FLOCDUMP")``.
    step_dt : float, optional
        LAMMPS timestep size (simulation time units) used for the frame time when a frame
        has no ``ITEM: TIME`` header. Without it such frames get ``time = timestep``
        and a warning.
    """

    format = FORMATS
    units = {"time": None, "length": None, "velocity": None}

    def __init__(self, filename, step_dt: float | None = None, **kwargs):
        paths = [filename] if isinstance(filename, (str, os.PathLike)) else list(filename)
        if not paths:
            raise DumpFormatError("no dump files given")
        paths = [os.fspath(p) for p in paths]
        if len(paths) == 1 and os.path.isdir(paths[0]):
            paths = dump_paths(paths[0])
        super().__init__(paths[0], **kwargs)
        self.filenames = paths
        index = []
        for p in paths:
            if not os.path.isfile(p):
                raise DumpFormatError(f"{p}: no such dump file")
            frames = _index_file(p)
            if not frames:
                raise DumpFormatError(f"{p}: empty dump file (no frame)")
            index.extend(frames)
        if step_dt is None and any(fr.time is None for fr in index):
            warnings.warn("dump frames without ITEM: TIME and no step_dt given: frame time "
                          "is the LAMMPS timestep number", stacklevel=2)
        dt = 1.0 if step_dt is None else float(step_dt)
        times = [fr.time if fr.time is not None else fr.step * dt for fr in index]
        order = sorted(range(len(index)), key=lambda i: (times[i], i))
        self._frames, self._times, seen = [], [], set()
        for i in order:
            if index[i].step in seen:
                continue
            seen.add(index[i].step)
            self._frames.append(index[i])
            self._times.append(times[i])
        n = {fr.n_atoms for fr in self._frames}
        if len(n) != 1:
            raise DumpFormatError(f"{paths[0]}: the number of atoms changes between frames "
                                  f"({sorted(n)}); floc transitions need a fixed set of atoms")
        self._n_atoms = n.pop()
        if self._n_atoms == 0:
            raise DumpFormatError(f"{paths[0]}: the frames hold no atoms")
        self._ids = None           # atom ids of the first frame read: every frame must match
        self._handle = None        # (path, file): one open file (runs dump one file per frame)
        self._dt = self._get_dt()
        self.ts = self._Timestep(self._n_atoms, **self._ts_kwargs)
        self.ts.frame = -1
        self._read_frame(0)

    @property
    def n_atoms(self) -> int:
        return self._n_atoms

    @property
    def n_frames(self) -> int:
        return len(self._frames)

    @property
    def columns(self) -> tuple:
        """Per-atom column names of the first frame."""
        return self._frames[0].columns

    @property
    def times(self) -> np.ndarray:
        """Time of every frame (simulation units)."""
        return np.asarray(self._times)

    def _get_dt(self) -> float:
        """Median time between frames (simulation units), to 12 significant digits (the
        times in the dumps carry the round-off of summed steps); 1 for a single frame."""
        if len(self._times) < 2:
            return 1.0
        return float(f"{np.median(np.diff(self._times)):.12g}")

    def _reopen(self):
        self.ts.frame = -1

    def close(self):
        handle = getattr(self, "_handle", None)
        if handle is not None:
            handle[1].close()
        self._handle = None

    def _read_next_timestep(self, ts=None):
        if self.ts.frame + 1 >= self.n_frames:
            raise EOFError
        return self._read_frame(self.ts.frame + 1)

    def _read_frame(self, frame: int):
        fr = self._frames[frame]
        if self._handle is None or self._handle[0] != fr.path:
            self.close()
            self._handle = (fr.path, open(fr.path, "rb"))
        h = self._handle[1]
        h.seek(fr.offset)
        raw = h.read(fr.nbytes)
        ncol = len(fr.columns)
        try:
            values = parse_numbers(raw, fr.n_atoms * ncol)
        except ValueError as exc:
            raise DumpFormatError(f"{fr.path}: frame at timestep {fr.step}: {exc} "
                                  f"({fr.n_atoms} atoms x {ncol} columns; truncated or "
                                  "ragged file?)") from None
        table = values.reshape(fr.n_atoms, ncol)
        col = {name: j for j, name in enumerate(fr.columns)}
        if "id" in col:
            table = table[np.argsort(table[:, col["id"]], kind="stable")]
            ids = table[:, col["id"]]
            if np.any(ids[1:] == ids[:-1]):
                dup = int(ids[1:][ids[1:] == ids[:-1]][0])
                raise DumpFormatError(f"{fr.path}: frame at timestep {fr.step}: atom id {dup} "
                                      f"appears twice")
            if self._ids is None:
                self._ids = ids.copy()
            elif not np.array_equal(ids, self._ids):
                raise DumpFormatError(f"{fr.path}: frame at timestep {fr.step} holds other atom "
                                      f"ids than the first frame: dumps of different runs "
                                      f"mixed? (floc transitions follow atoms by id)")
        ts = self.ts
        ts.frame = frame
        ts.data.clear()
        for name, j in col.items():
            ts.data[name] = table[:, j].copy()
        if "radius" not in ts.data and "diameter" in ts.data:     # dump custom ... diameter
            ts.data["radius"] = 0.5 * ts.data["diameter"]
        ts.data["step"] = fr.step
        ts.data["time"] = self._times[frame]
        ts.data["dt"] = self._dt
        lo, hi = np.asarray(fr.lo), np.asarray(fr.hi)
        length = hi - lo
        ts.dimensions = [*length, 90.0, 90.0, 90.0]
        ts.data["periodic"] = fr.periodic
        for cx, cy, cz, convention in _COORDINATE_SETS:
            if cx in col and cy in col and cz in col:
                xyz = table[:, [col[cx], col[cy], col[cz]]]
                xyz = xyz * length if convention == "scaled" else xyz - lo
                break
        else:
            raise DumpFormatError(f"{fr.path}: no position columns (x y z, xs ys zs or "
                                  f"xu yu zu) in 'ITEM: ATOMS {' '.join(fr.columns)}'")
        if fr.periodic:
            xyz = np.mod(xyz, length)
        ts.data["positions"] = xyz
        ts.positions = xyz
        if all(c in col for c in ("vx", "vy", "vz")):
            ts.has_velocities = True
            ts.velocities = table[:, [col["vx"], col["vy"], col["vz"]]]
        return ts


def dump_paths(path_args) -> list[str]:
    """Dump files named by ``path_args`` (files, or one run directory searched with
    :data:`RUN_DIR_GLOBS`, then its ``dumps/`` sub-folder). Raises FileNotFoundError."""
    paths = [os.fspath(p) for p in ([path_args] if isinstance(path_args, (str, os.PathLike))
                                    else path_args)]
    if len(paths) == 1 and os.path.isdir(paths[0]):
        for folder in (paths[0], os.path.join(paths[0], "dumps")):
            for pattern in RUN_DIR_GLOBS:
                found = sorted(glob.glob(os.path.join(folder, pattern)))
                if found:
                    return found
        raise FileNotFoundError(f"{paths[0]}: no dump files matching "
                                f"{', '.join(RUN_DIR_GLOBS)} (nor in its dumps/ folder)")
    for p in paths:
        if not os.path.isfile(p):
            raise FileNotFoundError(f"{p}: no such dump file")
    return paths


def open_dumps(path_args, step_dt: float | None = None) -> mda.Universe:
    """An MDAnalysis Universe over LAMMPS dump files (see :class:`FlocDumpReader`).

    ``path_args``: a run directory, a dump file or a list of dump files. Atoms are ordered
    by LAMMPS ``id``; topology attributes ``ids``, ``types`` and ``radii`` are filled from
    the first frame where the columns exist.
    """
    reader = FlocDumpReader(dump_paths(path_args), step_dt=step_dt)
    u = mda.Universe.empty(reader.n_atoms, trajectory=False)
    u.trajectory = reader
    data = reader.ts.data
    if "id" in data:
        u.add_TopologyAttr("ids", data["id"].astype(np.int64))
    if "type" in data:
        u.add_TopologyAttr("types", data["type"].astype(np.int64).astype(str))
    if "radius" in data:
        u.add_TopologyAttr("radii", data["radius"])
    if "mass" in data:
        u.add_TopologyAttr("masses", data["mass"])
    return u


class FlocDumpParser(TopologyReaderBase):
    """MDAnalysis topology of a dump (formats :data:`FORMATS`): one atom per line of the
    first frame, in order of ``id``, with ``ids``, ``types``, ``radii`` (from ``radius``
    or ``diameter``) and ``masses`` (from a ``mass`` column, which the coupler's dumps
    carry; without it MDAnalysis guesses from the types). All atoms form one residue and
    one segment."""

    format = FORMATS

    def parse(self, **kwargs) -> Topology:
        reader = FlocDumpReader(self.filename)
        try:
            data, n = reader.ts.data, reader.n_atoms
        finally:
            reader.close()
        ids = data["id"].astype(np.int64) if "id" in data else np.arange(1, n + 1)
        types = (data["type"].astype(np.int64).astype(str) if "type" in data
                 else np.full(n, "1", dtype=object))
        attrs = [Atomids(ids), Atomtypes(types.astype(object)), Resids(np.array([1])),
                 Resnums(np.array([1])), Segids(np.array(["SYSTEM"], dtype=object))]
        if "radius" in data:
            attrs.append(Radii(data["radius"].copy()))
        if "mass" in data:
            attrs.append(Masses(data["mass"].copy()))
        return Topology(n, 1, 1, attrs=attrs, atom_resindex=np.zeros(n, dtype=int),
                        residue_segindex=np.zeros(1, dtype=int))


def require_columns(ts, names, purpose: str) -> None:
    """Raise :class:`DumpFormatError` naming the per-atom columns in ``names`` that frame
    ``ts`` lacks and what needs them."""
    missing = [n for n in names if n not in ts.data]
    if missing:
        have = [k for k in ts.data if k not in ("step", "time", "dt", "positions", "periodic")]
        raise DumpFormatError(f"dump has no per-atom column {', '.join(repr(m) for m in missing)}"
                              f", needed for {purpose} (columns present: {' '.join(have)})")
