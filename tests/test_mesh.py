"""Mesh import (demshell.mesh): structured meshes in every format read back to the
generators' models; parts, node sets; bad meshes refused with a clear message; the
uniform-stretch patch test and a cantilever on an irregular quadrilateral mesh."""

import math
import warnings
from pathlib import Path

import meshio
import numpy as np
import pytest

from demshell import mesh, theory
from demshell.generate import (ALUMINIUM_A2024_T4, ALUMINIUM_A6063_T6, cylinder, plate, square_tube,
                               write_data)
from demshell.section import critical_timestep
from demshell.verify import _damped_static_block, write_case

STEEL = ALUMINIUM_A6063_T6.__class__(E=210e9, nu=0.3, rho=7850.0)

# (extension, meshio write options): every format meshio writes quadrilaterals to
FORMATS = {
    "gmsh22": (".msh", dict(file_format="gmsh22", binary=False)),
    "gmsh41-binary": (".msh", dict(file_format="gmsh", binary=True)),
    "abaqus": (".inp", {}),
    "nastran": (".bdf", {}),
    "vtk": (".vtk", {}),
    "vtu": (".vtu", {}),
    "obj": (".obj", {}),
    "ply": (".ply", {}),
}

GENERATORS = {
    "plate": lambda: plate(nx=7, ny=5, dx=1e-3, dy=1.5e-3, thickness=5e-4, material=ALUMINIUM_A6063_T6),
    "cylinder": lambda: cylinder(n_around=12, n_along=6, material=ALUMINIUM_A6063_T6),
    "square_tube": lambda: square_tube(width=20e-3, thickness=1e-3, length=12e-3, cell=3e-3,
                                       material=ALUMINIUM_A6063_T6),
}


