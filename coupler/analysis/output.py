"""Writing the results of :class:`~coupler.analysis.collection.FlocAnalysis`: CSV tables and
one HDF5 file with everything (written to a temporary file, fsynced, then renamed)."""
from __future__ import annotations

import os

import h5py
import numpy as np

from .alignment import PAIRS, SIZE_CLASSES
from .statistics import FLOC_COLUMNS, FRAME_COLUMNS
from .transitions import TRANSITION_COLUMNS, BigFlocGrowth

_INT_COLUMNS = {"frame", "floc", "N_p", "N", "N_f", "N_f_1", "N_f_2", "N_f_3", "N_f_gt3",
                "N_f_percolating", "N_f_start"}


def write_csv(path: str, table: dict, columns) -> None:
    """Write ``table`` (dict of equal-length arrays) as CSV with a header row; integers as
    integers, floats with 10 significant digits, NaN as ``nan``."""
    fmt = ",".join("%d" if c in _INT_COLUMNS else "%.10g" for c in columns) + "\n"
    arrays = [np.asarray(table[c]) for c in columns]
    n = arrays[0].size if arrays else 0
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(",".join(columns) + "\n")
        for start in range(0, n, 100_000):        # chunks: Python floats cost 24 bytes each
            cols = [a[start:start + 100_000].tolist() for a in arrays]
            f.writelines(fmt % row for row in zip(*cols))
    os.replace(tmp, path)


def write_tables(results, out_dir: str, flocs_csv: bool = False) -> list[str]:
    """frames.csv, transitions.csv (and big_growth.csv when computed; flocs.csv with
    ``flocs_csv``: the per-floc table is in analysis.h5 either way)."""
    written = []
    tables = [("frames.csv", results.statistics.frames, FRAME_COLUMNS),
              ("transitions.csv", results.transitions.table, TRANSITION_COLUMNS)]
    if flocs_csv:
        tables.insert(1, ("flocs.csv", results.statistics.flocs, FLOC_COLUMNS))
    stale = os.path.join(out_dir, "flocs.csv")
    if not flocs_csv and os.path.exists(stale):
        os.unlink(stale)                     # of an earlier analysis: would not match
    for name, table, cols in tables:
        path = os.path.join(out_dir, name)
        write_csv(path, table, cols)
        written.append(path)
    if results.big_growth is not None:
        ep = dict(results.big_growth.episodes)
        ep["reason"] = np.array([BigFlocGrowth.REASONS[r] for r in ep["reason"]], dtype=object)
        path = os.path.join(out_dir, "big_growth.csv")
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            f.write("start,end,duration,reason,censored,growth,growth_censored\n")
            for row in zip(ep["start"], ep["end"], ep["duration"], ep["reason"], ep["censored"],
                           ep["growth"], ep["growth_censored"]):
                f.write("%.10g,%.10g,%.10g,%s,%d,%.10g,%d\n" % row)
        os.replace(tmp, path)
        written.append(path)
    return written


def _compressed(group, name: str, data) -> None:
    """A dataset that grows with the frames, compressed (gzip level 1 after byte shuffling:
    the alignment samples of a Flo3 run to t = 5000 take 181 MB instead of 545 MB, for
    8 s more)."""
    group.create_dataset(name, data=data, compression="gzip", compression_opts=1,
                         shuffle=True)


def write_hdf5(results, path: str, attrs: dict) -> str:
    """Everything in one HDF5 file: groups ``frames``, ``flocs``, ``transitions``,
    ``big_growth``, ``stage``, ``fit``, ``size_distribution``, ``alignment`` and the dataset
    ``labels`` (n_frames, N); run parameters as root attributes."""
    tmp = path + ".tmp"
    with h5py.File(tmp, "w") as h:
        for k, v in attrs.items():
            h.attrs[k] = v if v is not None else "none"
        for name, table in (("frames", results.statistics.frames),
                            ("flocs", results.statistics.flocs),
                            ("transitions", results.transitions.table)):
            g = h.create_group(name)
            for col, arr in table.items():
                _compressed(g, col, np.asarray(arr))
        _compressed(h, "labels", results.statistics.labels)
        for name in ("stage", "fit"):
            g = h.create_group(name)
            for k, v in results[name].items():
                g.attrs[k] = v
        for k, v in results.growth_rate.items():
            h["fit"].create_dataset(k, data=v)
        g = h.create_group("size_distribution")
        for k, v in results.size_distribution.items():
            g.create_dataset(k, data=v)
        if results.big_growth is not None:
            g = h.create_group("big_growth")
            for k, v in results.big_growth.episodes.items():
                _compressed(g, k, v)
            g.attrs["mean_duration"] = results.big_growth.mean_duration
            g.attrs["mean_growth"] = results.big_growth.mean_growth
            g.attrs["reasons"] = ",".join(BigFlocGrowth.REASONS)
        if results.alignment is not None:
            al = results.alignment
            g = h.create_group("alignment")
            for k, v in al.samples.items():
                _compressed(g, k, v)
            g.create_dataset("pdf", data=al.pdf)
            g.create_dataset("bin_edges", data=al.bin_edges)
            g.create_dataset("counts", data=al.counts)
            g.attrs["pairs"] = ",".join(PAIRS)
            g.attrs["size_classes"] = ",".join(SIZE_CLASSES)
            g.attrs["skipped"] = al.skipped
        h.flush()
        os.fsync(h.id.get_vfd_handle())
    os.replace(tmp, path)
    return path


