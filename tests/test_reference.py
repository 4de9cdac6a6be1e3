"""Frozen references of bond_style dem/shell (in the spirit of LAMMPS' unittest/force-styles).

For each case of tests/reference/cases.py (elastic, perfectly plastic and Ludwik bonds,
each with and without fix dem/shell/poisson, and a mixed lattice with three laws,
fracture and damping) the energies, the virial and the per-atom forces and torques at
three checkpoints (after a `run 0` that yields, after a `run 0` of unloading from the
plastic state, after 16 steps of dynamics) must match tests/reference/<case>.json:

* serially, newton_bond off (the reference's own set-up),
* on 2 ranks,
* with newton_bond on (2 ranks; not the mixed case, whose bonds may break),
* continued from a restart file written mid-run (and, for two cases, continued on 2
  ranks),
* from the data file of write_data of the initial system (bond coefficients included).

Tolerances (epsilon per quantity and checkpoint, relative to the largest magnitude of
the quantity) are recorded in each JSON; tests/reference/README.md says how they were
chosen. After an intended change of the results:
    .venv/bin/python tests/reference/regenerate.py
and review the diff of the JSON files.
"""

import hashlib
import shutil

import pytest

from reference import cases

NAMES = list(cases.CASES)
REGENERATE = "(if the change is intended: .venv/bin/python tests/reference/regenerate.py)"


def assert_matches(result: dict, case: cases.Case, what: str) -> None:
    bad = cases.failures(result, cases.load_reference(case))
    assert not bad, f"{case.name}, {what}: " + "; ".join(bad) + f" {REGENERATE}"


@pytest.fixture(scope="module")
def first_parts(tmp_path_factory):
    """Per case, the folder of the run that writes initial.data (write_data before any
    run) and mid.restart, run once for the restart and the write_data tests; the
    result of its own checkpoints (load, unload) is kept too."""
    runs = {}

    def get(name: str):
        if name not in runs:
            folder = tmp_path_factory.mktemp(f"{name}-first")
            runs[name] = folder, cases.run(cases.CASES[name], folder, mode="first")
        return runs[name]

    return get


@pytest.mark.parametrize("name", NAMES)
def test_serial_matches_reference(name, tmp_path):
    case = cases.CASES[name]
    reference = cases.load_reference(case)
    result = cases.run(case, tmp_path)
    bad = cases.failures(result, reference)
    notes = []
    digest = hashlib.sha256((tmp_path / "lattice.data").read_bytes()).hexdigest()
    if digest != reference["lattice"]["data_sha256"]:
        notes.append("the lattice's data file differs from the reference's (has "
                     "demshell.generate changed?)")
    if result["deck_sha256"] != reference["deck_sha256"]:
        notes.append("the deck differs from the reference's (has tests/reference/cases.py "
                     "changed?)")
    assert not bad and not notes, f"{name}: " + "; ".join(bad + notes) + f" {REGENERATE}"


@pytest.mark.mpi
@pytest.mark.parametrize("name", NAMES)
def test_two_ranks_match_reference(name, tmp_path):
    """newton_bond off: the forces are the same bit for bit on any number of ranks; the
    energies and the virial are summed over the ranks in another order."""
    case = cases.CASES[name]
    assert_matches(cases.run(case, tmp_path, ranks=2), case, "2 ranks")


@pytest.mark.mpi
@pytest.mark.parametrize("name", [n for n in NAMES if not cases.CASES[n].newton_bond_off_only])
def test_newton_bond_on_matches_reference(name, tmp_path):
    """newton_bond on, 2 ranks: ghost atoms' forces come back by reverse communication."""
    case = cases.CASES[name]
    assert_matches(cases.run(case, tmp_path, ranks=2, newton="on on"), case, "newton on on")


@pytest.mark.parametrize("name", NAMES)
def test_restart_continues_the_reference(name, first_parts):
    """write_restart after 8 of the 16 steps, read_restart in a new process, 8 more steps:
    the dynamics checkpoint of the uninterrupted run (for the damped case, whose
    dashpots are evaluated with full-step velocities at a run's setup, the reference's
    dynamics is split at the same step)."""
    case = cases.CASES[name]
    folder, first = first_parts(name)
    assert_matches(first, case, "run that writes the restart (write_data before it)")
    assert_matches(cases.run(case, folder, mode="continue"), case, "restart continuation")


@pytest.mark.mpi
@pytest.mark.parametrize("name", ["ludwik_poisson", "mixed"])
def test_restart_continues_on_two_ranks(name, first_parts, tmp_path):
    """The restart file of the serial run, continued on 2 ranks: the per-bond history
    (reference frames, plastic states, broken bonds) goes with the atoms."""
    case = cases.CASES[name]
    folder, _ = first_parts(name)
    shutil.copy(folder / "mid.restart", tmp_path / "mid.restart")
    assert_matches(cases.run(case, tmp_path, mode="continue", ranks=2), case,
                   "restart continuation on 2 ranks")


@pytest.mark.parametrize("name", NAMES)
def test_write_data_of_the_initial_system_matches_reference(name, first_parts, tmp_path):
    """write_data before any run keeps the geometry, masses, normals and every bond
    coefficient; a data file has no per-bond history, so it is written before the
    bonds have any, and the protocol starts from it."""
    case = cases.CASES[name]
    folder, _ = first_parts(name)
    text = (folder / "initial.data").read_text()
    assert "Bond Coeffs # dem/shell" in text
    result = cases.run(case, tmp_path, mode="roundtrip", data=folder / "initial.data")
    assert_matches(result, case, "write_data round trip")
