"""Cylinder impact under breakage on any rank count and through a restart (issue 7,
item 4), and the paper's full-length tube on 1 and 2 ranks (issue 5).

Breakage case: a coarse, short tube (16 x 16 nodes, 50 mm long, 256 atoms, 496 bonds),
Ludwik plasticity with fracture at 3 % fibre strain, Poisson coupling, struck at 100 m/s
by the 55 g wall tilted by 5 degrees (towards azimuth 10 degrees, off every mirror plane
of the lattice) so that bonds break one at a time from step 133 on, not ring by ring.
Recorded: the wall force at every step (fix ave/time: no reduction beyond the wall's own),
the broken count every 10 steps, the broken-bond atom-ID pairs every 100 steps (compute
property/local: all bonds less those listed intact), and the
final positions and velocities.

On 1, 2, 3 and 4 ranks the trajectory, the wall force and the broken bonds are the same
bit for bit: fix dem/shell/wall sums its contacts in atom-ID order. (Summed per rank and
then across ranks, the wall force differed in its last bit from step 1393 on 4 ranks,
and the paper tube's whole crush by 1e-8 relative between 1 and 2 ranks.)

A restart written after bonds broke continues the run exactly with an undamped wall:
broken bonds leave the atoms' bond lists before restart files are written (LAMMPS would
write their negative types as intact), and the wall keeps its default stiffness in the
restart file. With the wall's default damping it does not (xfail, strict): its dashpot is
evaluated at setup with the full-step velocities, not the half-step ones a running step
uses, as every velocity-dependent force in LAMMPS.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from demshell.impact import read_dump_positions
from demshell.generate import ALUMINIUM_A6063_T6, cylinder
from demshell.cost import plugin_provenance
from demshell.runner import parse_thermo, run_lammps
from demshell.scenes import PAPER_GRID, CylinderImpact, write_cylinder_case

#: the breakage case (its duration only bounds the generated run; the tests set the steps),
#: at a fixed step: a restart's setup would estimate the step again, and the continuation
#: decks keep the generated deck's timestep line only
BREAKING = CylinderImpact(n_around=16, n_along=16, length=50e-3, fracture=0.03,
                          wall_speed=100.0, timestep_fraction=None)
BONDS = 16 * 16 + 16 * 15                   # links around and along
TILT, AZIMUTH = math.radians(5.0), math.radians(10.0)
PAIRS_EVERY = 100                           # steps between broken-pair dumps
THERMO_EVERY = 10
#: the tube's bonds as (lower, higher) atom-ID pairs (IDs are node indices + 1)
ALL_BONDS = {(int(min(a, b)) + 1, int(max(a, b)) + 1) for a, b in cylinder(
    n_around=16, n_along=16, length=50e-3, material=ALUMINIUM_A6063_T6).bonds}
STEPS, RESTART_AT = 400, 250                # default suite
LONG_STEPS, LONG_RESTART_AT = 4000, 2000    # stress: 253 bonds broken by step 4000


def _tilted_wall(line: str, case: CylinderImpact) -> str:
    """The deck's wall, its normal tilted by TILT towards AZIMUTH; moved up so that its
    lowest point over the top ring just touches that ring's contact surface."""
    words = line.split()
    assert words[:4] == ["fix", "wall", "all", "dem/shell/wall"] and words[9] == "-1", line
    radius = 0.5 * (case.outer_diameter - case.thickness)
    z = case.length + 0.5 * case.thickness / math.cos(TILT) + radius * math.tan(TILT)
    normal = (math.sin(TILT) * math.cos(AZIMUTH), math.sin(TILT) * math.sin(AZIMUTH),
              -math.cos(TILT))
    return " ".join([*words[:4], "0", "0", repr(z), *map(repr, normal), *words[10:]])


def _section(text: str, title: str) -> np.ndarray:
    block = text.split(f"\n{title}")[1].split("\n\n", 2)[1]
    return np.array([line.split() for line in block.splitlines()], dtype=float)


def default_wall_stiffness(deck: Path, data: Path) -> float:
    """The wall's default penalty stiffness, as fix dem/shell/wall takes it at its first
    init from the bonds: max over types of E db h / (longest bond of the type now), here
    of the undeformed tube; the same arithmetic as the C++ (so the same double)."""
    text = data.read_text()
    atoms = _section(text, "Atoms")
    x = dict(zip(atoms[:, 0].astype(int), atoms[:, 5:8]))
    longest: dict[int, float] = {}
    for _, t, a, b in _section(text, "Bonds").astype(int):
        d = x[a] - x[b]
        longest[t] = max(longest.get(t, 0.0), math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]))
    k = 0.0
    for line in deck.read_text().splitlines():
        if line.startswith("bond_coeff"):
            t, E, _, h, width = line.split()[1:6]
            k = max(k, float(E) * float(width) * float(h) / longest[int(t)])
    return k


