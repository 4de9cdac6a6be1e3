"""Thin-cylinder scene: generator geometry, fold detection, crush formulas, and a short
impact run that must not depend on the rank count (dumps compared with MDAnalysis)."""

import math

import numpy as np
import pytest

from demshell.impact import (count_folds, crush_theory, cylinder_report, proof_stress, read_dump_positions,
                             tube_folds)
from demshell.impact_study import STUDY_KEYS, STUDY_SETS, extrapolate_mean_force, mesh_study_summary, study_cases
from demshell.generate import ALUMINIUM_A6063_T6, cylinder, cylinder_layout, graded_rings
from demshell.runner import run_lammps
from demshell.scenes import CylinderImpact, write_cylinder_case


def test_paper_tube_geometry():
    m = cylinder(material=ALUMINIUM_A6063_T6)
    R = 0.5 * (17e-3 - 0.6e-3)
    assert len(m.positions) == 2652
    assert len(m.bonds) == 39 * 68 + 39 * 67
    assert math.isclose(m.areas.sum(), 2 * math.pi * R * 100e-3, rel_tol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(m.normals, axis=1), 1.0)
    radial = m.positions[:, :2] / np.linalg.norm(m.positions[:, :2], axis=1)[:, None]
    np.testing.assert_allclose(m.normals[:, :2], radial, atol=1e-12)   # outward
    assert math.isclose(m.masses.sum(), 2690.0 * 2 * math.pi * R * 100e-3 * 0.6e-3, rel_tol=1e-12)
    cells = sorted({round(w, 12) for w in m.bond_widths})
    assert cells == [round(100e-3 / 67 / 2, 12), round(2 * math.pi * R / 39, 12), round(100e-3 / 67, 12)]


@pytest.mark.parametrize("kwargs,message", [
    (dict(n_around=4), "n_around must be >= 8"),
    (dict(thickness=9e-3), "must be smaller than the outer radius"),
    (dict(length=-1.0), "length must be finite and > 0"),
])
def test_impossible_tubes_are_refused(kwargs, message):
    with pytest.raises(ValueError) as err:
        cylinder(material=ALUMINIUM_A6063_T6, **kwargs)
    assert message in str(err.value)


def synthetic_profile(folds, wavelength, *, noise=0.0, seed=0, bulge=0.0):
    """Rings 0.25 mm apart on a 100 mm tube: `folds` sine lobes of 1 mm from the top down,
    on a uniform bulge, with noise."""
    z = np.linspace(0.0, 0.1, 401)
    start = 0.1 - folds * wavelength
    u = np.where(z >= start, 1e-3 * np.sin(np.pi * (z - start) / wavelength) ** 2, 0.0)
    u += bulge * np.sin(np.pi * z / 0.1) ** 0.2
    u += np.random.default_rng(seed).normal(scale=noise, size=z.size)
    return z, u


FOLDS = dict(prominence=0.6e-3, wavelength=6e-3)      # one wall thickness, Alexander's wavelength


@pytest.mark.parametrize("folds,wavelength", [(1, 0.006), (3, 0.006), (5, 0.004), (2, 0.007)])
def test_fold_counter_on_synthetic_profiles(folds, wavelength):
    z, u = synthetic_profile(folds, wavelength, noise=2e-5)
    found = count_folds(z, u, **FOLDS)
    assert found.folds == folds
    assert found.progressive and found.why == ""
    # crests from the impacted end down, half a wavelength below the top and one apart
    np.testing.assert_allclose(found.depths, (np.arange(folds) + 0.5) * wavelength, atol=z[1] - z[0])
    np.testing.assert_allclose(found.centres, 0.1 - found.depths)
    if folds > 1:
        assert abs(found.wavelength - wavelength) <= z[1] - z[0]
    else:
        assert math.isnan(found.wavelength)


