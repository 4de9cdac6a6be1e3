"""Stable time step: the estimate printed at setup with the Gershgorin bound beside it,
the check that stops a run above it, its agreement with the largest eigenvalue of the
finite-difference stiffness, time-step sweeps that find the measured limit within 10 %
above it (plate with and without Poisson coupling, the tube against a wall, the
aircraft against its wall), fix dem/shell/timestep (its step, its re-estimates, the same
on 1 and 2 ranks, its bad input); the NaN guard and long runs."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from demshell.runner import LammpsError, parse_thermo, run_lammps, timestep_estimate
from demshell.scenes import AircraftCrash, CylinderImpact, write_aircraft_case, write_cylinder_case
from demshell.section import critical_timestep
from conftest import (axis_angle_quat, energy_block, make_case, quat_mul, small_plate,
                      wavy_velocity_block)

#: undamped steps of a sweep run; stable: the energy stays finite and below 10 times
#: its initial value (Verlet's energy fluctuates more as the step nears the limit, but
#: stays bounded; above the limit the highest mode grows by orders of magnitude). At
#: the limit itself, 2 / omega_max, the highest mode is marginal: the sweeps check 1 %
#: below the estimate (SAFE) and 10 % above it
SWEEP_STEPS = 3000
BOUND = 10.0
SAFE, ABOVE = 0.99, 1.1


def warn_above(text: str) -> str:
    """The deck with bond_style dem/shell timestep_limit warn (sweeps run above the estimate)."""
    return text.replace("bond_style      dem/shell", "bond_style      dem/shell timestep_limit warn", 1)


def stable(deck: Path, energy) -> bool:
    """Whether the run's energy (`energy` of its last thermo table) stays bounded."""
    try:
        rows = parse_thermo(run_lammps(deck, cwd=deck.parent).stdout)[-1]
    except LammpsError:
        return False                      # atoms flew apart (lost, NaN, overturned bond)
    e = energy(rows)
    return bool(np.all(np.isfinite(e)) and e.max() < BOUND * e[0])


def measured_limit(deck_at, energy, *, lo=SAFE, hi=ABOVE, resolution=0.0025):
    """Bracket of the stability limit, as a factor on the estimate, by bisection between
    `lo` (must be stable) and `hi` (must be unstable)."""
    assert stable(deck_at(lo), energy), f"unstable at {lo} x the estimate"
    assert not stable(deck_at(hi), energy), f"still stable at {hi} x the estimate"
    while hi - lo > resolution:
        mid = 0.5 * (lo + hi)
        if stable(deck_at(mid), energy):
            lo = mid
        else:
            hi = mid
    return lo, hi


# ---------------------------------------------------------------- the sweep cases

def plate_deck(workdir: Path, factor: float, *, poisson: bool, model=None) -> Path:
    """An undamped plate with small waves, at `factor` x the estimate (fix dem/shell/timestep)."""
    model = model or small_plate(nx=10, ny=7)
    run = "\n".join([
        wavy_velocity_block(model, amplitude=0.01),
        f"fix timestep all dem/shell/timestep {factor!r}",
        "fix integrate all nve/bpm/sphere",
        "fix poisson all dem/shell/poisson" if poisson else "",
        energy_block(),
        "thermo_style custom step v_energy", "thermo_modify format float %.10g",
        "thermo 500", f"run {SWEEP_STEPS}"]) + "\n"
    deck = make_case(workdir / f"{factor:.4f}", model, run_block=run)
    deck.write_text(warn_above(deck.read_text()))
    return deck


def plate_energy(rows):
    return rows["v_energy"]


#: the paper's tube (100 x 17 x 0.6 mm, Ludwik, Poisson coupling, clamped bottom ring),
#: coarse; its 55 g wall held fixed, pressed into the top ring by 1e-3 of the contact radius
TUBE = CylinderImpact(n_around=13, n_along=23, timestep_fraction=None)   # the sweeps add their own fix


def _without_output(text: str) -> str:
    for pattern in (r"^dump .*$", r"^dump_modify .*$", r"^write_dump .*$", r"^fix\s+stop .*$",
                    r"^fix\s+end .*$", r"^fix\s+balance .*$", r"^balance .*$"):
        text = re.sub(pattern, "", text, flags=re.M)
    return text