def _setup_lines(deck: Path, *, stiffness: float | None = None,
                 damping: float | None = None) -> list[str]:
    """The generated deck up to its outputs: system, bonds, groups, time step and the
    integrate, Poisson and wall fixes (the wall tilted; with `stiffness` given
    explicitly)."""
    text = deck.read_text()
    lines = text[:text.index("compute         ekin")].splitlines()
    extra = f" stiffness {stiffness!r}" if stiffness else ""
    extra += f" damping {damping!r}" if damping is not None else ""
    return [_tilted_wall(l, BREAKING) + extra if l.startswith("fix             wall") else l
            for l in lines]


def _outputs(steps: int, *, first: int = 0, restart: str | None = None) -> list[str]:
    """Records of a run of `steps` from step `first`; with `restart`, also the broken
    pairs one step before its end (to tell the bonds broken in the last step)."""
    before = [f"dump            before all local 1 before.*.txt c_pairs[1] c_pairs[2] "
              "c_pairs[3]",
              f"dump_modify     before delay {first + steps - 1}"] if restart else []
    return [
        "compute         nb all nbond/atom",
        "compute         nbsum all reduce sum c_nb",
        f"variable        broken equal {BONDS}-c_nbsum/2",
        "compute         pairs all property/local batom1 batom2 btype",
        "fix             force all ave/time 1 1 1 f_wall[3] f_wall[4] file wall.txt "
        "format ' %.17g'",
        "thermo_style    custom step f_wall[3] v_broken",
        "thermo_modify   format float %.17g norm no lost error",
        f"thermo          {THERMO_EVERY}",
        f"dump            pairs all local {PAIRS_EVERY} pairs.*.txt c_pairs[1] c_pairs[2] "
        "c_pairs[3]",
        *before,
        f"run             {steps}",
        "write_dump      all custom final.dump id x y z vx vy vz "
        "modify sort id format float %.17g",
        *([f"write_restart   {restart}"] if restart else []),
    ]


def _wall_options(files, stiffness: bool, damping: float | None) -> dict:
    k = default_wall_stiffness(files.deck, files.data) if stiffness else None
    return {"stiffness": k, "damping": damping}


def breaking_deck(folder: Path, steps: int, *, restart: str | None = None,
                  stiffness: bool = False, damping: float | None = None) -> Path:
    """The breakage case run for `steps` from the start (writing `restart` at the end).
    `stiffness`: the wall's default stiffness written out explicitly (the same run);
    `damping`: the wall's contact damping ratio instead of its default."""
    files = write_cylinder_case(BREAKING, folder)
    setup = _setup_lines(files.deck, **_wall_options(files, stiffness, damping))
    files.deck.write_text("\n".join(setup + _outputs(steps, restart=restart)) + "\n")
    return files.deck


def continuation_deck(folder: Path, restart: Path, first: int, steps: int, *,
                      damping: float | None = None) -> Path:
    """Continue from `restart` (written at step `first`) for `steps`: what a restart
    file does not store (the normals' property/atom fix, comm_modify, neighbor settings,
    the fixes and computes) is defined again, the wall fix with its ID, which restores
    the wall's state (its default stiffness included)."""
    folder.mkdir(parents=True, exist_ok=True)
    generated = write_cylinder_case(BREAKING, folder / "generated")
    setup = _setup_lines(generated.deck, **_wall_options(generated, False, damping))
    keep = {("comm_modify",), ("neighbor",), ("neigh_modify",), ("timestep",),
            ("fix", "integrate"), ("fix", "poisson"), ("fix", "wall")}
    lines = [f"read_restart    {Path(restart).resolve()}",
             "fix             normals all property/atom d2_normal 3 ghost yes",
             *[l for l in setup if tuple(l.split()[:1]) in keep or tuple(l.split()[:2]) in keep]]
    deck = folder / "continued.in"
    deck.write_text("\n".join(lines + _outputs(steps, first=first)) + "\n")
    return deck