def test_a_uniform_bulge_with_wiggles_is_no_fold():
    """A squash: the whole wall bulges by 0.9 mm (more than the prominence) with wiggles
    of 0.1 mm on it (the old threshold counter found a fold per wiggle)."""
    z = np.linspace(0.0, 0.1, 68)
    u = 0.9e-3 * np.sin(np.pi * z / 0.1) ** 0.2 + 0.1e-3 * np.sin(2 * np.pi * z / 0.006)
    found = count_folds(z, u, **FOLDS)
    assert found.folds == 0 and not found.progressive and found.why == "no fold"


def test_folds_on_a_bulge_count_and_a_fold_at_the_clamp_is_not_progressive():
    z, u = synthetic_profile(3, 0.006, noise=2e-5, bulge=0.4e-3)
    assert count_folds(z, u, **FOLDS).folds == 3
    clamp = 1e-3 * np.exp(-((z - 0.006) / 0.002) ** 2)           # a lobe 6 mm above the clamp
    found = count_folds(z, clamp, **FOLDS)
    assert found.folds == 1 and not found.progressive
    assert "94.0 mm from the impacted end" in found.why


def test_a_gap_in_the_train_or_folds_out_of_order_are_not_progressive():
    z, u = synthetic_profile(3, 0.006)
    lower = np.where(z < 0.1 - 3 * 0.006, 1e-3 * np.exp(-((z - 0.05) / 0.002) ** 2), 0.0)
    found = count_folds(z, u + lower, **FOLDS)
    assert found.folds == 4 and not found.progressive and "a gap of" in found.why
    # the history: the second fold stood out before the first
    _, one = synthetic_profile(1, 0.006)
    second = np.where(np.abs(z - 0.091) < 0.003, u, 0.0)
    in_order = count_folds(z, u, frames=[(1e-4, one), (2e-4, u)], **FOLDS)
    assert in_order.progressive
    np.testing.assert_allclose(in_order.first_seen, [1e-4, 2e-4, 2e-4])
    reversed_ = count_folds(z, u, frames=[(1e-4, second), (2e-4, u)], **FOLDS)
    assert not reversed_.progressive and "formed before the one above it" in reversed_.why


def test_fold_counter_on_unequal_ring_spacing():
    """Graded rings (fine at the top): the same lobes, found at the same heights."""
    z, u = synthetic_profile(3, 0.006)
    graded = np.unique(np.concatenate([np.linspace(0.0, 0.07, 30), np.linspace(0.07, 0.1, 121)]))
    found = count_folds(graded, np.interp(graded, z, u), **FOLDS)
    assert found.folds == 3 and found.progressive
    np.testing.assert_allclose(found.depths, [0.003, 0.009, 0.015], atol=0.00025)


def test_crush_formulas():
    t = crush_theory(mean_radius=8.2e-3, thickness=0.6e-3, flow_stress=195e6,
                     proof_stress=proof_stress(CylinderImpact()))
    m0 = 2 / math.sqrt(3) * 195e6 * 0.6e-3**2 / 4
    assert t["M0_N"] == pytest.approx(m0)
    assert t["alexander_N"] == pytest.approx(20.73 * m0 * math.sqrt(2 * 8.2 / 0.6))
    assert t["abramowicz_jones_N"] == pytest.approx(m0 * (20.79 * math.sqrt(2 * 8.2 / 0.6) + 11.90))
    assert 2000 < t["alexander_N"] < 2400          # the references' 2.2-4 kN range
    # Guillow: sigma_0.2 = 195 + 142 x 0.002^0.2 = 236 MPa on the Ludwik curve, D = 17 mm
    assert t["proof_stress_Pa"] == pytest.approx(195e6 + 142e6 * 0.002**0.2)
    assert t["guillow_N"] == pytest.approx(72.3 * t["proof_stress_Pa"] * 0.6e-3**2 / 4 * (17 / 0.6) ** 0.32)
    assert 4400 < t["guillow_N"] < 4500 and 4350 < t["guillow_mean_diameter_N"] < 4450   # references: ~4.4 kN


