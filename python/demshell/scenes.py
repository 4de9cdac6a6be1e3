"""Impact scenes of the paper: case folders with a data file and a LAMMPS deck.

A scene writes ``<name>.data`` and ``<name>.in`` into a folder; the deck runs directly
(``mpirun -np 2 lmp -in <name>.in`` from that folder) and records the thermo columns that
:mod:`demshell.impact` analyses.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

from .aircraft import DEFAULT_SPACING, AircraftModel, aircraft
from .generate import cylinder, graded_rings
from .lammps_input import write_data, write_deck
from .model import ALUMINIUM_A6063_T6, Material
from .runner import timestep_estimate
from .section import critical_timestep

__all__ = ["AIRCRAFT_THERMO_COLUMNS", "AircraftCaseFiles", "AircraftCrash", "CYLINDER_TIMESTEP_FRACTION", "CylinderImpact",
           "CaseFiles", "DEFAULT_GRID", "PAPER_AIRCRAFT_TIMESTEP", "PAPER_GRID", "write_aircraft_case", "write_cylinder_case",
           "write_impact_case",
           "THERMO_COLUMNS"]

#: thermo columns of the impact decks, in order
THERMO_COLUMNS = ("step", "time", "wall_position", "wall_velocity", "wall_force", "contacts",
                  "wall_kinetic", "contact_energy", "contact_loss", "wall_work",
                  "kinetic", "rotational", "elastic", "plastic_work", "fracture_energy")


#: with a ``timestep_fraction``: steps between two estimates of the critical step
REESTIMATE_EVERY = 1000

#: with ``rank_balance``: steps between two rebalancings of the impact decks' ranks
#: (recursive bisection weighted by the measured time; the folds move along the tube)
REBALANCE_EVERY = 1000
#: the impact decks' rank balancing: cuts by recursive bisection that follow each rank's
#: measured time. Shift balancing would move every atom by an ulp at each rebalancing
#: (README, Rank balance of the tube); bisection leaves the run the same bit for bit
RANK_BALANCE = ("comm_style      tiled",
                f"fix             rebalance all balance {REBALANCE_EVERY} 1.02 rcb weight time 1.0")

#: the paper's mesh of the tube: 39 x 68 = 2652 nearly square cells (squashes; see README)
PAPER_GRID = (39, 68)
#: the default mesh of :class:`CylinderImpact` (the demo): the paper's 2652 elements laid out
#: rings first (:func:`demshell.generate.cylinder_layout`, rings 0.079 R apart): it folds
#: progressively as the finer meshes do; its mean force is not converged (README, Mesh size)
DEFAULT_GRID = (17, 156)
#: the default time step of :class:`CylinderImpact`: this fraction of LAMMPS' estimate of
#: the critical step (the mesh study: the same answer as half the Gershgorin bound)
CYLINDER_TIMESTEP_FRACTION = 0.85


@dataclass(frozen=True, kw_only=True)
class CrushLaw:
    """The tubes' material law and its options (:class:`CylinderImpact`,
    :class:`demshell.impact_square.SquareTubeImpact`): Ludwik hardening sigma~ = sigma_y
    + K eps_p^n (A6063-T6 by default) through ``layers`` points of the thickness and
    ``width_layers`` across the width, the twist moment elastic or from plastic shear
    points (``twist``), optional fracture, the Poisson coupling and its weights,
    self-contact and the ranks' balancing; keyword-only."""

    material: Material = ALUMINIUM_A6063_T6
    sigma_y: float = 195e6
    hardening_K: float = 142e6
    hardening_n: float = 0.2
    layers: int = 9
    width_layers: int = 1              # Ludwik points across the width: 1 (in-plane bending elastic) or 3..16
    twist: str = "elastic"             # the twist moment: "elastic" (the paper's spring) or "plastic" (shear points)
    fracture: float | None = None
    poisson: bool = True
    poisson_weights: str | None = None   # fix dem/shell/poisson weights: None (its default, tangent) or "chord"
    poisson_transverse: str | None = None  # fix dem/shell/poisson transverse: None (its default, symmetric) or "mean"
    self_contact: bool = False         # folds touching: pair_style dem/shell/contact, bonded pairs excluded
    rank_balance: bool = True          # on several ranks: cuts that follow the ranks' time (RANK_BALANCE)
    law: str = "ludwik"               # "ludwik" (per-link 1-D fibres) or "j2" (prototype, plane-stress J2 fibres)

    def _check_law(self) -> None:
        if not isinstance(self.rank_balance, bool):
            raise ValueError(f"rank_balance = {self.rank_balance!r}: expected True (cuts that follow "
                             "the ranks' time) or False (LAMMPS' grid)")
        if self.law not in ("ludwik", "j2"):
            raise ValueError(f"law = {self.law!r}: expected 'ludwik' or 'j2'")
        if self.poisson_weights not in (None, "tangent", "chord"):
            raise ValueError(f"poisson_weights = {self.poisson_weights!r}: expected None, 'tangent' or 'chord'")
        if self.poisson_transverse not in (None, "mean", "symmetric"):
            raise ValueError(f"poisson_transverse = {self.poisson_transverse!r}: expected None, 'mean' "
                             "or 'symmetric'")
        _check_width_layers(self)
        if self.twist not in ("elastic", "plastic"):
            raise ValueError(f"twist = {self.twist!r}: expected 'elastic' (the paper's spring) or "
                             "'plastic' (shear points through the thickness)")
        if self.twist == "plastic" and self.law != "ludwik":
            raise ValueError(f"twist = 'plastic' applies to law 'ludwik' only, not {self.law!r}")
        if self.fracture is not None and not (self.fracture > self.sigma_y / self.material.E):
            raise ValueError(f"fracture = {self.fracture!r} must exceed the yield strain "
                             f"{self.sigma_y / self.material.E!r}")


