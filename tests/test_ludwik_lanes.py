"""The Ludwik laws of four bonds at once (dem_shell_ludwik_lanes.h) against the same laws
bond by bond (DEMSHELL_LANE_BLOCKS=0): a plate driven into plastic flow, left to itself
(elastic steps with residual plastic strains: the elastic fast path) and driven the other
way (fibres yield again out of a non-uniform state). Its two bond types (edge and
interior, different widths) share blocks, or may not (the edges with another yield
stress: their lanes bond by bond inside the blocks), or the edges' exponent has no
integer inverse (bond by bond always). Every bond's plastic strain, energy and force,
every atom's force and torque and the thermo table must be the same bit for bit, and
on 2 ranks (other blocks) every bond's values and every atom's force and torque too."""

from __future__ import annotations

import os

import numpy as np
import pytest

from conftest import make_case, small_plate, stable_dt
from demshell.runner import run_lammps

SY, K = 195e6, 142e6


def _deck(tmp_path, *, layers: int, poisson: bool, edges: str) -> tuple:
    model = small_plate(nx=12, ny=10, thickness=0.6e-3)
    dt = stable_dt(model)
    lx = float(np.ptp(model.positions[:, 0]))
    ly = float(np.ptp(model.positions[:, 1]))
    # out of plane and in plane waves (large enough to yield part of the plate), then at rest,
    # then back: loading, elastic unloading with residual plastic strain, reversed loading
    motion = "\n".join([
        f"variable vx atom 6.0*sin(2*PI*y/{ly!r})*(x/{lx!r})",
        f"variable vy atom 4.5*cos(3*PI*x/{lx!r})*(y/{ly!r})",
        f"variable vz atom 40.0*sin(PI*x/{lx!r})*cos(2*PI*y/{ly!r})",
    ])
    dump = ("compute bl all bond/local b13 engpot force\n"
            "compute pairs all property/local batom1 batom2\n"
            "dump bonds all local 40 bonds.dump c_bl[*] c_pairs[*]\n"
            "dump_modify bonds format float %.17g\n"
            "dump atoms all custom 40 atoms.dump id fx fy fz tqx tqy tqz\n"
            "dump_modify atoms sort id format float %.17g\n")
    run = "\n".join([
        motion, "velocity all set v_vx v_vy v_vz",
        f"timestep {dt!r}", "fix integrate all nve/dem/shell", dump,
        "thermo 40", "thermo_modify format float %.17g",
        "run 200",
        "velocity all set 0.0 0.0 0.0", "run 80",
        "variable wx atom -v_vx\nvariable wy atom -v_vy\nvariable wz atom -v_vz",
        "velocity all set v_wx v_wy v_wz", "run 200",
    ]) + "\n"
    header = "fix poisson all dem/shell/poisson\n" if poisson else ""
    deck = make_case(tmp_path, model, run_block=run)
    text = deck.read_text()
    lines = []
    for line in text.splitlines():
        if line.startswith("bond_coeff"):
            edge = int(line.split()[1]) == 1
            sigma_y = 1.3 * SY if edge and edges == "other yield stress" else SY
            n = 0.3 if edge and edges == "general exponent" else 0.2
            line += f" plastic ludwik {sigma_y!r} {K!r} {n!r} layers {layers} fracture no"
        lines.append(line)
    text = "\n".join(lines) + "\n"
    if header:
        text = text.replace("fix integrate", header + "fix integrate", 1)
    deck.write_text(text)
    return deck, model


def _run(deck, np_: int, lanes: bool, folder) -> dict:
    folder.mkdir()
    env_before = os.environ.get("DEMSHELL_LANE_BLOCKS")
    os.environ["DEMSHELL_LANE_BLOCKS"] = "1" if lanes else "0"
    try:
        out = run_lammps(deck.resolve(), np=np_, cwd=folder)
    finally:
        if env_before is None:
            del os.environ["DEMSHELL_LANE_BLOCKS"]
        else:
            os.environ["DEMSHELL_LANE_BLOCKS"] = env_before
    # the thermo table's lines (header and rows of each run), as printed
    thermo, inside = [], False
    for line in out.stdout.splitlines():
        inside = (inside or line.split()[:1] == ["Step"]) and not line.startswith("Loop time")
        if inside:
            thermo.append(line)
    return {"bonds": (folder / "bonds.dump").read_text(), "atoms": (folder / "atoms.dump").read_text(),
            "thermo": thermo}


def _plastic_strains(dump: str) -> dict[int, np.ndarray]:
    """Each frame's b13 (mean plastic strain of every bond) by step."""
    frames, lines = {}, dump.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1])
        elif line.startswith("ITEM: NUMBER OF ENTRIES"):
            count = int(lines[i + 1])
        elif line.startswith("ITEM: ENTRIES"):
            frames[step] = np.array([float(row.split()[0]) for row in lines[i + 1:i + 1 + count]])
    return frames


@pytest.mark.parametrize("layers, poisson, edges", [
    (5, False, "the same law"), (9, True, "the same law"), (5, True, "other yield stress"),
    (9, False, "general exponent")])
def test_lanes_match_bond_by_bond_through_yield_unloading_and_reversal(tmp_path, layers, poisson,
                                                                        edges):
    deck, model = _deck(tmp_path, layers=layers, poisson=poisson, edges=edges)
    reference = _run(deck, 1, False, tmp_path / "bond_by_bond")
    lanes = _run(deck, 1, True, tmp_path / "lanes")
    # the motion does what the test is for: part of the bonds yield in the loading, the
    # plastic strains stay put while at rest, and grow again in the reversed motion
    frames = _plastic_strains(reference["bonds"])
    loaded, rest, end = frames[200], frames[280], frames[480]
    yielded = np.mean(loaded > 0.0)
    kept = np.mean((frames[240] > 0.0) & (frames[240] == rest))
    again = np.mean(end != rest)
    print(f"yielded {yielded:.3f}, kept {kept:.3f}, again {again:.3f}")
    assert 0.1 < yielded < 0.9, yielded
    # left to itself: bonds that yielded stay elastic, with their residual strains
    assert kept > 0.05, kept
    assert again > 0.1, again                       # driven back: yielding again
    assert lanes["thermo"] == reference["thermo"]
    assert lanes["bonds"] == reference["bonds"]
    assert lanes["atoms"] == reference["atoms"]
    # two ranks: other blocks (each rank's own evaluation order), the same bonds and atoms
    # (the thermo sums over ranks round differently)
    two = _run(deck, 2, True, tmp_path / "lanes_np2")
    assert _bond_rows(two["bonds"]) == _bond_rows(reference["bonds"])
    assert two["atoms"] == reference["atoms"]


def _bond_rows(dump: str) -> dict:
    """Each frame's bond rows (as printed) by step and atom pair, for any rank count."""
    rows, lines = {}, dump.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1])
        elif line.startswith("ITEM: NUMBER OF ENTRIES"):
            count = int(lines[i + 1])
        elif line.startswith("ITEM: ENTRIES"):
            for row in lines[i + 1:i + 1 + count]:
                words = row.split()
                pair = tuple(sorted((int(float(words[-2])), int(float(words[-1])))))
                rows[step, pair] = words[:-2]
    return rows
