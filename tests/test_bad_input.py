"""Every bad input to bond_style/bond_coeff dem/shell stops LAMMPS with a message that
names the value and what was expected (subprocess runs, table-driven)."""

import numpy as np
import pytest

from demshell.runner import LammpsError, run_lammps
from conftest import make_case, small_plate

RUN = "fix integrate all nve/bpm/sphere\nrun 0\n"
GOOD_COEFF = "bond_coeff      1 69700000000.0 0.3 0.0005 0.0005"


def replace(old, new):
    return lambda text: text.replace(old, new, 1)


def coeff(args):
    return replace(GOOD_COEFF, f"bond_coeff      1 {args}")


CASES = {
    "negative thickness": (coeff("69.7e9 0.3 -0.6e-3 0.5e-3"),
                           "thickness h = -0.0006 must be finite and > 0"),
    "nu at 0.5": (coeff("69.7e9 0.5 0.5e-3 0.5e-3"), "Poisson ratio nu = 0.5 must lie in (-1, 0.5)"),
    "nu below -1": (coeff("69.7e9 -1.2 0.5e-3 0.5e-3"),
                    "Poisson ratio nu = -1.2 must lie in (-1, 0.5)"),
    "zero modulus": (coeff("0 0.3 0.5e-3 0.5e-3"), "Young's modulus E = 0 must be finite and > 0"),
    "zero width": (coeff("69.7e9 0.3 0.5e-3 0"), "section width = 0 must be finite and > 0"),
    "negative damping": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 damping -0.1"),
                         "damping ratio = -0.1 must be finite and >= 0"),
    "unknown coeff keyword": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 dampin 0.1"),
                              "Unknown bond_coeff dem/shell keyword 'dampin': expected 'damping', 'plastic'"),
    "missing coefficients": (coeff("69.7e9 0.3"), "needs 'type E nu h width [damping zeta]', got 3"),
    "non-numeric coefficient": (coeff("69.7e9 0.3 thick 0.5e-3"), "Expected floating point"),
    "bond type out of range": (replace(GOOD_COEFF, "bond_coeff      7 69.7e9 0.3 0.5e-3 0.5e-3"),
                               "Numeric index 7 is out of bounds (1-2)"),
    "hardening exponent zero": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 plastic ludwik 195e6 142e6 0 fracture 0.2"),
                                "Ludwik hardening exponent n = 0 must lie in (0, 1]"),
    "hardening exponent above one": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 plastic ludwik 195e6 142e6 1.5 fracture 0.2"),
                                     "Ludwik hardening exponent n = 1.5 must lie in (0, 1]"),
    "negative hardening coefficient": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 plastic ludwik 195e6 -1 0.2 fracture 0.2"),
                                       "Ludwik hardening coefficient K = -1 must be finite and >= 0"),
    "yield beyond fracture": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 plastic perfect strain 0.01 fracture 0.005"),
                              "fracture strain 0.005 must exceed the yield strain 0.01"),
    "too few layers": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 plastic ludwik 195e6 142e6 0.2 layers 2 fracture 0.2"),
                       "layers N = 2 must lie in 3..64"),
    "absurd layers": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 plastic ludwik 195e6 142e6 0.2 layers 1000 fracture 0.2"),
                      "layers N = 1000 must lie in 3..64"),
    "ludwik without yield stress": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 plastic ludwik"),
                                    "Illegal bond_coeff dem/shell plastic ludwik sigma_y K n command: missing argument"),
    "zero section normal": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 normal 0 0 0"),
                            "normal (0 0 0) must be a non-zero vector"),
    "infinite section normal": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 normal 1 1e999 0"),
                                "Floating point number 1e999 in input script or data file is out of range"),
    "section normal not a number": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 normal 1 nan 0"),
                                    "Expected floating point parameter instead of 'nan'"),
    "section normal short": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 normal 1 0"),
                             "bond_coeff dem/shell normal nx ny nz"),
    "offset beyond half the width": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 offset -3e-4"),
                                     "offset -3e-4 must be finite and within half the section width 0.0005"),
    "offset not a number": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 offset edge"),
                            "Expected floating point parameter instead of 'edge'"),
    "offset without a value": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 offset"),
                               "bond_coeff dem/shell offset"),
    "zero yield stress": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 plastic perfect stress 0 fracture 0.2"),
                          "yield stress = 0 must be finite and > 0"),
    "yield neither stress nor strain": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 plastic perfect force 1 fracture 0.2"),
                                        "yield given as 'force', expected 'stress' or 'strain'"),
    "unknown plastic law": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 plastic johnson 1 fracture 0.2"),
                            "unknown plastic law 'johnson', expected 'perfect', 'ludwik' or 'j2'"),
    "plastic without fracture choice": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 plastic perfect stress 195e6"),
                                        "needs 'fracture EPS_F' (fracture strain) or 'fracture no'"),
    "layers without ludwik": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 layers 5"),
                              "'layers' applies to 'plastic ludwik' and 'plastic j2' only"),
    "cells not a choice": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 cells linear"),
                           "cells linear: expected 'lumped' (each half cell on its nearer link) or 'consistent'"),
    "cells without a value": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 cells"), "bond_coeff dem/shell cells"),
    "consistent cells in plastic flow": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 cells consistent plastic perfect "
                                               "stress 195e6 fracture no"),
                                         "cells consistent needs the elastic law"),
    "consistent cells that may break": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 cells consistent fracture 0.1"),
                                        "cells consistent needs 'fracture no'"),
    "consistent cells with an offset": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 cells consistent offset 1e-4"),
                                        "cells consistent and offset are alternatives"),
    "consistent cells with newton_bond on": (lambda text: coeff("69.7e9 0.3 0.5e-3 0.5e-3 cells consistent")(
                                                 text.replace("newton          on off", "newton          on on")),
                                             "cells consistent needs 'newton on off'"),
    "drilling without consistent cells": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 drilling 0.01"),
                                          "drilling 0.01 needs 'cells consistent'"),
    "zero drilling": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 cells consistent drilling 0"),
                      "drilling 0 must be > 0 and <= 1"),
    "drilling above one": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 cells consistent drilling 1.5"),
                           "drilling 1.5 must be > 0 and <= 1"),
    "drilling not a number": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 cells consistent drilling soft"),
                              "Expected floating point parameter instead of 'soft'"),
    "drilling without a value": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 cells consistent drilling"),
                                 "bond_coeff dem/shell drilling"),
    "negative fracture strain": (coeff("69.7e9 0.3 0.5e-3 0.5e-3 fracture -0.1"),
                                 "fracture strain = -0.1 must be finite and > 0"),
    "fracture with newton_bond on": (lambda text: coeff("69.7e9 0.3 0.5e-3 0.5e-3 fracture 0.1")(
                                         text.replace("newton          on off", "newton          on on")),
                                     "bonds that may break need 'newton on off'"),
    "contact without fracture": (replace("bond_style      dem/shell", "bond_style      dem/shell contact yes"),
                                 "contact yes: no bond type has a fracture strain"),
    "contact not a boolean": (replace("bond_style      dem/shell", "bond_style      dem/shell contact maybe"),
                              "Expected boolean parameter instead of 'maybe'"),
    "nanguard not a boolean": (replace("bond_style      dem/shell", "bond_style      dem/shell nanguard 2"),
                               "Expected boolean parameter instead of '2'"),
    "unknown style keyword": (replace("bond_style      dem/shell", "bond_style      dem/shell normal d2_normal"),
                              "Unknown bond_style dem/shell keyword 'normal': expected 'normals', 'contact', "
                              "'nanguard' or 'timestep_limit'"),
    "timestep_limit not a choice": (replace("bond_style      dem/shell", "bond_style      dem/shell timestep_limit maybe"),
                                    "timestep_limit maybe: expected 'error'"),
    "timestep_limit without a value": (replace("bond_style      dem/shell", "bond_style      dem/shell timestep_limit"),
                                       "bond_style dem/shell timestep_limit"),
    "missing normals": (replace("d2_normal 3 ghost yes", "d2_nrm 3 ghost yes"),
                        "requires per-atom shell normals 'd2_normal 3'"),
    "normals not on ghosts": (replace("d2_normal 3 ghost yes", "d2_normal 3"),
                              "must be communicated to ghost atoms: add 'ghost yes'"),
    "no ghost velocities": (replace("comm_modify     vel yes", "comm_modify     vel no"),
                            "requires 'comm_modify vel yes'"),
}


