"""The paper's simplified Boeing 777-200 (section 3, Tables 1-2) as a bonded-DEM shell.

Fuselage (half-ellipsoid nose, cylinder, conical tail), main wings of two skins joined by
rib and spar links, single-plate tailplanes and fin, all 2.0 mm A2024-T4 skin, with the
paper's stiffness and mass corrections. :func:`aircraft` builds it; the crash scene is
:class:`demshell.scenes.AircraftCrash`.

Axes: x along the fuselage from the tail end (x = 0) to the nose tip (x = ``length``),
y to starboard (right wing), z up; the fuselage axis is y = z = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .model import ALUMINIUM_A2024_T4, Material, ShellModel, _integer, _positive_finite

__all__ = [
    "AircraftModel",
    "BOND_REGIONS",
    "DEFAULT_SPACING",
    "NODE_REGIONS",
    "PAPER_ELEMENTS",
    "PAPER_LOWER_FUSELAGE_FACTOR",
    "PAPER_MASS",
    "aircraft",
    "spacing_for_elements",
]

NODE_REGIONS = ("nose", "fuselage", "tail_cone", "wing_upper", "wing_lower",
                "horizontal_tail", "vertical_tail")
BOND_REGIONS = ("fuselage", "wing_skin", "rib", "spar", "wing_root", "tail")

PAPER_ELEMENTS = 2894
PAPER_MASS = 126000.0                  # kg: empty 138 t less two engines
PAPER_LOWER_FUSELAGE_FACTOR = 4.73     # the paper's ×4.73, ×9.46, ×18.92
#: node spacing (m) that gives 2895 nodes with the default geometry (the paper: 2894)
DEFAULT_SPACING = 0.8985

# lower-fuselage bands, top to bottom, as multiples of the base factor (paper 1 : 2 : 4)
_BAND_WEIGHTS = (1.0, 2.0, 4.0)
_FUSELAGE, _WING, _TAIL = 0, 1, 2      # skin surfaces, for areas and density factors
# a bond whose section normal (the sum of its nodes' normals, made orthogonal to the
# bond) keeps less than this fraction of its length has no usable reference frame
_MIN_NORMAL_FRACTION = 0.1


@dataclass(frozen=True, eq=False)
class AircraftModel:
    """A generated aircraft: the shell model and what each node and bond is.

    Attributes
    ----------
    shell : ShellModel
        Nodes, bonds, widths, stiffness and density factors, own normals of the webs.
    node_region : numpy.ndarray
        (N,) index into :data:`NODE_REGIONS` of each node. The tailplane and fin root
        rows are fuselage nodes (shared with the tail cone).
    lower_band : numpy.ndarray
        (N,) lower-fuselage band of each node: 0 none, 1 upper (base factor), 2 middle
        (twice), 3 bottom (four times).
    bond_region : numpy.ndarray
        (M,) index into :data:`BOND_REGIONS` of each bond.
    wing_station : numpy.ndarray
        (N,) spanwise station of wing nodes (0 at the root), -1 for other nodes.
    lower_fuselage_factor : float
        Base factor of the lower-fuselage bands, multiplying the fuselage factor.
    lower_fuselage_factor_solved : bool
        Whether it was solved for the total mass (else given).
    geometry : dict
        Parameters and derived sizes (root positions, counts, skin areas per surface).
    """

    shell: ShellModel
    node_region: np.ndarray
    lower_band: np.ndarray
    bond_region: np.ndarray
    wing_station: np.ndarray
    lower_fuselage_factor: float
    lower_fuselage_factor_solved: bool
    geometry: dict = field(default_factory=dict)

    @property
    def elements(self) -> int:
        """Number of nodes (the paper's "elements")."""
        return int(self.shell.positions.shape[0])

    @property
    def total_mass(self) -> float:
        """Total mass (kg)."""
        return float(self.shell.masses.sum())

    def masses_by_region(self) -> dict[str, float]:
        """Mass of each node region (kg)."""
        masses = self.shell.masses
        return {name: float(masses[self.node_region == k].sum()) for k, name in enumerate(NODE_REGIONS)}

    def node_region_names(self) -> np.ndarray:
        """(N,) region name of each node."""
        return np.asarray(NODE_REGIONS)[self.node_region]

    def bond_region_names(self) -> np.ndarray:
        """(M,) region name of each bond."""
        return np.asarray(BOND_REGIONS)[self.bond_region]


class _Mesh:
    """Nodes and polygonal skin cells; bonds are the cells' edges plus explicit links."""

    def __init__(self) -> None:
        self.points: list[np.ndarray] = []
        self.normals: list[np.ndarray] = []
        self.region: list[np.ndarray] = []
        self.cells: list[tuple[tuple[int, ...], int, int]] = []   # (corners, surface, bond region)
        self.links: list[tuple[int, int, float, int, np.ndarray]] = []
        self.count = 0

    def add_nodes(self, points: np.ndarray, normals: np.ndarray, region: int) -> np.ndarray:
        points = np.atleast_2d(np.asarray(points, dtype=float))
        normals = np.atleast_2d(np.asarray(normals, dtype=float))
        normals = normals / np.linalg.norm(normals, axis=1)[:, None]
        self.points.append(points)
        self.normals.append(normals)
        self.region.append(np.full(len(points), region))
        ids = np.arange(self.count, self.count + len(points))
        self.count += len(points)
        return ids

    def add_cell(self, corners, surface: int, bond_region: int) -> None:
        self.cells.append((tuple(int(c) for c in corners), surface, bond_region))

    def add_link(self, i: int, j: int, width: float, bond_region: int, normal=(0.0, 0.0, 0.0)) -> None:
        self.links.append((int(i), int(j), float(width), bond_region, np.asarray(normal, dtype=float)))


def _cell_area(p: np.ndarray) -> float:
    # half the cross product of the diagonals: a quad's (vector) area; a triangle's with p[3] = p[0]
    if len(p) == 3:
        return 0.5 * float(np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0])))
    return 0.5 * float(np.linalg.norm(np.cross(p[2] - p[0], p[3] - p[1])))


