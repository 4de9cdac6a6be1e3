"""Serial ns per bond-step of `demshell perf` decks under several plugin builds, the builds
and decks alternating round by round (the host's speed drifts: compare within a round, or
the minima).

    .venv/bin/python doc/studies/kernel_cost/flow_builds.py RUNS DECK[,DECK...] \\
        NAME=PLUGIN_DIR[,NAME=PLUGIN_DIR...] [ROUNDS]

RUNS is a size's folder of `demshell perf --out OUT` (OUT/runs/n100); its flow decks' timed
run is the last but one.
"""
import os
import re
import statistics
import subprocess
import sys
import sysconfig
from pathlib import Path

from demshell.runner import timing_figures

runs, decks, builds = Path(sys.argv[1]), sys.argv[2].split(","), dict(b.split("=") for b in sys.argv[3].split(","))
rounds = int(sys.argv[4]) if len(sys.argv) > 4 else 5
lmp = Path(sysconfig.get_paths()["purelib"]) / "lammps" / "lmp"
libs = Path(sys.prefix) / "lib"
data = (runs / "plate_flow.data").read_text()
atoms, bonds = (int(re.search(rf"(\d+) {word}\n", data).group(1)) for word in ("atoms", "bonds"))
samples = {}
for r in range(rounds):
    for deck in decks:
        steps = int(re.findall(r"^run\s+(\d+)", (runs / deck).read_text(), re.M)[-2])
        for name, plugin in builds.items():
            env = dict(os.environ, LD_LIBRARY_PATH=str(libs), LAMMPS_PLUGIN_PATH=plugin)
            out = subprocess.run([str(lmp), "-in", deck, "-log", "none"], cwd=runs, env=env,
                                 capture_output=True, text=True, check=True).stdout
            ns = timing_figures(out, bonds=bonds, particles=atoms, steps=steps, ranks=1,
                                run=-2)["ns_per_bond_step"]
            samples.setdefault((deck, name), []).append(ns)
            print(f"round {r}: {deck} {name} {ns:.1f} ns", flush=True)
for (deck, name), values in samples.items():
    print(f"{deck} {name}: min {min(values):.1f}, median {statistics.median(values):.1f} ns per bond-step")
