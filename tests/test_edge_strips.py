"""Strips at their centroids (bond_coeff ... offset, ShellModel(edge_strips=True)): the
centroids the generators find, the in-plane bending they make exact, the kernel's
energy gradient, time-step estimate and rank independence with them."""

import dataclasses
import re

import numpy as np
import pytest

from conftest import axis_angle_quat, make_case, quat_mul, small_plate, stable_dt, wavy_velocity_block
from demshell import verify
from demshell.generate import ALUMINIUM_A6063_T6, ShellModel, cylinder
from demshell.lammps_input import write_data
from demshell.model import strip_offsets
from demshell.runner import parse_thermo, run_lammps


def link_frames(model):
    i, j = model.bonds[:, 0], model.bonds[:, 1]
    e1 = model.positions[j] - model.positions[i]
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    n = model.normals[i] + model.normals[j]
    e3 = n - np.sum(n * e1, axis=1)[:, None] * e1
    e3 /= np.linalg.norm(e3, axis=1)[:, None]
    return e1, np.cross(e3, e1)


def test_a_plate_puts_its_edge_strips_half_their_width_inside():
    model = small_plate(nx=5, ny=4)
    model.edge_strips = True
    offsets = model.section_offsets
    middle = model.positions[model.bonds].mean(axis=1)
    _, e2 = link_frames(model)
    centroid = middle + offsets[:, None] * e2
    x, y = model.positions[:, 0], model.positions[:, 1]
    on_edge = ((np.isclose(middle[:, 0], x.min()) | np.isclose(middle[:, 0], x.max())) |
               (np.isclose(middle[:, 1], y.min()) | np.isclose(middle[:, 1], y.max())))
    assert np.array_equal(np.abs(offsets[on_edge]), 0.5 * model.bond_widths[on_edge])
    assert np.all(offsets[~on_edge] == 0.0)
    # every edge strip's centroid lies inside the plate, a quarter cell from its edge
    inside = ((centroid[on_edge, 0] > x.min()) & (centroid[on_edge, 0] < x.max()) &
              (centroid[on_edge, 1] > y.min()) & (centroid[on_edge, 1] < y.max()))
    assert inside.all()
    model.edge_strips = False
    assert np.all(model.section_offsets == 0.0)


def test_graded_rings_put_lopsided_strips_off_centre():
    """A hoop link between ring spacings s_below and s_above: its strip spans s_below / 2
    below and s_above / 2 above, centroid (s_above - s_below) / 4 above the ring."""
    rings = np.array([0.0, 1.0, 3.0, 6.0, 8.0, 10.0]) * 1e-3
    tube = cylinder(n_around=8, n_along=6, length=10e-3, outer_diameter=10e-3, thickness=0.5e-3,
                    material=ALUMINIUM_A6063_T6, rings=rings)
    _, e2 = link_frames(tube)
    hoop = np.arange(8 * 6)
    along_axis = (strip_offsets(tube.positions, tube.normals, tube.bonds, tube.cells, tube.bond_widths)
                  * e2[:, 2])[hoop].reshape(6, 8)
    spacing = np.diff(rings)
    expected = [spacing[0] / 4, *((spacing[1:] - spacing[:-1]) / 4), -spacing[-1] / 4]
    np.testing.assert_allclose(along_axis, np.repeat(np.array(expected)[:, None], 8, axis=1),
                               rtol=1e-12, atol=1e-18)


def test_offsets_beyond_half_the_width_are_refused():
    model = small_plate(nx=3, ny=2)
    with pytest.raises(ValueError, match=r"bond_offsets\[0\] = 0.0004 must be finite and at most half"):
        dataclasses.replace(model, bond_offsets=np.r_[4e-4, np.zeros(len(model.bonds) - 1)])


def test_offsets_make_bond_types_and_coefficients(tmp_path):
    model = small_plate(nx=4, ny=3)
    model.edge_strips = True
    types = write_data(model, tmp_path / "plate.data")["bond_types"]
    # the edge links' strips lie to either side along e2 (x links: +y, y links: -x)
    assert sorted((t.width, t.offset) for t in types) == [(0.5e-3, -0.25e-3), (0.5e-3, 0.25e-3), (1e-3, 0.0)]
    deck = make_case(tmp_path, model, run_block="run 0\nwrite_data written.data\n")
    assert deck.read_text().count(" offset ") == 2
    run_lammps(deck, cwd=tmp_path)
    # write_data (and restart files) keep the offsets, at full precision
    written = (tmp_path / "written.data").read_text()
    offsets = [float(v) for v in re.findall(r" offset (\S+)", written)]
    assert offsets == [-0.25e-3, 0.25e-3]


