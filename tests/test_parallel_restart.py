"""Rank-count independence, newton_bond on/off and restart continuation (subprocess runs)."""

import numpy as np
import pytest

from demshell.runner import parse_thermo, run_lammps
from conftest import energy_block, make_case, small_plate, stable_dt, wavy_velocity_block

THERMO = ("thermo_style custom step c_ekin c_erot c_epot v_etotal v_zc\n"
          "thermo_modify format float %.17g\n")


def dynamics_block(model, steps, *, fresh=True):
    """Integrate and record energies; `fresh` gives the initial motion (not after a
    restart, which has it)."""
    return "\n".join([
        wavy_velocity_block(model) if fresh else "",
        f"timestep {stable_dt(model)!r}",
        "fix integrate all nve/bpm/sphere",
        energy_block("etotal"),
        "variable zc equal z[150]",
        THERMO,
        "thermo 100",
        f"run {steps}",
    ]) + "\n"


def thermo_of(deck, workdir, ranks=1):
    return parse_thermo(run_lammps(deck, np=ranks, cwd=workdir).stdout)


def assert_same(a, b, rtol, *, energy_scale=False):
    """Columns equal to `rtol` of their own size or, with `energy_scale`, the energies to
    `rtol` of the total energy (for runs that sum forces in another order)."""
    for key in ("c_ekin", "c_erot", "c_epot", "v_etotal", "v_zc"):
        own = np.abs(a[key]).max()
        scale = np.abs(a["v_etotal"]).max() if energy_scale and key != "v_zc" else own
        assert np.abs(a[key] - b[key]).max() <= rtol * scale, key


@pytest.fixture(scope="module")
def plate_model():
    return small_plate(nx=24, ny=16)


@pytest.mark.mpi
def test_results_do_not_depend_on_rank_count(tmp_path, plate_model):
    """newton_bond off: every atom sums its bonds in its own slot order, so the
    trajectory is the same bit for bit; only the thermo sums over ranks differ."""
    deck = make_case(tmp_path, plate_model, run_block=dynamics_block(plate_model, 1500))
    serial = thermo_of(deck, tmp_path)[-1]
    for ranks in (2, 4):
        parallel = thermo_of(deck, tmp_path, ranks)[-1]
        assert_same(serial, parallel, 1e-10)


@pytest.mark.mpi
def test_newton_bond_on_matches_off(tmp_path, plate_model):
    """newton_bond on adds ghost forces by reverse communication, in another order:
    the runs agree to accumulated round-off."""
    off = make_case(tmp_path / "off", plate_model, run_block=dynamics_block(plate_model, 800))
    on = make_case(tmp_path / "on", plate_model, run_block=dynamics_block(plate_model, 800))
    on.write_text(on.read_text().replace("newton          on off", "newton          on on"))
    a = thermo_of(off, tmp_path / "off", 2)[-1]
    b = thermo_of(on, tmp_path / "on", 2)[-1]
    assert_same(a, b, 1e-10, energy_scale=True)


@pytest.mark.parametrize("ranks", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_restart_continues_the_run_exactly(tmp_path, plate_model, ranks):
    straight = make_case(tmp_path, plate_model, name="straight",
                         run_block=dynamics_block(plate_model, 1000))
    first = make_case(tmp_path, plate_model, name="first",
                      run_block=dynamics_block(plate_model, 600) + "write_restart half.restart\n")
    second = tmp_path / "second.in"
    second.write_text("read_restart half.restart\n"
                      "fix normals all property/atom d2_normal 3 ghost yes\n"
                      "comm_modify vel yes cutoff 0.003\n"
                      + dynamics_block(plate_model, 400, fresh=False))
    reference = thermo_of(straight, tmp_path, ranks)[-1]
    thermo_of(first, tmp_path, ranks)
    continued = thermo_of(second, tmp_path, ranks)[-1]
    # the continued run's last rows are the straight run's steps 600..1000
    for key in ("c_ekin", "c_erot", "c_epot", "v_zc"):
        np.testing.assert_allclose(continued[key], reference[key][-len(continued[key]):],
                                   rtol=1e-12, atol=1e-12 * np.abs(reference[key]).max())


def test_write_data_round_trip(tmp_path, plate_model):
    """write_data keeps the coefficients and normals; the data file's geometry becomes
    the new reference state (the per-bond history is not in data files)."""
    first = make_case(tmp_path, plate_model, name="first",
                      run_block=dynamics_block(plate_model, 300) + "write_data moved.data\n")
    thermo_of(first, tmp_path)
    text = (tmp_path / "moved.data").read_text()
    assert "Bond Coeffs # dem/shell" in text
    assert "1 69700000000 0.29999999999999999 0.00050000000000000001" in text
    again = tmp_path / "again.in"
    again.write_text("\n".join([
        "units si", "boundary s s s", "atom_style bpm/sphere", "newton on off",
        "comm_modify vel yes cutoff 0.003", "bond_style dem/shell",
        "fix normals all property/atom d2_normal 3 ghost yes",
        "read_data moved.data fix normals NULL normals",
        "fix integrate all nve/bpm/sphere",
        "compute epot all pe",
        "thermo_style custom step c_epot", "thermo_modify format float %.17g",
        "run 0"]) + "\n")
    epot = thermo_of(again, tmp_path)[-1]["c_epot"]
    moved_epot = thermo_of(first, tmp_path)[-1]["c_epot"][-1]
    assert moved_epot > 0
    assert abs(epot[0]) < 1e-12 * moved_epot