def tube_deck(workdir: Path, factor: float, *, every: int = 0) -> Path:
    """The tube vibrating slightly against its wall (in contact), undamped."""
    folder = workdir / f"{factor:.4f}"
    files = write_cylinder_case(TUBE, folder)
    text = _without_output(files.deck.read_text())
    half = 0.5 * TUBE.thickness
    wall_z = TUBE.length + half - 1e-3 * half
    text = re.sub(r"^fix\s+wall .*$", f"fix             wall all dem/shell/wall 0 0 {wall_z!r} 0 0 -1 "
                  f"radius {half!r} damping 0", text, flags=re.M)
    length = TUBE.length
    motion = "\n".join([
        f"variable        vx atom 0.003*sin(2*PI*z/{length!r})",
        f"variable        vy atom 0.002*cos(3*PI*z/{length!r})",
        f"variable        vz atom 0.01*sin(PI*z/{length!r})*cos(atan2(y,x))",
        "velocity        mobile set v_vx v_vy v_vz",
        f"fix             timestep mobile dem/shell/timestep {factor!r} every {every}",
        "variable        energy equal c_ekin+c_erot+c_epot+f_wall[6]",
        "thermo_style    custom step v_energy f_timestep",
        "thermo_modify   format float %.10g",
        "thermo          100",
    ])
    text = re.sub(r"^thermo_style .*$", "", text, flags=re.M)
    text = re.sub(r"^thermo_modify .*$", "", text, flags=re.M)
    text = re.sub(r"^thermo\s+\d+\s*$", "", text, flags=re.M)
    text = re.sub(r"^run\s+\d+\s*$", motion + f"\nrun             {SWEEP_STEPS}", text, flags=re.M)
    files.deck.write_text(warn_above(text))
    return files.deck


#: the aircraft at its coarsest, its fixed wall pressed into the nose tip
AIRCRAFT = AircraftCrash(spacing=2.0)


def aircraft_deck(workdir: Path, factor: float) -> Path:
    """The aircraft vibrating slightly against its wall (in contact), undamped (no bond
    damping; the wall's dashpot off); elastic-plastic bonds stay elastic."""
    folder = workdir / f"{factor:.4f}"
    files = write_aircraft_case(AIRCRAFT, folder)
    text = _without_output(files.deck.read_text())
    radius = 0.5 * files.model.shell.diameter
    text = re.sub(r"(fix\s+wall all dem/shell/wall )(\S+)", lambda m: m.group(1) + repr(files.wall_x - 1e-3 * radius),
                  text, flags=re.M)
    text = re.sub(r"damping \S+$", "damping 0.0", text, flags=re.M)
    motion = "\n".join([
        "variable        vx atom 0.003*sin(2*PI*x/64.0)",
        "variable        vy atom 0.002*cos(3*PI*x/64.0)",
        "variable        vz atom 0.01*sin(PI*x/64.0)*cos(PI*y/60.0)",
        "velocity        all set v_vx v_vy v_vz",
        f"fix             timestep all dem/shell/timestep {factor!r}",
        "variable        energy equal c_ekin+c_erot+c_epot+f_wall[6]",
        "thermo_style    custom step v_energy f_timestep",
        "thermo_modify   format float %.10g",
        "thermo          100",
    ])
    text = re.sub(r"^velocity\s+all set .*$", "", text, flags=re.M)
    text = re.sub(r"^thermo_style .*$", "", text, flags=re.M)
    text = re.sub(r"^thermo_modify .*$", "", text, flags=re.M)
    text = re.sub(r"^thermo\s+\d+\s*$", "", text, flags=re.M)
    text = re.sub(r"^run\s+\d+\s*$", motion + f"\nrun             {SWEEP_STEPS}", text, flags=re.M)
    files.deck.write_text(warn_above(text))
    return files.deck


SWEEPS = {
    "plate": (lambda d, f: plate_deck(d, f, poisson=False), plate_energy),
    "plate, Poisson coupling": (lambda d, f: plate_deck(d, f, poisson=True), plate_energy),
    "tube against its wall": (tube_deck, plate_energy),
    "aircraft against its wall": (aircraft_deck, plate_energy),
}


# ---------------------------------------------------------------- the estimate at setup

def test_estimate_is_printed_beside_the_gershgorin_bound(tmp_path):
    model = small_plate(nx=10, ny=7)
    deck = plate_deck(tmp_path, 0.5, poisson=False, model=model)
    deck.write_text(deck.read_text().replace("timestep_limit warn", "timestep_limit error"))
    out = run_lammps(deck, cwd=deck.parent).stdout
    found = re.search(r"dem/shell: estimated critical time step (\S+) \(largest frequency by "
                      r"Lanczos, (\d+) iterations, 0 atoms in contact; \S+ s\), Gershgorin bound "
                      r"(\S+); time step (\S+) \(0\.5 of the estimate\)", out)
    assert found, out
    estimate, gershgorin = float(found.group(1)), float(found.group(3))
    assert gershgorin == pytest.approx(critical_timestep(model), rel=1e-5)
    # the sweep: the real limit at 1.4-1.6 x the Gershgorin bound
    assert 1.4 < estimate / gershgorin < 1.6
    assert float(found.group(4)) == pytest.approx(0.5 * estimate, rel=1e-5)
    assert "exceeds the estimated critical time step" not in out