@dataclass(frozen=True)
class CylinderImpact(CrushLaw):
    """The paper's thin-cylinder impact (Tables 3-4): A6063-T6 tube 100 x 17 x 0.6 mm,
    bottom ring clamped, a 55 g rigid wall hits the top at 60 m/s.

    ``outer_diameter`` is the tube's outer diameter (the shell mid-surface has
    D - h = 16.4 mm). Material: Ludwik hardening sigma~ = 195 MPa + 142 MPa eps_p^0.2 with
    ``layers`` points through the thickness and Poisson coupling; the paper gives no
    fracture strain for this tube, so fracture is off unless ``fracture`` is set.
    ``self_contact`` makes non-bonded particles repel within one wall thickness
    (``pair_style dem/shell/contact``, ``special_bonds lj 0 1 1``: bonded neighbours excluded),
    so that folds touching do not pass through each other; off by default, as in the paper.

    Time step: by default ``timestep_fraction`` (:data:`CYLINDER_TIMESTEP_FRACTION`) of
    LAMMPS' own estimate of the critical step (the largest frequency of the linearised
    lattice with its contacts, ``fix dem/shell/timestep``), estimated again every
    ``reestimate_every`` steps and when more atoms touch the wall. With
    ``timestep_fraction=None`` a fixed step instead: ``timestep`` if given, else
    :data:`TIMESTEP_SAFETY` of the Gershgorin bound :func:`demshell.section.critical_timestep`
    (the default before the mesh study).

    Mesh: ``n_around`` nodes on each of ``n_along`` rings, equally spaced; or, with
    ``grading = (fine, zone, coarse, ratio)``, rings ``fine`` apart over the ``zone`` next
    to the impacted end, growing by ``ratio`` per ring to ``coarse`` towards the clamp
    (:func:`demshell.generate.graded_rings`); ``n_along`` is then the graded ring count
    (leave it out, or give that count).
    """

    n_around: int = DEFAULT_GRID[0]
    n_along: int | None = None         # default DEFAULT_GRID's; with grading: its ring count
    grading: tuple[float, float, float, float] | None = None   # (fine, zone, coarse, ratio), see ring_heights
    length: float = 100e-3
    outer_diameter: float = 17e-3
    thickness: float = 0.6e-3
    imperfection: float = 0.0          # radial amplitude of a seeded imperfection, in wall thicknesses
    imperfection_mode: str = "random"  # "random" (every node, uniform in [-a, a] h) or "axisymmetric"
    imperfection_wavelength: float | None = None   # axisymmetric: a h cos(2 pi (L - z) / wavelength); default Alexander's 2 x 1.35 sqrt(R h)
    imperfection_seed: int = 1
    edge_strips: bool = False          # the end rings' strips at their centroids (ShellModel.edge_strips)
    top_sticks: bool = False           # the top ring cannot slide on the wall (no radial or tangential motion)
    wall_mass: float = 0.055
    wall_speed: float = 60.0
    timestep: float | None = None      # with timestep_fraction=None; default: TIMESTEP_SAFETY x Gershgorin
    timestep_fraction: float | None = CYLINDER_TIMESTEP_FRACTION   # of LAMMPS' estimate; None: a fixed step
    reestimate_every: int = REESTIMATE_EVERY  # ... estimated again every this many steps
    duration: float = 4e-3             # upper bound; the run stops when the wall does
    snapshot_interval: float = 5e-5    # simulated time between shape dumps
    thermo_interval: float = 1e-6      # simulated time between thermo rows

    def __post_init__(self) -> None:
        for name in ("length", "outer_diameter", "thickness", "sigma_y", "wall_mass",
                     "wall_speed", "duration"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0")
        if self.grading is None:
            if self.n_along is None:
                object.__setattr__(self, "n_along", DEFAULT_GRID[1])
        else:
            if len(self.grading) != 4:
                raise ValueError(f"grading = {self.grading!r}: expected (fine, zone, coarse, ratio)")
            object.__setattr__(self, "grading", tuple(float(g) for g in self.grading))
            rings = len(self.ring_heights)
            if self.n_along not in (None, rings):
                raise ValueError(f"n_along = {self.n_along!r} does not match the grading's {rings} rings "
                                 "(leave n_along out with grading)")
            object.__setattr__(self, "n_along", rings)
        if self.timestep is not None and not (self.timestep > 0):
            raise ValueError(f"timestep = {self.timestep!r} must be > 0 (or None for the estimate)")
        _check_timestep_rule(self)
        self._check_law()
        if self.imperfection_mode not in ("random", "axisymmetric"):
            raise ValueError(f"imperfection_mode = {self.imperfection_mode!r}: expected 'random' or 'axisymmetric'")
        if not (math.isfinite(self.imperfection) and self.imperfection >= 0):
            raise ValueError(f"imperfection = {self.imperfection!r} must be finite and >= 0")
        for name in ("snapshot_interval", "thermo_interval"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)!r} must be > 0")

    @property
    def elements(self) -> int:
        return self.n_around * self.n_along

    @property
    def ring_heights(self):
        """Original heights of the rings (m), from the clamp (0) to the impacted end."""
        import numpy as np

        if self.grading is None:
            return np.arange(self.n_along) * (self.length / (self.n_along - 1))
        fine, zone, coarse, ratio = self.grading
        return graded_rings(length=self.length, fine=fine, zone=zone, coarse=coarse, ratio=ratio)

    @property
    def mesh_name(self) -> str:
        """``NAxNL``, or ``NAxNL-graded-FINE-COARSE`` (spacings in um) for a graded tube."""
        if self.grading is None:
            return f"{self.n_around}x{self.n_along}"
        fine, zone, coarse, ratio = self.grading
        return (f"{self.n_around}x{self.n_along}-graded-{fine * 1e6:.0f}-{coarse * 1e6:.0f}"
                f"-zone{zone * 1e3:g}-r{ratio:g}")

    @property
    def kinetic_energy(self) -> float:
        return 0.5 * self.wall_mass * self.wall_speed**2


