"""Curved shells: generators, and the Scordelis-Lo roof, pinched hemisphere, ring and
pressurised tube against their classical values (demshell.verify_curved).

Bands marked "regression band" hold the value measured when the test was written (a
deviation means the model changed), not an accuracy target; the targets of the issue
are asserted separately, as strict xfails where the lattice misses them today.
"""

import math

import numpy as np
import pytest

from demshell import verify_curved as vc
from demshell.curved import hemisphere, ring, roof
from demshell.generate import Material

MAT = Material(E=1.0e7, nu=0.3, rho=1.0)


# --- generators ---------------------------------------------------------------------

def test_roof_geometry_areas_widths_normals():
    m = roof(n_around=8, n_along=6, radius=25.0, length=50.0, half_angle_deg=40.0,
             thickness=0.25, material=MAT)
    assert m.positions.shape == (9 * 7, 3)
    assert len(m.bonds) == 8 * 7 + 9 * 6
    arc = 25.0 * math.radians(80.0)
    assert math.isclose(m.areas.sum(), arc * 50.0, rel_tol=1e-12)
    axis = m.positions.copy()
    axis[:, 1] = 0.0
    axis[:, 2] += 25.0                     # centre of the arc at z = -R
    assert np.allclose(m.normals, axis / 25.0, atol=1e-12)   # outward (upward) normals
    # widths: cell size across the link along the surface, halved on edges
    d = m.bond_lengths
    around = np.isclose(m.positions[m.bonds[:, 0], 1], m.positions[m.bonds[:, 1], 1])
    assert set(np.round(m.bond_widths[around], 12)) == {round(50.0 / 6, 12), round(25.0 / 6, 12)}
    assert set(np.round(m.bond_widths[~around], 12)) == {round(arc / 8, 12), round(arc / 16, 12)}
    # each family covers the surface once with arc lengths (chords are shorter)
    assert math.isclose((m.bond_widths[~around] * d[~around]).sum(), arc * 50.0, rel_tol=1e-12)
    assert set(m.groups["edge_mid"]) == {3 * 9, 3 * 9 + 8}
    assert m.positions[m.groups["crown_mid"][0]].tolist() == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)


def test_hemisphere_geometry():
    m = hemisphere(n_meridian=6, radius=10.0, thickness=0.04, material=MAT)
    assert m.positions.shape == (24 * 7, 3)
    assert np.allclose(np.linalg.norm(m.positions, axis=1), 10.0)
    assert np.allclose(m.normals * 10.0, m.positions)
    assert math.isclose(m.areas.sum(), 2 * math.pi * 100.0 * math.sin(math.radians(72.0)),
                        rel_tol=1e-12)
    assert np.allclose(m.positions[m.groups["load_out"]], [[10.0, 0.0, 0.0], [-10.0, 0.0, 0.0]],
                       atol=1e-12)
    assert np.allclose(m.positions[m.groups["load_in"]], [[0.0, 10.0, 0.0], [0.0, -10.0, 0.0]],
                       atol=1e-12)
    top = math.radians(72.0)
    assert np.allclose(m.positions[m.groups["hole_edge"], 2], 10.0 * math.sin(top))


def test_ring_geometry():
    m = ring(n=16, radius=10.0, width=1.0, thickness=0.1, material=MAT)
    assert len(m.bonds) == 16
    assert math.isclose(m.areas.sum(), 2 * math.pi * 10.0, rel_tol=1e-12)
    assert np.allclose(m.normals * 10.0, m.positions)


