"""fix dem/shell/poisson: plane-stress coupling against plate theory, MPI and restart."""

import numpy as np
import pytest

from demshell import verify
from demshell.runner import LammpsError, parse_thermo, run_lammps
from conftest import make_case, small_plate, stable_dt, wavy_velocity_block


def test_uniaxial_tension_contracts_by_nu(tmp_path):
    result = verify.plate_in_plane(workdir=tmp_path, n=11)
    for c in result.values():
        print(c)
        assert c.details["last_change"] < 1e-5
    assert abs(result["contraction"].rel_error) < 0.02
    assert abs(result["stiffness"].rel_error) < 0.02


def test_rectangular_cells_keep_the_plate_law(tmp_path):
    """Unequal spacings (cells 1 x 2.5): the transverse-link rule still gives -nu and E."""
    result = verify.plate_in_plane(workdir=tmp_path, n=11, ny=5)
    for c in result.values():
        print(c)
    assert abs(result["contraction"].rel_error) < 0.02
    assert abs(result["stiffness"].rel_error) < 0.02


def test_edge_strips_under_nodal_edge_loads_converge_at_second_order(tmp_path):
    """With the free edges' half strips at their centroids (``edge_strips``), the corner nodes
    that take the nodal loads lie a quarter cell outside the strips' lines of action: each
    corner takes the moment of its strip's force, turns, and the plate is no longer in the
    uniform state. Measured: eps_y/eps_x +3.61 %, +0.915 % and sigma/E eps_x -1.55 %,
    -0.39 % at 11 and 21 nodes (+0.229 %, -0.098 % at 41), a factor 4 per halving: second
    order in the cell size. Asserted as measured (a change shows); the lumped lattice is
    exact (above)."""
    errors = {}
    for n in (11, 21):
        result = verify.plate_in_plane(workdir=tmp_path / str(n), n=n, edge_strips=True)
        errors[n] = (result["contraction"].rel_error, result["stiffness"].rel_error)
        print(n, errors[n])
    assert errors[11][0] == pytest.approx(0.03612, rel=2e-3)
    assert errors[11][1] == pytest.approx(-0.01547, rel=2e-3)
    assert errors[21][0] == pytest.approx(0.00915, rel=5e-3)
    assert errors[11][0] / errors[21][0] == pytest.approx(4.0, rel=0.02)


def test_equal_biaxial_stiffness(tmp_path):
    c = verify.plate_in_plane(workdir=tmp_path, n=11, biaxial=True)["stiffness"]
    print(c)
    assert abs(c.rel_error) < 0.02


def test_wide_cantilever_bends_cylindrically(tmp_path):
    c = verify.cantilever_static(workdir=tmp_path, nx=11, ny=41, length=10e-3, width=40e-3,
                                 poisson=True)
    wide = c.details["wide_theory"]
    print(c, f"| against (1-nu^2) P L^3/(3EI) = {wide:.6g} m: "
             f"{100 * (c.measured / wide - 1):+.3f} %")
    assert abs(c.measured / wide - 1) < 0.02


def test_single_row_strip_is_unchanged_by_the_fix(tmp_path):
    """No transverse links: uniaxial, the same arithmetic as without the fix."""
    plain = verify.cantilever_static(workdir=tmp_path / "plain", nx=21, ny=1)
    coupled = verify.cantilever_static(workdir=tmp_path / "coupled", nx=21, ny=1, poisson=True)
    assert coupled.measured == plain.measured
    assert abs(coupled.rel_error) < 0.01


def test_plate_wave_speed(tmp_path):
    c = verify.plate_wave_speed(workdir=tmp_path)
    print(c)
    assert abs(c.rel_error) < 0.02


@pytest.mark.parametrize("support", ["simple", "clamped"])
def test_square_plate_under_pressure(tmp_path, support):
    c = verify.plate_pressure(workdir=tmp_path, n=21, support=support)
    print(c)
    assert c.details["last_change"] < 1e-5
    assert abs(c.rel_error) < 0.03


