"""Cost of ``dem/shell`` beside LAMMPS' ``bpm/rotational`` and ``harmonic`` (``demshell perf``).

Every style runs on the same square-plate lattice (spacing 1 mm, h = 1 mm, A6063-T6, no
pair style), in the same invocation, alternating variant by variant and rank count by rank
count for several repetitions, so that the machine's drift hits all of them alike. Each
run times a short motion (a small wavy velocity field, elastic range) after a few warm-up
steps. From each run's LAMMPS log:

* ``ns_per_bond_step``: the ``Bond`` row of the timing breakdown (average over ranks)
  times the rank count, divided by bonds x steps: the core time of one bond evaluation.
  Serial it is the plain Bond time per bond-step; under ``mpirun`` it stays comparable
  with the serial figure (equal under perfect scaling), and bonds that straddle two ranks
  (computed on both with ``newton_bond off``) show up as extra cost.
* ``particle_steps_per_s``: particles x steps / loop time (wall clock, whole step).
* ``integrator_share``: the ``Modify`` row over the loop time (the variant's integrator, and
  ``fix dem/shell/poisson``'s own work when it is on).
* ``memory_per_particle_bytes``: the peak resident set size of the LAMMPS processes,
  summed over ranks (each rank's binary reports its own ``ru_maxrss``, see
  :mod:`demshell._peak_rss`), less the same variant's on a 10 x 10 plate, per particle
  added: the marginal memory per particle, without the ~40 MB of executable, libraries and
  fixed buffers that every process has.
* ``ratio_to_bpm``: ``ns_per_bond_step`` over ``bpm/rotational``'s at the same size and
  rank count, both medians of this invocation; ``whole_step_ratio_to_bpm`` the same for
  ``particle_steps_per_s`` (above 1: faster than bpm/rotational).

Medians over the repetitions are reported with their spread (min, max).
"""

from __future__ import annotations

import json
import os
import platform
import re
import statistics
import sys
import time
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ._peak_rss import MARKER
from .generate import plate
from .lammps_input import _bond_type_table, write_data, write_deck
from .model import ALUMINIUM_A6063_T6, ShellModel
from .runner import run_lammps, timing_figures
from .section import bond_stiffness, critical_timestep

__all__ = ["PERFECT", "LUDWIK5", "LUDWIK9", "LUDWIK9_TWIST", "PerfRecord", "yielding_fraction",
           "twist_yielding_fraction", "QUICK_SIZES", "SIZES", "VARIANTS", "Variant",
           "describe_builds", "measure", "peak_rss_bytes", "peer_bond_block",
           "plugin_provenance", "steps_for", "write_perf_report"]

#: nodes per side of the square plates: 10^4, ~10^5 and 10^6 particles
SIZES = (100, 316, 1000)
#: ``--quick``: 10^4 and ~10^5 particles
QUICK_SIZES = (100, 316)
#: particle-steps of one timed run (a fraction of a second to a few seconds here)
PARTICLE_STEPS_PER_RUN = 3_000_000
#: fewest timed steps of a run (the 10^6 plate)
MIN_STEPS = 3
#: untimed steps before the timed run (first touch of the arrays, caches)
WARMUP_STEPS = 5
#: nodes per side of the plate whose peak RSS is the per-process baseline
BASELINE_N = 10

PERFECT = "plastic perfect stress 195e6 fracture no"
LUDWIK5 = "plastic ludwik 195e6 142e6 0.2 layers 5 fracture no"
LUDWIK9 = "plastic ludwik 195e6 142e6 0.2 layers 9 fracture no"
#: the square tube's law: the twist moment from Ludwik shear points too
LUDWIK9_TWIST = "plastic ludwik 195e6 142e6 0.2 layers 9 twist plastic fracture no"

#: the plastic-flow motion (``Variant.motion == "flow"``): nominal membrane strain per
#: step of every bond (biaxial stretching about the plate's centre), in the warm-up and
#: the timed run; the bending rotation adds FLOW_BENDING of it at the outer fibres
FLOW_WARMUP_STRAIN = 1.5e-3
FLOW_STRAIN = 2e-4
FLOW_BENDING = 0.5
#: the twist of ``motion="twist flow"``: the shear points' e = gamma / sqrt3 at the surface
#: grows by FLOW_TWIST of the membrane strain per step (past the first yield in the warm-up)
FLOW_TWIST = 0.5
#: density factor of the flow decks: the bonds' forces change the prescribed motion by
#: about 1e-6 of itself per step, so that the motion is kinematic
FLOW_DENSITY_FACTOR = 1e6