def particle_floc_columns(results, frame: int):
    """Per particle of analysed frame ``frame`` (atoms by id): its floc label, the N_p and
    D_f of that floc (simulation units)."""
    labels = results.statistics.labels[frame]
    fl = results.statistics.flocs
    sel = fl["frame"] == frame
    n_p = np.zeros(labels.max(initial=-1) + 1, dtype=np.int64)
    d_f = np.zeros(n_p.size)
    n_p[fl["floc"][sel]] = fl["N_p"][sel]
    d_f[fl["floc"][sel]] = fl["D_f"][sel]
    return labels, n_p[labels], d_f[labels]


def write_particles(universe, results, out_dir: str, fmt: str, stride: int = 1) -> list[str]:
    """Every analysed frame's particles with their floc: ``fmt = "dump"`` writes
    ``particles.lammpstrj`` (LAMMPS dump custom: id type radius x y z floc floc_N_p
    floc_D_f, with ITEM: TIME; OVITO colours by any column), ``"xdmf"`` writes
    ``particles.h5`` + ``particles.xmf`` (a temporal collection of Polyvertex grids with the
    same attributes, for ParaView). Returns the paths written."""
    traj = universe.trajectory
    frames = range(0, traj.n_frames, stride)
    if fmt == "dump":
        path = os.path.join(out_dir, "particles.lammpstrj")
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            for k, i in enumerate(frames):
                ts = traj[i]
                labels, n_p, d_f = particle_floc_columns(results, k)
                x = ts.data["positions"]
                n, box = x.shape[0], ts.dimensions[:3]
                f.write(f"ITEM: TIME\n{ts.time!r}\nITEM: TIMESTEP\n{int(ts.data['step'])}\n"
                        f"ITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS pp pp pp\n"
                        + "".join(f"0 {float(b)!r}\n" for b in box)
                        + "ITEM: ATOMS id type radius x y z floc floc_N_p floc_D_f\n")
                ids = ts.data.get("id", np.arange(1, n + 1))
                types = ts.data.get("type", np.ones(n))
                table = np.column_stack([ids, types, ts.data["radius"], x, labels, n_p, d_f])
                np.savetxt(f, table, fmt="%d %d %.10g %.10g %.10g %.10g %d %d %.10g")
        os.replace(tmp, path)
        return [path]
    if fmt != "xdmf":
        raise ValueError(f"particle output format {fmt!r}: 'dump' or 'xdmf'")
    h5path = os.path.join(out_dir, "particles.h5")
    grids = []
    with h5py.File(h5path + ".tmp", "w") as h:
        for k, i in enumerate(frames):
            ts = traj[i]
            labels, n_p, d_f = particle_floc_columns(results, k)
            g = h.create_group(f"frame_{k:06d}")
            g.create_dataset("positions", data=ts.data["positions"])
            for name, arr in (("radius", ts.data["radius"]), ("floc", labels.astype(np.int64)),
                              ("floc_N_p", n_p), ("floc_D_f", d_f)):
                g.create_dataset(name, data=arr)
            n = labels.size
            attrs = "".join(
                f'      <Attribute Name="{name}" AttributeType="Scalar" Center="Node">\n'
                f'        <DataItem Dimensions="{n}" NumberType="{kind}" Precision="8" '
                f'Format="HDF">particles.h5:/frame_{k:06d}/{name}</DataItem>\n'
                f'      </Attribute>\n'
                for name, kind in (("radius", "Float"), ("floc", "Int"), ("floc_N_p", "Int"),
                                   ("floc_D_f", "Float")))
            grids.append(
                f'    <Grid Name="particles" GridType="Uniform">\n'
                f'      <Time Value="{ts.time!r}"/>\n'
                f'      <Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>\n'
                f'      <Geometry GeometryType="XYZ">\n'
                f'        <DataItem Dimensions="{n} 3" NumberType="Float" Precision="8" '
                f'Format="HDF">particles.h5:/frame_{k:06d}/positions</DataItem>\n'
                f'      </Geometry>\n{attrs}    </Grid>\n')
    os.replace(h5path + ".tmp", h5path)
    xmf = os.path.join(out_dir, "particles.xmf")
    with open(xmf, "w") as f:
        f.write('<?xml version="1.0" ?>\n<Xdmf Version="3.0">\n  <Domain>\n'
                '    <Grid Name="particles" GridType="Collection" CollectionType="Temporal">\n'
                + "".join(grids) + "    </Grid>\n  </Domain>\n</Xdmf>\n")
    return [h5path, xmf]
