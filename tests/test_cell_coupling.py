"""Consistent cells (bond_coeff ... cells consistent, ShellModel(cell_coupling="consistent")):
each quadrilateral cell's membrane strain linear across it, as a linear element integrates
its section. The in-plane bending of a strip against the closed form of that section,
uniform states as with the lumped strips, the coupling's forces as the gradient of its
energy, the cells found from the bond graph (junctions keep the lumped strips). The roof
is in test_curved_shells.py, the frozen references in tests/reference (elastic_cells*),
bad input in test_bad_input.py."""

import numpy as np
import pytest

from conftest import make_case, small_plate
from demshell import verify
from demshell.generate import ALUMINIUM_A6063_T6, ShellModel
from demshell.runner import LammpsError, run_lammps

#: the tip deflection's error in pure bending, measured (regression bands of 0.1 points,
#: 0.01 with drilling 0.01; the closed form consistent_lattice_second_moment predicts
#: -13.51, -4.83, -1.40 % with the full strips' own in-plane bending, -0.156, -0.051,
#: -0.014 % with 1 % of it), and how close to the closed form
BENDING_MEASURED = {(3, 1.0): -0.13699, (5, 1.0): -0.04885, (9, 1.0): -0.01410,
                    (3, 0.01): -0.001601, (5, 0.01): -0.000512, (9, 0.01): -0.000143}
BENDING_BAND = {1.0: (3e-3, 1e-3), 0.01: (1e-4, 1e-4)}


@pytest.mark.parametrize("ny,drilling", sorted(BENDING_MEASURED))
def test_in_plane_bending_of_a_strip_follows_the_consistent_section(tmp_path, ny, drilling):
    """A plate strip bent in its plane (verify.plate_in_plane_bending, nu 0). With the
    cells' strains linear across them the normal springs integrate the section exactly;
    what remains too stiff is each strip's own in-plane bending, drilling (n - 3/4) / n^3
    of the section of n cells (second order), against the lumped lattice's trapezoidal
    rule (-39.7, -15.0, -4.36 % at 3, 5, 9 rows)."""
    c = verify.plate_in_plane_bending(workdir=tmp_path, ny=ny, cell_coupling="consistent",
                                      drilling=drilling)
    print(c, c.measured / c.details["consistent_theory"] - 1)
    closed_form, band = BENDING_BAND[drilling]
    assert c.details["last_change"] < 1e-7
    assert c.measured == pytest.approx(c.details["consistent_theory"], rel=closed_form)
    assert abs(c.rel_error - BENDING_MEASURED[ny, drilling]) < band
    assert c.measured < c.theory


def test_a_uniform_stretch_is_the_lumped_lattice_one(tmp_path):
    """A free plate under nodal edge loads (verify.plate_in_plane, Poisson coupling): every
    cell's two links have one strain, the coupling carries nothing, and the lattice stays
    exact (eps_y / eps_x = -nu, sigma / eps_x = E) as with the lumped strips."""
    lumped = verify.plate_in_plane(workdir=tmp_path / "lumped", n=11)
    consistent = verify.plate_in_plane(workdir=tmp_path / "consistent", n=11, cell_coupling="consistent")
    # both to the precision of the damped solution (its last change 3.5e-7)
    for key in ("contraction", "stiffness"):
        print(key, lumped[key], consistent[key])
        assert abs(consistent[key].rel_error) < 1e-5
        assert consistent[key].measured == pytest.approx(lumped[key].measured, rel=1e-5)


def cell_plate(coupling="consistent"):
    model = small_plate(nx=4, ny=3)
    model.cell_coupling = coupling
    return model


def test_forces_are_the_energy_gradient(tmp_path, lammps_instance):
    """Finite differences of the energy of a 3 x 2-cell elastic plate, every atom moved
    in its plane and out of it (strains of about 1e-3), against its forces, with the cells
    consistent; and the coupling changes the forces (the lumped plate's differ)."""
    forces = {}
    rng = np.random.default_rng(7)
    shift = rng.uniform(-1e-6, 1e-6, size=(12, 3))
    for coupling in ("lumped", "consistent"):
        deck = make_case(tmp_path / coupling, cell_plate(coupling), run_block="fix integrate all nve/bpm/sphere\n")
        assert (" cells consistent" in deck.read_text()) == (coupling == "consistent")
        lmp = lammps_instance()
        lmp.commands_string(deck.read_text())
        lmp.command("run 0 post no")
        order = np.argsort(lmp.numpy.extract_atom("id"))
        x = lmp.numpy.extract_atom("x")
        x[order] += shift

        def energy():
            lmp.command("run 0 post no")
            return lmp.get_thermo("pe")

        energy()
        f = np.array(lmp.numpy.extract_atom("f"))[order]
        forces[coupling] = f
        if coupling == "lumped":
            continue
        base, h = np.array(x), 1e-11
        for atom in (0, 5, 11):
            for k in range(3):
                values = []
                for sign in (1.0, -1.0):
                    x[:] = base
                    x[order[atom], k] += sign * h
                    values.append(energy())
                assert -(values[0] - values[1]) / (2 * h) == pytest.approx(f[atom, k], rel=1e-5,
                                                                          abs=1e-6 * np.abs(f).max())
    assert np.abs(forces["consistent"] - forces["lumped"]).max() > 1e-3 * np.abs(forces["lumped"]).max()


