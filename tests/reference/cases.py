"""Frozen reference cases of bond_style dem/shell (in the spirit of LAMMPS'
unittest/force-styles): a small plate per material law, with and without
fix dem/shell/poisson, deformed deterministically; energies, virial, per-atom forces
and torques at three checkpoints, stored in tests/reference/<case>.json.

Used by tests/test_reference.py (compare) and tests/reference/regenerate.py (rewrite).

Protocol of every run (one deck, see `deck`):

* read the undeformed 5 x 4 plate (1 mm spacing, 0.5 mm thick, A6063-T6), every atom
  turned to its own orientation (the bonds' reference frames are then stored in
  non-trivial body frames), and `run 0`: the bonds capture their reference state;
* checkpoint *load*: every atom displaced and turned (stage 1, pseudo-random, a few
  yield strains and yield rotations per bond), `run 0`: the plastic laws yield from
  virgin material (stretch, both shears, twist, both bendings in every bond);
* checkpoint *unload*: stage 2 (half of stage 1 plus a new field of the same size),
  velocities and spins set, `run 0`: elastic unloading or reloading from the stored
  plastic state (and the dashpots of the damped case);
* checkpoint *dynamics*: `run 16` with fix nve/dem/shell.

All values are written into the deck as full-precision numbers per atom ID (`set atom`),
so the runs do not depend on the rank count, and they come from an integer hash, not
from a random-number library whose stream could change.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from demshell.generate import ALUMINIUM_A6063_T6, plate, write_data
from demshell.runner import parse_thermo, run_lammps

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent

NX, NY, SPACING, THICKNESS = 5, 4, 1e-3, 0.5e-3
TIMESTEP = 2.5e-8          # s; the estimated critical step is 6.7e-8 s (with Poisson)
STEPS = 16                 # dynamics checkpoint after this many steps
RESTART_AT = 8             # the restart check writes its file after this many of them
DISPLACEMENT = 1.2e-5      # m, per component (about 1 % strain, 3.5 yield strains)
ROTATION = 0.03            # rad, per component (about 3 yield rotations of a bond)
VELOCITY = 2.0             # m/s, per component
SPIN = 2000.0              # rad/s, per component
CHECKPOINTS = ("load", "unload", "dynamics")

#: epsilon of each quantity: |value - reference| <= epsilon * (largest |reference| of
#: that quantity at that checkpoint). At least 50 times the largest deviation seen,
#: rounded up to 1, 2 or 5 times a power of ten, over every variant the test runs and
#: a build of the plugin without -march=native (x86-64: no FMA, no AVX), which differs
#: more from the native build than an AVX2 and an AVX-512 machine are expected to differ
#: from each other; see README.md.
EPSILON = {
    "static": {"energy": 1e-13, "virial": 5e-13, "forces": 5e-13, "torques": 1e-12},
    "dynamics": {"energy": 1e-12, "virial": 5e-12, "forces": 5e-12, "torques": 5e-12},
}

YIELD, HARDENING, EXPONENT = 195e6, 142e6, 0.2      # A6063-T6 (Goto et al., Table 3)
PERFECT = f"plastic perfect stress {YIELD!r} fracture no"
LUDWIK = f"plastic ludwik {YIELD!r} {HARDENING!r} {EXPONENT!r} layers 5 fracture no"


@dataclass(frozen=True)
class Case:
    name: str
    description: str
    #: bond_coeff keywords per bond type (1: edge links, half width; 2: inner links;
    #: 3, if given: the inner y links, split off type 2)
    laws: dict[int, str]
    poisson: bool
    #: bonds may break: newton_bond must stay off
    breakable: bool = False
    #: the consistent cell coupling (bond_coeff ... cells consistent): newton_bond off too
    cells: bool = False
    #: dashpots are evaluated at each run's setup with the full-step velocities (see the
    #: bond style's doc), so a continuation from a restart is exact only against a run
    #: split at the same step: the damped case's reference dynamics is such a run
    split_dynamics: bool = False
    #: extra velocity of a few atoms (1-based ID: (vx, vy, vz)) in stage 2, so that
    #: bonds break during the dynamics too
    kicks: tuple = ()

    @property
    def newton_bond_off_only(self) -> bool:
        return self.breakable or self.cells



def _cases() -> dict[str, Case]:
    cases = {}
    for law, keywords, what in (("elastic", "", "elastic"),
                                ("perfect", PERFECT, "elastic-perfectly-plastic"),
                                ("ludwik", LUDWIK, "Ludwik hardening, 5 layers")):
        for poisson in (False, True):
            name = law + ("_poisson" if poisson else "")
            cases[name] = Case(name, what + (", fix dem/shell/poisson" if poisson else ""),
                               {1: keywords, 2: keywords}, poisson)
    for poisson in (False, True):
        name = "elastic_cells" + ("_poisson" if poisson else "")
        cases[name] = Case(name, "elastic, cells consistent (each cell's strain linear across "
                           "it)" + (", fix dem/shell/poisson" if poisson else ""),
                           {1: "cells consistent", 2: "cells consistent"}, poisson, cells=True)
    cases["elastic_cells_drilling_poisson"] = Case(
        "elastic_cells_drilling_poisson", "elastic, cells consistent with 1 % of the strips' own "
        "in-plane bending kept (drilling 0.01), fix dem/shell/poisson",
        {1: "cells consistent drilling 0.01", 2: "cells consistent drilling 0.01"}, True, cells=True)
    twist = LUDWIK.replace(" fracture no", " twist plastic fracture no")
    cases["ludwik_twist_poisson"] = Case(
        "ludwik_twist_poisson", "Ludwik hardening, 5 layers, twist plastic (shear points "
        "through the thickness), fix dem/shell/poisson", {1: twist, 2: twist}, True)
    cases["mixed"] = Case(
        "mixed",
        "three laws in one lattice, fix dem/shell/poisson, fracture and damping: edge "
        "links elastic, damped and breakable; inner x links Ludwik (7 layers), breakable; "
        "inner y links perfectly plastic (yield given as a strain), breakable, with their "
        "own section normal; the top row kicked in +y and its corner in +x as well, so that "
        "bonds break in the static stages and during the dynamics (before and after the "
        "restart step)",
        {1: "damping 0.2 fracture 0.025",
         2: f"plastic ludwik {YIELD!r} {HARDENING!r} {EXPONENT!r} layers 7 fracture 0.022",
         3: "plastic perfect strain 0.0028 fracture 0.025 normal 0.1 0.0 1.0"},
        poisson=True, breakable=True, split_dynamics=True,
        kicks=tuple((ident, (0.0, 100.0, 0.0)) for ident in range(16, 20))
        + ((20, (150.0, 100.0, 0.0)),))
    return cases


CASES = _cases()


# ---------------------------------------------------------------- deterministic fields

_MASK = (1 << 64) - 1


def _hash_unit(*keys: int) -> float:
    """A number in [-1, 1) from integer keys (splitmix64 finaliser): the same on every
    machine and Python version."""
    z = 0x243F6A8885A308D3
    for k in keys:
        z = (z ^ (k & _MASK)) * 0x9E3779B97F4A7C15 & _MASK
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9 & _MASK
        z = (z ^ (z >> 27)) * 0x94D049BB133111EB & _MASK
        z ^= z >> 31
    return (z >> 11) * 2.0 ** -52 - 1.0


def _field(salt: int, n: int, scale: float) -> np.ndarray:
    return np.array([[scale * _hash_unit(salt, i, k) for k in range(3)] for i in range(n)])


def _unit(v) -> list[float]:
    """v / |v| with IEEE arithmetic only (sqrt is correctly rounded everywhere)."""
    x, y, z = (float(c) for c in v)
    norm = math.sqrt(x * x + y * y + z * z)
    return [x / norm, y / norm, z / norm]


def _orientations(axes, angles) -> list[tuple[list[float], float]]:
    return [(_unit(axes[i]), float(angles[i])) for i in range(len(angles))]


def _set_lines(positions: np.ndarray, orientations=None, velocities: np.ndarray | None = None,
               spins: np.ndarray | None = None) -> str:
    lines = []
    for i in range(positions.shape[0]):
        words = [f"set atom {i + 1}"]
        words += [f"{k} {float(c)!r}" for k, c in zip("xyz", positions[i])]
        if orientations is not None:
            axis, degrees = orientations[i]
            words.append("quat " + " ".join(repr(c) for c in axis) + f" {degrees!r}")
        if velocities is not None:
            words += [f"v{k} {float(c)!r}" for k, c in zip("xyz", velocities[i])]
        if spins is not None:
            words.append("omega " + " ".join(repr(float(c)) for c in spins[i]))
        lines.append(" ".join(words))
    return "\n".join(lines) + "\n"


def stages(n: int, x0: np.ndarray, kicks=()) -> dict[str, str]:
    """`set` blocks: initial orientations, stage 1, stage 2 with velocities.

    Orientations are axis and angle (`set quat`): the initial ones turn by 30 to 150
    degrees about any axis; a stage adds ROTATION-sized changes to the axis and the
    angle. No trigonometry here (libm may differ in the last bit between machines),
    so that the deck's text is the same everywhere."""
    axes0, angles0 = _field(1, n, 1.0), [90.0 + 60.0 * _hash_unit(1, i, 3) for i in range(n)]
    u1, u2 = _field(2, n, DISPLACEMENT), _field(3, n, DISPLACEMENT)
    p1, p2 = _field(4, n, ROTATION), _field(5, n, ROTATION)
    turn = math.degrees(ROTATION)
    t1 = [turn * _hash_unit(4, i, 3) for i in range(n)]
    t2 = [turn * _hash_unit(5, i, 3) for i in range(n)]
    unit0 = np.array([_unit(a) for a in axes0])
    velocities = _field(6, n, VELOCITY)
    for ident, kick in kicks:
        velocities[ident - 1] += kick
    return {
        "orient": _set_lines(x0, _orientations(unit0, angles0)),
        "stage1": _set_lines(x0 + u1, _orientations(unit0 + p1,
                                                    [angles0[i] + t1[i] for i in range(n)])),
        "stage2": _set_lines(x0 + 0.5 * u1 + u2,
                             _orientations(unit0 + 0.5 * p1 + p2,
                                           [angles0[i] + 0.5 * t1[i] + t2[i] for i in range(n)]),
                             velocities, _field(7, n, SPIN)),
    }


