"""Square-tube crash box: axial impact of a thin square tube, its folds and its report.

``demshell bench square-tube`` writes ``results/square_tube/``: the case folder (data file
and deck, the same deck as the cylinder's, :func:`demshell.scenes.write_impact_case`),
``report.json``, ``report.md``, the force-displacement curve, the energy history,
deformed sections and the fold profile of every face.

The case (:class:`SquareTubeImpact`): an A6063-T6 tube b x b x t = 20 x 20 x 0.5 mm,
60 mm long, from :func:`demshell.generate.square_tube` (sharp corners), Ludwik fibres
(9 points) with the Poisson coupling, bottom ring clamped, a 1.4 kg rigid wall at
10 m/s on the top (70 J). References (:func:`square_crush_theory`): Wierzbicki and
Abramowicz (1983) P_m = 9.56 sigma0 t^(5/3) b^(1/3), half fold length
H = 0.99 t^(1/3) b^(2/3); Abramowicz and Jones (1984) P_m = 13.06 sigma0 t^(5/3) b^(1/3)
with the effective crushing distance.

Folds (:func:`square_folds`): on the final shape, each face's mid-line displacement along
the face's outward normal against the original height; a lobe is an extremum of either
sign with a prominence of at least one wall thickness (:func:`demshell.lobes.find_lobes`),
and lobes of the four faces within half a fold length of each other are one fold. Each
fold's first appearance comes from the shape dumps, so that the report says whether the
folds formed from the impacted end, one after another, or all along the tube at once.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .generate import square_tube
from .impact import (_cost_text, _read_dumps, _step_times, _thermo_table, clear_run_outputs,
                     energy_balance_lines, wall_crush_balance)
from .lobes import find_lobes
from .runner import LammpsError, run_lammps_streaming, scene_cost
from .scenes import (REESTIMATE_EVERY, THERMO_COLUMNS, CaseFiles, CrushLaw, _check_timestep_rule,
                     write_impact_case)

#: the (across, along) cell sizes of the uniform convergence series (m), README's
#: Square-tube crash box: run with a trigger, self-contact and 0.85 of the estimated step
CONVERGENCE_MESHES = ((2e-3, 2e-3), (1e-3, 1e-3), (0.7e-3, 0.7e-3), (0.5e-3, 0.5e-3))

__all__ = ["CONVERGENCE_MESHES", "MEAN_FLOW_STRAIN", "SquareFolds", "SquareTubeImpact", "face_profiles", "run_square_tube",
           "square_crush_theory", "square_folds", "square_tube_mesh_study", "square_tube_mesh_summary",
           "write_square_tube_case"]


def square_crush_theory(*, width: float, thickness: float, flow_stress: float) -> dict[str, float]:
    """Mean crushing force and half fold length of a square tube folding progressively.

    Wierzbicki and Abramowicz (1983): P_m = 9.56 sigma0 t^(5/3) b^(1/3) (from
    P_m / M0 = 38.12 (b/t)^(1/3), M0 = sigma0 t^2 / 4), half fold length
    H = 0.99 t^(1/3) b^(2/3); Abramowicz and Jones (1984), with the effective crushing
    distance: P_m = 13.06 sigma0 t^(5/3) b^(1/3). `width` is the side b the formulas take
    (the callers use the mid-surface side, b - t of the outer width).
    """
    base = flow_stress * thickness ** (5.0 / 3.0) * width ** (1.0 / 3.0)
    return {
        "wierzbicki_abramowicz_N": 9.56 * base,
        "abramowicz_jones_N": 13.06 * base,
        "half_fold_length_mm": 0.99 * thickness ** (1.0 / 3.0) * width ** (2.0 / 3.0) * 1e3,
    }


@dataclass(frozen=True)
class SquareTubeImpact(CrushLaw):
    """Axial impact of a square tube (the crash box of the accuracy issue).

    A6063-T6 tube, outer width ``width``, wall ``thickness``, ``length`` long, cells of
    ``cell`` across the faces and ``cell_along`` (default ``cell``) along the tube; sharp
    corners (:func:`demshell.generate.square_tube`). Ludwik hardening
    sigma~ = 195 MPa + 142 MPa eps_p^0.2 on ``layers`` points, Poisson coupling, no
    fracture; bottom ring clamped; a rigid wall of ``wall_mass`` at ``wall_speed`` hits
    the top ring. The default 1.4 kg at 10 m/s (70 J) crushes about half the length at
    the 2.0-2.6 kN of the references; 10 m/s is below the speed sigma_y / (rho c)
    = 14 m/s at which the impact alone yields the tube (no plastic wave), as in a drop
    test. ``self_contact``: non-bonded particles repel within one wall thickness
    (``pair_style dem/shell/contact``), so that touching folds do not pass through each other.

    Trigger: ``trigger`` > 0 dents the faces near the impacted end in the symmetric
    folding mode (faces +-x out, +-y in), amplitude ``trigger`` wall thicknesses at the
    middle of each face, sin(pi s/a) across the face and one half sine over the top
    ``trigger_length`` (default two Wierzbicki-Abramowicz half fold lengths), as the dent
    of a crush initiator (default 1; 0: none). ``imperfection`` > 0 moves every node but the clamped ring along
    its face normal by ``imperfection`` x t x U(-1, 1) (seeded), corners stay.

    ``inplane_scale`` multiplies the in-plane bending spring k_i of every link (a
    diagnostic: E, width, sigma_y and K are rescaled in the ``bond_coeff`` lines so that
    k_n, k_s, k_t, k_b and the plastic resultants stay the same).
    """

    # the defaults are the converged series' (README, Square-tube crash box): 1 mm cells,
    # the twist plastic, self-contact, the trigger, 0.85 of the estimated critical step
    # (0.6 until session 17, when the estimate missed the folded corners' stiffness)
    twist: str = "plastic"
    self_contact: bool = True
    width: float = 20e-3
    thickness: float = 0.5e-3
    length: float = 60e-3
    cell: float = 1e-3
    cell_along: float | None = None
    top_sticks: bool = False
    trigger: float = 1.0
    trigger_length: float | None = None
    imperfection: float = 0.0
    imperfection_seed: int = 1
    inplane_scale: float = 1.0
    wall_mass: float = 1.4
    wall_speed: float = 10.0
    timestep: float | None = None
    timestep_fraction: float | None = 0.85    # of LAMMPS' estimate (None: the fixed step)
    reestimate_every: int = REESTIMATE_EVERY  # ... estimated again every this many steps
    duration: float = 20e-3            # upper bound; the run stops when the wall does
    snapshot_interval: float = 0.25e-3
    thermo_interval: float = 5e-6

    def __post_init__(self) -> None:
        for name in ("width", "thickness", "length", "cell", "sigma_y", "wall_mass", "wall_speed",
                     "duration", "snapshot_interval", "thermo_interval", "inplane_scale"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0")
        for name in ("cell_along", "timestep", "trigger_length"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be finite and > 0 (or None for the default)")
        for name in ("trigger", "imperfection"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} = {value!r} must be finite and >= 0")
        self._check_law()
        _check_timestep_rule(self)

    def model(self):
        """The tube, with the trigger and imperfection applied."""
        model = square_tube(width=self.width, thickness=self.thickness, length=self.length,
                            cell=self.cell, cell_along=self.cell_along, material=self.material)
        grid = _grid(model)
        if self.trigger > 0:
            _dent(model, grid, self)
        if self.imperfection > 0:
            rng = np.random.default_rng(self.imperfection_seed)
            w = rng.uniform(-1.0, 1.0, len(model.positions)) * self.imperfection * self.thickness
            w[grid.corner | (grid.ring == 0)] = 0.0
            model.positions[:, :2] += w[:, None] * grid.normal
        return model

    @property
    def side(self) -> float:
        """Mid-surface side b - t (m)."""
        return self.width - self.thickness

    @property
    def kinetic_energy(self) -> float:
        return 0.5 * self.wall_mass * self.wall_speed**2

    def theory(self, flow_stress: float | None = None) -> dict[str, float]:
        return square_crush_theory(width=self.side, thickness=self.thickness,
                                   flow_stress=self.proof_stress if flow_stress is None else flow_stress)

    @property
    def proof_stress(self) -> float:
        """0.2 % proof stress of the Ludwik curve, sigma_y + K 0.002^n (Pa)."""
        return self.sigma_y + self.hardening_K * 0.002**self.hardening_n

    @property
    def mean_flow_stress(self) -> float:
        """Energy-equivalent flow stress of the Ludwik curve up to MEAN_FLOW_STRAIN plastic
        strain, sigma_y + K e^n / (1 + n) (Pa): the work per volume over that strain."""
        return self.sigma_y + self.hardening_K * MEAN_FLOW_STRAIN**self.hardening_n / (1.0 + self.hardening_n)


#: plastic strain of the energy-equivalent flow stress (a fold's hinge lines strain by
#: t / (2 r): 0.1-0.25 at fold radii r of 2-5 wall thicknesses)
MEAN_FLOW_STRAIN = 0.2


@dataclass(frozen=True)
class _Grid:
    """Where each node of a square tube sits: its face, place across it, ring and the
    face's outward normal (x, y)."""

    per_side: int
    n_along: int
    face: np.ndarray
    across: np.ndarray       # 0 at the face's first corner ... per_side - 1
    ring: np.ndarray
    corner: np.ndarray
    normal: np.ndarray       # (n, 2)


