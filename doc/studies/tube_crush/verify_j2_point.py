"""Verify the C++ J2 point (src/dem_shell_material.h, j2_return) against the Python
reference (demshell.plastic_reference.J2PlaneStress) and closed forms.
Usage: python verify_j2_point.py HARNESS   (HARNESS: /tmp/j2h/harness built from harness.cpp)"""
import math, subprocess, sys
import numpy as np
from demshell.plastic_reference import J2PlaneStress, Ludwik, uniaxial_path

harness = sys.argv[1]
mat = Ludwik()

def cpp(path, K=mat.K):
    text = "\n".join(f"{a!r} {b!r}" for a, b in path)
    out = subprocess.run([harness, repr(mat.sigma_y), repr(K), repr(mat.n)], input=text,
                         capture_output=True, text=True, check=True).stdout
    return np.array([[float(v) for v in line.split()] for line in out.splitlines()])

def py(path, m=mat):
    p = J2PlaneStress(m)
    return np.array([p.stress(e) for e in path]), p

worst = {}
# 1. uniaxial stress: hoop strain from the Python solution; C++ sx against the 1-D fibre
strains = -np.linspace(0, 0.2, 81)[1:]
u = uniaxial_path("j2", strains, mat)
path = [(math.log1p(a), math.log1p(b)) for a, b in zip(u["ex"], u["ey"])]
c = cpp(path)
worst["uniaxial: sx vs 1-D LUDWIK fibre"] = np.max(np.abs(c[:, 0] - c[:, 6]) / np.abs(c[:, 6]))
worst["uniaxial: |sy|/|sx|"] = np.max(np.abs(c[:, 1]) / np.abs(c[:, 0]))
worst["uniaxial: alpha vs |ep_x|"] = np.max(np.abs(c[:, 4] - np.abs(c[:, 2])) / np.abs(c[:, 4]).max())
worst["uniaxial: ep_y / ep_x + 1/2"] = np.max(np.abs(c[-10:, 3] / c[-10:, 2] + 0.5))
# 2. equal biaxial: sx = sy = flow(alpha), closed form: with eps = e, sbar = s, alpha = 2 |ep|
e = np.linspace(0, 0.1, 41)[1:]
path = [(math.log1p(-v), math.log1p(-v)) for v in e]
c = cpp(path)
alpha = c[:, 4]
flow = mat.sigma_y + mat.K * alpha**mat.n
worst["equibiaxial: sx - sy"] = np.max(np.abs(c[:, 0] - c[:, 1]) / np.abs(c[:, 0]))
yielded = alpha > 0
worst["equibiaxial: |sx| vs flow(alpha)"] = np.max(np.abs(np.abs(c[yielded, 0]) - flow[yielded]) / flow[yielded])
worst["equibiaxial: alpha vs 2|ep_x|"] = np.max(np.abs(alpha - 2 * np.abs(c[:, 2])))
# 3. plane strain (ey = 0) and a non-proportional path (axial compression, then hoop
#    tension at fixed axial strain): against the Python return mapping
for name, path in (
        ("plane strain", [(math.log1p(-v), 0.0) for v in e]),
        ("non-proportional", [(math.log1p(-v), 0.0) for v in e[:20]] +
         [(math.log1p(-e[19]), math.log1p(v)) for v in np.linspace(0, 0.05, 21)[1:]] +
         [(math.log1p(-e[19] + v), math.log1p(0.05)) for v in np.linspace(0, 0.01, 11)[1:]])):
    c = cpp(path)
    p, _ = py(path)
    scale = np.abs(p).max()
    worst[f"{name}: C++ vs Python sx, sy (of max |s|)"] = np.max(np.abs(c[:, :2] - p)) / scale
# 4. elastic-perfectly plastic (K = 0): sbar stays at sigma_y
path = [(math.log1p(-v), math.log1p(0.3 * v)) for v in e]
c = cpp(path, K=0.0)
sbar = np.sqrt(c[:, 0]**2 - c[:, 0] * c[:, 1] + c[:, 1]**2)
yielded = c[:, 4] > 0
worst["K = 0: sbar vs sigma_y"] = np.max(np.abs(sbar[yielded] - mat.sigma_y)) / mat.sigma_y
for k, v in worst.items():
    print(f"{k:50s} {v:.2e}")
