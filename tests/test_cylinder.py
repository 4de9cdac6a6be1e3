"""Thin-cylinder scene: generator geometry, fold detection, crush formulas, and a short
impact run that must not depend on the rank count (dumps compared with MDAnalysis)."""

import math

import numpy as np
import pytest

from demshell.impact import count_folds, crush_theory, read_dump_positions
from demshell.generate import ALUMINIUM_A6063_T6, cylinder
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


def synthetic_profile(folds, wavelength, *, noise=0.0, seed=0):
    z = np.linspace(0.0, 0.1, 400)
    start = 0.1 - folds * wavelength
    u = np.where(z >= start, 1e-3 * np.sin(2 * np.pi * (z - start) / wavelength), 0.0)
    u += np.random.default_rng(seed).normal(scale=noise, size=z.size)
    return z, u


@pytest.mark.parametrize("folds,wavelength", [(1, 0.006), (3, 0.006), (5, 0.004), (2, 0.011)])
def test_fold_detector_on_synthetic_profiles(folds, wavelength):
    z, u = synthetic_profile(folds, wavelength, noise=2e-5)
    found = count_folds(z, u, threshold=0.3e-3)
    assert found.folds == folds
    if folds > 1:
        # crests sit on samples: each is known to one sample spacing
        assert abs(found.wavelength - wavelength) <= z[1] - z[0]
    else:
        assert math.isnan(found.wavelength)


def test_fold_detector_finds_none_on_a_plain_bulge_below_threshold():
    z = np.linspace(0.0, 0.1, 100)
    found = count_folds(z, 0.1e-3 * np.sin(np.pi * z / 0.1), threshold=0.3e-3)
    assert found.folds == 0


def test_crush_formulas():
    t = crush_theory(mean_radius=8.2e-3, thickness=0.6e-3, flow_stress=195e6)
    m0 = 2 / math.sqrt(3) * 195e6 * 0.6e-3**2 / 4
    assert t["M0_N"] == pytest.approx(m0)
    assert t["alexander_N"] == pytest.approx(20.73 * m0 * math.sqrt(2 * 8.2 / 0.6))
    assert t["abramowicz_jones_N"] == pytest.approx(m0 * (20.79 * math.sqrt(2 * 8.2 / 0.6) + 11.90))
    assert 2000 < t["alexander_N"] < 2400          # the references' 2.2-4 kN range


@pytest.mark.mpi
def test_short_impact_does_not_depend_on_rank_count(tmp_path):
    case = CylinderImpact(n_around=16, n_along=24, duration=4e-5)
    positions = {}
    for ranks in (1, 2):
        files = write_cylinder_case(case, tmp_path / str(ranks))
        run_lammps(files.deck, np=ranks, cwd=files.folder)
        positions[ranks] = read_dump_positions(files.folder / "final.dump")
    moved = np.abs(positions[1] - cylinder(n_around=16, n_along=24,
                                           material=ALUMINIUM_A6063_T6).positions).max()
    assert moved > 1e-6                           # the wall did crush the tube
    np.testing.assert_array_equal(positions[1], positions[2])


def test_self_contact_option_adds_a_pair_style_that_runs(tmp_path):
    case = CylinderImpact(n_around=16, n_along=24, duration=2e-5, self_contact=True)
    files = write_cylinder_case(case, tmp_path)
    deck = files.deck.read_text()
    assert "pair_style      bpm/spring" in deck and "special_bonds   lj 0 1 1 coul 1 1 1" in deck
    assert "pair_style" not in write_cylinder_case(CylinderImpact(n_around=16, n_along=24),
                                                   tmp_path / "plain").deck.read_text()
    out = run_lammps(files.deck, cwd=files.folder).stdout
    assert "Pair  " in out or "Pair    |" in out