def test_layout_puts_the_rings_first():
    """cylinder_layout: rings at most 0.08 R apart, the rest of the budget around (at least
    16), square cells once the budget allows them (the values its docstring gives)."""
    assert [cylinder_layout(n) for n in (2652, 5304, 10608, 21216, 42432)] == [
        (17, 156), (34, 156), (68, 156), (105, 203), (148, 287)]
    R = 8.2e-3
    for n in (24, 500, 2652, 7000, 12000, 30000):
        n_around, n_along = cylinder_layout(n)
        assert 100e-3 / (n_along - 1) <= 0.08 * R and n_around >= 16
        if n >= 16 * 154:
            assert abs(n_around * n_along - n) <= max(n_around, n_along)
    assert cylinder_layout(1000) == (16, 154)                 # below 16 x 154 the criterion wins
    assert cylinder_layout(2652, criterion=0.18) == (cylinder_layout(2652, criterion=0.18)[0], 72)


def test_graded_rings():
    z = graded_rings(length=0.1, fine=0.35e-3, zone=30e-3, coarse=1e-3, ratio=1.1)
    s = np.diff(z)
    assert z[0] == 0.0 and z[-1] == 0.1 and np.all(s > 0)
    top = s[::-1]                                               # spacings from the impacted end down
    np.testing.assert_allclose(top[:86], 0.35e-3, rtol=1e-12)   # round(30 / 0.35) at the top
    assert np.all(top[1:] / top[:-1] <= 1.1 * (1 + 1e-12))     # growing gradually
    assert top[-1] == pytest.approx(1e-3, rel=0.01) and len(z) == 161
    even = graded_rings(length=0.1, fine=0.5e-3, zone=0.1, coarse=0.5e-3)
    np.testing.assert_allclose(np.diff(even), 0.5e-3, rtol=1e-9)
    with pytest.raises(ValueError, match="coarse"):
        graded_rings(length=0.1, fine=1e-3, zone=0.03, coarse=0.5e-3)


def test_uniform_rings_give_the_uniform_tube():
    """cylinder(rings=...) at equal spacings is cylinder(): the same nodes and links, and
    areas, widths and masses to round-off (sums of spacings against j dz)."""
    plain = cylinder(n_around=17, n_along=40, material=ALUMINIUM_A6063_T6)
    rings = cylinder(n_around=17, n_along=40, material=ALUMINIUM_A6063_T6,
                     rings=np.arange(40) * (100e-3 / 39))
    np.testing.assert_array_equal(rings.positions, plain.positions)
    np.testing.assert_array_equal(rings.normals, plain.normals)
    np.testing.assert_array_equal(rings.bonds, plain.bonds)
    np.testing.assert_array_equal(rings.cells, plain.cells)
    np.testing.assert_allclose(rings.areas, plain.areas, rtol=1e-13, atol=0)
    np.testing.assert_allclose(rings.bond_widths, plain.bond_widths, rtol=1e-13, atol=0)
    np.testing.assert_allclose(rings.masses, plain.masses, rtol=1e-13, atol=0)
    assert rings.diameter == pytest.approx(plain.diameter, rel=1e-13)
    assert {k: list(v) for k, v in rings.groups.items()} == {k: list(v) for k, v in plain.groups.items()}


def test_graded_tube_keeps_area_and_mass_and_its_case_counts_the_rings(tmp_path):
    case = CylinderImpact(n_around=20, grading=(0.5e-3, 30e-3, 1.2e-3, 1.1))
    z = case.ring_heights
    assert case.n_along == len(z) and case.elements == 20 * len(z)
    m = cylinder(n_around=20, n_along=case.n_along, material=ALUMINIUM_A6063_T6, rings=z)
    R = 0.5 * (17e-3 - 0.6e-3)
    assert math.isclose(m.areas.sum(), 2 * math.pi * R * 100e-3, rel_tol=1e-12)
    assert math.isclose(m.masses.sum(), 2690.0 * 2 * math.pi * R * 100e-3 * 0.6e-3, rel_tol=1e-12)
    assert m.diameter == pytest.approx(0.5e-3)
    # a ring's links around carry its share of the length: their widths sum to n_around x L
    z_ends = m.positions[m.bonds, 2]
    around = z_ends[:, 0] == z_ends[:, 1]
    assert math.isclose(m.bond_widths[around].sum(), 20 * 100e-3, rel_tol=1e-12)
    np.testing.assert_allclose(m.bond_widths[~around], 2 * math.pi * R / 20, rtol=1e-15)
    files = write_cylinder_case(case, tmp_path)
    assert f"{case.elements} atoms" in files.data.read_text()[:2000]
    with pytest.raises(ValueError, match="does not match the grading"):
        CylinderImpact(n_around=20, n_along=68, grading=(0.5e-3, 30e-3, 1.2e-3, 1.1))