_FACE_NORMALS = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])


def _grid(model) -> _Grid:
    """The node layout of :func:`demshell.generate.square_tube` (index j 4m + k)."""
    n_around = len(model.groups["bottom"])
    per_side = n_around // 4
    n_along = len(model.positions) // n_around
    k = np.arange(len(model.positions)) % n_around
    face = k // per_side
    return _Grid(per_side=per_side, n_along=n_along, face=face, across=k % per_side,
                 ring=np.arange(len(model.positions)) // n_around, corner=(k % per_side) == 0,
                 normal=_FACE_NORMALS[face])


def _dent(model, grid: _Grid, case: SquareTubeImpact) -> None:
    """The trigger: the symmetric folding mode's first lobe at the top (in place)."""
    length = case.trigger_length or 2.0 * case.theory()["half_fold_length_mm"] * 1e-3
    z = model.positions[:, 2]
    depth = case.length - z
    xi = grid.across / grid.per_side                     # 0 .. 1 across the face
    sign = np.where(grid.face % 2 == 0, 1.0, -1.0)       # faces +-x out, +-y in
    w = case.trigger * case.thickness * sign * np.sin(np.pi * xi) * np.sin(np.pi * np.clip(depth / length, 0, 1))
    w[grid.corner] = 0.0
    model.positions[:, :2] += w[:, None] * grid.normal