#: ``Variant.motion``: the elastic range, sustained flow, and the flow with every bond
#: twisting as well
MOTIONS = ("elastic", "flow", "twist flow")


def _default_integrator(style: str) -> str:
    return "nve/dem/shell" if style == "dem/shell" else "nve/bpm/sphere"


@dataclass(frozen=True)
class Variant:
    """One timed configuration: a bond style, and for ``dem/shell`` its material mode,
    bond_coeff keywords and whether ``fix dem/shell/poisson`` is on; the integrator
    (``fix nve/dem/shell`` for dem/shell, the stock ``fix nve/bpm/sphere`` for the
    peers, as each is used)."""

    style: str
    mode: str = "elastic"
    poisson: bool = False
    keywords: str = ""
    integrator: str = ""
    motion: str = "elastic"

    def __post_init__(self) -> None:
        if not self.integrator:
            object.__setattr__(self, "integrator", _default_integrator(self.style))
        if self.motion not in MOTIONS:
            raise ValueError(f"motion = {self.motion!r}: expected one of "
                             f"{', '.join(map(repr, MOTIONS))}")

    @property
    def flows(self) -> bool:
        """Whether the motion is a sustained plastic flow (see `_flow_run`)."""
        return self.motion != "elastic"

    @property
    def label(self) -> str:
        """``style:mode`` with ``+poisson`` when the fix is on and ``@integrator`` when it
        is not the style's default."""
        return (f"{self.style}:{self.mode}" + ("+poisson" if self.poisson else "")
                + ("" if self.integrator == _default_integrator(self.style)
                   else f"@{self.integrator}")
                + ("" if self.motion == "elastic" else f" {self.motion}"))


#: what ``demshell perf`` times: the plastic modes in their elastic range (small motion:
#: the cost of carrying the law) and in sustained plastic flow (``motion="flow"``, see
#: `_flow_run`: the same flow for every variant, every bond yielding every step)
VARIANTS = (
    Variant("dem/shell"),
    Variant("dem/shell", integrator="nve/bpm/sphere"),   # the whole step with the stock one
    Variant("dem/shell", poisson=True),
    Variant("dem/shell", "perfect", keywords=PERFECT),
    Variant("dem/shell", "perfect", poisson=True, keywords=PERFECT),
    Variant("dem/shell", "ludwik5", keywords=LUDWIK5),
    Variant("dem/shell", "ludwik5", poisson=True, keywords=LUDWIK5),
    Variant("dem/shell", "ludwik9", poisson=True, keywords=LUDWIK9),
    Variant("dem/shell", motion="flow"),
    Variant("dem/shell", "perfect", keywords=PERFECT, motion="flow"),
    Variant("dem/shell", "perfect", poisson=True, keywords=PERFECT, motion="flow"),
    Variant("dem/shell", "ludwik5", keywords=LUDWIK5, motion="flow"),
    Variant("dem/shell", "ludwik5", poisson=True, keywords=LUDWIK5, motion="flow"),
    Variant("dem/shell", "ludwik9", keywords=LUDWIK9, motion="flow"),
    Variant("dem/shell", "ludwik9", poisson=True, keywords=LUDWIK9, motion="flow"),
    Variant("dem/shell", "ludwik9-twist", poisson=True, keywords=LUDWIK9_TWIST, motion="twist flow"),
    Variant("bpm/rotational"),
    Variant("harmonic"),
)


@dataclass(frozen=True)
class PerfRecord:
    """Medians over the repetitions of one variant on one lattice and rank count."""

    style: str
    mode: str
    poisson: bool
    integrator: str
    label: str
    particles: int
    bonds: int
    ranks: int
    steps: int
    repeats: int
    ns_per_bond_step: float
    ns_spread: tuple[float, float]
    particle_steps_per_s: float
    particle_steps_spread: tuple[float, float]
    integrator_share: float
    peak_rss_bytes: int
    memory_per_particle_bytes: float
    ratio_to_bpm: float | None
    whole_step_ratio_to_bpm: float | None
    plugin: str          # the plugin build(s) the runs loaded (see plugin_provenance)
    motion: str = "elastic"
    #: flow variants: the smallest fraction of bonds that yielded in the step before and
    #: the step after the timed run (over the repetitions); None for the elastic motion
    yielding_fraction: float | None = None
    #: twist flow: the same for the bonds whose twist moment yielded
    twist_yielding_fraction: float | None = None