def test_timestep_above_the_estimate_stops_the_run(tmp_path):
    """The default (timestep_limit error) stops at setup naming both values; 'warn' runs."""
    model = small_plate(nx=10, ny=7)
    dt = timestep_estimate(plate_deck(tmp_path / "probe", 1.0, poisson=False, model=model)).critical
    run = "\n".join([f"timestep {1.5 * dt!r}", "fix integrate all nve/bpm/sphere", "run 10"]) + "\n"
    deck = make_case(tmp_path / "error", model, run_block=run)
    with pytest.raises(LammpsError) as failure:
        run_lammps(deck, cwd=deck.parent)
    message = failure.value.error_line
    found = re.search(r"Time step (\S+) exceeds the estimated critical time step (\S+) of "
                      r"bond_style dem/shell \(1\.5 times it; its Gershgorin bound is (\S+)\)", message)
    assert found, message
    assert float(found.group(1)) == pytest.approx(1.5 * dt, rel=1e-12)
    assert float(found.group(2)) == pytest.approx(dt, rel=1e-12)
    assert "timestep_limit warn" in message and "fix dem/shell/timestep" in message
    deck.write_text(warn_above(deck.read_text()))
    warned = run_lammps(deck, cwd=deck.parent).stdout
    assert "WARNING: Time step" in warned and "exceeds the estimated critical time step" in warned


# ---------------------------------------------------------------- against the exact eigenvalue

def finite_difference_lambda(lmp, n: int) -> tuple[float, float]:
    """Largest eigenvalue of the mass-scaled stiffness of the real forces and torques by
    central differences (translations 1e-9 m, rotations 1e-6 rad, in the space frame),
    of its symmetric part, and the largest real part of its eigenvalues."""
    x = lmp.numpy.extract_atom("x")
    q = lmp.numpy.extract_atom("quat")
    x0, q0 = x[:n].copy(), q[:n].copy()
    mass = lmp.numpy.extract_atom("rmass")[:n].copy()
    inertia = 0.4 * mass * lmp.numpy.extract_atom("radius")[:n] ** 2

    def forces():
        lmp.command("run 0 post no")
        return np.hstack([lmp.numpy.extract_atom("f")[:n], lmp.numpy.extract_atom("torque")[:n]]).ravel()

    stiffness = np.zeros((6 * n, 6 * n))
    for i in range(n):
        for c in range(6):
            step = 1e-9 if c < 3 else 1e-6
            columns = []
            for sign in (1.0, -1.0):
                x[:n], q[:n] = x0, q0
                if c < 3:
                    x[i, c] += sign * step
                else:
                    q[i] = quat_mul(axis_angle_quat(np.eye(3)[c - 3], sign * step), q0[i])
                columns.append(forces().copy())
            stiffness[:, 6 * i + c] = -(columns[0] - columns[1]) / (2 * step)
    x[:n], q[:n] = x0, q0
    scale = np.column_stack([np.repeat(mass[:, None], 3, 1), np.repeat(inertia[:, None], 3, 1)]).ravel()
    a = stiffness / np.sqrt(np.outer(scale, scale))
    return float(np.linalg.eigvalsh(0.5 * (a + a.T)).max()), float(np.linalg.eigvals(a).real.max())


#: a free particle 0.4 mm above the middle of a 6 x 5 plate, pressed on it by a contact
#: pair style (the scenes' dem/shell/contact, a full list; bpm/spring, a half list) 100
#: times as stiff as a bond's normal spring
def pair_contact(style: str) -> list[str]:
    return ["atom_modify sort 0 0.0", "create_atoms 1 single 0.002 0.002 0.0004",
            "set atom 31 diameter 0.001 density 2568.7607815031906",
            "special_bonds lj 0 1 1 coul 1 1 1", "neighbor 0.0005 nsq",
            f"pair_style {style}", "pair_coeff * * 3.485e9 0.0005 0.0"]

