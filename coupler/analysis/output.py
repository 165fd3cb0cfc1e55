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


def write_tables(results, out_dir: str) -> list[str]:
    """frames.csv, flocs.csv, transitions.csv (and big_growth.csv when computed)."""
    written = []
    for name, table, cols in (
            ("frames.csv", results.statistics.frames, FRAME_COLUMNS),
            ("flocs.csv", results.statistics.flocs, FLOC_COLUMNS),
            ("transitions.csv", results.transitions.table, TRANSITION_COLUMNS)):
        path = os.path.join(out_dir, name)
        write_csv(path, table, cols)
        written.append(path)
    if results.big_growth is not None:
        ep = dict(results.big_growth.episodes)
        ep["reason"] = np.array([BigFlocGrowth.REASONS[r] for r in ep["reason"]], dtype=object)
        path = os.path.join(out_dir, "big_growth.csv")
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            f.write("start,end,duration,reason,censored\n")
            for row in zip(ep["start"], ep["end"], ep["duration"], ep["reason"], ep["censored"]):
                f.write("%.10g,%.10g,%.10g,%s,%d\n" % row)
        os.replace(tmp, path)
        written.append(path)
    return written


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
                g.create_dataset(col, data=np.asarray(arr), compression="gzip",
                                 compression_opts=1, shuffle=True)
        h.create_dataset("labels", data=results.statistics.labels, compression="gzip",
                         compression_opts=1, shuffle=True)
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
                g.create_dataset(k, data=v)
            g.attrs["mean_duration"] = results.big_growth.mean_duration
            g.attrs["reasons"] = ",".join(BigFlocGrowth.REASONS)
        if results.alignment is not None:
            al = results.alignment
            g = h.create_group("alignment")
            for k, v in al.samples.items():
                g.create_dataset(k, data=v)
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
