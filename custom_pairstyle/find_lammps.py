"""Print, for CMake, where the installed LAMMPS wheel keeps what the plugin builds against.

Output: four lines -- the LAMMPS include directory, the directory holding ``mpi.h``
(shipped by the ``mpich`` wheel), the full path of ``liblammps.so`` and the LAMMPS version
string (e.g. ``22 Jul 2025``) that the plugin loader compares with its own. The wheel's
CMake package config is incomplete and it ships no ``version.h``, so neither is used.
"""
import datetime
import importlib.metadata as md
import importlib.util
import os
import sys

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
            mpi_include = os.path.normpath(os.path.dirname(str(f.locate())))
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
# Wheel versions are YEAR.MONTH.DAY.UPDATE.x; LAMMPS spells its version "22 Jul 2025".
year, month, day = (int(v) for v in md.version("lammps").split(".")[:3])
print(datetime.date(year, month, day).strftime("%-d %b %Y"))
