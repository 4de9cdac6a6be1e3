"""pair_style dem/shell/contact: the folds' contact. Checked against the closed form
and against LAMMPS' pair_style bpm/spring (the same force, energy and virial), and for
what it is for: forces that do not depend on the decomposition, bit for bit, where every
particle has several contacts; bad input."""

from __future__ import annotations

import numpy as np
import pytest

from demshell.runner import LammpsError, run_lammps

K, CUT = 1.0e4, 5e-4

HEADER = """units si
atom_style bpm/sphere
atom_modify map array sort 0 0.0
boundary s s s
comm_modify vel yes
region box block -0.01 0.01 -0.01 0.01 -0.01 0.01
create_box 1 box
"""


def cloud(n: int = 6, spacing: float = 0.8 * CUT, seed: int = 3) -> list[str]:
    """An n x n x n jittered lattice, closer than the contact distance: every particle
    touches up to 18 others (with the diagonals), and random velocities."""
    rng = np.random.default_rng(seed)
    lines = []
    for i, j, k in np.ndindex(n, n, n):
        p = (np.array([i, j, k]) - 0.5 * (n - 1)) * spacing + rng.uniform(-0.1, 0.1, 3) * spacing
        lines.append(f"create_atoms 1 single {float(p[0])!r} {float(p[1])!r} {float(p[2])!r}")
    lines += ["set type 1 diameter 0.0005 density 2700",
              # up to 0.5 m/s, from the positions (velocity create's scaling to the
              # temperature is a sum over the ranks, rounded by the decomposition)
              "variable vx atom 0.5*sin(7e3*y)", "variable vy atom 0.5*cos(5e3*z)",
              "variable vz atom 0.5*sin(3e3*x)", "velocity all set v_vx v_vy v_vz"]
    return lines


def pair_lines(style: str, damping: float = 0.0) -> list[str]:
    return [f"pair_style {style}", f"pair_coeff * * {K!r} {CUT!r} {damping!r}",
            "neighbor 2e-4 bin", "neigh_modify every 1 delay 0 check yes"]


def test_two_particles_match_the_closed_form(lammps_instance):
    """F = k (r_c - r) along the line of centres, E = k (r_c - r)^2 / 2, the virial
    pressure of the pair."""
    lmp = lammps_instance()
    gap = 4e-4
    for line in [*HEADER.splitlines(), "create_atoms 1 single 0 0 0",
                 f"create_atoms 1 single {gap!r} 0 0", "set type 1 diameter 0.0005 density 2700",
                 *pair_lines("dem/shell/contact"), "compute pe all pe", "run 0 post no"]:
        lmp.command(line)
    f = lmp.numpy.extract_atom("f")
    overlap = CUT - gap
    assert f[0][0] == pytest.approx(-K * overlap, rel=1e-14)
    assert f[1][0] == pytest.approx(K * overlap, rel=1e-14)
    assert np.abs(f[:, 1:]).max() == 0.0
    assert lmp.get_thermo("pe") == pytest.approx(0.5 * K * overlap**2, rel=1e-14)
    # the scalar virial of one pair, r F / 3, over the box volume
    volume = lmp.get_thermo("vol")
    assert lmp.get_thermo("press") == pytest.approx(gap * K * overlap / (3 * volume), rel=1e-12)


@pytest.mark.parametrize("damping", [0.0, 0.05])
def test_cloud_matches_bpm_spring(lammps_instance, damping):
    """Forces (to the rounding of another summation order), energy and pressure as
    bpm/spring's on a compressed cloud of 216 particles, with and without the dashpot."""
    results = {}
    for style in ("dem/shell/contact", "bpm/spring"):
        lmp = lammps_instance()
        for line in [*HEADER.splitlines(), *cloud(), *pair_lines(style, damping), "run 0 post no"]:
            lmp.command(line)
        tag = lmp.numpy.extract_atom("id")
        order = np.argsort(tag)
        results[style] = (np.array(lmp.numpy.extract_atom("f"))[order], lmp.get_thermo("pe"),
                          lmp.get_thermo("press"))
    ours, theirs = results["dem/shell/contact"], results["bpm/spring"]
    scale = np.abs(theirs[0]).max()
    assert scale > 0.5 * K * 0.2 * CUT          # in contact, several at a time
    assert np.abs(ours[0] - theirs[0]).max() <= 1e-13 * scale
    assert ours[1] == pytest.approx(theirs[1], rel=1e-13)
    assert ours[2] == pytest.approx(theirs[2], rel=1e-13)