@pytest.mark.parametrize("make,kwargs,match", [
    (roof, dict(n_around=1), "n_around"),
    (roof, dict(half_angle_deg=180.0), "half_angle_deg"),
    (roof, dict(radius=-1.0), "radius"),
    (roof, dict(thickness=30.0), "thickness"),
    (hemisphere, dict(n_around=18), "multiple of 4"),
    (hemisphere, dict(hole_deg=90.0), "hole_deg"),
    (hemisphere, dict(n_meridian=1.5), "n_meridian"),
    (ring, dict(n=10), "multiple of 4"),
    (ring, dict(width=0.0), "width"),
])
def test_generators_reject_bad_input(make, kwargs, match):
    base = {
        roof: dict(n_around=4, n_along=4, radius=25.0, length=50.0, half_angle_deg=40.0,
                   thickness=0.25, material=MAT),
        hemisphere: dict(n_meridian=4, radius=10.0, thickness=0.04, material=MAT),
        ring: dict(n=16, radius=10.0, width=1.0, thickness=0.1, material=MAT),
    }[make]
    with pytest.raises(ValueError, match=match):
        make(**{**base, **kwargs})


def test_generators_take_keywords_only():
    with pytest.raises(TypeError):
        ring(16, 10.0, 1.0, 0.1, MAT)


# --- ring: pure bending of a curved beam ------------------------------------------------

def polygon_frame_coefficient(n: int) -> float:
    """Change of the loaded diameter / (P R^3/EI) of the polygonal frame that the lattice
    is: n straight chords, each link carrying one moment (its midpoint's, by statics) on
    the chord length, inextensible and shear-rigid (force method, closed form)."""
    a = 2 * math.pi / n
    phi = (np.arange(n) + 0.5) * a
    x = np.abs(np.cos(phi)) * math.cos(a / 2)        # link midpoints of the polygon
    return 2 * math.sin(a / 2) * float(np.sum((x - x.mean()) ** 2)) / 4


@pytest.mark.parametrize("n", [16, 32, 64])
def test_ring_is_the_polygonal_frame(tmp_path, n, figure):
    """The ring's whole error is the polygon's: the lattice reproduces the closed-form
    polygonal frame to 0.1 % (the rest is its shear and axial compliance), which
    converges to the curved beam as -0.63 (2 pi / n)^2."""
    c = vc.ring_diametral(workdir=tmp_path, n=n)
    print(c, c.details["last_change"])
    figure(100 * c.rel_error, "%", f"ring {n} nodes, loaded diameter")
    assert c.details["converged"] and c.details["last_change"] < 1e-6
    frame = polygon_frame_coefficient(n)
    assert abs(c.measured / frame - 1) < 1e-3
    assert abs(c.rel_error / (2 * math.pi / n) ** 2 + 0.63) < 0.02
    if n >= 64:
        assert abs(c.rel_error) < 0.01           # the 1 % target


# --- tube under internal pressure: membrane ----------------------------------------------

def tube_prediction(n: int, nu: float, poisson: bool, weights: str | None = None,
                    transverse: str | None = None) -> float:
    """w / (p R^2 / E h) of the lattice tube: arc/chord (the load on the arc's tributary
    area, the stretch of the chord) and, with the Poisson fix, 1/f with f its hoop
    stiffness factor (see README, Curved shells).

    Tangent weights (the default): the two chords of a row are opposite in the atom's
    tangent plane, so a hoop link's transverse links are exactly the axial ones and an
    axial link's the hoop ones, the flat grid's rule: the open ends' sigma_x = 0 gives
    eps_x = -nu eps_theta and sigma_theta = E/(1-nu^2) (1 - nu^2) eps_theta = E eps_theta,
    f = 1, the value without the fix. Chord weights: the neighbouring chord of the row
    counts as transverse with weight s = sin^2(2 pi / n); a hoop link's transverse strain
    is then (s eps_theta + 2 eps_x) / (2 + s) with the mean (transverse mean) and
    (s eps_theta + 2 eps_x) / 2 with the symmetric strains (the default: each atom's four
    links of one area, over their total area), so f = [1 + nu (s - 2 nu) / (2 + s)] /
    (1 - nu^2) or [1 + nu (s - 2 nu) / 2] / (1 - nu^2)."""
    a = 2 * math.pi / n
    ratio = a / (2 * math.sin(a / 2))
    if not poisson or weights in (None, "tangent"):
        return ratio
    s = math.sin(a) ** 2
    share = (2 + s) if transverse == "mean" else 2.0
    f = (1 + nu * (s - 2 * nu) / share) / (1 - nu**2)
    return ratio / f


