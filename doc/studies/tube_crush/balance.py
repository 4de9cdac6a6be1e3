"""Rank balance of the tube crush on 2 ranks (README, Rank balance of the tube): the first
STEPS steps (default 8000: 0.19 ms, one fold formed, the second forming) of the default
tube's deck without its dumps, for five decompositions, each run twice, interleaved; the
LAMMPS timing breakdown of each into OUT/balance.json and one line per run on screen.
Loop times of runs one after another compare only on a quiet machine; run two variants
side by side (both see the same load) to compare their cost on a shared one.

    python doc/studies/tube_crush/balance.py OUT [STEPS [VARIANT,...]]
"""
import json
import re
import sys
from pathlib import Path

from demshell.runner import run_lammps
from demshell.scenes import CylinderImpact, write_cylinder_case

SHIFT = "fix             bal all balance 500 1.02 shift z 20 1.02"
RCB = "comm_style      tiled\nfix             bal all balance 1000 1.02 rcb weight time 1.0"
VARIANTS = {
    "z_slabs": lambda deck: deck,                             # LAMMPS' choice for 2 ranks: 1 x 1 x 2
    "x_slabs": lambda deck: deck.replace("read_data", "processors      * 1 1\nread_data", 1),
    "z_shift_count": lambda deck: deck.replace(
        "fix             integrate", SHIFT + "\nfix             integrate", 1),
    "z_shift_time": lambda deck: deck.replace(
        "fix             integrate", SHIFT + " weight time 1.0\nfix             integrate", 1),
    # recursive bisection leaves the coordinates alone (shift moves them by an ulp)
    "rcb_time": lambda deck: deck.replace(
        "fix             integrate", RCB + "\nfix             integrate", 1),
}

if len(sys.argv) not in (2, 3, 4):
    sys.exit(__doc__)
if len(sys.argv) == 4:
    VARIANTS = {name: VARIANTS[name] for name in sys.argv[3].split(",")}
out = Path(sys.argv[1])
steps = int(sys.argv[2]) if len(sys.argv) >= 3 else 8000
files = write_cylinder_case(CylinderImpact(rank_balance=False), out / "case")
deck = files.deck.read_text()
if "processors" in deck or "read_data" not in deck:
    sys.exit(f"{files.deck}: expected a read_data line and no processors command")
deck = re.sub(r"^dump.*\n", "", deck, flags=re.M)
deck = re.sub(r"^write_dump.*\n", "", deck, flags=re.M)
deck = re.sub(r"^run\s+\d+", f"run             {steps}", deck, flags=re.M)
rows = []
for repeat in (1, 2):
    for name, variant in VARIANTS.items():
        folder = out / f"{name}_{repeat}"
        folder.mkdir(parents=True, exist_ok=True)
        (folder / files.data.name).write_bytes(files.data.read_bytes())
        (folder / files.deck.name).write_text(variant(deck))
        text = run_lammps(folder / files.deck.name, np=2, cwd=folder, log=folder / "log.lammps").stdout
        table = {m.group(1): [float(x) if x.strip() else None for x in m.group(2).split("|")]
                 for m in re.finditer(r"^(Bond|Comm|Modify|Output|Other|Neigh)\s*\|(.*)$", text, flags=re.M)}
        row = {"variant": name, "repeat": repeat,
               "grid": re.findall(r"(\d+ by \d+ by \d+) MPI processor grid", text)[-1],
               "loop_s": float(re.search(r"Loop time of ([\d.]+)", text).group(1)), "table": table,
               "nlocal": re.search(r"Nlocal:\s+(\S+) ave\s+(\S+) max\s+(\S+) min", text).groups(),
               "nghost": re.search(r"Nghost:\s+(\S+) ave\s+(\S+) max\s+(\S+) min", text).groups()}
        rows.append(row)
        bond = table["Bond"]
        print(f"{name} #{repeat} {row['grid']}: loop {row['loop_s']:.1f} s, Bond {bond[0]:.2f}/{bond[1]:.2f}/"
              f"{bond[2]:.2f} (spread {(bond[2] - bond[0]) / bond[1]:.1%}), Comm {table['Comm'][4]:.1f} % of "
              f"the loop, atoms {row['nlocal'][2]}-{row['nlocal'][1]}, ghosts {row['nghost'][2]}-{row['nghost'][1]}",
              flush=True)
(out / "balance.json").write_text(json.dumps(rows, indent=2) + "\n")
