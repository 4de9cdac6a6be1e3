"""demshell: bonded-DEM thin shells for LAMMPS.

The user API, re-exported here:

* generators: :class:`ShellModel`, :class:`Material` (and the two aluminium alloys of the
  paper), :func:`plate`, :func:`cylinder`, :func:`square_tube`, :func:`aircraft`;
  :func:`write_data` and :func:`write_deck` turn a model into a LAMMPS data file and deck;
* meshes: :func:`read_mesh` (``demshell.mesh.read``: Gmsh, Abaqus, Nastran, VTK, ... through
  meshio) and :func:`mesh_from_quads` make a :class:`ShellModel` of a quadrilateral mesh;
* scene files: :func:`load_scene`, :func:`write_scene_case`, :func:`run_scene` (a TOML
  description of a crash case to a runnable deck, a run and its report);
* output: :func:`write_vtk_series` (ParaView), :func:`read_dump`, :func:`universe`
  (MDAnalysis, with demshell data files and the box origin of dumps handled);
* scenes: :class:`CylinderImpact`, :class:`AircraftCrash` and the functions that write
  their case folders;
* runner: :func:`run_lammps` (``lmp`` or ``mpirun -np N lmp``), :func:`parse_thermo`,
  :class:`LammpsError`;
* :mod:`demshell.theory`: the closed-form references the verification uses.

The reports (:mod:`demshell.impact`, :mod:`demshell.impact_study`, :mod:`demshell.impact_aircraft`,
:mod:`demshell.impact_square`: impact benchmarks; :mod:`demshell.cost`: cost per
bond-step; :mod:`demshell.cost_accuracy`: error against cost; :mod:`demshell.verify`:
verification cases) import matplotlib and are imported on their own.

Importing the package (or ``lammps``, which loads the ``lammps.plugins`` entry point)
preloads the MPI library of the PyPI ``mpich`` package, so that ``from lammps import
lammps`` works and finds the ``dem/shell`` styles without a ``plugin load`` line.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from ._plugin import PLUGIN_DIR, plugin_dir

# name -> submodule (or "submodule:attribute"); imported on first use, so that LAMMPS' start-up (which imports
# demshell._plugin through the entry point) does not import numpy and the generators
_EXPORTS = {
    "theory": None,
    "AircraftModel": "aircraft", "aircraft": "aircraft",
    "ALUMINIUM_A2024_T4": "generate", "ALUMINIUM_A6063_T6": "generate", "BondType": "generate",
    "Material": "generate", "ShellModel": "generate", "cylinder": "generate",
    "plate": "generate", "square_tube": "generate", "write_data": "generate", "write_deck": "generate",
    "MeshError": "mesh", "read_mesh": "mesh:read", "mesh_from_quads": "mesh:from_quads",
    "Scene": "scenefile", "SceneError": "scenefile", "load_scene": "scenefile",
    "run_scene": "scene_case", "write_scene_case": "scene_case",
    "read_dump": "vtk", "write_vtk_series": "vtk",
    "universe": "trajectory",
    "LammpsError": "runner", "parse_thermo": "runner", "run_lammps": "runner",
    "AircraftCrash": "scenes", "CylinderImpact": "scenes", "write_aircraft_case": "scenes",
    "write_cylinder_case": "scenes",
}

if TYPE_CHECKING:
    from . import theory
    from .aircraft import AircraftModel, aircraft
    from .generate import (ALUMINIUM_A2024_T4, ALUMINIUM_A6063_T6, BondType, Material,
                           ShellModel, cylinder, plate, square_tube, write_data, write_deck)
    from .mesh import MeshError
    from .mesh import from_quads as mesh_from_quads
    from .mesh import read as read_mesh
    from .scene_case import run_scene, write_scene_case
    from .scenefile import Scene, SceneError, load_scene
    from .trajectory import universe
    from .vtk import read_dump, write_vtk_series
    from .runner import LammpsError, parse_thermo, run_lammps
    from .scenes import AircraftCrash, CylinderImpact, write_aircraft_case, write_cylinder_case

__version__ = "0.1.0"
__all__ = sorted(["PLUGIN_DIR", "plugin_dir", "__version__", *_EXPORTS])


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'demshell' has no attribute {name!r}")
    where = _EXPORTS[name]
    module_name, _, attribute = (where or name).partition(":")     # "module:attribute" renames
    module = importlib.import_module(f".{module_name}", __name__)
    value = module if where is None else getattr(module, attribute or name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
