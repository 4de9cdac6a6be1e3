"""`plastic ludwik ... width_layers M`: Ludwik fibres across the section width, so that
in-plane bending is plastic too (the square-tube study: the elastic in-plane spring
E h db^3/12 d0 locks the corners of a crushed square tube).

A single bond along x (normal z) is driven kinematically as in test_plasticity.py: atom 2
placed and turned about z (in-plane bending) or y (out-of-plane bending), `run 0`
evaluating the bond once per increment."""

import math
import re

import numpy as np
import pytest

from demshell.generate import ALUMINIUM_A6063_T6, ShellModel
from conftest import axis_angle_quat, make_case, quat_mul, small_plate
from test_stability import finite_difference_lambda, warn_above

E, SY, K, N = 69.7e9, 195e6, 142e6, 0.2
D0, H, WIDTH = 2e-3, 0.5e-3, 2e-3
KI = E * H * WIDTH**3 / (12 * D0)
KS = 2 * E / 2.6 * WIDTH * H / D0          # shear spring (nu 0.3)
LAW = f"plastic ludwik {SY} {K} {N} layers 5"


class DrivenBond:
    """One dem/shell bond along x whose far end is placed and rotated at will."""

    def __init__(self, lmp_factory, workdir, law: str, *, youngs: float = E):
        model = ShellModel(positions=np.array([[0.0, 0.0, 0.0], [D0, 0.0, 0.0]]),
                           normals=np.array([[0.0, 0.0, 1.0]] * 2), areas=np.full(2, D0 * WIDTH),
                           bonds=np.array([[0, 1]]), bond_widths=np.array([WIDTH]),
                           thickness=H, material=ALUMINIUM_A6063_T6, diameter=D0)
        deck = make_case(workdir, model)
        line = f"bond_coeff      1 69700000000.0 0.3 {H!r} {WIDTH!r}"
        text = deck.read_text()
        assert line in text
        driven = f"bond_coeff      1 {youngs!r} 0.3 {H!r} {WIDTH!r}"
        deck.write_text(text.replace(line, f"{driven} {law}"))
        self.lmp = lmp_factory()
        self.lmp.file(str(deck))
        self.lmp.command("compute bl all bond/local b1 b5 b6 b7 b9 b10 b11 b12 b13 engpot b2 b4 b8")
        self.lmp.command("run 0 post no")
        self.increment = 0

    def set(self, strain: float = 0.0, inplane: float = 0.0, bending: float = 0.0,
            twist: float = 0.0) -> dict:
        from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

        tag = self.lmp.numpy.extract_atom("id")
        j = int(np.nonzero(tag == 2)[0][0])
        self.lmp.numpy.extract_atom("x")[j] = [D0 * (1 + strain), 0.0, 0.0]
        q = quat_mul(quat_mul(axis_angle_quat([0, 0, 1], inplane), axis_angle_quat([0, 1, 0], bending)),
                     axis_angle_quat([1, 0, 0], twist))
        self.lmp.numpy.extract_atom("quat")[j] = q
        self.increment += 1
        self.lmp.command(f"reset_timestep {self.increment}")
        self.lmp.command("run 0 post no")
        rows = np.array(self.lmp.numpy.extract_compute("bl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)).ravel()
        names = ("strain", "bending", "inplane", "normal", "moment", "inplane_moment", "dissipated",
                 "max_strain", "plastic_strain", "energy", "shear", "twist", "twist_moment")
        return dict(zip(names, rows))


def lobatto(n):
    from numpy.polynomial import legendre

    if n == 1:
        return np.zeros(1), np.ones(1)
    inner = legendre.Legendre.basis(n - 1).deriv().roots()
    x = np.concatenate([[-1.0], inner, [1.0]])
    p = legendre.Legendre.basis(n - 1)(x)
    return 0.5 * x, 1.0 / (n * (n - 1) * p**2)


def ludwik_stress(eps):
    """Nominal stress of Ludwik fibres loaded monotonically to nominal strains eps."""
    from demshell import theory

    eps = np.asarray(eps, dtype=float)
    return theory.ludwik_true_stress(np.log1p(eps), E=E, sigma_y=SY, K=K, n=N) / (1.0 + eps)


def test_elastic_inplane_bending_is_the_spring(tmp_path, lammps_instance):
    """In the elastic range the fibres give the in-plane spring's moment, and the normal
    force and out-of-plane moment of the 1-D rule."""
    fibres = DrivenBond(lammps_instance, tmp_path / "a", f"{LAW} width_layers 3 fracture no")
    spring = DrivenBond(lammps_instance, tmp_path / "b", f"{LAW} fracture no")
    for strain, inplane, bending in ((0.0, 1e-5, 0.0), (1e-4, -2e-5, 1e-4), (-5e-4, 3e-6, -2e-4)):
        a, b = fibres.set(strain, inplane, bending), spring.set(strain, inplane, bending)
        # the fibres' true strain and nominal stress: a tangent E (1 - 3 eps) at a strain
        # eps, the only difference from the spring (the 1-D fibres have it in N and M)
        tolerance = 4 * abs(strain) + 1e-9
        assert a["inplane_moment"] == pytest.approx(KI * a["inplane"], rel=tolerance)
        assert a["inplane_moment"] == pytest.approx(b["inplane_moment"], rel=tolerance)
        # the fibres' true strain and nominal stress add a normal force of second order,
        # -1.5 E A <(y theta_i/d0)^2>, 9e-7 N at the first state: physical, and tiny
        assert a["normal"] == pytest.approx(b["normal"], abs=1e-5)
        for key in ("moment", "energy"):
            assert a[key] == pytest.approx(b[key], rel=1e-5)
        assert a["dissipated"] == pytest.approx(0.0, abs=1e-3 * a["energy"])


def test_without_inplane_rotation_it_is_the_one_dimensional_rule(tmp_path, lammps_instance):
    """Tension and out-of-plane bending deep in the plastic range, no in-plane rotation:
    every column of fibres is the same, so the bond is the 1-D rule's."""
    fibres = DrivenBond(lammps_instance, tmp_path / "a", f"{LAW} width_layers 5 fracture no")
    plain = DrivenBond(lammps_instance, tmp_path / "b", f"{LAW} fracture no")
    for step in range(1, 21):
        a = fibres.set(0.002 * step, 0.0, 0.01 * step)
        b = plain.set(0.002 * step, 0.0, 0.01 * step)
        for key in ("normal", "moment", "dissipated", "plastic_strain"):
            assert a[key] == pytest.approx(b[key], rel=1e-12), key


@pytest.mark.parametrize("points", [3, 9])
def test_plastic_inplane_bending_is_the_fibre_sum(tmp_path, lammps_instance, points):
    """Pure in-plane bending to 20 times the yield rotation: the moment is the Lobatto sum of
    the Ludwik fibres across the width (to 1e-9), bounded by the strip's fully plastic
    moment, and its work beyond the recoverable energy is dissipated."""
    bond = DrivenBond(lammps_instance, tmp_path, f"{LAW} width_layers {points} fracture no")
    theta_y = 2 * SY * D0 / (E * WIDTH)
    y, w = lobatto(points)
    for factor in (0.5, 2.0, 5.0, 10.0, 20.0):
        out = bond.set(0.0, factor * theta_y)
        theta = out["inplane"]
        eps = y * WIDTH * theta / D0
        expected = float(np.sum(w * ludwik_stress(eps) * y * WIDTH)) * WIDTH * H
        assert out["inplane_moment"] == pytest.approx(expected, rel=1e-9)
        plastic = (SY + K * 0.5**N) * H * WIDTH**2 / 4     # fully plastic, at 0.5 strain hardening
        assert abs(out["inplane_moment"]) < plastic
        if factor > 1:
            assert out["dissipated"] > 0.0
        if factor >= 10:
            assert out["inplane_moment"] < 0.2 * KI * theta    # far below the elastic spring


def test_unloading_is_elastic_and_the_energy_closes(tmp_path, lammps_instance):
    """Loading in in-plane bending and back: the unloading slope is k_i (to the nominal
    stress's dependence on the fibres' strain, 1e-3 at 3 % strain), and the work put in is
    the recoverable energy plus the dissipated work."""
    bond = DrivenBond(lammps_instance, tmp_path, f"{LAW} width_layers 5 fracture no")
    theta_y = 2 * SY * D0 / (E * WIDTH)
    path = np.concatenate([np.linspace(0, 10 * theta_y, 200), np.linspace(10 * theta_y, 8 * theta_y, 40)[1:]])
    work, last_m, last_t, rows = 0.0, 0.0, 0.0, []
    for t in path:
        out = bond.set(0.0, t)
        work += 0.5 * (last_m + out["inplane_moment"]) * (out["inplane"] - last_t)
        last_m, last_t = out["inplane_moment"], out["inplane"]
        rows.append(out)
    slope = (rows[-1]["inplane_moment"] - rows[-2]["inplane_moment"]) / (rows[-1]["inplane"] - rows[-2]["inplane"])
    assert slope == pytest.approx(KI, rel=2e-3)
    # the bond's energy less its shear spring's (turning atom 2 shears the link by d0 theta/2)
    last = rows[-1]
    stored = last["energy"] - 0.5 * KS * last["shear"] ** 2
    assert stored + last["dissipated"] == pytest.approx(work, rel=1e-4)
    assert stored == pytest.approx(0.5 * last["inplane_moment"] ** 2 / KI + 0.5 * last["normal"] ** 2 * D0 / (E * WIDTH * H),
                                   rel=1e-9)


def test_fracture_sees_the_width_fibres(tmp_path, lammps_instance):
    """With width fibres the most stretched fibre includes the in-plane bending,
    |theta_i| db / 2 / d0."""
    bond = DrivenBond(lammps_instance, tmp_path, f"{LAW} width_layers 3 fracture 0.2")
    out = bond.set(0.01, 0.05)
    assert out["max_strain"] == pytest.approx((0.01 * D0 + abs(out["inplane"]) * WIDTH / 2) / D0, rel=1e-9)


@pytest.mark.parametrize("law, message", [
    (f"{LAW} width_layers 2 fracture no", "width_layers M = 2 must be 1"),
    (f"{LAW} width_layers 17 fracture no", "width_layers M = 17 must be 1"),
    (f"{LAW} width_layers 0 fracture no", "width_layers M = 0 must be 1"),
    (f"{LAW} width_layers 3.5 fracture no", "Expected integer parameter instead of '3.5'"),
    (f"{LAW} width_layers", "width_layers command: missing argument"),
    (f"plastic j2 {SY} {K} {N} width_layers 3 fracture no", "'width_layers' applies to 'plastic ludwik' only"),
    (f"width_layers 3", "'width_layers' applies to 'plastic ludwik' only"),
])
def test_bad_width_layers(tmp_path, lammps_instance, law, message):
    with pytest.raises(Exception, match=message):
        DrivenBond(lammps_instance, tmp_path, law)



@pytest.mark.parametrize("scene, options, message", [
    ("square", {"width_layers": 2}, "width_layers = 2 must be 1"),
    ("square", {"width_layers": 17}, "width_layers = 17 must be 1"),
    ("cylinder", {"width_layers": 3.0}, "width_layers = 3.0 must be 1"),
    ("cylinder", {"width_layers": 3, "law": "j2"}, "width_layers = 3 applies to law 'ludwik' only, not 'j2'"),
])
def test_scenes_refuse_bad_width_layers(scene, options, message):
    from demshell.impact_square import SquareTubeImpact
    from demshell.scenes import CylinderImpact

    with pytest.raises(ValueError, match=message):
        (SquareTubeImpact if scene == "square" else CylinderImpact)(**options)

# ---------------------------------------------------------------- the closed forms of a
# rigid-plastic rectangle: a modulus 1000 E makes the yield strain 2.8e-6, so that at
# fibre strains near 1e-3 the elastic core and the nominal stress's 1/(1 + eps) are
# below 1e-3 of the resultants, and perfect plasticity (K = 0) makes the flow stress sigma_y

STIFF = 1000 * E
PERFECT = f"plastic ludwik {SY} 0 1 layers 3"


def perfect_stress(eps):
    """Nominal stress of perfectly plastic fibres (modulus STIFF) at nominal strains eps."""
    from demshell import theory

    eps = np.asarray(eps, dtype=float)
    return theory.ludwik_true_stress(np.log1p(eps), E=STIFF, sigma_y=SY, K=0.0, n=1.0) / (1.0 + eps)


def fibre_sums(points, strain, theta):
    """The Lobatto sums N, M_i and the mean |plastic strain| of the fibres across the width
    at a stretch strain and in-plane rotation theta (all fibres of a column alike)."""
    y, w = lobatto(points)
    eps = strain + y * WIDTH * theta / D0
    sigma = perfect_stress(eps)
    true_plastic = np.log1p(eps) - sigma * (1.0 + eps) / STIFF
    return (float(np.sum(w * sigma)) * WIDTH * H, float(np.sum(w * sigma * y * WIDTH)) * WIDTH * H,
            float(np.sum(w * np.abs(true_plastic))))


#: fully plastic in-plane moment over sigma_y h db^2 / 4 of the M-point Lobatto rule:
#: its step function's quadrature error (the model's values are these to 1e-9)
PLASTIC_MOMENT_RATIO = {3: 0.667, 5: 0.913, 7: 0.960, 9: 0.977, 12: 1.006, 16: 1.003}


@pytest.mark.parametrize("points", sorted(PLASTIC_MOMENT_RATIO))
def test_fully_plastic_inplane_moment_is_the_strips_plastic_moment(tmp_path, lammps_instance, points):
    """Pure in-plane bending to 400 yield rotations: the moment is the Lobatto sum of
    perfectly plastic fibres, whose ratio to the strip's sigma_y h db^2 / 4 converges
    with M (the stepped stress: 0.67 at M = 3, 0.91 at 5, 0.98 at 9, 1.003 at 16), and
    b13 is the mean of the fibres' |plastic strain|."""
    bond = DrivenBond(lammps_instance, tmp_path, f"{PERFECT} width_layers {points} fracture no", youngs=STIFF)
    theta_y = 2 * SY * D0 / (STIFF * WIDTH)
    for factor in np.linspace(0, 400, 41)[1:]:    # monotonic loading in steps
        out = bond.set(0.0, factor * theta_y)
    normal, moment, plastic = fibre_sums(points, 0.0, out["inplane"])
    assert abs(out["inplane_moment"]) == pytest.approx(abs(moment), rel=1e-9)
    assert out["plastic_strain"] == pytest.approx(plastic, rel=1e-9)
    # the nominal stresses' 1/(1 + eps): a compressive force of 4e-4 N_p at these strains
    assert out["normal"] == pytest.approx(normal, rel=1e-9)
    assert abs(normal) < 1e-3 * SY * WIDTH * H
    ratio = abs(out["inplane_moment"]) / (SY * H * WIDTH**2 / 4)
    assert ratio == pytest.approx(PLASTIC_MOMENT_RATIO[points], abs=1.5e-3)


#: the largest distance of the M-point rule's fully plastic (N, M_i) from the rectangle's
#: interaction curve, over the three neutral axes below (measured: 0.039, 0.011, 0.003)
INTERACTION_ERROR = {5: 0.04, 9: 0.012, 16: 0.004}


@pytest.mark.parametrize("points", sorted(INTERACTION_ERROR))
@pytest.mark.parametrize("n_over_np", [0.25, 0.5, 0.75])
def test_normal_force_and_inplane_moment_interact_as_a_rectangle(tmp_path, lammps_instance, points,
                                                                 n_over_np):
    """Stretch and in-plane rotation together, fully plastic, the neutral axis at
    y0 = -n db / 2 (continuum n): the force and moment are the Lobatto sums of the
    fibres (1e-9), and lie on the rectangle's interaction curve
    M_i / M_p = 1 - (N / N_p)^2 within the rule's step error (the discrete N / N_p moves
    with the points the neutral axis passes)."""
    bond = DrivenBond(lammps_instance, tmp_path, f"{PERFECT} width_layers {points} fracture no",
                      youngs=STIFF)
    theta = 2e-3     # the edges' strain +-1e-3 from bending, 360 yield strains
    strain = n_over_np * theta * WIDTH / (2 * D0)
    for fraction in np.linspace(0, 1, 21)[1:]:     # proportional loading
        out = bond.set(fraction * strain, fraction * theta)
    normal, moment, _ = fibre_sums(points, out["strain"], out["inplane"])
    assert out["normal"] == pytest.approx(normal, rel=1e-9)
    assert abs(out["inplane_moment"]) == pytest.approx(abs(moment), rel=1e-9)
    n = out["normal"] / (SY * WIDTH * H)
    m = abs(out["inplane_moment"]) / (SY * H * WIDTH**2 / 4)
    assert abs(n - n_over_np) < 0.4
    assert m == pytest.approx(1 - n**2, abs=INTERACTION_ERROR[points])


def test_restart_history_has_the_width_points(tmp_path, lammps_instance):
    """The history holds the M x N points and the in-plane slots: a bond written to a
    restart file in plastic flow and read back responds as the original does."""
    law = f"{LAW} width_layers 5 fracture no"
    bond = DrivenBond(lammps_instance, tmp_path / "a", law)
    theta_y = 2 * SY * D0 / (E * WIDTH)
    for factor in (2.0, 6.0):
        bond.set(0.001, factor * theta_y, 0.01)
    restart = tmp_path / "bond.restart"
    bond.lmp.command(f"write_restart {restart}")
    after = bond.set(0.0015, 4.0 * theta_y, 0.005)

    lmp = lammps_instance()
    lmp.command(f"read_restart {restart}")
    lmp.command("fix normals all property/atom d2_normal 3 ghost yes")
    lmp.command("comm_modify vel yes cutoff 0.005")
    lmp.command("compute bl all bond/local b1 b5 b6 b7 b9 b10 b11 b12 b13 engpot b2 b4 b8")
    lmp.command("run 0 post no")
    continued = DrivenBond.__new__(DrivenBond)
    continued.lmp, continued.increment = lmp, bond.increment - 1
    again = continued.set(0.0015, 4.0 * theta_y, 0.005)
    for key, value in after.items():
        assert again[key] == value, key


# ---------------------------------------------------------------- the stable time step

def plate_with_estimate(tmp_path, lammps_instance, law: str, *, poisson: bool, radius: float | None = None):
    """A 6 x 5 plate with `law` on every bond and fix dem/shell/timestep; with `radius`
    bent in its plane to that radius (links past yield), then unbent by 1 % (elastic
    again). Returns the instance and the estimated largest eigenvalue."""
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR

    model = small_plate(nx=6, ny=5)
    deck = make_case(tmp_path, model, run_block="")
    lmp = lammps_instance()
    text = re.sub(r"^(bond_coeff .*)$", r"\1 " + law, deck.read_text(), flags=re.M)
    lmp.commands_string(warn_above(text))
    lmp.commands_list(["fix integrate all nve/bpm/sphere",
                       "fix poisson all dem/shell/poisson" if poisson else "",
                       "fix dt all dem/shell/timestep 1.0", "run 0 post no"])
    if radius:
        n = lmp.get_natoms()
        x, q = lmp.numpy.extract_atom("x"), lmp.numpy.extract_atom("quat")
        x0, q0 = x[:n].copy(), q[:n].copy()
        middle = 0.5 * (x0[:, 1].min() + x0[:, 1].max())
        for r in (radius, 1.01 * radius):
            for i in range(n):
                angle, arm = x0[i, 0] / r, r - (x0[i, 1] - middle)
                x[i, 0], x[i, 1] = arm * math.sin(angle), middle + r - arm * math.cos(angle)
                q[i] = quat_mul(axis_angle_quat([0.0, 0.0, 1.0], angle), q0[i])
            lmp.command("run 0 post no")
    return lmp, (2.0 / lmp.extract_fix("dt", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)) ** 2


def test_elastic_width_fibres_give_the_springs_estimate(tmp_path, lammps_instance):
    """Unstrained, the fibres' in-plane tangent is the in-plane spring's and their
    couplings vanish: the same estimate as without width_layers (Poisson coupling on)."""
    _, springs = plate_with_estimate(tmp_path / "a", lammps_instance, f"{LAW} fracture no", poisson=True)
    _, fibres = plate_with_estimate(tmp_path / "b", lammps_instance, f"{LAW} width_layers 3 fracture no",
                                    poisson=True)
    assert fibres == pytest.approx(springs, rel=1e-9)


@pytest.mark.parametrize("poisson", [False, True])
def test_estimate_of_a_plate_bent_in_its_plane_past_yield(tmp_path, lammps_instance, poisson):
    """In-plane bending to a radius of 50 mm (fibre strains +-1 % from the links' in-plane
    rotation, the edges' links stretched +-4 %), then elastic again: the estimate with the
    width fibres' tangent (their columns at different strains, coupled to the normal
    force and bending) is the largest eigenvalue of the finite-difference stiffness, as
    the bounds of the other states (test_stability.py) give it."""
    lmp, estimate = plate_with_estimate(tmp_path, lammps_instance, f"{LAW} width_layers 5 fracture no",
                                        poisson=poisson, radius=0.05)
    symmetric, _ = finite_difference_lambda(lmp, lmp.get_natoms())
    assert 0.99 < estimate / symmetric < 1.002, (estimate, symmetric)


# ---------------------------------------------------------------- a crushing tube: ranks, restart

TUBE_STEPS, TUBE_RESTART_AT = 1200, 700


#: the coarse tube of tube_decks with width fibres, and with the twist plastic, the
#: trigger and the self-contact (the square tube's defaults) instead
TUBE_VARIANTS = {
    "width fibres": dict(width_layers=3, twist="elastic", self_contact=False, trigger=0.0),
    "twist plastic, self-contact": dict(width_layers=1, twist="plastic", self_contact=True, trigger=1.0),
}


def tube_decks(folder, steps: int, *, restart_at: int | None = None, variant: str = "width fibres"):
    """A coarse square tube (TUBE_VARIANTS) hit by an undamped wall at 10 m/s
    (its impacted end folds and yields within 1000 steps), run for `steps`; with
    `restart_at`, the same as a run to that step writing a restart file and its
    continuation. Returns the decks to run in order."""
    from demshell.impact_square import SquareTubeImpact, write_square_tube_case

    case = SquareTubeImpact(cell=4e-3, cell_along=4e-3, length=24e-3, wall_mass=0.2,
                            timestep=2.5e-7, timestep_fraction=None, **TUBE_VARIANTS[variant])
    files = write_square_tube_case(case, folder)
    text = files.deck.read_text()
    setup = text[:text.index("compute         ekin")].splitlines()
    setup = [line + " damping 0.0" if line.startswith("fix             wall") else line for line in setup]
    outputs = ["compute         bs all bond/local b11 b13",
               "compute         work all reduce sum c_bs[1] inputs local",
               "compute         strain all reduce max c_bs[2] inputs local",
               "thermo_style    custom step f_wall[3] c_work c_strain f_DEMSHELL_HISTORY_SYNC[2]",
               "thermo_modify   format float %.17g norm no",
               "thermo          100"]
    final = "write_dump      all custom final.dump id x y z vx vy vz modify sort id format float %.17g"
    if restart_at is None:
        files.deck.write_text("\n".join(setup + outputs + [f"run {steps}", final]) + "\n")
        return [files.deck]
    files.deck.write_text("\n".join(setup + outputs + [f"run {restart_at}", "write_restart half.restart"]) + "\n")
    keep = ("comm_modify", "neighbor", "neigh_modify", "timestep", "fix             integrate",
            "fix             poisson", "fix             wall")
    continued = folder / "continued.in"
    continued.write_text("\n".join(["read_restart    half.restart",
                                    "fix             normals all property/atom d2_normal 3 ghost yes",
                                    *[l for l in setup if l.startswith(keep)], *outputs,
                                    f"run {steps - restart_at}", final]) + "\n")
    return [files.deck, continued]


def run_decks(decks, ranks: int = 1):
    from demshell.runner import parse_thermo, run_lammps

    for deck in decks:
        rows = parse_thermo(run_lammps(deck, np=ranks, cwd=deck.parent).stdout)[-1]
    final = decks[-1].parent / "final.dump"
    return rows, np.loadtxt(final, skiprows=9)


@pytest.mark.mpi
@pytest.mark.parametrize("variant", TUBE_VARIANTS)
def test_crushing_tube_is_the_same_on_one_and_two_ranks(tmp_path, variant):
    """Every atom sums its bonds (and contacts) in its own order: with width fibres, or
    the twist plastic and self-contact, the trajectory of a crushing tube is the same bit
    for bit on 1 and 2 ranks."""
    serial_rows, serial = run_decks(tube_decks(tmp_path / "one", TUBE_STEPS, variant=variant))
    parallel_rows, parallel = run_decks(tube_decks(tmp_path / "two", TUBE_STEPS, variant=variant),
                                        ranks=2)
    assert serial_rows["c_work"][-1] > 1e-3          # it yields: over 1 mJ dissipated
    assert serial_rows["c_strain"][-1] > 0.01
    assert np.array_equal(serial, parallel)
    np.testing.assert_allclose(parallel_rows["c_work"], serial_rows["c_work"], rtol=1e-12)
    # the history fix's sum of the same, counted once over the ranks
    for rows in (serial_rows, parallel_rows):
        np.testing.assert_allclose(rows["f_DEMSHELL_HISTORY_SYNC[2]"], rows["c_work"], rtol=1e-12)


def test_restart_continues_the_crush_exactly(tmp_path):
    """A restart written in plastic flow (the M x N points and the in-plane slots in the
    history) continues the crush as the straight run goes on."""
    straight_rows, straight = run_decks(tube_decks(tmp_path / "straight", TUBE_STEPS))
    continued_rows, continued = run_decks(tube_decks(tmp_path / "restart", TUBE_STEPS,
                                                     restart_at=TUBE_RESTART_AT))
    assert straight_rows["c_work"][-1] > 1e-3
    np.testing.assert_allclose(continued, straight, rtol=1e-12, atol=1e-15)
    assert continued_rows["c_work"][-1] == pytest.approx(straight_rows["c_work"][-1], rel=1e-12)