def test_extrapolation_of_the_mean_force():
    def row(name, dz, force, folds=3):
        return {"mesh": name, "ring_spacing_mm": [dz, dz], "mean_force_N": force, "folds": folds}

    # F = 5000 + 2000 d^2: Richardson finds 5000 and the order 2
    rows = [row(f"m{d}", d, 5000 + 2000 * d**2) for d in (0.8, 0.6, 0.45, 0.3)] + [row("squash", 1.5, 8800, folds=0)]
    r = extrapolate_mean_force(rows)
    assert r["method"] == "richardson" and r["order"] == pytest.approx(2.0, abs=1e-6)
    assert r["value_N"] == pytest.approx(5000.0, abs=1e-3) and "squash" not in r["meshes"]
    # monotone, but not in the asymptotic range (no order below 8): the finest, with its
    # two-mesh index
    r = extrapolate_mean_force([row("a", 0.495, 4770), row("b", 0.402, 4609), row("c", 0.334, 4587)])
    assert r["method"] == "finest" and r["order"] is None and r["value_N"] == 4587
    assert r["uncertainty_N"] == pytest.approx(3 * 22 / (0.402 / 0.334 - 1)) and r["used"] == ["b", "c"]
    # scatter: the band of the folding meshes
    r = extrapolate_mean_force([row("a", 0.65, 5040), row("b", 0.5, 5660), row("c", 0.35, 5300)])
    assert r["method"] == "band" and r["value_N"] == pytest.approx(5350.0) and r["uncertainty_N"] == pytest.approx(310.0)


