"""Atomic file writes: a reader sees the old file or the complete new one, never a part.

The text is written to a temporary file in the same directory, flushed to disk and renamed
over the target (``os.replace`` is atomic on POSIX file systems). Used for run state,
checkpoint pointers and data files; HDF5 files use the same pattern in
:func:`coupler.fluid.io.save_checkpoint`.
"""
from __future__ import annotations

import os
import tempfile


def write_text_atomic(path: str, text: str) -> None:
    """Replace ``path`` by a file holding ``text``, atomically and durably."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp_" + os.path.basename(path) + ".", dir=directory)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