class Run:
    """One run's records, read from its folder and screen output."""

    def __init__(self, folder: Path, stdout: str, seconds: float, ranks: int, build: str):
        self.folder, self.seconds, self.ranks, self.build = folder, seconds, ranks, build
        wall = np.loadtxt(folder / "wall.txt", ndmin=2)
        self.steps = wall[:, 0].astype(int)
        self.force = wall[:, 1]
        thermo = parse_thermo(stdout)[-1]
        self.thermo_steps = thermo["Step"].astype(int)
        self.broken = thermo["v_broken"]

    def pairs(self, step: int, name: str = "pairs") -> set[tuple[int, int]]:
        """Broken bonds at `step` as (lower, higher) atom-ID pairs: every bond of the data
        file that the dump does not list as intact. (compute property/local lists a bond
        where the rank owning its lower-ID atom also holds its partner: broken bonds
        whose atoms flew apart across ranks drop out of the list, intact ones cannot.)"""
        table = np.loadtxt(self.folder / f"{name}.{step}.txt", skiprows=9, ndmin=2)
        listed = {(int(min(a, b)), int(max(a, b))): t for a, b, t in table}
        assert len(listed) == len(table) and set(listed) <= ALL_BONDS
        intact = {pair for pair, t in listed.items() if t > 0}
        broken = ALL_BONDS - intact
        assert {pair for pair, t in listed.items() if t < 0} <= broken
        return broken

    def pair_steps(self) -> list[int]:
        return sorted(int(p.name.split(".")[1]) for p in self.folder.glob("pairs.*.txt"))

    def final(self) -> np.ndarray:
        return np.loadtxt(self.folder / "final.dump", skiprows=9)

    def last_unbroken_step(self) -> int:
        """Last recorded step with no bond broken yet (THERMO_EVERY resolution)."""
        return int(self.thermo_steps[np.nonzero(self.broken == 0)[0][-1]])


def same_build(run_lammps_call):
    """Run `run_lammps_call()` and return (its result, the plugin build it ran); fail
    plainly if the plugin was reinstalled meanwhile (compared runs must share a build)."""
    build = plugin_provenance()
    result = run_lammps_call()
    if plugin_provenance() != build:
        pytest.fail(f"the plugin was reinstalled during a run ({build} -> "
                    f"{plugin_provenance()}): rerun the test")
    return result, build


def run(deck: Path, ranks: int) -> Run:
    start = time.perf_counter()
    out, build = same_build(lambda: run_lammps(deck, np=ranks, cwd=deck.parent))
    return Run(deck.parent, out.stdout, time.perf_counter() - start, ranks, build)


def compare(reference: Run, other: Run) -> dict:
    """Where `other` departs from `reference` over their common steps: the first step
    whose wall force differs in any bit, the first pair dump whose broken set differs and
    its differing pairs, the broken-count rows that differ, the largest wall-force
    deviations relative to the largest force, before and after the first break, and the
    final positions and velocities (bitwise, and the largest position difference)."""
    k = int(np.searchsorted(reference.steps, other.steps[0]))
    ref_force = reference.force[k:k + len(other.force)]
    assert len(ref_force) == len(other.force)
    scale = np.abs(reference.force).max()
    deviation = np.abs(other.force - ref_force) / scale
    unbroken = other.steps <= reference.last_unbroken_step()
    force_diff = np.nonzero(other.force != ref_force)[0]
    pair_diff = [(s, sorted(reference.pairs(s) ^ other.pairs(s))) for s in other.pair_steps()
                 if reference.pairs(s) != other.pairs(s)]
    rows = np.searchsorted(reference.thermo_steps, other.thermo_steps)
    count_diff = other.thermo_steps[reference.broken[rows] != other.broken]
    final_a, final_b = reference.final(), other.final()
    return {
        "first_force_step": int(other.steps[force_diff[0]]) if len(force_diff) else None,
        "force_steps_differing": len(force_diff),
        "first_pairs": pair_diff[0] if pair_diff else None,
        "count_steps": count_diff.tolist()[:5],
        "before_break": float(deviation[unbroken].max()) if unbroken.any() else 0.0,
        "after_break": float(deviation[~unbroken].max()) if (~unbroken).any() else 0.0,
        "final_identical": bool(np.array_equal(final_a, final_b)),
        "final_position_m": float(np.abs(final_a[:, 1:4] - final_b[:, 1:4]).max()),
    }


