"""Impact scenes of the paper: case folders with a data file and a LAMMPS deck.

A scene writes ``<name>.data`` and ``<name>.in`` into a folder; the deck runs directly
(``mpirun -np 2 lmp -in <name>.in`` from that folder) and records the thermo columns that
:mod:`demshell.bench` analyses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from .generate import ALUMINIUM_A6063_T6, Material, cylinder, write_data, write_deck
from .section import critical_timestep

__all__ = ["CylinderImpact", "CaseFiles", "write_cylinder_case", "THERMO_COLUMNS"]

#: thermo columns of the impact decks, in order
THERMO_COLUMNS = ("step", "time", "wall_position", "wall_velocity", "wall_force", "contacts",
                  "wall_kinetic", "contact_energy", "contact_loss", "wall_work",
                  "kinetic", "rotational", "elastic", "plastic_work")


@dataclass(frozen=True)
class CylinderImpact:
    """The paper's thin-cylinder impact (Tables 3-4): A6063-T6 tube 100 x 17 x 0.6 mm,
    bottom ring clamped, a 55 g rigid wall hits the top at 60 m/s.

    ``outer_diameter`` is the tube's outer diameter (the shell mid-surface has
    D - h = 16.4 mm). Material: Ludwik hardening sigma~ = 195 MPa + 142 MPa eps_p^0.2 with
    ``layers`` points through the thickness and Poisson coupling; the paper gives no
    fracture strain for this tube, so fracture is off unless ``fracture`` is set.
    ``self_contact`` makes non-bonded particles repel within one wall thickness
    (``pair_style bpm/spring``, ``special_bonds lj 0 1 1``: bonded neighbours excluded),
    so that folds touching do not pass through each other; off by default, as in the paper.
    """

    n_around: int = 39
    n_along: int = 68
    length: float = 100e-3
    outer_diameter: float = 17e-3
    thickness: float = 0.6e-3
    material: Material = ALUMINIUM_A6063_T6
    sigma_y: float = 195e6
    hardening_K: float = 142e6
    hardening_n: float = 0.2
    layers: int = 9
    fracture: float | None = None
    poisson: bool = True
    self_contact: bool = False         # folds touching: pair_style bpm/spring, bonded pairs excluded
    wall_mass: float = 0.055
    wall_speed: float = 60.0
    timestep: float | None = None      # default: TIMESTEP_SAFETY x estimated critical step
    duration: float = 4e-3             # upper bound; the run stops when the wall does
    snapshot_interval: float = 5e-5    # simulated time between shape dumps
    thermo_interval: float = 1e-6      # simulated time between thermo rows

    def __post_init__(self) -> None:
        for name in ("length", "outer_diameter", "thickness", "sigma_y", "wall_mass",
                     "wall_speed", "duration"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0")
        if self.timestep is not None and not (self.timestep > 0):
            raise ValueError(f"timestep = {self.timestep!r} must be > 0 (or None for the estimate)")
        if self.fracture is not None and not (self.fracture > self.sigma_y / self.material.E):
            raise ValueError(f"fracture = {self.fracture!r} must exceed the yield strain "
                             f"{self.sigma_y / self.material.E!r}")
        for name in ("snapshot_interval", "thermo_interval"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)!r} must be > 0")

    @property
    def elements(self) -> int:
        return self.n_around * self.n_along

    @property
    def kinetic_energy(self) -> float:
        return 0.5 * self.wall_mass * self.wall_speed**2


#: fraction of the estimated critical step used by default
TIMESTEP_SAFETY = 0.5


@dataclass(frozen=True)
class CaseFiles:
    """What a scene wrote: its folder, deck, data file, and the run's step and length."""

    folder: Path
    deck: Path
    data: Path
    timestep: float
    steps: int
    thermo_every: int
    critical_timestep: float


def _law(case: CylinderImpact) -> str:
    fracture = "no" if case.fracture is None else repr(case.fracture)
    return (f"plastic ludwik {case.sigma_y!r} {case.hardening_K!r} {case.hardening_n!r} "
            f"layers {case.layers} fracture {fracture}")


def write_cylinder_case(case: CylinderImpact, folder: Path, *, name: str = "cylinder") -> CaseFiles:
    """Write the tube impact's data file and deck into `folder`."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    model = cylinder(n_around=case.n_around, n_along=case.n_along, length=case.length,
                     outer_diameter=case.outer_diameter, thickness=case.thickness,
                     material=case.material)
    info = write_data(model, folder / f"{name}.data")
    dt_crit = critical_timestep(model)
    dt = case.timestep or TIMESTEP_SAFETY * dt_crit
    steps = int(math.ceil(case.duration / dt))
    thermo_every = max(int(round(case.thermo_interval / dt)), 1)
    dump_every = max(int(round(case.snapshot_interval / dt)), 1)
    half = 0.5 * case.thickness
    wall_z = case.length + half       # touching the top ring's contact surface
    contact = [
        "special_bonds   lj 0 1 1 coul 1 1 1",
        "pair_style      bpm/spring",
        # stiffness of a normal spring; contact within one wall thickness, damped lightly
        f"pair_coeff      * * {case.material.E * case.thickness!r} {case.thickness!r} 0.0",
    ] if case.self_contact else []
    run = "\n".join([
        *contact,
        "group           mobile subtract all clamped",
        f"timestep        {dt!r}",
        "fix             integrate mobile nve/bpm/sphere",
        "fix             poisson all dem/shell/poisson" if case.poisson else "",
        f"fix             wall all dem/shell/wall 0 0 {wall_z!r} 0 0 -1 mass {case.wall_mass!r} "
        f"velocity {case.wall_speed!r} radius {half!r}",
        "compute         ekin all ke",
        "compute         erot all erotate/sphere",
        "compute         epot all pe",
        "compute         bondstate all bond/local b11",
        "compute         plastic all reduce sum c_bondstate inputs local",
        "thermo_style    custom step time f_wall[1] f_wall[2] f_wall[3] f_wall[4] f_wall[5] "
        "f_wall[6] f_wall[7] f_wall[8] c_ekin c_erot c_epot c_plastic",
        "thermo_modify   format float %.10g norm no",
        f"thermo          {thermo_every}",
        f"dump            shape all custom {dump_every} shape.*.dump id x y z",
        "dump_modify     shape sort id format float %.10g",
        # the wall stops, then rebounds: the crush is over
        "variable        wall_speed equal f_wall[2]",
        f"fix             stop all halt {thermo_every} v_wall_speed <= 0.0 error continue",
        f"run             {steps}",
        "write_dump      all custom final.dump id x y z modify sort id format float %.10g",
    ]) + "\n"
    deck = folder / f"{name}.in"
    write_deck(model, deck, data_file=f"{name}.data", bond_types=info["bond_types"],
               run_block=run)
    law = _law(case)
    lines = [line + " " + law if line.startswith("bond_coeff") else line
             for line in deck.read_text().splitlines()]
    deck.write_text("\n".join(lines) + "\n")
    return CaseFiles(folder=folder, deck=deck, data=folder / f"{name}.data", timestep=dt,
                     steps=steps, thermo_every=thermo_every, critical_timestep=dt_crit)
