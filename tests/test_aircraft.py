"""Aircraft scene: generator geometry (counts, areas, mass, normals, factors), refused
shapes, a coarse crash deck that starts and conserves energy before contact, and the
quick benchmark's report."""

import json
import math
import subprocess

import numpy as np
import pytest

from demshell.aircraft import (BOND_REGIONS, NODE_REGIONS, PAPER_ELEMENTS, PAPER_LOWER_FUSELAGE_FACTOR,
                               aircraft, spacing_for_elements)
from demshell.runner import parse_thermo, run_lammps, venv_bin
from demshell.scenes import AIRCRAFT_THERMO_COLUMNS, AircraftCrash, write_aircraft_case


@pytest.fixture(scope="module")
def plane():
    return aircraft()


def region(plane, name):
    return plane.node_region == NODE_REGIONS.index(name)


def bonds_in(plane, name):
    return plane.bond_region == BOND_REGIONS.index(name)


def test_default_resolution_is_the_papers_and_mass_is_126_t(plane):
    assert abs(plane.elements - PAPER_ELEMENTS) <= 5
    assert plane.elements == 2895
    assert plane.total_mass == pytest.approx(126000.0, rel=1e-12)
    assert plane.lower_fuselage_factor_solved
    assert 4.0 < plane.lower_fuselage_factor < 6.5          # the paper's 4.73, other geometry
    assert sum(plane.masses_by_region().values()) == pytest.approx(126000.0, rel=1e-12)
    # every node is bonded, mirror symmetry about the x-z plane
    assert np.bincount(plane.shell.bonds.ravel(), minlength=plane.elements).min() >= 2
    p = plane.shell.positions
    mirrored = {tuple(np.round(q * [1, -1, 1], 9)) for q in p}
    assert mirrored == {tuple(np.round(q, 9)) for q in p}


def test_paper_density_factors_verbatim():
    a = aircraft(spacing=1.5, lower_fuselage_density=PAPER_LOWER_FUSELAGE_FACTOR)
    assert a.lower_fuselage_factor == PAPER_LOWER_FUSELAGE_FACTOR and not a.lower_fuselage_factor_solved
    bands = a.lower_band > 0
    np.testing.assert_allclose(a.shell.density_factors[bands],
                               3.0 * 4.73 * np.array([1.0, 2.0, 4.0])[a.lower_band[bands] - 1])
    assert a.total_mass != pytest.approx(126000.0, rel=1e-3)


def test_areas_against_the_analytic_surfaces(plane):
    g = plane.geometry
    R, r_end, L_n, L_t = 3.0, 0.5, 6.0, 18.0
    e = math.sqrt(1 - R**2 / L_n**2)
    half_spheroid = math.pi * R**2 * (1 + L_n / (R * e) * math.asin(e))
    frustum = math.pi * (R + r_end) * math.hypot(L_t, R - r_end)
    cylinder = 2 * math.pi * R * (64.0 - L_n - L_t)
    # polyhedral cells inscribed in the surface: a little less than the analytic area
    analytic = half_spheroid + frustum + cylinder
    assert g["fuselage_skin_area"] == pytest.approx(analytic, rel=0.01)
    assert g["fuselage_skin_area"] < analytic
    planform = (11.0 + 3.0) / 2 * (30.0 - g["wing_root_y"])
    tilt = 0.5 * 0.12 * (3.0 - 11.0) / (30.0 - g["wing_root_y"])     # the skins' slope in y
    assert g["wing_skin_area"] == pytest.approx(4 * planform * math.hypot(1, tilt), rel=1e-9)
    assert plane.shell.areas.sum() == pytest.approx(
        g["fuselage_skin_area"] + g["wing_skin_area"] + g["tail_skin_area"], rel=1e-12)
    # the skin bonds' width x length sums to twice the cells' area (once per link family
    # on a grid); webs and root links carry their own strips
    s = plane.shell
    wing = np.isin(plane.node_region, [3, 4])[s.bonds]
    root_links = wing[:, 0] != wing[:, 1]
    webs = np.linalg.norm(s.bond_normals, axis=1) > 0
    skin = ~(webs | root_links)
    assert (s.bond_widths * s.bond_lengths)[skin].sum() == pytest.approx(2 * s.areas.sum(), rel=1e-12)