def steps_for(particles: int, *, particle_steps: int = PARTICLE_STEPS_PER_RUN) -> int:
    """Timed steps of a run on `particles` particles: about `particle_steps` in all.

    Parameters
    ----------
    particles : int
        Particles of the lattice, >= 1.
    particle_steps : int, optional
        Particle-steps of one run.

    Returns
    -------
    int
        ``particle_steps / particles`` rounded, at least `MIN_STEPS`.
    """
    if particles < 1 or particle_steps < 1:
        raise ValueError(f"particles = {particles!r} and particle_steps = {particle_steps!r} "
                         "must be >= 1")
    return max(int(round(particle_steps / particles)), MIN_STEPS)


def _type_rest_lengths(model: ShellModel) -> list[tuple[int, float, float, float]]:
    """(type, width, stiffness factor, rest length) of every bond type `write_data` writes.

    Raises
    ------
    ValueError
        If the bonds of one type have different rest lengths (a peer style's constants
        are per type and depend on d0).
    """
    types, table = _bond_type_table(model, 1e-9)   # write_data's default tolerance
    lengths = model.bond_lengths
    rows = []
    for t in table:
        d0 = lengths[types == t.type]
        if float(np.ptp(d0)) > 1e-9 * float(d0.max()):
            raise ValueError(f"bond type {t.type} (width {t.width!r}) has rest lengths from "
                             f"{float(d0.min())!r} to {float(d0.max())!r}; a peer style needs "
                             "one rest length per type")
        rows.append((t.type, t.width, t.stiffness_factor, float(d0.mean())))
    return rows


def peer_bond_block(style: str, model: ShellModel) -> str:
    """LAMMPS commands that replace a deck's ``dem/shell`` bonds by a peer style.

    ``bpm/rotational`` gets, per bond type of width b and rest length d0, the springs of
    ``dem/shell`` (:func:`demshell.section.bond_stiffness`): k_r = E b h / d0 (normal),
    k_s = 2 G b h / d0 (shear, on the bond's transverse displacement relative to the mean
    of the two particles' rotations, as dem/shell's), k_t = G b h^3 / (6 d0) (twist) and
    k_b = E b h^3 / (12 d0) (dem/shell's out-of-plane bending; bpm/rotational has one
    bending spring for both axes, so its in-plane bending spring is this too, instead of
    E h b^3 / (12 d0)); no breaking, no damping. ``harmonic`` gets K = k_r / 2 (LAMMPS'
    K includes the 1/2) and r0 = d0.

    Parameters
    ----------
    style : str
        ``"bpm/rotational"`` or ``"harmonic"``.
    model : ShellModel
        The model the deck was written from.

    Returns
    -------
    str
        ``special_bonds`` (bpm/rotational), ``bond_style`` and one ``bond_coeff`` per type.
    """
    m = model.material
    rows = _type_rest_lengths(model)
    if style == "bpm/rotational":
        lines = ["special_bonds   lj 0 1 1 coul 1 1 1",
                 "bond_style      bpm/rotational break no smooth no"]
        for t, width, factor, d0 in rows:
            k = bond_stiffness(E=m.E * factor, nu=m.nu, thickness=model.thickness, width=width,
                               d0=d0)
            lines.append(f"bond_coeff      {t} {float(k.normal)!r} {float(k.shear)!r} "
                         f"{float(k.twist)!r} {float(k.bending)!r} 1 1 1 1 0 0 0 0")
        return "\n".join(lines) + "\n"
    if style == "harmonic":
        lines = ["bond_style      harmonic"]
        for t, width, factor, d0 in rows:
            k = bond_stiffness(E=m.E * factor, nu=m.nu, thickness=model.thickness, width=width,
                               d0=d0)
            lines.append(f"bond_coeff      {t} {0.5 * float(k.normal)!r} {d0!r}")
        return "\n".join(lines) + "\n"
    raise ValueError(f"style = {style!r}: expected 'bpm/rotational' or 'harmonic'")


