"""Generate bonded-DEM thin-shell models and write them as LAMMPS input.

A shell is a single layer of particles on a grid; neighbouring particles are
joined by bonds that carry the membrane and bending stiffness of the strip of
shell they represent (``bond_style dem/shell``).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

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

# Group lines are split with ``&`` continuations after this many IDs/ranges to
# keep large decks readable.
_GROUP_ITEMS_PER_LINE = 20


def _fmt(x: float) -> str:
    """Shortest text that reads back to exactly the same double."""
    return repr(float(x))


def _positive_finite(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    x = float(value)
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return x


def _integer(name: str, value: object, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value!r}")
    return int(value)


def _check_positive_array(name: str, values: np.ndarray) -> None:
    bad = ~(np.isfinite(values) & (values > 0.0))
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ValueError(f"{name} must be finite and > 0, got {float(values[k])!r} at index {k}")


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic shell material.

    Parameters
    ----------
    E : float
        Young's modulus (Pa), > 0.
    nu : float
        Poisson ratio, in the open interval (-1, 0.5).
    rho : float
        Density (kg/m^3), > 0.
    """

    E: float
    nu: float
    rho: float

    def __post_init__(self) -> None:
        _positive_finite("E", self.E)
        _positive_finite("rho", self.rho)
        if isinstance(self.nu, bool) or not isinstance(self.nu, numbers.Real):
            raise ValueError(f"nu must be a real number, got {self.nu!r}")
        if not -1.0 < float(self.nu) < 0.5:
            raise ValueError(f"nu must be in the open interval (-1, 0.5), got {self.nu!r}")


ALUMINIUM_A6063_T6 = Material(E=69.7e9, nu=0.3, rho=2690.0)
ALUMINIUM_A2024_T4 = Material(E=70.3e9, nu=0.345, rho=2700.0)