def test_normals_are_unit_and_outward(plane):
    s = plane.shell
    p, n = s.positions, s.normals
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
    tip = np.argmax(p[:, 0])
    fuselage = np.isin(plane.node_region, [0, 1, 2])
    fuselage[tip] = False
    assert np.sum(n[fuselage, 1:] * p[fuselage, 1:], axis=1).min() > 0     # away from the axis
    np.testing.assert_allclose(n[tip], [1.0, 0.0, 0.0])       # the nose tip, along the axis
    nose = region(plane, "nose")
    centre = np.array([64.0 - 6.0, 0.0, 0.0])
    assert np.sum(n[nose] * (p[nose] - centre), axis=1).min() > 0
    assert n[region(plane, "tail_cone"), 0].max() < 0         # the cone faces aft
    upper, lower = region(plane, "wing_upper"), region(plane, "wing_lower")
    assert n[upper, 2].min() > 0.99 and n[lower, 2].max() < -0.99
    assert np.all(n[upper | lower, 1] * p[upper | lower, 1] >= 0)   # tilted outboard, not inboard
    np.testing.assert_allclose(n[region(plane, "horizontal_tail")], [[0, 0, 1]] * region(plane, "horizontal_tail").sum())
    np.testing.assert_allclose(n[region(plane, "vertical_tail")], [[0, 1, 0]] * region(plane, "vertical_tail").sum())


def test_stiffness_factors_go_to_the_intended_bonds(plane):
    s = plane.shell
    expected = {"fuselage": 3.67, "wing_skin": 4.08, "rib": 10.0, "spar": 10.0, "wing_root": 50.0, "tail": 1.0}
    for name, factor in expected.items():
        sel = bonds_in(plane, name)
        assert sel.any()
        np.testing.assert_array_equal(s.stiffness_factors[sel], factor)
    wing = np.isin(plane.node_region, [3, 4])
    fuselage = np.isin(plane.node_region, [0, 1, 2])
    ends = wing[s.bonds]
    root_links = (wing[s.bonds[:, 0]] & fuselage[s.bonds[:, 1]]) | (fuselage[s.bonds[:, 0]] & wing[s.bonds[:, 1]])
    assert root_links.sum() == 2 * 2 * plane.geometry["wing_root_chord_nodes"]
    assert np.all(bonds_in(plane, "wing_root")[root_links])
    # the first bay: wing bonds with both ends on stations 0 and 1, and nothing else
    st = plane.wing_station[s.bonds]
    bay = ends.all(axis=1) & (st <= 1).all(axis=1)
    np.testing.assert_array_equal(bonds_in(plane, "wing_root"), bay | root_links)
    # webs: vertical, own normals (ribs along y, spars horizontal), none in the first bay
    for name in ("rib", "spar"):
        sel = bonds_in(plane, name)
        d = s.positions[s.bonds[sel, 1]] - s.positions[s.bonds[sel, 0]]
        np.testing.assert_allclose(d[:, :2], 0.0, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(s.bond_normals[sel], axis=1), 1.0)
        np.testing.assert_allclose(s.bond_normals[sel, 2], 0.0)
        assert (st[sel] >= 2).all()
    np.testing.assert_allclose(np.abs(s.bond_normals[bonds_in(plane, "rib"), 1]), 1.0)
    own = np.linalg.norm(s.bond_normals, axis=1) > 0
    assert own.sum() == plane.geometry["webs"]


