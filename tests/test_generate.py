"""Plate generator and CLI: geometry, tributary areas, section widths, data file."""

import math
import subprocess
import sys

import numpy as np
import pytest

from demshell.generate import ALUMINIUM_A6063_T6, Material, ShellModel, plate, write_data, write_deck
from demshell.runner import venv_bin


@pytest.mark.parametrize("nx,ny,dx,dy", [(5, 3, 1e-3, 2e-3), (7, 7, 0.5e-3, None), (11, 1, 1e-3, 4e-3)])
def test_plate_areas_widths_and_masses(nx, ny, dx, dy):
    m = plate(nx=nx, ny=ny, dx=dx, dy=dy, thickness=0.6e-3, material=ALUMINIUM_A6063_T6)
    dy = dy or dx
    area = (nx - 1) * dx * ((ny - 1) * dy if ny > 1 else dy)
    assert m.positions.shape == (nx * ny, 3)
    assert len(m.bonds) == (nx - 1) * ny + nx * (ny - 1)
    assert math.isclose(m.areas.sum(), area, rel_tol=1e-12)
    # each link family covers the plate once: sum of width x length = area per family
    families = 1 if ny == 1 else 2
    assert math.isclose((m.bond_widths * m.bond_lengths).sum(), families * area, rel_tol=1e-12)
    assert math.isclose(m.masses.sum(), ALUMINIUM_A6063_T6.rho * area * 0.6e-3, rel_tol=1e-12)
    assert np.allclose(np.linalg.norm(m.normals, axis=1), 1.0)


def test_data_file_round_trips_mass_and_bond_types(tmp_path):
    m = plate(nx=4, ny=3, dx=1e-3, dy=2e-3, thickness=1e-3, material=ALUMINIUM_A6063_T6)
    info = write_data(m, tmp_path / "p.data")
    assert info["natoms"] == 12 and info["nbonds"] == 17
    widths = sorted(t.width for t in info["bond_types"])
    assert set(np.round(widths, 12)) == {0.5e-3, 1e-3, 2e-3}
    text = (tmp_path / "p.data").read_text()
    atoms = text.split("Atoms # bpm/sphere\n\n")[1].split("\n\n")[0].splitlines()
    d, density = float(atoms[0].split()[3]), float(atoms[0].split()[4])
    assert math.isclose(density * math.pi / 6 * d**3, m.masses[0], rel_tol=1e-14)


@pytest.mark.parametrize("kwargs,message", [
    (dict(nx=1, ny=3, dx=1e-3), "nx must be >= 2"),
    (dict(nx=3, ny=3, dx=-1e-3), "dx must be finite and > 0"),
    (dict(nx=3, ny=1, dx=1e-3), "dy (the strip width) must be given"),
])
def test_plate_rejects_bad_geometry(kwargs, message):
    with pytest.raises(ValueError) as err:
        plate(thickness=1e-3, material=ALUMINIUM_A6063_T6, **kwargs)
    assert message in str(err.value)


def test_material_rejects_bad_poisson_ratio():
    with pytest.raises(ValueError, match="0.5"):
        Material(E=70e9, nu=0.5, rho=2700.0)


def test_cli_generates_a_plate_and_reports_errors(tmp_path):
    cli = str(venv_bin() / "demshell")
    ok = subprocess.run([cli, "generate", "plate", "--nx", "5", "--ny", "4", "--dx", "1e-3",
                         "--thickness", "5e-4", "--out", str(tmp_path)], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "plate.data").exists() and (tmp_path / "plate.in").exists()
    bad = subprocess.run([cli, "generate", "plate", "--nx", "5", "--ny", "4", "--dx", "-1",
                          "--thickness", "5e-4", "--out", str(tmp_path)], capture_output=True, text=True)
    assert bad.returncode == 2
    assert "demshell: error: dx must be finite and > 0" in bad.stderr


def test_factors_and_bond_normals_make_their_own_types(tmp_path):
    m = plate(nx=3, ny=2, dx=1e-3, thickness=1e-3, material=ALUMINIUM_A6063_T6)
    factors = np.ones(len(m.bonds))
    factors[0] = 50.0
    normals = np.zeros((len(m.bonds), 3))
    normals[1] = [0.0, 1.0, 0.0]
    density = np.full(len(m.positions), 3.0)
    model = ShellModel(positions=m.positions, normals=m.normals, areas=m.areas, bonds=m.bonds,
                       bond_widths=m.bond_widths, thickness=m.thickness, material=m.material,
                       density_factors=density, stiffness_factors=factors, bond_normals=normals)
    assert np.allclose(model.masses, 3.0 * m.masses, rtol=1e-15)
    info = write_data(model, tmp_path / "f.data")
    by_key = {(t.stiffness_factor, t.normal) for t in info["bond_types"]}
    assert (50.0, None) in by_key and (1.0, (0.0, 1.0, 0.0)) in by_key
    write_deck(model, tmp_path / "f.in", data_file="f.data", bond_types=info["bond_types"])
    coeffs = [line.split() for line in (tmp_path / "f.in").read_text().splitlines()
              if line.startswith("bond_coeff")]
    assert any(float(c[2]) == 50.0 * ALUMINIUM_A6063_T6.E for c in coeffs)
    assert any(c[-4:] == ["normal", "0.0", "1.0", "0.0"] for c in coeffs)


@pytest.mark.parametrize("field,value,message", [
    ("density_factors", np.zeros(6), "density_factors must be finite and > 0"),
    ("stiffness_factors", np.ones(3), r"stiffness_factors must have shape \(7,\)"),
    ("bond_normals", np.full((7, 3), 0.5), "bond_normals rows must be unit vectors or zero"),
])
def test_bad_factors(field, value, message):
    m = plate(nx=3, ny=2, dx=1e-3, thickness=1e-3, material=ALUMINIUM_A6063_T6)
    with pytest.raises(ValueError, match=message):
        ShellModel(positions=m.positions, normals=m.normals, areas=m.areas, bonds=m.bonds,
                   bond_widths=m.bond_widths, thickness=m.thickness, material=m.material,
                   **{field: value})