def _inplane_overrides(case: SquareTubeImpact, bond_types) -> str:
    """``bond_coeff`` lines with k_i x inplane_scale and everything else as it was:
    E' = E f^-1/2, width' = width f^1/2 (k_n, k_s, k_b, k_t kept, k_i x f), stresses of
    the law x f^-1/2 (yield strain kept, resultants sigma' width' h kept)."""
    f = case.inplane_scale
    root = math.sqrt(f)
    m = case.material
    fracture = "no" if case.fracture is None else repr(case.fracture)
    lines = []
    for t in bond_types:
        lines.append(f"bond_coeff      {t.type} {m.E / root!r} {m.nu!r} {case.thickness!r} {t.width * root!r} "
                     f"plastic {case.law} {case.sigma_y / root!r} {case.hardening_K / root!r} "
                     f"{case.hardening_n!r} layers {case.layers}"
                     + (f" width_layers {case.width_layers}" if case.width_layers > 1 else "")
                     + (" twist plastic" if case.twist == "plastic" else "")
                     + f" fracture {fracture}")
    return "# diagnostic: in-plane bending spring x " + repr(f) + "\n" + "\n".join(lines) + "\n"


def write_square_tube_case(case: SquareTubeImpact, folder: Path, *, name: str = "square_tube") -> CaseFiles:
    """Write the square tube's data file and deck into `folder` (the impact deck of the
    cylinder, :func:`demshell.scenes.write_impact_case`)."""
    model = case.model()
    extra = ""
    if case.inplane_scale != 1.0:
        from .lammps_input import _bond_type_table

        _, table = _bond_type_table(model, 1e-9)
        extra = _inplane_overrides(case, table)
    return write_impact_case(model, case, folder, name=name, top=case.length, extra_settings=extra)


# --- folds