def coupled_dynamics(model, steps):
    return "\n".join([
        verify.POISSON_FIX,
        wavy_velocity_block(model),
        f"timestep {stable_dt(model)!r}",
        "fix integrate all nve/bpm/sphere",
        "compute epot all pe",
        "variable z1 equal z[150]",
        "variable x1 equal x[200]",
        "thermo_style custom step c_epot v_z1 v_x1",
        "thermo_modify format float %.17g",
        "thermo 100",
        f"run {steps}",
    ]) + "\n"


@pytest.mark.mpi
def test_coupled_runs_do_not_depend_on_rank_count(tmp_path):
    model = small_plate(nx=24, ny=16)
    deck = make_case(tmp_path, model, run_block=coupled_dynamics(model, 1000))
    runs = {r: parse_thermo(run_lammps(deck, np=r, cwd=tmp_path).stdout)[-1] for r in (1, 2, 4)}
    for r in (2, 4):
        np.testing.assert_array_equal(runs[r]["v_z1"], runs[1]["v_z1"])
        np.testing.assert_array_equal(runs[r]["v_x1"], runs[1]["v_x1"])
        scale = np.abs(runs[1]["c_epot"]).max()
        assert np.abs(runs[r]["c_epot"] - runs[1]["c_epot"]).max() < 1e-12 * scale


def test_weightings_agree_on_a_flat_plate(tmp_path):
    """On a flat reference every link lies in its atoms' tangent planes: the tangent and
    the chord weights give the same dynamics to rounding (the plate waves out of its
    plane, so links leave the plane as it deforms: both weightings count that)."""
    model = small_plate(nx=24, ny=16)
    rows = {}
    for weights in ("tangent", "chord"):
        block = coupled_dynamics(model, 1000).replace(
            verify.POISSON_FIX, verify.poisson_fix(weights))
        deck = make_case(tmp_path / weights, model, run_block=block)
        rows[weights] = parse_thermo(run_lammps(deck, cwd=deck.parent).stdout)[-1]
    for key in ("c_epot", "v_z1", "v_x1"):
        a, b = rows["tangent"][key], rows["chord"][key]
        assert np.abs(a - b).max() < 1e-10 * np.abs(b).max(), key


@pytest.mark.mpi
def test_newton_bond_on_uses_reverse_communication(tmp_path):
    model = small_plate(nx=24, ny=16)
    off = make_case(tmp_path / "off", model, run_block=coupled_dynamics(model, 600))
    on = make_case(tmp_path / "on", model, run_block=coupled_dynamics(model, 600))
    on.write_text(on.read_text().replace("newton          on off", "newton          on on"))
    a = parse_thermo(run_lammps(off, np=2, cwd=off.parent).stdout)[-1]
    b = parse_thermo(run_lammps(on, np=2, cwd=on.parent).stdout)[-1]
    for key in ("v_z1", "v_x1"):
        assert np.abs(a[key] - b[key]).max() < 1e-9 * np.abs(a[key]).max()


def _small_tube():
    from demshell.generate import ALUMINIUM_A6063_T6, cylinder
    return cylinder(n_around=16, n_along=16, length=15e-3, outer_diameter=5.6e-3,
                    thickness=0.5e-3, material=ALUMINIUM_A6063_T6)


