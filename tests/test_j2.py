"""Prototype `plastic j2` (plane-stress von Mises per fibre, coupled to the transverse
strain of fix dem/shell/poisson) on a plate driven by an affine strain and curvature
field: every link then has the same strains as the material point, and each link's
normal force and moment must be the through-thickness integral of the J2 point's
stress (demshell.plastic_reference.J2PlaneStress, a separate Python return mapping).
Uniaxial stress must give the 1-D Ludwik law; elastic states the plane-stress coupling
of `plastic ludwik`/elastic types (same formulas)."""

import math

import numpy as np
import pytest

from demshell.generate import ALUMINIUM_A6063_T6, plate
from demshell.plastic_reference import J2PlaneStress, Ludwik, uniaxial_path
from conftest import make_case

E, NU, SY, K, N = 69.7e9, 0.3, 195e6, 142e6, 0.2
H, DX = 0.6e-3, 1e-3
LAYERS = 9


def lobatto(n):
    """Gauss-Lobatto points on [-1/2, 1/2] and weights summing to 1."""
    from numpy.polynomial import legendre

    m = n - 1
    interior = np.sort(legendre.Legendre.basis(m).deriv().roots())
    x = np.concatenate([[-1.0], interior, [1.0]])
    p = legendre.Legendre.basis(m)(x)
    return 0.5 * x, 1.0 / (m * (m + 1) * p * p)


class DrivenPlate:
    """A 3 x 3 plate whose nodes are placed on an affine strain (ex, ey) and turned by
    an affine curvature field (kx, ky); `run 0` evaluates the bonds once per increment."""

    def __init__(self, lmp_factory, workdir, law):
        model = plate(nx=3, ny=3, dx=DX, thickness=H, material=ALUMINIUM_A6063_T6)
        self.x0 = model.positions.copy()
        deck = make_case(workdir, model, run_block="fix poisson all dem/shell/poisson\n")
        text = deck.read_text()
        lines = [line + f" {law}" if line.startswith("bond_coeff") else line
                 for line in text.splitlines()]
        deck.write_text("\n".join(lines) + "\n")
        self.lmp = lmp_factory()
        self.lmp.file(str(deck))
        self.lmp.command("compute bl all bond/local b1 b5 b7 b9")
        self.lmp.command("compute pl all property/local batom1 batom2")
        self.lmp.command("run 0 post no")
        self.step = 0

    def set(self, ex, ey):
        """Normal forces (tension > 0) of the interior x-link 5-6 and y-link 5-8, from the
        forces on atoms 6 and 8: with no rotation there is no shear, and the other links
        at these atoms pull along the edge, in equal and opposite pairs. (compute
        bond/local is no help: single() evaluates a bond without the Poisson coupling.)"""
        ids = self.lmp.numpy.extract_atom("id")
        x = self.lmp.numpy.extract_atom("x")
        for row, tag in enumerate(ids):
            p = self.x0[tag - 1]
            x[row] = [p[0] * (1 + ex), p[1] * (1 + ey), 0.0]
        self.step += 1
        self.lmp.command(f"reset_timestep {self.step}")
        self.lmp.command("run 0 post no")
        ids = self.lmp.numpy.extract_atom("id")
        f = self.lmp.numpy.extract_atom("f")
        row = {int(t): k for k, t in enumerate(ids)}
        return -f[row[6]][0], -f[row[8]][1]


class FibrePoint:
    """The Python reference: LAYERS J2 points through the thickness of one link."""

    def __init__(self, mat):
        self.z, self.w = lobatto(LAYERS)
        self.points = [J2PlaneStress(mat) for _ in self.z]

    def resultants(self, ex, ey, kx, ky, area):
        n = m = 0.0
        for z, w, p in zip(self.z * H, self.w, self.points):
            a, b = ex + z * kx, ey + z * ky
            sx = p.stress([math.log1p(a), math.log1p(b)])[0] / (1 + a)
            n += w * sx
            m += w * sx * z
        return n * area, m * area


def drive(lmp_factory, workdir, path, mat=Ludwik()):
    """Largest difference of the x- and y-links' normal forces from the reference along
    `path` of (ex, ey), relative to the larger of the force and 1e-3 of the yield force;
    and the forces (x-link, reference, y-link, reference) at each increment."""
    driven = DrivenPlate(lmp_factory, workdir, f"plastic j2 {mat.sigma_y!r} {mat.K!r} {mat.n!r} "
                                              f"layers {LAYERS} fracture no")
    ref_x, ref_y = FibrePoint(mat), FibrePoint(mat)
    area = DX * H
    worst = 0.0
    records = []
    for ex, ey in path:
        nx, ny = driven.set(ex, ey)
        rx, _ = ref_x.resultants(ex, ey, 0.0, 0.0, area)
        ry, _ = ref_y.resultants(ey, ex, 0.0, 0.0, area)
        for got, ref in ((nx, rx), (ny, ry)):
            worst = max(worst, abs(got - ref) / max(abs(ref), 1e-3 * mat.sigma_y * area))
        records.append((nx, rx, ny, ry))
    return worst, np.array(records)


def test_uniaxial_stress_is_the_ludwik_fibre(tmp_path, lammps_instance):
    mat = Ludwik()
    strains = -np.linspace(0, 0.08, 33)[1:]
    u = uniaxial_path("j2", strains, mat)
    worst, rec = drive(lammps_instance, tmp_path, list(zip(u["ex"], u["ey"])), mat)
    assert worst < 1e-9
    # the x-link's force is the 1-D Ludwik law's, the y-link's is zero
    from demshell import theory

    ludwik = np.array([float(theory.ludwik_nominal_stress(-e, E=E, sigma_y=SY, K=K, n=N)[0])
                       for e in -strains]) * DX * H
    assert np.max(np.abs(rec[:, 0] - ludwik) / np.abs(ludwik)) < 1e-9
    assert np.max(np.abs(rec[:, 2])) < 1e-9 * np.abs(ludwik).max()


@pytest.mark.parametrize("name", ["equibiaxial", "plane_strain", "non_proportional"])
def test_paths_against_the_reference(tmp_path, lammps_instance, name):
    e = np.linspace(0, 0.04, 21)[1:]
    paths = {
        "equibiaxial": [(-v, -v) for v in e],
        "plane_strain": [(-v, 0.0) for v in e],
        # axial compression, then transverse stretch at fixed axial strain, then unloading
        "non_proportional": [(-v, 0.0) for v in e[:10]] + [(-e[9], v) for v in e[:10]] +
                            [(-e[9] + v, e[9]) for v in e[:5] / 4],
    }
    worst, _ = drive(lammps_instance, tmp_path, paths[name])
    assert worst < 1e-9


def test_elastic_range_is_the_plane_stress_coupling(tmp_path, lammps_instance):
    """Below yield `plastic j2` gives sigma_x = E/(1-nu^2) (eps_x + nu eps_y) in true
    strain, nominal force sigma_x / (1 + eps_x) A."""
    big = Ludwik(sigma_y=1e12)
    path = [(1e-4, -3e-5), (-2e-4, 1e-4)]
    _, rec = drive(lammps_instance, tmp_path, path, big)
    c = E / (1 - NU**2) * DX * H
    for (ex, ey), r in zip(path, rec):
        expected = c * (math.log1p(ex) + NU * math.log1p(ey)) / (1 + ex)
        assert abs(r[0] - expected) / abs(expected) < 1e-9
