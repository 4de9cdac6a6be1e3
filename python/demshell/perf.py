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


@dataclass(frozen=True)
class Variant:
    """One timed configuration: a bond style, and for dem/shell its material mode,
    bond_coeff keywords and whether fix dem/shell/poisson is on."""

    style: str
    mode: str = "elastic"
    poisson: bool = False
    keywords: str = ""

    @property
    def label(self) -> str:
        return f"{self.style}:{self.mode}" + ("+poisson" if self.poisson else "")


#: what `demshell perf` times; plastic modes here stay in their elastic range (small
#: motion), so this is the cost of carrying the law, not of plastic flow
VARIANTS = (
    Variant("dem/shell"),
    Variant("dem/shell", poisson=True),
    Variant("dem/shell", "perfect", keywords="plastic perfect stress 195e6 fracture no"),
    Variant("dem/shell", "ludwik5", keywords="plastic ludwik 195e6 142e6 0.2 layers 5 fracture no"),
    Variant("dem/shell", "ludwik9", keywords="plastic ludwik 195e6 142e6 0.2 layers 9 fracture no"),
    Variant("bpm/rotational"),
    Variant("harmonic"),
)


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
                      ranks: int = 1, variants: tuple[Variant, ...] = VARIANTS) -> list[BondCost]:
    """Time each variant on an n x n plate (spacing 1 mm, h = 1 mm, A6063-T6).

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
    variants : tuple of Variant
        What to time; a ``bpm/rotational`` variant gives the ratios.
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
    for variant in variants:
        deck = workdir / f"perf_{variant.label.replace('/', '_').replace(':', '_').replace('+', '_')}.in"
        header = _style_block(variant.style, kn=float(k.normal), ks=float(k.shear),
                              kt=float(k.twist), kb=float(k.bending), d0=d)
        if variant.poisson:
            header += "fix poisson all dem/shell/poisson\n"
        write_deck(model, deck, data_file="plate.data", bond_types=info["bond_types"],
                   header=header, run_block=_timed_run(steps, dt))
        if variant.keywords:
            lines = [line + " " + variant.keywords if line.startswith("bond_coeff") else line
                     for line in deck.read_text().splitlines()]
            deck.write_text("\n".join(lines) + "\n")
        decks[variant] = deck

    bond_ns: dict[Variant, list[float]] = {v: [] for v in variants}
    total_s: dict[Variant, list[float]] = {v: [] for v in variants}
    for _ in range(repeats):
        for variant in variants:
            out = run_lammps(decks[variant], np=ranks, cwd=workdir).stdout
            timing = timing_breakdown(out)[-1]
            bond_ns[variant].append(timing["Bond"] / (info["nbonds"] * steps) * 1e9)
            total_s[variant].append(sum(timing.values()))

    peers = [v for v in variants if v.style == "bpm/rotational"]
    bpm = statistics.median(bond_ns[peers[0]]) if peers else float("nan")
    return [BondCost(style=v.style, mode=v.mode, poisson=v.poisson, particles=info["natoms"],
                     bonds=info["nbonds"], ranks=ranks, steps=steps,
                     ns_per_bond_step=statistics.median(bond_ns[v]),
                     ns_spread=(min(bond_ns[v]), max(bond_ns[v])),
                     particle_steps_per_s=info["natoms"] * steps / statistics.median(total_s[v]),
                     ratio_to_bpm=statistics.median(bond_ns[v]) / bpm)
            for v in variants]


def write_report(records: list[BondCost], path: Path) -> None:
    """Write the records as a JSON list."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps([asdict(r) for r in records], indent=2) + "\n")
