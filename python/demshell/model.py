"""The shell model: nodes (positions, normals, tributary areas, masses), the bonds that
join them (section widths, thickness, material, own normals) and named node groups.

:class:`ShellModel` is what the generators (:mod:`demshell.generate`), the mesh reader
(:mod:`demshell.mesh`) and the aircraft builder make, and what :mod:`demshell.lammps_input`
writes as a LAMMPS data file and deck.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ALUMINIUM_A2024_T4", "ALUMINIUM_A6063_T6", "Material", "ShellModel"]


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
    edge_strips : bool, optional
        Put each link's strip at its centroid (:attr:`section_offsets`, from `cells`): on a
        free edge half the link's width inside, between cells of different size off
        centre. Exact in-plane bending of the sections free edges bound, but loads and
        masses on edge nodes then act off their strips' lines (README, Curved shells,
        edge strips). Default False: every strip lumped on its link, as the paper's lattice.
    bond_offsets : numpy.ndarray, optional
        (M,) centroid of each bond's strip along e2 = e3 x e1 of its frame (m;
        ``bond_coeff ... offset``), e1 pointing from the bond's first node to its second
        and e3 the section normal made orthogonal to e1; at most half the bond's width in
        magnitude. Given, it replaces the centroids `edge_strips` finds from `cells`.
        Bonds of different offsets get different bond types.
    cell_coupling : {"lumped", "consistent"}, optional
        How a quadrilateral cell's membrane strain is integrated across it between its two
        opposite links (``bond_coeff ... cells``): ``"lumped"`` (default, the paper's
        lattice) puts each half cell on its nearer link; ``"consistent"`` integrates the
        strain linearly across the cell, as a linear element does (exact for linear strain
        fields across a section, uniform states unchanged; elastic bonds without fracture
        only; an alternative to `edge_strips`). The bond style finds the cells from the
        bond graph.
    drilling : float, optional
        With ``cell_coupling="consistent"``: the share of each link's own in-plane bending
        spring E h db^3 / (12 d0) kept (``bond_coeff ... drilling``), 0 < drilling <= 1.
        The cells carry the strip's in-plane bending themselves, so the full spring (the
        default 1) counts it twice; a small share (for example 0.01) stays as a drilling
        stiffness. Every link must then lie in one or two cells (README, Curved shells).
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
    edge_strips: bool = False
    bond_offsets: np.ndarray | None = None
    cell_coupling: str = "lumped"
    drilling: float = 1.0

    def __post_init__(self) -> None:
        if self.cell_coupling not in ("lumped", "consistent"):
            raise ValueError(f"cell_coupling must be 'lumped' or 'consistent', got {self.cell_coupling!r}")
        if not (isinstance(self.drilling, (int, float)) and 0.0 < self.drilling <= 1.0):
            raise ValueError(f"drilling must be a number > 0 and <= 1, got {self.drilling!r}")
        if self.drilling != 1.0 and self.cell_coupling != "consistent":
            raise ValueError(f"drilling {self.drilling!r} needs cell_coupling='consistent' (with lumped "
                             "cells the link's in-plane bending spring is its strip's, which nothing else carries)")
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
        if self.bond_offsets is not None:
            self.bond_offsets = self._per_item("bond_offsets", self.bond_offsets, (m,), 0.0)
            beyond = ~(np.abs(self.bond_offsets) <= 0.5 * self.bond_widths)
            if np.any(beyond):
                k = int(np.flatnonzero(beyond)[0])
                raise ValueError(f"bond_offsets[{k}] = {float(self.bond_offsets[k])!r} must be finite and "
                                 f"at most half the bond's width {float(self.bond_widths[k])!r} in magnitude")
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
    def section_offsets(self) -> np.ndarray:
        """(M,) centroid of each bond's strip along its e2 (m): `bond_offsets`; else, with
        `edge_strips` and `cells`, the centroids of :func:`strip_offsets`; else 0."""
        if self.bond_offsets is not None:
            return self.bond_offsets
        if self.edge_strips and self.cells is not None and len(self.bonds):
            return strip_offsets(self.positions, self.normals, self.bonds, self.cells, self.bond_widths)
        return np.zeros(len(self.bonds))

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


def strip_offsets(positions: np.ndarray, normals: np.ndarray, bonds: np.ndarray,
                  cells: np.ndarray, widths: np.ndarray) -> np.ndarray:
    """Centroids of the links' strips off the links (:attr:`ShellModel.bond_offsets`).

    A link represents the strip from the middle of each cell it bounds to the link. On a
    free edge that strip lies to one side, its centroid half the link's width inside;
    between cells of different size it is lopsided. Lumped on the link, the strip's
    normal force would act at the link, which on a free edge overstates the first and
    second moments of every section the edge bounds (the trapezoidal rule over the
    nodes, where centred strips with their in-plane bending are exact).

    Each cell the link bounds contributes the half strip from the link to the cell's
    centre, of signed width s = (centre - link's midpoint) . e2 in the link's frame (e1
    from its first node to its second, e3 the nodes' mean normal made orthogonal to e1,
    e2 = e3 x e1), with its centroid at s / 2. A link of two cells gets the centroid of
    its two half strips (0 between equal cells), limited to half its width; a link of one
    cell (a free edge) half its width on the cell's side. Links of more than two cells
    (T-joints, whose strips lie in different planes) and of none keep 0.

    Parameters
    ----------
    positions, normals : numpy.ndarray
        (N, 3) node coordinates and unit normals.
    bonds : numpy.ndarray
        (M, 2) node indices of each link, first < second.
    cells : numpy.ndarray
        (K, 4) node indices of the quadrilateral cells, in order around each cell.
    widths : numpy.ndarray
        (M,) width of each link's strip.

    Returns
    -------
    numpy.ndarray
        (M,) signed centroid along e2 of each link's strip.
    """
    positions = np.asarray(positions, dtype=float)
    normals = np.asarray(normals, dtype=float)
    bonds = np.asarray(bonds, dtype=np.int64)
    cells = np.asarray(cells, dtype=np.int64)
    widths = np.asarray(widths, dtype=float)
    i, j = bonds[:, 0], bonds[:, 1]
    e1 = positions[j] - positions[i]
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    n = normals[i] + normals[j]
    e3 = n - np.sum(n * e1, axis=1)[:, None] * e1
    e3 /= np.linalg.norm(e3, axis=1)[:, None]
    e2 = np.cross(e3, e1)
    # every cell side as a sorted node pair, matched to the links
    sides = np.stack([cells, np.roll(cells, -1, axis=1)], axis=2).reshape(-1, 2)
    sides = np.sort(sides, axis=1)
    owner = np.repeat(np.arange(len(cells)), 4)
    n_nodes = len(positions)
    link_key = i * n_nodes + j
    side_key = sides[:, 0] * n_nodes + sides[:, 1]
    order = np.argsort(link_key)
    found = np.searchsorted(link_key[order], side_key)
    found = np.minimum(found, len(order) - 1)
    matched = link_key[order][found] == side_key
    link_of_side = order[found[matched]]
    centres = positions[cells].mean(axis=1)
    middle = 0.5 * (positions[i] + positions[j])
    s = np.sum((centres[owner[matched]] - middle[link_of_side]) * e2[link_of_side], axis=1)
    count = np.bincount(link_of_side, minlength=len(bonds))
    area = np.bincount(link_of_side, weights=np.abs(s), minlength=len(bonds))
    moment = np.bincount(link_of_side, weights=0.5 * s * np.abs(s), minlength=len(bonds))
    offsets = np.zeros(len(bonds))
    inner = (count == 2) & (area > 0.0)
    offsets[inner] = moment[inner] / area[inner]
    offsets = np.clip(offsets, -0.5 * widths, 0.5 * widths)
    # centred strips at 0 (the cell centres' rounding, not geometry: one bond type)
    offsets[np.abs(offsets) <= _OFFSET_ROUNDING * widths] = 0.0
    # a free edge's half strip: its centroid half the link's width inside, exactly
    edge = (count == 1) & (area > 0.0)
    offsets[edge] = 0.5 * widths[edge] * np.sign(moment[edge])
    return offsets


#: relative to a link's width, centroid offsets this close to 0 are 0
_OFFSET_ROUNDING = 1e-9