def _timed_run(steps: int, dt: float, integrator: str) -> str:
    return "\n".join([
        "variable        vz atom 0.05*sin(PI*x/0.01)*cos(PI*y/0.013)",
        "velocity        all set 0.01 -0.02 v_vz",
        f"timestep        {dt!r}",
        f"fix             integrate all {integrator}",
        "thermo          0",
        f"run             {WARMUP_STEPS}",
        f"run             {steps}",
    ]) + "\n"


#: yielding-fraction dumps of a flow deck: before and after the timed run
YIELD_DUMPS = ("yield_start", "yield_end")


def _flow_rates(strain: float, dt: float, n: int, dx: float, thickness: float, *,
                twist: bool = False) -> list[str]:
    """Velocity and spin of the flow motion at `strain` per step (see `_flow_run`)."""
    centre = 0.5 * (n - 1) * dx
    rate = strain / dt                                   # homogeneous stretching
    spin = FLOW_BENDING * strain * dx / (thickness * dt)   # +-spin: bending 2 spin dt per step
    # +-twist_spin: twist 2 twist_spin dt per step, e = h theta_t / (sqrt3 d0) at the surface
    twist_spin = (float(np.sqrt(3.0) * FLOW_TWIST * strain * dx / (2.0 * thickness * dt))
                  if twist else 0.0)
    return [
        f"variable        vx atom {rate!r}*(x-{centre!r})",
        f"variable        vy atom {rate!r}*(y-{centre!r})",
        f"variable        wx atom ({spin!r}+{twist_spin!r}*v_column)*v_row",
        f"variable        wy atom ({spin!r}+{twist_spin!r}*v_row)*v_column",
        "velocity        all set v_vx v_vy 0.0",
        "set             group all omega v_wx v_wy 0.0",
    ]


def _yield_check(name: str, label: str) -> list[str]:
    """One step with the per-bond plastic strain, twist and twist moment (b13, b4, b8)
    dumped before and after it (two frames of one file)."""
    path = f"{name}_{label}.dump"
    return [
        f"dump            {name} all local 1 {path} c_yieldstate[*]",
        f"dump_modify     {name} format float %.17g",
        "run             1",
        f"undump          {name}",
    ]


def _flow_run(steps: int, dt: float, integrator: str, *, n: int, dx: float, thickness: float,
              label: str, twist: bool = False) -> str:
    """Sustained plastic flow of every bond: the n x n plate (node IDs row by row) is
    stretched biaxially about its centre at FLOW_STRAIN per step (v = rate (x - centre),
    the same nominal strain increment for every bond) and bent by spins of alternating
    sign along each row and column (x bonds bend about y, y bonds about x, every bond
    by 2 spin dt per step, FLOW_BENDING of the stretch at the outer fibres; no mean
    rotation, so no shear). The fibres' strains all grow monotonically: after the warm-up
    at FLOW_WARMUP_STRAIN per step every fibre of every bond is past yield and stays on
    its yield surface. With `twist`, the spins of each row (column) alternate in size
    along it, spin +- twist_spin, which twists every x (y) bond by 2 twist_spin dt per step
    with still no mean rotation across a bond (see `_flow_rates`): the shear points'
    strains grow monotonically too, the surface points past yield from the warm-up. The
    heavy particles (FLOW_DENSITY_FACTOR) keep the motion as set. A step before and after
    the timed run dumps b13 (mean plastic strain), b4 and b8 (twist and twist moment)
    before and after it, to count the bonds that yield (see `yielding_fraction`,
    `twist_yielding_fraction`); the timed run is the last but one."""
    return "\n".join([
        f"variable        column atom 1-2*(((id-1)%{n})%2)",
        f"variable        row atom 1-2*(floor((id-1)/{n})%2)",
        # the bonds are the same all run: no rebuild of the lists during a run
        "neigh_modify    once yes",
        "compute         yieldstate all bond/local b13 b4 b8",
        f"timestep        {dt!r}",
        f"fix             integrate all {integrator}",
        "thermo          0",
        *_flow_rates(FLOW_WARMUP_STRAIN, dt, n, dx, thickness, twist=twist),
        f"run             {WARMUP_STEPS}",
        *_flow_rates(FLOW_STRAIN, dt, n, dx, thickness, twist=twist),
        *_yield_check(YIELD_DUMPS[0], label),
        f"run             {steps}",
        *_yield_check(YIELD_DUMPS[1], label),
    ]) + "\n"


def _deck_tag(variant: Variant) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", variant.label)


