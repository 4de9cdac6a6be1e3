"""fix dem/shell/wall: momentum exchange, energy conservation, force bookkeeping, input."""

import math

import numpy as np
import pytest

from demshell.runner import LammpsError, parse_thermo, run_lammps
from conftest import make_case, small_plate, stable_dt

ONE_ATOM_DATA = """one particle

1 atoms
1 atom types

-0.01 0.01 xlo xhi
-0.01 0.01 ylo yhi
-0.01 0.03 zlo zhi

Atoms # bpm/sphere

1 1 1 0.002 {density!r} 0.0 0.0 0.0
"""


def test_collision_with_one_particle_exchanges_momentum_as_in_theory(tmp_path):
    """Elastic central collision (no damping): V' = (M-m)/(M+m) V, v' = 2M/(M+m) V."""
    m = 1e-3
    density = m / (math.pi / 6 * 0.002**3)
    (tmp_path / "one.data").write_text(ONE_ATOM_DATA.format(density=density))
    M, V, k = 3e-3, 10.0, 1e6
    mu = m * M / (m + M)
    dt = math.pi * math.sqrt(mu / k) / 400          # 400 steps per contact
    steps = int(4e-3 / V / dt)
    (tmp_path / "one.in").write_text("\n".join([
        "units si", "boundary f f f", "atom_style bpm/sphere", "read_data one.data",
        f"timestep {dt!r}",
        "fix integrate all nve/bpm/sphere",
        f"fix wall all dem/shell/wall 0 0 0.003 0 0 -1 mass {M!r} velocity {V!r} "
        f"stiffness {k!r} damping 0",
        "variable vz1 equal vz[1]",
        "thermo_style custom step f_wall[2] v_vz1 f_wall[4]",
        "thermo_modify format float %.17g",
        f"thermo {steps}",
        f"run {steps}"]) + "\n")
    t = parse_thermo(run_lammps(tmp_path / "one.in", cwd=tmp_path).stdout)[-1]
    assert t["f_wall[4]"][-1] == 0                   # separated again
    wall_v, particle_vz = t["f_wall[2]"][-1], t["v_vz1"][-1]
    assert wall_v == pytest.approx((M - m) / (M + m) * V, rel=1e-6)
    # the wall moves along its normal (0 0 -1): the particle leaves downwards
    assert particle_vz == pytest.approx(-2 * M / (M + m) * V, rel=1e-6)


def plate_impact(tmp_path, *, damping, steps=6000, dt_factor=1.0):
    model = small_plate(nx=8, ny=8)
    dt = stable_dt(model) * dt_factor
    steps = int(steps / dt_factor)
    run = "\n".join([
        f"timestep {dt!r}",
        "fix integrate all nve/bpm/sphere",
        "fix wall all dem/shell/wall 0 0 0.0003 0 0 -1 mass 0.002 velocity 5.0 "
        f"radius 0.00025 damping {damping!r}",
        "compute ekin all ke",
        "compute erot all erotate/sphere",
        "compute epot all pe",
        "compute fz all reduce sum fz",
        "variable emech equal c_ekin+c_erot+c_epot+f_wall[5]+f_wall[6]",
        "variable etotal equal v_emech+f_wall[7]",
        "thermo_style custom step v_emech v_etotal f_wall[3] c_fz f_wall[4] f_wall[7] f_wall[8]",
        "thermo_modify format float %.17g",
        f"thermo {int(50 / dt_factor)}",
        f"run {steps}",
    ]) + "\n"
    deck = make_case(tmp_path, model, run_block=run)
    return parse_thermo(run_lammps(deck, cwd=tmp_path).stdout)[-1]


def test_elastic_impact_conserves_energy(tmp_path):
    """Damping off: wall, particle, bond and contact energies add up to the start, to
    the time step's second-order error (contact onset falls inside a step)."""
    errors = []
    for factor in (1.0, 0.5):
        t = plate_impact(tmp_path / str(factor), damping=0.0, dt_factor=factor)
        assert t["f_wall[4]"].max() > 0              # the wall did hit the plate
        e = t["v_emech"]
        errors.append(np.abs(e - e[0]).max() / e[0])
    print("largest relative energy error at dt, dt/2:", errors)
    assert errors[0] < 5e-4
    assert errors[1] < errors[0] / 3


def test_damped_impact_balances_energy_with_dissipation(tmp_path):
    t = plate_impact(tmp_path, damping=0.5)
    lost = t["f_wall[7]"][-1]
    e = t["v_etotal"]
    assert lost > 0.01 * e[0]
    assert abs(e[-1] - e[0]) < 1e-4 * e[0]


def test_wall_force_is_the_sum_of_contact_forces(tmp_path):
    t = plate_impact(tmp_path, damping=0.3)
    contact = t["f_wall[4]"] > 0
    assert contact.any()
    # bond forces cancel in the sum over all atoms; the rest is the wall's, along -z
    np.testing.assert_allclose(-t["c_fz"], t["f_wall[3]"], rtol=1e-9,
                               atol=1e-9 * t["f_wall[3]"].max())


@pytest.mark.parametrize("args,message", [
    ("0 0 0 0 0 0", "normal (0 0 0) must be a non-zero vector"),
    ("0 0 0 0 0 1 mass -1", "mass = -1 must be > 0"),
    ("0 0 0 0 0 1 velocity 3", "velocity 3 needs a mass"),
    ("0 0 0 0 0 1 mass 1 spring 3", "Unknown fix dem/shell/wall keyword 'spring'"),
    ("0 0 0 0 0 1 stiffness 0", "stiffness = 0 must be > 0"),
    ("0 0 0 0 0 1 damping -0.5", "damping = -0.5 must be >= 0"),
    ("0 0 0", "needs a point and a normal 'px py pz nx ny nz', got 3"),
    ("0 0 0 0 0 1 mass", "missing argument"),
])
def test_bad_wall_input(tmp_path, args, message):
    deck = make_case(tmp_path, small_plate(nx=3, ny=3),
                     run_block=f"fix wall all dem/shell/wall {args}\nrun 0\n")
    with pytest.raises(LammpsError) as failure:
        run_lammps(deck, cwd=tmp_path)
    assert message in failure.value.error_line