@dataclass(eq=False)
class ShellModel:
    """A shell discretised as bonded nodes.

    Parameters
    ----------
    positions : numpy.ndarray
        (N, 3) node coordinates (m).
    normals : numpy.ndarray
        (N, 3) unit shell normals.
    areas : numpy.ndarray
        (N,) tributary shell area of each node (m^2).
    bonds : numpy.ndarray
        (M, 2) 0-based node indices of each bond, first index < second.
    bond_widths : numpy.ndarray
        (M,) section width of the shell strip each bond represents (m).
    thickness : float
        Shell thickness (m).
    material : Material
        Shell material.
    groups : dict of str to numpy.ndarray
        Named sets of 0-based node indices.
    diameter : float, optional
        Contact diameter of every node (m); defaults to the shortest bond.
    description : str, optional
        One-line description written into the generated files.
    density_factors : numpy.ndarray, optional
        (N,) factor on the material density of each node's tile (mass corrections
        for structure the skin-only model leaves out); default 1.
    stiffness_factors : numpy.ndarray, optional
        (M,) factor on Young's modulus of each bond (stiffness corrections,
        reinforcements); default 1.
    bond_normals : numpy.ndarray, optional
        (M, 3) shell normal of each bond's own section, for links whose strip is not
        part of the surface the node normals describe (webs joining two skins); a zero
        row, the default, takes the normal from the bond's two nodes.
    bond_thickness : numpy.ndarray, optional
        (M,) shell thickness of each bond's strip (m), for models of several parts;
        default `thickness` for every bond. Bonds of different thickness get different
        bond types.
    materials : sequence of Material, optional
        Materials that `bond_material` indexes; default ``(material,)``. Entry 0 should
        be `material`, the model's main one.
    bond_material : numpy.ndarray, optional
        (M,) index into `materials` of each bond's material; default 0. Bonds of
        different materials get different bond types.
    node_masses : numpy.ndarray, optional
        (N,) mass of each node (kg) before `density_factors`; default
        ``material.rho * areas * thickness``. Meshes of several parts give each node the
        sum of rho h A / 4 over its elements.
    cells : numpy.ndarray, optional
        (K, 4) 0-based node indices of the quadrilateral cells the links were made from,
        in the order that gives the shell normal (for VTK output); none by default.
    """

    positions: np.ndarray
    normals: np.ndarray
    areas: np.ndarray
    bonds: np.ndarray
    bond_widths: np.ndarray
    thickness: float
    material: Material
    groups: dict[str, np.ndarray] = field(default_factory=dict)
    diameter: float | None = None
    description: str = ""
    density_factors: np.ndarray | None = None
    stiffness_factors: np.ndarray | None = None
    bond_normals: np.ndarray | None = None
    bond_thickness: np.ndarray | None = None
    materials: Sequence[Material] = ()
    bond_material: np.ndarray | None = None
    node_masses: np.ndarray | None = None
    cells: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.positions = np.asarray(self.positions, dtype=float)
        self.normals = np.asarray(self.normals, dtype=float)
        self.areas = np.asarray(self.areas, dtype=float)
        self.bonds = np.asarray(self.bonds, dtype=np.int64)
        if self.bonds.size == 0:
            self.bonds = self.bonds.reshape(0, 2)
        self.bond_widths = np.asarray(self.bond_widths, dtype=float)
        if self.positions.ndim != 2 or self.positions.shape[1] != 3 or self.positions.shape[0] == 0:
            raise ValueError(f"positions must have shape (N, 3) with N >= 1, got {self.positions.shape}")
        n = self.positions.shape[0]
        if not np.all(np.isfinite(self.positions)):
            raise ValueError("positions must be finite")
        if self.normals.shape != (n, 3):
            raise ValueError(f"normals must have shape ({n}, 3), got {self.normals.shape}")
        if not np.allclose(np.linalg.norm(self.normals, axis=1), 1.0, rtol=0.0, atol=1e-9):
            raise ValueError("normals must be unit vectors")
        if self.areas.shape != (n,):
            raise ValueError(f"areas must have shape ({n},), got {self.areas.shape}")
        _check_positive_array("areas", self.areas)
        if self.bonds.ndim != 2 or self.bonds.shape[1] != 2:
            raise ValueError(f"bonds must have shape (M, 2), got {self.bonds.shape}")
        m = self.bonds.shape[0]
        if m and not (np.all(self.bonds[:, 0] < self.bonds[:, 1])
                      and self.bonds.min() >= 0 and self.bonds.max() < n):
            raise ValueError(f"bonds must be pairs (i, j) with 0 <= i < j < {n}")
        if self.bond_widths.shape != (m,):
            raise ValueError(f"bond_widths must have shape ({m},), got {self.bond_widths.shape}")
        _check_positive_array("bond_widths", self.bond_widths)
        self.density_factors = self._per_item("density_factors", self.density_factors, (n,), 1.0)
        _check_positive_array("density_factors", self.density_factors)
        self.stiffness_factors = self._per_item("stiffness_factors", self.stiffness_factors, (m,), 1.0)
        _check_positive_array("stiffness_factors", self.stiffness_factors)
        self.bond_normals = self._per_item("bond_normals", self.bond_normals, (m, 3), 0.0)
        lengths = np.linalg.norm(self.bond_normals, axis=1)
        own = lengths > 0.0
        if not np.all(np.isfinite(self.bond_normals)) or not np.allclose(lengths[own], 1.0, rtol=0.0, atol=1e-9):
            raise ValueError("bond_normals rows must be unit vectors or zero (normal from the nodes)")
        self.thickness = _positive_finite("thickness", self.thickness)
        if not isinstance(self.material, Material):
            raise ValueError(f"material must be a Material, got {self.material!r}")
        # the per-bond and per-material fields stay None (or empty) unless given, so that
        # dataclasses.replace with other bonds or another material keeps a valid model
        if self.bond_thickness is not None:
            self.bond_thickness = self._per_item("bond_thickness", self.bond_thickness, (m,), 0.0)
            _check_positive_array("bond_thickness", self.bond_thickness)
        self.materials = tuple(self.materials)
        for k, material in enumerate(self.materials):
            if not isinstance(material, Material):
                raise ValueError(f"materials[{k}] must be a Material, got {material!r}")
        if self.bond_material is not None:
            index = np.asarray(self.bond_material)
            if index.shape != (m,) or (m and not np.issubdtype(index.dtype, np.integer)):
                raise ValueError(f"bond_material must be ({m},) integers, got shape {index.shape} "
                                 f"of {index.dtype}")
            index = index.astype(np.int64)
            if m and (index.min() < 0 or index.max() >= len(self.material_table)):
                raise ValueError(f"bond_material indices must lie in 0..{len(self.material_table) - 1} "
                                 f"(one per entry of materials), got {int(index.max())}")
            self.bond_material = index
        if self.node_masses is not None:
            self.node_masses = self._per_item("node_masses", self.node_masses, (n,), 0.0)
            _check_positive_array("node_masses", self.node_masses)
        if self.cells is not None:
            cells = np.asarray(self.cells, dtype=np.int64)
            if cells.ndim != 2 or cells.shape[1] != 4 or (cells.size and (cells.min() < 0 or cells.max() >= n)):
                raise ValueError(f"cells must be (K, 4) node indices in 0..{n - 1}, got shape {cells.shape}")
            self.cells = cells
        groups = {}
        for name, ids in self.groups.items():
            ids = np.asarray(ids, dtype=np.int64).ravel()
            if ids.size and (ids.min() < 0 or ids.max() >= n):
                raise ValueError(f"group {name!r} holds indices outside 0..{n - 1}")
            groups[name] = ids
        self.groups = groups
        if self.diameter is None:
            if m == 0:
                raise ValueError("diameter must be given for a model without bonds")
            self.diameter = float(self.bond_lengths.min())
        self.diameter = _positive_finite("diameter", self.diameter)

    @staticmethod
    def _per_item(name: str, values: object, shape: tuple[int, ...], default: float) -> np.ndarray:
        if values is None:
            return np.full(shape, default)
        values = np.asarray(values, dtype=float)
        if values.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got {values.shape}")
        return values

    @property
    def masses(self) -> np.ndarray:
        """(N,) mass of the shell tile carried by each node (kg)."""
        if self.node_masses is not None:
            return self.node_masses * self.density_factors
        return self.material.rho * self.density_factors * self.areas * self.thickness

    @property
    def material_table(self) -> tuple[Material, ...]:
        """The materials that :attr:`material_index` indexes: `materials`, or ``(material,)``."""
        return self.materials or (self.material,)

    @property
    def material_index(self) -> np.ndarray:
        """(M,) index into :attr:`material_table` of each bond's material."""
        if self.bond_material is None:
            return np.zeros(len(self.bonds), dtype=np.int64)
        return self.bond_material

    @property
    def section_thickness(self) -> np.ndarray:
        """(M,) shell thickness of each bond (m): `bond_thickness`, or `thickness`."""
        if self.bond_thickness is None:
            return np.full(len(self.bonds), self.thickness)
        return self.bond_thickness

    @property
    def bond_E(self) -> np.ndarray:
        """(M,) Young's modulus of each bond (Pa), its stiffness factor included."""
        return np.array([m.E for m in self.material_table])[self.material_index] * self.stiffness_factors

    @property
    def bond_nu(self) -> np.ndarray:
        """(M,) Poisson ratio of each bond's material."""
        return np.array([m.nu for m in self.material_table])[self.material_index]

    @property
    def bond_lengths(self) -> np.ndarray:
        """(M,) rest length of each bond (m)."""
        return np.linalg.norm(self.positions[self.bonds[:, 1]] - self.positions[self.bonds[:, 0]], axis=1)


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


