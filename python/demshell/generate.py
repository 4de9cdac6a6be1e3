"""Generate bonded-DEM thin-shell models: flat plates, circular and square tubes.

A shell is a single layer of particles on a grid; neighbouring particles are joined by
bonds that carry the membrane and bending stiffness of the strip of shell they represent
(``bond_style dem/shell``). The model (:class:`~demshell.model.ShellModel`,
:class:`~demshell.model.Material`) and its LAMMPS input (:func:`write_data`,
:func:`write_deck`) are re-exported here, so that ``demshell.generate`` holds all a
script needs to build and write a case.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .lammps_input import BondType, write_data, write_deck
from .model import (ALUMINIUM_A2024_T4, ALUMINIUM_A6063_T6, Material, ShellModel, _fmt,
                    _integer, _positive_finite)

__all__ = [
    "ALUMINIUM_A2024_T4",
    "ALUMINIUM_A6063_T6",
    "BondType",
    "Material",
    "ShellModel",
    "cylinder",
    "cylinder_layout",
    "graded_rings",
    "plate",
    "square_tube",
    "write_data",
    "write_deck",
]


def plate(
    *,
    nx: int,
    ny: int,
    dx: float,
    dy: float | None = None,
    thickness: float,
    material: Material,
    origin: Sequence[float] = (0.0, 0.0, 0.0),
) -> ShellModel:
    """Rectangular flat plate in the x-y plane.

    Node (i, j) sits at ``origin + (i*dx, j*dy, 0)`` and has index
    ``j*nx + i`` (x fastest). Neighbours along x and y are bonded.

    Parameters
    ----------
    nx : int
        Nodes along x, >= 2.
    ny : int
        Nodes along y, >= 1. ``ny == 1`` gives a strip of one row.
    dx : float
        Node spacing along x (m).
    dy : float, optional
        Node spacing along y (m), defaults to `dx`. For a strip
        (``ny == 1``) it is the strip width and must be given.
    thickness : float
        Shell thickness (m).
    material : Material
        Shell material.
    origin : sequence of 3 float, optional
        Position of node (0, 0).

    Returns
    -------
    ShellModel
        The plate, with its quadrilateral cells (``ny > 1``) and groups ``clamped``/``left`` (column 0),
        ``loaded``/``right`` (column nx-1), ``bottom`` (row 0), ``top``
        (row ny-1), ``all`` and, for ``ny > 1``, ``corners`` ordered
        (0,0), (nx-1,0), (nx-1,ny-1), (0,ny-1).

    Raises
    ------
    ValueError
        If a size or spacing is out of range.
    """
    nx = _integer("nx", nx, 2)
    ny = _integer("ny", ny, 1)
    dx = _positive_finite("dx", dx)
    if dy is None:
        if ny == 1:
            raise ValueError("dy (the strip width) must be given when ny == 1")
        dy = dx
    dy = _positive_finite("dy", dy)
    thickness = _positive_finite("thickness", thickness)
    origin_arr = np.asarray(origin, dtype=float)
    if origin_arr.shape != (3,) or not np.all(np.isfinite(origin_arr)):
        raise ValueError(f"origin must be 3 finite numbers, got {origin!r}")

    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    i, j = i.ravel(), j.ravel()  # x fastest: index = j*nx + i
    positions = np.column_stack([origin_arr[0] + i * dx, origin_arr[1] + j * dy,
                                 np.full(i.size, origin_arr[2])])
    normals = np.tile([0.0, 0.0, 1.0], (i.size, 1))

    # Edge nodes own half a cell along that direction; a single-row strip has
    # its full width dy in y.
    wx = _edge_weights(nx)
    wy = np.ones(1) if ny == 1 else _edge_weights(ny)
    areas = dx * dy * wx[i] * wy[j]

    index = np.arange(nx * ny).reshape(ny, nx)
    x_links = np.column_stack([index[:, :-1].ravel(), index[:, 1:].ravel()])
    x_widths = np.repeat(dy * wy, nx - 1)
    y_links = np.column_stack([index[:-1, :].ravel(), index[1:, :].ravel()])
    y_widths = np.tile(dx * wx, ny - 1)

    groups = {
        "clamped": index[:, 0].copy(),
        "loaded": index[:, -1].copy(),
        "left": index[:, 0].copy(),
        "right": index[:, -1].copy(),
        "bottom": index[0, :].copy(),
        "top": index[-1, :].copy(),
        "all": index.ravel().copy(),
    }
    if ny > 1:
        groups["corners"] = np.array([index[0, 0], index[0, -1], index[-1, -1], index[-1, 0]])
        cells = np.column_stack([index[:-1, :-1].ravel(), index[:-1, 1:].ravel(),
                                 index[1:, 1:].ravel(), index[1:, :-1].ravel()])
    else:
        cells = None

    return ShellModel(
        positions=positions,
        normals=normals,
        areas=areas,
        bonds=np.vstack([x_links, y_links]),
        bond_widths=np.concatenate([x_widths, y_widths]),
        thickness=thickness,
        material=material,
        groups=groups,
        diameter=min(dx, dy) if ny > 1 else dx,
        description=f"plate nx={nx} ny={ny} dx={_fmt(dx)} dy={_fmt(dy)} thickness={_fmt(thickness)}",
        cells=cells,
    )


def cylinder(
    *,
    n_around: int = 39,
    n_along: int = 68,
    length: float = 100e-3,
    outer_diameter: float = 17e-3,
    thickness: float = 0.6e-3,
    material: Material,
    rings: Sequence[float] | None = None,
) -> ShellModel:
    """Thin-walled circular tube along z, base ring at z = 0.

    The shell's mid-surface has radius R = (outer_diameter - thickness) / 2 (tube sizes
    are given by their outer diameter). Node (k, j), k around and j along, sits at
    angle 2 pi k / n_around on ring z = j length / (n_along - 1), index j n_around + k.
    Links join neighbours around (chords, closing the ring) and along. The default
    39 x 68 = 2652 nodes of the paper's tube give nearly square 1.32 x 1.49 mm cells.

    With `rings` (ring heights z_0 = 0 < z_1 < ... < z_{n-1} = length, for example from
    :func:`graded_rings`) the rings sit there instead. Spacings s_j = z_{j+1} - z_j may then
    differ; the tributary rules are the dual cell's, as for the uniform tube and the mesh
    reader: ring j owns the height t_j = (s_{j-1} + s_j) / 2 (s_{-1} = s_{n-1} = 0, so an
    end ring owns half its one spacing), a node's area is arc x t_j and a link around ring
    j has section width t_j; a link along has width arc and rest length s_j. The node
    diameter (rotary inertia, neighbour skin) is the shortest link, min(s_j, arc).
    Equal spacings give the uniform tube (to round-off: j dz against sums of spacings).

    Parameters
    ----------
    n_around : int
        Nodes around a ring, >= 8.
    n_along : int
        Rings, >= 3 (with `rings`: its length).
    length, outer_diameter, thickness : float
        Tube length, outer diameter and wall thickness (m).
    material : Material
        Tube material.
    rings : sequence of float, optional
        Ring heights (m), strictly increasing from 0 to `length`; default uniform.

    Returns
    -------
    ShellModel
        With outward normals and groups ``bottom``/``clamped`` (ring 0) and
        ``top``/``impacted`` (last ring).

    Raises
    ------
    ValueError
        For too few nodes, non-positive sizes or a wall thicker than the radius.
    """
    n_around = _integer("n_around", n_around, 8)
    n_along = _integer("n_along", n_along, 3)
    length = _positive_finite("length", length)
    outer_diameter = _positive_finite("outer_diameter", outer_diameter)
    thickness = _positive_finite("thickness", thickness)
    if thickness >= 0.5 * outer_diameter:
        raise ValueError(f"thickness {thickness!r} must be smaller than the outer radius "
                         f"{0.5 * outer_diameter!r}")
    radius = 0.5 * (outer_diameter - thickness)
    arc = 2.0 * np.pi * radius / n_around
    if rings is None:
        dz = length / (n_along - 1)
        z = np.arange(n_along) * dz
        heights = dz * _edge_weights(n_along)      # each ring's share of the length
        shortest = dz
    else:
        z = np.asarray(rings, dtype=float)
        if z.ndim != 1 or len(z) != n_along:
            raise ValueError(f"rings must hold n_along = {n_along} heights, got shape {z.shape}")
        spacing = np.diff(z)
        if not (np.all(np.isfinite(z)) and z[0] == 0.0 and np.all(spacing > 0.0)
                and abs(z[-1] - length) <= 1e-12 * length):
            raise ValueError(f"rings must increase strictly from 0 to length {length!r}, "
                             f"got {z[0]!r} ... {z[-1]!r} (smallest spacing {spacing.min()!r})")
        z = z.copy()
        z[-1] = length
        spacing = np.diff(z)
        heights = 0.5 * (np.concatenate([[0.0], spacing]) + np.concatenate([spacing, [0.0]]))
        shortest = float(spacing.min())

    k, j = np.meshgrid(np.arange(n_around), np.arange(n_along), indexing="xy")
    k, j = k.ravel(), j.ravel()
    phi = 2.0 * np.pi * k / n_around
    positions = np.column_stack([radius * np.cos(phi), radius * np.sin(phi), z[j]])
    normals = np.column_stack([np.cos(phi), np.sin(phi), np.zeros(k.size)])
    areas = arc * heights[j]

    index, around, along, cells, groups = _ring_lattice(n_around, n_along)
    around_widths = np.repeat(heights, n_around)
    along_widths = np.full(len(along), arc)
    return ShellModel(
        positions=positions,
        normals=normals,
        areas=areas,
        bonds=np.vstack([around, along]),
        bond_widths=np.concatenate([around_widths, along_widths]),
        thickness=thickness,
        material=material,
        groups=groups,
        diameter=min(shortest, arc),
        description=(f"cylinder {n_around}x{n_along} length={_fmt(length)} "
                     f"outer_diameter={_fmt(outer_diameter)} thickness={_fmt(thickness)}"
                     + ("" if rings is None else
                        f" rings graded {_fmt(shortest)}-{_fmt(float(np.diff(z).max()))}")),
        cells=cells,
    )


#: the ring-spacing criterion of :func:`cylinder_layout`: rings at most this many mid-surface
#: radii apart (doc/studies/tube_crush.md: the lattice wrinkles only below ~0.12 R)
RING_SPACING_CRITERION = 0.08
#: fewest nodes around a ring that :func:`cylinder_layout` gives
MIN_AROUND = 16


def cylinder_layout(elements: int, *, length: float = 100e-3, outer_diameter: float = 17e-3,
                    thickness: float = 0.6e-3, criterion: float = RING_SPACING_CRITERION,
                    min_around: int = MIN_AROUND) -> tuple[int, int]:
    """Nodes around and rings along a tube for an element budget: rings first.

    The tube-crush study (doc/studies/tube_crush.md, section 4) found that the lattice
    can fold only when its rings are closer than ~0.12 R (R the mid-surface radius): the
    shortest axisymmetric wave it carries has k <= 2/d_z, and the hoop term of the wrinkle
    energy grows as (d_z/R)^2; the node count around hardly matters. So:

    1. rings: d_z <= `criterion` x R, i.e. at least
       n_min = ceil(length / (criterion R)) + 1 rings;
    2. if the budget gives square cells (n_along = round(sqrt(N length / (2 pi R)))) with
       at least n_min rings, square cells;
    3. otherwise n_min rings' worth of the budget around: n_around = floor(N / n_min)
       (at least `min_around`), then n_along = round(N / n_around) (at least n_min), so
       that n_around x n_along is close to N with the rings no further apart than the
       criterion.

    Below `min_around` x n_min elements the criterion wins and the layout has more
    elements than asked for. For the paper tube (R = 8.2 mm, 100 mm, criterion 0.08:
    n_min = 154): 2652 -> 17 x 156, 5304 -> 34 x 156, 10608 -> 68 x 156, 21216 ->
    105 x 203, 42432 -> 148 x 287.
    """
    elements = _integer("elements", elements, 24)
    length = _positive_finite("length", length)
    radius = 0.5 * (_positive_finite("outer_diameter", outer_diameter)
                    - _positive_finite("thickness", thickness))
    criterion = _positive_finite("criterion", criterion)
    min_around = _integer("min_around", min_around, 8)
    rings_needed = int(np.ceil(length / (criterion * radius) - 1e-9)) + 1
    circumference = 2.0 * np.pi * radius
    square_rings = int(round(np.sqrt(elements * length / circumference)))
    if square_rings >= rings_needed:
        return max(int(round(elements / square_rings)), min_around), square_rings
    n_around = max(elements // rings_needed, min_around)
    return n_around, max(int(round(elements / n_around)), rings_needed)


def graded_rings(*, length: float, fine: float, zone: float, coarse: float,
                 ratio: float = 1.1) -> np.ndarray:
    """Ring heights of a tube graded along its axis: fine at the top (z = length, the
    impacted end), coarser towards the clamp (z = 0).

    From the top: spacings `fine` over the `zone` nearest the top (round(zone / fine)
    of them), then each spacing `ratio` times the one above, up to `coarse`, then equal
    spacings (the rest of the length in round(rest / coarse) equal parts, at least one)
    down to z = 0. A ratio of 1 or coarse = fine gives equal spacings throughout (fine
    everywhere, the rest of the length shared out). Returns the heights in increasing
    order, from 0 to `length` (for :func:`cylinder`'s `rings`).
    """
    length = _positive_finite("length", length)
    fine = _positive_finite("fine", fine)
    zone = _positive_finite("zone", zone)
    coarse = _positive_finite("coarse", coarse)
    if not (np.isfinite(ratio) and ratio >= 1.0):
        raise ValueError(f"ratio must be finite and >= 1, got {ratio!r}")
    if coarse < fine:
        raise ValueError(f"coarse {coarse!r} must be at least fine {fine!r}")
    if zone > length:
        raise ValueError(f"zone {zone!r} must not exceed length {length!r}")
    spacing = [fine] * max(int(round(zone / fine)), 1)
    while ratio > 1.0 and spacing[-1] < coarse and sum(spacing) < length:
        spacing.append(min(spacing[-1] * ratio, coarse))
    rest = length - sum(spacing)
    while rest < 0.5 * spacing[-1] and len(spacing) > 1:     # the top zone overran the tube
        rest += spacing.pop()
    parts = max(int(round(rest / spacing[-1])), 1) if rest > 0 else 0
    spacing += [rest / parts] * parts
    depth = np.concatenate([[0.0], np.cumsum(spacing)])       # distance from the top
    z = length - depth[::-1]
    z[0], z[-1] = 0.0, length
    return z


def square_tube(
    *,
    width: float,
    thickness: float,
    length: float,
    cell: float,
    material: Material,
    cell_along: float | None = None,
) -> ShellModel:
    """Thin-walled square tube along z, b x b x t, base ring at z = 0.

    `width` is the outer width b (as the cylinder's outer diameter): the mid-surface is a
    square of side a = b - t centred on the z axis. Each side is cut into
    m = round(a / cell) cells (at least 2) of s = a / m, and the length into
    round(length / cell_along) cells of dz (`cell_along` defaults to `cell`: nearly
    square cells). Node (k, j), k around (counter-clockwise from the
    corner at (a/2, -a/2), so that the first side faces +x) and j along, has index
    j 4m + k.

    Corners: sharp, with no rounding radius. The corner node line is shared by the two
    faces; each corner node carries half a cell of each face (area s dz, the same as any
    other node), the links around the corner are the faces' own links (width dz, length
    s), the links along the corner line have width s (s/2 on each face), so the
    corner's stiffness is that of the face lattice folded by 90 degrees. The corner
    nodes' normal is the bisector of the two faces' normals; a link's frame takes the
    component of its two nodes' normals orthogonal to it, which for a link leaving the
    corner along a face is that face's normal. A mesh of the same grid read with
    :func:`demshell.mesh.read` gives the same model.

    Parameters
    ----------
    width : float
        Outer width b of the square section (m).
    thickness : float
        Wall thickness t (m), below b / 2.
    length : float
        Tube length (m).
    cell : float
        Target cell size across the faces (m): s = (b - t) / m.
    material : Material
        Tube material.
    cell_along : float, optional
        Target cell size along the tube (m), default `cell`: dz = length / n.

    Returns
    -------
    ShellModel
        With outward normals, quadrilateral cells and groups ``bottom``/``clamped``
        (ring 0), ``top``/``impacted`` (last ring), ``corners`` (the four corner lines)
        and ``all``.

    Raises
    ------
    ValueError
        For non-positive sizes, a wall thicker than b / 2 or a cell too coarse for two
        cells per side and two along.
    """
    width = _positive_finite("width", width)
    thickness = _positive_finite("thickness", thickness)
    length = _positive_finite("length", length)
    cell = _positive_finite("cell", cell)
    cell_along = cell if cell_along is None else _positive_finite("cell_along", cell_along)
    if thickness >= 0.5 * width:
        raise ValueError(f"thickness {thickness!r} must be smaller than half the width {0.5 * width!r}")
    side = width - thickness
    per_side = int(round(side / cell))
    n_along = int(round(length / cell_along)) + 1
    if per_side < 2 or n_along < 3:
        raise ValueError(f"cell {cell!r} (along {cell_along!r}) is too coarse: it gives {per_side} "
                         f"cell(s) per side of {side!r} and {n_along - 1} along {length!r}; at least 2 "
                         "of each are needed")
    s = side / per_side
    dz = length / (n_along - 1)
    n_around = 4 * per_side
    starts = 0.5 * side * np.array([[1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0]])
    directions = np.array([[0.0, 1.0], [-1.0, 0.0], [0.0, -1.0], [1.0, 0.0]])
    face_normals = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    k = np.arange(n_around)
    face, t = k // per_side, k % per_side
    ring = starts[face] + (t * s)[:, None] * directions[face]
    ring_normals = face_normals[face].copy()
    corner = t == 0
    bisector = face_normals[face[corner]] + face_normals[(face[corner] - 1) % 4]
    ring_normals[corner] = bisector / np.linalg.norm(bisector, axis=1)[:, None]

    j = np.repeat(np.arange(n_along), n_around)
    positions = np.column_stack([np.tile(ring, (n_along, 1)), j * dz])
    normals = np.column_stack([np.tile(ring_normals, (n_along, 1)), np.zeros(j.size)])
    wz = _edge_weights(n_along)
    areas = s * dz * wz[j]

    index, around, along, cells, groups = _ring_lattice(n_around, n_along)
    around_widths = np.repeat(dz * wz, n_around)
    along_widths = np.full(len(along), s)
    groups["corners"] = index[:, corner].ravel().copy()
    return ShellModel(
        positions=positions,
        normals=normals,
        areas=areas,
        bonds=np.vstack([around, along]),
        bond_widths=np.concatenate([around_widths, along_widths]),
        thickness=thickness,
        material=material,
        groups=groups,
        diameter=min(dz, s),
        description=(f"square_tube {n_around}x{n_along} width={_fmt(width)} "
                     f"thickness={_fmt(thickness)} length={_fmt(length)}"),
        cells=cells,
    )


def _ring_lattice(n_around: int, n_along: int):
    """Connectivity of a closed tube of rings, node (k, j) = j n_around + k: the node
    index grid (n_along x n_around), links around (each ring closed, pairs sorted) and
    along, the quadrilateral cells, and the groups bottom = clamped (ring 0), top =
    impacted (the last ring) and all."""
    index = np.arange(n_around * n_along).reshape(n_along, n_around)
    after = np.roll(index, -1, axis=1)          # each node's neighbour around its ring
    around = np.sort(np.column_stack([index.ravel(), after.ravel()]), axis=1)
    along = np.column_stack([index[:-1, :].ravel(), index[1:, :].ravel()])
    cells = np.column_stack([index[:-1, :].ravel(), after[:-1, :].ravel(), after[1:, :].ravel(),
                             index[1:, :].ravel()])
    groups = {
        "bottom": index[0].copy(), "clamped": index[0].copy(),
        "top": index[-1].copy(), "impacted": index[-1].copy(),
        "all": index.ravel().copy(),
    }
    return index, around, along, cells, groups


def _edge_weights(n: int) -> np.ndarray:
    w = np.ones(n)
    w[[0, -1]] = 0.5
    return w