def write_mesh(path, points, cells, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        meshio.write(path, meshio.Mesh(points, [("quad", cells)]), **options)


def by_link(model):
    return {tuple(b): (w, t, k) for b, w, t, k in zip(model.bonds.tolist(), model.bond_widths,
                                                      model.section_thickness, model.material_index)}


def assert_same_model(read, made, rtol):
    """Same nodes, normals, areas, masses, links, widths (in any link order)."""
    scale = float(np.ptp(made.positions, axis=0).max())
    assert np.allclose(read.positions, made.positions, rtol=0, atol=rtol * scale)
    assert np.allclose(read.normals, made.normals, rtol=0, atol=rtol)
    assert np.allclose(read.areas, made.areas, rtol=rtol, atol=0)
    assert np.allclose(read.masses, made.masses, rtol=rtol, atol=0)
    assert math.isclose(read.diameter, made.diameter, rel_tol=rtol)
    a, b = by_link(read), by_link(made)
    assert a.keys() == b.keys()
    widths = np.array([[a[k][0], b[k][0]] for k in a])
    assert np.allclose(widths[:, 0], widths[:, 1], rtol=rtol, atol=0)


@pytest.mark.parametrize("shape", sorted(GENERATORS))
@pytest.mark.parametrize("fmt", sorted(FORMATS))
def test_structured_mesh_reads_back_to_the_generators_model(tmp_path, fmt, shape):
    made = GENERATORS[shape]()
    ext, options = FORMATS[fmt]
    path = tmp_path / f"{shape}{ext}"
    points = made.positions * 1e3                        # in mm, as CAD gives it
    if fmt == "nastran":
        # a Nastran field holds 16 characters: meshio's writer fails on longer numbers
        # (-1.23456789012E-3), so the file gets 9 significant digits
        points = np.vectorize(lambda v: float(f"{v:.9g}"))(points)
    write_mesh(path, points, made.cells, **options)
    read = mesh.read(path, thickness=made.thickness, material=ALUMINIUM_A6063_T6, unit_scale=1e-3)
    assert_same_model(read, made, rtol=1e-8 if fmt == "nastran" else 1e-12)


def test_cylinder_areas_and_widths_are_arc_lengths_not_chords():
    made = cylinder(n_around=8, n_along=4, material=ALUMINIUM_A6063_T6)
    read = mesh.from_quads(made.positions, made.cells, thickness=made.thickness, material=made.material)
    assert_same_model(read, made, rtol=1e-12)
    # a faceted reading (every edge a crease) gives the chords: 1.3 % less at 8 nodes around
    faceted = mesh.from_quads(made.positions, made.cells, thickness=made.thickness,
                              material=made.material, feature_angle=1.0)
    chord_over_arc = math.sin(math.pi / 8) / (math.pi / 8)
    assert np.allclose(faceted.areas, made.areas * chord_over_arc, rtol=1e-12)


def test_graded_cylinder_has_the_mesh_readers_tributary_rules():
    """Rings graded along the axis (unequal spacings): the generator's areas, masses and
    section widths are the dual cell's, as the mesh reader computes them from the quads."""
    from demshell.generate import graded_rings

    z = graded_rings(length=30e-3, fine=0.5e-3, zone=8e-3, coarse=2e-3, ratio=1.2)
    assert np.ptp(np.diff(z)) > 1e-3                       # truly unequal spacings
    made = cylinder(n_around=12, n_along=len(z), length=30e-3, material=ALUMINIUM_A6063_T6, rings=z)
    read = mesh.from_quads(made.positions, made.cells, thickness=made.thickness, material=made.material)
    assert_same_model(read, made, rtol=1e-12)


def two_part_plate():
    """A 4 x 2 cell plate: the left half 'skin' (1 mm), the right half 'doubler' (2 mm)."""
    made = plate(nx=5, ny=3, dx=1e-3, thickness=1e-3, material=ALUMINIUM_A6063_T6)
    centre_x = made.positions[made.cells].mean(axis=1)[:, 0]
    return made, {"skin": centre_x < 2e-3, "doubler": centre_x > 2e-3}


def test_parts_carry_their_thickness_material_and_mass(tmp_path):
    made, sets = two_part_plate()
    path = tmp_path / "parts.inp"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        meshio.write(path, meshio.Mesh(made.positions, [("quad", made.cells)],
                                       cell_sets={k: [np.flatnonzero(v)] for k, v in sets.items()},
                                       point_sets={"fixed": np.flatnonzero(made.positions[:, 0] == 0.0)}))
    assert mesh.element_sets(path) == {"skin": 4, "doubler": 4}
    model = mesh.read(path, thickness={"skin": 0.5e-3, "doubler": 0.8e-3},
                      material={"skin": ALUMINIUM_A6063_T6, "doubler": STEEL})
    # node mass: rho h A / 4 of each element around it
    area = 1e-6
    x = model.positions[:, 0]
    expected = np.zeros(len(x))
    for cell, centre in zip(model.cells, model.positions[model.cells].mean(axis=1)[:, 0]):
        rho_h = ALUMINIUM_A6063_T6.rho * 0.5e-3 if centre < 2e-3 else STEEL.rho * 0.8e-3
        expected[cell] += rho_h * area / 4
    assert np.allclose(model.masses, expected, rtol=1e-12)
    assert model.masses.sum() == pytest.approx(area * 4 * (ALUMINIUM_A6063_T6.rho * 0.5e-3 + STEEL.rho * 0.8e-3),
                                               rel=1e-12)
    # links inside a part take its section; the links on the interface x = 2 mm (along y)
    # have half their width on either side: equal shares go to the thinner part
    links = by_link(model)
    for (a, b), (width, h, k) in links.items():
        xa, xb = x[a], x[b]
        if max(xa, xb) <= 2e-3 and not (xa == xb == 2e-3):
            assert (h, model.material_table[k]) == (0.5e-3, ALUMINIUM_A6063_T6)
        elif min(xa, xb) >= 2e-3 and not (xa == xb == 2e-3):
            assert (h, model.material_table[k]) == (0.8e-3, STEEL)
        else:
            assert (h, model.material_table[k]) == (0.5e-3, ALUMINIUM_A6063_T6)
    info = write_data(model, tmp_path / "parts.data")
    assert {(t.thickness, t.material) for t in info["bond_types"]} == {(0.5e-3, 0), (0.8e-3, 1)}
    assert set(model.groups) >= {"skin", "doubler", "fixed", "all"}
    assert np.array_equal(np.sort(model.groups["fixed"]), np.flatnonzero(x == 0.0))


def test_gmsh_physical_groups_become_parts_and_node_sets(tmp_path):
    made, sets = two_part_plate()
    left = np.flatnonzero(made.positions[:, 0] == 0.0)
    lines = np.column_stack([left[:-1], left[1:]])
    tags = np.where(sets["skin"], 1, 2)
    m = meshio.Mesh(made.positions, [("quad", made.cells), ("line", lines)],
                    cell_data={"gmsh:physical": [tags, np.full(len(lines), 3)],
                               "gmsh:geometrical": [tags, np.full(len(lines), 1)]},
                    field_data={"skin": np.array([1, 2]), "doubler": np.array([2, 2]),
                                "clamped_edge": np.array([3, 1])})
    path = tmp_path / "parts.msh"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        meshio.write(path, m, file_format="gmsh22", binary=False)
    model = mesh.read(path, thickness={"skin": 0.5e-3, "doubler": 0.8e-3}, material=ALUMINIUM_A2024_T4)
    assert np.array_equal(np.sort(model.groups["clamped_edge"]), left)
    assert len(model.materials) == 1 and set(np.unique(model.bond_thickness)) == {0.5e-3, 0.8e-3}


def quad_mesh(points, quads):
    return np.asarray(points, dtype=float), np.asarray(quads)


SQUARE = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]]
# element lists that break one rule each (node indices into SQUARE and its variants)
BAD_MESHES = {
    "repeated node": (SQUARE, [[0, 1, 1, 3]], "element 1 is degenerate: its nodes [1, 2, 2, 4] repeat"),
    "zero area": ([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], [[0, 1, 2, 3]], "is degenerate: zero area"),
    "symmetric bow-tie": (SQUARE, [[0, 1, 3, 2]], "is degenerate: zero area (collinear nodes, or nodes out "
                          "of cyclic order whose halves cancel)"),
    "bow-tie": ([[0, 0, 0], [2, 0, 0], [0, 2, 0], [1, 3, 0]], [[0, 1, 2, 3]],
                "is not convex or its nodes are not in cyclic order"),
    "non-convex": ([[0, 0, 0], [2, 0, 0], [0.5, 0.5, 0], [0, 2, 0]], [[0, 1, 2, 3]],
                   "is not convex or its nodes are not in cyclic order"),
    "duplicate element": (SQUARE, [[0, 1, 2, 3], [1, 2, 3, 0]], "elements [1, 2] are duplicates"),
    "coincident nodes": (SQUARE + [[1, 0, 0], [1, 1, 0]], [[0, 1, 2, 3], [6, 4, 5, 7]],
                         "nodes [2, 7] coincide: the mesh is not merged"),
    "three elements on an edge": (SQUARE + [[1, 0, 1], [1, 1, 1]],
                                  [[0, 1, 2, 3], [1, 4, 5, 2], [1, 6, 7, 2]],
                                  "the surface is not manifold: the edge between nodes 2 and 3 belongs to 3"),
    "sheets touching at a node": (SQUARE[:4] + [[2, 1, 0], [2, 2, 0], [1, 2, 0]],
                                  [[0, 1, 2, 3], [2, 4, 5, 6]],
                                  "the surface is not manifold at node 3"),
}