# ---------------------------------------------------------------- lattice and deck

def lattice():
    return plate(nx=NX, ny=NY, dx=SPACING, thickness=THICKNESS, material=ALUMINIUM_A6063_T6)


def write_lattice(case: Case, folder: Path) -> Path:
    """The case's data file (the generator's, with the inner y links split off as bond
    type 3 where the case has one)."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "lattice.data"
    info = write_data(lattice(), path)
    widths = {t.type: t.width for t in info["bond_types"]}
    assert widths == {1: 0.5 * SPACING, 2: SPACING}, widths
    if 3 in case.laws:
        text = path.read_text().replace("2 bond types", "3 bond types")
        head, bonds = text.split("\nBonds\n\n")
        rows, rest = bonds.split("\n\n", 1)
        out = []
        for row in rows.splitlines():
            ident, btype, a, b = row.split()
            if btype == "2" and int(b) - int(a) == NX:
                btype = "3"
            out.append(" ".join((ident, btype, a, b)))
        path.write_text(head + "\nBonds\n\n" + "\n".join(out) + "\n\n" + rest)
    return path


def bond_coeffs(case: Case) -> str:
    material = ALUMINIUM_A6063_T6
    width = {1: 0.5 * SPACING, 2: SPACING, 3: SPACING}
    return "".join(f"bond_coeff {t} {material.E!r} {material.nu!r} {THICKNESS!r} "
                   f"{width[t]!r} {keywords}".rstrip() + "\n"
                   for t, keywords in sorted(case.laws.items()))


def _output_block() -> str:
    return "\n".join([
        "compute ke all ke",
        "compute erot all erotate/sphere",
        # the virial itself (N m): the pressure is divided by the volume of the
        # shrink-wrapped box, which depends on when the box was last reset
        "compute vir all pressure NULL virial",
        *(f"variable w{k} equal c_vir[{k}]*vol" for k in range(1, 7)),
        "compute nb all nbond/atom",
        "compute bonds all reduce sum c_nb",
        "fix integrate all nve/dem/shell",
        f"timestep {TIMESTEP!r}",
    ]) + "\n"


def _thermo_block() -> str:
    # after the first run: with bond_style before read_data (the round trip's data file
    # has the coefficients) the bond style's fix is not there before the first init
    return "\n".join([
        "thermo_style custom step pe c_ke c_erot v_w1 v_w2 v_w3 v_w4 v_w5 v_w6 c_bonds "
        "f_DEMSHELL_HISTORY_SYNC",
        "thermo_modify format float %.17g",
        "thermo 1000",
    ]) + "\n"


def _dump(name: str) -> str:
    return (f"write_dump all custom {name}.dump id fx fy fz tqx tqy tqz "
            "modify sort id format float %.17g\n")


def _header(case: Case, data, newton: str, coeffs: bool) -> str:
    return "\n".join([
        f"# demshell frozen reference case {case.name}: {case.description}",
        "units si", "dimension 3", "boundary s s s", "atom_style bpm/sphere",
        f"newton {newton}",
        "comm_modify vel yes cutoff 0.003",
        "neighbor 0.0005 bin", "neigh_modify every 1 delay 0 check yes",
        "bond_style dem/shell",
        "fix normals all property/atom d2_normal 3 ghost yes",
        # the generator's data file names the section Normals, write_data the fix ID
        f"read_data {data} fix normals NULL {'Normals' if coeffs else 'normals'}",
    ]) + "\n" + (bond_coeffs(case) if coeffs else "") + (
        "fix poisson all dem/shell/poisson\n" if case.poisson else "")


def deck(case: Case, folder: Path, *, mode: str = "reference", newton: str = "on off",
         data: str | Path | None = None) -> Path:
    """Write the deck of one run into `folder` and return it.

    mode: *reference* (the whole protocol); *first* (write_data of the initial system
    into initial.data before any run, the protocol up to RESTART_AT steps of the
    dynamics, write_restart mid.restart); *continue* (read_restart mid.restart, the
    remaining steps); *roundtrip* (the whole protocol from `data`, by default
    initial.data, whose bond coefficients come from that file). The data file
    lattice.data is written into `folder` and named relative to it: the reference deck's
    text is the same wherever it runs (its digest is kept in the reference).
    """
    n = NX * NY
    x0 = lattice().positions
    blocks = stages(n, x0, case.kicks)
    folder.mkdir(parents=True, exist_ok=True)
    if mode == "continue":
        text = "\n".join([
            f"# demshell frozen reference case {case.name}: continuation of a restart",
            "read_restart mid.restart",
            "fix normals all property/atom d2_normal 3 ghost yes",
            "comm_modify vel yes cutoff 0.003",
            "neighbor 0.0005 bin", "neigh_modify every 1 delay 0 check yes",
        ]) + "\n" + ("fix poisson all dem/shell/poisson\n" if case.poisson else "") + \
            _output_block() + _thermo_block() + f"run {STEPS - RESTART_AT}\n" + \
            _dump("dynamics")
    else:
        if mode == "roundtrip":
            text = _header(case, data or "initial.data", newton, coeffs=False)
        else:
            write_lattice(case, folder)
            text = _header(case, data or "lattice.data", newton, coeffs=True)
        if mode == "first":
            text += "write_data initial.data\n"
        text += _output_block() + blocks["orient"] + "run 0\n" + _thermo_block()
        text += blocks["stage1"] + "run 0\n" + _dump("load")
        text += blocks["stage2"] + "run 0\n" + _dump("unload")
        if mode == "first":
            text += f"run {RESTART_AT}\nwrite_restart mid.restart\n"
        elif case.split_dynamics:
            text += f"run {RESTART_AT}\nrun {STEPS - RESTART_AT}\n" + _dump("dynamics")
        else:
            text += f"run {STEPS}\n" + _dump("dynamics")
    path = folder / f"{case.name}.{mode}.in"
    path.write_text(text)
    return path


# ---------------------------------------------------------------- running and reading

def _read_dump(path: Path) -> dict[str, list[list[float]]]:
    lines = path.read_text().splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS")) + 1
    table = np.array([[float(w) for w in line.split()] for line in lines[start:]])
    assert np.array_equal(table[:, 0], np.arange(1, NX * NY + 1)), "atoms missing from dump"
    return {"forces": table[:, 1:4].tolist(), "torques": table[:, 4:7].tolist()}


def _thermo_values(row: dict[str, float]) -> dict:
    return {
        "step": int(row["Step"]),
        "energy": {"pe": row["PotEng"], "ke": row["c_ke"], "erot": row["c_erot"],
                   "fracture": row["f_DEMSHELL_HISTORY_SYNC"]},
        "bonds": int(round(row["c_bonds"])) // 2,
        "virial": [row[f"v_w{k}"] for k in range(1, 7)],
    }


def run(case: Case, folder: Path, *, mode: str = "reference", ranks: int = 1,
        newton: str = "on off", data: str | Path | None = None, launcher=None) -> dict:
    """Run one deck; returns {"lammps_version": ..., "checkpoints": {name: values}}
    for the checkpoints the deck reaches. `launcher`: see demshell.runner.run_lammps
    (e.g. a wrapper that runs LAMMPS with another build of the plugin)."""
    path = deck(case, folder, mode=mode, newton=newton, data=data)
    out = run_lammps(path, np=ranks, cwd=folder, log=folder / f"{path.stem}.log",
                     timeout=120, launcher=launcher).stdout
    blocks = [{k: float(v[-1]) for k, v in block.items()} for block in parse_thermo(out)]
    if mode == "continue":
        names = {"dynamics": blocks[-1]}
    elif mode == "first":
        names = {"load": blocks[1], "unload": blocks[2]}
    else:
        names = {"load": blocks[1], "unload": blocks[2], "dynamics": blocks[-1]}
    checkpoints = {}
    for name, row in names.items():
        checkpoints[name] = {**_thermo_values(row), **_read_dump(folder / f"{name}.dump")}
    version = re.search(r"^LAMMPS \((.*)\)$", out, re.MULTILINE)
    return {"lammps_version": version.group(1) if version else "unknown",
            "deck_sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
            "checkpoints": checkpoints}


# ---------------------------------------------------------------- references

def reference_path(case: Case) -> Path:
    return HERE / f"{case.name}.json"


def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def git_commit() -> str:
    return _git("rev-parse", "HEAD")


def sources_modified() -> bool:
    """Whether the plugin's or the package's sources differ from the commit."""
    return bool(_git("status", "--porcelain", "--", "src", "python", "CMakeLists.txt",
                     "cmake", "pyproject.toml", "requirements.txt"))


def machine() -> dict:
    """The CPU the reference was made on (the plugin is built with -march=native)."""
    info = {"cpu": "unknown", "avx2": False, "avx512f": False}
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return info
    model = re.search(r"^model name\s*:\s*(.*)$", text, re.MULTILINE)
    flags = re.search(r"^flags\s*:\s*(.*)$", text, re.MULTILINE)
    words = set(flags.group(1).split()) if flags else set()
    return {"cpu": model.group(1).strip() if model else "unknown",
            "avx2": "avx2" in words, "avx512f": "avx512f" in words}


def _kind(checkpoint: str) -> str:
    return "dynamics" if checkpoint == "dynamics" else "static"


def make_reference(case: Case, result: dict, folder: Path) -> dict:
    """The reference of `case` from the result of its reference deck run in `folder`."""
    return {
        "case": case.name,
        "description": case.description,
        "lammps_version": result["lammps_version"],
        "commit": git_commit(),
        "sources_modified": sources_modified(),
        "generated_by": "tests/reference/regenerate.py",
        "machine": machine(),
        "lattice": {"nx": NX, "ny": NY, "spacing": SPACING, "thickness": THICKNESS,
                    "material": "A6063-T6",
                    "data_sha256": hashlib.sha256((folder / "lattice.data").read_bytes())
                    .hexdigest()},
        "deck_sha256": result["deck_sha256"],
        "bond_coeff": bond_coeffs(case).splitlines(),
        "poisson": case.poisson,
        "protocol": {"timestep": TIMESTEP, "steps": STEPS, "restart_at": RESTART_AT,
                     "split_dynamics": case.split_dynamics, "displacement": DISPLACEMENT,
                     "rotation": ROTATION, "velocity": VELOCITY, "spin": SPIN,
                     "kicks": [[ident, list(kick)] for ident, kick in case.kicks]},
        "tolerance": {
            "rule": "|value - reference| <= epsilon * max |reference| of the same quantity "
                    "at the same checkpoint (energy: over pe, ke, erot, fracture)",
            "epsilon": {name: EPSILON[_kind(name)] for name in CHECKPOINTS},
        },
        "checkpoints": result["checkpoints"],
    }


def write_reference(reference: dict, path: Path) -> None:
    path.write_text(json.dumps(reference, indent=1) + "\n")


def load_reference(case: Case) -> dict:
    return json.loads(reference_path(case).read_text())


def _flat(values) -> np.ndarray:
    if isinstance(values, dict):
        values = list(values.values())
    return np.asarray(values, dtype=float).ravel()


def deviations(result: dict, reference: dict) -> dict[str, dict[str, float]]:
    """Largest |value - reference| / max |reference| of each quantity at each
    checkpoint that `result` has (inf where the exact numbers differ: step, bonds)."""
    out = {}
    for name, got in result["checkpoints"].items():
        want = reference["checkpoints"][name]
        row = {}
        for key in ("energy", "virial", "forces", "torques"):
            a, b = _flat(got[key]), _flat(want[key])
            scale = np.abs(b).max()
            row[key] = float(np.abs(a - b).max() / scale) if scale > 0 else float(np.abs(a).max())
        row["exact"] = 0.0 if (got["step"], got["bonds"]) == (want["step"], want["bonds"]) \
            else math.inf
        out[name] = row
    return out


def failures(result: dict, reference: dict) -> list[str]:
    """Human-readable list of the quantities outside the reference's tolerance."""
    bad = []
    epsilon = reference["tolerance"]["epsilon"]
    for name, row in deviations(result, reference).items():
        got, want = result["checkpoints"][name], reference["checkpoints"][name]
        if row.pop("exact"):
            bad.append(f"{name}: step/bonds {got['step']}/{got['bonds']}, reference "
                       f"{want['step']}/{want['bonds']}")
        for key, value in row.items():
            if not value <= epsilon[name][key]:
                bad.append(f"{name}: {key} deviates by {value:.3g} of its largest magnitude "
                           f"(epsilon {epsilon[name][key]:g})")
    return bad
