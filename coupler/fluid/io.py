"""Fluid I/O with h5py: checkpoints, statistics time series, velocity snapshots with an
XDMF sidecar.

* Checkpoint (``*.h5``): the global spectral state ``u_hat`` (3, N, N, N/2+1) complex128
  (Fourier coefficients, :mod:`coupler.fluid.wavenumbers`), the OU forcing amplitudes
  ``forcing_b`` (M, 3), and attributes time, step, dt, the RNG state (JSON) and the
  parameters. Written atomically by rank 0 (temporary file, fsync, ``os.replace``), so
  a killed run leaves the previous checkpoint intact. Loadable on any rank count.
* Statistics (``stats.h5``): one resizable 1-D dataset per quantity of
  :data:`coupler.fluid.diagnostics.STAT_KEYS` in group ``series``.
* Snapshot (``snapshot_NNNN.h5`` + ``.xmf``): point data ``velocity`` (N, N, N, 3) and
  ``vorticity_magnitude`` (N, N, N) at the grid nodes, indexed ``[k, j, i]`` (z slowest,
  x fastest) for node (i, j, k) at (i h, j h, k h): the layout of XDMF's 3DCoRectMesh
  (origin 0, spacing h), which ParaView opens as image data (the periodic wrap not
  repeated); ``snapshots.xmf`` is the temporal collection of all of them.
"""
from __future__ import annotations

import json
import os

import h5py
import numpy as np

from ..atomic_files import replace_atomically

CHECKPOINT_FORMAT = 1


class CheckpointError(RuntimeError):
    """A checkpoint that cannot be read or does not belong to this run."""


def _atomic_h5(path: str, fill) -> None:
    """Write an HDF5 file atomically: ``fill(h5file)`` a temporary file, fsync, rename."""
    def write(tmp):
        with h5py.File(tmp, "w") as f:
            fill(f)
    replace_atomically(path, write)


def gather_spectral(solver, uh: np.ndarray | None = None) -> np.ndarray | None:
    """A spectral field (default the state ``u_hat``) gathered to (3, N, N, N/2+1) on
    rank 0 (None elsewhere)."""
    comm = solver.comm
    uh = solver.u_hat if uh is None else np.ascontiguousarray(uh)
    if comm.size == 1:
        return uh.copy()
    recv = np.empty((comm.size,) + uh.shape, uh.dtype) if comm.rank == 0 else None
    comm.Gather(uh, recv, root=0)
    if comm.rank:
        return None
    return recv.transpose(1, 2, 0, 3, 4).reshape(3, solver.n, solver.n, -1)


def gather_physical(solver, field: np.ndarray) -> np.ndarray | None:
    """A physical-space field (c, nx_local, N, N) gathered to (c, N, N, N) on rank 0."""
    comm = solver.comm
    field = np.ascontiguousarray(field)
    if comm.size == 1:
        return field.copy()
    recv = np.empty((comm.size,) + field.shape, field.dtype) if comm.rank == 0 else None
    comm.Gather(field, recv, root=0)
    if comm.rank:
        return None
    return recv.transpose(1, 0, 2, 3, 4).reshape(field.shape[0], solver.n, solver.n,
                                                  solver.n)


_PARAMS = ("n", "re", "d_s", "t_l", "k_f", "seed")


