"""Output and load balancing do not change a run: the tube crush's state after a few
hundred steps is the same bit for bit whatever the thermo and dump rates, and with
time-weighted recursive-bisection balancing (subprocess runs)."""

import re

import pytest

from demshell.runner import run_lammps
from demshell.scenes import RANK_BALANCE, CylinderImpact, write_cylinder_case

STEPS = 1500
FINAL = ("write_dump all custom final.dump id x y z vx vy vz fx fy fz omegax omegay omegaz "
         "tqx tqy tqz modify sort id format float %.17g\n")


@pytest.fixture(scope="module")
def tube_deck(tmp_path_factory):
    """The default tube's deck (Ludwik 9 points, Poisson coupling, the wall in contact from
    the first step) on LAMMPS' grid, cut to STEPS steps, without its dumps."""
    files = write_cylinder_case(CylinderImpact(rank_balance=False), tmp_path_factory.mktemp("tube"))
    deck = re.sub(r"^(dump|dump_modify|write_dump)\s.*\n", "", files.deck.read_text(), flags=re.M)
    deck = re.sub(r"^run\s+\d+", f"run             {STEPS}", deck, flags=re.M)
    return files.data, deck


def final_state(tube_deck, folder, *, ranks=1, before_run=""):
    """Positions, velocities, forces, angular velocities and torques at the end, as text at
    full precision, of the tube deck with `before_run` inserted before its run."""
    data, deck = tube_deck
    folder.mkdir(parents=True, exist_ok=True)
    (folder / data.name).write_bytes(data.read_bytes())
    text = deck.replace("\nrun ", f"\n{before_run}\nrun ", 1) + FINAL
    (folder / "case.in").write_text(text)
    run_lammps(folder / "case.in", np=ranks, cwd=folder)
    return (folder / "final.dump").read_text().split("ITEM: ATOMS", 1)[1]


def test_output_rate_does_not_change_the_run(tmp_path, tube_deck):
    """Energy and virial are computed on output steps only; the forces and torques must
    not depend on it. Thermo every step (energy every step) and a dump every step against
    the deck's rates: identical. (Compiled with contracted multiply-adds, the kernel's
    instantiations with and without the energy rounded the torques differently.)"""
    reference = final_state(tube_deck, tmp_path / "deck")
    every_step = final_state(tube_deck, tmp_path / "every",
                             before_run="thermo 1\ndump each all custom 1 each.*.dump id x fx")
    assert every_step == reference


@pytest.mark.mpi
def test_time_weighted_bisection_balancing_does_not_change_the_run(tmp_path, tube_deck):
    """fix balance with recursive bisection, weighted by the measured time, every 50 steps
    (the cut follows the timer, so the partition differs from run to run): the same state
    as LAMMPS' fixed grid, bit for bit, on 2 ranks."""
    reference = final_state(tube_deck, tmp_path / "grid", ranks=2)
    balanced = final_state(tube_deck, tmp_path / "rcb", ranks=2,
                           before_run="comm_style tiled\n"
                                      "fix rebalance all balance 50 1.0 rcb weight time 1.0")
    assert balanced == reference


def test_impact_decks_balance_their_ranks_unless_asked_not_to(tmp_path):
    balanced = write_cylinder_case(CylinderImpact(n_around=8, n_along=6), tmp_path / "on").deck.read_text()
    grid = write_cylinder_case(CylinderImpact(n_around=8, n_along=6, rank_balance=False),
                               tmp_path / "off").deck.read_text()
    for line in RANK_BALANCE:
        assert line in balanced and line not in grid
    with pytest.raises(ValueError, match="rank_balance = 'no'"):
        CylinderImpact(rank_balance="no")