@pytest.fixture(scope="module")
def base_case(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("bad_input")
    return make_case(workdir, small_plate(nx=3, ny=3), run_block=RUN)


def expect_error(deck, message):
    with pytest.raises(LammpsError) as failure:
        run_lammps(deck, cwd=deck.parent)
    assert message in failure.value.error_line, failure.value.error_line
    return failure.value


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input_is_refused_with_a_clear_message(base_case, tmp_path, case):
    edit, message = CASES[case]
    text = base_case.read_text()
    assert GOOD_COEFF in text
    deck = tmp_path / "bad.in"
    deck.write_text(edit(text))
    expect_error(deck, message)


def test_normals_under_another_name_are_accepted(base_case, tmp_path):
    text = base_case.read_text().replace("d2_normal 3 ghost yes", "d2_nrm 3 ghost yes")
    text = text.replace("bond_style      dem/shell", "bond_style      dem/shell normals d2_nrm")
    deck = tmp_path / "renamed.in"
    deck.write_text(text)
    run_lammps(deck, cwd=tmp_path)


def edited_model(edit):
    model = small_plate(nx=3, ny=2)
    edit(model)
    return model


GEOMETRY_CASES = {
    "zero-length bond": (lambda m: m.positions.__setitem__(1, m.positions[0]),
                         "bond between atoms 1 and 2 has zero length"),
    "normal along the bond": (lambda m: m.normals.__setitem__(slice(None), [1.0, 0.0, 0.0]),
                              "leave no shell normal orthogonal to the bond"),
}


@pytest.mark.parametrize("case", sorted(GEOMETRY_CASES))
def test_degenerate_geometry_is_refused(tmp_path, case):
    edit, message = GEOMETRY_CASES[case]
    deck = make_case(tmp_path, edited_model(edit), run_block=RUN)
    expect_error(deck, message)


def test_missing_normal_of_one_atom_is_refused(tmp_path):
    deck = make_case(tmp_path, small_plate(nx=3, ny=2), run_block=RUN)
    data = deck.with_suffix(".data")
    text = data.read_text()
    head, normals = text.split("Normals\n")
    normals = normals.replace("\n4 0.0 0.0 1.0\n", "\n4 0.0 0.0 0.0\n")
    data.write_text(head + "Normals\n" + normals)
    expect_error(deck, "atom 4 has no shell normal")


def test_wrong_atom_style_is_refused(tmp_path):
    (tmp_path / "bond.data").write_text(
        "two atoms, atom_style bond\n\n2 atoms\n1 bonds\n1 atom types\n1 bond types\n\n"
        "-1 1 xlo xhi\n-1 1 ylo yhi\n-1 1 zlo zhi\n\nMasses\n\n1 1.0\n\n"
        "Atoms # bond\n\n1 1 1 0 0 0\n2 1 1 0.001 0 0\n\nBonds\n\n1 1 1 2\n")
    deck = tmp_path / "bond.in"
    deck.write_text("\n".join([
        "units si", "atom_style bond", "comm_modify vel yes", "read_data bond.data",
        "bond_style dem/shell", "bond_coeff 1 70e9 0.3 1e-3 1e-3", "fix integrate all nve",
        "run 0"]) + "\n")
    expect_error(deck, "requires atom_style bpm/sphere")
