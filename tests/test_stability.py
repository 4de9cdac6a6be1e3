"""Stable time step: the estimate printed at setup, its warning, and a dt sweep that
finds the measured limit within a factor 2 of it; the NaN guard."""

import re

import numpy as np
import pytest

from demshell.runner import LammpsError, parse_thermo, run_lammps
from demshell.section import critical_timestep
from conftest import make_case, small_plate, wavy_velocity_block


def sweep_run(tmp_path, model, factor):
    run = "\n".join([
        wavy_velocity_block(model, amplitude=0.01),
        f"timestep {critical_timestep(model) * factor!r}",
        "fix integrate all nve/bpm/sphere",
        "compute ekin all ke", "compute erot all erotate/sphere", "compute epot all pe",
        "variable energy equal c_ekin+c_erot+c_epot",
        "thermo_style custom step v_energy", "thermo_modify format float %.10g",
        "thermo 500", "run 5000"]) + "\n"
    deck = make_case(tmp_path / str(factor), model, run_block=run)
    return run_lammps(deck, cwd=deck.parent)


def stable(tmp_path, model, factor) -> bool:
    try:
        energy = parse_thermo(sweep_run(tmp_path, model, factor).stdout)[-1]["v_energy"]
    except LammpsError:
        return False                      # atoms flew apart (lost or NaN)
    return bool(np.all(np.isfinite(energy)) and energy.max() < 1.1 * energy[0])


def test_estimate_is_printed_and_matches_the_python_one(tmp_path):
    model = small_plate(nx=10, ny=7)
    out = sweep_run(tmp_path, model, 0.5).stdout
    printed = float(re.search(r"dem/shell: estimated critical time step (\S+),", out).group(1))
    assert printed == pytest.approx(critical_timestep(model), rel=1e-5)
    assert "exceeds the estimated critical time step" not in out
    warned = sweep_run(tmp_path, model, 1.2).stdout
    assert "WARNING: Time step" in warned and "exceeds the estimated critical time step" in warned


def test_measured_stability_limit_is_within_a_factor_two(tmp_path):
    model = small_plate(nx=12, ny=10)
    assert stable(tmp_path, model, 1.0)      # the estimate is on the safe side ...
    assert not stable(tmp_path, model, 2.0)  # ... by less than a factor 2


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