@pytest.mark.mpi
def test_tangent_weights_on_a_tube_do_not_depend_on_ranks_or_newton_bond(tmp_path):
    """A curved shell, where the tangent weights need every atom's whole normal (with
    newton_bond on, its partial sums are exchanged first): the same bit for bit on 1, 2
    and 4 ranks, and with newton_bond on as with it off to 1e-9."""
    model = _small_tube()
    deck = make_case(tmp_path, model, run_block=coupled_dynamics(model, 600))
    runs = {r: parse_thermo(run_lammps(deck, np=r, cwd=tmp_path).stdout)[-1] for r in (1, 2, 4)}
    for r in (2, 4):
        np.testing.assert_array_equal(runs[r]["v_z1"], runs[1]["v_z1"])
        np.testing.assert_array_equal(runs[r]["v_x1"], runs[1]["v_x1"])
    on = make_case(tmp_path / "on", model, run_block=coupled_dynamics(model, 600))
    on.write_text(on.read_text().replace("newton          on off", "newton          on on"))
    b = parse_thermo(run_lammps(on, np=2, cwd=on.parent).stdout)[-1]
    for key in ("v_z1", "v_x1"):
        assert np.abs(runs[1][key] - b[key]).max() < 1e-9 * np.abs(runs[1][key]).max()
    # and the weighting matters here: the chord weights give another motion
    chord = make_case(tmp_path / "chord", model, run_block=coupled_dynamics(model, 600).replace(
        verify.POISSON_FIX, verify.poisson_fix("chord")))
    c = parse_thermo(run_lammps(chord, cwd=chord.parent).stdout)[-1]
    moved = np.ptp(runs[1]["v_z1"])
    print("tangent against chord:", np.abs(runs[1]["v_z1"] - c["v_z1"]).max() / moved,
          np.abs(runs[1]["c_epot"] - c["c_epot"]).max() / np.abs(c["c_epot"]).max())
    assert np.abs(runs[1]["v_z1"] - c["v_z1"]).max() > 1e-3 * moved


def test_restart_with_the_fix_continues_exactly(tmp_path):
    model = small_plate(nx=24, ny=16)
    straight = make_case(tmp_path, model, name="straight", run_block=coupled_dynamics(model, 1000))
    first = make_case(tmp_path, model, name="first",
                      run_block=coupled_dynamics(model, 600) + "write_restart half.restart\n")
    second = tmp_path / "second.in"
    body = coupled_dynamics(model, 400)
    body = body[body.index("timestep"):]   # no new velocities after the restart
    second.write_text("read_restart half.restart\n"
                      "fix normals all property/atom d2_normal 3 ghost yes\n"
                      "comm_modify vel yes cutoff 0.003\n" + verify.POISSON_FIX + body)
    reference = parse_thermo(run_lammps(straight, cwd=tmp_path).stdout)[-1]
    run_lammps(first, cwd=tmp_path)
    continued = parse_thermo(run_lammps(second, cwd=tmp_path).stdout)[-1]
    rows = len(continued["v_z1"])
    np.testing.assert_array_equal(continued["v_z1"], reference["v_z1"][-rows:])


@pytest.mark.parametrize("line,message", [
    ("fix poisson all dem/shell/poisson strong", "unexpected argument 'strong'"),
    ("fix poisson clamped dem/shell/poisson", "use group 'all', not 'clamped'"),
    ("fix poisson all dem/shell/poisson weights 3d",
     "fix dem/shell/poisson weights must be 'tangent' or 'chord', not '3d'"),
    ("fix poisson all dem/shell/poisson weights", "weights: missing value ('tangent' or 'chord')"),
    ("fix poisson all dem/shell/poisson weights chord strong", "unexpected argument 'strong'"),
    ("fix poisson all dem/shell/poisson transverse median",
     "fix dem/shell/poisson transverse must be 'mean' or 'symmetric', not 'median'"),
    ("fix poisson all dem/shell/poisson weights chord transverse",
     "transverse: missing value ('mean' or 'symmetric')"),
    ("fix poisson all dem/shell/poisson\nfix poisson2 all dem/shell/poisson",
     "Only one fix dem/shell/poisson may be defined"),
    ("bond_style zero\nbond_coeff *\nfix poisson all dem/shell/poisson",
     "fix dem/shell/poisson requires bond_style dem/shell, not zero"),
])
def test_bad_fix_input(tmp_path, line, message):
    deck = make_case(tmp_path, small_plate(nx=3, ny=3),
                     run_block=line + "\nfix integrate all nve/bpm/sphere\nrun 0\n")
    with pytest.raises(LammpsError) as failure:
        run_lammps(deck, cwd=tmp_path)
    assert message in failure.value.error_line