@pytest.mark.parametrize("ny", [3, 5, 9])
def test_in_plane_bending_of_a_strip_is_exact_with_edge_strips(tmp_path, ny):
    """A plate strip bent in its plane (verify.plate_in_plane_bending). Lumped on their
    links, the rows integrate the section by the trapezoidal rule (with each strip's own
    k_i): too stiff by the closed form lumped_lattice_second_moment, -39.6 %, -15.0 %,
    -4.36 % at 3, 5, 9 rows, which the lattice follows to 0.2 %; with the edge strips at
    their centroids the section is exact: measured -0.385 %, -0.020 %, -0.006 %."""
    strips = verify.plate_in_plane_bending(workdir=tmp_path, ny=ny, edge_strips=True)
    lumped = verify.plate_in_plane_bending(workdir=tmp_path, ny=ny)
    print(strips, lumped, lumped.measured / lumped.details["lumped_theory"] - 1)
    for c in (strips, lumped):
        assert c.details["last_change"] < 1e-7
    assert lumped.measured == pytest.approx(lumped.details["lumped_theory"], rel=3e-3)
    assert abs(strips.rel_error) < (5e-3 if ny == 3 else 3e-4)
    assert abs(strips.rel_error) < abs(lumped.rel_error) / 50


def offset_pair(offset):
    """One 1 mm bond with a tilted normal whose strip has its centroid `offset` along e2."""
    rng = np.random.default_rng(4)
    e = rng.normal(size=3)
    e /= np.linalg.norm(e)
    normal = np.cross(e, rng.normal(size=3))
    normal /= np.linalg.norm(normal)
    return ShellModel(positions=np.array([np.zeros(3), 1e-3 * e]), normals=np.array([normal, normal]),
                      areas=np.full(2, 1e-6), bonds=np.array([[0, 1]]), bond_widths=np.array([1e-3]),
                      bond_offsets=np.array([offset]), thickness=0.5e-3, material=ALUMINIUM_A6063_T6,
                      diameter=1e-3)


def test_forces_and_torques_are_the_energy_gradient_with_an_offset(tmp_path, lammps_instance):
    """Finite differences of the energy of an elastic bond whose strip lies off it,
    stretched, sheared and turned by 0.3 rad, against its forces and torques."""
    deck = make_case(tmp_path, offset_pair(-0.4e-3), run_block="fix integrate all nve/bpm/sphere\n")
    text = deck.read_text()
    assert " offset -0.0004" in text
    lmp = lammps_instance()
    lmp.commands_string(text)
    lmp.command("run 0 post no")
    order = np.argsort(lmp.numpy.extract_atom("id"))
    x, q = lmp.numpy.extract_atom("x"), lmp.numpy.extract_atom("quat")
    x[order[1]] += np.array([2e-6, -1e-6, 1.5e-6])    # elastic: strains of about 2e-3
    q[order[1]] = quat_mul(axis_angle_quat([0.3, -0.2, 1.0], 0.3), q[order[1]].copy())

    def energy():
        lmp.command("run 0 post no")
        return lmp.get_thermo("pe")

    energy()
    f = np.array(lmp.numpy.extract_atom("f"))[order]
    t = np.array(lmp.numpy.extract_atom("torque"))[order]
    base_x, base_q, h, turn = np.array(x), np.array(q), 1e-10, 1e-7
    for atom in (0, 1):
        for k in range(3):
            values = []
            for sign in (1.0, -1.0):
                x[:], q[:] = base_x, base_q
                x[order[atom], k] += sign * h
                values.append(energy())
            assert -(values[0] - values[1]) / (2 * h) == pytest.approx(f[atom, k], rel=1e-5,
                                                                      abs=1e-6 * np.abs(f).max())
            values = []
            for sign in (1.0, -1.0):
                x[:], q[:] = base_x, base_q
                q[order[atom]] = quat_mul(axis_angle_quat(np.eye(3)[k], sign * turn), base_q[order[atom]])
                values.append(energy())
            assert -(values[0] - values[1]) / (2 * turn) == pytest.approx(t[atom, k], rel=1e-5,
                                                                         abs=1e-6 * np.abs(t).max())
    assert np.abs(t).max() > 0


def edge_strip_case(workdir, ranks):
    model = small_plate(nx=9, ny=6)
    model.edge_strips = True
    law = " plastic ludwik 195e6 142e6 0.2 layers 5 fracture no"
    run = "\n".join([
        "fix poisson all dem/shell/poisson",
        wavy_velocity_block(model, amplitude=40.0),
        f"timestep {stable_dt(model)!r}",
        "fix integrate all nve/dem/shell",
        "thermo_style custom step f_DEMSHELL_HISTORY_SYNC[2]",
        "thermo_modify format float %.17g",
        "run 400",
        "write_dump all custom final.dump id x y z fx fy fz tqx tqy tqz "
        "modify sort id format float %.17g",
    ]) + "\n"
    deck = make_case(workdir, model, run_block=run)
    deck.write_text(re.sub(r"^(bond_coeff .*)$", r"\1" + law, deck.read_text(), flags=re.M))
    plastic_work = parse_thermo(run_lammps(deck, np=ranks, cwd=workdir).stdout)[-1]["f_DEMSHELL_HISTORY_SYNC[2]"]
    return plastic_work[-1], (workdir / "final.dump").read_text().split("ITEM: ATOMS", 1)[1]


def test_edge_strips_give_the_same_run_on_one_and_two_ranks(tmp_path):
    """A plate with edge strips, Ludwik bonds in plastic flow and Poisson coupling."""
    work, one = edge_strip_case(tmp_path / "np1", 1)
    assert work > 0.0    # the bonds yielded
    work_two, two = edge_strip_case(tmp_path / "np2", 2)
    assert one == two
    assert work_two == pytest.approx(work, rel=1e-14)    # a sum over the ranks' bonds
