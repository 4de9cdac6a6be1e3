"""Elastoplastic dem/shell bonds against closed-form and section-integral results.

A single bond is driven kinematically (atom 1 fixed, atom 2 placed and turned each
increment, `run 0` evaluates the bond once per increment as a time step would)."""

import math

import numpy as np
import pytest

from demshell import theory
from demshell.generate import ALUMINIUM_A6063_T6, ShellModel
from conftest import axis_angle_quat, make_case

E, SY, K, N = 69.7e9, 195e6, 142e6, 0.2          # A6063-T6 (Table 3)
D0, H, WIDTH = 1e-3, 0.6e-3, 1e-3
AREA = WIDTH * H
KB = E * WIDTH * H**3 / (12 * D0)
THETA_Y = 2 * SY * D0 / (E * H)


class DrivenBond:
    """One dem/shell bond along x whose far end is placed and rotated at will."""

    def __init__(self, lmp_factory, workdir, law: str, *, newton_bond: str = "off"):
        model = ShellModel(positions=np.array([[0.0, 0.0, 0.0], [D0, 0.0, 0.0]]),
                           normals=np.array([[0.0, 0.0, 1.0]] * 2), areas=np.full(2, D0 * WIDTH),
                           bonds=np.array([[0, 1]]), bond_widths=np.array([WIDTH]),
                           thickness=H, material=ALUMINIUM_A6063_T6, diameter=D0)
        deck = make_case(workdir, model)
        text = deck.read_text().replace(
            "bond_coeff      1 69700000000.0 0.3 0.0006 0.001",
            f"bond_coeff      1 69700000000.0 0.3 0.0006 0.001 {law}")
        assert law in text
        deck.write_text(text.replace("newton          on off", f"newton          on {newton_bond}"))
        self.lmp = lmp_factory()
        self.lmp.file(str(deck))
        self.lmp.command("compute bl all bond/local b1 b5 b7 b9 b11 b12 b13")
        self.lmp.command("run 0 post no")
        self.increment = 0

    def set(self, strain: float, rotation: float = 0.0) -> np.ndarray:
        """Place atom 2 at strain and bending rotation; returns b1 b5 b7 b9 b11 b12 b13
        (empty once broken)."""
        from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

        tag = self.lmp.numpy.extract_atom("id")
        j = int(np.nonzero(tag == 2)[0][0])
        self.lmp.numpy.extract_atom("x")[j] = [D0 * (1 + strain), 0.0, 0.0]
        self.lmp.numpy.extract_atom("quat")[j] = axis_angle_quat([0, 1, 0], rotation)
        # a new step number, so that compute bond/local is evaluated again
        self.increment += 1
        self.lmp.command(f"reset_timestep {self.increment}")
        self.lmp.command("run 0 post no")
        rows = self.lmp.numpy.extract_compute("bl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
        return np.array(rows).ravel() if rows is not None else np.zeros(0)


def ludwik_force(strain):
    return float(theory.ludwik_nominal_stress(strain, E=E, sigma_y=SY, K=K, n=N)[0]) * AREA


def test_ludwik_tension_to_fracture(tmp_path, lammps_instance):
    eps_f, step = 0.12, 1e-4
    bond = DrivenBond(lammps_instance, tmp_path, f"plastic ludwik {SY} {K} {N} fracture {eps_f}")
    worst, last_intact = 0.0, None
    for strain in np.arange(1, int(eps_f / step) + 20) * step:
        out = bond.set(strain)
        if out.size == 0 or out[2] == 0.0:
            assert last_intact is not None and last_intact < eps_f <= strain + 1e-12
            break
        last_intact = strain
        if E * strain > SY:
            worst = max(worst, abs(out[2] / ludwik_force(strain) - 1.0))
    else:
        pytest.fail("the bond never broke")
    print(f"largest relative force error from yield to fracture: {worst:.2e}")
    # the return's own error is below 1e-15 of the flow stress (its stated bound); the
    # rest is the rounding of the stored plastic strain, accumulated over the increments
    assert worst < 1e-12


def test_ludwik_unloading_is_elastic_with_slope_E(tmp_path, lammps_instance):
    bond = DrivenBond(lammps_instance, tmp_path, f"plastic ludwik {SY} {K} {N} fracture 0.2")
    for strain in np.linspace(1e-4, 0.02, 200):
        loaded = bond.set(strain)
    plastic = loaded[6]
    assert plastic > 0.01
    # true stress against true strain while unloading: slope exactly E
    points = []
    for strain in np.linspace(0.02, 0.0185, 6):
        out = bond.set(strain)
        points.append((math.log1p(strain), out[2] / AREA * (1 + strain)))
        assert out[6] == pytest.approx(plastic, rel=1e-12)   # no further plastic flow
    eps, sig = np.array(points).T
    slope = np.polyfit(eps, sig, 1)[0]
    assert slope == pytest.approx(E, rel=1e-6)



@pytest.mark.parametrize("law", [f"plastic ludwik {SY} {K} {N}", f"plastic perfect stress {SY}"])
def test_largest_fibre_strain_is_recorded_without_fracture(tmp_path, lammps_instance, law):
    """b12 holds the largest (u_n + |theta_b| h/2)/d0 reached, with 'fracture no' too."""
    bond = DrivenBond(lammps_instance, tmp_path, f"{law} fracture no")
    rotation = 2e-3
    for strain in (0.005, 0.01, 0.004):
        out = bond.set(strain, rotation)
    assert out[6] > 0.0                                   # it flowed plastically
    assert out[5] == pytest.approx(0.01 + rotation * H / (2 * D0), rel=1e-9)

@pytest.mark.parametrize("newton_bond", ["on", "off"])
def test_history_fix_sums_the_dissipated_work(tmp_path, lammps_instance, newton_bond):
    """f_DEMSHELL_HISTORY_SYNC[2] is the work the bonds have dissipated: b11 summed over
    the bonds, and for the perfect law stretched to 1 % sigma_y A d0 (eps - sigma_y/E),
    to the trapezoidal rule's error on the increment that crosses yield (below
    (E de)/2 de A d0, 2.5e-4 of it here); elastic unloading keeps it."""
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

    bond = DrivenBond(lammps_instance, tmp_path, f"plastic perfect stress {SY} fracture no",
                      newton_bond=newton_bond)

    def tallied():
        return bond.lmp.numpy.extract_fix("DEMSHELL_HISTORY_SYNC", LMP_STYLE_GLOBAL,
                                          LMP_TYPE_VECTOR, nrow=1)

    assert tallied() == 0.0                                # elastic so far: none
    for strain in np.arange(1, 101) * 1e-4:
        out = bond.set(strain)
    expected = SY * AREA * D0 * (0.01 - SY / E)
    assert tallied() == pytest.approx(out[4], rel=1e-14)
    assert tallied() == pytest.approx(expected, rel=3e-4)
    out = bond.set(0.009)                                  # unloading: elastic
    assert tallied() == pytest.approx(expected, rel=3e-4)
    assert tallied() == pytest.approx(out[4], rel=1e-14)


def test_perfect_plateau_and_moment_curvature(tmp_path, lammps_instance):
    bond = DrivenBond(lammps_instance, tmp_path, f"plastic perfect stress {SY} fracture 0.3")
    for strain in (0.5 * SY / E, 2 * SY / E, 0.01, 0.05):
        force = bond.set(strain)[2]
        assert force == pytest.approx(min(E * strain, SY) * AREA, rel=1e-9)
    bond.set(0.0)   # back to zero stress: the plastic strain stays
    bond2 = DrivenBond(lammps_instance, tmp_path / "bend", f"plastic perfect stress {SY} fracture 0.3")
    for ratio in (0.5, 1.0, 1.5, 2.0, 4.0, 10.0):
        moment = bond2.set(0.0, ratio * THETA_Y)[3]
        expected = theory.perfect_plastic_moment_ratio(ratio) * KB * THETA_Y
        assert moment == pytest.approx(float(expected), rel=0.01)
    # elastic unloading from the plastic state, then reloading yields at the old moment
    top = bond2.set(0.0, 10.0 * THETA_Y)[3]
    back = bond2.set(0.0, 9.0 * THETA_Y)[3]
    assert back == pytest.approx(top - KB * THETA_Y, rel=1e-9)
    again = bond2.set(0.0, 10.0 * THETA_Y)[3]
    assert again == pytest.approx(top, rel=1e-9)


def test_layered_bending_converges_to_the_section_integral(tmp_path, lammps_instance):
    """Gauss-Lobatto through the thickness against a 200-point Gauss-Legendre integral
    of the same fibre law, pure bending up to 20 kappa_y. The nearly stepped stress
    profile of deep plasticity converges slowly: 1 % needs 12 points."""
    ratios = np.linspace(0.1, 20.0, 120)
    reference = np.array([theory.ludwik_section_resultants(
        stretch=0.0, rotation=r * THETA_Y, d0=D0, thickness=H, width=WIDTH, E=E, sigma_y=SY,
        K=K, n=N)[1] for r in ratios])
    worst = {}
    for layers in (3, 5, 7, 9, 12, 16):
        bond = DrivenBond(lammps_instance, tmp_path / str(layers),
                          f"plastic ludwik {SY} {K} {N} layers {layers} fracture no")
        moments = np.array([bond.set(0.0, r * THETA_Y)[3] for r in ratios])
        errors = np.abs(moments / reference - 1.0)
        worst[layers] = errors.max()
        # elastic range: exact but for the true-strain law's departure from a polynomial
        assert errors[ratios < 1.0].max() < 1e-5
    print("layers : largest moment error up to 20 kappa_y")
    for layers, err in worst.items():
        print(f"{layers:6d} : {100 * err:.3f} %")
    assert worst[16] < worst[9] < worst[5] < worst[3]
    assert worst[12] < 0.01 and worst[16] < 0.01


def test_tension_and_bending_yield_earlier_together(tmp_path, lammps_instance):
    """Layered section: first yield where the outer fibre reaches the yield strain,
    eps_m + theta h/(2 d0) = expm1(sigma_y/E) (nominal), sooner than either load alone."""
    eps_y = SY / E
    step = 1.5 / 400
    path = np.arange(1, 401) / 400
    first = {}
    for name, (de, dth) in {"tension": (eps_y, 0.0), "bending": (0.0, THETA_Y),
                            "both": (0.6 * eps_y, 0.6 * THETA_Y)}.items():
        bond = DrivenBond(lammps_instance, tmp_path / name,
                          f"plastic ludwik {SY} {K} {N} layers 7 fracture no")
        for s in path * 1.5:
            out = bond.set(s * de, s * dth)
            if out[6] > 0.0:            # plastic strain appears: first yield
                first[name] = s
                break
    # nominal fibre strain at yield: expm1(eps_y) in tension, -expm1(-eps_y) in
    # compression (true strain is larger in magnitude there: bending yields on the
    # compressed face first); per unit s the outer fibre has eps_y, or 1.2 eps_y combined
    expected = {"tension": math.expm1(eps_y) / eps_y,
                "bending": -math.expm1(-eps_y) / eps_y,
                "both": math.expm1(eps_y) / (1.2 * eps_y)}
    for name, value in expected.items():
        assert value <= first[name] <= value + step, name
    assert first["both"] < min(first["tension"], first["bending"])


def _lobatto(n):
    """Gauss-Lobatto points on [-1/2, 1/2] and weights summing to 1."""
    from numpy.polynomial import legendre

    m = n - 1
    x = np.concatenate([[-1.0], np.sort(legendre.Legendre.basis(m).deriv().roots()), [1.0]])
    p = legendre.Legendre.basis(m)(x)
    return 0.5 * x, 1.0 / (m * (m + 1) * p * p)


class LudwikFibres:
    """Reference Ludwik fibres in extended precision (numpy.longdouble): each increment's
    radial return solved by bisection to the last bit, independently of the C++ return."""

    def __init__(self, n_fibres: int, n: float):
        self.z, self.w = _lobatto(n_fibres)
        self.n = np.longdouble(n)
        self.eps_p = np.zeros(n_fibres, dtype=np.longdouble)
        self.alpha = np.zeros(n_fibres, dtype=np.longdouble)

    def resultants(self, strain: float, rotation: float) -> tuple[float, float]:
        e, sy, k = np.longdouble(E), np.longdouble(SY), np.longdouble(K)
        eps = np.maximum((np.longdouble(strain) * D0 + self.z * H * np.longdouble(rotation)) / D0,
                         np.longdouble(-0.5))
        true = np.log1p(eps)
        sigma = np.empty_like(true)
        for i in range(len(true)):
            trial = e * (true[i] - self.eps_p[i])
            excess = abs(trial) - (sy + k * self.alpha[i] ** self.n)
            if excess > 1e-12 * sy:
                lo, hi = np.longdouble(0), excess / e
                for _ in range(200):
                    mid = 0.5 * (lo + hi)
                    g = abs(trial) - e * mid - sy - k * (self.alpha[i] + mid) ** self.n
                    lo, hi = (mid, hi) if g > 0 else (lo, mid)
                self.eps_p[i] += np.sign(trial) * lo
                self.alpha[i] += lo
            sigma[i] = e * (true[i] - self.eps_p[i]) / (1 + eps[i])
        normal = AREA * np.sum(self.w * sigma)
        moment = AREA * np.sum(self.w * sigma * self.z * H)
        return float(normal), float(moment)


@pytest.mark.parametrize("layers, exponent", [(5, N), (9, N), (5, 0.3)])
def test_ludwik_return_on_a_random_path_matches_an_extended_precision_reference(
        tmp_path, lammps_instance, layers, exponent):
    """The pow()-free return (1/n an integer: a polynomial in alpha^n; n = 0.3: the general
    iteration) on a random path of
    stretch and bending, loading, unloading, reversal and large jumps (the first yield of a
    virgin fibre among them): normal force and bending moment within 1e-13 of their
    largest magnitude of an independent long-double return solved by bisection (measured
    about 1e-15; each return's stated bound is 1e-15 of the flow stress)."""
    bond = DrivenBond(lammps_instance, tmp_path, f"plastic ludwik {SY} {K} {exponent} "
                                                 f"layers {layers} fracture no")
    reference = LudwikFibres(layers, exponent)
    rng = np.random.default_rng(7)
    strain, rotation, worst = 0.0, 0.0, [0.0, 0.0]
    scale = [0.0, 0.0]
    for step in range(300):
        jump = 10.0 if step % 50 == 0 else 1.0
        strain = float(np.clip(strain + jump * rng.normal(0.0, 4e-4), -0.05, 0.08))
        rotation = float(np.clip(rotation + jump * rng.normal(0.0, 1e-3), -0.1, 0.1))
        out = bond.set(strain, rotation)
        normal, moment = reference.resultants(out[0], out[1])
        for k, (measured, expected) in enumerate(((out[2], normal), (out[3], moment))):
            scale[k] = max(scale[k], abs(expected))
            worst[k] = max(worst[k], abs(measured - expected))
    assert reference.alpha.max() > 0.02          # well into plastic flow (yield strain 0.0028)
    print(f"largest deviation: force {worst[0] / scale[0]:.2e}, moment {worst[1] / scale[1]:.2e}")
    assert worst[0] <= 1e-13 * scale[0]
    assert worst[1] <= 1e-13 * scale[1]