def test_forces_are_the_energy_gradient(lammps_instance):
    """fix numdiff's central differences of the energy give the pair's forces."""
    lmp = lammps_instance()
    for line in [*HEADER.splitlines(), *cloud(n=4), *pair_lines("dem/shell/contact"),
                 "fix fd all numdiff 1 1e-9", "run 0 post no"]:
        lmp.command(line)
    f = np.array(lmp.numpy.extract_atom("f"))
    fd = np.array(lmp.numpy.extract_fix("fd", 1, 2))
    assert np.abs(f).max() > 0.1
    assert np.abs(f - fd).max() <= 1e-6 * np.abs(f).max()


def _cloud_run(tmp_path, style: str, ranks: int, grid: str, name: str) -> str:
    deck = tmp_path / f"{name}.in"
    deck.write_text("\n".join([
        *HEADER.replace("region", f"processors {grid}\nregion").splitlines(), *cloud(n=8),
        *pair_lines(style),
        # local order shuffled as the run goes
        "atom_modify sort 7 3e-4", "fix move all nve", "timestep 2e-8",
        f"dump d all custom 400 {name}.dump id x y z vx vy vz",
        "dump_modify d sort id format float %.17g", "run 400"]) + "\n")
    run_lammps(deck, np=ranks, cwd=tmp_path)
    text = (tmp_path / f"{name}.dump").read_text()
    return text[text.rindex("ITEM: ATOMS"):]


def test_forces_do_not_depend_on_the_decomposition(tmp_path):
    """512 particles in a compressed cloud, 400 steps: on 1 rank and on 2 ranks cut along
    x or along y, the final positions and velocities are the same bit for bit; with
    bpm/spring's half list and reverse communication they are not (so the cloud does
    reach sums of three and more contacts)."""
    ours = {grid: _cloud_run(tmp_path, "dem/shell/contact", ranks, grid, f"ours{ranks}{grid[0]}")
            for ranks, grid in ((1, "1 1 1"), (2, "2 1 1"), (2, "1 2 1"))}
    assert ours["1 1 1"] == ours["2 1 1"] == ours["1 2 1"]
    theirs = {grid: _cloud_run(tmp_path, "bpm/spring", ranks, grid, f"bpm{ranks}{grid[0]}")
              for ranks, grid in ((1, "1 1 1"), (2, "2 1 1"))}
    assert theirs["1 1 1"] != theirs["2 1 1"]


def test_restart_keeps_the_coefficients(tmp_path, lammps_instance):
    """A restart file read back gives the same energy and forces (dashpot included)."""
    lmp = lammps_instance()
    for line in [*HEADER.splitlines(), *cloud(n=4), *pair_lines("dem/shell/contact", 0.05),
                 "run 0 post no"]:
        lmp.command(line)
    pe = lmp.get_thermo("pe")
    lmp.command(f"write_restart {tmp_path / 'c.restart'}")
    again = lammps_instance()
    for line in [f"read_restart {tmp_path / 'c.restart'}", "comm_modify vel yes",
                 "neighbor 2e-4 bin", "run 0 post no"]:
        again.command(line)
    assert again.get_thermo("pe") == pe
    assert np.array_equal(np.array(again.numpy.extract_atom("f"))[np.argsort(again.numpy.extract_atom("id"))],
                          np.array(lmp.numpy.extract_atom("f"))[np.argsort(lmp.numpy.extract_atom("id"))])


@pytest.mark.parametrize("commands, message", [
    (["pair_style dem/shell/contact 1.0"], "takes no settings"),
    (["pair_style dem/shell/contact", "pair_coeff * * 1e4 5e-4"], "got 4 values"),
    (["pair_style dem/shell/contact", "pair_coeff * * 0 5e-4 0"], r"stiffness = 0 must be > 0"),
    (["pair_style dem/shell/contact", "pair_coeff * * 1e4 -1 0"], r"cutoff = -1 must be > 0"),
    (["pair_style dem/shell/contact", "pair_coeff * * 1e4 5e-4 -0.1"],
     r"damping = -0.1 must be >= 0"),
    (["pair_style dem/shell/contact", "pair_coeff * * 1e4 5e-4 0.1", "comm_modify vel no",
      "run 0"], "comm_modify vel yes"),
])
def test_bad_input_is_named(tmp_path, commands, message):
    deck = tmp_path / "bad.in"
    deck.write_text("\n".join([*HEADER.splitlines(), *cloud(n=2), *commands]) + "\n")
    with pytest.raises(LammpsError, match=message):
        run_lammps(deck, cwd=tmp_path)


def test_missing_type_pair_is_named(tmp_path):
    deck = tmp_path / "bad.in"
    deck.write_text(HEADER.replace("create_box 1 box", "create_box 2 box") + "\n".join([
        *cloud(n=2), "pair_style dem/shell/contact", "pair_coeff 1 1 1e4 5e-4 0",
        "pair_coeff 2 2 1e4 5e-4 0", "run 0"]) + "\n")
    with pytest.raises(LammpsError, match="no pair_coeff for types 1 2"):
        run_lammps(deck, cwd=tmp_path)