def regrid_spectral(src: np.ndarray, n: int) -> np.ndarray:
    """Global spectral state (3, M, M, M/2+1) of an M^3 grid on an N^3 grid: Fourier
    coefficients do not depend on the grid, so the modes both grids' 2/3 rules retain
    (|n_i| < min(M, N)/3) are copied and the rest are zero (exact band-limited
    interpolation or truncation)."""
    from .wavenumbers import integer_wavenumbers
    m = src.shape[1]
    lim = (min(m, n) - 1) // 3
    ns = integer_wavenumbers(m)
    keep = np.nonzero(np.abs(ns) <= lim)[0]
    dest = np.array([int(v) % n for v in ns[keep]])
    out = np.zeros((3, n, n, n // 2 + 1), dtype=src.dtype)
    z = np.arange(lim + 1)
    out[np.ix_(range(3), dest, dest, z)] = src[np.ix_(range(3), keep, keep, z)]
    return out


def save_checkpoint(solver, path: str, extra: dict | None = None) -> None:
    """Write the fluid state, time, step, forcing amplitudes and RNG state to ``path``
    atomically (collective: call on every rank). ``extra``: {name: (local spectral
    array, JSON-able dict)} of other time-integrated state to resume with (group
    ``extra``; e.g. :class:`coupler.fluid.window_mean.WindowMean`)."""
    uh = gather_spectral(solver)
    extras = {name: (gather_spectral(solver, arr), attrs)
              for name, (arr, attrs) in (extra or {}).items()}
    if solver.comm.rank == 0:
        def fill(f):
            f.create_dataset("u_hat", data=uh)
            for name, (arr, attrs) in extras.items():
                d = f.create_dataset(f"extra/{name}", data=arr)
                d.attrs["json"] = json.dumps(attrs)
            f.create_dataset("forcing_b", data=solver.forcing.b)
            f.attrs["format"] = CHECKPOINT_FORMAT
            f.attrs["time"] = solver.time
            f.attrs["step"] = solver.step_count
            f.attrs["dt"] = solver.dt
            f.attrs["cfl"] = solver.cfl
            f.attrs["rng_state"] = solver.forcing.rng_state_json()
            for name in _PARAMS:
                f.attrs[name] = getattr(solver, name)
        _atomic_h5(path, fill)
    solver.comm.Barrier()


def _scatter_spectral(solver, uh: np.ndarray | None, out: np.ndarray) -> None:
    """Inverse of :func:`gather_spectral`: rank 0's global ``uh`` into the local ``out``."""
    comm = solver.comm
    if comm.size == 1:
        np.copyto(out, uh)
        return
    send = None
    if comm.rank == 0:
        send = np.ascontiguousarray(
            uh.reshape(3, solver.n, comm.size, -1, uh.shape[-1]).transpose(2, 0, 1, 3, 4))
    comm.Scatter(send, out, root=0)


def load_checkpoint(solver, path: str, regrid: bool = False) -> dict:
    """Restore a state written by :func:`save_checkpoint` (any rank count). With
    ``regrid`` a checkpoint of another grid is accepted and mapped with
    :func:`regrid_spectral` (e.g. spin up at 64^3, continue at 128^3). Raises
    :class:`CheckpointError` naming the problem (missing, truncated, other run).
    Returns the ``extra`` entries as {name: (local array, dict)} (none when regridding:
    they belong to the run that wrote the checkpoint)."""
    comm = solver.comm
    err, payload, extras = None, None, {}
    if comm.rank == 0:
        try:
            with h5py.File(path, "r") as f:
                if f.attrs.get("format") != CHECKPOINT_FORMAT:
                    raise CheckpointError(f"{path}: not a fluid checkpoint (format)")
                for name in _PARAMS:
                    if name == "n" and regrid:
                        continue
                    if not np.isclose(f.attrs[name], getattr(solver, name), rtol=1e-12):
                        raise CheckpointError(
                            f"{path}: checkpoint has {name} = {f.attrs[name]}, this run "
                            f"{getattr(solver, name)}")
                uh = f["u_hat"][...]
                if uh.shape[1] != solver.n:
                    uh = regrid_spectral(uh, solver.n)
                payload = {key: f.attrs[key] for key in ("time", "step", "dt", "cfl",
                                                         "rng_state")}
                payload["b"] = f["forcing_b"][...]
                if not regrid and "extra" in f:
                    extras = {name: (d[...], json.loads(d.attrs["json"]))
                              for name, d in f["extra"].items()}
        except CheckpointError as exc:
            err = str(exc)
        except (OSError, KeyError) as exc:
            err = f"{path}: unreadable or truncated checkpoint ({exc})"
    err = comm.bcast(err, root=0)
    if err:
        raise CheckpointError(err)
    payload = comm.bcast(payload, root=0)
    _scatter_spectral(solver, uh if comm.rank == 0 else None, solver.u_hat)
    meta = comm.bcast({name: attrs for name, (_, attrs) in extras.items()}, root=0)
    local = {}
    for name in sorted(meta):
        arr = np.empty_like(solver.u_hat)
        _scatter_spectral(solver, extras[name][0] if comm.rank == 0 else None, arr)
        local[name] = (arr, meta[name])
    solver.time = float(payload["time"])
    solver.step_count = int(payload["step"])
    solver.dt = float(payload["dt"])
    solver.cfl = float(payload["cfl"])
    solver.forcing.b[...] = payload["b"]
    solver.forcing.set_rng_state_json(str(payload["rng_state"]))
    solver._f_local = solver.forcing.local_values()
    solver.mark_state_changed()
    return local


class StatsWriter:
    """Statistics file (rank 0 writes; on other ranks every method is a no-op).

    Group ``series``: one 1-D dataset per key. Group ``spectra``: ``t`` and one 2-D
    dataset (sample, bin) per spectrum. ``resume_time``: keep the file and drop samples
    after this time (a run resumed from a checkpoint continues without duplicates).
    """

    def __init__(self, path: str, keys, comm, resume_time: float | None = None):
        self.keys, self.rank, self.path = tuple(keys), comm.rank, path
        if self.rank:
            return
        self.file = h5py.File(path, "a" if resume_time is not None else "w")
        g = self.file.require_group("series")
        for key in self.keys:
            if key not in g:
                g.create_dataset(key, shape=(0,), maxshape=(None,), dtype="f8",
                                 chunks=(1024,))
        if resume_time is not None:
            for grp in (self.file["series"], self.file.get("spectra")):
                if grp is None or "t" not in grp:
                    continue
                keep = int(np.searchsorted(grp["t"][...], resume_time, side="right"))
                for d in grp.values():
                    d.resize((keep,) + d.shape[1:])

    def append(self, row: dict) -> None:
        """Add one sample (dict with every key)."""
        if self.rank:
            return
        g = self.file["series"]
        for key in self.keys:
            d = g[key]
            d.resize((d.shape[0] + 1,))
            d[-1] = row[key]
        self.file.flush()

    def append_spectra(self, t: float, spec: dict) -> None:
        """Add the spectra of :func:`coupler.fluid.diagnostics.spectra` at time ``t``."""
        if self.rank:
            return
        g = self.file.require_group("spectra")
        for key in ("k", "k_shell"):
            if key not in g.attrs:
                g.attrs[key] = spec[key]
        for key, val in [("t", np.array(t))] + [(k, spec[k]) for k in
                                               ("E11", "E22", "E33", "E")]:
            if key not in g:
                g.create_dataset(key, shape=(0,) + val.shape, maxshape=(None,) + val.shape,
                                 dtype="f8")
            d = g[key]
            d.resize((d.shape[0] + 1,) + d.shape[1:])
            d[-1] = val
        self.file.flush()

    def set_attrs(self, **attrs) -> None:
        """Attributes of the file's root (rank 0; e.g. the time origin of a coupled run)."""
        if self.rank:
            return
        self.file.attrs.update(attrs)
        self.file.flush()

    def read(self) -> dict:
        """All samples of ``series`` as arrays (rank 0)."""
        return {key: self.file["series"][key][...] for key in self.keys}

    def read_spectra(self) -> dict:
        """All spectra samples: ``t`` (m,), ``E11`` ... (m, bins), ``k``, ``k_shell``."""
        g = self.file.get("spectra")
        if g is None:
            return {}
        out = {key: g[key][...] for key in g}
        out.update({key: g.attrs[key] for key in ("k", "k_shell")})
        return out

    def close(self) -> None:
        """Close the file (rank 0)."""
        if not self.rank:
            self.file.close()


_GRID_XML = """    <Grid Name="fluid" GridType="Uniform">{time}
      <Topology TopologyType="3DCoRectMesh" Dimensions="{n} {n} {n}"/>
      <Geometry GeometryType="ORIGIN_DXDYDZ">
        <DataItem Dimensions="3" NumberType="Float" Precision="8" Format="XML">0 0 0</DataItem>
        <DataItem Dimensions="3" NumberType="Float" Precision="8" Format="XML">{h!r} {h!r} {h!r}</DataItem>
      </Geometry>
      <Attribute Name="velocity" AttributeType="Vector" Center="Node">
        <DataItem Dimensions="{n} {n} {n} 3" NumberType="Float" Precision="8" Format="HDF">{data}:/velocity</DataItem>
      </Attribute>
      <Attribute Name="vorticity_magnitude" AttributeType="Scalar" Center="Node">
        <DataItem Dimensions="{n} {n} {n}" NumberType="Float" Precision="8" Format="HDF">{data}:/vorticity_magnitude</DataItem>
      </Attribute>
    </Grid>
"""


def _xdmf(grids: str) -> str:
    return ('<?xml version="1.0" ?>\n<Xdmf Version="3.0">\n  <Domain>\n' + grids
            + "  </Domain>\n</Xdmf>\n")


def write_snapshot(solver, directory: str, index: int, time_origin: float = 0.0) -> str | None:
    """Write the velocity and vorticity modulus at ``solver.time`` as
    ``snapshot_{index:04d}.h5`` with its XDMF sidecar ``.xmf`` (collective), and
    rewrite ``snapshots.xmf``, the temporal collection of all snapshots of the
    directory (open that one in ParaView for an animation). The h5 holds the fluid clock
    (attribute ``time``) and ``time - time_origin`` (attribute ``run_time``, the time the
    XDMF series shows: a coupled run passes its insertion time, so that snapshots and
    particle dumps share one clock). Returns the .xmf path on rank 0."""
    n = solver.n
    u = gather_physical(solver, solver.velocity())
    w = solver.vorticity()
    np.square(w, out=w)
    wmag = gather_physical(solver, np.sqrt(w.sum(axis=0))[None])
    if solver.comm.rank:
        return None
    stem = f"snapshot_{index:04d}"

    def fill(f):          # indexed [k, j, i] (z slowest, x fastest), as XDMF/VTK expect
        f.create_dataset("velocity", data=np.ascontiguousarray(u.transpose(3, 2, 1, 0)))
        f.create_dataset("vorticity_magnitude",
                         data=np.ascontiguousarray(wmag[0].transpose(2, 1, 0)))
        f.attrs["time"] = solver.time
        f.attrs["run_time"] = solver.time - time_origin
        f.attrs["step"] = solver.step_count
    _atomic_h5(os.path.join(directory, stem + ".h5"), fill)
    fmt = dict(n=n, h=1.0 / n)
    xmf = os.path.join(directory, stem + ".xmf")
    with open(xmf, "w") as fh:  # a single grid without <Time>
        fh.write(_xdmf(_GRID_XML.format(time="", data=stem + ".h5", **fmt)))
    grids = []
    for name in sorted(os.listdir(directory)):
        if name.startswith("snapshot_") and name.endswith(".h5"):
            with h5py.File(os.path.join(directory, name), "r") as f:
                t = float(f.attrs.get("run_time", f.attrs["time"]))
            grids.append(_GRID_XML.format(time=f'\n      <Time Value="{t!r}"/>',
                                          data=name, **fmt))
    body = ('    <Grid Name="snapshots" GridType="Collection" CollectionType="Temporal">\n'
            + "".join(grids) + "    </Grid>\n")
    with open(os.path.join(directory, "snapshots.xmf"), "w") as fh:
        fh.write(_xdmf(body))
    return xmf
