"""Objectivity, force/moment balance and energy consistency of dem/shell, in-process."""

import math

import numpy as np
import pytest

from demshell.generate import ALUMINIUM_A6063_T6, ShellModel
from demshell.runner import LammpsError, parse_thermo, run_lammps
from conftest import (axis_angle_quat, energy_block, make_case, quat_mul,
                      rotation_matrix, small_plate, stable_dt)


def load(lmp_factory, deck):
    lmp = lmp_factory()
    lmp.file(str(deck))
    return lmp


def arrays(lmp):
    """Views of x, quat and copies of f, torque, ordered by atom ID (serial run)."""
    tag = lmp.numpy.extract_atom("id")
    order = np.argsort(tag)
    x = lmp.numpy.extract_atom("x")
    q = lmp.numpy.extract_atom("quat")
    f = np.array(lmp.numpy.extract_atom("f"))[order]
    t = np.array(lmp.numpy.extract_atom("torque"))[order]
    return order, x, q, f, t


def perturb(lmp, rng, *, dx, dangle):
    order, x, q, _, _ = arrays(lmp)
    x[:] += rng.normal(scale=dx, size=x.shape)
    small = np.array([axis_angle_quat(rng.normal(size=3), rng.normal(scale=dangle))
                      for _ in range(len(q))])
    q[:] = quat_mul(q, small)


def rigid_motion(lmp, R, qR, shift):
    _, x, q, _, _ = arrays(lmp)
    centre = x.mean(axis=0)
    x[:] = (x - centre) @ R.T + centre + shift
    q[:] = quat_mul(np.broadcast_to(qR, q.shape), q)


def snapshot(lmp):
    _, x, q, _, _ = arrays(lmp)
    return np.array(x), np.array(q)


def restore(lmp, state):
    _, x, q, _, _ = arrays(lmp)
    x[:] = state[0]
    q[:] = state[1]


def forces(lmp):
    lmp.command("run 0 post no")
    _, _, _, f, t = arrays(lmp)
    return f, t


@pytest.fixture
def random_plate(tmp_path, lammps_instance):
    """A plate whose bonds are created with random (non-identity) quaternions."""
    model = small_plate(nx=7, ny=5)
    deck = make_case(tmp_path, model, run_block="set group all quat/random 4711\n"
                                                 "fix integrate all nve/bpm/sphere\n")
    lmp = load(lammps_instance, deck)
    lmp.command("run 0 post no")
    return lmp, model


def cut_first_bond(tmp_path, lammps_instance, *, nx, ny, extra=""):
    """A deformed plate with random quaternions, its forces and torques with all bonds
    and after delete_bonds ... remove of the bond between atoms 1 and 2."""
    model = small_plate(nx=nx, ny=ny)
    deck = make_case(tmp_path, model, run_block="set group all quat/random 4711\n" + extra +
                     "fix integrate all nve/bpm/sphere\n")
    lmp = load(lammps_instance, deck)
    lmp.command("run 0 post no")
    perturb(lmp, np.random.default_rng(17), dx=2e-6, dangle=2e-3)
    f_all, t_all = forces(lmp)
    lmp.command("group first_bond id 1 2")
    lmp.command("delete_bonds first_bond bond 1* remove")
    f_cut, t_cut = forces(lmp)
    return lmp, (f_all, t_all), (f_cut, t_cut)


@pytest.mark.parametrize("poisson", [False, True])
def test_a_bond_does_not_depend_on_its_companions_in_a_vector_block(tmp_path, lammps_instance,
                                                                    poisson):
    """The first pass computes four bonds at once, one per vector lane. Removing the first
    bond shifts every other bond to another lane and block (and, with the Poisson
    coupling, to other ring slots), yet every atom away from it must get bit for bit the
    same force and torque: a bond's arithmetic does not depend on its companions."""
    nx = 12    # 12 x 9 nodes, 195 bonds: several 64-bond chunks
    extra = "fix poisson all dem/shell/poisson\n" if poisson else ""
    _, (f_all, t_all), (f_cut, t_cut) = cut_first_bond(tmp_path, lammps_instance, nx=nx, ny=9,
                                                       extra=extra)
    affected = {1, 2}
    if poisson:    # the link's atoms' sums change, and so do their other bonds' forces
        affected |= {1 + 1, 1 + nx, 2 + 1, 2 + nx}    # atom IDs j nx + i + 1
    keep = np.array([i + 1 not in affected for i in range(len(f_all))])
    assert np.abs(f_all[keep]).max() > 0
    assert np.array_equal(f_all[keep], f_cut[keep])
    assert np.array_equal(t_all[keep], t_cut[keep])
    assert not np.array_equal(f_all[~keep], f_cut[~keep])