@pytest.mark.parametrize("n,poisson,weights,transverse", [
    (16, False, None, None), (16, True, None, None), (16, True, "chord", None), (16, True, "chord", "mean"),
    (32, False, None, None), (32, True, None, None), (32, True, "chord", None), (32, True, "chord", "mean")])
def test_tube_pressure(tmp_path, n, poisson, weights, transverse, figure):
    c = vc.tube_pressure(workdir=tmp_path, n=n, poisson=poisson, weights=weights, transverse=transverse)
    print(c, c.details["last_change"])
    figure(100 * c.rel_error, "%", f"tube {n} around, poisson={poisson}"
           + (f" weights {weights}" if weights else "") + (f" transverse {transverse}" if transverse else ""))
    assert c.details["converged"] and c.details["last_change"] < 1e-6
    # the lattice's value, to 0.05 % (end rings)
    assert abs(c.measured / c.theory / tube_prediction(n, 0.3, poisson, weights, transverse) - 1) < 5e-4
    if weights != "chord" or n >= 32:
        assert abs(c.rel_error) < 0.01           # the 1 % target


#: measured with the end rings' strips at their centroids (ShellModel.edge_strips), with the
#: Poisson fix: regression bands, +-0.1 points
TUBE_EDGE_STRIPS_MEASURED = {16: 0.06404, 32: 0.00081}


def test_tube_pressure_with_edge_strips(tmp_path):
    """The cost of the edge strips: the pressure on an end ring's nodes acts a quarter
    cell outside its hoop strip's line, which bends the open ends: +6.40 % at 16 around
    (lumped +0.645 %), -20.5 % at 8, converging to the lumped value from 32 (+0.081 %
    against +0.161 %) and 64 (both +0.040 %). Why edge strips are not the default."""
    for n, measured in TUBE_EDGE_STRIPS_MEASURED.items():
        c = vc.tube_pressure(workdir=tmp_path / f"n{n}", n=n, edge_strips=True)
        print(c, c.details["last_change"])
        assert c.details["converged"] and c.details["last_change"] < 1e-6
        assert abs(c.rel_error - measured) < 0.001


# --- Scordelis-Lo roof -------------------------------------------------------------------

#: measured free-edge deflection error at n x n cells (regression bands, +-0.3 points)
ROOF_MEASURED = {8: -0.19945, 16: -0.08222, 32: -0.02849}


@pytest.fixture(scope="module")
def roof_results(tmp_path_factory):
    work = tmp_path_factory.mktemp("roof")
    return {n: vc.scordelis_lo(workdir=work / f"n{n}", n=n) for n in (8, 16)}


def _roof_converges_from_below(results, measured):
    """Each mesh converged and within +-0.3 points of its measured error, the error
    negative (too stiff) and smaller at 16 x 16 than at 8 x 8."""
    for n, c in results.items():
        print(c, c.details["last_change"])
        assert c.details["converged"] and c.details["last_change"] < 1e-6
        assert abs(c.rel_error - measured[n]) < 0.003
    assert results[8].rel_error < results[16].rel_error < 0.0


def test_scordelis_lo_converges_from_below(roof_results, figure):
    """Too stiff, error falling with refinement (regression band around the measured
    values; not an accuracy target)."""
    _roof_converges_from_below(roof_results, ROOF_MEASURED)
    figure(100 * roof_results[16].rel_error, "%", "Scordelis-Lo 16x16, free-edge deflection")


@pytest.mark.xfail(strict=True, reason="measured -8.2 % at 16 x 16 cells (whole roof): the "
                   "lumped lattice is too stiff on coarse curved meshes (README, Curved shells; "
                   "with consistent cells -2.45 %)")
def test_scordelis_lo_target(roof_results):
    assert abs(roof_results[16].rel_error) < 0.03


#: measured with the free edges' strips at their centroids (ShellModel.edge_strips):
#: regression bands, +-0.3 points
ROOF_EDGE_STRIPS_MEASURED = {8: 0.10447, 16: 0.02309}