STATES = {
    # law, Poisson coupling, deformation, commands, bounds of estimate / exact
    # the Lanczos estimate lies above the exact value by its residual bound
    "flat, Poisson coupling": ("", True, None, [], (1.0, 1.002)),
    # Ludwik fibres crushed to 45 % shorter: their nominal-stress tangent grows
    "Ludwik, squeezed to 0.55": (" plastic ludwik 195e6 142e6 0.2 fracture no", False, 0.55, [],
                                 (1.0, 1.002)),
    # the plane-stress J2 points coupled to the transverse links, squeezed the same way
    "J2 with Poisson coupling, squeezed to 0.55": (" plastic j2 195e6 142e6 0.2 fracture no", True,
                                                   0.55, [], (1.0, 1.002)),
    # bent to 0.25 rad per link: the bonds' stress stiffness, left out, is 0.5 % of it
    "bent": ("", False, "bend", [], (0.99, 1.002)),
    # folded by 2.5 rad per link at full length, so thin that the moments (and their stress
    # stiffness) are negligible: the mid frame turns with (wa + wb)/2 + (wb - wa) x c/2,
    # c = tan(|theta|/4) n, which (wa + wb)/2 alone underestimates by 1/cos(|theta|/4)
    "folded": ("", False, "fold", [], (1.0, 1.002)),
    # the contact's bound 2 k t t^T on both atoms lies above its exact block
    "pair contact": ("", False, None, pair_contact("dem/shell/contact"), (1.0, 1.02)),
    "pair contact, bpm/spring": ("", False, None, pair_contact("bpm/spring"), (1.0, 1.02)),
    # a curved reference (a tube of 8 around, 3 rings), both weightings of the coupling
    "tube, Poisson coupling, tangent weights": ("", "tangent", "tube", [], (1.0, 1.002)),
    "tube, Poisson coupling, chord weights": ("", "chord", "tube", [], (1.0, 1.002)),
    # the free edges' strips at their centroids: the normal springs coupled to in-plane bending
    "edge strips, Poisson coupling": ("", True, "edge strips", [], (1.0, 1.002)),
}


#: the folded state's rotation per link (rad; bonds overturn beyond 4 pi / 3)
FOLD_PER_LINK = 2.5


def _estimate_model(deform):
    if deform == "fold":
        return small_plate(nx=6, ny=5, thickness=0.05e-3)
    if deform != "tube":
        model = small_plate(nx=6, ny=5)
        model.edge_strips = deform == "edge strips"
        return model
    from demshell.generate import ALUMINIUM_A6063_T6, cylinder
    return cylinder(n_around=8, n_along=3, length=2e-3, outer_diameter=6.5e-3,
                    thickness=0.5e-3, material=ALUMINIUM_A6063_T6)


@pytest.mark.parametrize("state", sorted(STATES))
def test_estimate_is_the_largest_eigenvalue_of_the_real_stiffness(tmp_path, lammps_instance, state):
    law, poisson, deform, commands, (low, high) = STATES[state]
    model = _estimate_model(deform)
    deck = make_case(tmp_path, model, run_block="")
    lmp = lammps_instance()
    text = re.sub(r"^(bond_coeff .*)$", r"\1" + law, deck.read_text(), flags=re.M)
    if commands:    # a fixed box: the particle above the plate lies outside a shrink-wrapped one
        text = text.replace("boundary        s s s", "boundary        f f f")
    lmp.commands_string(warn_above(text))
    lmp.commands_list(commands + ["fix integrate all nve/bpm/sphere",
                                  "fix poisson all dem/shell/poisson"
                                  + (f" weights {poisson}" if isinstance(poisson, str) else "")
                                  if poisson else "",
                                  "fix dt all dem/shell/timestep 1.0", "run 0 post no"])
    n = lmp.get_natoms()
    x, q = lmp.numpy.extract_atom("x"), lmp.numpy.extract_atom("quat")
    if deform == "bend":
        radius = 4e-3
        for i in range(n):
            angle = x[i, 0] / radius
            x[i, 0], x[i, 2] = radius * math.sin(angle), radius * (1.0 - math.cos(angle))
            q[i] = quat_mul(axis_angle_quat([0.0, -1.0, 0.0], angle), q[i].copy())
        lmp.command("run 0 post no")
    elif deform == "fold":
        # a polygon of chords d0 about y: every link keeps its length and has no shear
        spacing = float(np.diff(np.unique(np.round(x[:n, 0], 12)))[0])
        radius = spacing / (2.0 * math.sin(0.5 * FOLD_PER_LINK))
        for i in range(n):
            angle = FOLD_PER_LINK * round(x[i, 0] / spacing)
            x[i, 0], x[i, 2] = radius * math.sin(angle), radius * (1.0 - math.cos(angle))
            q[i] = quat_mul(axis_angle_quat([0.0, -1.0, 0.0], angle), q[i].copy())
        lmp.command("run 0 post no")
    elif isinstance(deform, float):
        x[:n, 0] *= deform                 # past yield in compression along x ...
        lmp.command("run 0 post no")
        x[:n, 0] *= 1.002                  # ... then unloaded a little: elastic again
        lmp.command("run 0 post no")
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR
    estimate = (2.0 / lmp.extract_fix("dt", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)) ** 2
    symmetric, real_part = finite_difference_lambda(lmp, n)
    assert low < estimate / symmetric < high, (estimate, symmetric)
    assert real_part == pytest.approx(symmetric, rel=1e-4)


# ---------------------------------------------------------------- measured limits