@pytest.mark.parametrize("case", sorted(BAD_MESHES))
def test_bad_mesh_is_refused_with_a_clear_message(case):
    points, quads, message = BAD_MESHES[case]
    with pytest.raises(mesh.MeshError) as err:
        mesh.from_quads(*quad_mesh(points, quads), thickness=0.01, material=ALUMINIUM_A6063_T6,
                        check_units=False)
    assert message in str(err.value)


def moebius_band(n=12, width=0.2):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    points = []
    for s in (-width, width):
        points.append(np.column_stack([(1 + s * np.cos(t / 2)) * np.cos(t),
                                       (1 + s * np.cos(t / 2)) * np.sin(t), s * np.sin(t / 2)]))
    points = np.vstack(points)
    quads = [[k, (k + 1) % n, n + (k + 1) % n, n + k] for k in range(n - 1)]
    quads.append([n - 1, n, 0, 2 * n - 1])         # the half twist: the last cell joins top to bottom
    return points, np.array(quads)


FILE_CASES = {
    "triangles": (lambda p: meshio.Mesh(p, [("triangle", np.array([[0, 1, 2]]))]),
                  "1 triangle element(s): triangles are not supported"),
    "second-order quads": (lambda p: meshio.Mesh(p, [("quad8", np.array([[0, 1, 2, 3, 0, 1, 2, 3]]))]),
                           "use first-order quadrilaterals"),
    "volume mesh": (lambda p: meshio.Mesh(p, [("hexahedron", np.array([[0, 1, 2, 3, 0, 1, 2, 3]]))]),
                    "this is a volume mesh"),
}


