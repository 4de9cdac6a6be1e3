"""fix nve/dem/shell against the stock fix nve/bpm/sphere: the same velocity Verlet, with
the orientation advanced by the exact rotation of each step."""

import numpy as np
import pytest

from demshell.runner import LammpsError, parse_thermo, run_lammps
from conftest import axis_angle_quat, energy_block, make_case, quat_mul, small_plate, stable_dt, wavy_velocity_block


def spinning_particle(lmp, integrator: str, *, omega, dt: float, steps: int) -> np.ndarray:
    lmp.commands_string(f"""
        units si
        atom_style bpm/sphere
        region box block -1 1 -1 1 -1 1
        create_box 1 box
        create_atoms 1 single 0 0 0
        set atom 1 diameter 0.1 density 1000 quat 1 2 3 40
        velocity all set 0 0 0
        set atom 1 omega {omega[0]!r} {omega[1]!r} {omega[2]!r}
        timestep {dt!r}
        fix integrate all {integrator}
        run {steps}
    """)
    return np.array(lmp.numpy.extract_atom("quat")[0])


@pytest.mark.parametrize("omega", [(3.0, -1.0, 2.0), (4000.0, 2500.0, -1000.0)])
def test_free_spin_is_the_exact_rotation(lammps_instance, omega):
    dt, steps = 1e-5, 2000
    q0 = spinning_particle(lammps_instance(), "nve/dem/shell", omega=omega, dt=dt, steps=0)
    w = np.asarray(omega)
    angle = np.linalg.norm(w) * dt * steps
    exact = quat_mul(axis_angle_quat(w, angle), q0)
    ours = spinning_particle(lammps_instance(), "nve/dem/shell", omega=omega, dt=dt, steps=steps)
    stock = spinning_particle(lammps_instance(), "nve/bpm/sphere", omega=omega, dt=dt, steps=steps)
    err_ours = np.abs(ours - exact).max()
    err_stock = np.abs(stock - exact).max()
    assert err_ours < 1e-11
    assert err_ours <= err_stock


def tumbling_plate_run(tmp_path, integrator: str, dt_factor: float, steps_at_full: int = 400):
    model = small_plate(nx=8, ny=6)
    dt = stable_dt(model) * dt_factor
    steps = int(round(steps_at_full / dt_factor))
    run = "\n".join([
        wavy_velocity_block(model, amplitude=0.5),
        # a rigid spin about a tilted axis on top, particles turning with it, so that
        # orientations change by large angles
        "velocity all ramp vz -20 20 x 0 0.007 sum yes",
        f"set group all omega 0 {-40 / 0.007!r} 0",
        f"timestep {dt!r}",
        f"fix integrate all {integrator}",
        energy_block(),
        "thermo_style custom step v_energy",
        "thermo_modify format float %.15g",
        f"thermo {steps // 10}",
        f"run {steps}",
        "write_dump all custom final.dump id x y z modify sort id format float %.17g",
    ]) + "\n"
    name = f"{integrator.replace('/', '_')}_{dt_factor}"
    deck = make_case(tmp_path / name, model, run_block=run)
    out = run_lammps(deck, cwd=deck.parent).stdout
    energy = parse_thermo(out)[-1]["v_energy"]
    lines = (deck.parent / "final.dump").read_text().splitlines()[9:]
    positions = np.array([[float(c) for c in line.split()[1:]] for line in lines])
    return positions, energy


def test_plate_trajectory_converges_to_the_stock_one(tmp_path, figure):
    gaps = []
    for factor in (1.0, 0.5):
        ours, _ = tumbling_plate_run(tmp_path, "nve/dem/shell", factor)
        stock, _ = tumbling_plate_run(tmp_path, "nve/bpm/sphere", factor)
        gaps.append(np.abs(ours - stock).max())
    # both are second order: their gap shrinks at least 4-fold per halved step
    assert gaps[1] < gaps[0] / 3.5
    assert gaps[0] < 1e-3 * 1e-3      # below 1e-3 of the 1 mm spacing
    figure(gaps[0] / gaps[1], "x", "shrink of the gap to nve/bpm/sphere per halved step")


def test_energy_is_conserved_as_well_as_by_the_stock_integrator(tmp_path):
    _, ours = tumbling_plate_run(tmp_path, "nve/dem/shell", 0.5)
    _, stock = tumbling_plate_run(tmp_path, "nve/bpm/sphere", 0.5)
    drift_ours = np.abs(ours - ours[0]).max() / ours[0]
    drift_stock = np.abs(stock - stock[0]).max() / stock[0]
    assert drift_ours <= 1.1 * drift_stock


@pytest.mark.parametrize("command,message", [
    ("fix bad all nve/dem/shell disc", "unexpected argument 'disc'"),
])
def test_bad_input(tmp_path, command, message):
    model = small_plate(nx=3, ny=2)
    deck = make_case(tmp_path, model, run_block=command + "\nrun 1\n")
    with pytest.raises(LammpsError, match=message):
        run_lammps(deck, cwd=deck.parent)


def test_requires_oriented_spheres(lammps_instance):
    lmp = lammps_instance()
    lmp.commands_string("""
        units si
        atom_style atomic
        region box block -1 1 -1 1 -1 1
        create_box 1 box
    """)
    with pytest.raises(Exception, match="requires per-atom quat, radius, omega, torque and rmass"):
        lmp.command("fix integrate all nve/dem/shell")
