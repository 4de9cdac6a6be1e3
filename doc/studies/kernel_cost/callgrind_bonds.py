"""Instructions per bond-step of the bond compute, counted by callgrind, for the
`demshell perf` variants on the 100 x 100 plate (the same decks, see demshell.cost).

    .venv/bin/python doc/studies/kernel_cost/callgrind_bonds.py OUT.json \
        [--plugin DIR] [--variants LABEL ...] [--steps 10 30] [--workdir DIR]

Each variant's deck is written twice, with the two timed-run lengths of --steps, and run
serially under `valgrind --tool=callgrind`, collecting only inside the bond style's
compute() (--toggle-collect: its inclusive instructions, the Poisson schedule's passes
with it). The difference of the two runs' counts over bonds x (difference of steps) is
the cost of one bond-step in that motion: set-up, warm-up and the yield-check steps
cancel. --plugin: the folder holding the demshellplugin.so to load (default: the one the
environment's LAMMPS loads); build it unstripped, e.g. the CMake build folder's copy.
--workdir keeps the decks and callgrind files (a run whose file is there is not repeated).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import tempfile
from pathlib import Path

from demshell import cost
from demshell.runner import _wheel_lammps

# the exact names: a pattern would also match the lambdas inside compute(), and every match
# toggles collection (the Poisson schedule calls the second pass through one)
COMPUTE = {"dem/shell": "LAMMPS_NS::BondDEMShell::compute(int, int)",
           "bpm/rotational": "LAMMPS_NS::BondBPMRotational::compute(int, int)",
           "harmonic": "LAMMPS_NS::BondHarmonic::compute(int, int)"}


def instructions(deck: Path, style: str, plugin: str | None) -> int:
    binary, extra = _wheel_lammps()
    env = dict(os.environ)
    for name, value in extra.items():
        env[name] = ":".join(filter(None, [value, env.get(name, "")]))
    if plugin:
        env["LAMMPS_PLUGIN_PATH"] = plugin
    out = deck.with_suffix(".callgrind")
    if out.exists() and re.search(r"^summary:\s+\d+", out.read_text(), re.MULTILINE):
        return int(re.search(r"^summary:\s+(\d+)", out.read_text(), re.MULTILINE).group(1))
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                    f"--toggle-collect={COMPUTE[style]}", binary, "-in", deck.name, "-log",
                    "none", "-screen", "none"], cwd=deck.parent, env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    summary = re.search(r"^summary:\s+(\d+)", out.read_text(), re.MULTILINE)
    return int(summary.group(1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--plugin", help="folder with the demshellplugin.so to load")
    parser.add_argument("--variants", nargs="+", help="labels (default: every variant)")
    parser.add_argument("--steps", type=int, nargs=2, default=(10, 30))
    parser.add_argument("--size", type=int, default=100)
    parser.add_argument("--workdir", type=Path, help="keep decks and callgrind files here")
    args = parser.parse_args()
    variants = tuple(v for v in cost.VARIANTS if v.integrator == cost._default_integrator(v.style)
                     and (not args.variants or v.label in args.variants))
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        counts = {}
        root = args.workdir or Path(tmp)
        for steps in args.steps:
            decks, info = cost._write_decks(args.size, root / f"s{steps}", variants, steps)
            for v in variants:
                counts[v, steps] = instructions(decks[v], v.style, args.plugin)
        lo, hi = args.steps
        for v in variants:
            per = (counts[v, hi] - counts[v, lo]) / (info["nbonds"] * (hi - lo))
            results[v.label] = round(per, 1)
            print(f"{v.label:40s} {per:8.1f} instructions per bond-step", flush=True)
    bpm = results.get("bpm/rotational:elastic")
    args.out.write_text(json.dumps({"instructions_per_bond_step": results,
                                    "ratio_to_bpm": {k: round(x / bpm, 3) for k, x in results.items()}
                                    if bpm else None, "steps": list(args.steps),
                                    "size": args.size}, indent=1) + "\n")


if __name__ == "__main__":
    main()
