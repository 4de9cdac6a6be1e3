"""VTK time series of a run for ParaView: ``.vtu`` files (via meshio) and a ``.pvd`` index.

Each frame is the deformed shell as quadrilaterals (the model's cells, or the chordless
4-cycles of its links when it has none) plus every link of the data file as a line
cell, with

* point data: ``displacement`` (from the data file's positions), and every other column
  of the atom dump under its own name (``velocity`` from vx vy vz, ``damage`` from
  v_damage: 1 - bonds now / bonds at the start), and ``plastic_strain``, the largest
  b13 of the node's intact links, when a links dump is given;
* cell data: ``broken`` (lines: 1 for a link missing from the frame's links dump, i.e.
  broken; quadrilaterals: the fraction of their four links broken) and
  ``plastic_strain`` (lines: b13; quadrilaterals: the mean of their links').

Open ``NAME.pvd`` in ParaView: File > Open, Apply; colour by ``displacement`` or
``damage``; the lines show broken links with a Threshold on ``broken``.

Dumps are LAMMPS text dumps of atoms (``dump custom ... id x y z [vx vy vz] [v_damage]
...``) and, optionally, of links (``dump local ... c_pairs[1] c_pairs[2] [b13]`` with
``compute pairs all property/local batom1 batom2``): what the scene decks write.
Positions in a dump are LAMMPS's own; no box-origin shift is applied or needed (see
:mod:`demshell.trajectory` for MDAnalysis, which does shift them).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["DataFile", "DumpFrame", "quads_from_links", "read_data_file", "read_dump",
           "write_vtk_series"]


@dataclass(frozen=True)
class DumpFrame:
    """One frame of a LAMMPS text dump: its step, box and columns (atom dumps sorted by id)."""

    step: int
    box_lo: np.ndarray
    box_hi: np.ndarray
    columns: dict[str, np.ndarray]


def read_dump(path: str | Path) -> list[DumpFrame]:
    """Frames of a LAMMPS text dump (``dump custom`` of atoms or ``dump local``).

    Raises
    ------
    ValueError
        If the file is not a LAMMPS text dump, naming the line.
    """
    path = Path(path)
    lines = path.read_text().splitlines()
    frames = []
    k = 0
    while k < len(lines):
        if not lines[k].startswith("ITEM: TIMESTEP"):
            if not lines[k].strip():
                k += 1
                continue
            raise ValueError(f"{path}:{k + 1}: expected 'ITEM: TIMESTEP' (a LAMMPS text dump), got {lines[k]!r}")
        step = int(lines[k + 1])
        if not re.match(r"ITEM: NUMBER OF (ATOMS|ENTRIES)", lines[k + 2]):
            raise ValueError(f"{path}:{k + 3}: expected 'ITEM: NUMBER OF ATOMS' or '... ENTRIES'")
        count = int(lines[k + 3])
        if not lines[k + 4].startswith("ITEM: BOX BOUNDS"):
            raise ValueError(f"{path}:{k + 5}: expected 'ITEM: BOX BOUNDS'")
        bounds = np.array([[float(v) for v in lines[k + 5 + d].split()[:2]] for d in range(3)])
        header = lines[k + 8].split()
        if header[:2] not in (["ITEM:", "ATOMS"], ["ITEM:", "ENTRIES"]):
            raise ValueError(f"{path}:{k + 9}: expected 'ITEM: ATOMS ...' or 'ITEM: ENTRIES ...'")
        names = header[2:]
        body = lines[k + 9:k + 9 + count]
        table = (np.array([row.split() for row in body], dtype=float).reshape(count, len(names))
                 if count else np.zeros((0, len(names))))
        columns = {name: table[:, c] for c, name in enumerate(names)}
        if "id" in columns:
            order = np.argsort(columns["id"], kind="stable")
            columns = {name: values[order] for name, values in columns.items()}
        frames.append(DumpFrame(step=step, box_lo=bounds[:, 0], box_hi=bounds[:, 1], columns=columns))
        k += 9 + count
    if not frames:
        raise ValueError(f"{path}: no frame (an empty file?)")
    return frames


@dataclass(frozen=True)
class DataFile:
    """What a demshell data file holds: positions and normals by atom ID, links (atom IDs)."""

    ids: np.ndarray
    positions: np.ndarray
    bonds: np.ndarray              # (M, 2) atom IDs
    normals: np.ndarray | None


def read_data_file(path: str | Path) -> DataFile:
    """Atoms (``bpm/sphere`` or any style with x y z in the last three columns before
    image flags), Bonds and Normals of a LAMMPS data file."""
    path = Path(path)
    sections: dict[str, list[str]] = {}
    current = None
    for line in path.read_text().splitlines()[1:]:
        text = line.split("#")[0].strip()
        if not text:
            continue
        head = text.split()[0]
        if head[0].isalpha():
            current = head if head != "Atoms" else "Atoms"
            sections[current] = []
            continue
        if current is not None:
            sections[current].append(text)
    if "Atoms" not in sections:
        raise ValueError(f"{path}: no Atoms section: not a LAMMPS data file")
    atoms = np.array([row.split() for row in sections["Atoms"]], dtype=float)
    ids = atoms[:, 0].astype(np.int64)
    xyz = atoms[:, 5:8] if atoms.shape[1] in (8, 11) else atoms[:, -3:]
    order = np.argsort(ids)
    bonds = (np.array([row.split()[2:4] for row in sections.get("Bonds", [])], dtype=np.int64).reshape(-1, 2))
    normals = None
    if "Normals" in sections:
        table = np.array([row.split() for row in sections["Normals"]], dtype=float)
        normals = table[np.argsort(table[:, 0]), 1:4]
    return DataFile(ids=ids[order], positions=xyz[order], bonds=bonds, normals=normals)


def quads_from_links(n: int, links: np.ndarray) -> np.ndarray:
    """Quadrilaterals of a link graph: its chordless 4-cycles (a, b, c, d), each once.

    On a grid these are the cells; on the aircraft also the rib and spar webs.
    """
    neighbours = [set() for _ in range(n)]
    for a, b in links:
        neighbours[a].add(b)
        neighbours[b].add(a)
    quads = set()
    for a in range(n):
        for b in neighbours[a]:
            if b <= a:
                continue
            for d in neighbours[a]:
                if d <= a or d == b:
                    continue
                # a-b and a-d are links; c closes the cycle a-b-c-d
                for c in neighbours[b] & neighbours[d]:
                    if c in (a,) or c <= a:
                        continue
                    if c in neighbours[a] or d in neighbours[b]:
                        continue            # a chord: not a cell
                    key = frozenset((a, b, c, d))
                    if len(key) == 4:
                        quads.add((key, (a, b, c, d)))
    unique = {}
    for key, cycle in quads:
        unique.setdefault(key, cycle)
    return np.array(sorted(unique.values()), dtype=np.int64).reshape(-1, 4)


def write_vtk_series(atom_dumps, *, data: str | Path | DataFile, out: str | Path, name: str = "shell",
                     link_dumps=None, cells: np.ndarray | None = None,
                     timestep: float | None = None) -> Path:
    """Write one ``.vtu`` per dump frame and ``NAME.pvd`` indexing them.

    Parameters
    ----------
    atom_dumps : sequence of path
        Atom dumps (``id x y z ...``), in time order; each may hold several frames.
    data : path or DataFile
        The run's data file (reference positions, links).
    out : path
        Output folder.
    name : str, optional
        Base name of the files.
    link_dumps : sequence of path, optional
        Links dumps (``c_pairs[1] c_pairs[2] [c_...]``); matched to atom frames by step.
    cells : numpy.ndarray, optional
        (K, 4) 0-based quadrilaterals (in atom-ID order); default: the links' 4-cycles.
    timestep : float, optional
        Time step (s), for the series' times; the step numbers otherwise.

    Returns
    -------
    pathlib.Path
        The ``.pvd`` file.
    """
    import meshio

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ref = data if isinstance(data, DataFile) else read_data_file(data)
    n = len(ref.ids)
    index_of = np.full(int(ref.ids.max()) + 1, -1, dtype=np.int64)
    index_of[ref.ids] = np.arange(n)
    links = index_of[ref.bonds]
    if cells is None:
        cells = quads_from_links(n, links)
    link_frames = {}
    for path in link_dumps or ():
        for frame in read_dump(path):
            link_frames[frame.step] = frame
    key = {tuple(sorted(pair)): k for k, pair in enumerate(links.tolist())}
    cell_links = np.array([[key.get(tuple(sorted((q[c], q[(c + 1) % 4]))), -1) for c in range(4)]
                           for q in cells], dtype=np.int64).reshape(-1, 4)
    entries = []
    count = 0
    for path in atom_dumps:
        for frame in read_dump(path):
            cols = dict(frame.columns)
            if "id" not in cols or not all(c in cols for c in "xyz"):
                raise ValueError(f"{path}: an atom dump needs columns id x y z, got {list(cols)}")
            rows = index_of[cols.pop("id").astype(np.int64)]
            x = np.zeros((n, 3))
            x[rows] = np.column_stack([cols.pop("x"), cols.pop("y"), cols.pop("z")])
            point_data = {"displacement": x - ref.positions}
            if all(c in cols for c in ("vx", "vy", "vz")):
                v = np.zeros((n, 3))
                v[rows] = np.column_stack([cols.pop("vx"), cols.pop("vy"), cols.pop("vz")])
                point_data["velocity"] = v
            for col, values in cols.items():
                field = np.zeros(n)
                field[rows] = values
                point_data["damage" if col == "v_damage" else re.sub(r"[^A-Za-z0-9_]", "_", col)] = field
            cell_blocks = [("quad", cells), ("line", links)] if len(cells) else [("line", links)]
            cell_data = {}
            lf = link_frames.get(frame.step)
            if lf is not None:
                names = list(lf.columns)
                pairs = np.column_stack([lf.columns[names[0]], lf.columns[names[1]]]).astype(np.int64)
                pairs = index_of[pairs]
                present = np.zeros(len(links), dtype=bool)
                strain = np.zeros(len(links))
                for k, pair in enumerate(pairs.tolist()):
                    j = key.get(tuple(sorted(pair)))
                    if j is not None:
                        present[j] = True
                        if len(names) > 2:
                            strain[j] = lf.columns[names[2]][k]
                broken = (~present).astype(float)
                node_strain = np.zeros(n)
                intact = present
                np.maximum.at(node_strain, links[intact, 0], strain[intact])
                np.maximum.at(node_strain, links[intact, 1], strain[intact])
                if len(names) > 2:
                    point_data["plastic_strain"] = node_strain
                quad_broken = (np.where(cell_links >= 0, broken[np.maximum(cell_links, 0)], 0.0).mean(axis=1)
                               if len(cells) else None)
                quad_strain = (np.where(cell_links >= 0, strain[np.maximum(cell_links, 0)], 0.0).mean(axis=1)
                               if len(cells) else None)
                cell_data["broken"] = ([quad_broken, broken] if len(cells) else [broken])
                if len(names) > 2:
                    cell_data["plastic_strain"] = ([quad_strain, strain] if len(cells) else [strain])
            file = f"{name}_{count:04d}.vtu"
            meshio.write(out / file, meshio.Mesh(x, cell_blocks, point_data=point_data, cell_data=cell_data))
            entries.append((frame.step * timestep if timestep else frame.step, file))
            count += 1
    if not entries:
        raise ValueError("no atom dump frame to write")
    pvd = out / f"{name}.pvd"
    rows = "\n".join(f'    <DataSet timestep="{t!r}" group="" part="0" file="{f}"/>' for t, f in entries)
    pvd.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
                   f"{rows}\n  </Collection>\n</VTKFile>\n")
    return pvd
