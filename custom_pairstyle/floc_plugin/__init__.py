"""Location of the compiled LAMMPS plugin ``flocplugin.so`` (pair style ``floc``).

The LAMMPS wheel calls :func:`plugin_dir` through the ``lammps.plugins`` entry point at
``import lammps`` (and in its ``lmp`` launcher) and puts the result on
``LAMMPS_PLUGIN_PATH``; LAMMPS then loads every ``*plugin.so`` there when it starts.

Setting the environment variable ``FLOC_PLUGIN_DIR`` to a build directory (one that holds a
``flocplugin.so`` built with ``cmake -S custom_pairstyle -B DIR``) makes that build the one
LAMMPS loads instead of the installed copy: a development build, or a deliberately broken
one in ``tests/mutations.py``.
"""
import os

PLUGIN_NAME = "flocplugin.so"


def plugin_dir() -> str:
    """Directory that holds ``flocplugin.so`` (``$FLOC_PLUGIN_DIR`` when set)."""
    override = os.environ.get("FLOC_PLUGIN_DIR")
    if override:
        if not os.path.isfile(os.path.join(override, PLUGIN_NAME)):
            raise FileNotFoundError(f"FLOC_PLUGIN_DIR={override} holds no {PLUGIN_NAME}")
        return os.path.abspath(override)
    return os.path.dirname(os.path.abspath(__file__))


def plugin_path() -> str:
    """Full path of ``flocplugin.so``, for a manual ``plugin load`` command."""
    return os.path.join(plugin_dir(), PLUGIN_NAME)
