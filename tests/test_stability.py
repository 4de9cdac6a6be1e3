"""Stable time step: the estimate printed at setup, its warning, and a dt sweep that
finds the measured limit within a factor 2 of it; the NaN guard."""

import re

import numpy as np
import pytest

from demshell.runner import LammpsError, parse_thermo, run_lammps
from demshell.section import critical_timestep
from conftest import energy_block, make_case, small_plate, wavy_velocity_block


def sweep_run(tmp_path, model, factor, *, limit="warn", check=True):
    """A short undamped run at `factor` times the estimate; `limit`: the bond style's
    timestep_limit (the sweep runs above the estimate on purpose)."""
    run = "\n".join([
        wavy_velocity_block(model, amplitude=0.01),
        f"timestep {critical_timestep(model) * factor!r}",
        "fix integrate all nve/bpm/sphere",
        energy_block(),
        "thermo_style custom step v_energy", "thermo_modify format float %.10g",
        "thermo 500", "run 5000"]) + "\n"
    deck = make_case(tmp_path / f"{factor}_{limit}", model, run_block=run)
    deck.write_text(deck.read_text().replace("bond_style      dem/shell",
                                             f"bond_style      dem/shell timestep_limit {limit}"))
    return run_lammps(deck, cwd=deck.parent, check=check)


def stable(tmp_path, model, factor) -> bool:
    try:
        energy = parse_thermo(sweep_run(tmp_path, model, factor).stdout)[-1]["v_energy"]
    except LammpsError:
        return False                      # atoms flew apart (lost or NaN)
    return bool(np.all(np.isfinite(energy)) and energy.max() < 1.1 * energy[0])


def test_estimate_is_printed_and_matches_the_python_one(tmp_path):
    model = small_plate(nx=10, ny=7)
    out = sweep_run(tmp_path, model, 0.5, limit="error").stdout
    printed = float(re.search(r"dem/shell: estimated critical time step (\S+),", out).group(1))
    assert printed == pytest.approx(critical_timestep(model), rel=1e-5)
    assert "exceeds the estimated critical time step" not in out


def test_timestep_above_the_estimate_stops_the_run(tmp_path):
    """The default (timestep_limit error) stops at setup naming both values; 'warn' runs."""
    model = small_plate(nx=10, ny=7)
    with pytest.raises(LammpsError) as failure:
        sweep_run(tmp_path, model, 1.5, limit="error")
    dt = critical_timestep(model)
    message = failure.value.error_line
    found = re.search(r"Time step (\S+) exceeds the estimated critical time step (\S+) of "
                      r"bond_style dem/shell \(1\.5 times it\)", message)
    assert found, message
    assert float(found.group(1)) == pytest.approx(1.5 * dt, rel=1e-12)
    assert float(found.group(2)) == pytest.approx(dt, rel=1e-5)
    assert "timestep_limit warn" in message
    warned = sweep_run(tmp_path, model, 1.2, limit="warn").stdout
    assert "WARNING: Time step" in warned and "exceeds the estimated critical time step" in warned


def test_measured_stability_limit_is_within_a_factor_two(tmp_path, figure):
    model = small_plate(nx=12, ny=10)
    assert stable(tmp_path, model, 1.0)      # the estimate is on the safe side ...
    assert not stable(tmp_path, model, 2.0)  # ... by less than a factor 2
    figure(2.0, "x estimate", "time step that is unstable (the estimate itself is stable)")


@pytest.mark.parametrize("guard", ["yes", "no"])
def test_nan_guard_names_the_bond(tmp_path, guard):
    model = small_plate(nx=3, ny=2)
    run = "\n".join(["fix integrate all nve/bpm/sphere", "run 0",
                     # atom 2 dropped onto atom 1: a bond of zero length
                     "set atom 2 x 0.0 y 0.0 z 0.0", "run 1"]) + "\n"
    deck = make_case(tmp_path, model, run_block=run)
    deck.write_text(deck.read_text().replace("bond_style      dem/shell",
                                             f"bond_style      dem/shell nanguard {guard}"))
    if guard == "yes":
        with pytest.raises(LammpsError) as failure:
            run_lammps(deck, cwd=tmp_path)
        assert "non-finite force or torque in the bond between atoms 1 and 2 at step" in \
            failure.value.error_line
    else:
        out = run_lammps(deck, cwd=tmp_path, check=False)
        assert "non-finite force" not in out.stdout + out.stderr


