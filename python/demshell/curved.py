"""Curved-shell lattices for the classical benchmarks: a cylindrical roof, a hemisphere
with a hole, a ring.

Every generator builds a structured grid on the curved mid-surface the way
:func:`demshell.generate.cylinder` does: nodes on the surface, links as straight chords
between neighbours, outward unit normals, tributary areas of the surface (not of the
chords' polygon) and, for each link, the section width Δb that is the cell size across
the link measured along the surface (half of it on a free edge).
"""

from __future__ import annotations

import math

import numpy as np

from .generate import _edge_weights
from .model import Material, ShellModel, _fmt, _integer, _positive_finite

__all__ = ["hemisphere", "ring", "roof"]


def _grid_links(index: np.ndarray, *, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Links along axis 1 (around, closing the ring when `closed`) and axis 0 (along) of a
    (rows, columns) index grid, each as sorted (i, j) pairs."""
    if closed:
        around = np.column_stack([index.ravel(), np.roll(index, -1, axis=1).ravel()])
    else:
        around = np.column_stack([index[:, :-1].ravel(), index[:, 1:].ravel()])
    along = np.column_stack([index[:-1, :].ravel(), index[1:, :].ravel()])
    return np.sort(around, axis=1), np.sort(along, axis=1)


def roof(
    *,
    n_around: int,
    n_along: int,
    radius: float,
    length: float,
    half_angle_deg: float,
    thickness: float,
    material: Material,
) -> ShellModel:
    """Open cylindrical panel (the Scordelis-Lo roof) with its axis along y.

    The mid-surface is the arc x = R sin(phi), z = R cos(phi) - R, |phi| <= half angle
    (crown at z = 0, z vertical), for -L/2 <= y <= L/2. Node (k, j), k around (phi
    increasing from -half angle) and j along, has index ``j * (n_around + 1) + k``.
    Around-links are chords of the arc, along-links are parallel to the axis.

    Parameters
    ----------
    n_around : int
        Cells around the arc (across the roof), >= 2.
    n_along : int
        Cells along the axis, >= 2.
    radius : float
        Radius R of the mid-surface.
    length : float
        Length L along the axis.
    half_angle_deg : float
        Half the opening angle, in degrees, in (0, 180).
    thickness : float
        Shell thickness h.
    material : Material
        Shell material.

    Returns
    -------
    ShellModel
        With outward (upward) normals, tributary areas R dphi dy (halved on edges), widths
        dy (around-links, halved on the curved ends) and R dphi (along-links, halved on the
        free edges), and groups ``diaphragms`` (the two curved ends y = +-L/2),
        ``free_edges`` (the straight edges), ``edge_mid`` (the two free-edge nodes at
        y = 0, if n_along is even), ``crown_mid`` (the crown node at y = 0, if both
        counts are even) and ``all``.

    Raises
    ------
    ValueError
        For a count below 2, a non-positive size or an angle out of range.
    """
    n_around = _integer("n_around", n_around, 2)
    n_along = _integer("n_along", n_along, 2)
    radius = _positive_finite("radius", radius)
    length = _positive_finite("length", length)
    half = _positive_finite("half_angle_deg", half_angle_deg)
    if not half < 180.0:
        raise ValueError(f"half_angle_deg must be in (0, 180), got {half_angle_deg!r}")
    thickness = _positive_finite("thickness", thickness)
    if thickness >= radius:
        raise ValueError(f"thickness {thickness!r} must be smaller than the radius {radius!r}")
    half = math.radians(half)
    dphi = 2.0 * half / n_around
    dy = length / n_along
    arc = radius * dphi

    k, j = np.meshgrid(np.arange(n_around + 1), np.arange(n_along + 1), indexing="xy")
    k, j = k.ravel(), j.ravel()
    phi = -half + k * dphi
    positions = np.column_stack([radius * np.sin(phi), -0.5 * length + j * dy,
                                 radius * np.cos(phi) - radius])
    normals = np.column_stack([np.sin(phi), np.zeros(k.size), np.cos(phi)])
    wk, wj = _edge_weights(n_around + 1), _edge_weights(n_along + 1)
    areas = arc * dy * wk[k] * wj[j]

    index = np.arange((n_around + 1) * (n_along + 1)).reshape(n_along + 1, n_around + 1)
    around, along = _grid_links(index, closed=False)
    around_widths = np.repeat(dy * wj, n_around)
    along_widths = np.tile(arc * wk, n_along)
    bonds = np.vstack([around, along])
    widths = np.concatenate([around_widths, along_widths])
    cells = np.column_stack([index[:-1, :-1].ravel(), index[:-1, 1:].ravel(),
                             index[1:, 1:].ravel(), index[1:, :-1].ravel()])

    groups = {
        "diaphragms": np.concatenate([index[0], index[-1]]),
        "free_edges": np.concatenate([index[:, 0], index[:, -1]]),
        "all": index.ravel().copy(),
    }
    if n_along % 2 == 0:
        mid = index[n_along // 2]
        groups["edge_mid"] = np.array([mid[0], mid[-1]])
        if n_around % 2 == 0:
            groups["crown_mid"] = np.array([mid[n_around // 2]])
    return ShellModel(
        positions=positions, normals=normals, areas=areas,
        bonds=bonds, bond_widths=widths, cells=cells,
        thickness=thickness, material=material, groups=groups,
        diameter=min(2.0 * radius * math.sin(0.5 * dphi), dy),
        description=(f"roof {n_around}x{n_along} radius={_fmt(radius)} length={_fmt(length)} "
                     f"half_angle_deg={_fmt(math.degrees(half))} thickness={_fmt(thickness)}"),
    )


def hemisphere(
    *,
    n_meridian: int,
    n_around: int | None = None,
    radius: float,
    hole_deg: float = 18.0,
    thickness: float,
    material: Material,
) -> ShellModel:
    """Full hemisphere z >= 0 with a polar hole (the pinched hemisphere of MacNeal-Harder).

    Latitudes theta_j = j (90 - hole) / n_meridian degrees from the equator (j = 0) to the
    hole's edge (j = n_meridian); azimuths psi_k = 2 pi k / n_around. Node (k, j) sits at
    R (cos theta cos psi, cos theta sin psi, sin theta), index ``j * n_around + k``.
    Around-links (chords along a latitude, closing the ring) and meridian links (chords
    between latitudes) join neighbours.

    Parameters
    ----------
    n_meridian : int
        Cells along a meridian, from the equator to the hole, >= 2.
    n_around : int, optional
        Cells around the full circle, a multiple of 4 and >= 8; default 4 n_meridian,
        which makes each quarter n_meridian x n_meridian cells (the classical quarter
        model's mesh).
    radius : float
        Radius R of the mid-surface.
    hole_deg : float, optional
        Half-angle of the polar hole in degrees, in (0, 90); default 18.
    thickness : float
        Shell thickness h.
    material : Material
        Shell material.

    Returns
    -------
    ShellModel
        With outward (radial) normals; tributary areas of the spherical bands between
        mid-latitudes, R^2 dpsi (sin theta_{j+1/2} - sin theta_{j-1/2}) (the edge nodes'
        half bands); widths R dtheta (around-links, halved on the equator and the hole's
        edge) and R cos(theta_{j+1/2}) dpsi (meridian links: the arc across at the
        link's middle); groups ``load_out`` (the equator nodes on the x axis),
        ``load_in`` (on the y axis), ``equator``, ``hole_edge``, ``all``.

    Raises
    ------
    ValueError
        For too few cells, an n_around that is not a multiple of 4, a non-positive size or
        a hole out of range.
    """
    n_meridian = _integer("n_meridian", n_meridian, 2)
    n_around = 4 * n_meridian if n_around is None else _integer("n_around", n_around, 8)
    if n_around % 4:
        raise ValueError(f"n_around must be a multiple of 4 (loads at 90 degrees), got {n_around}")
    radius = _positive_finite("radius", radius)
    hole = _positive_finite("hole_deg", hole_deg)
    if not hole < 90.0:
        raise ValueError(f"hole_deg must be in (0, 90), got {hole_deg!r}")
    thickness = _positive_finite("thickness", thickness)
    if thickness >= radius:
        raise ValueError(f"thickness {thickness!r} must be smaller than the radius {radius!r}")
    top = math.radians(90.0 - hole)
    dtheta = top / n_meridian
    dpsi = 2.0 * math.pi / n_around

    k, j = np.meshgrid(np.arange(n_around), np.arange(n_meridian + 1), indexing="xy")
    k, j = k.ravel(), j.ravel()
    theta, psi = j * dtheta, k * dpsi
    normals = np.column_stack([np.cos(theta) * np.cos(psi), np.cos(theta) * np.sin(psi),
                               np.sin(theta)])
    positions = radius * normals
    lo = np.maximum(theta - 0.5 * dtheta, 0.0)
    hi = np.minimum(theta + 0.5 * dtheta, top)
    areas = radius**2 * dpsi * (np.sin(hi) - np.sin(lo))

    index = np.arange(n_around * (n_meridian + 1)).reshape(n_meridian + 1, n_around)
    around, meridian = _grid_links(index, closed=True)
    wj = _edge_weights(n_meridian + 1)
    around_widths = np.repeat(radius * dtheta * wj, n_around)
    mid_theta = (np.arange(n_meridian) + 0.5) * dtheta
    meridian_widths = np.repeat(radius * np.cos(mid_theta) * dpsi, n_around)

    q = n_around // 4
    groups = {
        "load_out": np.array([index[0, 0], index[0, 2 * q]]),
        "load_in": np.array([index[0, q], index[0, 3 * q]]),
        "equator": index[0].copy(),
        "hole_edge": index[-1].copy(),
        "all": index.ravel().copy(),
    }
    shortest = min(2.0 * radius * math.cos(top) * math.sin(0.5 * dpsi),
                   2.0 * radius * math.sin(0.5 * dtheta))
    return ShellModel(
        positions=positions, normals=normals, areas=areas,
        bonds=np.vstack([around, meridian]),
        bond_widths=np.concatenate([around_widths, meridian_widths]),
        thickness=thickness, material=material, groups=groups, diameter=shortest,
        cells=np.column_stack([index[:-1].ravel(), np.roll(index, -1, axis=1)[:-1].ravel(),
                               np.roll(index, -1, axis=1)[1:].ravel(), index[1:].ravel()]),
        description=(f"hemisphere {n_meridian}x{n_around} radius={_fmt(radius)} "
                     f"hole_deg={_fmt(hole)} thickness={_fmt(thickness)}"),
    )


def ring(
    *,
    n: int,
    radius: float,
    width: float,
    thickness: float,
    material: Material,
) -> ShellModel:
    """Thin circular ring in the x-y plane: one row of n nodes joined by chords.

    A cylinder of a single row: node k at R (cos(2 pi k/n), sin(2 pi k/n), 0) with outward
    normal, links of section width b between neighbours (closing the ring). It bends in
    its plane through the links' out-of-plane bending springs (I = b h^3 / 12).

    Parameters
    ----------
    n : int
        Nodes, a multiple of 4 and >= 8.
    radius : float
        Radius R of the mid-line.
    width : float
        Axial width b of the ring.
    thickness : float
        Radial thickness h.
    material : Material
        Ring material.

    Returns
    -------
    ShellModel
        With tributary areas (2 pi R / n) b and groups ``load_plus`` (node 0, on +x),
        ``load_minus`` (node n/2), ``side`` (nodes n/4 and 3n/4) and ``all``.

    Raises
    ------
    ValueError
        For n not a multiple of 4 or below 8, or a non-positive size.
    """
    n = _integer("n", n, 8)
    if n % 4:
        raise ValueError(f"n must be a multiple of 4 (loaded and side nodes), got {n}")
    radius = _positive_finite("radius", radius)
    width = _positive_finite("width", width)
    thickness = _positive_finite("thickness", thickness)
    if thickness >= radius:
        raise ValueError(f"thickness {thickness!r} must be smaller than the radius {radius!r}")
    phi = 2.0 * math.pi * np.arange(n) / n
    normals = np.column_stack([np.cos(phi), np.sin(phi), np.zeros(n)])
    index = np.arange(n)
    bonds = np.sort(np.column_stack([index, np.roll(index, -1)]), axis=1)
    return ShellModel(
        positions=radius * normals, normals=normals,
        areas=np.full(n, 2.0 * math.pi * radius / n * width),
        bonds=bonds, bond_widths=np.full(n, width),
        thickness=thickness, material=material,
        groups={"load_plus": np.array([0]), "load_minus": np.array([n // 2]),
                "side": np.array([n // 4, 3 * n // 4]), "all": index.copy()},
        diameter=min(2.0 * radius * math.sin(math.pi / n), width),
        description=(f"ring n={n} radius={_fmt(radius)} width={_fmt(width)} "
                     f"thickness={_fmt(thickness)}"),
    )