def _write_decks(n: int, folder: Path, variants: tuple[Variant, ...],
                 steps: int) -> tuple[dict[Variant, Path], dict]:
    """Data files of the n x n plate (the flow decks' with heavy particles) and one deck
    per variant in `folder`."""
    import dataclasses

    folder.mkdir(parents=True, exist_ok=True)
    dx, thickness = 1e-3, 1e-3
    model = plate(nx=n, ny=n, dx=dx, thickness=thickness, material=ALUMINIUM_A6063_T6)
    info = write_data(model, folder / "plate.data")
    dt = 0.5 * critical_timestep(model)
    if any(v.flows for v in variants):
        heavy = dataclasses.replace(ALUMINIUM_A6063_T6,
                                    rho=ALUMINIUM_A6063_T6.rho * FLOW_DENSITY_FACTOR)
        write_data(plate(nx=n, ny=n, dx=dx, thickness=thickness, material=heavy),
                   folder / "plate_flow.data")
    decks = {}
    for variant in variants:
        header = "" if variant.style == "dem/shell" else peer_bond_block(variant.style, model)
        if variant.poisson:
            header += "fix             poisson all dem/shell/poisson\n"
        tag = _deck_tag(variant)
        deck = folder / f"perf_{tag}.in"
        if variant.flows:
            run = _flow_run(steps, dt, variant.integrator, n=n, dx=dx, thickness=thickness,
                            label=tag, twist=variant.motion == "twist flow")
            data = "plate_flow.data"
        else:
            run, data = _timed_run(steps, dt, variant.integrator), "plate.data"
        write_deck(model, deck, data_file=data, bond_types=info["bond_types"],
                   header=header, run_block=run)
        if variant.keywords:
            lines = [line + " " + variant.keywords if line.startswith("bond_coeff") else line
                     for line in deck.read_text().splitlines()]
            deck.write_text("\n".join(lines) + "\n")
        decks[variant] = deck
    return decks, info


def _local_frames(path: Path) -> list[np.ndarray]:
    """Every frame of a LAMMPS local dump: a row per bond, its columns."""
    frames = []
    lines = Path(path).read_text().splitlines()
    k = 0
    while k < len(lines):
        if not lines[k].startswith("ITEM: TIMESTEP"):
            raise ValueError(f"{path}: line {k + 1} is not a frame header: {lines[k]!r}")
        count = int(lines[k + 3])
        rows = lines[k + 9:k + 9 + count]
        frames.append(np.array([[float(v) for v in row.split()] for row in rows])
                      .reshape(count, -1))
        k += 9 + count
    return frames


def _check_frames(path: Path) -> list[np.ndarray]:
    frames = _local_frames(path)
    if len(frames) != 2 or frames[0].shape != frames[1].shape or frames[0].size == 0:
        raise ValueError(f"{path}: expected two frames of the same bonds, got "
                         f"{[f.shape[0] for f in frames]}")
    return frames


def yielding_fraction(path: Path) -> float:
    """Fraction of the bonds whose mean plastic strain (b13, the first column) changed
    between the two frames of a local dump one step apart (see `_yield_check`): the bonds
    in which some fibre yielded in that step."""
    before, after = _check_frames(path)
    return float(np.count_nonzero(after[:, 0] != before[:, 0])) / before.shape[0]


def twist_yielding_fraction(path: Path) -> float:
    """Fraction of the bonds whose twist moment (b8) grew by less than its secant
    stiffness times the twist increment (b4) in that step, (1 - 1e-6) M dtheta / theta:
    under a twist growing from zero, the bonds whose shear points yielded (elastic, the
    tangent is the secant k_t; past yield the hardening curve is concave)."""
    before, after = _check_frames(path)
    theta, moment = before[:, 1], before[:, 2]
    if np.any(theta == 0.0):
        raise ValueError(f"{path}: a bond has no twist: not a twist flow")
    grew = (after[:, 2] - moment) / (after[:, 1] - theta)
    return float(np.count_nonzero(grew < (1.0 - 1e-6) * moment / theta)) / before.shape[0]


# not anchored: mpirun may forward the ranks' lines without the newline between them
_RSS_LINE = re.compile(rf"{MARKER} (\d+) (\d+)")