@pytest.mark.parametrize("case", sorted(FILE_CASES))
def test_unsupported_cells_are_refused(tmp_path, case):
    make, message = FILE_CASES[case]
    path = tmp_path / "bad.vtu"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        meshio.write(path, make(np.array(SQUARE[:4], dtype=float)))
    with pytest.raises(mesh.MeshError) as err:
        mesh.read(path, thickness=0.01, material=ALUMINIUM_A6063_T6)
    assert message in str(err.value)


def test_non_orientable_surface_is_refused():
    with pytest.raises(mesh.MeshError, match="the surface is not orientable"):
        mesh.from_quads(*moebius_band(), thickness=0.01, material=ALUMINIUM_A6063_T6)


def test_closed_surface_is_turned_outward():
    cube = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], dtype=float)
    faces = np.array([[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]])
    faces[[1, 3]] = faces[[1, 3]][:, ::-1]           # two faces given inward
    model = mesh.from_quads(cube, faces, thickness=0.01, material=ALUMINIUM_A6063_T6)
    outward = (model.positions - 0.5) / np.linalg.norm(model.positions - 0.5, axis=1)[:, None]
    assert np.allclose(model.normals, outward, atol=1e-12)


UNIT_CASES = {
    "mesh in mm read as m": (dict(unit_scale=1.0), "the median element edge 2.5 m is 5000 times its thickness 0.0005 m: is the mesh in mm? "
                                                    "Pass unit_scale=1e-3"),
    "thickness larger than the cells": (dict(unit_scale=1e-6), "shorter than its thickness"),
    "part not in the mesh": (dict(unit_scale=1e-3, thickness={"wing": 5e-4}),
                             "part(s) ['wing'] are not element sets of the mesh; it has none"),
    "bad unit scale": (dict(unit_scale=-1.0), "unit_scale must be finite and > 0, got -1.0"),
}


@pytest.mark.parametrize("case", sorted(UNIT_CASES))
def test_unit_mistakes_are_refused(tmp_path, case):
    made = GENERATORS["plate"]()
    path = tmp_path / "plate.vtu"
    write_mesh(path, made.positions * 1e3 / 0.5, made.cells)          # 2 mm cells, in mm
    options = dict(thickness=5e-4, material=ALUMINIUM_A6063_T6) | UNIT_CASES[case][0]
    with pytest.raises(ValueError) as err:
        mesh.read(path, **options)
    assert UNIT_CASES[case][1] in str(err.value)


def test_elements_outside_every_part_are_refused():
    made, sets = two_part_plate()
    with pytest.raises(mesh.MeshError, match=r"4 element\(s\) \(the first is element 3\) lie in none of the parts \['skin'\]"):
        mesh.from_quads(made.positions, made.cells, thickness={"skin": 1e-3}, material=ALUMINIUM_A6063_T6,
                        element_sets=sets)


# --- patch test and cantilever on an irregular quadrilateral mesh (LAMMPS runs)