def junction(**options) -> ShellModel:
    """Three quadrilaterals sharing link 0-1 (a T-junction of a plate and a web): along x,
    cells towards +y, -y and +z."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, -1, 0], [1, -1, 0],
                          [0, 0, 1], [1, 0, 1]], dtype=float) * 1e-3
    bonds = np.array([[0, 1], [0, 2], [1, 3], [2, 3], [0, 4], [1, 5], [4, 5], [0, 6], [1, 7], [6, 7]])
    normals = np.tile([0.0, 0.0, 1.0], (8, 1))
    normals[6:] = [0.0, 1.0, 0.0]
    return ShellModel(positions=positions, normals=normals, areas=np.full(8, 0.25e-6), bonds=bonds,
                      bond_widths=np.full(10, 0.5e-3), thickness=0.5e-3, material=ALUMINIUM_A6063_T6,
                      diameter=1e-3, cell_coupling="consistent", **options)


def test_a_junction_of_three_cells_keeps_the_lumped_strips(tmp_path):
    """The junction's shared link is in more than two cells, is warned about and keeps the
    lumped strips; the run goes on."""
    deck = make_case(tmp_path, junction(), run_block="fix integrate all nve/bpm/sphere\nrun 0\n")
    out = run_lammps(deck, cwd=tmp_path).stdout
    assert "1 bond(s) lie in more than two cells (junctions) and keep the lumped strips" in out


def test_a_drilling_share_needs_every_link_in_one_or_two_consistent_cells(tmp_path):
    """With drilling < 1 the cells must carry the strip's in-plane bending: a link in no
    cell (a lone beam) or in three (the junction above) is refused, naming the bond."""
    beam = ShellModel(positions=np.array([[0, 0, 0], [1e-3, 0, 0], [2e-3, 0, 0]], dtype=float),
                      normals=np.tile([0.0, 0.0, 1.0], (3, 1)), areas=np.full(3, 0.5e-6),
                      bonds=np.array([[0, 1], [1, 2]]), bond_widths=np.full(2, 0.5e-3),
                      thickness=0.5e-3, material=ALUMINIUM_A6063_T6, diameter=1e-3,
                      cell_coupling="consistent", drilling=0.01)
    deck = make_case(tmp_path, beam, run_block="fix integrate all nve/bpm/sphere\nrun 0\n")
    assert " cells consistent drilling 0.01" in deck.read_text()
    with pytest.raises(LammpsError, match=r"drilling 0.01: bond 1-2 lies in 0 cell\(s\), 0 of them"):
        run_lammps(deck, cwd=tmp_path)
    deck = make_case(tmp_path / "junction", junction(drilling=0.01),
                     run_block="fix integrate all nve/bpm/sphere\nrun 0\n")
    with pytest.raises(LammpsError, match=r"drilling 0.01: bond 1-2 lies in 3 cell\(s\), 3 of them"):
        run_lammps(deck, cwd=tmp_path / "junction")


def test_drilling_needs_consistent_cells_and_a_share():
    arguments = dict(positions=np.zeros((1, 3)), normals=np.array([[0.0, 0.0, 1.0]]), areas=np.ones(1),
                     bonds=np.zeros((0, 2)), bond_widths=np.zeros(0), thickness=1e-3,
                     material=ALUMINIUM_A6063_T6)
    with pytest.raises(ValueError, match="drilling 0.01 needs cell_coupling='consistent'"):
        ShellModel(**arguments, drilling=0.01)
    for share in (0.0, 1.5, "0.1"):
        with pytest.raises(ValueError, match="drilling must be a number > 0 and <= 1"):
            ShellModel(**arguments, cell_coupling="consistent", drilling=share)


def test_cell_coupling_must_be_a_choice():
    with pytest.raises(ValueError, match="cell_coupling must be 'lumped' or 'consistent', got 'linear'"):
        ShellModel(positions=np.zeros((1, 3)), normals=np.array([[0.0, 0.0, 1.0]]), areas=np.ones(1),
                   bonds=np.zeros((0, 2)), bond_widths=np.zeros(0), thickness=1e-3,
                   material=ALUMINIUM_A6063_T6, cell_coupling="linear")
