"""`plastic ludwik ... twist plastic`: the twist moment from Ludwik shear points through the
thickness (von Mises in pure shear, sqrt3 |tau| = sigma_y + K alpha^n), so that plate
twisting yields (the square-tube study: elastic twist springs held 72 % of the energy a
crushed tube still stores).

A single bond along x (normal z) is turned about its own axis, `run 0` evaluating it once
per increment (test_inplane_fibres.DrivenBond)."""

import numpy as np
import pytest

from test_inplane_fibres import D0, E, H, LAW, SY, WIDTH, DrivenBond, lobatto

G = E / 2.6                                   # nu 0.3
KT = G * WIDTH * H**3 / (6 * D0)              # the twist spring
THETA_Y = SY / np.sqrt(3) * D0 / (G * H)      # the surface points reach tau_y = sigma_y / sqrt3
K, N = 142e6, 0.2


def shear_points_moment(theta, points, *, hardening_K=K):
    """Twist moment of `points` Lobatto shear points loaded monotonically to theta: at each
    depth the Ludwik curve in s = sqrt3 tau, e = gamma / sqrt3 with modulus 3 G, solved by
    bisection (independent of the plugin's return)."""
    z, w = lobatto(points)
    z = z * H
    e = np.abs(2.0 * z * theta / (np.sqrt(3.0) * D0))
    s = np.empty_like(e)
    for i, ei in enumerate(e):
        if 3 * G * ei <= SY:
            s[i] = 3 * G * ei
            continue
        lo, hi = 0.0, ei            # plastic strain alpha: 3 G (e - alpha) = SY + K alpha^n
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if 3 * G * (ei - mid) > SY + hardening_K * mid**N:
                lo = mid
            else:
                hi = mid
        s[i] = 3 * G * (ei - 0.5 * (lo + hi))
    tau = np.sign(z * theta) * s / np.sqrt(3.0)
    return float(np.sum(w * tau * z)) * WIDTH * H


def test_elastic_twist_is_the_spring(tmp_path, lammps_instance):
    """Below first yield the shear points give the twist spring's moment and energy (the
    Lobatto rule integrates z^2 exactly)."""
    points = DrivenBond(lammps_instance, tmp_path / "a", f"{LAW} twist plastic fracture no")
    spring = DrivenBond(lammps_instance, tmp_path / "b", f"{LAW} fracture no")
    for theta in (0.2 * THETA_Y, -0.7 * THETA_Y, 0.99 * THETA_Y):
        a, b = points.set(twist=theta), spring.set(twist=theta)
        assert a["twist"] == pytest.approx(theta, rel=1e-12)
        assert a["twist_moment"] == pytest.approx(KT * theta, rel=1e-12)
        assert a["twist_moment"] == pytest.approx(b["twist_moment"], rel=1e-12)
        assert a["energy"] == pytest.approx(b["energy"], rel=1e-12)
        assert a["dissipated"] == pytest.approx(0.0, abs=1e-9 * a["energy"])


@pytest.mark.parametrize("points", [5, 9])
def test_plastic_twist_is_the_shear_point_sum(tmp_path, lammps_instance, points):
    """Twist to 50 times the first-yield rotation (0.84 rad): the moment is the Lobatto sum of the
    Ludwik shear points (to 1e-9); without hardening it tends to the rule's fully plastic
    moment tau_y db h^2 sum w |z|/h, 1.5 times the first-yield moment for the exact section."""
    law = f"plastic ludwik {SY} {K} {N} layers {points} twist plastic fracture no"
    bond = DrivenBond(lammps_instance, tmp_path / "hard", law)
    for factor in (0.5, 1.5, 3.0, 10.0, 50.0):
        out = bond.set(twist=factor * THETA_Y)
        assert out["twist_moment"] == pytest.approx(shear_points_moment(out["twist"], points), rel=1e-9)
        if factor > 1:
            assert out["dissipated"] > 0.0
    z, w = lobatto(points)
    fully_plastic = SY / np.sqrt(3) * WIDTH * H**2 * float(np.sum(w * np.abs(z)))
    perfect = DrivenBond(lammps_instance, tmp_path / "perfect",
                         f"plastic ludwik {SY} 0 {N} layers {points} twist plastic fracture no")
    for factor in (3.0, 10.0, 50.0):
        out = perfect.set(twist=factor * THETA_Y)
        assert out["twist_moment"] == pytest.approx(shear_points_moment(out["twist"], points, hardening_K=0.0),
                                                    rel=1e-9)
        assert out["twist_moment"] <= fully_plastic * (1 + 1e-12)
    # every point off the mid-plane has yielded at 50 theta_y (9 points: from 6.04 theta_y)
    assert out["twist_moment"] == pytest.approx(fully_plastic, rel=1e-12)
    first_yield = KT * THETA_Y
    print(f"{points} points: fully plastic / first yield {fully_plastic / first_yield:.4f} (exact section 1.5)")
    assert 1.35 < fully_plastic / first_yield < 1.5


