"""Axisymmetric wrinkle on the lattice: the discrete second difference of ring spacing d
turns k^2 into k_eff^2 = (2/d)^2 sin^2(k d/2) <= 4/d^2, so the shortest wave the lattice
carries has k_eff = 2/d. sigma(k_eff) = h^2 Lxx k_eff^2/12 + Lhat/(R^2 k_eff^2) (tangent
moduli of demshell.plastic_reference at each strain). Prints, per axial ring spacing, the
lowest wrinkle stress the lattice can carry and the flow stress at that strain."""
import math
import numpy as np
from demshell.plastic_reference import Ludwik, uniaxial_path, tangent

mat = Ludwik(); R, h = 8.2e-3, 0.6e-3
strains = -np.array([0.005, 0.01, 0.025, 0.045, 0.1])
meshes = {"2652 (39x68)": 100/67, "4732 (52x91)": 100/90, "26x102": 100/101,
          "39x135, 10530 (78x135)": 100/134, "21008 (~112x188)": 100/187}
for model in ("box", "j2"):
    print(model)
    print("  strain  flow(MPa) " + " ".join(f"{k:>22s}" for k in meshes))
    for i, ex in enumerate(strains):
        path = np.linspace(0, ex, 40)[1:]
        r = uniaxial_path(model, path, mat)
        L = tangent(model, r["point"], ex, r["ey"][-1])
        lxx = L[0, 0]; lhat = L[1, 1] - L[1, 0] * L[0, 1] / lxx
        row = []
        for d in meshes.values():
            kmax = 2 / (d * 1e-3)    # d in mm
            # minimum over the lattice's waves: k_eff in (0, 2/d]
            kc = (12 * lhat / (lxx * h * h * R * R)) ** 0.25
            k = min(kc, kmax)
            row.append(h * h * lxx * k * k / 12 + lhat / (R * R * k * k))
        print(f"  {ex:+.3f} {abs(r['sx'][-1])/1e6:8.0f}   " + " ".join(f"{s/1e6:22.0f}" for s in row))
