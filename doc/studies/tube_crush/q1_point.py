import numpy as np, math
from demshell.plastic_reference import *
mat = Ludwik()
R, h = 8.2e-3, 0.6e-3
strains = -np.concatenate([np.linspace(0, 0.004, 9)[1:], np.linspace(0.005, 0.10, 20)])
res = {m: uniaxial_path(m, strains, mat) for m in ("box", "j2")}
print("axial path, hoop stress free (sigma_y=0)")
print(" ex      | box: ey   sx(MPa) hoop-link-alpha  | J2: ey   sx(MPa) alpha  | dR/R box, J2")
for i in [3,7,9,12,16,20,27]:
    b, j = res["box"], res["j2"]
    print(f"{strains[i]:+.4f} | {b['ey'][i]:+.5f} {b['sx'][i]/1e6:7.1f} {b['state'][i][1]:.2e} | {j['ey'][i]:+.5f} {j['sx'][i]/1e6:7.1f} {j['state'][i][0]:.4f}")
print()
print("tangents and axisymmetric bifurcation (Hill comparison solid)")
print(" ex    model  Lxx/E  Lxy/E  Lyx/E  Lyy/E  Lhat/E  sigma_c(MPa) lambda_c(mm) sigma(6mm) sigma(3mm) flow")
import copy
for model in ("box","j2"):
    for i in [9, 12, 16, 20, 27]:
        ex = strains[i]; ey = res[model]['ey'][i]
        # rebuild the point at that state
        r = uniaxial_path(model, strains[:i+1], mat)
        L = tangent(model, r["point"], ex, ey)
        s, lam, lxx, lhat, at = axisymmetric_bifurcation(L, radius=R, thickness=h)
        print(f"{ex:+.3f} {model:4s} {L[0,0]/mat.E:6.4f} {L[0,1]/mat.E:6.4f} {L[1,0]/mat.E:6.4f} {L[1,1]/mat.E:6.4f} {lhat/mat.E:7.4f} {s/1e6:8.0f} {lam*1e3:8.2f} {at(6e-3)/1e6:8.0f} {at(3e-3)/1e6:8.0f} {abs(r['sx'][-1])/1e6:6.0f}")