#: fraction of the estimated critical step used by default
TIMESTEP_SAFETY = 0.5


def _check_timestep_rule(case) -> None:
    fraction = case.timestep_fraction
    if fraction is not None:
        if not (isinstance(fraction, (int, float)) and math.isfinite(fraction) and fraction > 0):
            raise ValueError(f"timestep_fraction = {fraction!r} must be finite and > 0 "
                             "(or None for a fixed step)")
        if case.timestep is not None:
            default = type(case).__dataclass_fields__["timestep_fraction"].default
            raise ValueError("give timestep or timestep_fraction, not both"
                             + (f" (timestep_fraction defaults to {default} here: "
                                "a fixed timestep needs timestep_fraction=None)" if default else ""))
    every = case.reestimate_every
    if not (isinstance(every, int) and every >= 0):
        raise ValueError(f"reestimate_every = {every!r} must be an integer >= 0 (0: at the start only)")


def _check_width_layers(case) -> None:
    """``width_layers``: 1, or 3..16 Ludwik points across the width (law 'ludwik' only)."""
    m = case.width_layers
    if not (isinstance(m, int) and (m == 1 or 3 <= m <= 16)):
        raise ValueError(f"width_layers = {m!r} must be 1 (in-plane bending elastic) or an integer in "
                         "3..16 (Ludwik points across the width)")
    if m > 1 and case.law != "ludwik":
        raise ValueError(f"width_layers = {m} applies to law 'ludwik' only, not {case.law!r}")


