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
) -> ShellModel:
    """Thin-walled circular tube along z, base ring at z = 0.

    The shell's mid-surface has radius R = (outer_diameter - thickness) / 2 (tube sizes
    are given by their outer diameter). Node (k, j), k around and j along, sits at
    angle 2 pi k / n_around on ring z = j length / (n_along - 1), index j n_around + k.
    Links join neighbours around (chords, closing the ring) and along. The default
    39 x 68 = 2652 nodes of the paper's tube give nearly square 1.32 x 1.49 mm cells.

    Parameters
    ----------
    n_around : int
        Nodes around a ring, >= 8.
    n_along : int
        Rings, >= 3.
    length, outer_diameter, thickness : float
        Tube length, outer diameter and wall thickness (m).
    material : Material
        Tube material.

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
    dz = length / (n_along - 1)
    arc = 2.0 * np.pi * radius / n_around

    k, j = np.meshgrid(np.arange(n_around), np.arange(n_along), indexing="xy")
    k, j = k.ravel(), j.ravel()
    phi = 2.0 * np.pi * k / n_around
    positions = np.column_stack([radius * np.cos(phi), radius * np.sin(phi), j * dz])
    normals = np.column_stack([np.cos(phi), np.sin(phi), np.zeros(k.size)])
    wz = _edge_weights(n_along)
    areas = arc * dz * wz[j]

    index = np.arange(n_around * n_along).reshape(n_along, n_around)
    around = np.column_stack([index.ravel(), np.roll(index, -1, axis=1).ravel()])
    around = np.sort(around, axis=1)
    around_widths = np.repeat(dz * wz, n_around)
    along = np.column_stack([index[:-1, :].ravel(), index[1:, :].ravel()])
    along_widths = np.full(len(along), arc)

    groups = {
        "bottom": index[0].copy(), "clamped": index[0].copy(),
        "top": index[-1].copy(), "impacted": index[-1].copy(),
        "all": index.ravel().copy(),
    }
    return ShellModel(
        positions=positions,
        normals=normals,
        areas=areas,
        bonds=np.vstack([around, along]),
        bond_widths=np.concatenate([around_widths, along_widths]),
        thickness=thickness,
        material=material,
        groups=groups,
        diameter=min(dz, arc),
        description=(f"cylinder {n_around}x{n_along} length={_fmt(length)} "
                     f"outer_diameter={_fmt(outer_diameter)} thickness={_fmt(thickness)}"),
        cells=np.column_stack([index[:-1, :].ravel(), np.roll(index, -1, axis=1)[:-1, :].ravel(),
                               np.roll(index, -1, axis=1)[1:, :].ravel(), index[1:, :].ravel()]),
    )


def square_tube(
    *,
    width: float,
    thickness: float,
    length: float,
    cell: float,
    material: Material,
) -> ShellModel:
    """Thin-walled square tube along z, b x b x t, base ring at z = 0.

    `width` is the outer width b (as the cylinder's outer diameter): the mid-surface is a
    square of side a = b - t centred on the z axis. Each side is cut into
    m = round(a / cell) cells (at least 2) of s = a / m, and the length into
    round(length / cell) cells of dz. Node (k, j), k around (counter-clockwise from the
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
        Target cell size (m); the cells are s = (b - t) / m around and length / n along.
    material : Material
        Tube material.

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
    if thickness >= 0.5 * width:
        raise ValueError(f"thickness {thickness!r} must be smaller than half the width {0.5 * width!r}")
    side = width - thickness
    per_side = int(round(side / cell))
    n_along = int(round(length / cell)) + 1
    if per_side < 2 or n_along < 3:
        raise ValueError(f"cell {cell!r} is too coarse: it gives {per_side} cell(s) per side of "
                         f"{side!r} and {n_along - 1} along {length!r}; at least 2 of each are needed")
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

    index = np.arange(n_around * n_along).reshape(n_along, n_around)
    around = np.sort(np.column_stack([index.ravel(), np.roll(index, -1, axis=1).ravel()]), axis=1)
    around_widths = np.repeat(dz * wz, n_around)
    along = np.column_stack([index[:-1, :].ravel(), index[1:, :].ravel()])
    along_widths = np.full(len(along), s)
    cells = np.column_stack([index[:-1, :].ravel(), np.roll(index, -1, axis=1)[:-1, :].ravel(),
                             np.roll(index, -1, axis=1)[1:, :].ravel(), index[1:, :].ravel()])
    groups = {
        "bottom": index[0].copy(), "clamped": index[0].copy(),
        "top": index[-1].copy(), "impacted": index[-1].copy(),
        "corners": index[:, corner].ravel().copy(),
        "all": index.ravel().copy(),
    }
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


def _edge_weights(n: int) -> np.ndarray:
    w = np.ones(n)
    w[[0, -1]] = 0.5
    return w