def irregular_plate(nx, ny, lx, ly, *, jitter, seed=1):
    """A grid of nx x ny nodes whose nodes are moved by up to `jitter` spacings (boundary
    nodes along their edge, corners not at all): quadrilaterals of every shape."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    i, j = i.ravel().astype(float), j.ravel().astype(float)
    di, dj = rng.uniform(-jitter, jitter, i.size), rng.uniform(-jitter, jitter, i.size)
    di[(i == 0) | (i == nx - 1)] = 0.0
    dj[(j == 0) | (j == ny - 1)] = 0.0
    points = np.column_stack([(i + di) * lx / (nx - 1), (j + dj) * ly / (ny - 1)])
    index = np.arange(nx * ny).reshape(ny, nx)
    quads = np.column_stack([index[:-1, :-1].ravel(), index[:-1, 1:].ravel(),
                             index[1:, 1:].ravel(), index[1:, :-1].ravel()])
    sets = {"left": index[:, 0], "right": index[:, -1], "bottom": index[0, :], "top": index[-1, :]}
    return mesh.from_quads(points, quads, thickness=0.5e-3, material=ALUMINIUM_A6063_T6, node_sets=sets)


def run_in_process(deck):
    from lammps import lammps

    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        lmp.file(str(deck))
        return np.array(lmp.gather_atoms("x", 1, 3)).reshape(-1, 3)
    finally:
        lmp.close()


def edge_tributary(model, name, axis):
    """Nodes of a straight edge sorted along it and the edge length each carries."""
    ids = model.groups[name]
    ids = ids[np.argsort(model.positions[ids, axis])]
    seg = np.diff(model.positions[ids, axis])
    share = np.zeros(len(ids))
    share[:-1] += 0.5 * seg
    share[1:] += 0.5 * seg
    return ids, share


def per_atom_load(load, component):
    """Commands applying load[k] to atom k + 1 along `component` (0, 1, 2)."""
    force = ["0", "0", "0"]
    force[component] = "v_load"
    return "\n".join(["fix             load all property/atom d_load", "set group all d_load 0.0",
                      *[f"set atom {k + 1} d_load {float(load[k])!r}" for k in np.flatnonzero(load)],
                      "variable        load atom d_load", f"fix push all addforce {' '.join(force)}"])


def solve(model, workdir, run, *, omega, periods, poisson, group="all"):
    dt = 0.5 * critical_timestep(model, poisson=poisson)
    steps = int(periods * 2 * math.pi / omega / dt)
    block = "\n".join(["fix             poisson all dem/shell/poisson" if poisson else "",
                       f"timestep        {dt!r}", f"fix             integrate {group} nve/dem/shell",
                       run, _damped_static_block(omega=omega, node_mass=float(model.masses.max()),
                                                 diameter=model.diameter, group=group),
                       f"run             {steps}"])
    return run_in_process(write_case(model, workdir, name="case", run_block=block, absolute_data=True))


def patch_deviation(model, workdir, *, poisson, eps=1e-4):
    """Boundary nodes held at the uniaxial-stress state (eps, -nu eps or 0), interior free:
    largest interior deviation from that affine state over eps L."""
    x0 = model.positions
    lx, ly = float(np.ptp(x0[:, 0])), float(np.ptp(x0[:, 1]))
    ey = -model.material.nu * eps if poisson else 0.0
    edge = np.unique(np.concatenate([model.groups[g] for g in ("left", "right", "bottom", "top")]))
    model.groups["edge"] = edge
    run = "\n".join(["run 0", f"displace_atoms all ramp x 0 {eps * lx!r} x 0 {lx!r} units box",
                     f"displace_atoms all ramp y 0 {ey * ly!r} y 0 {ly!r} units box",
                     "fix hold edge setforce 0 0 0"])
    omega = math.pi * math.sqrt(model.material.E / model.material.rho) / max(lx, ly)
    x = solve(model, workdir, run, omega=omega, periods=32, poisson=poisson)
    affine = x0 * [1 + eps, 1 + ey, 1]
    interior = np.setdiff1d(np.arange(len(x0)), edge)
    return float(np.linalg.norm(x[interior] - affine[interior], axis=1).max() / (eps * max(lx, ly)))


def uniaxial_traction(model, workdir, *, poisson):
    """Free plate pulled by sigma on its x edges: eps_y / eps_x and sigma / (E eps_x)."""
    x0 = model.positions
    lx, ly = float(np.ptp(x0[:, 0])), float(np.ptp(x0[:, 1]))
    sigma = 1e-4 * model.material.E
    load = np.zeros(len(x0))
    for name, sign in (("left", -1.0), ("right", 1.0)):
        ids, share = edge_tributary(model, name, 1)
        load[ids] += sign * sigma * model.thickness * share
    omega = math.pi * math.sqrt(model.material.E / model.material.rho) / max(lx, ly)
    x = solve(model, workdir, per_atom_load(load, 0), omega=omega, periods=32, poisson=poisson)
    g = model.groups
    ex = (x[g["right"], 0].mean() - x[g["left"], 0].mean()) / lx - 1
    ey = (x[g["top"], 1].mean() - x[g["bottom"], 1].mean()) / ly - 1
    return ey / ex, sigma / (ex * model.material.E)


@pytest.mark.parametrize("poisson", [False, True], ids=["no-poisson", "poisson"])
def test_patch_test_is_exact_on_a_regular_mesh_read_from_arrays(tmp_path, poisson):
    model = irregular_plate(11, 11, 10e-3, 10e-3, jitter=0.0)
    assert patch_deviation(model, tmp_path, poisson=poisson) < 1e-9
    contraction, stiffness = uniaxial_traction(irregular_plate(11, 11, 10e-3, 10e-3, jitter=0.0), tmp_path,
                                               poisson=poisson)
    assert contraction == pytest.approx(-0.3 if poisson else 0.0, abs=1e-9)
    assert stiffness == pytest.approx(1.0, abs=1e-9)


def test_patch_test_on_an_irregular_mesh_measured(tmp_path, figure):
    """Not exact: nodes moved by up to a quarter spacing leave the interior 2.2 % of eps L
    off the affine state (with the Poisson coupling), eps_y/eps_x = -0.276 instead of -0.3
    (-7.9 %) and sigma/eps = 1.010 E. What limits it: the links' springs act along and
    across each link, with widths from the dual cell, so a lattice of skewed links is not
    isotropic (without the coupling it contracts by 0.013 eps_x where a square grid does
    not at all), and the coupling's transverse strain weights the other links' strains by
    sin^2 of their angle and by their areas over the atom's total area (the symmetric
    strains, the default), exact only for perpendicular links of one area; the mean of
    `transverse mean` gives 2.26 %, -0.284 (-5.2 %) and 1.007 E, but is not the gradient
    of an energy (test_poisson_symmetry.py). The figures are asserted as measured (a
    change shows), not as a bound of correctness."""
    model = irregular_plate(11, 11, 10e-3, 10e-3, jitter=0.25)
    deviation = patch_deviation(model, tmp_path / "patch", poisson=True)
    contraction, stiffness = uniaxial_traction(irregular_plate(11, 11, 10e-3, 10e-3, jitter=0.25),
                                               tmp_path / "traction", poisson=True)
    figure(contraction / -0.3 - 1, "", "irregular mesh: eps_y/eps_x against -nu")
    assert deviation == pytest.approx(0.02224, rel=0.01)
    assert contraction == pytest.approx(-0.27626, rel=1e-3)
    assert stiffness == pytest.approx(1.01010, rel=1e-3)


def cantilever_tip(model, workdir, *, poisson):
    """Tip deflection of the mesh clamped at x = 0, end load P at x = L (deflection 1e-4 L)."""
    x0 = model.positions
    length, width = float(np.ptp(x0[:, 0])), float(np.ptp(x0[:, 1]))
    inertia = theory.second_moment(width, model.thickness)
    m = model.material
    load_total = 1e-4 * length * 3 * m.E * inertia / length**3
    ids, share = edge_tributary(model, "right", 1)
    load = np.zeros(len(x0))
    load[ids] = load_total * share / width
    model.groups["clamped"] = model.groups["left"]
    model.groups["mobile"] = np.setdiff1d(np.arange(len(x0)), model.groups["left"])
    omega = theory.cantilever_frequency(mode=1, length=length, E=m.E, I=inertia, rho=m.rho,
                                        area=width * model.thickness)
    x = solve(model, workdir, per_atom_load(load, 2), omega=omega, periods=4, poisson=poisson,
              group="mobile")
    tip = float(np.sum(x[ids, 2] * share) / width)
    return tip / theory.cantilever_tip_deflection(load=load_total, length=length, E=m.E, I=inertia) - 1


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_cantilever_on_an_irregular_mesh(tmp_path, figure, seed):
    """10 x 4 mm strip, 11 x 5 nodes moved by up to a quarter spacing (three random
    meshes), against P L^3 / 3EI without the Poisson coupling (the lattice's nu = 0, so
    the plate is the beam): within 2 % (measured -1.34 %, +0.30 %, +1.25 %; the regular
    grid -0.23 %). The error depends on the mesh: on 11 x 3 nodes one of these meshes
    is 2.5 % too soft (its middle row carries the whole irregularity)."""
    error = cantilever_tip(irregular_plate(11, 5, 10e-3, 4e-3, jitter=0.25, seed=seed), tmp_path,
                           poisson=False)
    figure(error, "", f"irregular-mesh cantilever (seed {seed}) against P L^3/3EI")
    assert abs(error) < 0.02


def test_cantilever_on_the_regular_mesh_read_from_arrays(tmp_path):
    error = cantilever_tip(irregular_plate(11, 5, 10e-3, 4e-3, jitter=0.0), tmp_path, poisson=False)
    assert abs(error) < 0.005          # -0.23 %: ten cells along
