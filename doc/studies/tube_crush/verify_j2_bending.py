"""bond_response<J2, POISSON> (src/dem_shell_kernel.h) of one link in combined stretch and
bending with a transverse strain and curvature, against the Python J2 fibre integral.
Usage: python verify_j2_bending.py BEND  (BEND built from /tmp/j2h/bend.cpp, see notes)"""
import math, subprocess, sys
import numpy as np
sys.path.insert(0, "tests")
from test_j2 import FibrePoint, Ludwik, DX, H

exe = sys.argv[1]
mat = Ludwik()
e = np.linspace(0, 1, 21)[1:]
k = 40.0   # 1/m: outer fibre 0.012
path = ([(-0.01 * v, k * v, 0.0, k * v) for v in e[:10]] +                    # synclastic
        [(-0.005, k * 0.5, 0.003 * v, k * (0.5 - 2 * v)) for v in e[:10]] +     # then anticlastic
        [(-0.005 + 0.004 * v, k * (0.5 - v), 0.003, -k * 0.5) for v in e[:10]])  # unload/reverse
text = "\n".join(" ".join(repr(float(c)) for c in p) for p in path)
out = subprocess.run([exe, repr(mat.sigma_y), repr(mat.K), repr(mat.n)], input=text,
                     capture_output=True, text=True, check=True).stdout
got = np.array([[float(v) for v in l.split()] for l in out.splitlines()])
ref = FibrePoint(mat)
wn = wm = 0.0
for (ex, kx, ey, ky), g in zip(path, got):
    # the link's own measures as the kernel sees them
    exk, kxk = g[2] / 1e-3, g[3] / 1e-3
    n, m = ref.resultants(exk, ey, kxk, ky, DX * H)
    wn = max(wn, abs(g[0] - n) / max(abs(n), 1e-3 * mat.sigma_y * DX * H))
    wm = max(wm, abs(g[1] - m) / max(abs(m), 1e-3 * mat.sigma_y * DX * H * H))
print(f"worst N error {wn:.2e}, worst M error {wm:.2e} over {len(path)} increments; "
      f"last N {got[-1,0]:.4g} N, M {got[-1,1]:.4g} N m")