class BondType(NamedTuple):
    """One bond type of a written model: the section and stiffness its bonds share."""

    type: int
    width: float                                  # section width (m)
    stiffness_factor: float = 1.0                 # factor on Young's modulus
    normal: tuple[float, float, float] | None = None  # own section normal, or from the nodes
    thickness: float | None = None                # shell thickness (m); None: the model's
    material: int = 0                             # index into the model's materials


def _bond_type_table(model: ShellModel, tolerance: float) -> tuple[np.ndarray, list[BondType]]:
    """Assign one bond type per distinct (width, stiffness factor, own normal, thickness,
    material).

    Bonds are grouped by exact stiffness factor, normal, thickness and material first
    (a model of one thickness and material gets the types it had before these existed);
    within a group,
    widths within `tolerance` (relative) of the smallest width of a type join that
    type. Comparing against the type's first width, not the previous one, stops
    slowly drifting widths from chaining into one type. Types are numbered by
    group, then by increasing width.
    """
    widths = model.bond_widths
    keys = np.column_stack([model.stiffness_factors, model.bond_normals, model.section_thickness,
                            model.material_index.astype(float)])
    groups, group_of = np.unique(keys, axis=0, return_inverse=True)
    types = np.empty(widths.size, dtype=np.int64)
    table: list[BondType] = []
    for g, key in enumerate(groups):
        normal = tuple(float(c) for c in key[1:4]) if np.any(key[1:4]) else None
        members = np.flatnonzero(group_of.ravel() == g)
        first = len(table)
        for k in members[np.argsort(widths[members], kind="stable")]:
            w = float(widths[k])
            if len(table) == first or w - table[-1].width > tolerance * w:
                table.append(BondType(len(table) + 1, w, float(key[0]), normal, float(key[4]), int(key[5])))
            types[k] = table[-1].type
    return types, table


