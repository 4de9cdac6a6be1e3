"""demshell: bonded-DEM thin shells for LAMMPS.

Importing the package (or ``lammps``, which loads the ``lammps.plugins`` entry point)
preloads the MPI library of the PyPI ``mpich`` package, so that ``from lammps import
lammps`` works and finds the ``dem/shell`` styles without a ``plugin load`` line.
"""

from ._plugin import PLUGIN_DIR, plugin_dir

__version__ = "0.1.0"
__all__ = ["PLUGIN_DIR", "plugin_dir", "__version__"]