def test_bond_history_follows_bond_list_edits(tmp_path, lammps_instance):
    """delete_bonds ... remove moves the last bond of an atom's list into the hole, and
    create_bonds appends: the history slots follow by partner ID. The remaining bonds
    keep their references (forces as before away from the removed bond), and a bond
    created again gets a fresh reference, in which it exerts no force."""
    lmp, (f_all, _), (f_cut, t_cut) = cut_first_bond(tmp_path, lammps_instance, nx=8, ny=6)
    away = np.arange(len(f_all)) >= 2
    assert np.array_equal(f_all[away], f_cut[away])
    lmp.command("create_bonds single/bond 1 1 2")
    f_new, t_new = forces(lmp)
    assert np.abs(f_new - f_cut).max() < 1e-9 * np.abs(f_cut).max()
    assert np.abs(t_new - t_cut).max() < 1e-9 * np.abs(t_cut).max()


@pytest.mark.parametrize("angle", [0.7, math.pi - 1e-3, math.pi - 1e-9, 2.5])
def test_rigid_rotation_gives_no_forces(random_plate, angle):
    lmp, model = random_plate
    rng = np.random.default_rng(int(angle * 1000))
    reference = snapshot(lmp)
    perturb(lmp, rng, dx=1e-6, dangle=1e-3)
    f_loaded, t_loaded = forces(lmp)
    scale_f = np.abs(f_loaded).max()
    scale_t = np.abs(t_loaded).max()
    assert scale_f > 0 and scale_t > 0

    restore(lmp, reference)
    axis = rng.normal(size=3)
    rigid_motion(lmp, rotation_matrix(axis, angle), axis_angle_quat(axis, angle),
                 shift=np.array([3e-3, -1e-3, 2e-3]))
    f, t = forces(lmp)
    assert np.abs(f).max() < 1e-10 * scale_f
    assert np.abs(t).max() < 1e-10 * scale_t


@pytest.mark.parametrize("angle", [1.1, math.pi - 1e-4])
def test_forces_rotate_with_a_deformed_plate(random_plate, angle):
    """Objectivity of a deformed state: rotating it rotates its forces and torques."""
    lmp, _ = random_plate
    rng = np.random.default_rng(7)
    perturb(lmp, rng, dx=2e-6, dangle=2e-3)
    f0, t0 = forces(lmp)
    axis = rng.normal(size=3)
    R = rotation_matrix(axis, angle)
    rigid_motion(lmp, R, axis_angle_quat(axis, angle), shift=np.zeros(3))
    f1, t1 = forces(lmp)
    assert np.abs(f1 - f0 @ R.T).max() < 1e-10 * np.abs(f0).max()
    assert np.abs(t1 - t0 @ R.T).max() < 1e-10 * np.abs(t0).max()


def bond_pairs(n: int, rng) -> ShellModel:
    """n separate two-atom bonds with random directions and tilted random normals."""
    d = 1e-3
    pos, normals, bonds = [], [], []
    for k in range(n):
        e = rng.normal(size=3)
        e /= np.linalg.norm(e)
        nrm = np.cross(e, rng.normal(size=3))
        na = nrm / np.linalg.norm(nrm) + 0.2 * e
        nb = nrm / np.linalg.norm(nrm) - 0.1 * e + 0.1 * rng.normal(size=3)
        base = np.array([k * 10 * d, 0.0, 0.0])
        pos += [base, base + d * e]
        normals += [na / np.linalg.norm(na), nb / np.linalg.norm(nb)]
        bonds.append((2 * k, 2 * k + 1))
    return ShellModel(positions=np.array(pos), normals=np.array(normals),
                      areas=np.full(2 * n, d * d), bonds=np.array(bonds),
                      bond_widths=np.full(n, d), thickness=0.5e-3,
                      material=ALUMINIUM_A6063_T6, diameter=d)