def _rings(*, length: float, radius: float, nose_length: float, tail_length: float,
           end_radius: float, spacing: float):
    """Fuselage rings from the tail end to the nose tip: x, r, outward normal (axial,
    radial) and region of each; the last "ring" is the nose tip (r = 0)."""
    rings = []
    slant = math.hypot(tail_length, radius - end_radius)
    cone_normal = np.array([-(radius - end_radius), tail_length]) / slant
    n_cone = max(1, round(slant / spacing))
    for k in range(n_cone):
        t = k / n_cone
        rings.append((t * tail_length, end_radius + t * (radius - end_radius), cone_normal, 2))
    barrel = length - nose_length - tail_length
    n_barrel = max(1, round(barrel / spacing))
    kink = cone_normal + np.array([0.0, 1.0])
    for k in range(n_barrel):
        normal = kink / np.linalg.norm(kink) if k == 0 else np.array([0.0, 1.0])
        rings.append((tail_length + k * barrel / n_barrel, radius, normal, 1))
    # nose: x = x0 + L sin(phi), r = R cos(phi); rings at equal meridian arc length
    x0 = length - nose_length
    phi = np.linspace(0.0, 0.5 * math.pi, 4001)
    ds = np.hypot(nose_length * np.cos(phi), radius * np.sin(phi))
    arc = np.concatenate([[0.0], np.cumsum(0.5 * (ds[1:] + ds[:-1]) * np.diff(phi))])
    n_nose = max(2, round(arc[-1] / spacing))
    for k in range(n_nose + 1):
        p = float(np.interp(k * arc[-1] / n_nose, arc, phi))
        if k == n_nose:     # the tip, exactly on the axis
            rings.append((length, 0.0, np.array([1.0, 0.0]), 0))
            continue
        normal = np.array([math.sin(p) / nose_length, math.cos(p) / radius])
        rings.append((x0 + nose_length * math.sin(p), radius * math.cos(p), normal / np.linalg.norm(normal),
                      1 if k == 0 else 0))
    return rings


def _strip(mesh: _Mesh, a, b, surface: int, region: int) -> None:
    """Skin cells between two node lines of p and q segments whose ends are joined: a
    node advances along the line whose next node comes first in fractional position
    (compared exactly, in integers); equal positions give quads, others triangles, so
    equal counts give a quad strip."""
    p, q = len(a) - 1, len(b) - 1
    i = j = 0
    while i < p or j < q:
        ahead_a = (i + 1) * q if i < p else math.inf
        ahead_b = (j + 1) * p if j < q else math.inf
        if ahead_a == ahead_b:
            mesh.add_cell((a[i], a[i + 1], b[j + 1], b[j]), surface, region)
            i, j = i + 1, j + 1
        elif ahead_a < ahead_b:
            mesh.add_cell((a[i], a[i + 1], b[j]), surface, region)
            i += 1
        else:
            mesh.add_cell((a[i], b[j + 1], b[j]), surface, region)
            j += 1


