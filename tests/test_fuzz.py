"""Mutated decks (fixed seed) end with a LAMMPS error or a normal exit, never a signal."""

import random
import subprocess

import pytest

from demshell.runner import venv_bin
from conftest import make_case, small_plate

TOKENS = ["-1", "0", "1e308", "-1e-300", "nan", "inf", "abc", "*", "2*1", "0.5", "yes", "no",
          "normals", "damping", "plastic", "ludwik", "perfect", "layers", "fracture", "contact",
          "nanguard", "mass", "velocity", "radius", "1000", "3"]

RUN = "\n".join([
    "fix poisson all dem/shell/poisson",
    "fix integrate all nve/bpm/sphere",
    "fix wall all dem/shell/wall 0 0 0.0004 0 0 -1 mass 0.001 velocity 1.0",
    "timestep 2e-8",
    "thermo 10",
    "run 20",
]) + "\n"


def mutate(lines, rng):
    lines = list(lines)
    for _ in range(rng.randint(1, 3)):
        k = rng.randrange(len(lines))
        words = lines[k].split()
        choice = rng.random()
        if not words or choice < 0.15:
            del lines[k]
        elif choice < 0.25:
            lines.insert(k, lines[k])
        elif choice < 0.4 and len(words) > 1:
            del words[rng.randrange(1, len(words))]
            lines[k] = " ".join(words)
        elif choice < 0.5:
            lines[k] = " ".join(words + [rng.choice(TOKENS)])
        else:
            words[rng.randrange(len(words))] = rng.choice(TOKENS)
            lines[k] = " ".join(words)
    return lines


def fuzz(tmp_path, count, seed):
    deck = make_case(tmp_path, small_plate(nx=4, ny=3), run_block=RUN)
    # the bond and fix lines are the interesting ones: mutate the deck after read_data
    text = deck.read_text()
    head, tail = text.split("bond_style", 1)
    base = ("bond_style" + tail).splitlines()
    rng = random.Random(seed)
    outcomes = {"error": 0, "ok": 0}
    for n in range(count):
        mutated = tmp_path / f"fuzz{n}.in"
        mutated.write_text(head + "\n".join(mutate(base, rng)) + "\n")
        proc = subprocess.run([str(venv_bin() / "lmp"), "-in", str(mutated), "-log", "none"],
                              capture_output=True, text=True, cwd=tmp_path, timeout=120)
        assert proc.returncode >= 0, f"{mutated} ended by signal {-proc.returncode}"
        assert "Segmentation" not in proc.stderr and "core dumped" not in proc.stderr, mutated
        if proc.returncode == 0:
            outcomes["ok"] += 1
        else:
            assert "ERROR" in proc.stdout + proc.stderr, f"{mutated} failed without a message"
            outcomes["error"] += 1
    print(outcomes)
    return outcomes


def test_mutated_decks_never_crash(tmp_path, figure):
    outcomes = fuzz(tmp_path, 60, seed=2026)
    assert outcomes["error"] > 0 and outcomes["ok"] > 0
    figure(60, "decks", "mutated decks, none ended by a signal")


@pytest.mark.stress
def test_many_mutated_decks_never_crash(tmp_path, figure):
    fuzz(tmp_path, 400, seed=7)
    figure(400, "decks", "mutated decks, none ended by a signal")