def write_data(model: ShellModel, path: str | Path, *, bond_type_tolerance: float = 1e-9) -> dict:
    """Write `model` as a LAMMPS data file for ``atom_style bpm/sphere``.

    Besides the Atoms and Bonds sections the file has a ``Normals`` section
    for ``fix ID all property/atom d2_normal 3 ghost yes`` read with
    ``read_data FILE fix ID NULL Normals``.

    Parameters
    ----------
    model : ShellModel
        Model to write.
    path : str or pathlib.Path
        Output file.
    bond_type_tolerance : float, optional
        Relative tolerance under which bond widths share a bond type.

    Returns
    -------
    dict
        ``bond_types``: list of :class:`BondType`, ``natoms`` and ``nbonds``.

    Raises
    ------
    ValueError
        If `bond_type_tolerance` is negative or not finite.
    """
    if not (math.isfinite(bond_type_tolerance) and bond_type_tolerance >= 0.0):
        raise ValueError(f"bond_type_tolerance must be finite and >= 0, got {bond_type_tolerance!r}")
    types, table = _bond_type_table(model, bond_type_tolerance)
    natoms, nbonds = model.positions.shape[0], model.bonds.shape[0]
    sections = [
        _data_header(model, natoms, nbonds, len(table)),
        _atoms_section(model),
        _bonds_section(model, types),
        _normals_section(model),
    ]
    Path(path).write_text("\n".join(sections))
    return {"bond_types": table, "natoms": natoms, "nbonds": nbonds}


#: end of a data file's first line: how to read its Normals section (without it LAMMPS
#: says only "Unknown identifier in data file: Normals")
_DATA_FILE_NOTE = ("; read with 'fix normals all property/atom d2_normal 3 ghost yes' then "
                   "'read_data FILE fix normals NULL Normals'")


def _data_header(model: ShellModel, natoms: int, nbonds: int, nbond_types: int) -> str:
    # Padding leaves room for the shell to deflect and gives a non-zero z
    # extent to a flat plate.
    pad = 2.0 * model.diameter + model.thickness
    lo = model.positions.min(axis=0) - pad
    hi = model.positions.max(axis=0) + pad
    lines = [
        f"LAMMPS data file: demshell {model.description}".rstrip() + _DATA_FILE_NOTE,
        "",
        f"{natoms} atoms",
        f"{nbonds} bonds",
        "1 atom types",
        f"{nbond_types} bond types",
        "",
    ]
    lines += [f"{_fmt(lo[k])} {_fmt(hi[k])} {a}lo {a}hi" for k, a in enumerate("xyz")]
    return "\n".join(lines) + "\n"


def _atoms_section(model: ShellModel) -> str:
    # LAMMPS sets the mass to density*(pi/6)*d^3, so the density column is
    # chosen to give each particle the mass of its shell tile.
    d = model.diameter
    densities = model.masses / (math.pi / 6.0 * d**3)
    lines = ["Atoms # bpm/sphere", ""]
    lines += [
        f"{k + 1} 1 1 {_fmt(d)} {_fmt(rho)} {_fmt(x)} {_fmt(y)} {_fmt(z)}"
        for k, (rho, (x, y, z)) in enumerate(zip(densities, model.positions))
    ]
    return "\n".join(lines) + "\n"


def _bonds_section(model: ShellModel, types: np.ndarray) -> str:
    lines = ["Bonds", ""]
    lines += [f"{k + 1} {t} {a + 1} {b + 1}" for k, (t, (a, b)) in enumerate(zip(types, model.bonds))]
    return "\n".join(lines) + "\n"


def _normals_section(model: ShellModel) -> str:
    lines = ["Normals", ""]
    lines += [f"{k + 1} {_fmt(a)} {_fmt(b)} {_fmt(c)}" for k, (a, b, c) in enumerate(model.normals)]
    return "\n".join(lines) + "\n"