def peak_rss_bytes(stderr: str, *, ranks: int) -> int:
    """Sum of the peak RSS lines that :mod:`demshell._peak_rss` printed, in bytes.

    Raises
    ------
    ValueError
        If there are not `ranks` such lines.
    """
    found = _RSS_LINE.findall(stderr)
    if len(found) != ranks:
        raise ValueError(f"found {len(found)} peak-RSS lines for {ranks} rank(s)")
    return sum(int(kib) for _, kib in found) * 1024


#: runs each rank's LAMMPS binary under the peak-RSS wrapper
LAUNCHER = (sys.executable, "-m", "demshell._peak_rss")


def _run(deck: Path, ranks: int) -> tuple[str, int, str]:
    """Screen output, peak RSS (bytes) and plugin build of one run."""
    plugin = plugin_provenance()
    proc = run_lammps(deck, np=ranks, cwd=deck.parent, launcher=LAUNCHER)
    return proc.stdout, peak_rss_bytes(proc.stderr, ranks=ranks), plugin


def _spread(values: list[float]) -> tuple[float, float]:
    return (min(values), max(values))


def measure(*, workdir: Path, sizes: tuple[int, ...] = SIZES, ranks: tuple[int, ...] = (1, 2),
            repeats: int = 3, variants: tuple[Variant, ...] = VARIANTS,
            particle_steps: int = PARTICLE_STEPS_PER_RUN, progress: bool = True) -> list[PerfRecord]:
    """Time every variant on n x n plates for every n in `sizes` and every rank count.

    Parameters
    ----------
    workdir : pathlib.Path
        Folder for the data files, decks and logs (one subfolder per size).
    sizes : tuple of int
        Nodes per side, each > `BASELINE_N`.
    ranks : tuple of int
        MPI rank counts.
    repeats : int
        Alternating repetitions; medians are reported.
    variants : tuple of Variant
        What to time; a ``bpm/rotational`` variant gives the ratios.
    particle_steps : int
        Particle-steps of one timed run (see :func:`steps_for`).
    progress : bool
        Show a progress bar.

    Returns
    -------
    list of PerfRecord
        By size, rank count, then variant.
    """
    from tqdm import tqdm

    if repeats < 1:
        raise ValueError(f"repeats = {repeats!r} must be >= 1")
    for n in sizes:
        if n <= BASELINE_N:
            raise ValueError(f"size {n!r} must exceed the {BASELINE_N} nodes per side of the "
                             "memory baseline plate")
    for r in ranks:
        if r < 1:
            raise ValueError(f"ranks {r!r} must be >= 1")
    workdir = Path(workdir)
    base_steps = MIN_STEPS
    base_decks, base_info = _write_decks(BASELINE_N, workdir / f"n{BASELINE_N}", variants,
                                         base_steps)
    total = len(variants) * len(ranks) * (1 + repeats * len(sizes))
    records = []
    with tqdm(total=total, unit="run", disable=not progress) as bar:
        baseline = {}
        for r in ranks:
            for v in variants:
                bar.set_postfix_str(f"baseline {v.label} np {r}")
                baseline[v, r] = _run(base_decks[v], r)[1]
                bar.update()
        for n in sizes:
            steps = steps_for(n * n, particle_steps=particle_steps)
            decks, info = _write_decks(n, workdir / f"n{n}", variants, steps)
            samples: dict[tuple[Variant, int], list[tuple[dict, int, str]]] = {
                (v, r): [] for v in variants for r in ranks}
            for _ in range(repeats):
                for r in ranks:
                    for v in variants:
                        bar.set_postfix_str(f"{info['natoms']} particles {v.label} np {r}")
                        out, rss, plugin = _run(decks[v], r)
                        figures = timing_figures(
                            out, bonds=info["nbonds"], particles=info["natoms"], steps=steps,
                            ranks=r, run=-2 if v.flows else -1)
                        dumps = [decks[v].parent / f"{name}_{_deck_tag(v)}.dump"
                                 for name in YIELD_DUMPS]
                        if v.flows:
                            figures["yielding_fraction"] = min(map(yielding_fraction, dumps))
                        if v.motion == "twist flow":
                            figures["twist_yielding_fraction"] = min(map(twist_yielding_fraction, dumps))
                        samples[v, r].append((figures, rss, plugin))
                        bar.update()
            for r in ranks:
                records += _records(samples, r, variants, info, steps, repeats,
                                    baseline, base_info["natoms"])
    return records