def test_scordelis_lo_with_edge_strips(tmp_path, figure):
    """With the free edges' strips at their centroids (an option, not the default: see
    test_tube_pressure_with_edge_strips) the roof is no longer too stiff: +10.4 % at 8 x 8,
    +2.31 % at 16 x 16 (+0.14 % at 32 x 32, README), against -19.9 % and -8.2 % lumped:
    most of the lumped lattice's stiffness is its free edges' strips acting at the edges
    (the trapezoidal rule's second moment of the roof's section, +20 % at 8 cells)."""
    for n, measured in ROOF_EDGE_STRIPS_MEASURED.items():
        c = vc.scordelis_lo(workdir=tmp_path / f"n{n}", n=n, edge_strips=True)
        print(c, c.details["last_change"])
        assert c.details["converged"] and c.details["last_change"] < 1e-6
        assert abs(c.rel_error - measured) < 0.003
    figure(100 * c.rel_error, "%", "Scordelis-Lo 16x16 with edge strips, free-edge deflection")


#: measured with consistent cells (ShellModel.cell_coupling = "consistent"): regression
#: bands, +-0.3 points
ROOF_CONSISTENT_MEASURED = {8: -0.04775, 16: -0.02451}


@pytest.fixture(scope="module")
def roof_consistent(tmp_path_factory):
    folder = tmp_path_factory.mktemp("roof_consistent")
    return {n: vc.scordelis_lo(workdir=folder / f"n{n}", n=n, cell_coupling="consistent")
            for n in ROOF_CONSISTENT_MEASURED}


def test_scordelis_lo_with_consistent_cells(roof_consistent, figure):
    """With each cell's strain linear across it (bond_coeff ... cells consistent) the
    roof's sections are integrated as linear elements integrate them: -4.78 % at 8 x 8,
    -2.45 % at 16 x 16 (-1.21 % at 32 x 32, README), against -19.9 % and -8.2 % lumped,
    still from below (too stiff), with the nodal loads where they act."""
    _roof_converges_from_below(roof_consistent, ROOF_CONSISTENT_MEASURED)
    figure(100 * roof_consistent[16].rel_error, "%",
           "Scordelis-Lo 16x16 with consistent cells, free-edge deflection")


def test_scordelis_lo_target_with_consistent_cells(roof_consistent):
    """Issue 16's target, 3 % at 16 x 16 cells on the whole roof, with consistent cells
    (the lumped lattice misses it: test_scordelis_lo_target)."""
    assert abs(roof_consistent[16].rel_error) < 0.03


#: measured with consistent cells keeping 1 % of the strips' own in-plane bending
#: (ShellModel.drilling = 0.01): regression bands, +-0.3 points
ROOF_DRILLING_MEASURED = {8: +0.02300, 16: -0.00135}


def test_scordelis_lo_with_a_drilling_share(tmp_path):
    """With the cells carrying the strips' in-plane bending and 1 % of the strips' own
    spring kept as a drilling stiffness: +2.30 % at 8 x 8 (now too flexible), -0.135 % at
    16 x 16 (-0.494 % at 32 x 32, README), within the issue's 3 % from 8 x 8."""
    for n, measured in ROOF_DRILLING_MEASURED.items():
        c = vc.scordelis_lo(workdir=tmp_path / f"n{n}", n=n, cell_coupling="consistent", drilling=0.01)
        print(c, c.details["last_change"])
        assert c.details["converged"] and c.details["last_change"] < 1e-6
        assert abs(c.rel_error - measured) < 0.003
        assert abs(c.rel_error) < 0.03


def test_scordelis_lo_is_linear(tmp_path):
    full, half, diff = vc.linearity(vc.scordelis_lo, workdir=tmp_path, n=8)
    print(full, half, diff)
    assert abs(diff) < 3e-4          # measured 9.8e-5: geometric nonlinearity at 1e-3 of the load


@pytest.mark.stress
def test_scordelis_lo_fine(tmp_path, figure):
    c = vc.scordelis_lo(workdir=tmp_path, n=32)
    print(c, c.details["last_change"])
    figure(100 * c.rel_error, "%", "Scordelis-Lo 32x32, free-edge deflection")
    assert c.details["converged"]
    assert abs(c.rel_error - ROOF_MEASURED[32]) < 0.003


