"""Entry point of the ``lammps.plugins`` group and the wheel's libmpi work-around.

The PyPI ``lammps`` package imports this module while it imports itself, before it loads
``liblammps.so``. That library needs ``libmpi.so.12`` from the PyPI ``mpich`` package,
which is not on the loader path of a Python process; loading it here once with
``RTLD_GLOBAL`` lets ``from lammps import lammps`` work without ``LD_LIBRARY_PATH``.
"""

from __future__ import annotations

import ctypes
import importlib.metadata
from pathlib import Path

PLUGIN_DIR = Path(__file__).resolve().parent / "plugins"


def _preload_libmpi() -> None:
    try:
        files = importlib.metadata.files("mpich") or []
    except importlib.metadata.PackageNotFoundError:
        return  # a LAMMPS built with another MPI finds its own
    for entry in files:
        if entry.name == "libmpi.so.12":
            ctypes.CDLL(str(entry.locate()), mode=ctypes.RTLD_GLOBAL)
            return


_preload_libmpi()


def plugin_dir() -> str:
    """Folder holding ``demshellplugin.so``, for ``LAMMPS_PLUGIN_PATH``."""
    return str(PLUGIN_DIR)
