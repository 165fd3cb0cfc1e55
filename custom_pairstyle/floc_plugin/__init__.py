"""Location of the compiled LAMMPS plugin ``flocplugin.so`` (pair style ``floc``).

The LAMMPS wheel calls :func:`plugin_dir` through the ``lammps.plugins`` entry point at
``import lammps`` (and in its ``lmp`` launcher) and puts the result on
``LAMMPS_PLUGIN_PATH``; LAMMPS then loads every ``*plugin.so`` there when it starts.

Setting the environment variable ``FLOC_PLUGIN_DIR`` to a build directory (one that holds a
``flocplugin.so`` built with ``cmake -S custom_pairstyle -B DIR``) makes that build the one
LAMMPS loads instead of the installed copy: a development build, or a deliberately broken
one in ``tests/mutations.py``.

Where LIGGGHTS' development headers were installed at build time, the same directory also
holds ``floc_liggghts.so``, pair floc built for LIGGGHTS 3.8 (:func:`liggghts_path`).
"""
import os

PLUGIN_NAME = "flocplugin.so"
LIGGGHTS_NAME = "floc_liggghts.so"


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


def liggghts_path() -> str | None:
    """Full path of ``floc_liggghts.so`` (pair floc for LIGGGHTS), or None where it was not
    built (LIGGGHTS' headers absent when the package was installed)."""
    path = os.path.join(plugin_dir(), LIGGGHTS_NAME)
    return path if os.path.isfile(path) else None