def _zipper(mesh: _Mesh, a: np.ndarray, b: np.ndarray) -> None:
    """Skin cells between two rings of 4p and 4q nodes (node 0 at angle 0), quadrant by
    quadrant, so that the nodes at 0, 90, 180 and 270 degrees are always joined (the
    tailplanes and fin sit on them)."""
    p, q = len(a) // 4, len(b) // 4
    for quadrant in range(4):
        _strip(mesh, [a[(quadrant * p + t) % len(a)] for t in range(p + 1)],
               [b[(quadrant * q + t) % len(b)] for t in range(q + 1)], _FUSELAGE, 0)


def _ring_count(r: float, radius: float, nodes_around: int) -> int:
    # a multiple of 4, so that every ring has nodes at 0, 90, 180 and 270 degrees; in
    # proportion to the radius, so that cells stay near-square towards the nose tip
    return 4 * max(1, round(nodes_around / 4 * r / radius))


def _check_root(name: str, value: float, x_le: float, chord: float, low: float, high: float,
                part: str) -> None:
    """A root chord from x_le - chord to x_le must lie on the part from x = low to high."""
    if not (low <= x_le - chord and x_le <= high):
        raise ValueError(f"{name} = {value!r} puts the root chord at x = {x_le - chord!r} to {x_le!r}, "
                         f"off the {part} (x = {low!r} to {high!r}; x from the tail end)")