def _records(samples: dict, r: int, variants: tuple[Variant, ...], info: dict, steps: int,
             repeats: int, baseline: dict, base_particles: int) -> list[PerfRecord]:
    """PerfRecords of one size and rank count from the runs' figures, peak RSS and builds."""
    median = {}
    for v in variants:
        figures = [f for f, _, _ in samples[v, r]]
        median[v] = {key: statistics.median(f[key] for f in figures) for key in figures[0]}
    peers = [v for v in variants if v.style == "bpm/rotational"]
    bpm = median[peers[0]] if peers else None
    out = []
    for v in variants:
        figures = [f for f, _, _ in samples[v, r]]
        rss = int(statistics.median(s for _, s, _ in samples[v, r]))
        added = info["natoms"] - base_particles
        out.append(PerfRecord(
            style=v.style, mode=v.mode, poisson=v.poisson, integrator=v.integrator,
            label=v.label,
            particles=info["natoms"], bonds=info["nbonds"], ranks=r, steps=steps,
            repeats=repeats,
            ns_per_bond_step=median[v]["ns_per_bond_step"],
            ns_spread=_spread([f["ns_per_bond_step"] for f in figures]),
            particle_steps_per_s=median[v]["particle_steps_per_s"],
            particle_steps_spread=_spread([f["particle_steps_per_s"] for f in figures]),
            integrator_share=median[v]["integrator_share"],
            peak_rss_bytes=rss,
            memory_per_particle_bytes=(rss - baseline[v, r]) / added,
            ratio_to_bpm=median[v]["ns_per_bond_step"] / bpm["ns_per_bond_step"] if bpm else None,
            whole_step_ratio_to_bpm=(median[v]["particle_steps_per_s"]
                                     / bpm["particle_steps_per_s"]) if bpm else None,
            plugin="; ".join(sorted({p for _, _, p in samples[v, r]})),
            motion=v.motion,
            yielding_fraction=(min(f["yielding_fraction"] for f in figures)
                               if v.flows else None),
            twist_yielding_fraction=(min(f["twist_yielding_fraction"] for f in figures)
                                     if v.motion == "twist flow" else None)))
    return out


def plugin_provenance() -> str:
    """Which ``demshellplugin.so`` is installed now: its hash and build time (the kernel
    changes between commits, the installed plugin need not match the work tree, and a
    shared environment may be reinstalled during a long measurement)."""
    import hashlib

    from ._plugin import PLUGIN_DIR

    path = PLUGIN_DIR / "demshellplugin.so"
    if not path.is_file():
        return f"{path} not found"
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:12]
    built = time.strftime("%Y-%m-%d %H:%M", time.localtime(path.stat().st_mtime))
    return f"demshellplugin.so sha256 {digest}, built {built}"


def describe_builds(plugins: Iterable[str]) -> str:
    """The plugin builds of a report's records (their ``plugin`` fields), with a warning
    when there are several."""
    builds = sorted({b for p in plugins for b in p.split("; ") if b})
    if not builds:
        return "plugin build not recorded"
    if len(builds) == 1:
        return builds[0]
    return ("**several plugin builds (reinstalled during the measurement; each record names "
            "its own)**: " + "; ".join(builds))