def face_profiles(positions: np.ndarray, reference: np.ndarray, grid: _Grid) -> tuple[np.ndarray, np.ndarray]:
    """Original ring heights (n_along) and each face's mid-line displacement along its
    outward normal (4, n_along): the middle node of the face (the mean of the two middle
    nodes for an odd count of cells)."""
    w = np.einsum("ij,ij->i", (positions - reference)[:, :2], grid.normal)
    m = grid.per_side
    mids = [m // 2] if m % 2 == 0 else [m // 2, m // 2 + 1]
    rings = w.reshape(grid.n_along, 4, m)
    z0 = reference.reshape(grid.n_along, 4 * m, 3)[:, 0, 2]
    return z0, rings[:, :, mids].mean(axis=2).T


@dataclass(frozen=True)
class SquareFolds:
    """Folds of a square tube: lobes of the four faces grouped by height."""

    folds: int
    centres: np.ndarray          # original height of each fold (m), from the impacted end down
    signs: list[str]             # per fold, the faces' lobe directions (+x, +y, -x, -y): '+' out, '-' in, '.' none
    half_length: float           # half the mean spacing of successive folds (m); nan below 2 folds
    lobes: list[list[tuple[float, float]]]   # per face, (height, amplitude) of its lobes


def square_folds(z0: np.ndarray, profiles: np.ndarray, *, prominence: float, merge: float) -> SquareFolds:
    """Group the faces' lobes (extrema of either sign with at least `prominence`) that lie
    within `merge` of each other into folds."""
    lobes = [find_lobes(z0, w, prominence=prominence, signed=True) for w in profiles]
    found = sorted(((z, face, a) for face, face_lobes in enumerate(lobes) for z, a in face_lobes),
                   key=lambda x: -x[0])
    groups: list[list[tuple[float, int, float]]] = []
    for item in found:
        if groups and groups[-1][0][0] - item[0] <= merge and item[1] not in {f for _, f, _ in groups[-1]}:
            groups[-1].append(item)
        else:
            groups.append([item])
    centres = np.array([np.mean([z for z, _, _ in g]) for g in groups])
    signs = []
    for g in groups:
        s = ["."] * 4
        for _, face, a in g:
            s[face] = "+" if a > 0 else "-"
        signs.append("".join(s))
    half = float(-np.diff(centres).mean() / 2.0) if len(centres) > 1 else float("nan")
    return SquareFolds(folds=len(groups), centres=centres, signs=signs, half_length=half, lobes=lobes)


def _fold_onsets(frames, reference, grid, folds: SquareFolds, *, prominence: float, merge: float,
                 times) -> list[float]:
    """When each final fold first shows as a lobe of some face (s), from the shape dumps
    (`times`: the simulated time of each frame)."""
    onsets = [float("nan")] * folds.folds
    for (step, pos), now in zip(frames, times):
        if step < 0:
            continue
        z0, prof = face_profiles(pos, reference, grid)
        seen = [z for w in prof for z, _ in find_lobes(z0, w, prominence=prominence, signed=True)]
        for k, c in enumerate(folds.centres):
            if math.isnan(onsets[k]) and any(abs(z - c) <= merge for z in seen):
                onsets[k] = float(now)
    return onsets


# --- run and report

def run_square_tube(case: SquareTubeImpact | None = None, *, ranks: int = 1,
                    out: Path = Path("results/square_tube"), progress: bool = True) -> dict:
    """Run the square-tube impact and write its report; returns the report dictionary."""
    case = case or SquareTubeImpact()
    out = Path(out)
    files = write_square_tube_case(case, out / "case")
    clear_run_outputs(files.folder)
    start = time.perf_counter()
    log = run_lammps_streaming(files.deck, np=ranks, cwd=files.folder, total_time=case.duration,
                               progress=progress, log=files.folder / "log.lammps",
                               status=(THERMO_COLUMNS.index("wall_velocity"), "wall {:.1f} m/s"))
    return square_tube_report(case, files, log, wall_time=time.perf_counter() - start, ranks=ranks, out=out)


def square_tube_report(case: SquareTubeImpact, files: CaseFiles, log: str, *, wall_time: float,
                       ranks: int, out: Path) -> dict:
    """Analyse a finished square-tube run and write ``report.json``, ``report.md`` and the
    plots into `out`."""
    out = Path(out)
    thermo = _thermo_table(log)
    frames = _read_dumps(files.folder)
    model = square_tube(width=case.width, thickness=case.thickness, length=case.length,
                        cell=case.cell, cell_along=case.cell_along, material=case.material)
    grid = _grid(model)
    reference = model.positions      # the perfect tube: a trigger's dent counts as displacement
    theory = case.theory()
    theory_y = case.theory(case.sigma_y)
    theory_mean = case.theory(case.mean_flow_stress)
    half_ref = theory["half_fold_length_mm"] * 1e-3
    prominence, merge = case.thickness, 0.5 * half_ref
    z0, profiles = face_profiles(frames[-1][1], reference, grid)
    folds = square_folds(z0, profiles, prominence=prominence, merge=merge)
    onsets = _fold_onsets(frames, reference, grid, folds, prominence=prominence, merge=merge,
                          times=_step_times(thermo, [step for step, _ in frames]))

    ke0 = case.kinetic_energy
    crush, mean_force, stored, residual = wall_crush_balance(thermo, kinetic_energy=ke0)
    low, high = theory["wierzbicki_abramowicz_N"], theory["abramowicz_jones_N"]
    # the original length that the folds of this crush take up (Wierzbicki and Abramowicz:
    # a fold of length 2H crushes by 0.73 of it) and one fold more
    zone = crush[-1] / EFFECTIVE_CRUSH + 2.0 * half_ref
    report = {
        "case": "square_tube",
        "nodes": int(len(model.positions)),
        "cells_across": grid.per_side,
        "cells_along": grid.n_along - 1,
        "cell_across_mm": case.side / grid.per_side * 1e3,
        "cell_along_mm": case.length / (grid.n_along - 1) * 1e3,
        "cells_per_half_fold": half_ref / (case.length / (grid.n_along - 1)),
        "ranks": ranks,
        "timestep_s": files.timestep,
        "timestep_rule": files.timestep_rule,
        "mean_timestep_s": float(thermo["time"][-1] / thermo["step"][-1]) if thermo["step"][-1] else files.timestep,
        "critical_timestep_estimate_s": files.critical_timestep,
        "steps": int(thermo["step"][-1]),
        "simulated_time_s": float(thermo["time"][-1]),
        "wall_time_s": wall_time,
        "cost": scene_cost(log, particles=int(len(model.positions))),
        "folds": folds.folds,
        "lobes_per_face": {face: len(lobes) for face, lobes in zip(("+x", "+y", "-x", "-y"), folds.lobes)},
        "fold_centres_mm": [float(c * 1e3) for c in folds.centres],
        "fold_modes": folds.signs,
        "fold_onsets_ms": [float(t * 1e3) for t in onsets],
        "progressive": _progressive(folds, onsets, top=case.length, zone=zone, half=half_ref),
        "crush_zone_mm": zone * 1e3,
        "folds_below_crush_zone": int(sum(c < case.length - zone for c in folds.centres)),
        "half_fold_length_mm": folds.half_length * 1e3,
        "mean_force_N": mean_force,
        "peak_force_N": float(thermo["wall_force"].max()),
        "crush_mm": float(crush[-1] * 1e3),
        "wall_stopped": bool(thermo["wall_velocity"][-1] <= 0.0),
        "initial_kinetic_J": ke0,
        "energy_J": stored,
        "energy_residual": residual,
        "stored_elastic_fraction": stored["elastic"] / ke0,
        "flow_stress_Pa": case.proof_stress,
        "theory": theory,
        "theory_sigma_y": theory_y,
        "mean_flow_stress_Pa": case.mean_flow_stress,
        "theory_mean_flow_stress": theory_mean,
        "force_over_abramowicz_jones_mean_flow_stress": mean_force / theory_mean["abramowicz_jones_N"],
        "force_over_wierzbicki_abramowicz": mean_force / low,
        "force_over_abramowicz_jones": mean_force / high,
        "within_30_percent_of_range": bool(0.7 * low <= mean_force <= 1.3 * high),
        "within_30_percent_of_range_sigma_y": bool(0.7 * theory_y["wierzbicki_abramowicz_N"] <= mean_force
                                                   <= 1.3 * theory_y["abramowicz_jones_N"]),
        "case_parameters": {k: (v.__dict__ if hasattr(v, "__dict__") else v) for k, v in asdict(case).items()},
    }
    report["plots"] = _plots(out, thermo, case, frames, reference, grid, folds, z0, profiles, theory, crush)
    (out / "report.json").write_text(json.dumps(report, indent=2, default=float) + "\n")
    (out / "report.md").write_text(_markdown(report))
    return report


#: effective crushing distance of a fold over its length 2H (Abramowicz 1983)
EFFECTIVE_CRUSH = 0.73


def _progressive(folds: SquareFolds, onsets: list[float], *, top: float, zone: float, half: float) -> bool:
    """Folding from the impacted end: the first fold within two half fold lengths of it,
    each fold appearing no earlier than the one above it, and none below the crush zone
    (the original length the crush takes up, and one fold more)."""
    if folds.folds == 0 or folds.centres[0] < top - 2.0 * half:
        return False
    in_order = all(not (b < a) for a, b in zip(onsets, onsets[1:]))
    return in_order and all(c >= top - zone for c in folds.centres)


def _plots(out: Path, thermo, case, frames, reference, grid, folds, z0, profiles, theory,
           crush) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = {}
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(crush * 1e3, thermo["wall_force"] * 1e-3, lw=0.8, label="wall force")
    with np.errstate(invalid="ignore", divide="ignore"):
        running = np.where(crush > 0, thermo["wall_work"] / crush, np.nan)
    ax.plot(crush * 1e3, running * 1e-3, lw=1.2, label="mean force (work / crush)")
    ax.axhspan(theory["wierzbicki_abramowicz_N"] * 1e-3, theory["abramowicz_jones_N"] * 1e-3, color="tab:green",
               alpha=0.25, label="Wierzbicki-Abramowicz to Abramowicz-Jones")
    ax.set_xlabel("crush (mm)")
    ax.set_ylabel("force (kN)")
    ax.set_title("square tube: force-displacement")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "force_displacement.png", dpi=120)
    plt.close(fig)
    files["force_displacement"] = "force_displacement.png"

    t = thermo["time"] * 1e3
    ke0 = case.kinetic_energy
    fig, ax = plt.subplots(figsize=(6, 4))
    parts = ("wall_kinetic", "kinetic", "rotational", "elastic", "plastic_work", "fracture_energy",
             "contact_energy", "contact_loss")
    for key, label in (("wall_kinetic", "wall kinetic"), ("plastic_work", "plastic (dissipated)"),
                       ("elastic", "elastic"), ("kinetic", "tube kinetic"), ("contact_loss", "contact loss")):
        ax.plot(t, thermo[key], label=label)
    ax.plot(t, ke0 - sum(thermo[k] for k in parts), "k--", label="residual")
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("energy (J)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "energy.png", dpi=120)
    plt.close(fig)
    files["energy"] = "energy.png"

    # sections through the middle of the faces at a few times
    m = grid.per_side
    mids = [m // 2] if m % 2 == 0 else [m // 2, m // 2 + 1]
    shown = frames[:-1][:: max((len(frames) - 1) // 4, 1)][:4] + frames[-1:]
    fig, axes = plt.subplots(1, len(shown), figsize=(2.3 * len(shown), 5.2), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, (step, pos) in zip(axes, shown):
        rings = pos.reshape(grid.n_along, 4, m, 3)[:, :, mids].mean(axis=2)
        for face, colour in ((0, "tab:blue"), (2, "tab:blue"), (1, "tab:orange"), (3, "tab:orange")):
            across = rings[:, face, 0] if face % 2 == 0 else rings[:, face, 1]
            ax.plot(across * 1e3, rings[:, face, 2] * 1e3, color=colour, lw=0.9)
        ax.set_aspect("equal")
        ax.set_title("final" if step < 0 else f"{float(_step_times(thermo, step)) * 1e3:.2f} ms", fontsize=9)
        ax.set_xlabel("x or y (mm)")
    axes[0].set_ylabel("z (mm)")
    fig.suptitle("mid-face sections: faces +-x (blue, x-z), +-y (orange, y-z)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "shapes.png", dpi=120)
    plt.close(fig)
    files["shapes"] = "shapes.png"

    fig = plt.figure(figsize=(5, 6))
    ax = fig.add_subplot(projection="3d")
    final = frames[-1][1]
    u = np.linalg.norm(final - reference, axis=1)
    segments = final[_bonds(grid)]
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    ax.add_collection(Line3DCollection(segments, colors="0.5", linewidths=0.3))
    ax.scatter(final[:, 0], final[:, 1], final[:, 2], s=1.5, c=u, cmap="viridis", depthshade=False)
    lo, hi = final.min(axis=0), final.max(axis=0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(hi - lo)
    ax.view_init(elev=15, azim=-60)
    ax.set_axis_off()
    ax.set_title("final shape (colour = displacement)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "final_shape.png", dpi=120)
    plt.close(fig)
    files["final_shape"] = "final_shape.png"

    fig, ax = plt.subplots(figsize=(4.5, 5.5))
    for face, label in enumerate(("+x", "+y", "-x", "-y")):
        ax.plot(profiles[face] * 1e3, z0 * 1e3, lw=1, label=f"face {label}")
    for c in folds.centres:
        ax.axhline(c * 1e3, color="r", lw=0.5)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_xlabel("mid-face displacement along the outward normal (mm)")
    ax.set_ylabel("original height (mm)")
    ax.set_title(f"{folds.folds} fold(s)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fold_profile.png", dpi=120)
    plt.close(fig)
    files["fold_profile"] = "fold_profile.png"
    return files


def _bonds(grid: _Grid) -> np.ndarray:
    n_around = 4 * grid.per_side
    index = np.arange(n_around * grid.n_along).reshape(grid.n_along, n_around)
    around = np.column_stack([index.ravel(), np.roll(index, -1, axis=1).ravel()])
    along = np.column_stack([index[:-1, :].ravel(), index[1:, :].ravel()])
    return np.vstack([around, along])


def _markdown(r: dict) -> str:
    t, ty = r["theory"], r["theory_sigma_y"]
    c = r["case_parameters"]
    folds = "; ".join(f"{z:.1f} mm ({s}, from {o:.2f} ms)" for z, s, o in
                      zip(r["fold_centres_mm"], r["fold_modes"], r["fold_onsets_ms"])) or "none"
    half = (f"{r['half_fold_length_mm']:.2f} mm" if math.isfinite(r["half_fold_length_mm"])
            else "– (a fold length needs two folds)")
    lines = [
        "# Square-tube crash box",
        "",
        f"A6063-T6 square tube {c['width'] * 1e3:g} x {c['width'] * 1e3:g} x {c['thickness'] * 1e3:g} mm, "
        f"{c['length'] * 1e3:g} mm long, {r['nodes']} nodes ({r['cells_across']} cells of "
        f"{r['cell_across_mm']:.2f} mm across each face, {r['cells_along']} of {r['cell_along_mm']:.2f} mm along: "
        f"{r['cells_per_half_fold']:.1f} per half fold); Ludwik fibres ({c['layers']} through the thickness"
        + (f", {c['width_layers']} across the width" if c["width_layers"] > 1 else ", in-plane bending elastic")
        + (", twist plastic" if c.get("twist") == "plastic" else "")
        + "), "
        f"{'Poisson coupling' if c['poisson'] else 'no Poisson coupling'}, "
        f"{'self-contact' if c['self_contact'] else 'no self-contact'}"
        + (f", trigger {c['trigger']:g} t" if c["trigger"] else "")
        + (f", imperfection {c['imperfection']:g} t" if c["imperfection"] else "")
        + (f", k_i x {c['inplane_scale']:g} (diagnostic)" if c["inplane_scale"] != 1.0 else "")
        + f"; {c['wall_mass']:g} kg wall at {c['wall_speed']:g} m/s ({r['initial_kinetic_J']:.1f} J); "
        f"{r['ranks']} MPI rank(s), time step {r['timestep_s']:.3g} s ({r['timestep_rule']}; estimated critical "
        f"{r['critical_timestep_estimate_s']:.3g} s, mean step {r['mean_timestep_s']:.3g} s), {r['steps']} steps, {r['simulated_time_s'] * 1e3:.3f} ms "
        f"simulated in {r['wall_time_s']:.1f} s.",
        "",
        _cost_text(r["cost"]),
        "",
        "| quantity | model | reference |",
        "|---|---|---|",
        f"| mean crushing force | {r['mean_force_N']:.0f} N | Wierzbicki-Abramowicz {t['wierzbicki_abramowicz_N']:.0f} N, "
        f"Abramowicz-Jones {t['abramowicz_jones_N']:.0f} N (sigma0 = {r['flow_stress_Pa'] / 1e6:.0f} MPa, 0.2 % proof); "
        f"{ty['wierzbicki_abramowicz_N']:.0f}-{ty['abramowicz_jones_N']:.0f} N with sigma_y; "
        f"{r['theory_mean_flow_stress']['wierzbicki_abramowicz_N']:.0f}-"
        f"{r['theory_mean_flow_stress']['abramowicz_jones_N']:.0f} N with the energy-equivalent "
        f"{r['mean_flow_stress_Pa'] / 1e6:.0f} MPa over 0-{MEAN_FLOW_STRAIN:.0%} plastic strain |",
        f"| within +-30 % of the range | {'yes' if r['within_30_percent_of_range'] else 'no'} "
        f"(sigma_y: {'yes' if r['within_30_percent_of_range_sigma_y'] else 'no'}) | |",
        f"| peak force | {r['peak_force_N']:.0f} N | |",
        f"| crush | {r['crush_mm']:.2f} mm | |",
        f"| folds (original height, faces +x +y -x -y, first seen) | {r['folds']}: {folds} | |",
        "| lobes per face (+x, +y, -x, -y) | " + ", ".join(str(n) for n in r["lobes_per_face"].values()) + " | |",
        f"| progressive from the impacted end | {'yes' if r['progressive'] else 'no'}; "
        f"{r['folds_below_crush_zone']} fold(s) further than two half fold lengths below the crushed end | |",
        f"| half fold length | {half} | 0.99 t^(1/3) b^(2/3) = {t['half_fold_length_mm']:.2f} mm |",
        "",
        "b = the mid-surface side (outer width less the wall).",
        "",
        *energy_balance_lines(r),
        "![force](force_displacement.png) ![energy](energy.png)",
        "",
        "![shapes](shapes.png) ![folds](fold_profile.png) ![final](final_shape.png)",
        "",
    ]
    return "\n".join(lines)


def square_tube_mesh_study(meshes=CONVERGENCE_MESHES, *, case: SquareTubeImpact | None = None,
                           ranks: int = 1, out: Path = Path("results/square_tube_mesh"),
                           progress: bool = True) -> dict:
    """The square tube at several (across, along) cell sizes, coarsest first: folds, forces,
    run time, and the converged mean force (see :func:`square_tube_mesh_summary`).

    Parameters
    ----------
    meshes : sequence of (float, float)
        Cell sizes across the faces and along the tube (m).
    case : SquareTubeImpact, optional
        Everything but the cell sizes (default: the default case).
    ranks : int
        MPI ranks of each run.
    out : pathlib.Path
        One subfolder per mesh; ``mesh_study.json`` and ``mesh_study.md``.
    progress : bool
        Show each run's progress.

    Returns
    -------
    dict
        ``rows`` (one per mesh) and ``extrapolation``.
    """
    from dataclasses import replace

    case = case or SquareTubeImpact()
    out = Path(out)
    rows = []
    for across, along in meshes:
        name = f"{across * 1e3:g}x{along * 1e3:g}mm"
        try:
            report = run_square_tube(replace(case, cell=across, cell_along=along), ranks=ranks,
                                     out=out / name, progress=progress)
        except LammpsError as error:
            # a mesh the model cannot run (a bond overturned, say) is a row of the study
            # that says so; the extrapolation uses the meshes that fold
            rows.append({"mesh": name, "ring_spacing_mm": [along * 1e3], "folds": 0,
                         "failed": (error.error_line or str(error)).splitlines()[0].strip()})
            continue
        rows.append({"mesh": name, "ring_spacing_mm": [along * 1e3], **{k: report[k] for k in (
            "nodes", "cells_across", "cells_along", "cells_per_half_fold", "folds", "fold_centres_mm",
            "progressive", "half_fold_length_mm", "mean_force_N", "peak_force_N", "crush_mm",
            "energy_residual", "stored_elastic_fraction", "wall_time_s")}})
    return square_tube_mesh_summary(rows, case=case, out=out)


def square_tube_mesh_summary(rows: list[dict], *, case: SquareTubeImpact, out: Path) -> dict:
    """The converged mean force of a square-tube mesh study and its table.

    The extrapolation is the cylinder study's (:func:`demshell.impact_study.extrapolate_mean_force`)
    in the cell size along the tube (``ring_spacing_mm``): Richardson's over the three
    finest meshes that fold when their observed order lies in [0.5, 4], else the finest
    mesh with its two-mesh index, else the band of the folding meshes. Its ratios to the
    references are with sigma0 = the 0.2 % proof stress (Wierzbicki-Abramowicz) and the
    energy-equivalent flow stress (Abramowicz-Jones), as in the report.

    Writes ``mesh_study.json`` (rows, extrapolation, references) and ``mesh_study.md``
    into `out`; returns what the json holds.
    """
    from .impact_study import extrapolate_mean_force

    extrapolation = extrapolate_mean_force(rows)
    proof, mean = case.theory(), case.theory(case.mean_flow_stress)
    value = extrapolation["value_N"]
    summary = {"rows": rows, "extrapolation": extrapolation,
               "wierzbicki_abramowicz_proof_N": proof["wierzbicki_abramowicz_N"],
               "abramowicz_jones_proof_N": proof["abramowicz_jones_N"],
               "abramowicz_jones_mean_flow_stress_N": mean["abramowicz_jones_N"],
               "over_abramowicz_jones_mean_flow_stress": value / mean["abramowicz_jones_N"],
               "over_wierzbicki_abramowicz_proof": value / proof["wierzbicki_abramowicz_N"],
               "within_30_percent_of_range": bool(0.7 * proof["wierzbicki_abramowicz_N"] <= value
                                                  <= 1.3 * proof["abramowicz_jones_N"])}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "mesh_study.json").write_text(json.dumps(summary, indent=2) + "\n")
    method = extrapolation["method"]
    how = {"richardson": f"Richardson, observed order {extrapolation['order']:.2f}" if extrapolation["order"] else "",
           "finest": "the finest mesh, with its two-mesh index", "band": "the band of the folding meshes"}[method]
    lines = [mesh_table(rows), f"Converged mean force {value:.0f} +- {extrapolation['uncertainty_N']:.0f} N "
             f"({how}, over {', '.join(extrapolation.get('used', extrapolation['meshes']))}): "
             f"{summary['over_abramowicz_jones_mean_flow_stress']:.2f} x Abramowicz-Jones at the "
             f"energy-equivalent flow stress ({mean['abramowicz_jones_N']:.0f} N), "
             f"{summary['over_wierzbicki_abramowicz_proof']:.2f} x Wierzbicki-Abramowicz at the 0.2 % proof "
             f"stress ({proof['wierzbicki_abramowicz_N']:.0f} N); within +-30 % of the W-A to A-J range at the "
             f"proof stress: {'yes' if summary['within_30_percent_of_range'] else 'no'}.\n"]
    (out / "mesh_study.md").write_text("\n".join(lines))
    return summary


def mesh_table(rows: list[dict]) -> str:
    """Markdown table of mesh-study rows."""
    header = ("| cells across x along (mm) | nodes | cells per half fold | folds (heights, mm) | progressive "
              "| half fold length | mean force | peak force | crush | energy residual | elastic energy left "
              "| wall time |")
    table = [header, "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "failed" in r:
            table.append(f"| {r['mesh']} | stopped: {r['failed']} |" + " |" * 10)
            continue
        half = f"{r['half_fold_length_mm']:.2f} mm" if math.isfinite(r["half_fold_length_mm"]) else "–"
        where = ", ".join(f"{z:.0f}" for z in r["fold_centres_mm"])
        elastic = r.get("stored_elastic_fraction")
        table.append(f"| {r['mesh']} | {r['nodes']} | {r['cells_per_half_fold']:.1f} | {r['folds']} ({where}) "
                     f"| {'yes' if r['progressive'] else 'no'} | {half} | {r['mean_force_N']:.0f} N "
                     f"| {r['peak_force_N']:.0f} N | {r['crush_mm']:.1f} mm | {r['energy_residual']:+.2%} "
                     f"| {'–' if elastic is None else f'{elastic:.1%}'} | {r['wall_time_s']:.0f} s |")
    return "\n".join(table) + "\n"
