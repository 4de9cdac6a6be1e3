"""Whether the Poisson coupling's forces derive from an energy: the stiffness of the
translations by central differences of the forces, and how far it is from symmetric,
|K - K^T| / 2 |K| (Frobenius). A conservative coupling has a symmetric stiffness. The
symmetric transverse strains (fix dem/shell/poisson transverse symmetric, the default)
have one on every mesh; the mean (transverse mean, the fix's rule before that keyword)
on flat grids (square and rectangular cells, free edges included: there the half-width
links' stiffness and their fewer transverse links balance) but not on the curved, graded
hemisphere, whose links' areas d0 db over their transverse weights differ from link to
link (README, Symmetric transverse strains: with a soft drilling stiffness a free, undamped
hemisphere then gains energy)."""

import dataclasses

import numpy as np
import pytest

from conftest import make_case
from demshell import verify_curved as vc
from demshell.curved import hemisphere
from demshell.generate import ALUMINIUM_A6063_T6, plate
from demshell.runner import parse_thermo, run_lammps
from demshell.section import critical_timestep

#: below this the stiffness counts as symmetric: the central differences' own error
#: (the hemisphere without the fix, R = 10 against steps of 1e-9: 3.7e-8)
SYMMETRIC = 1e-6


def stiffness_asymmetry(lmp, deck, step):
    """|K - K^T| / 2 |K| of the translations' stiffness at the reference state."""
    lmp.commands_string(deck.read_text())
    lmp.command("run 0 post no")
    order = np.argsort(lmp.numpy.extract_atom("id"))
    x = lmp.numpy.extract_atom("x")
    base = np.array(x)
    n = len(order)
    stiffness = np.zeros((3 * n, 3 * n))
    for atom in range(n):
        for k in range(3):
            forces = []
            for sign in (1.0, -1.0):
                x[:] = base
                x[order[atom], k] += sign * step
                lmp.command("run 0 post no")
                forces.append(np.array(lmp.numpy.extract_atom("f"))[order].ravel())
            stiffness[:, 3 * atom + k] = -(forces[0] - forces[1]) / (2.0 * step)
    return np.linalg.norm(stiffness - stiffness.T) / (2.0 * np.linalg.norm(stiffness))


def poisson(options=""):
    return f"fix poisson all dem/shell/poisson{options}\nfix integrate all nve/bpm/sphere\n"


@pytest.mark.parametrize("transverse", ["", " transverse mean"], ids=["symmetric", "mean"])
@pytest.mark.parametrize("dy", [1e-3, 1.5e-3], ids=["square", "rectangular"])
def test_the_coupling_is_symmetric_on_a_flat_grid(tmp_path, lammps_instance, dy, transverse):
    """9 x 7 plate with free edges (the mean: 4.6e-11 on square cells, 6.2e-11 on 1 x 1.5 mm)."""
    model = plate(nx=9, ny=7, dx=1e-3, dy=dy, thickness=0.5e-3, material=ALUMINIUM_A6063_T6)
    deck = make_case(tmp_path, model, run_block=poisson(transverse))
    asymmetry = stiffness_asymmetry(lammps_instance(), deck, 1e-9)
    print(asymmetry)
    assert asymmetry < SYMMETRIC


def hemisphere_4():
    c = vc.HEMISPHERE
    return hemisphere(n_meridian=4, radius=c["radius"], hole_deg=c["hole_deg"], thickness=c["thickness"],
                      material=vc._material(c["E"], c["nu"]))


def test_the_hemisphere_without_the_fix_is_symmetric(tmp_path, lammps_instance):
    """The control of the test below: the lattice's own springs derive from an energy."""
    deck = make_case(tmp_path, hemisphere_4(), run_block="fix integrate all nve/bpm/sphere\n")
    asymmetry = stiffness_asymmetry(lammps_instance(), deck, 1e-9)
    print(asymmetry)
    assert asymmetry < SYMMETRIC


@pytest.mark.xfail(strict=True, reason="measured 6.1e-3 (chord weights 5.9e-3): with the mean each bond "
                   "weights its transverse strains by its own stiffness over its own transverse weights, "
                   "which differ from its neighbours' on a curved, graded mesh (README, Symmetric transverse strains)")
def test_the_mean_is_not_symmetric_on_the_hemisphere(tmp_path, lammps_instance):
    deck = make_case(tmp_path, hemisphere_4(), run_block=poisson(" transverse mean"))
    asymmetry = stiffness_asymmetry(lammps_instance(), deck, 1e-9)
    print(asymmetry)
    assert asymmetry < SYMMETRIC


@pytest.mark.parametrize("options", ["", " weights chord", " weights tangent transverse symmetric"])
def test_symmetric_transverse_strains_are_symmetric_on_the_hemisphere(tmp_path, lammps_instance, options):
    """The symmetric transverse strains (the default): each atom weights its links by their
    areas over its total area, and the hemisphere's stiffness is symmetric to the
    differences' error (measured 3.9e-8, tangent and chord weights)."""
    deck = make_case(tmp_path, hemisphere_4(), run_block=poisson(options))
    asymmetry = stiffness_asymmetry(lammps_instance(), deck, 1e-9)
    print(asymmetry)
    assert asymmetry < SYMMETRIC


def free_hemisphere_energy(tmp_path, transverse, steps=30000):
    """Total energy of the free, undamped N = 16 hemisphere with consistent cells and 1 %
    of the strips' own in-plane bending (a soft drilling mode), displaced at random by
    1e-6 after its reference is taken, at 0.3 of the step estimate: (first, last)."""
    c = vc.HEMISPHERE
    model = hemisphere(n_meridian=16, radius=c["radius"], hole_deg=c["hole_deg"], thickness=c["thickness"],
                       material=vc._material(c["E"], c["nu"]))
    model = dataclasses.replace(model, cell_coupling="consistent", drilling=0.01)
    block = "\n".join([
        poisson(f" transverse {transverse}"),
        f"timestep {0.3 * critical_timestep(model)!r}",
        "run 0",
        "displace_atoms all random 1e-6 1e-6 1e-6 4321 units box",
        "compute ke all ke",
        "compute spin all erotate/sphere",
        "compute pe all pe",
        "variable energy equal c_ke+c_spin+c_pe",
        "thermo_style custom step v_energy",
        f"thermo {steps // 4}",
        f"run {steps}", ""])
    deck = make_case(tmp_path, model, run_block=block)
    energy = parse_thermo(run_lammps(deck, cwd=tmp_path).stdout)[-1]["v_energy"]
    print(transverse, list(energy))
    return energy[0], energy[-1]


def test_a_free_hemisphere_with_soft_drilling_holds_its_energy(tmp_path):
    """With the symmetric transverse strains the free hemisphere's energy stays (measured
    0.0043713 -> 0.0043600 J over 30 000 steps, 0.0043596 J after 150 000); with the mean
    the coupling's circulatory part lets the soft drilling mode flutter (measured 0.0043714
    -> 0.117 J after 30 000 steps, 4.7e6 J after 150 000)."""
    first, last = free_hemisphere_energy(tmp_path / "symmetric", "symmetric")
    assert abs(last / first - 1) < 0.01
    first, last = free_hemisphere_energy(tmp_path / "mean", "mean")
    assert last > 10 * first