@pytest.mark.parametrize("case", sorted(SWEEPS))
def test_stable_just_below_the_estimate_and_not_10_percent_above(tmp_path, case):
    deck_at, energy = SWEEPS[case]
    assert stable(deck_at(tmp_path, SAFE), energy)
    assert not stable(deck_at(tmp_path, ABOVE), energy)


@pytest.mark.stress
@pytest.mark.parametrize("case", sorted(SWEEPS))
def test_measured_limit_lies_within_10_percent_above_the_estimate(tmp_path, case, figure):
    deck_at, energy = SWEEPS[case]
    lo, hi = measured_limit(lambda f: deck_at(tmp_path, f), energy)
    print(f"{case}: limit between {lo:.4f} and {hi:.4f} x the estimate")
    figure(lo, "x estimate", f"{case}: largest stable step found")


def test_gershgorin_bound_is_stable_and_twice_it_is_not(tmp_path):
    """The Gershgorin bound beside the estimate stays a safe step."""
    model = small_plate(nx=12, ny=10)
    ratio = timestep_estimate(plate_deck(tmp_path / "probe", 1.0, poisson=False, model=model))
    factor = ratio.gershgorin / ratio.critical
    assert stable(plate_deck(tmp_path, factor, poisson=False, model=model), plate_energy)
    assert not stable(plate_deck(tmp_path, 2.0 * factor, poisson=False, model=model), plate_energy)


# ---------------------------------------------------------------- fix dem/shell/timestep

def fix_case(tmp_path, fix_line: str, *, model=None, extra: str = "", steps: int = 0) -> Path:
    model = model or small_plate(nx=4, ny=3)
    run = "\n".join([fix_line, extra, "fix integrate all nve/bpm/sphere", f"run {steps}"]) + "\n"
    return make_case(tmp_path, model, run_block=run)


def _newton_bond_on(text: str) -> str:
    return text.replace("newton          on off", "newton          on on")


def _bond_style_zero(text: str) -> str:
    text = text.replace("bond_style      dem/shell", "bond_style      zero")
    return re.sub(r"^bond_coeff .*$", "bond_coeff      * 1e-3", text, flags=re.M)


FIX_CASES = {
    "no fraction": ("fix ts all dem/shell/timestep", None,
                    "fix dem/shell/timestep needs FRACTION (the time step as a fraction of the "
                    "estimated critical time step), got 0"),
    "zero fraction": ("fix ts all dem/shell/timestep 0", None,
                      "fix dem/shell/timestep: FRACTION = 0 must be finite and > 0"),
    "negative fraction": ("fix ts all dem/shell/timestep -0.5", None,
                          "FRACTION = -0.5 must be finite and > 0"),
    "fraction not a number": ("fix ts all dem/shell/timestep half", None,
                              "Expected floating point parameter instead of 'half'"),
    "negative every": ("fix ts all dem/shell/timestep 0.8 every -1", None,
                       "fix dem/shell/timestep: every N = -1 must be >= 0 (0: at the setup of "
                       "each run only)"),
    "every not an integer": ("fix ts all dem/shell/timestep 0.8 every 2.5", None,
                             "Expected integer parameter instead of '2.5'"),
    "every without a value": ("fix ts all dem/shell/timestep 0.8 every", None,
                              "fix dem/shell/timestep every"),
    "unknown keyword": ("fix ts all dem/shell/timestep 0.8 evry 10", None,
                        "Unknown fix dem/shell/timestep keyword 'evry': expected 'every', 'warm', "
                        "'stiffening' or 'check'"),
    "stiffening of one": ("fix ts all dem/shell/timestep 0.8 stiffening 1.0", None,
                          "fix dem/shell/timestep: stiffening F = 1.0 must be finite and > 1 "
                          "(estimate again when the bonds' stiffening has grown by F), or 'no'"),
    "stiffening not a number": ("fix ts all dem/shell/timestep 0.8 stiffening yes", None,
                                "Expected floating point parameter instead of 'yes'"),
    "stiffening without a value": ("fix ts all dem/shell/timestep 0.8 stiffening", None,
                                   "fix dem/shell/timestep stiffening"),
    "check of zero": ("fix ts all dem/shell/timestep 0.8 check 0", None,
                      "fix dem/shell/timestep: check N = 0 must be >= 1 (look at the bonds' "
                      "stiffening every N steps)"),
    "warm neither yes nor no": ("fix ts all dem/shell/timestep 0.8 warm maybe", None,
                                "fix dem/shell/timestep: warm must be 'yes' or 'no', not 'maybe'"),
    "two fixes": ("fix ts all dem/shell/timestep 0.8\nfix ts2 all dem/shell/timestep 0.5", None,
                  "Only one fix dem/shell/timestep may be defined"),
    "newton_bond on": ("fix ts all dem/shell/timestep 0.8", _newton_bond_on,
                       "fix dem/shell/timestep needs 'newton on off' (newton_bond off)"),
    "another bond style": ("fix ts all dem/shell/timestep 0.8", _bond_style_zero,
                           "fix dem/shell/timestep requires bond_style dem/shell, not zero"),
    "fraction above one": ("fix ts all dem/shell/timestep 1.5", None,
                           "(1.5 times it; its Gershgorin bound is"),
}


