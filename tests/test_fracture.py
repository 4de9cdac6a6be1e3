"""Fracture of plastic dem/shell bonds: the same bonds break at the same steps on any
rank count, restarts continue to the same fracture, damage is visible per atom."""

import re

import numpy as np
import pytest

from demshell.runner import parse_thermo, run_lammps
from conftest import make_case, small_plate, stable_dt

LUDWIK = "plastic ludwik 195e6 142e6 0.2 layers 5 fracture 0.04"


def strip_model():
    return small_plate(nx=40, ny=8)


def run_block(model, steps, *, continuation=False):
    """Clamped left column, right column pulled at 20 m/s; a wavy initial motion so that
    the bonds do not all break at once. A continuation reads the rest from a restart."""
    fresh = [
        "group mobile subtract all clamped loaded",
        "variable vz atom 0.5*sin(PI*x/0.039)*cos(PI*y/0.007)",
        "velocity mobile set 0 0 v_vz",
    ]
    return "\n".join([
        *([] if continuation else fresh),
        f"timestep {stable_dt(model)!r}",
        "fix integrate mobile nve/bpm/sphere",
        "fix pull loaded move linear 20.0 0 0",
        "compute nb all nbond/atom",
        "fix nb0 all store/state 0 c_nb",
        "variable damage atom 1-c_nb/f_nb0",
        "compute bonds all reduce sum c_nb",
        "compute nb0sum all reduce sum f_nb0",
        "variable broken equal (c_nb0sum-c_bonds)/2",
        "compute pull loaded reduce sum fx",
        "thermo_style custom step v_broken c_pull ke pe",
        "thermo_modify format float %.17g",
        "thermo 250",
        "dump final all custom 250 damage.*.txt id c_nb v_damage x y z",
        "dump_modify final sort id format float %.17g",
        f"run {steps}",
    ]) + "\n"


def pulled_strip(workdir, *, steps):
    model = strip_model()
    deck = make_case(workdir, model, run_block=run_block(model, steps))
    text = deck.read_text()
    for width in ("0.0005", "0.001"):
        for t in (1, 2):
            text = text.replace(f"bond_coeff      {t} 69700000000.0 0.3 0.0005 {width}\n",
                                f"bond_coeff      {t} 69700000000.0 0.3 0.0005 {width} {LUDWIK}\n")
    assert text.count(LUDWIK) == 2
    deck.write_text(text)
    return deck


def continuation(workdir, restart, steps):
    """Deck continuing the pulled strip from `restart` for `steps`: what a restart file
    does not hold (the normals' fix, comm_modify) defined again."""
    deck = workdir / "second.in"
    deck.write_text(f"read_restart {restart}\n"
                    "fix normals all property/atom d2_normal 3 ghost yes\n"
                    "comm_modify vel yes cutoff 0.003\n"
                    + run_block(strip_model(), steps, continuation=True))
    return deck


def thermo(deck, ranks=1):
    return parse_thermo(run_lammps(deck, np=ranks, cwd=deck.parent).stdout)[-1]