def _periodic_strip_case(workdir, *, nx=8, ny=9, spacing=1e-3, ranks=1):
    """A plate periodic in x (wrap links across the boundary, every column alike), free
    y edges pulled by a uniform stress sigma; returns (sigma, final thermo row)."""
    import dataclasses
    import math

    from demshell import theory
    from demshell.generate import ALUMINIUM_A6063_T6, plate

    material, thickness = ALUMINIUM_A6063_T6, 0.5e-3
    base = plate(nx=nx, ny=ny, dx=spacing, thickness=thickness, material=material)
    index = np.arange(nx * ny).reshape(ny, nx)
    wy = np.full(ny, 1.0)
    wy[[0, -1]] = 0.5
    # no x edges: full tributary areas and widths, and one more link per row
    areas = spacing * spacing * np.repeat(wy, nx)
    y_links = np.column_stack([index[:-1, :].ravel(), index[1:, :].ravel()])
    wrap = np.column_stack([index[:, 0], index[:, -1]])
    x_links = np.column_stack([index[:, :-1].ravel(), index[:, 1:].ravel()])
    model = dataclasses.replace(
        base, areas=areas, bonds=np.vstack([x_links, wrap, y_links]),
        bond_widths=np.concatenate([np.repeat(spacing * wy, nx - 1), spacing * wy,
                                    np.full(len(y_links), spacing)]),
        stiffness_factors=None, bond_normals=None)
    model.groups.update({"top_row": index[-1], "bottom_row": index[0]})
    sigma = 1e-4 * material.E
    edge_force = sigma * thickness * spacing    # each edge node carries a length dx
    side = (ny - 1) * spacing
    omega = math.pi * theory.plate_wave_speed(material.E, material.nu, material.rho) / side
    dt, steps, every = verify._static_schedule(model, omega=omega, periods=8.0)
    run = verify.POISSON_FIX + "\n".join([
        f"timestep        {dt!r}",
        "fix             integrate all nve/bpm/sphere",
        "thermo_modify   format float %.17g",
        f"fix             pull_top top_row addforce 0.0 {edge_force!r} 0.0",
        f"fix             pull_bottom bottom_row addforce 0.0 {-edge_force!r} 0.0",
        verify._damped_static_block(omega=omega, node_mass=float(model.masses.max()),
                                    diameter=model.diameter, group="all"),
        f"variable        ey equal (xcm(top_row,y)-xcm(bottom_row,y))/{side!r}-1",
        "variable        width equal lx",
        "thermo_style    custom step v_ey v_width ke",
        f"thermo          {every}",
        f"run             {steps}",
    ]) + "\n"
    deck = verify.write_case(model, workdir, name="periodic", run_block=run)
    deck.write_text(deck.read_text().replace("boundary        s s s", "boundary        p s s"))
    data = workdir / "periodic.data"
    lines = data.read_text().splitlines()
    lines = [f"{-0.5 * spacing!r} {(nx - 0.5) * spacing!r} xlo xhi" if line.endswith("xlo xhi")
             else line for line in lines]
    data.write_text("\n".join(lines) + "\n")
    thermo = parse_thermo(run_lammps(deck, np=ranks, cwd=workdir).stdout)[-1]
    return sigma, thermo


def test_periodic_plate_is_in_plane_strain(tmp_path):
    """Periodic in x, the plate cannot contract across the pull: sigma_y = E/(1-nu^2) eps_y
    (the wrap links' atoms are summed before the exchange that gives their images)."""
    from demshell.generate import ALUMINIUM_A6063_T6 as m

    sigma, thermo = _periodic_strip_case(tmp_path)
    ey = float(thermo["v_ey"][-1])
    assert abs(ey - float(thermo["v_ey"][-2])) < 1e-5 * abs(ey)     # converged
    stiffness, theory = sigma / ey, m.E / (1.0 - m.nu ** 2)
    print(f"sigma/eps_y = {stiffness:.6g} Pa against E/(1-nu^2) = {theory:.6g} Pa: "
          f"{100 * (stiffness / theory - 1):+.3f} %")
    assert abs(stiffness / theory - 1.0) < 0.02
    # the same on two ranks, bit for bit
    _, two = _periodic_strip_case(tmp_path / "np2", ranks=2)
    assert two["v_ey"][-1] == thermo["v_ey"][-1]