@pytest.mark.parametrize("case", sorted(FIX_CASES))
def test_bad_fix_input_is_refused_with_a_clear_message(tmp_path, case):
    line, edit, message = FIX_CASES[case]
    deck = fix_case(tmp_path, line)
    if edit:
        deck.write_text(edit(deck.read_text()))
    with pytest.raises(LammpsError) as failure:
        run_lammps(deck, cwd=deck.parent)
    assert message in failure.value.error_line, failure.value.error_line


def test_fix_sets_the_step_and_follows_contact_as_it_starts(tmp_path):
    """A plate moving onto a stiff fixed wall: the step is the fraction of the estimate
    from the start; when atoms touch the wall the estimate is made again (their contact
    stiffness raises the largest frequency) and the step falls; the elapsed time stays
    the sum of the steps taken."""
    model = small_plate(nx=4, ny=3)
    radius = 0.5 * model.diameter
    k_wall = 20 * 69.7e9 * 0.5e-3          # stiffer than the bonds: the contact sets the step
    extra = "\n".join([
        "velocity all set 0.0 0.0 -5.0",
        f"fix wall all dem/shell/wall 0 0 {-radius - 2e-6!r} 0 0 1 stiffness {k_wall!r} damping 0",
        "thermo_style custom step time dt f_ts f_ts[3] f_ts[5] f_ts[6] f_wall[4]",
        "thermo_modify format float %.17g", "thermo 1"])
    deck = fix_case(tmp_path, "fix ts all dem/shell/timestep 0.8", model=model, extra=extra, steps=60)
    rows = parse_thermo(run_lammps(deck, cwd=deck.parent).stdout)[-1]
    dt, time, estimate = rows["Dt"], rows["Time"], rows["f_ts"]
    assert np.array_equal(dt, 0.8 * estimate) or np.allclose(dt, 0.8 * estimate, rtol=1e-15)
    touched = np.flatnonzero(rows["f_wall[4]"] > 0)
    assert touched.size, "the plate never reached the wall"
    first = touched[0]
    assert rows["f_ts[5]"][first - 1] == 0 and rows["f_ts[5]"][first] > 0
    assert rows["f_ts[6]"][-1] >= 2                        # at setup and at contact
    assert dt[first] < 0.9 * dt[0]
    assert np.allclose(np.diff(time), dt[:-1], rtol=1e-12, atol=0.0)


def test_scene_with_a_fraction_of_the_estimate_sets_its_step_through_the_fix(tmp_path):
    files = write_cylinder_case(CylinderImpact(n_around=13, n_along=23, timestep_fraction=0.85,
                                               reestimate_every=500), tmp_path)
    text = files.deck.read_text()
    assert "fix             timestep mobile dem/shell/timestep 0.85 every 500" in text
    found = timestep_estimate(files.deck)
    assert files.critical_timestep == found.critical
    assert files.timestep == pytest.approx(0.85 * found.critical, rel=1e-15)
    assert found.contacts == 13                            # the top ring touches the wall
    assert 1.2 < found.critical / found.gershgorin < 1.8
    assert CylinderImpact().timestep_fraction == 0.85                  # the tube's default
    fixed = write_cylinder_case(CylinderImpact(n_around=13, n_along=23, timestep_fraction=None),
                                tmp_path / "fixed")
    assert fixed.timestep == 0.5 * fixed.critical_timestep            # half the Gershgorin bound
    assert "dem/shell/timestep" not in fixed.deck.read_text()
    for bad, message in (({"timestep_fraction": 0.0}, "timestep_fraction = 0.0 must be finite and > 0"),
                         ({"timestep_fraction": 0.8, "timestep": 1e-8}, "not both"),
                         ({"timestep": 1e-8}, "a fixed timestep needs timestep_fraction=None"),
                         ({"timestep_fraction": 0.8, "reestimate_every": -1}, "reestimate_every = -1")):
        with pytest.raises(ValueError, match=re.escape(message)):
            CylinderImpact(**bad)