def test_density_factors_and_bands(plane):
    s = plane.shell
    f = plane.lower_fuselage_factor
    wing = np.isin(plane.node_region, [3, 4])
    np.testing.assert_allclose(s.density_factors[wing], 3.0)
    tail = np.isin(plane.node_region, [5, 6])
    np.testing.assert_allclose(s.density_factors[tail], 2.0)
    z = s.positions[:, 2]
    for band, low, high in ((1, -1.0, 0.0), (2, -2.0, -1.0), (3, -3.0, -2.0)):
        sel = plane.lower_band == band
        assert sel.any()
        assert z[sel].min() >= low - 1e-9 and z[sel].max() < high + 1e-9
        np.testing.assert_allclose(s.density_factors[sel], 3.0 * f * [1, 2, 4][band - 1])
    cabin = np.isin(plane.node_region, [0, 1])
    assert np.all(plane.lower_band[cabin & (z > 1e-9)] == 0)
    assert np.all(plane.lower_band[region(plane, "tail_cone")] == 0)
    # fuselage nodes that carry a tail plate's root row mix x3 and x2 by area
    cone = region(plane, "tail_cone") & (plane.lower_band == 0)
    mixed = cone & (s.density_factors < 3.0 - 1e-12)
    assert mixed.any() and np.all(s.density_factors[mixed] > 2.0)


@pytest.mark.parametrize("kwargs,message", [
    (dict(span=5.0), "span = 5.0 must exceed the fuselage diameter"),
    (dict(wing_thickness_ratio=0.75), "wing root thickness 8.25"),
    (dict(wing_height=-2.9), "wing_height = -2.9"),
    (dict(diameter=-6.0), "diameter must be finite and > 0, got -6.0"),
    (dict(nose_length=40.0, tail_length=30.0), "nose_length + tail_length = 70.0"),
    (dict(tail_end_diameter=7.0), "tail_end_diameter = 7.0"),
    (dict(wing_root_leading_edge=2.0), "wing_root_leading_edge = 2.0 puts the root chord at x = 51.0 to 62.0"),
    (dict(tailplane_root_leading_edge=30.0), "tailplane_root_leading_edge = 30.0"),
    (dict(tailplane_span=4.0), "tailplane_span = 4.0"),
    (dict(fin_height=2.0), "fin_height = 2.0"),
    (dict(spacing=4.5), "spacing = 4.5 gives too few nodes"),
    (dict(nodes_around=22), "nodes_around = 22 must be a multiple of 4"),
    (dict(total_mass=1000.0), "total_mass = 1000.0"),
    (dict(wing_stiffness=0.0), "wing_stiffness must be finite and > 0, got 0.0"),
])
def test_impossible_aircraft_are_refused(kwargs, message):
    with pytest.raises(ValueError) as err:
        aircraft(**kwargs)
    assert message in str(err.value)


def test_resolution_for_an_element_count():
    assert aircraft(spacing=spacing_for_elements(700)).elements == pytest.approx(700, rel=0.05)
    with pytest.raises(ValueError, match="elements must be >= 300, got 100"):
        spacing_for_elements(100)


def test_crash_deck_contents_and_timestep_warning(tmp_path):
    files = write_aircraft_case(AircraftCrash(spacing=2.0, duration=1e-3), tmp_path)
    deck = files.deck.read_text()
    coeffs = [line for line in deck.splitlines() if line.startswith("bond_coeff")]
    assert all(line.endswith("plastic perfect strain 0.0046 fracture 0.2") for line in coeffs)
    assert any(" normal 0.0 1.0 0.0 " in line for line in coeffs)         # rib webs
    assert "dem/shell/wall" in deck and " mass " not in deck.split("dem/shell/wall")[1].splitlines()[0]
    assert files.timestep == pytest.approx(0.5 * files.critical_timestep)
    with pytest.warns(UserWarning, match="exceeds the estimated critical time step"):
        warned = write_aircraft_case(AircraftCrash(spacing=2.0, timestep=3 * files.critical_timestep),
                                     tmp_path / "fast")
    assert warned.timestep_warning