def write_deck(
    model: ShellModel,
    path: str | Path,
    *,
    data_file: str | Path,
    bond_types: Iterable[BondType],
    run_block: str = "",
    header: str = "",
    style_options: str = "",
    coeff_suffix: Callable[[BondType], str] | None = None,
    setup_comment: str = "",
) -> None:
    """Write a LAMMPS input deck that reads `model` and defines its bonds.

    The deck ends after the group definitions, `header` and `run_block`, so
    a run section can be appended.

    Parameters
    ----------
    model : ShellModel
        Model the data file was written from.
    path : str or pathlib.Path
        Output file.
    data_file : str or pathlib.Path
        Data file path as LAMMPS should open it (relative to its working
        directory).
    bond_types : iterable of BondType
        As returned in ``write_data(...)["bond_types"]``.
    run_block : str, optional
        Commands appended at the end of the deck.
    header : str, optional
        Commands inserted after the group definitions, before `run_block`.
    style_options : str, optional
        Keywords appended to ``bond_style dem/shell`` (e.g. ``" timestep_limit warn"``).
    coeff_suffix : callable, optional
        Called with each :class:`BondType`; its text is appended to that type's
        ``bond_coeff`` line (a plastic law, fracture, damping).
    setup_comment : str, optional
        Comment lines (each starting with ``#``) written after the deck's first line.

    Raises
    ------
    ValueError
        If a group name is not a valid LAMMPS group ID or a group is empty.
    """
    parts = [
        _setup_block(model, data_file, setup_comment),
        _bond_block(model, bond_types, style_options, coeff_suffix),
        _group_block(model),
    ]
    parts += [_ensure_newline(text) for text in (header, run_block) if text]
    Path(path).write_text("\n".join(parts))


def _ensure_newline(text: str) -> str:
    return text if text.endswith("\n") else text + "\n"


def _setup_block(model: ShellModel, data_file: str | Path, comment: str = "") -> str:
    # Ghost atoms must reach the far end of every bond, with margin for
    # stretching; LAMMPS has no pair cutoff here to size the ghost shell.
    cutoff = 3.0 * float(model.bond_lengths.max(initial=model.diameter))
    data = str(data_file)
    if any(c.isspace() for c in data):
        data = f'"{data}"'
    return "\n".join([
        f"# demshell deck: {model.description}".rstrip(),
        *([comment.rstrip("\n")] if comment else []),
        "units           si",
        "dimension       3",
        "boundary        s s s",
        "atom_style      bpm/sphere",
        "newton          on off",
        f"comm_modify     vel yes cutoff {_fmt(cutoff)}",
        f"neighbor        {_fmt(0.5 * model.diameter)} bin",
        "neigh_modify    every 1 delay 0 check yes",
        "fix             normals all property/atom d2_normal 3 ghost yes",
        f"read_data       {data} fix normals NULL Normals",
    ]) + "\n"


def _bond_block(model: ShellModel, bond_types: Iterable[BondType], style_options: str = "",
                coeff_suffix: Callable[[BondType], str] | None = None) -> str:
    lines = [f"bond_style      dem/shell{style_options}".rstrip()]
    for bond_type in bond_types:
        t = BondType(*bond_type)
        m = model.material_table[t.material]
        thickness = model.thickness if t.thickness is None else t.thickness
        line = (f"bond_coeff      {t.type} {_fmt(m.E * t.stiffness_factor)} {_fmt(m.nu)} "
                f"{_fmt(thickness)} {_fmt(t.width)}")
        if t.normal is not None:
            line += " normal " + " ".join(_fmt(c) for c in t.normal)
        if coeff_suffix is not None:
            line += coeff_suffix(t)
        lines.append(line)
    return "\n".join(lines) + "\n"


def _group_block(model: ShellModel) -> str:
    lines = []
    for name, ids in model.groups.items():
        if name == "all":
            continue  # LAMMPS predefines group all
        if not name or not all(c.isalnum() or c == "_" for c in name):
            raise ValueError(f"group name {name!r} must be non-empty letters, digits or underscores")
        if ids.size == 0:
            raise ValueError(f"group {name!r} is empty; LAMMPS cannot define an empty id group")
        tokens = _id_ranges(ids + 1)
        chunks = [" ".join(tokens[k:k + _GROUP_ITEMS_PER_LINE])
                  for k in range(0, len(tokens), _GROUP_ITEMS_PER_LINE)]
        lines.append(f"group           {name} id " + " &\n    ".join(chunks))
    return "\n".join(lines) + "\n" if lines else ""


def _id_ranges(ids: np.ndarray) -> list[str]:
    """Compress atom IDs into LAMMPS ``A:B`` / ``A:B:C`` range tokens.

    Runs of three or more equally spaced IDs become one token (strided runs
    cover the plate's columns); other IDs stay single.
    """
    ids = np.unique(ids)
    tokens = []
    k = 0
    while k < ids.size:
        end = k  # index of the last ID of the run starting at k
        if k + 1 < ids.size:
            step = ids[k + 1] - ids[k]
            end = k + 1
            while end + 1 < ids.size and ids[end + 1] - ids[end] == step:
                end += 1
        if end - k >= 2:
            tokens.append(f"{ids[k]}:{ids[end]}" if step == 1 else f"{ids[k]}:{ids[end]}:{step}")
            k = end + 1
        else:
            tokens.append(str(ids[k]))
            k += 1
    return tokens