def crushing_tube(folder: Path, steps: int, *, fraction=0.85, every=100) -> Path:
    """The coarse tube crushed by its wall, its step following the estimate."""
    files = write_cylinder_case(CylinderImpact(n_around=13, n_along=23, timestep_fraction=fraction,
                                               reestimate_every=every), folder)
    text = _without_output(files.deck.read_text())
    text = re.sub(r"^thermo_style    custom step time", "thermo_style    custom step time dt f_timestep[6]",
                  text, flags=re.M)
    text = text.replace("thermo_modify   format float %.10g", "thermo_modify   format float %.17g")
    text = re.sub(r"^thermo\s+\d+\s*$", "thermo          50", text, flags=re.M)
    text = re.sub(r"^run\s+\d+\s*$", f"run             {steps}\n"
                  "write_dump      all custom final.dump id x y z vx vy vz modify sort id format float %.17g",
                  text, flags=re.M)
    files.deck.write_text(text)
    return files.deck


@pytest.mark.stress
def test_a_crushing_tube_runs_at_0_98_of_its_estimate_made_every_100_steps(tmp_path, figure):
    """The coarse short tube crushed by its wall to a stop: the critical step falls by
    about 12 % as the top ring is squashed; following it (every 100 steps, and when more
    atoms touch the wall) the run holds its energy balance at 0.98 of the estimate. With
    the Poisson fix's chord weights and mean transverse strains (the defaults when this was
    written), where the squashed ring stiffens that much (with the defaults now, tangent
    weights and symmetric transverse strains, the step falls by 1.8 % only: 9.857e-8 to
    9.675e-8 s)."""
    case = CylinderImpact(n_around=13, n_along=23, length=100e-3 * 22 / 67, timestep_fraction=0.98,
                          reestimate_every=100, poisson_weights="chord", poisson_transverse="mean")
    files = write_cylinder_case(case, tmp_path)
    text = _without_output(files.deck.read_text())
    text = re.sub(r"^fix\s+wall (.*)$", r"\g<0>", text, flags=re.M)
    text = text.replace("thermo_style    custom step time", "thermo_style    custom step time dt f_timestep[6]")
    stop = "fix             stop all halt 100 v_wall_speed <= 0.0 error continue"
    text = re.sub(r"^(run\s+\d+)\s*$", "variable        wall_speed equal f_wall[2]\n" + stop + r"\n\1",
                  text, flags=re.M)
    files.deck.write_text(text)
    rows = parse_thermo(run_lammps(files.deck, cwd=tmp_path).stdout)[-1]
    parts = ("f_wall[5]", "f_wall[6]", "f_wall[7]", "c_ekin", "c_erot", "c_epot", "f_DEMSHELL_HISTORY_SYNC[2]")
    residual = (case.kinetic_energy - sum(rows[k][-1] for k in parts)) / case.kinetic_energy
    assert rows["f_wall[2]"][-1] <= 0.0                    # the wall stopped
    assert rows["Dt"].min() < 0.92 * rows["Dt"][0]         # the step followed the estimate down
    assert abs(residual) < 0.02
    figure(residual, "relative", "energy residual of a tube crushed at 0.98 of its estimate")


def test_the_bonds_stiffening_brings_the_estimate_forward(tmp_path):
    """The coarse tube's crush with the estimate made at the setup only (every 0): as the
    top ring is squashed, its links shorten and turn, and the bonds' stiffening
    (max over bonds of max(|r|/d0, d0/|r|)^2 arc^2) grows; each time it has grown by 20 %
    (the default), looked at every 10 steps, the fix estimates again, at the same steps
    on any number of ranks. With 'stiffening no' the setup's estimate is the only one."""
    def run(folder, extra, ranks=1):
        deck = crushing_tube(folder, 1500, fraction=0.85, every=0)
        deck.write_text(re.sub(r"^(fix\s+timestep .* every 0)$", r"\1" + extra, deck.read_text(),
                               flags=re.M))
        return parse_thermo(run_lammps(deck, np=ranks, cwd=folder).stdout)[-1]
    following = run(tmp_path / "following", "")
    fixed = run(tmp_path / "fixed", " stiffening no")
    assert fixed["f_timestep[6]"][-1] == 1 and np.all(fixed["Dt"] == fixed["Dt"][0])
    assert following["f_timestep[6]"][-1] > 1
    assert not np.all(following["Dt"] == following["Dt"][0])
    two_ranks = run(tmp_path / "two_ranks", "", ranks=2)
    assert np.array_equal(two_ranks["Dt"], following["Dt"])
    assert np.array_equal(two_ranks["f_timestep[6]"], following["f_timestep[6]"])


def _estimates(deck: Path, *, warm: bool = True, ranks: int = 1) -> dict:
    """The thermo rows of a crushing_tube deck with the estimate and its iterations."""
    text = deck.read_text().replace("dt f_timestep[6]", "dt f_timestep[6] f_timestep[1] f_timestep[4]")
    if not warm:
        text = re.sub(r"^(fix\s+timestep .* every \d+)$", r"\1 warm no", text, flags=re.M)
    deck.write_text(text)
    return parse_thermo(run_lammps(deck, np=ranks, cwd=deck.parent).stdout)[-1]


