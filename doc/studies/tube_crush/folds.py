"""Folds of finished cylinder runs, robust to a uniform bulge: outward lobes of the ring-mean
radial displacement with a prominence of at least one wall thickness (scipy find_peaks),
on the final shape and on every shape dump (when each fold appeared, original height of
its crest). Usage: python folds.py results/NAME ..."""
import json, sys
from pathlib import Path
import numpy as np
from scipy.signal import find_peaks
from demshell.impact import read_dump_positions


def profile(path, na, nl, R):
    pos = read_dump_positions(path).reshape(nl, na, 3)
    return np.hypot(pos[..., 0], pos[..., 1]).mean(axis=1) - R


def folds(w, z0, h):
    padded = np.concatenate([[0.0], w, [0.0]])       # the ends count as troughs
    peaks, props = find_peaks(padded, prominence=h)
    return [(z0[p - 1], padded[p]) for p in peaks]


for folder in map(Path, sys.argv[1:]):
    rep = json.loads((folder / "report.json").read_text())
    cp = rep["case_parameters"]
    na, nl, h = cp["n_around"], cp["n_along"], cp["thickness"]
    R = 0.5 * (cp["outer_diameter"] - h)
    z0 = np.linspace(0, cp["length"], nl) * 1e3
    final = folds(profile(folder / "case" / "final.dump", na, nl, R), z0, h)
    dumps = sorted((folder / "case").glob("shape.*.dump"), key=lambda p: int(p.name.split(".")[1]))
    dt = rep["timestep_s"]
    first = {}
    for d in dumps:
        t = int(d.name.split(".")[1]) * dt * 1e3
        for z, a in folds(profile(d, na, nl, R), z0, h):
            key = round(z / 2)      # within 2 mm
            first.setdefault(key, t)
    times = [first.get(round(z / 2), float("nan")) for z, _ in final]
    print(f"{folder.name}: {rep['elements']} el ({na}x{nl}), bench folds {rep['folds']}, "
          f"prominent folds {len(final)}: " +
          ", ".join(f"z0 {z:.1f} mm (w {a*1e3:.2f} mm, from {t:.3f} ms)" for (z, a), t in zip(final, times)) +
          f"; F {rep['mean_force_N']:.0f} N, crush {rep['crush_mm']:.2f} mm, residual {rep['energy_residual']:+.4f}, "
          f"wall {rep['wall_time_s']:.0f} s")
