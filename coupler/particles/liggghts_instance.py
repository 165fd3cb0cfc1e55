"""LIGGGHTS 3.8 as a second particle engine: a thin ctypes driver over ``libliggghts.so``'s C
library interface (``library.h``: ``lammps_open_no_mpi``, ``lammps_command``,
``lammps_extract_*``) with ``pair_style floc`` registered at start.

:class:`LiggghtsInstance` offers the part of the ``lammps`` Python module's interface that
this package uses (``command``, ``commands_list``, ``extract_global``, ``numpy.extract_atom``,
``create_atoms``, ``extract_fix``, ``set_fix_external_callback``, ``has_style``, ``close``),
so the scene builders of :mod:`coupler.particles.floc_system` serve both engines. Where the
two engines spell a command differently, :mod:`coupler.particles.engines` gives each
engine's spelling.

LIGGGHTS is linked against OpenMPI, the ``lammps`` wheel against MPICH. Both live in one
process: ``floc_liggghts.so`` (and through it LIGGGHTS and OpenMPI) is loaded with
``RTLD_LOCAL | RTLD_DEEPBIND``, and each instance runs on one rank of its own
(``lammps_open_no_mpi``).
LIGGGHTS 3.8 has no exceptions: an input error ends the process with LIGGGHTS' message on
its screen output (``quiet=False`` shows it).
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import sys

import numpy as np

import floc_plugin

ENGINE = "liggghts"

# per-atom arrays of LIGGGHTS' Atom::extract: (C type, columns; 0 for a vector)
_ATOM_ARRAYS = {
    "id": (ctypes.c_int, 0), "type": (ctypes.c_int, 0), "mask": (ctypes.c_int, 0),
    "radius": (ctypes.c_double, 0), "rmass": (ctypes.c_double, 0),
    "density": (ctypes.c_double, 0),
    "x": (ctypes.c_double, 3), "v": (ctypes.c_double, 3), "f": (ctypes.c_double, 3),
    "omega": (ctypes.c_double, 3), "torque": (ctypes.c_double, 3),
}
# globals of lammps_extract_global and their C types (bigint is 64 bit)
_GLOBALS = {"dt": ctypes.c_double, "atime": ctypes.c_double, "natoms": ctypes.c_int64,
            "nlocal": ctypes.c_int, "nghost": ctypes.c_int, "ntimestep": ctypes.c_int64,
            "boxxlo": ctypes.c_double, "boxxhi": ctypes.c_double,
            "boxylo": ctypes.c_double, "boxyhi": ctypes.c_double,
            "boxzlo": ctypes.c_double, "boxzhi": ctypes.c_double}

_CALLBACK = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int64, ctypes.c_int,
                             ctypes.POINTER(ctypes.c_int),
                             ctypes.POINTER(ctypes.POINTER(ctypes.c_double)),
                             ctypes.POINTER(ctypes.POINTER(ctypes.c_double)))

_library = None


@contextlib.contextmanager
def _silenced(fd: int, active: bool):
    """File descriptor ``fd`` (1 or 2) sent to /dev/null within the block, C and C++ output
    included."""
    if not active:
        yield
        return
    (sys.stdout if fd == 1 else sys.stderr).flush()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)


def available() -> str | None:
    """None when the LIGGGHTS engine can be used, else the reason it cannot."""
    path = floc_plugin.liggghts_path()
    if path is None:
        return ("pair floc was not built for LIGGGHTS: install LIGGGHTS 3.8 and its headers "
                "(Debian: apt-get install liggghts libliggghts-dev libopenmpi-dev), then "
                "reinstall this package (docs/liggghts.md)")
    try:
        _load()
    except (OSError, AttributeError) as exc:      # not loadable, or an older build
        return f"{path} does not load: {exc}"
    return None


def _load():
    global _library
    if _library is None:
        path = floc_plugin.liggghts_path()
        if path is None:
            raise RuntimeError(available())
        # OpenMPI's singleton start would fork a daemon (orted) that inherits this process's
        # open files, HDF5's locks included; a singleton without it is all one rank needs
        os.environ.setdefault("OMPI_MCA_ess_singleton_isolated", "1")
        # RTLD_DEEPBIND: LIGGGHTS' LAMMPS_NS symbols must not resolve to the lammps wheel's
        # liblammps, which is loaded into the global scope with the same names
        lib = ctypes.CDLL(path, mode=os.RTLD_LOCAL | os.RTLD_DEEPBIND)
        lib.lammps_open_no_mpi.argtypes = [ctypes.c_int, ctypes.POINTER(ctypes.c_char_p),
                                           ctypes.POINTER(ctypes.c_void_p)]
        lib.lammps_close.argtypes = [ctypes.c_void_p]
        lib.lammps_command.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
        lib.lammps_command.restype = ctypes.c_char_p
        lib.lammps_extract_global.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
        lib.lammps_extract_global.restype = ctypes.c_void_p
        lib.lammps_extract_atom.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
        lib.lammps_extract_atom.restype = ctypes.c_void_p
        lib.lammps_extract_fix.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int,
                                           ctypes.c_int, ctypes.c_int, ctypes.c_int]
        lib.lammps_extract_fix.restype = ctypes.c_void_p
        lib.lammps_free.argtypes = [ctypes.c_void_p]
        lib.floc_liggghts_register.argtypes = [ctypes.c_void_p]
        lib.floc_liggghts_atimestep.argtypes = [ctypes.c_void_p]
        lib.floc_liggghts_atimestep.restype = ctypes.c_int64
        lib.floc_liggghts_set_timestep.argtypes = [ctypes.c_void_p, ctypes.c_double]
        lib.floc_liggghts_set_time.argtypes = [ctypes.c_void_p, ctypes.c_double]
        lib.floc_liggghts_keep_values.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
        lib.floc_liggghts_has_floc.argtypes = [ctypes.c_void_p]
        lib.floc_liggghts_set_callback.argtypes = [ctypes.c_void_p, ctypes.c_char_p,
                                                   _CALLBACK, ctypes.c_void_p]
        _library = lib
    return _library


class LiggghtsInstance:
    """One LIGGGHTS instance (one rank) with pair floc registered.

    args : extra command-line arguments (e.g. ``["-var", "x", "1"]``)
    quiet : send screen output and the log nowhere (``-screen none -log none``)
    """

    engine = ENGINE

    def __init__(self, args: list[str] | None = None, quiet: bool = True):
        lib = _load()
        words = ["liggghts"] + (["-screen", "none", "-log", "none"] if quiet else [])
        words += list(args or [])
        argv = (ctypes.c_char_p * len(words))(*[w.encode() for w in words])
        self._handle = ctypes.c_void_p()
        # every instance after the first re-registers LIGGGHTS' contact models and reports
        # each as a "style collision" on stderr (harmless: the entries are the same)
        with _silenced(2, quiet):
            lib.lammps_open_no_mpi(len(words), argv, ctypes.byref(self._handle))
        lib.floc_liggghts_register(self._handle)
        self._lib = lib
        self._quiet = quiet
        self._callbacks = {}           # fix ID -> ctypes callback, kept alive
        self._custom = {}              # per-atom double name -> (fix ID, column, columns)
        self.numpy = self              # lmp.numpy.extract_atom(...) as in the lammps module

    # ---- commands ------------------------------------------------------------------
    def command(self, cmd: str) -> None:
        """Run one input command (``read_restart`` prints the file's version on stdout,
        silenced here when quiet)."""
        with _silenced(1, self._quiet and cmd.lstrip().startswith("read_restart")):
            self._lib.lammps_command(self._handle, cmd.encode())

    def commands_list(self, cmds) -> None:
        """Run input commands in order."""
        for c in cmds:
            self.command(c)

    def add_per_atom_doubles(self, fix_id: str, names) -> None:
        """Give every atom the doubles ``names`` (LAMMPS: ``fix ID all property/atom d_a d_b
        ...``; here LIGGGHTS' ``fix ID all property/atom ID vector yes no no 0 0 ...``: kept
        in restart files, zero for new atoms, and, as in LAMMPS, values written before the
        next run stand), after which :meth:`extract_atom` knows them by name."""
        names = list(names)
        if len(names) < 2:
            raise ValueError("add_per_atom_doubles: LIGGGHTS' vector property needs >= 2 values")
        self.command(f"fix {fix_id} all property/atom {fix_id} vector yes no no "
                     + " ".join(["0"] * len(names)))
        if self._lib.floc_liggghts_keep_values(self._handle, fix_id.encode()) != 0:
            raise RuntimeError(f"fix {fix_id} was not created")
        for k, name in enumerate(names):
            self._custom[name] = (fix_id, k, len(names))

    def set_timestep(self, dt: float) -> None:
        """Change the time step between runs as LAMMPS' ``timestep`` does (LIGGGHTS 3.8's own
        command leaves fix nve/sphere at the old step when the next run has ``pre no``)."""
        self._lib.floc_liggghts_set_timestep(self._handle, float(dt))

    def set_time(self, t: float) -> None:
        """Set the simulation time (``atime``) at the present step: LIGGGHTS' restart files
        do not keep it, so a run continued from one restores it with this."""
        self._lib.floc_liggghts_set_time(self._handle, float(t))

    def has_style(self, category: str, name: str) -> bool:
        """True for ``("pair", "floc")`` once registered (the only style asked about)."""
        if (category, name) != ("pair", "floc"):
            raise ValueError(f"has_style: only ('pair', 'floc') is known here, not {category!r} {name!r}")
        return bool(self._lib.floc_liggghts_has_floc(self._handle))

    def create_atoms(self, n: int, ids, types, x) -> None:
        """n atoms of the given types at positions x (flat, 3 n values; wrapped into a
        periodic box), IDs 1..n in order (``create_atoms single``; ``ids`` must be 1..n:
        LIGGGHTS numbers them itself)."""
        if list(ids) != list(range(1, n + 1)):
            raise ValueError("create_atoms on LIGGGHTS: atom IDs must be 1..n in order")
        xyz = np.asarray(x, dtype=float).reshape(n, 3)
        for t, (a, b, c) in zip(types, xyz):
            self.command(f"create_atoms {int(t)} single {a:.17g} {b:.17g} {c:.17g} units box "
                         "remap yes")
        if self.extract_global("natoms") != n:
            raise ValueError(f"create_atoms on LIGGGHTS: {self.extract_global('natoms')} of {n} "
                             "atoms were created (positions outside a non-periodic box?)")

    # ---- data ----------------------------------------------------------------------
    def extract_global(self, name: str):
        """Value of a global (``nlocal``, ``ntimestep``, ``dt``, ``atime``, ...)."""
        if name == "atimestep":
            return int(self._lib.floc_liggghts_atimestep(self._handle))
        ctype = _GLOBALS.get(name)
        if ctype is None:
            raise KeyError(f"extract_global: unknown global {name!r} (known: {sorted(_GLOBALS)})")
        ptr = self._lib.lammps_extract_global(self._handle, name.encode())
        return ctypes.cast(ptr, ctypes.POINTER(ctype))[0]

    def extract_atom(self, name: str) -> np.ndarray:
        """Per-atom array ``name`` of the owned and ghost atoms, a view into LIGGGHTS' memory
        (valid until atoms are added, removed or migrate); also the doubles of
        :meth:`per_atom_doubles` (owned atoms only)."""
        if name in self._custom:
            fix_id, col, ncol = self._custom[name]
            nlocal = self.extract_global("nlocal")
            ptr = self._lib.lammps_extract_fix(self._handle, fix_id.encode(), 1, 2, 0, 0)
            if not ptr or nlocal == 0:
                return np.zeros(0)
            first = ctypes.cast(ptr, ctypes.POINTER(ctypes.POINTER(ctypes.c_double)))[0]
            return np.ctypeslib.as_array(first, shape=(nlocal, ncol))[:, col]
        if name not in _ATOM_ARRAYS:
            raise KeyError(f"extract_atom: unknown per-atom array {name!r} (known: {sorted(_ATOM_ARRAYS)})")
        ctype, cols = _ATOM_ARRAYS[name]
        rows = self.extract_global("nlocal") + self.extract_global("nghost")
        ptr = self._lib.lammps_extract_atom(self._handle, name.encode())
        if not ptr or rows == 0:
            return np.zeros((0, cols) if cols else 0,
                            dtype=np.int32 if ctype is ctypes.c_int else float)
        if cols:
            first = ctypes.cast(ptr, ctypes.POINTER(ctypes.POINTER(ctype)))[0]
            return np.ctypeslib.as_array(first, shape=(rows, cols))
        return np.ctypeslib.as_array(ctypes.cast(ptr, ctypes.POINTER(ctype)), shape=(rows,))

    def extract_fix(self, fix_id: str, style: int, kind: int, i: int = 0, j: int = 0) -> float:
        """A global scalar (kind 0), vector element (kind 1) or array element (kind 2) of a
        fix (style 0; the only style supported here)."""
        if style != 0:
            raise ValueError("extract_fix on LIGGGHTS: only global data (style 0) is supported")
        ptr = self._lib.lammps_extract_fix(self._handle, fix_id.encode(), style, kind, i, j)
        if not ptr:
            raise KeyError(f"fix {fix_id} has no global data of kind {kind}")
        value = ctypes.cast(ptr, ctypes.POINTER(ctypes.c_double))[0]
        self._lib.lammps_free(ptr)
        return value

    def set_fix_external_callback(self, fix_id: str, fn) -> None:
        """Make ``fn(caller, ntimestep, nlocal, tag, x, fext)`` the force callback of
        ``fix fix_id all external pf/callback N 1``, as in the lammps module: ``tag`` (nlocal,)
        and ``x``, ``fext`` (nlocal, 3) are numpy views; ``fn`` writes the force into fext."""
        def trampoline(_caller, ntimestep, nlocal, tag, x, fext):
            if nlocal:
                fn(None, int(ntimestep), int(nlocal),
                   np.ctypeslib.as_array(tag, shape=(nlocal,)),
                   np.ctypeslib.as_array(x[0], shape=(nlocal, 3)),
                   np.ctypeslib.as_array(fext[0], shape=(nlocal, 3)))
            else:
                fn(None, int(ntimestep), 0, np.zeros(0, dtype=np.int32), np.zeros((0, 3)),
                   np.zeros((0, 3)))
        cb = _CALLBACK(trampoline)
        rc = self._lib.floc_liggghts_set_callback(self._handle, fix_id.encode(), cb, None)
        if rc == -1:
            raise KeyError(f"no fix {fix_id!r} in this LIGGGHTS instance")
        if rc == -2:
            raise TypeError(f"fix {fix_id!r} is not a fix external")
        self._callbacks[fix_id] = cb

    def close(self) -> None:
        """Destroy the instance (its memory; the process's MPI stays up)."""
        if self._handle:
            self._lib.lammps_close(self._handle)
            self._handle = ctypes.c_void_p()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