def assert_identical(reference: Run, other: Run, what: str) -> dict:
    """`other` repeats (or continues) `reference`: the wall force within 1e-9 of the
    largest force at every step (issue 7's bound before the first break, kept after it),
    the same broken count every THERMO_EVERY steps and the same broken-bond pairs at every
    dump, and the final positions and velocities bit for bit. The wall force itself may
    differ in its last bits: fix dem/shell/wall sums its contacts per rank, then across
    ranks (MPI_Allreduce), so the rounding of the sum depends on how atoms are spread."""
    if reference.build != other.build:
        pytest.fail(f"{what}: the runs used different plugin builds ({reference.build}; "
                    f"{other.build}): rerun the test")
    found = compare(reference, other)
    where = (f"{what}: first wall-force difference at step {found['first_force_step']} "
             f"({found['force_steps_differing']} steps differ), largest "
             f"{found['before_break']:.3g} before and {found['after_break']:.3g} after the "
             f"first break (of the largest force); first broken-set difference "
             f"{found['first_pairs']}, broken count differs at {found['count_steps']}; final "
             f"state identical: {found['final_identical']} (positions to "
             f"{found['final_position_m']:.3g} m)")
    assert found["before_break"] <= 1e-9 and found["after_break"] <= 1e-9, where
    assert found["first_pairs"] is None and not found["count_steps"], where
    assert found["final_identical"], where
    return found


def _bitwise(found: dict) -> str:
    step = found["first_force_step"]
    return ("wall force bit for bit" if step is None else
            f"wall force first differs (round-off of its sum) at step {step}")


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Callable[..., Run]:
    """Runs shared by the tests of this module, made on first use: runs(kind, ranks,
    steps, **options) with kind 'straight' or 'first' (a straight run to the restart
    step, writing the restart)."""
    root = tmp_path_factory.mktemp("cylinder_mpi")
    cache: dict[tuple, Run] = {}

    def get(kind: str, ranks: int, steps: int, *, stiffness=False, damping=None) -> Run:
        key = (kind, ranks, steps, stiffness, damping)
        if key not in cache:
            folder = root / "-".join(map(str, key))
            restart = "mid.restart" if kind == "first" else None
            cache[key] = run(breaking_deck(folder, steps, restart=restart, stiffness=stiffness,
                                           damping=damping), ranks)
        return cache[key]

    return get


# --- the same breakage on any rank count -------------------------------------------------

def check_rank_count(runs, ranks: int, steps: int, figure) -> None:
    serial = runs("straight", 1, steps)
    parallel = runs("straight", ranks, steps)
    broken = serial.broken[-1]
    assert serial.last_unbroken_step() >= 100 and broken >= 50     # breaks well inside the run
    found = assert_identical(serial, parallel, f"{ranks} ranks against 1")
    figure(found["after_break"], "relative",
           f"wall-force deviation from the serial run after the first break, {ranks} ranks, "
           f"{steps} steps, {broken:.0f} broken bonds (identical set, identical final state; "
           f"{_bitwise(found)})")


@pytest.mark.mpi
@pytest.mark.parametrize("ranks", [2, 3, 4])           # 3: an uneven decomposition
def test_breaking_tube_is_the_same_on_any_rank_count(runs, ranks, figure):
    check_rank_count(runs, ranks, STEPS, figure)


@pytest.mark.stress
@pytest.mark.mpi
@pytest.mark.parametrize("ranks", [2, 3, 4])
def test_long_breaking_crush_is_the_same_on_any_rank_count(runs, ranks, figure):
    check_rank_count(runs, ranks, LONG_STEPS, figure)


# --- restart mid-crush ------------------------------------------------------------------
# A bond broken in the restart step itself is still in the restart file: the continuation
# re-evaluates it from the same state in its setup, so it enters that step's Poisson sums
# and breaks again, as in the straight run.

_DAMPING = ("C++/LAMMPS: fix dem/shell/wall evaluates its dashpot at setup with the "
            "full-step velocities, not the half-step ones of a running step (as every "
            "velocity-dependent force in LAMMPS; also on a second `run` in one deck)")


def check_restart(runs, tmp_path, ranks, steps, restart_at, damping, figure=None):
    straight = runs("straight", ranks, steps, damping=damping)
    first = runs("first", ranks, restart_at, damping=damping)
    before = first.pairs(restart_at - 1, "before")
    assert len(before) >= 20                         # written mid-crush, after bonds broke
    deck = continuation_deck(tmp_path, first.folder / "mid.restart", restart_at,
                             steps - restart_at, damping=damping)
    continued = run(deck, ranks)
    assert continued.steps[0] == restart_at and continued.steps[-1] == steps
    found = assert_identical(straight, continued, f"restart at step {restart_at} on {ranks} "
                             f"rank(s), wall damping {damping}")
    if figure:
        figure(max(found["before_break"], found["after_break"]), "relative",
               f"wall-force deviation of a continuation from a restart at step {restart_at} "
               f"({len(before)} bonds broken) over {steps - restart_at} steps, {ranks} "
               f"rank(s), undamped wall; broken set and final state identical, "
               f"{_bitwise(found)}")


_DAMPED = pytest.mark.xfail(strict=True, raises=AssertionError, reason=_DAMPING)