def test_nan_guard_names_the_atom_when_the_springs_are_finite(tmp_path):
    model = small_plate(nx=3, ny=2)
    run = "\n".join(["variable huge atom 1e308*10",      # an infinite velocity
                     "set atom 2 vx v_huge", "run 0"]) + "\n"
    deck = make_case(tmp_path, model, run_block=run)
    text = re.sub(r"^(bond_coeff .*)$", r"\1 damping 0.05", deck.read_text(), flags=re.M)
    deck.write_text(text)
    with pytest.raises(LammpsError) as failure:
        run_lammps(deck, cwd=tmp_path)
    # the dashpots carry the infinity, the springs do not (the positions are finite)
    assert re.search(r"non-finite force or torque on atom \d+ at step 0, though its dem/shell "
                     r"bonds' springs are finite", failure.value.error_line)


@pytest.mark.stress
def test_spinning_plate_at_100_m_per_s_rim_speed_keeps_shape_and_energy(tmp_path, figure):
    model = small_plate(nx=11, ny=11)                  # 10 mm square
    omega = float(100.0 / (0.5 * np.sqrt(2) * 10e-3))  # rim (corner) speed 100 m/s
    c = [float(v) for v in model.positions.mean(axis=0)]
    run = "\n".join([
        f"variable vx atom {-omega!r}*(y-{c[1]!r})",
        f"variable vy atom {omega!r}*(x-{c[0]!r})",
        "velocity all set v_vx v_vy 0",
        f"set group all omega 0 0 {omega!r}",
        f"timestep {0.5 * critical_timestep(model)!r}",
        "fix integrate all nve/bpm/sphere",
        energy_block(),
        "compute bl all bond/local b1",
        "compute strain all reduce max c_bl inputs local",
        "thermo_style custom step v_energy c_strain", "thermo_modify format float %.15g",
        "thermo 5000", "run 100000"]) + "\n"
    deck = make_case(tmp_path, model, run_block=run)
    t = parse_thermo(run_lammps(deck, cwd=tmp_path).stdout)[-1]
    e = t["v_energy"]
    # a spinning disc stretches by about (3 + nu)/8 rho (omega R)^2 / E: below
    # rho v^2 / E = 3.9e-4 at the rim speed v; the plate keeps its shape
    assert t["c_strain"].max() < 2690.0 * 100.0**2 / 69.7e9
    assert np.abs(e - e[0]).max() < 1e-6 * e[0]
    figure(np.abs(e - e[0]).max() / e[0], "relative", "energy change, plate spinning at 100 m/s rim speed")


@pytest.mark.stress
def test_long_undamped_run_drifts_little(tmp_path, figure):
    """10^6 steps at half the estimated critical step: the energy, averaged over windows
    of 10^4 steps (Verlet's bounded fluctuation averages out), drifts below 1e-4."""
    model = small_plate(nx=8, ny=6)
    run = "\n".join([
        wavy_velocity_block(model, amplitude=0.01),
        f"timestep {0.5 * critical_timestep(model)!r}",
        "fix integrate all nve/bpm/sphere",
        energy_block(),
        "fix window all ave/time 10 1000 10000 v_energy",
        "thermo_style custom step f_window", "thermo_modify format float %.15g",
        "thermo 10000", "run 1000000"]) + "\n"
    deck = make_case(tmp_path, model, run_block=run)
    e = parse_thermo(run_lammps(deck, cwd=tmp_path).stdout)[-1]["f_window"][1:]
    drift = abs(e[-10:].mean() - e[:10].mean()) / e[:10].mean()
    print(f"energy drift over 10^6 steps (window means): {drift:.2e}; window spread "
          f"{(e.max() - e.min()) / e.mean():.2e}")
    assert drift < 1e-4
    figure(drift, "relative", "energy drift over 10^6 undamped steps")
