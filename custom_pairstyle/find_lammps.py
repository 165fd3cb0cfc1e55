"""Print, for CMake, where the installed LAMMPS wheel keeps what the plugin builds against.

Output: three lines -- the LAMMPS include directory, the directory holding ``mpi.h``
(shipped by the ``mpich`` wheel) and the full path of ``liblammps.so``. The wheel's own
CMake package config is incomplete, so it is not used.
"""
import importlib.metadata as md
import os
import sys

import importlib.util

spec = importlib.util.find_spec("lammps")
if spec is None or spec.origin is None:
    sys.exit("find_lammps.py: the 'lammps' wheel is not installed in the build environment")
root = os.path.dirname(spec.origin)
include = os.path.join(root, "include", "lammps")
library = os.path.join(root, "liblammps.so")
mpi_include = ""
try:
    for f in md.files("mpich") or []:
        if str(f).endswith("include/mpi.h"):
            mpi_include = os.path.dirname(str(f.locate()))
            break
except md.PackageNotFoundError:
    pass
for path, what in ((include, "LAMMPS headers"), (library, "liblammps.so"),
                   (os.path.join(mpi_include, "mpi.h"), "mpi.h from the mpich wheel")):
    if not os.path.exists(path):
        sys.exit(f"find_lammps.py: {what} not found (looked for {path})")
print(include)
print(mpi_include)
print(library)