def test_warm_started_estimates_agree_with_cold_ones_in_fewer_iterations(tmp_path):
    """Lanczos from the last estimate's top Ritz vector (fix dem/shell/timestep warm yes,
    the default) against the ID-made start alone (warm no) through the coarse tube's
    crush, re-estimated every 100 steps: the estimates agree within the iteration's
    tolerance (1e-3 of the eigenvalue, so 5e-4 of the step, on both), and after the
    first (cold both ways) the warm ones take fewer iterations in all (measured: 457
    against 790; 14-16 against 39-41 once the top ring's contacts have settled)."""
    warm = _estimates(crushing_tube(tmp_path / "warm", 1000))
    cold = _estimates(crushing_tube(tmp_path / "cold", 1000), warm=False)
    assert warm["f_timestep[6]"][-1] >= 10 and np.array_equal(warm["Step"], cold["Step"])
    assert warm["f_timestep[1]"][0] == cold["f_timestep[1]"][0]
    assert warm["f_timestep[4]"][0] == cold["f_timestep[4]"][0]
    deviation = np.abs(warm["f_timestep[1]"] / cold["f_timestep[1]"] - 1.0)
    later_warm, later_cold = warm["f_timestep[4]"][1:], cold["f_timestep[4]"][1:]
    print(f"estimates within {deviation.max():.2e}; iterations after the first: warm "
          f"{later_warm.min():.0f}-{later_warm.max():.0f}, cold {later_cold.min():.0f}-"
          f"{later_cold.max():.0f}")
    assert deviation.max() < 1e-3
    assert later_warm.sum() < later_cold.sum()


def test_a_restart_written_at_an_estimate_continues_exactly(tmp_path):
    """The crush written to a restart file at step 600, right after an estimate, and
    continued: the continuation's setup makes that estimate again from the start vector
    the restart file keeps (the fix's per-atom data), so that the step, the wall force
    and the final state are those of the uninterrupted run to the last bit. The wall
    undamped: with its dashpot a continuation is not exact (test_cylinder_mpi)."""
    def undamped(deck: Path) -> Path:
        deck.write_text(re.sub(r"^(fix\s+wall .*)$", r"\1 damping 0.0", deck.read_text(),
                               flags=re.M))
        return deck

    whole_rows = _estimates(undamped(crushing_tube(tmp_path / "whole", 1000)))
    first = undamped(crushing_tube(tmp_path / "first", 600))
    first.write_text(first.read_text().rstrip("\n") + "\nwrite_restart   tube.restart\n")
    _estimates(first)
    setup = first.read_text().splitlines()
    keep = ("comm_modify", "neighbor", "neigh_modify", "fix             timestep",
            "fix             integrate", "fix             poisson", "fix             wall",
            "compute", "thermo", "variable")
    continued = tmp_path / "first" / "continued.in"
    continued.write_text("\n".join(
        ["read_restart    tube.restart",
         "fix             normals all property/atom d2_normal 3 ghost yes",
         *[line for line in setup if line.startswith(keep)],
         "run             400",
         "write_dump      all custom continued.dump id x y z vx vy vz modify sort id format "
         "float %.17g"]) + "\n")
    rows = parse_thermo(run_lammps(continued, cwd=continued.parent).stdout)[-1]
    at = np.searchsorted(whole_rows["Step"], rows["Step"])
    assert rows["Step"][0] == 600 and np.array_equal(whole_rows["Step"][at], rows["Step"])
    for column in ("Dt", "f_timestep[1]", "f_wall[3]", "c_ekin"):
        assert np.array_equal(whole_rows[column][at], rows[column]), column
    assert (tmp_path / "first" / "continued.dump").read_text().split("ITEM: ATOMS")[1] == \
        (tmp_path / "whole" / "final.dump").read_text().split("ITEM: ATOMS")[1]


@pytest.mark.mpi
def test_time_steps_and_trajectory_are_the_same_on_one_and_two_ranks(tmp_path):
    runs = {}
    for ranks in (1, 2):
        deck = crushing_tube(tmp_path / str(ranks), 1000)
        rows = parse_thermo(run_lammps(deck, np=ranks, cwd=deck.parent).stdout)[-1]
        runs[ranks] = (rows, (deck.parent / "final.dump").read_text())
    (one, dump_one), (two, dump_two) = runs[1], runs[2]
    assert one["f_timestep[6]"][-1] >= 8                   # re-estimated as the tube crushes
    assert len(set(one["Dt"])) > 5                         # ... and the step followed
    assert np.array_equal(one["Dt"], two["Dt"])
    assert dump_one == dump_two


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