def single_bond(direction) -> ShellModel:
    """One 1 mm bond from atom 1 along `direction`, both shell normals along z."""
    model = bond_pairs(1, np.random.default_rng(0))
    model.positions[1] = model.positions[0] + 1e-3 * np.asarray(direction, dtype=float)
    model.normals[:] = [0.0, 0.0, 1.0]
    return model


def test_each_bond_balances_force_and_moment(tmp_path, lammps_instance):
    rng = np.random.default_rng(11)
    model = bond_pairs(40, rng)
    deck = make_case(tmp_path, model, run_block="set group all quat/random 99\n"
                                                "fix integrate all nve/bpm/sphere\n")
    lmp = load(lammps_instance, deck)
    lmp.command("run 0 post no")
    perturb(lmp, rng, dx=5e-5, dangle=0.3)   # large deformations on purpose
    f, t = forces(lmp)
    _, x, _, _, _ = arrays(lmp)
    order = np.argsort(lmp.numpy.extract_atom("id"))
    x = np.array(x)[order]
    for k in range(40):
        a, b = 2 * k, 2 * k + 1
        fscale = np.abs(f[a]).max()
        assert fscale > 0
        assert np.abs(f[a] + f[b]).max() < 1e-12 * fscale
        moment = t[a] + t[b] + np.cross(x[a], f[a]) + np.cross(x[b], f[b])
        mscale = np.abs(t[[a, b]]).max() + fscale * 1e-3
        assert np.abs(moment).max() < 1e-10 * mscale


def test_forces_are_the_energy_gradient(tmp_path, lammps_instance):
    """fix numdiff: finite differences of the bond energy against the bond forces."""
    model = small_plate(nx=5, ny=4)
    deck = make_case(tmp_path, model, run_block="set group all quat/random 5\n"
                                                "fix integrate all nve/bpm/sphere\n")
    lmp = load(lammps_instance, deck)
    lmp.command("run 0 post no")
    perturb(lmp, np.random.default_rng(3), dx=2e-5, dangle=0.05)
    lmp.command("fix numdiff all numdiff 1 1e-10")
    lmp.command("run 0 post no")
    order = np.argsort(lmp.numpy.extract_atom("id"))
    f = np.array(lmp.numpy.extract_atom("f"))[order]
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY
    fd = np.array(lmp.numpy.extract_fix("numdiff", LMP_STYLE_ATOM, LMP_TYPE_ARRAY))[order]
    assert np.abs(f).max() > 0
    assert np.abs(fd - f).max() < 1e-6 * np.abs(f).max()


def test_free_rigid_spin_conserves_energy(tmp_path):
    """A free plate spinning and tumbling keeps its shape and its energy (undamped)."""
    from demshell.runner import parse_thermo, run_lammps

    model = small_plate(nx=9, ny=9)
    omega = [300.0, -200.0, 900.0]  # rad/s; rim speed a few m/s
    centre = [float(c) for c in model.positions.mean(axis=0)]
    dt = stable_dt(model)
    run = "\n".join([
        f"variable vx atom {omega[1]!r}*(z-{centre[2]!r})-{omega[2]!r}*(y-{centre[1]!r})",
        f"variable vy atom {omega[2]!r}*(x-{centre[0]!r})-{omega[0]!r}*(z-{centre[2]!r})",
        f"variable vz atom {omega[0]!r}*(y-{centre[1]!r})-{omega[1]!r}*(x-{centre[0]!r})",
        "velocity all set v_vx v_vy v_vz",
        f"set group all omega {omega[0]!r} {omega[1]!r} {omega[2]!r}",
        f"timestep {dt!r}",
        "fix integrate all nve/bpm/sphere",
        energy_block("etotal"),
        "thermo_style custom step c_ekin c_erot c_epot v_etotal",
        "thermo_modify format float %.17g",
        "thermo 2000",
        "run 40000",
    ]) + "\n"
    deck = make_case(tmp_path, model, run_block=run)
    thermo = parse_thermo(run_lammps(deck, cwd=tmp_path).stdout)[-1]
    e = thermo["v_etotal"]
    # the body turns through several radians: a real large rotation
    assert np.linalg.norm(omega) * 40000 * dt > 1.0
    assert np.abs(e - e[0]).max() < 1e-6 * e[0]
    # shape kept: strain energy stays a tiny fraction of the motion's energy
    assert thermo["c_epot"].max() < 1e-4 * e[0]