def test_the_mesh_study_extrapolates_over_its_near_square_series(tmp_path):
    """The study's meshes: near-square 80 x 156, 105 x 203, 136 x 300 (the series it
    extrapolates over), the 17-around ring series 156 ... 300, the graded 136 x 165 and the
    paper's mesh; the quick set leaves out the two largest runs and 17 x 300. The summary
    extrapolates each series over its own count around, compares the graded mesh with the
    uniform mesh of its fine spacing, and refuses rows of no known role."""
    cases = study_cases()
    assert sorted((role, c.mesh_name) for role, c in cases) == [
        ("graded", "136x165-graded-334-1000-zone30-r1.1"), ("paper", "39x68"),
        ("spacing", "17x156"), ("spacing", "17x203"), ("spacing", "17x250"), ("spacing", "17x300"),
        ("uniform", "105x203"), ("uniform", "136x300"), ("uniform", "80x156")]
    assert cases[-1][1].mesh_name == "136x300"                     # the largest run last
    graded = [c for role, c in cases if role == "graded"][0]
    assert graded.ring_heights[-1] - graded.ring_heights[-91] == pytest.approx(90 * 100e-3 / 299)
    assert sorted(c.mesh_name for _, c in study_cases(**STUDY_SETS["quick"])) == [
        "105x203", "17x156", "17x203", "17x250", "39x68", "80x156"]

    def row(role, n_around, n_along, force, folds=3, spacing=None, steps=1000):
        dz = 100.0 / (n_along - 1) if spacing is None else spacing
        values = {"mesh": f"{n_around}x{n_along}", "role": role, "elements": n_around * n_along,
                  "n_around": n_around, "n_along": n_along, "graded": spacing is not None,
                  "ring_spacing_mm": [dz, 1.0 if spacing else dz],
                  "arc_mm": math.pi * 16.4 / n_around, "folds": folds, "fold_depths_mm": [4.0] * folds,
                  "fold_first_seen_ms": [0.1] * folds, "folds_progressive": folds >= 3,
                  "folds_not_progressive_because": "", "fold_wavelength_mm": 6.5, "mean_force_N": force,
                  "peak_force_N": 2 * force, "crush_mm": 20.0, "energy_residual": 0.012, "wall_time_s": 100.0,
                  "load_average": [1.0, 2.0], "ranks": 2, "timestep_s": 1e-8, "steps": steps,
                  "element_steps": n_around * n_along * steps, "plugin": "test", "guillow_N": 4477.0,
                  "alexander_N": 2196.0, "abramowicz_jones_N": 2444.0}
        assert set(values) == set(STUDY_KEYS)
        return values

    law = lambda n: 4000.0 + 600.0 * (100.0 / (n - 1)) ** 2       # F(d_z) = 4000 + 600 d_z^2
    rows = [*(row("spacing", 17, n, law(n) + 300.0) for n in (156, 203, 250, 300)),
            *(row("uniform", a, n, law(n)) for a, n in ((80, 156), (105, 203), (136, 300))),
            row("graded", 136, 165, law(300) + 10.0, spacing=100.0 / 299, steps=1100),
            row("paper", 39, 68, 8800.0, folds=0)]
    study = mesh_study_summary(rows, out=tmp_path)
    assert study["series"] == "uniform"
    assert study["converged"]["method"] == "richardson"
    assert study["converged"]["used"] == ["80x156", "105x203", "136x300"]
    assert study["converged"]["order"] == pytest.approx(2.0, abs=1e-6)
    assert study["converged"]["value_N"] == pytest.approx(4000.0, abs=1e-3)
    assert study["extrapolations"]["spacing"]["used"] == ["17x203", "17x250", "17x300"]
    assert study["extrapolations"]["spacing"]["value_N"] == pytest.approx(4300.0, abs=1e-3)
    assert study["checks"]["two_finest"]["meshes"] == ["105x203", "136x300"]
    (g,) = study["graded"]
    assert g["reference"] == "136x300" and g["mean_force_difference"] == pytest.approx(10.0 / law(300))
    assert g["element_steps_ratio"] == pytest.approx(165 * 1100 / (300 * 1000))
    assert {p.name for p in tmp_path.iterdir()} == {"mesh_study.json", "mesh_study.md", "mesh_study.png"}
    # without three folding near-square meshes the ring series is the converged one
    assert mesh_study_summary([r for r in rows if r["mesh"] != "80x156"], out=tmp_path)["series"] == "spacing"
    with pytest.raises(ValueError, match="roles"):
        mesh_study_summary([dict(rows[0], role="coarse")], out=tmp_path)


@pytest.mark.mpi
def test_short_impact_does_not_depend_on_rank_count(tmp_path):
    """1 rank, 2 (LAMMPS' slabs along the axis) and 4 on a 2 x 2 x 1 grid (each rank a
    quarter of the circumference: bonds around the tube cross the ranks; before the wall
    took its default stiffness at the setup, with the ghost atoms there, this grid moved
    the wall force by one unit in the last place from step 0)."""
    case = CylinderImpact(n_around=16, n_along=24, duration=4e-5)
    positions = {}
    for ranks, grid in ((1, None), (2, None), (4, "2 2 1")):
        files = write_cylinder_case(case, tmp_path / str(ranks))
        if grid:
            deck = files.deck.read_text()
            files.deck.write_text(deck.replace("read_data", f"processors      {grid}\nread_data", 1))
        run_lammps(files.deck, np=ranks, cwd=files.folder)
        positions[ranks] = read_dump_positions(files.folder / "final.dump")
    moved = np.abs(positions[1] - cylinder(n_around=16, n_along=24,
                                           material=ALUMINIUM_A6063_T6).positions).max()
    assert moved > 1e-6                           # the wall did crush the tube
    np.testing.assert_array_equal(positions[1], positions[2])
    np.testing.assert_array_equal(positions[1], positions[4])