def _fmt_ratio(x: float | None, digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def _fmt_yielding(r: PerfRecord) -> str:
    if r.yielding_fraction is None:
        return "–"
    twist = ("" if r.twist_yielding_fraction is None
             else f", twist {100 * r.twist_yielding_fraction:.1f} %")
    return f"{100 * r.yielding_fraction:.1f} %{twist}"


def _markdown(records: list[PerfRecord]) -> str:
    lines = [
        "# Cost per bond-step: dem/shell beside bpm/rotational and harmonic",
        "",
        f"`demshell perf`, {time.strftime('%Y-%m-%d %H:%M')}, {platform.node()} "
        f"({os.cpu_count()} cores), {describe_builds(r.plugin for r in records)}. Square plates, "
        "1 mm spacing, no pair style, "
        "`fix nve/dem/shell` for dem/shell (`@nve/bpm/sphere`: the stock integrator), "
        "`fix nve/bpm/sphere` for the peers; medians over "
        f"{records[0].repeats if records else 0} alternating repetitions (min–max in brackets).",
        "",
        "| variant | particles | ranks | steps | ns per bond-step | × bpm | particle-steps/s "
        "| whole step × bpm | integrator share | memory per particle | yielding |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in records:
        lines.append(
            f"| {r.label} | {r.particles} | {r.ranks} | {r.steps} | {r.ns_per_bond_step:.1f} "
            f"({r.ns_spread[0]:.1f}–{r.ns_spread[1]:.1f}) | {_fmt_ratio(r.ratio_to_bpm)} "
            f"| {r.particle_steps_per_s:.3g} ({r.particle_steps_spread[0]:.3g}–"
            f"{r.particle_steps_spread[1]:.3g}) | {_fmt_ratio(r.whole_step_ratio_to_bpm)} "
            f"| {100 * r.integrator_share:.0f} % | {r.memory_per_particle_bytes:.0f} B "
            f"| {_fmt_yielding(r)} |")
    serial = {(r.label, r.particles): r for r in records if r.ranks == 1}
    speedups = [(r, serial[r.label, r.particles]) for r in records
                if r.ranks > 1 and (r.label, r.particles) in serial]
    if speedups:
        lines += ["", "Throughput on several ranks over serial (particle-steps per second):", "",
                  "| variant | particles | ranks | speed-up |", "|---|---|---|---|"]
        lines += [f"| {r.label} | {r.particles} | {r.ranks} | "
                  f"{r.particle_steps_per_s / s.particle_steps_per_s:.2f} |" for r, s in speedups]
    lines += [
        "",
        "ns per bond-step: the Bond row of LAMMPS' timing breakdown (average over ranks) × "
        "ranks / (bonds × steps), i.e. core time per bond evaluation (on several ranks equal "
        "to serial under perfect scaling; bonds straddling two ranks are computed on both). "
        "particle-steps/s: particles × steps / loop time (whole step, wall clock). "
        "Integrator share: Modify row / loop time (includes fix dem/shell/poisson when on). "
        "Variants marked flow: sustained plastic flow (biaxial stretching at "
        f"{FLOW_STRAIN:g} per step and bending of alternating sign, every fibre loading, "
        "after a warm-up past yield); twist flow: the same with every bond twisting too "
        f"(the shear points' surface strain growing by {FLOW_TWIST:g} of the stretch per step); "
        "yielding: the smallest fraction of bonds whose mean "
        "plastic strain (b13) changed in the step before and the step after the timed run, "
        "twist: whose twist moment (b8) grew by less than its secant stiffness in those steps. "
        "Memory per particle: peak RSS of the LAMMPS processes summed over ranks, less the "
        f"same variant's on a {BASELINE_N} × {BASELINE_N} plate, per particle added.",
        "",
        "![ns per bond-step](perf.png)",
        "",
    ]
    return "\n".join(lines)


def _plot(records: list[PerfRecord], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rank_counts = sorted({r.ranks for r in records})
    labels = list(dict.fromkeys(r.label for r in records))
    fig, axes = plt.subplots(1, len(rank_counts), figsize=(6 * len(rank_counts), 4.5),
                             sharey=True, squeeze=False)
    for ax, ranks in zip(axes[0], rank_counts):
        for label in labels:
            rows = sorted((r for r in records if r.ranks == ranks and r.label == label),
                          key=lambda r: r.particles)
            x = [r.particles for r in rows]
            y = np.array([r.ns_per_bond_step for r in rows])
            err = np.array([[v - r.ns_spread[0] for v, r in zip(y, rows)],
                            [r.ns_spread[1] - v for v, r in zip(y, rows)]])
            peer = label.startswith("bpm/rotational")
            ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=label,
                        color="k" if peer else None, ls="--" if peer else "-",
                        lw=2.5 if peer else 1.2)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("particles")
        ax.set_title("serial" if ranks == 1 else f"mpirun -np {ranks}")
        ax.grid(alpha=0.3, which="both")
    axes[0][0].set_ylabel("ns per bond-step (core time)")
    axes[0][-1].legend(fontsize=7, loc="best")
    fig.suptitle("bond cost per variant and size (bpm/rotational dashed, the reference)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_perf_report(records: list[PerfRecord], out: Path) -> None:
    """Write ``perf.json`` (the records as a list), ``perf.md`` (table) and ``perf.png``
    (ns per bond-step against size, one line per variant, a panel per rank count)."""
    if not records:
        raise ValueError("no records to report")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "perf.json").write_text(json.dumps([asdict(r) for r in records], indent=2,
                                             allow_nan=False) + "\n")
    (out / "perf.md").write_text(_markdown(records))
    _plot(records, out / "perf.png")
