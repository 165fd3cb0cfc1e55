"""Atomic file writes: a reader sees the old file or the complete new one, never a part.

The content is written to a temporary file in the same directory, flushed to disk and
renamed over the target (``os.replace`` is atomic on POSIX file systems). Used for fluid
checkpoints and snapshots (HDF5), run state, checkpoint pointers and data files.
"""
from __future__ import annotations

import os
import tempfile


def replace_atomically(path: str, write) -> None:
    """Create ``path`` through ``write(tmp_path)``, which writes the whole file at
    ``tmp_path``; then fsync it and rename it over ``path``. The directory is created if
    needed; on any error the temporary file is removed and ``path`` is left as it was."""
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix="." + os.path.basename(path) + ".",
                               suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())     # mkstemp's 0600 -> what open() would give
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: str, text: str) -> None:
    """Replace ``path`` by a file holding ``text``, atomically and durably."""
    def write(tmp):
        with open(tmp, "w") as fh:
            fh.write(text)
    replace_atomically(path, write)
