"""pytest root configuration.

Living at the repository root, this file puts the checkout first on ``sys.path``, so the
tests exercise the source tree of :mod:`coupler` (the compiled plugin is always the
installed one, found through the ``lammps.plugins`` entry point).
"""
import os
import shutil
import sys

import pytest

REPO = os.path.dirname(os.path.abspath(__file__))


@pytest.fixture(scope="session")
def mpirun() -> str:
    """Path of the ``mpirun`` shipped by the mpich wheel next to this Python."""
    exe = os.path.join(os.path.dirname(sys.executable), "mpirun")
    if not os.path.exists(exe):
        exe = shutil.which("mpirun") or ""
    if not exe:
        pytest.fail("mpirun not found: install the project with `pip install .` (mpich wheel)")
    return exe


@pytest.fixture(scope="session")
def child_env() -> dict:
    """Environment for child processes (mpirun, python -m coupler) that import the checkout."""
    env = dict(os.environ)
    env["PYTHONPATH"] = REPO + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("OMP_NUM_THREADS", "1")
    return env