@pytest.mark.stress
def test_scordelis_lo_fine_with_consistent_cells(tmp_path, figure):
    """32 x 32 with consistent cells: -1.208 % (regression band)."""
    c = vc.scordelis_lo(workdir=tmp_path, n=32, cell_coupling="consistent")
    print(c, c.details["last_change"])
    figure(100 * c.rel_error, "%", "Scordelis-Lo 32x32 with consistent cells, free-edge deflection")
    assert c.details["converged"]
    assert abs(c.rel_error - (-0.01208)) < 0.003


@pytest.mark.stress
def test_scordelis_lo_fine_with_edge_strips(tmp_path, figure):
    """32 x 32 with the free edges' strips at their centroids: +0.138 % (regression band)."""
    c = vc.scordelis_lo(workdir=tmp_path, n=32, edge_strips=True)
    print(c, c.details["last_change"])
    figure(100 * c.rel_error, "%", "Scordelis-Lo 32x32 with edge strips, free-edge deflection")
    assert c.details["converged"]
    assert abs(c.rel_error - 0.00138) < 0.003


# --- pinched hemisphere -------------------------------------------------------------------

#: measured radial displacement error with the Poisson fix (regression bands, +-0.5 points),
#: with its tangent weights (the default) and with `weights chord` (the weights before the
#: tangent ones), both with the symmetric transverse strains (the default; with
#: `transverse mean` -0.91960 / -0.22666, chord -0.91983 / -0.23057)
HEMISPHERE_MEASURED = {(4, None): -0.91960, (8, None): -0.22654,
                       (4, "chord"): -0.91971, (8, "chord"): -0.22825}


def _hemisphere_checked(workdir, n, weights=None):
    c = vc.pinched_hemisphere(workdir=workdir, n=n, weights=weights)
    print(c, c.details)
    assert c.details["converged"] and c.details["last_change"] < 1e-6
    assert abs(c.details["uout"] / c.details["uin"] - 1) < 1e-4   # symmetric response
    assert abs(c.rel_error - HEMISPHERE_MEASURED[n, weights]) < 0.005      # regression band
    return c


@pytest.mark.parametrize("weights", [None, "chord"])
def test_pinched_hemisphere_coarse(tmp_path, weights):
    """4 cells along the meridian: far too stiff (regression band; the case's set-up)."""
    _hemisphere_checked(tmp_path, 4, weights)


@pytest.mark.stress
def test_pinched_hemisphere_converges(tmp_path, figure):
    """8 cells: the error falls fast with refinement (regression band)."""
    e4 = HEMISPHERE_MEASURED[4, None]
    e8 = _hemisphere_checked(tmp_path, 8).rel_error
    assert e4 < e8 < 0.0
    figure(100 * e8, "%", "pinched hemisphere 8 cells along the meridian")


#: measured with consistent cells keeping 1 % of the strips' own in-plane bending
#: (regression bands, +-0.5 points; N = 16: -1.937 %, 226 s, README)
HEMISPHERE_DRILLING_MEASURED = {4: -0.21081, 8: -0.04617}


def test_pinched_hemisphere_with_a_drilling_share(tmp_path, figure):
    """With consistent cells and drilling 0.01 the hemisphere's membrane locking mostly
    goes: -21.1 % at N = 4 and -4.62 % at N = 8 (within the issue's 5 %, set for N = 16)
    against -91.8 % and -22.3 % with the strips' full own in-plane bending."""
    for n, measured in HEMISPHERE_DRILLING_MEASURED.items():
        c = vc.pinched_hemisphere(workdir=tmp_path / f"n{n}", n=n, cell_coupling="consistent",
                                  drilling=0.01)
        print(c, c.details)
        assert c.details["converged"] and c.details["last_change"] < 1e-6
        assert abs(c.details["uout"] / c.details["uin"] - 1) < 1e-4
        assert abs(c.rel_error - measured) < 0.005
    assert abs(c.rel_error) < 0.05
    figure(100 * c.rel_error, "%", "pinched hemisphere 8 cells, consistent cells, drilling 0.01")


