"""Cost per bond-step of ``dem/shell`` beside LAMMPS' ``bpm/rotational`` and ``harmonic``.

All styles run on the same square-plate lattice, in the same invocation, alternating
style by style for several repetitions, so that the machine's drift hits all of them
alike. The figure is the ``Bond`` row of LAMMPS' timing breakdown divided by bonds x
steps; medians and the spread over the repetitions are reported.
"""

from __future__ import annotations

import json
import statistics
from dataclasses import asdict, dataclass
from pathlib import Path

from .generate import ALUMINIUM_A6063_T6, plate, write_data, write_deck
from .runner import run_lammps, timing_breakdown
from .section import bond_stiffness, critical_timestep

__all__ = ["BondCost", "measure_bond_cost", "write_report"]


@dataclass(frozen=True)
class BondCost:
    """Median cost of one bond style on one lattice."""

    style: str
    mode: str
    poisson: bool
    particles: int
    bonds: int
    ranks: int
    steps: int
    ns_per_bond_step: float
    ns_spread: tuple[float, float]
    particle_steps_per_s: float
    ratio_to_bpm: float


def _style_block(style: str, *, kn: float, ks: float, kt: float, kb: float, d0: float) -> str:
    """Bond definitions replacing the deck's dem/shell ones for the peer styles."""
    if style == "bpm/rotational":
        return ("special_bonds lj 0 1 1 coul 1 1 1\n"
                "bond_style bpm/rotational break no smooth no\n"
                f"bond_coeff * {kn!r} {ks!r} {kt!r} {kb!r} 1 1 1 1 0 0 0 0\n")
    if style == "harmonic":
        return f"bond_style harmonic\nbond_coeff * {0.5 * kn!r} {d0!r}\n"
    return ""


def _timed_run(steps: int, dt: float) -> str:
    return "\n".join([
        "variable vz atom 0.05*sin(PI*x/0.01)*cos(PI*y/0.013)",
        "velocity all set 0.01 -0.02 v_vz",
        f"timestep {dt!r}",
        "fix integrate all nve/bpm/sphere",
        "thermo 0",
        "run 10",          # setup and first-touch cost out of the timed run
        f"run {steps}",
    ]) + "\n"


def measure_bond_cost(*, workdir: Path, n: int = 100, steps: int = 500, repeats: int = 3,
                      ranks: int = 1,
                      styles: tuple[str, ...] = ("dem/shell", "bpm/rotational", "harmonic"),
                      ) -> list[BondCost]:
    """Time each style on an n x n plate (spacing 1 mm, h = 1 mm, A6063-T6).

    Parameters
    ----------
    workdir : pathlib.Path
        Folder for the data file, decks and logs.
    n : int
        Nodes per side.
    steps : int
        Timed steps per run.
    repeats : int
        Alternating repetitions; medians are reported.
    ranks : int
        MPI ranks.
    styles : tuple of str
        Styles to time; ``bpm/rotational`` must be among them for the ratio.
    """
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    d = 1e-3
    model = plate(nx=n, ny=n, dx=d, thickness=1e-3, material=ALUMINIUM_A6063_T6)
    info = write_data(model, workdir / "plate.data")
    m = model.material
    k = bond_stiffness(E=m.E, nu=m.nu, thickness=model.thickness, width=d, d0=d)
    dt = 0.5 * critical_timestep(model)
    decks = {}
    for style in styles:
        deck = workdir / f"perf_{style.replace('/', '_')}.in"
        write_deck(model, deck, data_file="plate.data", bond_types=info["bond_types"],
                   header=_style_block(style, kn=float(k.normal), ks=float(k.shear),
                                       kt=float(k.twist), kb=float(k.bending), d0=d),
                   run_block=_timed_run(steps, dt))
        decks[style] = deck

    bond_ns: dict[str, list[float]] = {s: [] for s in styles}
    total_s: dict[str, list[float]] = {s: [] for s in styles}
    for _ in range(repeats):
        for style in styles:
            out = run_lammps(decks[style], np=ranks, cwd=workdir).stdout
            timing = timing_breakdown(out)[-1]
            bond_ns[style].append(timing["Bond"] / (info["nbonds"] * steps) * 1e9)
            total_s[style].append(sum(timing.values()))

    bpm = statistics.median(bond_ns["bpm/rotational"]) if "bpm/rotational" in bond_ns else float("nan")
    return [BondCost(style=s, mode="elastic", poisson=False, particles=info["natoms"],
                     bonds=info["nbonds"], ranks=ranks, steps=steps,
                     ns_per_bond_step=statistics.median(bond_ns[s]),
                     ns_spread=(min(bond_ns[s]), max(bond_ns[s])),
                     particle_steps_per_s=info["natoms"] * steps / statistics.median(total_s[s]),
                     ratio_to_bpm=statistics.median(bond_ns[s]) / bpm)
            for s in styles]


def write_report(records: list[BondCost], path: Path) -> None:
    """Write the records as a JSON list."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps([asdict(r) for r in records], indent=2) + "\n")