@pytest.mark.parametrize("ranks,damping", [
    pytest.param(1, None, marks=_DAMPED, id="1-damped-wall"),
    pytest.param(2, None, marks=[pytest.mark.mpi, _DAMPED], id="2-damped-wall"),
    pytest.param(1, 0.0, id="1-undamped-wall"),
    pytest.param(2, 0.0, marks=pytest.mark.mpi, id="2-undamped-wall"),
])
def test_restart_mid_crush_continues_the_run(runs, tmp_path, ranks, damping, figure):
    check_restart(runs, tmp_path, ranks, STEPS, RESTART_AT, damping,
                  figure if damping == 0.0 else None)


@pytest.mark.stress
@pytest.mark.parametrize("ranks", [1, pytest.param(2, marks=pytest.mark.mpi)])
def test_restart_late_in_the_crush_continues_the_run(runs, tmp_path, ranks, figure):
    check_restart(runs, tmp_path, ranks, LONG_STEPS, LONG_RESTART_AT, 0.0, figure)


def test_explicit_wall_stiffness_is_the_default_one(runs):
    """The default stiffness is the bonds' stiffest normal spring: giving it explicitly
    changes nothing in a straight run."""
    default = runs("straight", 1, STEPS)
    explicit = runs("straight", 1, STEPS, stiffness=True)
    assert "stiffness" in (explicit.folder / "cylinder.in").read_text()
    assert_identical(default, explicit, "explicit wall stiffness against the default")


# --- the paper's tube (39 x 68, no fracture) on 1 and 2 ranks ---------------------------

def paper_tube_positions(folder: Path, ranks: int, *, steps: int | None,
                         dump_every: int | None) -> tuple[list[tuple[str, np.ndarray]], str]:
    """Run the paper's tube (39 x 68; for `steps`, or until the wall stops), dumps at
    full precision; positions of every dump read with MDAnalysis, and the plugin build."""
    files = write_cylinder_case(CylinderImpact(n_around=PAPER_GRID[0], n_along=PAPER_GRID[1]), folder)
    text = files.deck.read_text().replace("%.10g", "%.17g")
    if steps is not None:
        text = re.sub(r"^run\s+\d+$", f"run             {steps}", text, flags=re.M)
    if dump_every is not None:
        text = re.sub(r"^(dump\s+shape all custom )\d+", rf"\g<1>{dump_every}", text, flags=re.M)
    files.deck.write_text(text)
    _, build = same_build(lambda: run_lammps(files.deck, np=ranks, cwd=folder))
    dumps = sorted(folder.glob("shape.*.dump"), key=lambda p: int(p.name.split(".")[1]))
    dumps.append(folder / "final.dump")
    return [(p.name, read_dump_positions(p)) for p in dumps], build


def check_paper_tube(tmp_path, *, steps, dump_every, figure=None):
    serial, build = paper_tube_positions(tmp_path / "1", 1, steps=steps, dump_every=dump_every)
    parallel, other = paper_tube_positions(tmp_path / "2", 2, steps=steps, dump_every=dump_every)
    if build != other:
        pytest.fail(f"the runs used different plugin builds ({build}; {other}): rerun the test")
    assert [name for name, _ in serial] == [name for name, _ in parallel]
    assert len(serial) >= 3
    start = cylinder(material=ALUMINIUM_A6063_T6).positions
    assert np.abs(serial[-1][1] - start).max() > 1e-4          # the wall crushed the tube
    largest = 0.0
    for (name, a), (_, b) in zip(serial, parallel):
        largest = max(largest, float(np.abs(a - b).max()))
        np.testing.assert_array_equal(a, b, err_msg=name)
        # MDAnalysis keeps single precision: the dumps' own text must agree in full too
        assert (tmp_path / "1" / name).read_text() == (tmp_path / "2" / name).read_text(), name
    if figure:
        figure(largest, "m", f"largest position difference, paper tube, 1 against 2 ranks, "
                             f"{len(serial)} dumps to the wall's stop")


@pytest.mark.mpi
def test_paper_tube_does_not_depend_on_rank_count(tmp_path):
    """39 x 68 nodes, 60 m/s, no fracture: 600 steps (the wall touches at step 0 and
    moves 1.6 mm), dumps every 200 steps."""
    check_paper_tube(tmp_path, steps=600, dump_every=200)


@pytest.mark.stress
@pytest.mark.mpi
def test_paper_tube_whole_crush_does_not_depend_on_rank_count(tmp_path, figure):
    """The generated deck as it is (until the wall stops), at full-precision dumps."""
    check_paper_tube(tmp_path, steps=None, dump_every=None, figure=figure)