@pytest.fixture(scope="module")
def serial_run(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("fracture_serial")
    deck = pulled_strip(workdir, steps=3000)
    return workdir, thermo(deck)


def test_bonds_break_and_damage_is_reported(serial_run):
    workdir, t = serial_run
    broken = t["v_broken"]
    assert broken[0] == 0 and broken[-1] > 0
    assert np.all(np.diff(broken) >= 0)
    damage = np.loadtxt(workdir / "damage.3000.txt", skiprows=9)
    assert damage[:, 2].max() > 0
    # damage = broken fraction of each atom's bonds: it sums to twice the broken count
    nb0 = damage[:, 1] / (1 - damage[:, 2])
    assert ((nb0 - damage[:, 1]).sum() / 2) == pytest.approx(broken[-1])


@pytest.mark.mpi
@pytest.mark.parametrize("ranks", [2, 3, 4])     # 3: an uneven decomposition
def test_same_bonds_break_at_the_same_steps_on_any_rank_count(serial_run, tmp_path, ranks,
                                                              figure):
    workdir, reference = serial_run
    t = thermo(pulled_strip(tmp_path, steps=3000), ranks)
    np.testing.assert_array_equal(t["v_broken"], reference["v_broken"])
    scale = np.abs(reference["c_pull"]).max()
    assert np.abs(t["c_pull"] - reference["c_pull"]).max() <= 1e-10 * scale
    for step in (1500, 3000):
        a = np.loadtxt(workdir / f"damage.{step}.txt", skiprows=9)
        b = np.loadtxt(tmp_path / f"damage.{step}.txt", skiprows=9)
        np.testing.assert_array_equal(a, b)
    figure(ranks, "ranks", "broken-bond set and damage identical to the serial run")


def test_restart_after_yield_reaches_the_same_fracture(serial_run, tmp_path):
    workdir, reference = serial_run
    first = pulled_strip(tmp_path, steps=750)
    first.write_text(first.read_text() + "write_restart yielded.restart\n")
    t1 = thermo(first)
    assert t1["v_broken"][-1] == 0                 # not yet broken ...
    yield_force = 195e6 * 7e-3 * 0.5e-3            # ... but past the section's yield force
    assert abs(t1["c_pull"][-1]) > yield_force
    second = continuation(tmp_path, "yielded.restart", 2250)
    t2 = thermo(second)
    assert t2["v_broken"][-1] == reference["v_broken"][-1] > 0
    rows = len(t2["c_pull"])
    np.testing.assert_array_equal(t2["v_broken"], reference["v_broken"][-rows:])
    # the trajectory continues bit for bit; the summed pull force only to the round-off
    # of summing atoms in another order
    final = np.loadtxt(tmp_path / "damage.3000.txt", skiprows=9)
    straight = np.loadtxt(workdir / "damage.3000.txt", skiprows=9)
    np.testing.assert_array_equal(final, straight)
    np.testing.assert_allclose(t2["c_pull"], reference["c_pull"][-rows:], rtol=0,
                               atol=1e-10 * np.abs(reference["c_pull"]).max())


def test_restart_file_written_during_the_run_continues_exactly(serial_run, tmp_path):
    """A restart file written by the 'restart' command in the middle of a run, while
    bonds break, carries the per-bond state of that step."""
    workdir, reference = serial_run
    first = pulled_strip(tmp_path, steps=3000)
    first.write_text(first.read_text().replace("run 3000", "restart 1750 mid.*.restart\nrun 3000"))
    thermo(first)
    broken_before = reference["v_broken"][list(reference["Step"]).index(1750)]
    assert broken_before > 0                           # written in mid-fracture
    second = continuation(tmp_path, "mid.1750.restart", 1250)
    t2 = thermo(second)
    rows = len(t2["v_broken"])
    # the continuation counts breaks from its own start
    np.testing.assert_array_equal(t2["v_broken"], reference["v_broken"][-rows:] - broken_before)
    final = np.loadtxt(tmp_path / "damage.3000.txt", skiprows=9)
    straight = np.loadtxt(workdir / "damage.3000.txt", skiprows=9)
    same = [0, 1, 3, 4, 5]                             # id, bonds left, x y z (not damage)
    np.testing.assert_array_equal(final[:, same], straight[:, same])


@pytest.mark.parametrize("contact", ["yes", "no"])
def test_contact_after_break_is_optional(tmp_path, lammps_instance, contact):
    """bond_style dem/shell contact yes: a broken pair leaves the special lists (LAMMPS'
    BPM fix update/special/bonds), so the pair style pushes the two particles apart when
    they overlap again; with contact no they pass through each other."""
    from demshell.generate import ALUMINIUM_A6063_T6, ShellModel

    model = ShellModel(positions=np.array([[0.0, 0.0, 0.0], [1e-3, 0.0, 0.0]]),
                       normals=np.array([[0.0, 0.0, 1.0]] * 2), areas=np.full(2, 1e-6),
                       bonds=np.array([[0, 1]]), bond_widths=np.array([1e-3]), thickness=5e-4,
                       material=ALUMINIUM_A6063_T6, diameter=1e-3)
    deck = make_case(tmp_path, model)
    text = deck.read_text().replace("bond_style      dem/shell",
                                    f"bond_style      dem/shell contact {contact}")
    text = text.replace("0.0005 0.001\n", "0.0005 0.001 fracture 0.1\n")
    text = text.replace("neigh_modify    every 1 delay 0 check yes",
                        "neigh_modify    every 1 delay 0 check no")
    text = text.replace("neighbor        0.0005 bin", "neighbor        0.0005 nsq")
    deck.write_text(text + "special_bonds lj 0 1 1 coul 1 1 1\npair_style dem/shell/contact\n"
                           "pair_coeff * * 1e5 1e-3 0\n")
    lmp = lammps_instance()
    lmp.file(str(deck))
    lmp.command("run 0 post no")
    tag = lmp.numpy.extract_atom("id")
    j = int(np.nonzero(tag == 2)[0][0])
    lmp.numpy.extract_atom("x")[j][0] = 1.2e-3           # 20 % > fracture strain
    lmp.command("run 2 post no")
    assert lmp.get_thermo("ebond") == 0.0
    lmp.numpy.extract_atom("x")[j][0] = 0.8e-3           # overlapping again
    lmp.command("run 2 post no")
    f = np.array(lmp.numpy.extract_atom("f"))[np.argsort(lmp.numpy.extract_atom("id"))]
    if contact == "yes":
        assert f[1][0] > 0 and f[0][0] < 0                 # pushed apart
    else:
        assert np.all(f == 0.0)


def test_write_data_drops_broken_bonds_and_warns_about_the_plastic_state(tmp_path):
    deck = pulled_strip(tmp_path, steps=1500)                # past the first breaks
    deck.write_text(deck.read_text() + "write_data strip.data\n")
    out = run_lammps(deck, cwd=tmp_path).stdout
    assert "write_data keeps the dem/shell bond coefficients but not the per-bond" in out
    assert "bonds broken in the last step are written as intact" in out
    broken = parse_thermo(out)[-1]["v_broken"][-1]
    written = int(re.search(r"^(\d+) bonds$", (tmp_path / "strip.data").read_text(), re.M).group(1))
    intact = 39 * 8 + 40 * 7
    assert broken > 0 and intact - broken <= written < intact


def test_clamped_plate_struck_at_1000_m_per_s_tears_free_cleanly(tmp_path, figure):
    """A heavy wall at 1000 m/s tears a clamped plate from its frame: no NaN, no lost atom,
    no crash; the wall goes on nearly unslowed and the fragments fly ahead of it."""
    model = small_plate(nx=21, ny=21)
    index = np.arange(21 * 21).reshape(21, 21)
    model.groups["frame"] = np.setdiff1d(index.ravel(), index[1:-1, 1:-1].ravel())
    run = "\n".join([
        "group mobile subtract all frame",
        f"timestep {stable_dt(model)!r}",
        "fix integrate mobile nve/bpm/sphere",
        "fix poisson all dem/shell/poisson",
        "fix wall mobile dem/shell/wall 0 0 0.00025 0 0 -1 mass 1.0 velocity 1000 radius 0.00025",
        "compute nb all nbond/atom", "compute bonds all reduce sum c_nb",
        "variable vz equal vcm(mobile,z)",
        "thermo_style custom step f_wall[2] c_bonds atoms v_vz",
        "thermo_modify format float %.10g lost error",
        "thermo 500", "run 6000"]) + "\n"
    deck = make_case(tmp_path, model, run_block=run)
    deck.write_text(deck.read_text().replace(
        "0.0005 0.0005\n", f"0.0005 0.0005 {LUDWIK}\n").replace(
        "0.0005 0.001\n", f"0.0005 0.001 {LUDWIK}\n"))
    t = parse_thermo(run_lammps(deck, cwd=tmp_path).stdout)[-1]
    assert np.all(t["Atoms"] == 21 * 21)
    broken = (t["c_bonds"][0] - t["c_bonds"][-1]) / 2
    assert broken >= 4 * 19                        # at least every link to the frame
    assert t["f_wall[2]"][-1] > 990.0              # the wall goes on
    assert t["v_vz"][-1] < -1000.0                 # the torn-out plate flies ahead of it
    for key in ("f_wall[2]", "c_bonds", "v_vz"):
        assert np.all(np.isfinite(t[key]))
    figure(broken, "bonds", "broken when a 1 kg wall at 1000 m/s tears a clamped plate free")


@pytest.mark.stress
def test_tube_struck_at_300_m_per_s_crushes_without_nan(tmp_path, figure):
    """The paper's tube hit at five times its speed, with fracture: folds pass through
    each other (no self-contact) and links are crushed past half their length, where the
    fibres hold their crushed state (CRUSH_STRAIN) instead of reaching ln(0)."""
    from demshell.scenes import CylinderImpact, write_cylinder_case

    # a fixed step: the run lasts the duration (with a step that follows the estimate the deck
    # leaves room for three times its steps, the wall's stop ending it)
    case = CylinderImpact(n_around=39, n_along=68, wall_speed=300.0, fracture=0.2, duration=1.5e-4,
                          timestep_fraction=None)
    files = write_cylinder_case(case, tmp_path)
    deck = files.deck.read_text().replace(
        "compute         epot all pe",
        "compute         epot all pe\ncompute         nb all nbond/atom\n"
        "compute         bonds all reduce sum c_nb")
    deck = deck.replace("f_DEMSHELL_HISTORY_SYNC\n", "f_DEMSHELL_HISTORY_SYNC c_bonds atoms\n", 1)
    assert "c_bonds atoms" in deck
    files.deck.write_text(deck.replace("thermo_modify   format float %.10g norm no",
                                       "thermo_modify   format float %.10g norm no lost error"))
    t = parse_thermo(run_lammps(files.deck, np=2, cwd=tmp_path).stdout)[-1]
    assert t["Step"][-1] == files.steps                 # ran to the end
    assert np.all(t["Atoms"] == case.elements)
    for key in ("f_wall[1]", "f_wall[3]", "f_DEMSHELL_HISTORY_SYNC[2]"):
        assert np.all(np.isfinite(t[key]))
    # the wall's position along its normal (pointing down, into the tube) grows as it moves
    crush = t["f_wall[1]"][-1] - t["f_wall[1]"][0]
    assert 0.03 < crush < 300.0 * case.duration         # deep into the tube, slowed by it
    broken = (t["c_bonds"][0] - t["c_bonds"][-1]) / 2
    figure(crush * 1e3, "mm", f"crushed at 300 m/s without NaN ({broken:.0f} bonds broken)")


def test_fracture_energy_closes_the_energy_balance_of_a_breaking_tube(tmp_path, figure):
    """f_DEMSHELL_HISTORY_SYNC counts what broken bonds take away (their work, their other
    springs' energy), which compute bond/local and the potential energy no longer see."""
    from demshell.impact import _thermo_table
    from demshell.scenes import CylinderImpact, write_cylinder_case

    # at the fixed step (half the Gershgorin bound: fracture energy 0.73 J of a 1.28 J gap);
    # at 0.85 of LAMMPS' estimate fewer links break (0.58 J of 1.18 J), the rest of the gap
    # is the same 0.55-0.60 J (0.2 % of the kinetic energy)
    case = CylinderImpact(n_around=16, n_along=16, length=50e-3, fracture=0.03,
                          wall_speed=100.0, duration=1.5e-4, timestep_fraction=None)
    files = write_cylinder_case(case, tmp_path)
    t = _thermo_table(run_lammps(files.deck, cwd=tmp_path).stdout)
    parts = ("wall_kinetic", "kinetic", "rotational", "elastic", "plastic_work",
             "contact_energy", "contact_loss")
    without = case.kinetic_energy - sum(t[k][-1] for k in parts)
    residual = without - t["fracture_energy"][-1]
    assert t["fracture_energy"][-1] > 0.0
    assert abs(residual) < 0.5 * abs(without)        # the fracture energy is most of the gap
    assert abs(residual) < 0.005 * case.kinetic_energy
    figure(residual / case.kinetic_energy, "of initial KE",
           "energy residual of a breaking tube with the fracture energy counted")