def _timestep_fix(case) -> str:
    """The deck's fix dem/shell/timestep line, or none for a fixed step."""
    if case.timestep_fraction is None:
        return ""
    return (f"fix             timestep all dem/shell/timestep {case.timestep_fraction!r} "
            f"every {case.reestimate_every}")


def _initial_timestep(case, deck: Path, dt_crit: float) -> tuple[float, float, str]:
    """The run's first time step, the critical step it refers to, and how it was chosen
    (with a fraction: LAMMPS' estimate at the setup of the deck's run)."""
    if case.timestep:
        return case.timestep, dt_crit, "given"
    if case.timestep_fraction is None:
        return TIMESTEP_SAFETY * dt_crit, dt_crit, f"{TIMESTEP_SAFETY} x the Gershgorin bound"
    found = timestep_estimate(deck)
    every = f" every {case.reestimate_every} steps," if case.reestimate_every else ""
    return found.timestep, found.critical, (f"{case.timestep_fraction} x LAMMPS' estimate "
                                            f"(fix dem/shell/timestep), estimated again{every} "
                                            "at new wall contacts and when the bonds stiffen")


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
    timestep_rule: str          # how the (first) time step was chosen


def _law(case: CylinderImpact) -> str:
    fracture = "no" if case.fracture is None else repr(case.fracture)
    # Ludwik fibres across the width too: in-plane bending plastic
    across = f" width_layers {case.width_layers}" if case.width_layers > 1 else ""
    # and shear points for the twist moment: twisting plastic
    twist = " twist plastic" if case.twist == "plastic" else ""
    return (f"plastic {case.law} {case.sigma_y!r} {case.hardening_K!r} {case.hardening_n!r} "
            f"layers {case.layers}{across}{twist} fracture {fracture}")


def _imperfect(model, case: CylinderImpact) -> None:
    """Move the tube's nodes radially by the case's seeded imperfection (in place);
    the clamped bottom ring stays on the perfect radius."""
    import numpy as np

    p = model.positions
    z = p[:, 2]
    radius = 0.5 * (case.outer_diameter - case.thickness)
    amplitude = case.imperfection * case.thickness
    if case.imperfection_mode == "random":
        rng = np.random.default_rng(case.imperfection_seed)
        w = rng.uniform(-amplitude, amplitude, len(p))
    else:
        wavelength = case.imperfection_wavelength or 2 * 1.35 * math.sqrt(radius * case.thickness)
        w = amplitude * np.cos(2 * math.pi * (case.length - z) / wavelength)
    w[z < 1e-12] = 0.0
    r = np.hypot(p[:, 0], p[:, 1])
    p[:, 0] *= (r + w) / r
    p[:, 1] *= (r + w) / r