def test_a_second_run_of_another_mesh_into_the_same_folder_reports_its_own_run(tmp_path):
    """The case folder keeps the last run's snapshots; a run of another mesh there must not
    read them (they used to make the report fail reshaping a dump of the other mesh)."""
    from demshell.impact import run_cylinder

    for n_around in (16, 12):
        case = CylinderImpact(n_around=n_around, n_along=24, duration=4e-5, snapshot_interval=1e-5)
        report = run_cylinder(case, ranks=1, out=tmp_path, progress=False)
        assert report["mesh"] == f"{n_around}x24"
    dumps = sorted((tmp_path / "case").glob("shape.*.dump"))
    assert dumps and all(f"{12 * 24}\n" in path.read_text() for path in dumps)


def test_self_contact_option_adds_a_pair_style_that_runs(tmp_path):
    case = CylinderImpact(n_around=16, n_along=24, duration=2e-5, self_contact=True)
    files = write_cylinder_case(case, tmp_path)
    deck = files.deck.read_text()
    assert "pair_style      dem/shell/contact" in deck and "special_bonds   lj 0 1 1 coul 1 1 1" in deck
    assert "pair_style" not in write_cylinder_case(CylinderImpact(n_around=16, n_along=24),
                                                   tmp_path / "plain").deck.read_text()
    out = run_lammps(files.deck, cwd=files.folder).stdout
    assert "Pair  " in out or "Pair    |" in out


def test_a_short_tube_folds_progressively_from_the_impacted_end(tmp_path):
    """A real run, coarse and short: 16 nodes around, a 20 mm tube with rings 0.645 mm
    (0.079 R) apart, 0.2 ms of the paper's impact. Two folds form from the top, one after
    the other, a wavelength apart (the 100 mm tube's first two at this ring spacing)."""
    case = CylinderImpact(n_around=16, n_along=32, length=20e-3, duration=0.2e-3, snapshot_interval=2.5e-5)
    files = write_cylinder_case(case, tmp_path)
    run_lammps(files.deck, cwd=files.folder, log=files.folder / "log.lammps")
    frames = [(int(p.name.split(".")[1]), read_dump_positions(p))
              for p in sorted(tmp_path.glob("shape.*.dump"), key=lambda p: int(p.name.split(".")[1]))]
    # the last shape is a frame too: with the Poisson fix's tangent weights the second
    # fold stands out between the last snapshot (0.175 ms) and the end (0.199 ms)
    final = read_dump_positions(tmp_path / "final.dump")
    last_step = int((tmp_path / "final.dump").read_text().split("\n", 2)[1])
    fold = tube_folds(case, final, frames + [(last_step, final)], files.timestep)
    assert fold.folds == 2 and fold.progressive, fold
    assert 2.5e-3 < fold.depths[0] < 5e-3 and 5e-3 < fold.wavelength < 8e-3
    assert np.all(fold.amplitudes > 1.5 * case.thickness)
    assert fold.first_seen[0] < fold.first_seen[1] < 0.2e-3

    # the report carries the run's own cost, from LAMMPS' timing breakdown
    report = cylinder_report(case, files, (files.folder / "log.lammps").read_text(), wall_time=1.0,
                             ranks=1, out=tmp_path / "report")
    # the energy balance closes to the integrator's error: the plastic work is that of the
    # bonds' own evaluations, with the Poisson fix's strains (re-evaluated without them,
    # the earlier thermo column left 1.2-1.3 % open in every coupled crush)
    print("energy residual", report["energy_residual"])
    assert abs(report["energy_residual"]) < 1e-4
    assert report["stored_elastic_fraction"] == pytest.approx(
        report["energy_J"]["elastic"] / report["initial_kinetic_J"], rel=1e-12)
    c = report["cost"]
    assert c["ranks"] == 1 and c["steps"] == report["steps"]
    assert c["ns_per_bond_step"] > 0 and c["ns_per_particle_step"] > 0
    assert c["bond_rank_spread"] == 0.0 and 0 < c["bond_share"] < 1
    assert "ns per bond-step" in (tmp_path / "report" / "report.md").read_text()
