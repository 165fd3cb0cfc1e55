"""Location of the compiled LAMMPS plugin ``flocplugin.so`` (pair style ``floc``).

The LAMMPS wheel calls :func:`plugin_dir` through the ``lammps.plugins`` entry point at
``import lammps`` (and in its ``lmp`` launcher) and puts the result on
``LAMMPS_PLUGIN_PATH``; LAMMPS then loads every ``*plugin.so`` there when it starts.
"""
import os

PLUGIN_NAME = "flocplugin.so"


def plugin_dir() -> str:
    """Directory that holds ``flocplugin.so``."""
    return os.path.dirname(os.path.abspath(__file__))


def plugin_path() -> str:
    """Full path of ``flocplugin.so``, for a manual ``plugin load`` command."""
    return os.path.join(plugin_dir(), PLUGIN_NAME)