def test_single_reports_strain_rotation_and_moments(tmp_path, lammps_instance):
    """compute bond/local through single(): a bond stretched by a known strain and bent
    by a known angle reports them and the matching force and moment."""
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY
    from demshell.section import bond_stiffness

    model = single_bond([1.0, 0.0, 0.0])
    deck = make_case(tmp_path, model, run_block="fix integrate all nve/bpm/sphere\n")
    lmp = load(lammps_instance, deck)
    lmp.command("run 0 post no")
    _, x, q, _, _ = arrays(lmp)
    order = np.argsort(lmp.numpy.extract_atom("id"))
    strain, angle = 2e-4, 3e-3
    x[order[1], 0] += strain * 1e-3
    q[order[1]] = axis_angle_quat([0.0, 1.0, 0.0], angle)   # bending about e2
    lmp.command("compute bl all bond/local engpot b1 b4 b5 b6 b7 b9")
    lmp.command("run 0 post no")
    row = np.array(lmp.numpy.extract_compute("bl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)).ravel()
    m = model.material
    k = bond_stiffness(E=m.E, nu=m.nu, thickness=model.thickness, width=1e-3, d0=1e-3)
    assert row[1] == pytest.approx(strain, rel=1e-9)
    assert abs(row[2]) < 1e-12 and abs(row[4]) < 1e-12
    assert row[3] == pytest.approx(angle, rel=1e-9)
    assert row[5] == pytest.approx(float(k.normal) * strain * 1e-3, rel=1e-9)
    assert row[6] == pytest.approx(float(k.bending) * angle, rel=1e-9)
    # shear from the half rotation of the mid frame adds to the energy; the rest is exact
    assert row[0] >= 0.5 * float(k.normal) * (strain * 1e-3) ** 2 + 0.5 * float(k.bending) * angle**2


def test_virial_matches_positions_times_forces(random_plate):
    """The tallied virial of the non-central bond forces is sum_i x_i f_i."""
    lmp, _ = random_plate
    perturb(lmp, np.random.default_rng(5), dx=3e-6, dangle=3e-3)
    lmp.command("compute virial all pressure NULL virial")
    lmp.command("thermo_style custom step c_virial[*]")
    lmp.command("run 0")
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR
    p = np.array(lmp.numpy.extract_compute("virial", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR))
    volume = lmp.get_thermo("vol")
    _, x, _, f, _ = arrays(lmp)
    order = np.argsort(lmp.numpy.extract_atom("id"))
    x = np.array(x)[order]
    w = np.array([(x[:, 0] * f[:, 0]).sum(), (x[:, 1] * f[:, 1]).sum(), (x[:, 2] * f[:, 2]).sum(),
                  (x[:, 0] * f[:, 1]).sum(), (x[:, 0] * f[:, 2]).sum(), (x[:, 1] * f[:, 2]).sum()])
    scale = np.abs(w).max()
    assert scale > 0
    assert np.abs(p * volume - w).max() < 1e-9 * scale


@pytest.mark.parametrize("angle", [0.3, 1.5, 2.8])
def test_torques_are_the_energy_gradient_at_large_rotations(tmp_path, lammps_instance, angle):
    """Finite differences of the bond energy under small rotations of either particle
    against the torques, with a large relative rotation, stretch and shear."""
    rng = np.random.default_rng(int(10 * angle))
    model = bond_pairs(1, rng)
    deck = make_case(tmp_path, model, run_block="fix integrate all nve/bpm/sphere\n")
    lmp = load(lammps_instance, deck)
    lmp.command("run 0 post no")
    order, x, q, _, _ = arrays(lmp)
    x[order[1]] += rng.normal(scale=5e-5, size=3)
    q[order[1]] = quat_mul(axis_angle_quat(rng.normal(size=3), angle), q[order[1]])
    q[order[0]] = quat_mul(axis_angle_quat(rng.normal(size=3), 0.2), q[order[0]])
    _, torque = forces(lmp)
    base = np.array(q)
    eps = 1e-6
    for atom in (0, 1):
        gradient = np.zeros(3)
        for k in range(3):
            energies = []
            for sign in (1.0, -1.0):
                q[:] = base
                turn = axis_angle_quat(np.eye(3)[k], sign * eps)
                q[order[atom]] = quat_mul(turn, base[order[atom]])
                lmp.command("run 0 post no")
                energies.append(lmp.get_thermo("pe"))
            gradient[k] = (energies[0] - energies[1]) / (2 * eps)
        q[:] = base
        scale = np.abs(torque[atom]).max()
        assert scale > 0
        assert np.abs(-gradient - torque[atom]).max() < 1e-6 * scale, (atom, gradient, torque[atom])


@pytest.mark.parametrize("zeta", [0.02, 0.1])
def test_bond_damping_ratio(tmp_path, zeta):
    """Two particles on one bond, stretched and released: the axial mode decays with
    the logarithmic decrement of the damping ratio, 2 pi zeta / sqrt(1 - zeta^2)."""
    from demshell.runner import run_lammps
    from demshell.section import critical_timestep

    model = bond_pairs(1, np.random.default_rng(1))
    model.positions[1] = model.positions[0] + [1e-3, 0.0, 0.0]
    model.normals[:] = [0.0, 0.0, 1.0]
    dt = 0.02 * critical_timestep(model)
    run = "\n".join([
        f"timestep {dt!r}",
        "fix integrate all nve/bpm/sphere",
        "run 0",
        "set atom 2 x 0.00100001",
        "variable gap equal x[2]-x[1]-0.001",
        "variable time equal time",
        "fix record all ave/time 1 1 1 v_time v_gap file gap.dat format ' %.17g'",
        "run 3000",
    ]) + "\n"
    deck = make_case(tmp_path, model, run_block=run)
    text = deck.read_text().replace("0.0005 0.001\n", f"0.0005 0.001 damping {zeta!r}\n")
    assert f"damping {zeta!r}" in text
    deck.write_text(text)
    run_lammps(deck, cwd=tmp_path)
    data = np.loadtxt(tmp_path / "gap.dat", comments="#")
    gap = data[:, 2]
    peaks = [i for i in range(1, len(gap) - 1) if gap[i] > gap[i - 1] and gap[i] >= gap[i + 1]
             and gap[i] > 0]
    assert len(peaks) >= 3
    decrement = np.log(gap[peaks[0]] / gap[peaks[1]])
    expected = 2 * np.pi * zeta / np.sqrt(1 - zeta**2)
    assert decrement == pytest.approx(expected, rel=0.02)


@pytest.mark.parametrize("axis,component", [([1.0, 0.0, 0.0], 2), ([0.0, 1.0, 0.0], 1),
                                            ([0.0, 0.0, 1.0], 0)])
def test_type_normal_sets_the_frame_of_a_web_link(tmp_path, lammps_instance, axis, component):
    """A link along z between two particles whose normals lie along it (a web between two
    skins) has no frame from its particles; 'normal 1 0 0' gives e3 = x, e2 = -y: a turn
    about x is in-plane bending, about y out-of-plane bending, about z twist."""
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

    model = single_bond([0.0, 0.0, 1.0])
    model.bond_normals = np.array([[1.0, 0.0, 0.0]])
    deck = make_case(tmp_path, model, run_block="fix integrate all nve/bpm/sphere\n")
    assert "normal 1.0 0.0 0.0" in deck.read_text()
    lmp = load(lammps_instance, deck)
    lmp.command("run 0 post no")
    _, _, q, _, _ = arrays(lmp)
    order = np.argsort(lmp.numpy.extract_atom("id"))
    angle = 2e-3
    q[order[1]] = axis_angle_quat(axis, angle)
    lmp.command("compute bl all bond/local b4 b5 b6")
    lmp.command("run 0 post no")
    rot = np.array(lmp.numpy.extract_compute("bl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)).ravel()
    expected = np.zeros(3)
    expected[component] = -angle if component == 1 else angle   # e2 = -y
    assert rot == pytest.approx(expected, abs=1e-12)


def test_link_along_its_particles_normals_needs_a_type_normal(tmp_path):
    model = single_bond([0.0, 0.0, 1.0])
    deck = make_case(tmp_path, model, run_block="run 0\n")
    with pytest.raises(LammpsError, match="leave no shell normal orthogonal to the bond"):
        run_lammps(deck, cwd=deck.parent)


def test_energy_is_continuous_when_a_bond_folds_past_half_a_turn(tmp_path, lammps_instance):
    """Particle b turned continuously through pi about an axis off the bond (and particle
    a turned too, so the bond is not along a's frame): the relative rotation is not
    wrapped to the shortest one, so the elastic energy is a smooth function of the angle
    through pi (it used to jump by the shear of a mid frame turned by half a turn)."""
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_VECTOR

    model = single_bond([1.0, 0.0, 0.0])
    deck = make_case(tmp_path, model, run_block="fix integrate all nve/bpm/sphere\n")
    lmp = load(lammps_instance, deck)
    lmp.command("run 0 post no")
    lmp.command("compute e all bond/local engpot")
    _, _, q, _, _ = arrays(lmp)
    order = np.argsort(lmp.numpy.extract_atom("id"))
    qa = axis_angle_quat([0.0, 0.0, 1.0], math.radians(30.0))
    axis = [0.983, 0.0, 0.184]
    angles = np.radians(np.linspace(170.0, 190.0, 41))
    energy = []
    for angle in angles:
        q[order[0]] = qa
        q[order[1]] = quat_mul(qa, axis_angle_quat(axis, angle))   # continuous in angle
        lmp.command("run 0 post no")
        energy.append(float(np.asarray(lmp.numpy.extract_compute(
            "e", LMP_STYLE_LOCAL, LMP_TYPE_VECTOR))[0]))
    energy = np.array(energy)
    steps = np.abs(np.diff(energy))
    # smooth: no step is more than twice its neighbours' mean (a jump would be ~1000x)
    assert steps.max() < 2.0 * np.median(steps)
    assert np.all(np.diff(energy) > 0)          # still winding up


@pytest.mark.parametrize("fracture", [None, "plastic perfect strain 0.0046 fracture 0.2"])
def test_an_overturned_bond_breaks_or_stops_the_run(tmp_path, fracture):
    """Turned by more than 4 pi / 3, a bond breaks when its type may break; otherwise the
    run stops naming it (the rotation vector would reach its singularity at 2 pi)."""
    model = single_bond([1.0, 0.0, 0.0])
    # particle 2 spins about the bond's normal: 250 degrees of bending in 250 steps
    run = "\n".join(["set atom 2 omega 0 0 1000", "timestep 1.7453292519943296e-05",
                     "fix turn all nve/dem/shell", "fix hold all freeze", "compute nb all nbond/atom",
                     "compute bonds all reduce sum c_nb", "thermo_style custom step c_bonds",
                     "thermo 10", "run 250"]) + "\n"
    deck = make_case(tmp_path, model, run_block=run)
    # the particles are frozen and turned at a prescribed rate: no stability limit applies
    deck.write_text(deck.read_text().replace("bond_style      dem/shell",
                                             "bond_style      dem/shell timestep_limit warn"))
    if fracture:
        deck.write_text(deck.read_text().replace("0.001\n", f"0.001 {fracture}\n", 1))
        t = parse_thermo(run_lammps(deck, cwd=tmp_path).stdout)[-1]
        turned = np.degrees(1000.0 * 1.7453292519943296e-05 * t["Step"])
        assert np.all(t["c_bonds"][turned < 239.0] == 2)
        assert np.all(t["c_bonds"][turned > 241.0] == 0)
    else:
        with pytest.raises(LammpsError, match="has turned by more than 4 pi/3"):
            run_lammps(deck, cwd=tmp_path)
