"""demshell runs in MDAnalysis: data files with their ``Normals`` section, dumps with the
box origin restored.

MDAnalysis 2.11 cannot read a demshell data file as it is: its LAMMPS DATA parser knows
a fixed list of section names and puts the lines of any other section -- the
``Normals`` that ``fix property/atom`` reads -- into the section before it, the Bonds,
where they fail (``IndexError`` in ``_parse_bond_section``). LAMMPS itself cannot take
the section elsewhere (before the Atoms it stops with "Unknown identifier in data
file: Normals"). Importing this module registers a topology format ``DEMSHELL``, the
DATA parser with the fix sections left out, and :func:`universe` uses it.

MDAnalysis's dump reader also moves every frame by its box's lower corner (positions
become x - xlo): with ``boundary s s s`` the box shrink-wraps the shell and its lower
corner moves as the shell deforms, so raw MDAnalysis positions of different frames are
in different frames of reference. :func:`universe` adds a transformation that puts
each frame's lower corner back (read from the dump's own box lines), so positions are
LAMMPS's. MDAnalysis reads dump coordinates in single precision (float32): about 7
significant digits.

Example::

    from demshell.trajectory import universe
    u = universe("case/plate_punch.data", sorted(Path("case").glob("shape.*.dump"), key=...))
    for ts in u.trajectory:
        print(ts.data["step"], u.atoms.positions.max(axis=0))
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from MDAnalysis.topology.LAMMPSParser import DATAParser

__all__ = ["ATOM_STYLE", "DemShellDataParser", "OriginShift", "universe"]

#: the Atoms columns of a demshell data file (atom_style bpm/sphere), for MDAnalysis
ATOM_STYLE = "id type resid diameter density x y z"


class DemShellDataParser(DATAParser):
    """MDAnalysis's LAMMPS DATA parser without the sections it does not know (the
    ``Normals`` of a demshell data file); topology format ``DEMSHELL``."""

    format = "DEMSHELL"

    def grab_datafile(self):
        header, sections = super().grab_datafile()
        for name, lines in sections.items():
            for k, line in enumerate(lines):
                if line.split()[0] == "Normals":
                    sections[name] = lines[:k]
                    break
        return header, sections

    def parse(self, **kwargs):
        kwargs.setdefault("atom_style", ATOM_STYLE)
        return super().parse(**kwargs)


class OriginShift:
    """MDAnalysis transformation: add back the box's lower corner that the LAMMPS dump
    reader subtracts, frame by frame (keyed by the frame's step)."""

    def __init__(self, origins: dict[int, np.ndarray]) -> None:
        self.origins = origins

    def __call__(self, ts):
        step = int(ts.data["step"])
        if step not in self.origins:
            raise KeyError(f"no box origin known for step {step}")
        ts.positions += self.origins[step].astype(ts.positions.dtype)
        return ts


def _origins(dumps: Sequence[Path]) -> dict[int, np.ndarray]:
    origins = {}
    for path in dumps:
        lines = Path(path).read_text().splitlines()
        k = 0
        while k < len(lines):
            if lines[k].startswith("ITEM: TIMESTEP"):
                step = int(lines[k + 1])
                count = int(lines[k + 3])
                origins[step] = np.array([float(lines[k + 5 + d].split()[0]) for d in range(3)])
                k += 9 + count
            else:
                k += 1
    return origins


def universe(data: str | Path, dumps: Sequence[str | Path] = (), **kwargs):
    """An MDAnalysis ``Universe`` of a demshell data file and, optionally, its dumps.

    Parameters
    ----------
    data : path
        The data file (bonds from its Bonds section; its Normals are left out).
    dumps : sequence of path, optional
        LAMMPS text dumps with columns ``id x y z`` (more may follow), in time order;
        their frames get the box origin back (see the module).
    **kwargs
        Passed to ``MDAnalysis.Universe``.

    Returns
    -------
    MDAnalysis.Universe
    """
    import warnings

    import MDAnalysis as mda

    dumps = [str(d) for d in dumps]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)     # no masses or types in a dump
        if not dumps:
            return mda.Universe(str(data), topology_format="DEMSHELL", format="DATA",
                                atom_style=ATOM_STYLE, **kwargs)
        u = mda.Universe(str(data), dumps if len(dumps) > 1 else dumps[0], topology_format="DEMSHELL",
                         format="LAMMPSDUMP", lammps_coordinate_convention="unscaled", **kwargs)
    u.trajectory.add_transformations(OriginShift(_origins([Path(d) for d in dumps])))
    return u