def test_coarse_crash_starts_and_conserves_energy_before_contact(tmp_path):
    """300 steps of a coarse aircraft 5 m short of the wall, with bending waves on top of
    the 80 m/s flight: no contact, and the total energy holds against the waves' energy."""
    files = write_aircraft_case(AircraftCrash(spacing=2.0, duration=1.0, wall_gap=5.0,
                                              thermo_interval=1e-5), tmp_path)
    waves = "\n".join([
        "variable        wz atom 0.3*sin(PI*x/16.0)+0.2*cos(PI*y/10.0)",
        "variable        wy atom 0.2*sin(PI*x/8.0)",
        "velocity        all set NULL v_wy v_wz sum yes",
    ])
    deck = files.deck.read_text()
    deck = deck.replace("fix             integrate", waves + "\nfix             integrate", 1)
    deck = deck.replace(f"run             {files.steps}", "run             300")
    files.deck.write_text(deck)
    thermo = parse_thermo(run_lammps(files.deck, cwd=files.folder).stdout)[-1]
    t = dict(zip(AIRCRAFT_THERMO_COLUMNS, thermo.values()))
    assert np.all(t["contacts"] == 0) and np.all(t["broken_bonds"] == 0)
    total = t["kinetic"] + t["rotational"] + t["elastic"] + t["plastic_work"]
    m = files.model.shell.masses
    flight = 0.5 * m.sum() * 80.0**2
    waves_energy = t["kinetic"][0] - flight
    assert waves_energy > 1e3
    assert np.abs(total - total[0]).max() < 2e-4 * waves_energy    # thermo prints 10 digits of ~400 MJ
    assert t["elastic"].max() > 1e-2 * waves_energy             # the waves did strain the bonds
    assert t["plastic_work"].max() < 1e-9 * waves_energy         # and stayed elastic


@pytest.mark.mpi
def test_crash_with_contact_and_fracture_does_not_depend_on_rank_count(tmp_path):
    """A coarse aircraft into the wall, through contact and fracture and the ranks'
    rebalancing (recursive bisection on the measured time): the same bit for bit on 1 and
    2 ranks."""
    finals = []
    for ranks in (1, 2):
        files = write_aircraft_case(AircraftCrash(spacing=2.0, duration=0.15, thermo_interval=1e-3),
                                    tmp_path / f"np{ranks}")
        deck = files.deck.read_text()
        assert "rcb weight time" in deck
        files.deck.write_text(deck.replace("fix             rebalance all balance 1000",
                                           "fix             rebalance all balance 100"))
        thermo = parse_thermo(run_lammps(files.deck, np=ranks, cwd=files.folder).stdout)[-1]
        t = dict(zip(AIRCRAFT_THERMO_COLUMNS, thermo.values()))
        assert t["contacts"].max() > 0 and t["broken_bonds"][-1] > 0
        finals.append((files.folder / "final.dump").read_text())
    assert finals[0] == finals[1]


def test_quick_benchmark_writes_its_report(tmp_path):
    out = tmp_path / "aircraft"
    proc = subprocess.run([str(venv_bin() / "demshell"), "bench", "aircraft", "--quick", "--np", "1",
                           "--no-progress", "--out", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / "report.json").read_text())
    for key in ("elements", "ranks", "timestep_s", "wall_time_s", "total_mass_kg", "broken_bonds",
                "energy_residual", "first_failure", "critical_timestep_estimate_s"):
        assert key in report
    assert report["ranks"] == 1 and report["total_mass_kg"] == pytest.approx(126000.0, rel=1e-12)
    assert abs(report["energy_residual"]) < 0.02
    for name in report["plots"].values():
        assert (out / name).stat().st_size > 10000
    assert (out / "report.md").read_text().startswith("# Aircraft crash")