def write_cylinder_case(case: CylinderImpact, folder: Path, *, name: str = "cylinder") -> CaseFiles:
    """Write the tube impact's data file and deck into `folder`."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    model = cylinder(n_around=case.n_around, n_along=case.n_along, length=case.length,
                     outer_diameter=case.outer_diameter, thickness=case.thickness,
                     material=case.material,
                     rings=None if case.grading is None else case.ring_heights)
    model.edge_strips = case.edge_strips
    if case.imperfection > 0:
        _imperfect(model, case)
    return write_impact_case(model, case, folder, name=name, top=case.length)


def write_impact_case(model, case, folder: Path, *, name: str, top: float | None = None,
                      extra_settings: str = "") -> CaseFiles:
    """Write the data file and deck of a tube-like `model` (groups ``clamped`` and
    ``impacted``) struck along -z by the case's rigid wall of mass, touching its highest
    node's contact surface; the deck records :data:`THERMO_COLUMNS` and stops when the
    wall does. `case` gives the material and law (``material``, ``thickness``, ``law``,
    ``sigma_y``, ``hardening_K``, ``hardening_n``, ``layers``, ``fracture``), the options
    (``poisson``, ``self_contact``, ``top_sticks``), the wall (``wall_mass``,
    ``wall_speed``) and the run (``timestep``, ``duration``, ``thermo_interval``,
    ``snapshot_interval``, ``rank_balance``), as :class:`CylinderImpact` does. `top` is the height of the
    impacted end (default the highest node's); `extra_settings` goes into the deck after
    the bond coefficients (``bond_coeff`` lines there that name their own law keep it)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    info = write_data(model, folder / f"{name}.data")
    dt_crit = critical_timestep(model)
    deck = folder / f"{name}.in"
    # with a fraction of LAMMPS' estimate, a first deck asks for it, the second uses it
    top = float(model.positions[:, 2].max()) if top is None else top
    steps = _cylinder_deck(case, model, info, deck, name, case.timestep or TIMESTEP_SAFETY * dt_crit,
                           top=top, extra_settings=extra_settings)
    dt, dt_crit, rule = _initial_timestep(case, deck, dt_crit)
    steps = _cylinder_deck(case, model, info, deck, name, dt, top=top, extra_settings=extra_settings)
    return CaseFiles(folder=folder, deck=deck, data=folder / f"{name}.data", timestep=dt,
                     steps=steps, thermo_every=max(int(round(case.thermo_interval / dt)), 1),
                     critical_timestep=dt_crit, timestep_rule=rule)


def _cylinder_deck(case: CylinderImpact, model, info, deck: Path, name: str, dt: float, *,
                   top: float, extra_settings: str = "") -> int:
    """Write the tube's deck for a first time step `dt`, the impacted end at height `top`;
    returns its step count."""
    # a time step that follows the estimate may fall: room for the duration at a third
    steps = int(math.ceil(case.duration / dt)) * (3 if case.timestep_fraction else 1)
    thermo_every = max(int(round(case.thermo_interval / dt)), 1)
    dump_every = max(int(round(case.snapshot_interval / dt)), 1)
    half = 0.5 * case.thickness
    wall_z = top + half               # touching the top ring's contact surface
    contact = [
        "special_bonds   lj 0 1 1 coul 1 1 1",
        "pair_style      dem/shell/contact",
        # stiffness of a normal spring; contact within one wall thickness, undamped
        f"pair_coeff      * * {case.material.E * case.thickness!r} {case.thickness!r} 0.0",
    ] if case.self_contact else []
    run = "\n".join([
        *contact,
        *([extra_settings.rstrip("\n")] if extra_settings else []),
        *(RANK_BALANCE if case.rank_balance else ()),
        "group           mobile subtract all clamped",
        f"timestep        {dt!r}",
        _timestep_fix(case).replace(" all ", " mobile ", 1),
        "fix             integrate mobile nve/dem/shell",
        ("fix             poisson all dem/shell/poisson"
         + (f" weights {case.poisson_weights}" if case.poisson_weights else "")
         + (f" transverse {case.poisson_transverse}" if case.poisson_transverse else "")) if case.poisson else "",
        # a rough wall: the impacted ring keeps its x and y (it starts at rest)
        "fix             stick impacted setforce 0.0 0.0 NULL" if case.top_sticks else "",
        f"fix             wall all dem/shell/wall 0 0 {wall_z!r} 0 0 -1 mass {case.wall_mass!r} "
        f"velocity {case.wall_speed!r} radius {half!r}",
        "compute         ekin all ke",
        "compute         erot all erotate/sphere",
        "compute         epot all pe",
        "thermo_style    custom step time f_wall[1] f_wall[2] f_wall[3] f_wall[4] f_wall[5] "
        "f_wall[6] f_wall[7] f_wall[8] c_ekin c_erot c_epot f_DEMSHELL_HISTORY_SYNC[2] f_DEMSHELL_HISTORY_SYNC",
        "thermo_modify   format float %.10g norm no",
        f"thermo          {thermo_every}",
        f"dump            shape all custom {dump_every} shape.*.dump id x y z",
        "dump_modify     shape sort id format float %.10g",
        # the wall stops, then rebounds: the crush is over
        "variable        wall_speed equal f_wall[2]",
        f"fix             stop all halt {thermo_every} v_wall_speed <= 0.0 error continue",
        # a step that follows the estimate: the run's room of steps is three times the
        # duration's, the duration itself ends it
        *([ "variable        simulated equal time",
            f"fix             duration all halt {thermo_every} v_simulated >= {case.duration!r} "
            "error continue"] if case.timestep_fraction else []),
        f"run             {steps}",
        "write_dump      all custom final.dump id x y z modify sort id format float %.10g",
    ]) + "\n"
    write_deck(model, deck, data_file=f"{name}.data", bond_types=info["bond_types"],
               run_block=run)
    law = _law(case)
    lines = [line + " " + law if line.startswith("bond_coeff") and " plastic " not in line else line
             for line in deck.read_text().splitlines()]
    deck.write_text("\n".join(lines) + "\n")
    return steps


#: the paper's time step of the aircraft crash (Table 2)
PAPER_AIRCRAFT_TIMESTEP = 1.0e-5

#: thermo columns of the aircraft deck: the impact columns, then broken bonds, the
#: centre-of-mass velocity along x and the wall force averaged over each thermo interval
AIRCRAFT_THERMO_COLUMNS = THERMO_COLUMNS + ("broken_bonds", "vcm_x", "wall_force_mean")


@dataclass(frozen=True)
class AircraftCrash:
    """The paper's aircraft crash (section 3, Tables 1-2): the simplified Boeing 777-200 of
    :func:`demshell.aircraft.aircraft` (126 t) flies at 80 m/s into a fixed rigid wall in
    front of its nose, to 0.8 s.

    A2024-T4 skin, elastic-perfectly-plastic (yield strain 0.0046, so the yield stress
    scales with each bond's stiffness factor) with fracture at 0.20, no Poisson coupling
    and no damping in the bonds (the paper's first model), no gravity, no self-contact
    (as in the paper: crushed parts pass through each other). The wall is a frictionless
    penalty plane (`fix dem/shell/wall`, fixed) touching the nose tip's contact sphere at
    t = 0 (``wall_gap`` further away); its stiffness defaults to the membrane stiffness of
    a square fuselage cell, E x 3.67 x h per contact, which keeps the contact far below
    the bonds' frequencies (the fix's own default, the stiffest bond type, is the x50 wing
    root's). The time step defaults to ``TIMESTEP_SAFETY`` of the estimated critical step;
    :data:`PAPER_AIRCRAFT_TIMESTEP` (10 us) is the paper's. With ``timestep_fraction`` it
    is that fraction of LAMMPS' estimate (``fix dem/shell/timestep``), estimated again every
    ``reestimate_every`` steps and when more atoms touch the wall; the run then ends at
    ``duration`` by a ``fix halt`` on the simulated time.
    """

    spacing: float = DEFAULT_SPACING   # node spacing of the generator (m): the resolution
    speed: float = 80.0
    duration: float = 0.8
    timestep: float | None = None      # default: TIMESTEP_SAFETY x estimated critical step
    timestep_fraction: float | None = None   # instead: this fraction of LAMMPS' estimate
    reestimate_every: int = REESTIMATE_EVERY  # ... estimated again every this many steps
    yield_strain: float = 0.0046
    fracture: float | None = 0.20
    lower_fuselage_density: float | None = None   # None: solved for 126 t (see aircraft())
    wall_gap: float = 0.0              # between the nose's contact sphere and the wall (m)
    wall_stiffness: float | None = None
    wall_damping: float = 0.2
    snapshot_interval: float = 0.05    # simulated time between shape dumps (s)
    damage_interval: float = 1e-3      # ... between dumps of the damaged nodes (s)
    thermo_interval: float = 2e-4      # ... between thermo rows (s)

    def __post_init__(self) -> None:
        for name in ("spacing", "speed", "duration", "yield_strain", "snapshot_interval",
                     "damage_interval", "thermo_interval"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0")
        for name in ("timestep", "wall_stiffness"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0 (or None for the default)")
        _check_timestep_rule(self)
        if not (math.isfinite(self.wall_gap) and self.wall_gap >= 0):
            raise ValueError(f"wall_gap = {self.wall_gap!r} must be finite and >= 0")
        if not (math.isfinite(self.wall_damping) and self.wall_damping >= 0):
            raise ValueError(f"wall_damping = {self.wall_damping!r} must be finite and >= 0")
        if self.fracture is not None and not self.fracture > self.yield_strain:
            raise ValueError(f"fracture = {self.fracture!r} must exceed the yield strain "
                             f"{self.yield_strain!r}")

    def model(self) -> AircraftModel:
        """The aircraft this crash uses."""
        return aircraft(spacing=self.spacing, lower_fuselage_density=self.lower_fuselage_density)


@dataclass(frozen=True)
class AircraftCaseFiles(CaseFiles):
    """What :func:`write_aircraft_case` wrote, with the model and the wall's position."""

    model: AircraftModel
    wall_x: float
    timestep_warning: str | None


def write_aircraft_case(case: AircraftCrash, folder: Path, *, name: str = "aircraft") -> AircraftCaseFiles:
    """Write the aircraft crash's data file and deck into `folder`.

    The deck runs from `folder` (``mpirun -np 2 lmp -in aircraft.in``) and writes
    ``shape.<step>.dump`` (id x y z) every ``snapshot_interval``, ``damage.dump`` (id and
    broken bonds of every node that lost one) every ``damage_interval``, ``final.dump`` and
    ``final_damage.dump`` at the end, and thermo rows of :data:`AIRCRAFT_THERMO_COLUMNS`.
    A time step above the estimated critical one is kept but warned about (and returned
    in ``timestep_warning``).
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    plane = case.model()
    model = plane.shell
    info = write_data(model, folder / f"{name}.data")
    dt_crit = critical_timestep(model)
    deck = folder / f"{name}.in"
    radius = 0.5 * model.diameter
    wall_x = float(model.positions[:, 0].max()) + radius + case.wall_gap
    # with a fraction of LAMMPS' estimate, a first deck asks for it, the second uses it
    _aircraft_deck(case, plane, info, deck, name, case.timestep or TIMESTEP_SAFETY * dt_crit,
                   dt_crit, wall_x)
    dt, dt_crit, rule = _initial_timestep(case, deck, dt_crit)
    warning = None
    if dt > dt_crit:
        warning = (f"time step {dt!r} s exceeds the estimated critical time step {dt_crit!r} s "
                   f"({dt / dt_crit:.3g} of it); the estimate is an upper bound of the frequencies, "
                   "so the run may still be stable, but it is not guaranteed")
        warnings.warn(warning, stacklevel=2)
    steps, thermo_every = _aircraft_deck(case, plane, info, deck, name, dt, dt_crit, wall_x)
    return AircraftCaseFiles(folder=folder, deck=deck, data=folder / f"{name}.data", timestep=dt,
                             steps=steps, thermo_every=thermo_every, critical_timestep=dt_crit,
                             timestep_rule=rule, model=plane, wall_x=wall_x,
                             timestep_warning=warning)


def _aircraft_deck(case: AircraftCrash, plane, info, deck: Path, name: str, dt: float,
                   dt_crit: float, wall_x: float) -> tuple[int, int]:
    """Write the aircraft's deck for a first time step `dt`; returns its step count and
    thermo interval in steps."""
    model = plane.shell
    steps = int(math.ceil(case.duration / dt - 1e-9))
    thermo_every = max(int(round(case.thermo_interval / dt)), 1)
    dump_every = max(int(round(case.snapshot_interval / dt)), 1)
    damage_every = max(int(round(case.damage_interval / dt)), 1)
    # a time step that follows the estimate may fall: the run ends on the simulated time
    follows = case.timestep_fraction is not None
    end = [
        "variable        simulated equal time",
        f"fix             end all halt 1 v_simulated >= {case.duration * (1.0 - 1e-12)!r} error continue",
    ] if follows else []
    if follows:
        steps *= 3
    stiffness = case.wall_stiffness or model.material.E * plane.geometry["fuselage_stiffness"] * model.thickness
    run = "\n".join([
        # the ranks' cuts follow their time as the wreck piles up at the wall
        *RANK_BALANCE,
        f"timestep        {dt!r}",
        _timestep_fix(case),
        f"velocity        all set {case.speed!r} 0.0 0.0",
        "fix             integrate all nve/dem/shell",
        f"fix             wall all dem/shell/wall {wall_x!r} 0.0 0.0 -1.0 0.0 0.0 "
        f"stiffness {stiffness!r} damping {case.wall_damping!r}",
        f"fix             wall_mean all ave/time 1 {thermo_every} {thermo_every} f_wall[3]",
        "compute         ekin all ke",
        "compute         erot all erotate/sphere",
        "compute         epot all pe",
        # broken bonds per node (bonds at the start less bonds now) and in all
        "compute         nb all nbond/atom",
        "fix             nb0 all store/state 0 c_nb",
        "variable        lost atom f_nb0-c_nb",
        "compute         nb_now all reduce sum c_nb",
        "compute         nb_start all reduce sum f_nb0",
        "variable        broken equal (c_nb_start-c_nb_now)/2",
        "variable        vcm_x equal vcm(all,x)",
        "thermo_style    custom step time f_wall[1] f_wall[2] f_wall[3] f_wall[4] f_wall[5] "
        "f_wall[6] f_wall[7] f_wall[8] c_ekin c_erot c_epot f_DEMSHELL_HISTORY_SYNC[2] f_DEMSHELL_HISTORY_SYNC v_broken v_vcm_x f_wall_mean",
        "thermo_modify   format float %.10g norm no",
        f"thermo          {thermo_every}",
        f"dump            shape all custom {dump_every} shape.*.dump id x y z",
        "dump_modify     shape sort id format float %.10g",
        f"dump            damage all custom {damage_every} damage.dump id v_lost",
        "dump_modify     damage sort id thresh v_lost > 0",
        "compute         pairs all property/local batom1 batom2 btype",
        *end,
        f"run             {steps}",
        "write_dump      all custom final.dump id x y z modify sort id format float %.10g",
        "write_dump      all custom final_damage.dump id v_lost modify sort id",
        # the bonds left intact, to name the broken ones
        "write_dump      all local final_bonds.dump index c_pairs[1] c_pairs[2] c_pairs[3]",
    ]) + "\n"
    header = "\n".join([
        f"# aircraft crash: {plane.elements} nodes, {plane.total_mass!r} kg, {case.speed!r} m/s into a "
        f"fixed wall at x = {wall_x!r}, {steps} steps of {dt!r} s",
        f"# estimated critical time step {dt_crit!r} s",
    ])
    write_deck(model, deck, data_file=f"{name}.data", bond_types=info["bond_types"],
               header=header, run_block=run)
    fracture = "no" if case.fracture is None else repr(case.fracture)
    law = f"plastic perfect strain {case.yield_strain!r} fracture {fracture}"
    lines = [line + " " + law if line.startswith("bond_coeff") else line
             for line in deck.read_text().splitlines()]
    deck.write_text("\n".join(lines) + "\n")
    return steps, thermo_every