def aircraft(
    *,
    spacing: float = DEFAULT_SPACING,
    nodes_around: int | None = None,
    length: float = 64.0,
    diameter: float = 6.0,
    nose_length: float = 6.0,
    tail_length: float = 18.0,
    tail_end_diameter: float = 1.0,
    span: float = 60.0,
    wing_root_chord: float = 11.0,
    wing_tip_chord: float = 3.0,
    wing_thickness_ratio: float = 0.12,
    wing_root_leading_edge: float = 25.5,
    wing_height: float = -1.8,
    tailplane_span: float = 21.5,
    tailplane_root_chord: float = 6.5,
    tailplane_tip_chord: float = 2.2,
    tailplane_root_leading_edge: float = 54.0,
    fin_height: float = 11.0,
    fin_root_chord: float = 7.5,
    fin_tip_chord: float = 2.8,
    fin_root_leading_edge: float = 52.5,
    thickness: float = 2.0e-3,
    material: Material = ALUMINIUM_A2024_T4,
    wing_stiffness: float = 4.08,
    fuselage_stiffness: float = 3.67,
    root_stiffness: float = 50.0,
    web_stiffness: float = 10.0,
    tail_stiffness: float = 1.0,
    wing_density: float = 3.0,
    fuselage_density: float = 3.0,
    tail_density: float = 2.0,
    lower_fuselage_density: float | None = None,
    total_mass: float = PAPER_MASS,
) -> AircraftModel:
    """Simplified Boeing 777-200 of the paper (section 3, Fig. 3, Tables 1-2).

    Geometry (defaults; x from the tail end, lengths in m). Fuselage 64.0 long, 6.0 in
    diameter: a half-ellipsoidal nose 6.0 long (semi-axes 6.0 and 3.0), a cylinder
    (x 18-58) and a cone 18.0 long narrowing to an open 1.0 m end (the APU exhaust),
    skin only. Main wings: span 60.0 tip to tip, low wing with its mid-plane 1.8 below
    the axis, trapezoidal, unswept (straight quarter-chord line, so that the spars and
    ribs are normal to x and y), no dihedral, root chord 11.0 at the fuselage side and
    tip chord 3.0 (taper 0.27), root leading edge 25.5 behind the nose tip. Each wing is
    two flat skins, upper and lower, 12 % of the local chord apart (1.32 at the root,
    0.36 at the tip), joined at every node by a vertical link: spar webs on the leading-
    and trailing-edge rows, rib webs elsewhere (every spanwise station is a rib). The
    wings meet the fuselage only through root links, from each root node of both skins to
    its nearest fuselage node (no carry-through box). Tailplanes: single plates in the
    plane of the axis, span 21.5, root chord 6.5, tip chord 2.2, root leading edge 54.0
    behind the nose; fin: single plate above the axis to 11.0 above it, root chord 7.5,
    tip chord 2.8, root leading edge 52.5 behind the nose. Their root rows are the tail
    cone's nodes at 0, 90 and 180 degrees, so the plates are part of the cone's mesh, and
    their root chords run from the cone ring nearest the given trailing edge to the one
    nearest the leading edge. Real 777-200 figures for comparison: wing area 427.8 m^2
    (model: 386 m^2 exposed), quarter-chord sweep 31.6 degrees, dihedral 6 degrees,
    tailplane 101 m^2, fin 53 m^2.

    Mesh: one node per shell element, target node spacing `spacing`. Fuselage rings at
    equal meridian spacing, each with a multiple of 4 nodes (fewer towards the nose tip
    and the tail end, so that cells stay near-square), joined by quads where neighbouring
    rings have equal counts and triangles where they differ; the nose ends in one tip
    node. Each wing station has round(chord / spacing) chordwise cells (12 at the root,
    3 at the tip), neighbouring stations joined like the rings; the tail plates are
    mapped quad grids whose chordwise stations are the cone's rings. A node's tributary
    area is the sum over its cells of cell area / corners. A skin bond's section width is
    the sum over its one or two cells of 2 A_cell / (edges of the cell x d0): on a grid
    that is the grid rule (dy for an x-link, dy/2 on an edge; the design note's node rule
    2 (A_i/n_i + A_j/n_j) / d0 gives 2 dy/3 there), and every cell, quad or triangle, has
    sum(width x length) = 2 A over its edges. Webs and root links carry the strip along
    their line: a rib the chord spacing, a spar the span spacing (half at root and tip),
    a root link the root chord spacing (half at the leading and trailing edge). Contact
    diameter (and rotary inertia 0.1 m d^2) from `spacing`.

    Stiffness (factors on E, paper section 3): wing skins `wing_stiffness` (4.08),
    fuselage `fuselage_stiffness` (3.67), tailplanes and fin `tail_stiffness` (1, the
    paper gives none), rib and spar links `web_stiffness` (10, of the base E, as the
    paper lists it beside the others), wing root `root_stiffness` (50): the root links
    and every bond of the wing's first bay (both ends on the root station or the next
    one: skin links, ribs, spars). Yield is set by strain in the scene, so strengths
    scale with these factors.

    Mass (factors on the density): wing skins `wing_density` (3), fuselage
    `fuselage_density` (3), tail plates `tail_density` (2); the lower half of the nose and
    cylinder (the cabin and holds) in three bands of height R/3 below the axis, top to
    bottom, times f, 2f and 4f on top of the fuselage factor. The paper's f = 4.73 read as
    on top of x3 gives 115.5 t with this geometry, read as absolute factors 54.9 t, so
    the bands are taken to multiply the fuselage factor (solved: f = 5.274). f is solved so that the
    total is `total_mass` (126 t) unless `lower_fuselage_density` is given, in which case
    it is used as is (the paper's: :data:`PAPER_LOWER_FUSELAGE_FACTOR`). A node on two
    surfaces (tail roots) carries the area-weighted mean factor. Webs have no mass.

    Parameters
    ----------
    spacing : float
        Target node spacing (m); the default gives 2895 nodes (the paper: 2894).
    nodes_around : int, optional
        Nodes around the cylinder, a multiple of 4 (default: the fewest that keep the
        spacing around within `spacing`); each ring has a count in proportion to its
        radius.
    length, diameter, nose_length, tail_length, tail_end_diameter : float
        Fuselage sizes (m).
    span, wing_root_chord, wing_tip_chord : float
        Wing span tip to tip, chord at the fuselage side and at the tip (m).
    wing_thickness_ratio : float
        Distance between the two skins over the local chord, in (0, 1).
    wing_root_leading_edge : float
        Distance from the nose tip to the wing root's leading edge (m).
    wing_height : float
        Height of the wing's mid-plane above the fuselage axis (m; negative: low wing).
    tailplane_span, tailplane_root_chord, tailplane_tip_chord, tailplane_root_leading_edge : float
        Horizontal tail: span tip to tip, chords, root leading edge behind the nose (m).
    fin_height, fin_root_chord, fin_tip_chord, fin_root_leading_edge : float
        Vertical tail: tip height above the axis, chords, root leading edge (m).
    thickness : float
        Skin thickness (m).
    material : Material
        Skin material (A2024-T4).
    wing_stiffness, fuselage_stiffness, root_stiffness, web_stiffness, tail_stiffness : float
        Factors on Young's modulus.
    wing_density, fuselage_density, tail_density : float
        Factors on the density.
    lower_fuselage_density : float, optional
        Base factor f of the lower-fuselage bands (x f, 2f, 4f on top of the fuselage
        factor); solved for `total_mass` if None.
    total_mass : float
        Total mass to reach when f is solved (kg).

    Returns
    -------
    AircraftModel

    Raises
    ------
    ValueError
        For a non-positive size or factor, an impossible shape (nose and tail longer than
        the fuselage, span not wider than the fuselage, wing or skins not meeting the
        fuselage, wing or tail roots off the cylinder or cone, tails narrower than the
        cone), a spacing giving too few nodes on a part, or a total mass the skin
        without lower-fuselage bands already exceeds.
    """
    sizes = dict(spacing=spacing, length=length, diameter=diameter, nose_length=nose_length,
                 tail_length=tail_length, tail_end_diameter=tail_end_diameter, span=span,
                 wing_root_chord=wing_root_chord, wing_tip_chord=wing_tip_chord,
                 wing_thickness_ratio=wing_thickness_ratio,
                 wing_root_leading_edge=wing_root_leading_edge, tailplane_span=tailplane_span,
                 tailplane_root_chord=tailplane_root_chord, tailplane_tip_chord=tailplane_tip_chord,
                 tailplane_root_leading_edge=tailplane_root_leading_edge, fin_height=fin_height,
                 fin_root_chord=fin_root_chord, fin_tip_chord=fin_tip_chord,
                 fin_root_leading_edge=fin_root_leading_edge, thickness=thickness,
                 wing_stiffness=wing_stiffness, fuselage_stiffness=fuselage_stiffness,
                 root_stiffness=root_stiffness, web_stiffness=web_stiffness,
                 tail_stiffness=tail_stiffness, wing_density=wing_density,
                 fuselage_density=fuselage_density, tail_density=tail_density, total_mass=total_mass)
    for name, value in sizes.items():
        sizes[name] = _positive_finite(name, value)
    if lower_fuselage_density is not None:
        lower_fuselage_density = _positive_finite("lower_fuselage_density", lower_fuselage_density)
    if not (isinstance(wing_height, (int, float)) and math.isfinite(wing_height)):
        raise ValueError(f"wing_height must be a finite number, got {wing_height!r}")
    if not isinstance(material, Material):
        raise ValueError(f"material must be a Material, got {material!r}")
    R = 0.5 * diameter
    end_radius = 0.5 * tail_end_diameter
    if nodes_around is None:
        nodes_around = 4 * math.ceil(math.pi * diameter / (4.0 * spacing))
    nodes_around = _integer("nodes_around", nodes_around, 8)
    if nodes_around % 4:
        raise ValueError(f"nodes_around = {nodes_around!r} must be a multiple of 4 (nodes at 0, 90, "
                         "180 and 270 degrees carry the tailplanes and the fin)")
    if spacing > R:
        raise ValueError(f"spacing = {spacing!r} gives too few nodes: it must be at most the fuselage "
                         f"radius {R!r} (8 nodes around)")
    if nose_length + tail_length >= length:
        raise ValueError(f"nose_length + tail_length = {nose_length + tail_length!r} must be shorter "
                         f"than length = {length!r} (the cylinder between them)")
    if tail_end_diameter >= diameter:
        raise ValueError(f"tail_end_diameter = {tail_end_diameter!r} must be smaller than "
                         f"diameter = {diameter!r}")
    if span <= diameter:
        raise ValueError(f"span = {span!r} must exceed the fuselage diameter {diameter!r}")
    if wing_thickness_ratio >= 1.0:
        raise ValueError(f"wing_thickness_ratio = {wing_thickness_ratio!r} must be < 1")
    root_thickness = wing_thickness_ratio * wing_root_chord
    if root_thickness >= diameter:
        raise ValueError(f"wing root thickness {root_thickness!r} (wing_thickness_ratio x "
                         f"wing_root_chord) must be smaller than the fuselage diameter {diameter!r}")
    if abs(wing_height) + 0.5 * root_thickness >= R:
        raise ValueError(f"wing_height = {wing_height!r} with root thickness {root_thickness!r} puts a "
                         f"wing skin outside the fuselage (|wing_height| + thickness/2 must be < {R!r})")
    cone_end, barrel_end = tail_length, length - nose_length
    wing_le = length - wing_root_leading_edge
    _check_root("wing_root_leading_edge", wing_root_leading_edge, wing_le, wing_root_chord, cone_end,
                barrel_end, "cylinder")
    semi = 0.5 * span
    y_root = math.sqrt(R**2 - wing_height**2)
    if semi - y_root <= spacing:
        raise ValueError(f"span = {span!r} leaves no room for a wing beyond the fuselage side "
                         f"(y = {y_root!r}) at spacing {spacing!r}")

    def cone_radius(x: float) -> float:
        return end_radius + (R - end_radius) * x / tail_length

    for name, le, chord in (("tailplane", tailplane_root_leading_edge, tailplane_root_chord),
                            ("fin", fin_root_leading_edge, fin_root_chord)):
        _check_root(f"{name}_root_leading_edge", le, length - le, chord, 0.0, cone_end, "tail cone")
    ht_semi = 0.5 * tailplane_span
    if ht_semi <= cone_radius(length - tailplane_root_leading_edge) + spacing:
        raise ValueError(f"tailplane_span = {tailplane_span!r} must exceed the tail cone's diameter "
                         f"at the tailplane root by more than 2 x spacing")
    if fin_height <= cone_radius(length - fin_root_leading_edge) + spacing:
        raise ValueError(f"fin_height = {fin_height!r} must exceed the tail cone's radius at the fin "
                         f"root by more than spacing")

    mesh = _Mesh()
    # --- fuselage
    rings = _rings(length=length, radius=R, nose_length=nose_length, tail_length=tail_length,
                   end_radius=end_radius, spacing=spacing)
    ring_ids, ring_x = [], []
    for x, r, (n_ax, n_rad), region in rings:
        n = 1 if r == 0.0 else _ring_count(r, R, nodes_around)
        theta = 2.0 * math.pi * np.arange(n) / n
        c, s = np.cos(theta), np.sin(theta)
        points = np.column_stack([np.full(n, x), r * c, r * s])
        normals = np.column_stack([np.full(n, n_ax), n_rad * c, n_rad * s])
        ring_ids.append(mesh.add_nodes(points, normals, region))
        ring_x.append(x)
    for a, b in zip(ring_ids[:-2], ring_ids[1:-1]):
        _zipper(mesh, a, b)
    tip, last = ring_ids[-1][0], ring_ids[-2]
    for k in range(len(last)):
        mesh.add_cell((tip, last[k], last[(k + 1) % len(last)]), _FUSELAGE, 0)
    fuselage_ids = np.arange(mesh.count)
    ring_x = np.asarray(ring_x)

    # --- wings: right wing built, left mirrored; each station has its own chordwise
    # count, so cells stay near-square from the 11 m root to the 3 m tip
    n_span = max(2, round((semi - y_root) / spacing))
    y = y_root + (semi - y_root) * np.arange(n_span + 1) / n_span
    chord = wing_root_chord + (wing_tip_chord - wing_root_chord) * (y - y_root) / (semi - y_root)
    n_chord = [max(2, round(c / spacing)) for c in chord]
    taper = (wing_tip_chord - wing_root_chord) / (semi - y_root)          # d chord / d y
    quarter = wing_le - 0.25 * wing_root_chord
    slope = 0.5 * wing_thickness_ratio * taper                             # d z_upper / d y
    span_step = (semi - y_root) / n_span
    wing_station = np.full(mesh.count, -1)
    web_count = 0
    for side in (1.0, -1.0):
        skins = {}
        for skin, sign, region in (("upper", 1.0, 3), ("lower", -1.0, 4)):
            normal = np.array([0.0, -side * slope, sign])   # both skins tilt outboard
            lines = []
            for j in range(n_span + 1):
                x = quarter - 0.75 * chord[j] + chord[j] * np.arange(n_chord[j] + 1) / n_chord[j]
                z = wing_height + sign * 0.5 * wing_thickness_ratio * chord[j]
                points = np.column_stack([x, np.full(x.size, side * y[j]), np.full(x.size, z)])
                lines.append(mesh.add_nodes(points, np.tile(normal, (x.size, 1)), region))
                wing_station = np.concatenate([wing_station, np.full(x.size, j)])
            for a, b in zip(lines[:-1], lines[1:]):
                _strip(mesh, a, b, _WING, 1)
            skins[skin] = lines
        # spar webs on the trailing and leading edges (normal to them in plan), rib webs
        # (normal to y) on the nodes between
        te_normal = np.array([1.0, side * 0.75 * taper, 0.0])
        le_normal = np.array([1.0, -side * 0.25 * taper, 0.0])
        for j in range(n_span + 1):
            end = 0.5 if j in (0, n_span) else 1.0
            for i, (upper, lower) in enumerate(zip(skins["upper"][j], skins["lower"][j])):
                if i in (0, n_chord[j]):
                    normal = te_normal if i == 0 else le_normal
                    mesh.add_link(upper, lower, end * span_step, 3, normal / np.linalg.norm(normal))
                else:
                    mesh.add_link(upper, lower, chord[j] / n_chord[j], 2, (0.0, side, 0.0))
                web_count += 1
        # root links: each root node of both skins to its nearest fuselage node
        points = np.vstack(mesh.points)
        fuselage_points = points[fuselage_ids]
        for lines in skins.values():
            for i, node in enumerate(lines[0]):
                nearest = fuselage_ids[np.argmin(np.linalg.norm(fuselage_points - points[node], axis=1))]
                end = 0.5 if i in (0, n_chord[0]) else 1.0
                mesh.add_link(nearest, node, end * wing_root_chord / n_chord[0], 4)

    # --- tailplanes (both sides) and fin on the tail cone's 0, 180 and 90 degree nodes
    def tail_plate(le_from_nose: float, root_chord: float, tip_chord: float, angle: int, axis: int,
                   tip: float, normal, region: int, name: str) -> dict[str, float]:
        """A plate whose root row is the rings' nodes at `angle` degrees and whose tip chord
        lies at coordinate `axis` (1 y, 2 z) = `tip`, in the plane of the root row and x."""
        # the root chord runs from the ring nearest the given trailing edge to the ring
        # nearest the given leading edge
        x_le = length - le_from_nose
        first, last = (int(np.argmin(np.abs(ring_x[:-1] - x))) for x in (x_le - root_chord, x_le))
        if last - first < 1:
            raise ValueError(f"spacing = {spacing!r} gives fewer than 2 fuselage rings along the "
                             f"{name} root chord {root_chord!r}; use a finer spacing")
        roots = np.array([ring_ids[k][angle * len(ring_ids[k]) // 360] for k in range(first, last + 1)])
        root_points = np.vstack(mesh.points)[roots]
        xa, xb = root_points[0, 0], root_points[-1, 0]
        actual = xb - xa
        tip_te = (xb - 0.25 * actual) - 0.75 * tip_chord          # straight quarter-chord line
        tips = np.zeros_like(root_points)
        tips[:, 0] = tip_te + (root_points[:, 0] - xa) / actual * tip_chord
        tips[:, axis] = tip
        n_out = max(1, round((abs(tip) - np.abs(root_points[:, axis]).mean()) / spacing))
        rows = [roots]
        for j in range(1, n_out + 1):
            rows.append(mesh.add_nodes(root_points + j / n_out * (tips - root_points),
                                       np.tile(normal, (len(roots), 1)), region))
        for j in range(n_out):
            for k in range(len(roots) - 1):
                mesh.add_cell((rows[j][k], rows[j][k + 1], rows[j + 1][k + 1], rows[j + 1][k]), _TAIL, 5)
        return {f"{name}_root_chord_actual": float(actual), f"{name}_root_x": float(xa)}

    up, starboard = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    ht = tail_plate(tailplane_root_leading_edge, tailplane_root_chord, tailplane_tip_chord, 0, 1,
                    ht_semi, up, 5, "tailplane")
    tail_plate(tailplane_root_leading_edge, tailplane_root_chord, tailplane_tip_chord, 180, 1,
               -ht_semi, up, 5, "tailplane")
    fin = tail_plate(fin_root_leading_edge, fin_root_chord, fin_tip_chord, 90, 2, fin_height,
                     starboard, 6, "fin")

    # --- assemble: bonds from cell edges (first cell's region wins), then the links
    positions = np.vstack(mesh.points)
    normals = np.vstack(mesh.normals)
    node_region = np.concatenate(mesh.region)
    n_nodes = len(positions)
    wing_station = np.concatenate([wing_station, np.full(n_nodes - len(wing_station), -1)])
    surface_area = np.zeros((3, n_nodes))
    edges: dict[tuple[int, int], list] = {}
    for corners, surface, region in mesh.cells:
        p = positions[list(corners)]
        area = _cell_area(p)
        k = len(corners)
        np.add.at(surface_area[surface], list(corners), area / k)
        for m in range(k):
            a, b = corners[m], corners[(m + 1) % k]
            key = (min(a, b), max(a, b))
            d0 = float(np.linalg.norm(positions[b] - positions[a]))
            entry = edges.setdefault(key, [0.0, region])
            entry[0] += 2.0 * area / (k * d0)
    bonds = [key for key in edges]
    widths = [edges[key][0] for key in bonds]
    regions = [edges[key][1] for key in bonds]
    own_normals = [np.zeros(3)] * len(bonds)
    for i, j, width, region, normal in mesh.links:
        bonds.append((min(i, j), max(i, j)))
        widths.append(width)
        regions.append(region)
        own_normals.append(normal)
    bonds = np.asarray(bonds, dtype=np.int64)
    if len({tuple(b) for b in bonds}) != len(bonds):
        raise ValueError(f"spacing = {spacing!r} makes two links join the same nodes; change spacing")
    widths = np.asarray(widths)
    regions = np.asarray(regions)
    own_normals = np.asarray(own_normals)
    # the wing's first bay: both ends on station 0 or 1 (root links are already region 4)
    st = wing_station[bonds]
    regions[(st[:, 0] >= 0) & (st[:, 0] <= 1) & (st[:, 1] >= 0) & (st[:, 1] <= 1)] = 4
    _check_frames(positions, normals, bonds, own_normals)
    factors_by_region = np.array([fuselage_stiffness, wing_stiffness, web_stiffness, web_stiffness,
                                  root_stiffness, tail_stiffness])
    stiffness = factors_by_region[regions]

    # --- masses
    area = surface_area.sum(axis=0)
    z = positions[:, 2]
    cabin = np.isin(node_region, (0, 1)) & (z < -1e-9 * R)
    lower_band = np.where(cabin, np.clip(np.ceil(-z / (R / 3.0) - 1e-12), 1, 3), 0).astype(int)
    weights = np.concatenate([[0.0], _BAND_WEIGHTS])[lower_band]
    fixed = (surface_area[_FUSELAGE] * np.where(lower_band > 0, 0.0, fuselage_density)
             + surface_area[_WING] * wing_density + surface_area[_TAIL] * tail_density)
    banded = surface_area[_FUSELAGE] * fuselage_density * weights
    tile = material.rho * thickness
    solved = lower_fuselage_density is None
    if solved:
        lower_fuselage_density = (total_mass / tile - fixed.sum()) / banded.sum()
        if not lower_fuselage_density > 0.0:
            raise ValueError(f"total_mass = {total_mass!r} is below the {fixed.sum() * tile!r} kg of the "
                             "skin without lower-fuselage bands; no band factor reaches it")
    density = (fixed + lower_fuselage_density * banded) / area

    shell = ShellModel(
        positions=positions, normals=normals, areas=area, bonds=bonds, bond_widths=widths,
        thickness=thickness, material=material, diameter=spacing,
        groups={"fuselage": np.flatnonzero(node_region <= 2),
                "wing": np.flatnonzero((node_region == 3) | (node_region == 4)),
                "tail": np.flatnonzero(node_region >= 5)},
        description=(f"aircraft (simplified Boeing 777-200) spacing={spacing!r} nodes={n_nodes}"),
        density_factors=density, stiffness_factors=stiffness, bond_normals=own_normals,
    )
    geometry = dict(sizes, wing_height=wing_height, wing_root_y=y_root,
                    wing_root_thickness=root_thickness, wing_tip_thickness=wing_thickness_ratio * wing_tip_chord,
                    wing_stations=n_span + 1, wing_root_chord_nodes=n_chord[0] + 1,
                    wing_tip_chord_nodes=n_chord[-1] + 1, fuselage_rings=len(rings),
                    webs=web_count, fuselage_skin_area=float(surface_area[_FUSELAGE].sum()),
                    wing_skin_area=float(surface_area[_WING].sum()),
                    tail_skin_area=float(surface_area[_TAIL].sum()), **ht, **fin)
    return AircraftModel(shell=shell, node_region=node_region, lower_band=lower_band,
                         bond_region=regions, wing_station=wing_station,
                         lower_fuselage_factor=float(lower_fuselage_density),
                         lower_fuselage_factor_solved=solved, geometry=geometry)


def _check_frames(positions: np.ndarray, normals: np.ndarray, bonds: np.ndarray,
                  own_normals: np.ndarray) -> None:
    """Every bond must have a section normal not parallel to it (the bond style stops on
    one that has none); report the first that does not."""
    e1 = positions[bonds[:, 1]] - positions[bonds[:, 0]]
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    own = np.linalg.norm(own_normals, axis=1) > 0.0
    n = np.where(own[:, None], own_normals, normals[bonds[:, 0]] + normals[bonds[:, 1]])
    length = np.linalg.norm(n, axis=1)
    across = np.linalg.norm(n - np.sum(n * e1, axis=1)[:, None] * e1, axis=1)
    bad = across < _MIN_NORMAL_FRACTION * np.maximum(length, 1e-300)
    bad |= length < _MIN_NORMAL_FRACTION
    if np.any(bad):
        k = int(np.argmax(bad))
        a, b = bonds[k]
        raise ValueError(f"the bond between nodes {a} at {positions[a].tolist()} and {b} at "
                         f"{positions[b].tolist()} has no section normal across it; this geometry "
                         "cannot be meshed (change the wing or tail placement)")


def spacing_for_elements(elements: int, **geometry) -> float:
    """Node spacing whose aircraft has the node count nearest to `elements`.

    Bisection on the spacing (the count falls stepwise as it grows); `geometry` is passed
    to :func:`aircraft`.

    Raises
    ------
    ValueError
        If `elements` is below 300 (too coarse for the tail plates).
    """
    elements = _integer("elements", elements, 300)

    counts: dict[float, int] = {}

    def miss(h: float) -> int:
        if h not in counts:
            counts[h] = aircraft(spacing=h, **geometry).elements
        return abs(counts[h] - elements)

    # the count scales as 1/spacing^2 about the default
    guess = DEFAULT_SPACING * math.sqrt(aircraft(spacing=DEFAULT_SPACING, **geometry).elements / elements)
    low, high = 0.7 * guess, 1.4 * guess
    for _ in range(20):
        mid = 0.5 * (low + high)
        if miss(mid) == 0:
            break
        low, high = (mid, high) if counts[mid] > elements else (low, mid)
    return min(counts, key=miss)
