"""Shell models from finite-element surface meshes (Gmsh, Abaqus, Nastran, VTK, ...).

:func:`read` opens a mesh with `meshio <https://github.com/nschloe/meshio>`_ and
:func:`from_quads` turns quadrilaterals into a :class:`~demshell.generate.ShellModel`:

* nodes are the mesh's nodes (those no quadrilateral uses are dropped); links join the
  two nodes of every element edge;
* a node's tributary area is a quarter of the area of each element around it, and a
  link's section width is the length of the dual edge across it: the two half
  bimedians (element centre to edge midpoint) of the elements on either side. On a
  structured grid these are the spacings of :func:`~demshell.generate.plate`,
  :func:`~demshell.generate.cylinder` and :func:`~demshell.generate.square_tube`. On a
  smooth curved surface an element's flat bimedian is a chord; it is lengthened to the
  arc through the turn of the element normals at its two ends (half the angle to the
  neighbour across each end's edge), which gives the cylinder's arc-length areas and
  widths exactly. Edges where the surface turns by more than `feature_angle` are
  creases (the corners of a square tube) and add no such correction;
* node normals are the sum of the adjacent elements' area vectors, normalised, after
  the elements have been oriented consistently (an error on a non-orientable or
  non-manifold surface); each closed component is turned outward, an open one keeps
  the orientation of its first element;
* thickness and material per part (physical group, element set, property ID): node
  masses are rho h A / 4 summed over a node's elements; a link takes the thickness and
  material of the part that gives it the larger share of its width (equal shares: the
  thinner part), and bond types are keyed by them;
* node sets (Abaqus ``*NSET``, Gmsh physical points and lines, VTK point data in meshio's
  set convention) and the nodes of every element set become groups of the model.

Triangles are refused: the link stiffnesses are calibrated for quadrilateral cells (the
plane-stress patch test of a square grid), and no calibration for triangular lattices
has been verified.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .model import Material, ShellModel, _fmt, _positive_finite

__all__ = ["MeshError", "element_sets", "from_quads", "read"]

#: cell types that only carry node sets (Gmsh physical points and lines)
_SET_CELLS = {"vertex", "line"}
_TRIANGLES = {"triangle", "triangle6", "triangle7"}
_HIGHER_QUADS = {"quad8", "quad9"}
_VOLUMES = {"tetra", "tetra10", "hexahedron", "hexahedron20", "hexahedron27", "wedge",
            "wedge15", "pyramid", "pyramid13"}


class MeshError(ValueError):
    """A mesh that cannot be made into a shell model (the message says why and what to do)."""


def read(
    path: str | Path,
    *,
    thickness: float | Mapping[str, float],
    material: Material | Mapping[str, Material],
    unit_scale: float = 1.0,
    feature_angle: float = 60.0,
    check_units: bool = True,
    file_format: str | None = None,
) -> ShellModel:
    """Read a quadrilateral surface mesh as a shell model.

    Parameters
    ----------
    path : str or pathlib.Path
        Mesh file: Gmsh ``.msh``, Abaqus ``.inp``, Nastran ``.bdf``/``.nas``/``.fem``,
        VTK ``.vtk``/``.vtu``, or any other format meshio reads.
    thickness : float or mapping of str to float
        Shell thickness (m): one for the whole mesh, or per part, keyed by the names of
        the file's element sets (Gmsh physical surface names, Abaqus element sets,
        ``pidN`` for Nastran property N, VTK integer cell data; :func:`element_sets`
        lists them). Each element must lie in exactly one of the parts named.
    material : Material or mapping of str to Material
        Material of the whole mesh, or per part (keys as for `thickness`).
    unit_scale : float, optional
        Factor from the file's length unit to metres (1e-3 for a mesh in mm).
    feature_angle : float, optional
        Degrees; edges where the surface turns by more are creases (see the module).
    check_units : bool, optional
        Refuse a mesh whose median link is more than 1000 thicknesses long or shorter
        than the thickness (a length unit mix-up); False accepts it.
    file_format : str, optional
        meshio's format name, if the extension does not tell it.

    Returns
    -------
    ShellModel
        With groups ``all``, one per node set and element set of the file, and the
        oriented quadrilaterals in ``cells``.

    Raises
    ------
    MeshError
        For unsupported cell types (triangles, higher-order or volume elements),
        degenerate or duplicate elements, coincident nodes, a non-manifold or
        non-orientable surface, parts that do not cover the mesh, or a unit mix-up.
    FileNotFoundError
        If `path` does not exist.
    """
    import meshio

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"mesh file {path} not found")
    unit_scale = _positive_finite("unit_scale", unit_scale)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mesh = meshio.read(path, file_format=file_format)
    except meshio.ReadError as exc:
        raise MeshError(f"{path}: meshio cannot read it ({exc}); give file_format= if the "
                        "extension is not the format's") from exc
    points, quads, sets, node_sets = _quads_and_sets(mesh, path)
    return from_quads(points * unit_scale, quads, thickness=thickness, material=material,
                      element_sets=sets, node_sets=node_sets, feature_angle=feature_angle,
                      check_units=check_units, description=f"mesh {path.name}")


def element_sets(path: str | Path, *, file_format: str | None = None) -> dict[str, int]:
    """Names of the element sets of a mesh file (the keys :func:`read` accepts for parts)
    and the number of quadrilaterals in each."""
    import meshio

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mesh = meshio.read(Path(path), file_format=file_format)
    _, _, sets, _ = _quads_and_sets(mesh, Path(path))
    return {name: int(mask.sum()) for name, mask in sets.items()}


def _quads_and_sets(mesh, path: Path):
    """Quadrilaterals of a meshio mesh, its element sets as masks over them and its node sets."""
    types = [block.type for block in mesh.cells]
    for bad, advice in ((_TRIANGLES, "triangles are not supported: the link stiffnesses are "
                         "calibrated for quadrilateral cells and no calibration for triangular "
                         "lattices has been verified; remesh with quadrilaterals (Gmsh: "
                         "Mesh.RecombineAll = 1, Mesh.Algorithm = 8; Abaqus: element shape Quad)"),
                        (_HIGHER_QUADS, "use first-order quadrilaterals (Gmsh: Mesh.ElementOrder = 1; "
                         "Abaqus S4/S4R rather than S8R)"),
                        (_VOLUMES, "this is a volume mesh: a shell model needs the mid-surface "
                         "meshed with quadrilaterals")):
        found = {t: sum(len(b.data) for b in mesh.cells if b.type == t) for t in set(types) & bad}
        found = {t: n for t, n in found.items() if n}
        if found:
            counts = ", ".join(f"{n} {t}" for t, n in sorted(found.items()))
            raise MeshError(f"{path}: the mesh has {counts} element(s): {advice}")
    unknown = set(types) - {"quad"} - _SET_CELLS
    if unknown:
        raise MeshError(f"{path}: unsupported cell type(s) {sorted(unknown)}: expected "
                        "first-order quadrilaterals ('quad'), with 'line'/'vertex' cells only "
                        "for node sets")
    quad_blocks = [k for k, t in enumerate(types) if t == "quad" and len(mesh.cells[k].data)]
    if not quad_blocks:
        raise MeshError(f"{path}: no quadrilateral elements (cell types {sorted(set(types))})")
    quads = np.vstack([mesh.cells[k].data for k in quad_blocks]).astype(np.int64)
    offsets = np.cumsum([0] + [len(mesh.cells[k].data) for k in quad_blocks])
    nquad = len(quads)

    def over_quads(per_block) -> np.ndarray:
        return np.concatenate([np.asarray(per_block[k]).ravel() for k in quad_blocks])

    sets: dict[str, np.ndarray] = {}
    node_sets: dict[str, np.ndarray] = {}
    for name, per_block in mesh.cell_sets.items():
        mask = np.zeros(nquad, dtype=bool)
        nodes = []
        for k, ids in enumerate(per_block):
            if ids is None or len(ids) == 0:
                continue
            ids = np.asarray(ids, dtype=np.int64)
            if k in quad_blocks:
                mask[offsets[quad_blocks.index(k)] + ids] = True
            else:
                nodes.append(mesh.cells[k].data[ids].ravel())
        if mask.any():
            sets[name] = mask
        if nodes:
            node_sets[name] = np.concatenate(nodes)
    names = {(int(tag_dim[0]), int(tag_dim[1])): name for name, tag_dim in mesh.field_data.items()
             if np.size(tag_dim) == 2}
    if "gmsh:physical" in mesh.cell_data:
        tags = mesh.cell_data["gmsh:physical"]
        quad_tags = over_quads(tags)
        for tag in np.unique(quad_tags):
            name = names.get((int(tag), 2), f"physical_{int(tag)}")
            sets[name] = quad_tags == tag
        for k, block in enumerate(mesh.cells):
            if block.type in _SET_CELLS:
                dim = 1 if block.type == "line" else 0
                for tag in np.unique(tags[k]):
                    if int(tag) == 0:
                        continue                 # an element in no physical group
                    name = names.get((int(tag), dim), f"physical_{int(tag)}")
                    ids = block.data[np.asarray(tags[k]) == tag].ravel()
                    node_sets[name] = np.concatenate([node_sets.get(name, np.zeros(0, np.int64)), ids])
    if "nastran:ref" in mesh.cell_data:
        refs = over_quads(mesh.cell_data["nastran:ref"])
        for ref in np.unique(refs):
            sets[f"pid{int(ref)}"] = refs == ref
    for key, per_block in mesh.cell_data.items():
        if key.startswith(("gmsh:", "nastran:")):
            continue
        values = over_quads(per_block)
        if not np.issubdtype(values.dtype, np.integer):
            continue
        labels = key.split("-")
        if values.min() >= -1 and values.max() < len(labels) and len(labels) > 1 or \
                (len(labels) == 1 and set(np.unique(values)) <= {-1, 0}):
            for k, label in enumerate(labels):       # meshio's cell_sets-to-data convention
                if np.any(values == k):
                    sets[label] = values == k
        else:
            for value in np.unique(values):
                sets[f"{key}_{int(value)}"] = values == value
    for name, ids in mesh.point_sets.items():
        node_sets[name] = np.asarray(ids, dtype=np.int64).ravel()
    for key, values in mesh.point_data.items():
        values = np.asarray(values)
        labels = key.split("-")
        if (key.startswith(("gmsh:", "nastran:")) or values.ndim != 1
                or not np.issubdtype(values.dtype, np.integer)):
            continue
        if values.min() >= -1 and values.max() < len(labels):
            for k, label in enumerate(labels):
                if np.any(values == k):
                    node_sets[label] = np.flatnonzero(values == k)
    return np.asarray(mesh.points, dtype=float), quads, sets, node_sets


def from_quads(
    points: np.ndarray,
    quads: np.ndarray,
    *,
    thickness: float | Mapping[str, float],
    material: Material | Mapping[str, Material],
    element_sets: Mapping[str, np.ndarray] | None = None,
    node_sets: Mapping[str, np.ndarray] | None = None,
    feature_angle: float = 60.0,
    check_units: bool = True,
    description: str = "quadrilateral mesh",
) -> ShellModel:
    """Shell model of a quadrilateral surface mesh given as arrays.

    Parameters
    ----------
    points : numpy.ndarray
        (P, 3) node coordinates (m); (P, 2) for a flat mesh in the x-y plane.
    quads : numpy.ndarray
        (K, 4) 0-based node indices of each element, in cyclic order.
    thickness, material
        As for :func:`read`; mapping keys name entries of `element_sets`.
    element_sets : mapping of str to numpy.ndarray, optional
        Named element sets, each a boolean mask over the quads or an array of their
        indices.
    node_sets : mapping of str to numpy.ndarray, optional
        Named sets of node indices (into `points`).
    feature_angle, check_units
        As for :func:`read`.
    description : str, optional
        Written into the model's files.

    Returns
    -------
    ShellModel

    Raises
    ------
    MeshError
        As for :func:`read`.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim == 2 and points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    if points.ndim != 2 or points.shape[1] != 3:
        raise MeshError(f"points must have shape (P, 3), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise MeshError(f"node {int(np.flatnonzero(~np.isfinite(points).all(axis=1))[0]) + 1} "
                        "has a non-finite coordinate")
    quads = np.asarray(quads)
    if quads.ndim != 2 or quads.shape[1] != 4 or len(quads) == 0:
        raise MeshError(f"quads must have shape (K, 4) with K >= 1, got {quads.shape}")
    if not np.issubdtype(quads.dtype, np.integer):
        raise MeshError(f"quads must hold integer node indices, got {quads.dtype}")
    quads = quads.astype(np.int64)
    if quads.min() < 0 or quads.max() >= len(points):
        raise MeshError(f"quads refer to node indices outside 0..{len(points) - 1}")
    feature_angle = _positive_finite("feature_angle", feature_angle)
    if feature_angle >= 180.0:
        raise MeshError(f"feature_angle must be below 180 degrees, got {feature_angle!r}")
    nquad = len(quads)
    masks = {name: _as_mask(name, ids, nquad) for name, ids in (element_sets or {}).items()}
    part_of, part_names, part_h, part_mat, materials = _parts(masks, nquad, thickness, material)

    _check_elements(quads)
    used = np.unique(quads)
    renumber = np.full(len(points), -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    x = points[used]
    q = renumber[quads]
    _check_coincident(x, used)

    edges, edge_quads = _edges(q, used)
    q = _orient(q, x, edges, edge_quads, used)
    edges, edge_quads = _edges(q, used)              # sides renumbered by the flips
    geometry = _QuadGeometry(q, x, np.radians(feature_angle), used)

    n = len(x)
    areas = np.zeros(n)
    np.add.at(areas, q.ravel(), np.repeat(0.25 * geometry.area, 4))
    mass = np.zeros(n)
    elem_mass = np.array([materials[m].rho for m in part_mat])[part_of] * part_h[part_of] * geometry.area
    np.add.at(mass, q.ravel(), np.repeat(0.25 * elem_mass, 4))
    normal_sum = np.zeros((n, 3))
    for c in range(4):
        np.add.at(normal_sum, q[:, c], geometry.area_vector)
    length = np.linalg.norm(normal_sum, axis=1)
    if np.any(length <= 1e-12 * geometry.area.max()):
        k = int(np.argmin(length))
        raise MeshError(f"node {used[k] + 1}: its elements' normals cancel (the surface folds back "
                        "onto itself there)")
    normals = normal_sum / length[:, None]

    # links: each edge's half-bimedian widths from its elements, and its part
    link_a, link_b = edges[:, 0], edges[:, 1]
    nlink = len(edges)
    width = np.zeros(nlink)
    share = {}
    for e, (quad, side) in enumerate(edge_quads):
        for qi, si in zip(quad, side):
            w = 0.5 * geometry.crossing[qi, si]
            width[e] += w
            p = part_of[qi]
            share.setdefault(e, {})
            share[e][p] = share[e].get(p, 0.0) + w
    bond_part = np.empty(nlink, dtype=np.int64)
    for e in range(nlink):
        shares = share[e]
        if len(shares) == 1:
            bond_part[e] = next(iter(shares))
        else:
            bond_part[e] = min(shares, key=lambda p: (-round(shares[p] / width[e], 12), part_h[p], p))
    bond_h = part_h[bond_part]
    bond_mat = part_mat[bond_part]

    if check_units:
        _check_units(geometry, part_h, part_names, part_of)

    groups = {"all": np.arange(n)}
    named: dict[str, np.ndarray] = {}
    for name, mask in masks.items():
        named[name] = np.unique(q[mask].ravel())
    for name, ids in (node_sets or {}).items():
        ids = np.asarray(ids, dtype=np.int64).ravel()
        if ids.size and (ids.min() < 0 or ids.max() >= len(points)):
            raise MeshError(f"node set {name!r} refers to nodes outside 1..{len(points)}")
        kept = renumber[ids]
        if np.any(kept < 0):
            warnings.warn(f"node set {name!r}: {int(np.sum(kept < 0))} of its nodes belong to no "
                          "quadrilateral and are left out", stacklevel=3)
        kept = np.unique(kept[kept >= 0])
        if name in named and not np.array_equal(named[name], kept):
            raise MeshError(f"{name!r} names both an element set and a different node set; "
                            "rename one of them in the mesh")
        named[name] = kept
    for name, ids in named.items():
        if not ids.size:
            continue
        group = _group_name(name)
        if group in groups and group != "all":
            raise MeshError(f"sets {name!r} and another both become LAMMPS group {group!r}; "
                            "rename one of them in the mesh")
        if group == "all":
            continue
        groups[group] = ids

    model_h = float(part_h.max())
    parts_text = ", ".join(f"{name}: h={_fmt(h)}" for name, h in zip(part_names, part_h))
    return ShellModel(
        positions=x,
        normals=normals,
        areas=areas,
        bonds=edges,
        bond_widths=width,
        thickness=model_h,
        material=materials[0],
        groups=groups,
        diameter=float(geometry.shortest),
        description=f"{description} ({nquad} quads; {parts_text})",
        bond_thickness=bond_h,
        materials=tuple(materials),
        bond_material=bond_mat,
        node_masses=mass,
        cells=q,
    )


def _as_mask(name: str, ids, nquad: int) -> np.ndarray:
    ids = np.asarray(ids)
    if ids.dtype == bool:
        if ids.shape != (nquad,):
            raise MeshError(f"element set {name!r}: a mask must have {nquad} entries, got {ids.shape}")
        return ids
    ids = ids.astype(np.int64).ravel()
    if ids.size and (ids.min() < 0 or ids.max() >= nquad):
        raise MeshError(f"element set {name!r} refers to elements outside 0..{nquad - 1}")
    mask = np.zeros(nquad, dtype=bool)
    mask[ids] = True
    return mask


def _parts(masks, nquad, thickness, material):
    """Part index of each element, part names, thickness and material index per part."""
    keyed = [arg for arg in (thickness, material) if isinstance(arg, Mapping)]
    if not keyed:
        h = _positive_finite("thickness", thickness)
        if not isinstance(material, Material):
            raise MeshError(f"material must be a Material or a mapping of part names to them, got {material!r}")
        return (np.zeros(nquad, dtype=np.int64), ["shell"], np.array([h]), np.zeros(1, dtype=np.int64),
                [material])
    names = list(keyed[0])
    if len(keyed) == 2 and set(thickness) != set(material):
        raise MeshError(f"thickness is given for parts {sorted(thickness)} and material for "
                        f"{sorted(material)}: give both for the same parts")
    if not names:
        raise MeshError("the mapping of parts is empty")
    missing = [name for name in names if name not in masks]
    if missing:
        raise MeshError(f"part(s) {missing} are not element sets of the mesh; it has "
                        f"{sorted(masks) or 'none'}")
    count = np.zeros(nquad, dtype=np.int64)
    part_of = np.zeros(nquad, dtype=np.int64)
    for k, name in enumerate(names):
        count += masks[name]
        part_of[masks[name]] = k
    if np.any(count == 0):
        raise MeshError(f"{int(np.sum(count == 0))} element(s) (the first is element {int(np.argmax(count == 0)) + 1}) "
                        f"lie in none of the parts {names}; the mesh's element sets are {sorted(masks)}")
    if np.any(count > 1):
        raise MeshError(f"{int(np.sum(count > 1))} element(s) (the first is element {int(np.argmax(count > 1)) + 1}) "
                        f"lie in more than one of the parts {names}: each element needs exactly one")
    h = np.array([_positive_finite(f"thickness of part {name!r}",
                                   thickness[name] if isinstance(thickness, Mapping) else thickness)
                  for name in names])
    materials: list[Material] = []
    index = np.zeros(len(names), dtype=np.int64)
    for k, name in enumerate(names):
        m = material[name] if isinstance(material, Mapping) else material
        if not isinstance(m, Material):
            raise MeshError(f"material of part {name!r} must be a Material, got {m!r}")
        if m not in materials:
            materials.append(m)
        index[k] = materials.index(m)
    return part_of, names, h, index, materials


def _check_elements(quads: np.ndarray) -> None:
    srt = np.sort(quads, axis=1)
    repeated = np.any(srt[:, 1:] == srt[:, :-1], axis=1)
    if np.any(repeated):
        k = int(np.argmax(repeated))
        raise MeshError(f"element {k + 1} is degenerate: its nodes {(quads[k] + 1).tolist()} repeat "
                        "(a collapsed quadrilateral; remesh or split it)")
    _, first, counts = np.unique(srt, axis=0, return_index=True, return_counts=True)
    if np.any(counts > 1):
        dup = srt[first[counts > 1][0]]
        same = np.flatnonzero(np.all(srt == dup, axis=1))
        raise MeshError(f"elements {(same + 1).tolist()} are duplicates: they have the same nodes "
                        f"{(dup + 1).tolist()}; remove the copies")


def _check_coincident(x: np.ndarray, used: np.ndarray) -> None:
    size = float(np.ptp(x, axis=0).max()) or 1.0
    keys = np.round(x / (1e-9 * size)).astype(np.int64)
    _, first, inverse, counts = np.unique(keys, axis=0, return_index=True, return_inverse=True,
                                          return_counts=True)
    if np.any(counts > 1):
        g = int(np.flatnonzero(counts > 1)[0])
        same = np.flatnonzero(inverse.ravel() == g)
        raise MeshError(f"nodes {(used[same] + 1).tolist()} coincide: the mesh is not merged, so the "
                        "elements on either side are not connected; merge duplicate nodes "
                        "(Gmsh: Coherence; Abaqus/ANSA/HyperMesh: equivalence nodes)")


def _edges(q: np.ndarray, used: np.ndarray):
    """Unique edges (i < j) and, per edge, the elements that have it and their local side."""
    a = q.ravel()
    b = np.roll(q, -1, axis=1).ravel()
    pairs = np.sort(np.column_stack([a, b]), axis=1)
    edges, inverse = np.unique(pairs, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    order = np.argsort(inverse, kind="stable")
    counts = np.bincount(inverse, minlength=len(edges))
    if np.any(counts > 2):
        e = int(np.argmax(counts > 2))
        raise MeshError(f"the surface is not manifold: the edge between nodes {used[edges[e, 0]] + 1} and "
                        f"{used[edges[e, 1]] + 1} belongs to {int(counts[e])} elements (at most 2); "
                        "T-joints and stiffeners meeting a skin along an edge are not supported")
    starts = np.concatenate([[0], np.cumsum(counts)])
    edge_quads = []
    for e in range(len(edges)):
        slots = order[starts[e]:starts[e + 1]]
        edge_quads.append((slots // 4, slots % 4))
    return edges, edge_quads


def _orient(q, x, edges, edge_quads, used):
    """Flip elements so that neighbours run their shared edge in opposite directions; each
    closed component outward, an open one as its first element."""
    nquad = len(q)
    neighbours = [[] for _ in range(nquad)]
    for e, (quad, side) in enumerate(edge_quads):
        if len(quad) == 2:
            (q1, q2), (s1, s2) = quad, side
            same = q[q1, s1] == q[q2, s2]        # both run the edge the same way
            neighbours[q1].append((q2, same, e))
            neighbours[q2].append((q1, same, e))
    flip = np.zeros(nquad, dtype=np.int8)           # 0 unvisited, +1 keep, -1 flip
    component = np.full(nquad, -1, dtype=np.int64)
    ncomp = 0
    for seed in range(nquad):
        if flip[seed]:
            continue
        flip[seed] = 1
        component[seed] = ncomp
        stack = [seed]
        while stack:
            a = stack.pop()
            for b, same, e in neighbours[a]:
                want = -flip[a] if same else flip[a]
                if flip[b] == 0:
                    flip[b] = want
                    component[b] = ncomp
                    stack.append(b)
                elif flip[b] != want:
                    raise MeshError(f"the surface is not orientable (a Moebius-like band): no choice of "
                                    f"element normals is consistent across the edge between nodes "
                                    f"{used[edges[e, 0]] + 1} and {used[edges[e, 1]] + 1}")
        ncomp += 1
    q = np.where(flip[:, None] < 0, q[:, [0, 3, 2, 1]], q)
    boundary = np.zeros(nquad, dtype=bool)
    for quad, _ in edge_quads:
        if len(quad) == 1:
            boundary[quad[0]] = True
    for c in range(ncomp):
        members = component == c
        if boundary[members].any():
            continue
        p = x[q[members]]
        # signed volume of the closed surface: sum of centre . area vector / 3
        centre = p.mean(axis=1)
        area = 0.5 * np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
        if np.sum(np.einsum("ij,ij->i", centre - x.mean(axis=0), area)) < 0.0:
            q[members] = q[members][:, [0, 3, 2, 1]]
    _check_manifold_vertices(q, used)
    return q


def _check_manifold_vertices(q, used):
    """The elements around each node must form one fan (two sheets touching at a node do not)."""
    n = int(q.max()) + 1
    parent = {}

    def find(k):
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    # for each node: union the elements that share an edge at that node
    around = [[] for _ in range(n)]
    for k, quad in enumerate(q):
        for c in range(4):
            around[quad[c]].append(k)
    for v in range(n):
        elems = around[v]
        if len(elems) < 2:
            continue
        parent = {k: k for k in elems}
        by_edge = {}
        for k in elems:
            quad = list(q[k])
            c = quad.index(v)
            for other in (quad[(c + 1) % 4], quad[(c - 1) % 4]):
                by_edge.setdefault(other, []).append(k)
        for ks in by_edge.values():
            for k in ks[1:]:
                parent[find(k)] = find(ks[0])
        if len({find(k) for k in elems}) > 1:
            raise MeshError(f"the surface is not manifold at node {used[v] + 1}: separate sheets of "
                            "elements touch only at this node; merge or separate them")


class _QuadGeometry:
    """Per-element area vectors, areas and the half-bimedian lengths across each side."""

    def __init__(self, q, x, crease, used):
        p = x[q]
        mid = 0.5 * (p + np.roll(p, -1, axis=1))          # midpoint of side c: nodes c, c+1
        across_13 = mid[:, 1] - mid[:, 3]                  # crosses sides 1 and 3
        across_02 = mid[:, 2] - mid[:, 0]                  # crosses sides 0 and 2
        vector = np.cross(across_13, across_02)
        flat_area = np.linalg.norm(vector, axis=1)
        scale = np.maximum(np.linalg.norm(across_13, axis=1), np.linalg.norm(across_02, axis=1))
        if np.any(flat_area <= 1e-12 * scale**2):
            k = int(np.argmin(flat_area / scale**2))
            raise MeshError(f"element with nodes {(used[q[k]] + 1).tolist()} is degenerate: zero area "
                             "(collinear nodes, or nodes out of cyclic order whose halves cancel)")
        unit = vector / flat_area[:, None]
        # convexity: each corner turns the same way as the element normal
        for c in range(4):
            turn = np.cross(p[:, (c + 1) % 4] - p[:, c], p[:, (c - 1) % 4] - p[:, c])
            bad = np.einsum("ij,ij->i", turn, unit) <= 0.0
            if np.any(bad):
                k = int(np.argmax(bad))
                raise MeshError(f"element with nodes {(used[q[k]] + 1).tolist()} is not convex or its "
                                "nodes are not in cyclic order (a bow-tie): fix the element")
        # half the turn of the normal to the neighbour across each side
        half_turn = np.zeros((len(q), 4))
        has_neighbour = np.zeros((len(q), 4), dtype=bool)
        a = q.ravel()
        b = np.roll(q, -1, axis=1).ravel()
        key = np.sort(np.column_stack([a, b]), axis=1)
        _, inverse = np.unique(key, axis=0, return_inverse=True)
        inverse = inverse.ravel()
        order = np.argsort(inverse, kind="stable")
        sorted_inv = inverse[order]
        pairs = np.flatnonzero(sorted_inv[1:] == sorted_inv[:-1])
        s1, s2 = order[pairs], order[pairs + 1]
        cos = np.clip(np.einsum("ij,ij->i", unit[s1 // 4], unit[s2 // 4]), -1.0, 1.0)
        angle = np.arccos(cos)
        smooth = angle < crease
        for s, t in ((s1, s2), (s2, s1)):
            half_turn[s // 4, s % 4] = np.where(smooth, 0.5 * angle, 0.0)
            has_neighbour[s // 4, s % 4] = smooth
        # a boundary side takes the turn of the opposite side (constant curvature)
        for c in range(4):
            opposite = (c + 2) % 4
            alone = ~has_neighbour[:, c] & ~_side_shared(q, c, key, inverse)
            half_turn[alone, c] = half_turn[alone, opposite]
        turn_13 = half_turn[:, 1] + half_turn[:, 3]
        turn_02 = half_turn[:, 0] + half_turn[:, 2]
        len_13 = np.linalg.norm(across_13, axis=1) * _arc_factor(turn_13)
        len_02 = np.linalg.norm(across_02, axis=1) * _arc_factor(turn_02)
        self.area_vector = vector
        self.area = len_13 * len_02 * (flat_area / (np.linalg.norm(across_13, axis=1)
                                                    * np.linalg.norm(across_02, axis=1)))
        # the link on side c is crossed by the bimedian joining side c to side c + 2
        self.crossing = np.column_stack([len_02, len_13, len_02, len_13])
        self.shortest = float(min(len_13.min(), len_02.min()))
        self.link_length = np.linalg.norm(np.roll(p, -1, axis=1) - p, axis=2)


def _side_shared(q, c, key, inverse):
    counts = np.bincount(inverse)
    return counts[inverse.reshape(-1, 4)[:, c]] > 1


def _arc_factor(theta: np.ndarray) -> np.ndarray:
    """Arc over chord of a circular arc turning by theta: (theta/2) / sin(theta/2)."""
    half = 0.5 * theta
    small = half < 1e-4
    safe = np.where(small, 1.0, half)
    return np.where(small, 1.0 + half**2 / 6.0, safe / np.sin(safe))


def _check_units(geometry: _QuadGeometry, part_h, part_names, part_of) -> None:
    for k, name in enumerate(part_names):
        lengths = geometry.link_length[part_of == k]
        if not lengths.size:
            continue
        median = float(np.median(lengths))
        ratio = median / part_h[k]
        if ratio > 1000.0:
            raise MeshError(f"part {name!r}: the median element edge {median:.4g} m is {ratio:.0f} times "
                            f"its thickness {float(part_h[k])!r} m: is the mesh in mm? Pass unit_scale=1e-3 "
                            "(file units to m), or check_units=False if the part really is this coarse")
        if ratio < 1.0:
            raise MeshError(f"part {name!r}: the median element edge {median:.4g} m is shorter than its "
                            f"thickness {float(part_h[k])!r} m, which a shell model cannot represent: is the "
                            "thickness in mm while the mesh is in m (or the mesh in m given unit_scale="
                            "1e-3)? check_units=False accepts it")


_GROUP_CHARS = re.compile(r"[^A-Za-z0-9_]")


def _group_name(name: str) -> str:
    group = _GROUP_CHARS.sub("_", str(name).strip())
    if not group:
        raise MeshError(f"set name {name!r} gives an empty LAMMPS group name")
    if group != name:
        warnings.warn(f"set {name!r} becomes LAMMPS group {group!r} (letters, digits and "
                      "underscores only)", stacklevel=4)
    return group