def test_twist_unloads_with_the_spring_and_the_energy_closes(tmp_path, lammps_instance):
    """Twisting to 10 theta_y, back through zero to -4 theta_y and again: unloading is
    elastic with slope k_t, the reversed load yields again (isotropic hardening: at a
    higher stress than the first yield), and the work put in is the stored energy plus
    the dissipated work at every increment (the kernel's trapezoidal work, to round-off)."""
    bond = DrivenBond(lammps_instance, tmp_path, f"{LAW} twist plastic fracture no")
    path = np.concatenate([np.linspace(0, 10, 101), np.linspace(10, -4, 141)[1:],
                           np.linspace(-4, 6, 101)[1:]]) * THETA_Y
    work, last_m, last_t, rows = 0.0, 0.0, 0.0, []
    for t in path:
        out = bond.set(twist=t)
        work += 0.5 * (last_m + out["twist_moment"]) * (out["twist"] - last_t)
        last_m, last_t = out["twist_moment"], out["twist"]
        rows.append(out)
        assert out["energy"] + out["dissipated"] == pytest.approx(work, rel=1e-9, abs=1e-12 * KT * THETA_Y**2)
    moments = np.array([r["twist_moment"] for r in rows])
    twists = np.array([r["twist"] for r in rows])
    first = np.diff(moments[100:103]) / np.diff(twists[100:103])    # just after the reversal
    assert first == pytest.approx([KT, KT], rel=1e-9)
    assert moments[240] < -KT * THETA_Y                            # reversed flow, hardened
    assert rows[-1]["dissipated"] > rows[100]["dissipated"] > 0.0


def shear_points_path(thetas, points):
    """Twist moments along a path of rotations, each Lobatto shear point integrated on its
    own in s = sqrt3 tau, e = gamma / sqrt3 (radial return of the Ludwik curve by
    bisection, isotropic hardening in alpha = sum |d e_p|): independent of the plugin's
    returns and of its elastic range in closed form."""
    z, w = lobatto(points)
    z = z * H
    eps_p, alpha = np.zeros_like(z), np.zeros_like(z)
    moments = []
    for theta in thetas:
        e = 2.0 * z * theta / (np.sqrt(3.0) * D0)
        s = 3 * G * (e - eps_p)
        for i in np.flatnonzero(np.abs(s) > SY + K * alpha**N):
            lo, hi = 0.0, abs(e[i] - eps_p[i])     # the increment d: 3 G (|trial| / 3G - d) = flow(alpha + d)
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if 3 * G * (abs(e[i] - eps_p[i]) - mid) > SY + K * (alpha[i] + mid)**N:
                    lo = mid
                else:
                    hi = mid
            d = 0.5 * (lo + hi)
            eps_p[i] += np.sign(s[i]) * d
            alpha[i] += d
            s[i] = 3 * G * (e[i] - eps_p[i])
        moments.append(float(np.sum(w * s / np.sqrt(3.0) * z)) * WIDTH * H)
    return np.array(moments)


@pytest.mark.parametrize("points", [5, 9])
def test_twist_cycle_is_the_shear_point_integration(tmp_path, lammps_instance, points):
    """A cycle with elastic unloading, reversed flow and reloading past the old peak, and
    small oscillations inside the elastic range after it: every moment is the independent
    integration's (the plugin's elastic range in closed form after a full evaluation, its
    returns outside it)."""
    law = f"plastic ludwik {SY} {K} {N} layers {points} twist plastic fracture no"
    bond = DrivenBond(lammps_instance, tmp_path, law)
    path = np.concatenate([np.linspace(0, 8, 41), np.linspace(8, -5, 66)[1:],
                           np.linspace(-5, 12, 86)[1:], 11.9 - 0.5 * (1 - np.cos(np.linspace(0, 6 * np.pi, 61)))])
    thetas, moments = [], []
    for t in path * THETA_Y:
        out = bond.set(twist=t)
        thetas.append(out["twist"])
        moments.append(out["twist_moment"])
    expected = shear_points_path(thetas, points)
    assert np.array(moments) == pytest.approx(expected, rel=1e-9, abs=1e-9 * KT * THETA_Y)
    # the oscillations after the last peak stay elastic: slope k_t throughout
    tail = np.diff(moments[-61:]) / np.diff(thetas[-61:])
    assert tail == pytest.approx(np.full(60, KT), rel=1e-9)


def test_twist_keyword_text_and_bad_input(tmp_path, lammps_instance):
    """write_coeff / restarts carry the option; a bad value names itself."""
    bond = DrivenBond(lammps_instance, tmp_path / "ok", f"{LAW} width_layers 3 twist plastic fracture no")
    bond.lmp.command(f"write_coeff {tmp_path / 'coeff.txt'}")
    assert "width_layers 3 twist plastic" in (tmp_path / "coeff.txt").read_text()
    with pytest.raises(Exception, match="twist 'sideways': expected 'elastic'"):
        DrivenBond(lammps_instance, tmp_path / "bad", f"{LAW} twist sideways fracture no")
    with pytest.raises(Exception, match="'twist' applies to 'plastic ludwik' only"):
        DrivenBond(lammps_instance, tmp_path / "j2", f"plastic j2 {SY} {K} {N} twist plastic fracture no")


@pytest.mark.parametrize("options, message", [
    ({"twist": "yes"}, "twist = 'yes': expected 'elastic'"),
    ({"twist": "plastic", "law": "j2"}, "twist = 'plastic' applies to law 'ludwik' only, not 'j2'"),
])
def test_scenes_refuse_bad_twist(options, message):
    from demshell.impact_square import SquareTubeImpact

    with pytest.raises(ValueError, match=message):
        SquareTubeImpact(**options)


def test_scene_deck_carries_the_option(tmp_path):
    from demshell.impact_square import SquareTubeImpact, write_square_tube_case

    # the square tube's default since session 15; the paper's spring on request
    files = write_square_tube_case(SquareTubeImpact(cell=4e-3, cell_along=4e-3, length=24e-3), tmp_path / "a")
    assert "layers 9 twist plastic fracture no" in files.deck.read_text()
    files = write_square_tube_case(SquareTubeImpact(cell=4e-3, cell_along=4e-3, length=24e-3, twist="elastic"),
                                   tmp_path / "b")
    assert "layers 9 fracture no" in files.deck.read_text()