# --- diagnostic spring overrides -----------------------------------------------------------

@pytest.mark.parametrize("knob,changed", [
    ("membrane", {"normal", "shear"}), ("bending", {"bending", "twist"}),
    ("inplane", {"inplane"}), ("shear_twist", {"shear", "twist"})])
def test_spring_overrides_scale_one_family(knob, changed):
    """The bond_coeff overrides of verify_curved multiply exactly the named springs."""
    from demshell.generate import write_data
    from demshell.section import bond_stiffness
    m = roof(n_around=4, n_along=4, radius=25.0, length=50.0, half_angle_deg=40.0,
             thickness=0.25, material=Material(E=4.32e8, nu=0.0, rho=1.0))
    from demshell.lammps_input import _bond_type_table
    _, types = _bond_type_table(m, 1e-9)
    text, largest = vc.spring_overrides(m, types, {knob: 1.7})
    assert largest == 1.7
    for line, t in zip(text.splitlines(), types):
        _, _, E, nu, h, width = line.split()[:6]
        before = bond_stiffness(E=m.material.E, nu=0.0, thickness=m.thickness, width=t.width, d0=1.0)
        after = bond_stiffness(E=float(E), nu=float(nu), thickness=float(h), width=float(width), d0=1.0)
        for name in ("normal", "shear", "twist", "bending", "inplane"):
            ratio = float(getattr(after, name) / getattr(before, name))
            assert ratio == pytest.approx(1.7 if name in changed else 1.0, rel=1e-12), name


def test_spring_overrides_reject_bad_knobs():
    m = ring(n=8, radius=1.0, width=0.1, thickness=0.01, material=Material(E=1.0, nu=0.0, rho=1.0))
    with pytest.raises(ValueError, match="knobs"):
        vc.spring_overrides(m, [], {"normal": 2.0})
    with pytest.raises(ValueError, match="nu"):
        vc.spring_overrides(m, [], {"shear_twist": 0.5})


@pytest.mark.stress
def test_pinched_hemisphere_target(tmp_path, figure):
    """The issue's target, 5 % at 16 cells along the meridian (full model, 16 x 64 cells),
    with the Poisson fix. Measured with its tangent weights and symmetric transverse
    strains (the defaults) -3.189 % (0.0910021, last change 1.5e-9 at tol 1e-7, 220 s on
    one rank; the run is long: 11 quarter periods of about 1.4 10^5 steps on 1088 nodes);
    with `transverse mean` -3.195 % (0.0909967), with the former chord weights and the
    mean -3.345 % (0.0908559)."""
    c = vc.pinched_hemisphere(workdir=tmp_path, n=16, tol=1e-5)
    print(c, c.details)
    figure(100 * c.rel_error, "%", "pinched hemisphere 16 cells along the meridian")
    assert c.details["converged"]
    assert abs(c.rel_error) < 0.05
    assert abs(c.rel_error - (-0.03189)) < 0.005      # regression band, as the coarser ones


def test_verify_report_writes_tables(tmp_path, monkeypatch):
    """`demshell verify` (verify_curved.report) on the coarsest meshes: both files, one
    table per study, the linearity line."""
    import json
    for name, meshes in {"scordelis_lo": (4,), "pinched_hemisphere": (4,),
                         "ring_diametral": (8,), "tube_pressure": (8,)}.items():
        monkeypatch.setitem(vc.REPORT_MESHES, name, (meshes, meshes))
    result = vc.report(tmp_path, quick=True, progress=False)
    data = json.loads((tmp_path / "verify.json").read_text())
    assert len(data["studies"]) == 7 and data == json.loads(json.dumps(result))
    text = (tmp_path / "verify.md").read_text()
    assert text.count("| mesh | nodes |") == 7 and "Linearity" in text
    assert all(r["converged"] for s in data["studies"] for r in s["rows"])
