"""Where a crushed structure's bonds hold their elastic energy, spring by spring.

Usage (a finished scene case folder, e.g. results/square_tube/case):

    cp -r results/square_tube/case /tmp/springs && cd /tmp/springs
    # drop the shape dumps, then append to square_tube.in:
    #   compute bi all property/local batom1 batom2 btype
    #   compute bl all bond/local engpot b2 b3 b4 b6 b8 b10
    #   dump    bd all local 1 bonds.dump c_bi[*] c_bl[*]
    #   run     0
    mpirun -np 2 lmp -in square_tube.in        # with the venv's LD_LIBRARY_PATH and plugin path
    python doc/diagnostics/spring_energy.py /tmp/springs square_tube

The shear springs hold 1/2 k_s (s2^2 + s3^2) with k_s = 2 G width h / d0 (d0 from the data
file's positions), the twist spring 1/2 b8 b4 and the in-plane spring 1/2 b10 b6 - both
valid only while those springs are elastic (twist elastic, width_layers 1); the rest of
engpot is what the law's normal and bending fibres store.
"""

import re
import sys
from pathlib import Path

import numpy as np


def _section(lines, name):
    start = next(k for k, line in enumerate(lines) if line.strip().startswith(name)) + 2
    rows = []
    for line in lines[start:]:
        if not line.strip():
            break
        rows.append(line.split())
    return rows


def main(folder: Path, name: str) -> None:
    lines = (folder / f"{name}.data").read_text().splitlines()
    # bpm/sphere: id molecule type diameter density x y z
    position = {int(r[0]): np.array(r[5:8], float) for r in _section(lines, "Atoms")}
    coeff = {}
    for line in (folder / f"{name}.in").read_text().splitlines():
        m = re.match(r"bond_coeff\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)", line)
        if m:
            coeff[int(m[1])] = tuple(float(v) for v in m.groups()[1:])
    dump = (folder / "bonds.dump").read_text().splitlines()
    start = next(k for k, line in enumerate(dump) if line.startswith("ITEM: ENTRIES")) + 1
    table = np.array([[float(v) for v in line.split()] for line in dump[start:] if not line.startswith("ITEM")])
    a, b, kind = (table[:, c].astype(int) for c in range(3))
    energy, s2, s3, twist, inplane, twist_moment, inplane_moment = table[:, 3:10].T
    d0 = np.array([np.linalg.norm(position[p] - position[q]) for p, q in zip(a, b)])
    E, nu, h, width = (np.array([coeff[t][c] for t in kind]) for c in range(4))
    shear = 0.5 * E / (1 + nu) * width * h / d0 * (s2**2 + s3**2)
    parts = {"shear": shear, "twist": 0.5 * twist_moment * twist,
             "in-plane bending": 0.5 * inplane_moment * inplane}
    parts["normal and bending fibres"] = energy - sum(parts.values())
    total = energy.sum()
    print(f"{len(table)} bonds hold {total:.4g} J")
    for label, part in parts.items():
        print(f"  {label:26s} {part.sum():9.4g} J  {part.sum() / total:6.1%}")
    share = np.sort(energy)[::-1][: len(energy) // 20].sum() / total
    print(f"  the 5 % most loaded bonds hold {share:.1%}")


if __name__ == "__main__":
    main(Path(sys.argv[1]), sys.argv[2] if len(sys.argv) > 2 else "square_tube")
