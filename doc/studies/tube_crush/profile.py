"""Radial profile of a finished cylinder run: original ring height, final height, mean
radial displacement; prints a compact table and the local axial strain per fold."""
import json, sys
from pathlib import Path
import numpy as np
from demshell.impact import read_dump_positions

for folder in sys.argv[1:]:
    rep = json.loads((Path(folder) / "report.json").read_text())
    cp = rep["case_parameters"]
    na, nl = cp["n_around"], cp["n_along"]
    pos = read_dump_positions(Path(folder) / "case" / "final.dump").reshape(nl, na, 3)
    R = 0.5 * (cp["outer_diameter"] - cp["thickness"])
    z0 = np.linspace(0, cp["length"], nl)
    rad = np.hypot(pos[..., 0], pos[..., 1])
    w = rad.mean(axis=1) - R
    spread = rad.std(axis=1)        # non-axisymmetry
    zf = pos[..., 2].mean(axis=1)
    print(f"{folder}: {rep['elements']} el, folds {rep['folds']}, F {rep['mean_force_N']:.0f} N, crush {rep['crush_mm']:.2f} mm, res {rep['energy_residual']:+.4f}")
    step = max(nl // 34, 1)
    print("  z0(mm) z(mm)  w(mm)  sd(mm)")
    for j in range(0, nl, step):
        print(f"  {z0[j]*1e3:6.1f} {zf[j]*1e3:6.1f} {w[j]*1e3:+6.3f} {spread[j]*1e3:6.3f}")
