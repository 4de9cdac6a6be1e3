"""Benchmark pipeline of the impact scenes: generate, run under mpirun, analyse, report.

``demshell bench cylinder`` writes ``results/cylinder/``: the case folder, ``report.json``,
``report.md``, the force-displacement curve, the energy history and deformed shapes.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .cost import plugin_provenance, scene_cost
from .runner import parse_thermo, run_lammps_streaming
from .scenes import (AIRCRAFT_THERMO_COLUMNS, PAPER_AIRCRAFT_TIMESTEP, THERMO_COLUMNS, AircraftCrash,
                     CylinderImpact, write_aircraft_case, write_cylinder_case)

__all__ = ["FoldCount", "STUDY_BUDGETS", "STUDY_SPACING", "count_folds", "crush_theory", "cylinder_mesh_study",
           "cylinder_report", "extrapolate_mean_force", "mesh_study_summary", "proof_stress", "study_cases",
           "study_row", "tube_folds",
           "aircraft_report", "read_damage_frames", "read_dump_positions", "run_aircraft",
           "run_cylinder"]


@dataclass(frozen=True)
class FoldCount:
    """Folds found on a tube's radial-displacement profile, ordered from the impacted end."""

    folds: int
    centres: np.ndarray          # original axial positions of the fold crests (m)
    wavelength: float            # mean crest spacing (m), nan for fewer than 2 folds
    depths: np.ndarray = field(default_factory=lambda: np.zeros(0))       # crest's distance from the impacted end (m)
    amplitudes: np.ndarray = field(default_factory=lambda: np.zeros(0))   # crest's outward displacement (m)
    prominences: np.ndarray = field(default_factory=lambda: np.zeros(0))  # crest's height over its lobe's bases (m)
    first_seen: np.ndarray = field(default_factory=lambda: np.zeros(0))   # time each fold first stood out (s); nan unknown
    progressive: bool = False    # a train of folds from the impacted end, formed one after another
    why: str = ""                # why not progressive (empty when it is)


def _lobes(z: np.ndarray, w: np.ndarray, *, prominence: float, window: float):
    """Crests (indices) and prominences of the outward lobes of w(z), z increasing: local
    maxima (a plateau counts once, at its middle) whose height over the higher of their
    two bases reaches `prominence`. A base is the lowest value between the crest and the
    nearest higher point on that side, looked for within `window` of the crest (so a
    uniform bulge longer than twice the window is not one lobe); both ends of the tube count
    as troughs at zero (the clamp does not move, the wall pushes the top ring)."""
    zp = np.concatenate([[z[0] - 1e-300], z, [z[-1] + 1e-300]])
    wp = np.concatenate([[0.0], w, [0.0]])
    crests, heights = [], []
    k = 1
    n = len(wp)
    while k < n - 1:
        right = k
        while right + 1 < n - 1 and wp[right + 1] == wp[k]:
            right += 1
        if wp[k - 1] < wp[k] and wp[right + 1] < wp[k]:
            top = wp[k]
            middle = (k + right) // 2
            bases = []
            for step, edge in ((-1, k), (1, right)):
                lowest, m = top, edge + step
                while 0 <= m < n and wp[m] <= top and abs(zp[m] - zp[middle]) <= window:
                    lowest = min(lowest, wp[m])
                    m += step
                bases.append(lowest)
            height = top - max(bases)
            if height >= prominence:
                crests.append(middle - 1)
                heights.append(height)
        k = right + 1
    return np.array(crests, dtype=np.int64), np.array(heights)


def count_folds(z0: np.ndarray, radial: np.ndarray, *, prominence: float, wavelength: float,
                top: float | None = None, frames=None) -> FoldCount:
    """Count folds as the prominent outward lobes of a tube's ring-mean radial profile.

    A fold of an axisymmetric (concertina) crush is an outward lobe of the mean radial
    displacement of the rings, ordered by their original height `z0`. A lobe counts
    when it stands at least `prominence` (one wall thickness is the bench's choice) above
    the higher of its two bases, the bases being looked for within one `wavelength`
    on either side of the crest (the expected fold wavelength, Alexander's 2 x 1.35 sqrt(R h)): a
    uniform bulge of the whole wall, or wiggles on it, are not folds, however far the
    bulge stands out. The ends of the tube count as troughs at zero displacement.

    Positions are given from the impacted end (``top``, default the highest ring): the
    depth of a crest is ``top - z0``. The wavelength is the mean spacing of successive
    crests (the tube length one fold consumes, twice Alexander's half-length).

    With `frames` (a sequence of (time, radial profile) of earlier shapes, in time order)
    each fold's first appearance is the first frame with a prominent lobe within a third
    of a wavelength of its final crest.

    The folds are **progressive** when they make a train from the impacted end: the
    first crest within 1.5 wavelengths of the top, no spacing between successive crests
    above 1.5 wavelengths, and (with frames) each fold first seen no earlier than the
    one above it. ``why`` says which condition failed.
    """
    z0 = np.asarray(z0, dtype=float)
    radial = np.asarray(radial, dtype=float)
    if z0.shape != radial.shape or z0.ndim != 1:
        raise ValueError(f"z0 and radial must be 1-D of one length, got {z0.shape} and {radial.shape}")
    if not prominence > 0:
        raise ValueError(f"prominence = {prominence!r} must be > 0")
    if not wavelength > 0:
        raise ValueError(f"wavelength = {wavelength!r} must be > 0")
    order = np.argsort(z0)
    z, w = z0[order], radial[order]
    top = float(z[-1]) if top is None else float(top)
    crests, heights = _lobes(z, w, prominence=prominence, window=wavelength)
    crests, heights = crests[::-1], heights[::-1]          # from the impacted end down
    centres = z[crests]
    depths = top - centres
    spacing = np.diff(depths)
    mean_spacing = float(spacing.mean()) if len(spacing) else float("nan")
    first = np.full(len(crests), np.nan)
    for time, profile in (frames or ()):
        profile = np.asarray(profile, dtype=float)[order]
        seen, _ = _lobes(z, profile, prominence=prominence, window=wavelength)
        for i, c in enumerate(centres):
            if np.isnan(first[i]) and seen.size and np.abs(z[seen] - c).min() <= wavelength / 3.0:
                first[i] = time
    why = ""
    gap = 1.5 * wavelength
    if not len(crests):
        why = "no fold"
    elif depths[0] > gap:
        why = f"the first fold is {depths[0] * 1e3:.1f} mm from the impacted end"
    elif len(spacing) and spacing.max() > gap:
        why = f"a gap of {spacing.max() * 1e3:.1f} mm between folds"
    else:
        known = first[~np.isnan(first)]
        if np.any(np.diff(known) < 0):
            k = int(np.argmax(np.diff(known) < 0))
            why = f"a fold formed before the one above it ({known[k + 1] * 1e3:.3f} ms < {known[k] * 1e3:.3f} ms)"
    return FoldCount(folds=len(crests), centres=centres, wavelength=mean_spacing, depths=depths,
                     amplitudes=w[crests], prominences=heights, first_seen=first,
                     progressive=not why, why=why)


def crush_theory(*, mean_radius: float, thickness: float, flow_stress: float,
                 proof_stress: float | None = None, outer_diameter: float | None = None) -> dict[str, float]:
    """Mean axial crushing force of a tube folding axisymmetrically.

    M0 = (2/sqrt(3)) sigma0 H^2 / 4 (Jones, Structural Impact). Alexander (1960):
    P = 20.73 M0 (2R/H)^1/2. Abramowicz and Jones (1984): P = M0 (20.79 (2R/H)^1/2 + 11.90),
    and divided by 0.86 - 0.568 (H/2R)^1/2 with the effective crushing distance.
    Alexander's fold half-length is 1.35 (R H)^1/2.

    With `proof_stress` (the 0.2 % proof stress), Guillow, Lu and Grzebieta (2001), 70
    quasi-static tests on 6060-T5 tubes: F = 72.3 M_p (D/t)^0.32 with M_p = sigma_0.2 t^2/4
    and D the outer diameter (`outer_diameter`, default 2R + H); ``guillow_mean_diameter_N``
    takes D = 2R instead (1 % lower for the paper tube).
    """
    m0 = 2.0 / math.sqrt(3.0) * flow_stress * thickness**2 / 4.0
    ratio = math.sqrt(2.0 * mean_radius / thickness)
    aj = m0 * (20.79 * ratio + 11.90)
    theory = {
        "M0_N": m0,
        "alexander_N": 20.73 * m0 * ratio,
        "abramowicz_jones_N": aj,
        "abramowicz_jones_effective_N": aj / (0.86 - 0.568 * math.sqrt(thickness / (2.0 * mean_radius))),
        "alexander_half_length_mm": 1.35 * math.sqrt(mean_radius * thickness) * 1e3,
    }
    if proof_stress is not None:
        outer = 2.0 * mean_radius + thickness if outer_diameter is None else outer_diameter
        mp = proof_stress * thickness**2 / 4.0
        theory.update({
            "proof_stress_Pa": proof_stress,
            "Mp_N": mp,
            "guillow_N": 72.3 * mp * (outer / thickness) ** 0.32,
            "guillow_mean_diameter_N": 72.3 * mp * (2.0 * mean_radius / thickness) ** 0.32,
        })
    return theory


def _thermo_table(log_text: str, columns: tuple[str, ...] = THERMO_COLUMNS) -> dict[str, np.ndarray]:
    runs = parse_thermo(log_text)
    if not runs:
        raise RuntimeError("the run printed no thermo output")
    raw = runs[-1]
    return {name: raw[key] for name, key in zip(columns, raw)}


def _step_times(thermo: dict, steps) -> np.ndarray:
    """Simulated time at the given steps from the thermo rows (the time step may change
    during a run: fix dem/shell/timestep)."""
    return np.interp(np.asarray(steps, dtype=float), thermo["step"], thermo["time"])


def _ring_profile(positions: np.ndarray, case: CylinderImpact):
    """Original ring heights and each ring's mean radial displacement."""
    rings = positions.reshape(case.n_along, case.n_around, 3)
    radius = 0.5 * (case.outer_diameter - case.thickness)
    return case.ring_heights, np.hypot(rings[..., 0], rings[..., 1]).mean(axis=1) - radius


def proof_stress(case: CylinderImpact, offset: float = 0.002) -> float:
    """The 0.2 % proof stress of the case's Ludwik curve: sigma_y + K offset^n (Pa)."""
    return case.sigma_y + case.hardening_K * offset**case.hardening_n


def fold_wavelength_reference(case: CylinderImpact) -> float:
    """Alexander's fold wavelength 2 x 1.35 sqrt(R h) (m)."""
    return 2.0 * 1.35 * math.sqrt(0.5 * (case.outer_diameter - case.thickness) * case.thickness)


def tube_folds(case: CylinderImpact, final: np.ndarray, frames=(), timestep: float = 0.0) -> FoldCount:
    """The folds of a finished tube run (:func:`count_folds` at a prominence of one wall
    thickness and Alexander's wavelength): final positions `final`, and the shape dumps
    `frames` as (step, positions) for when each fold appeared."""
    z0, radial = _ring_profile(final, case)
    history = [(step * timestep, _ring_profile(pos, case)[1]) for step, pos in frames if step >= 0]
    return count_folds(z0, radial, prominence=case.thickness, wavelength=fold_wavelength_reference(case),
                       top=case.length, frames=history)


def read_dump_positions(path: Path) -> np.ndarray:
    """Positions of a LAMMPS dump (columns id x y z), sorted by atom ID, read with
    MDAnalysis. Its reader moves the box's lower corner to the origin; that shift is
    undone from the dump's box bounds so that positions are LAMMPS's own."""
    import warnings

    import MDAnalysis as mda

    with warnings.catch_warnings():
        # a dump carries no types, masses or time step; MDAnalysis says so
        warnings.simplefilter("ignore", UserWarning)
        universe = mda.Universe(str(path), format="LAMMPSDUMP", topology_format="LAMMPSDUMP",
                                lammps_coordinate_convention="unscaled")
    lines = Path(path).read_text().splitlines()[:9]
    origin = np.array([float(lines[k].split()[0]) for k in (5, 6, 7)])
    order = np.argsort(universe.atoms.ids)
    return universe.atoms.positions[order].astype(float) + origin


def _read_dumps(folder: Path) -> list[tuple[int, np.ndarray]]:
    """(step, positions) of every shape dump, then (-1, positions) of the final one."""
    dumps = sorted(folder.glob("shape.*.dump"), key=lambda p: int(p.name.split(".")[1]))
    frames = [(int(path.name.split(".")[1]), read_dump_positions(path)) for path in dumps]
    if (folder / "final.dump").exists():
        frames.append((-1, read_dump_positions(folder / "final.dump")))
    return frames


def _plots(out: Path, thermo: dict, case: CylinderImpact, frames, fold: FoldCount,
           z0: np.ndarray, radial: np.ndarray) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    crush = (thermo["wall_position"] - thermo["wall_position"][0]) * 1e3
    files = {}
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(crush, thermo["wall_force"] * 1e-3, lw=1)
    ax.set_xlabel("wall displacement (mm)")
    ax.set_ylabel("wall force (kN)")
    ax.set_title("cylinder impact: force-displacement")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "force_displacement.png", dpi=120)
    plt.close(fig)
    files["force_displacement"] = "force_displacement.png"

    t = thermo["time"] * 1e3
    fig, ax = plt.subplots(figsize=(6, 4))
    for key, label in (("wall_kinetic", "wall kinetic"), ("plastic_work", "plastic (dissipated)"),
                       ("elastic", "elastic"), ("kinetic", "tube kinetic"),
                       ("contact_loss", "contact loss")):
        ax.plot(t, thermo[key], label=label)
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("energy (J)")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "energy.png", dpi=120)
    plt.close(fig)
    files["energy"] = "energy.png"

    shown = frames[:-1][:: max((len(frames) - 1) // 4, 1)][:4] + frames[-1:]
    radii = [np.hypot(p[:, 0], p[:, 1]) * 1e3 for _, p in shown]
    low, high = min(r.min() for r in radii), max(r.max() for r in radii)
    fig, axes = plt.subplots(1, len(shown), figsize=(2.4 * len(shown), 5), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, (step, pos), radius in zip(axes, shown, radii):
        front = pos[:, 1] < 0.0
        ax.scatter(pos[front, 0] * 1e3, pos[front, 2] * 1e3, s=1.5, c=radius[front],
                   cmap="viridis", vmin=low, vmax=high)
        ax.set_aspect("equal")
        ax.set_title("final" if step < 0 else f"step {step}", fontsize=9)
        ax.set_xlabel("x (mm)")
    axes[0].set_ylabel("z (mm)")
    fig.suptitle("deformed tube (front half, colour = radius)")
    fig.tight_layout()
    fig.savefig(out / "shapes.png", dpi=120)
    plt.close(fig)
    files["shapes"] = "shapes.png"

    fig, ax = plt.subplots(figsize=(4, 5))
    ax.plot(radial * 1e3, z0 * 1e3)
    for c in fold.centres:
        ax.axhline(c * 1e3, color="r", lw=0.5)
    ax.set_xlabel("mean radial displacement (mm)")
    ax.set_ylabel("original height (mm)")
    ax.set_title(f"{fold.folds} fold(s)" + (", progressive" if fold.progressive else ""))
    fig.tight_layout()
    fig.savefig(out / "fold_profile.png", dpi=120)
    plt.close(fig)
    files["fold_profile"] = "fold_profile.png"
    return files


def _digest(path: Path) -> str:
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _reusable(out: Path, case: CylinderImpact) -> dict | None:
    """The report of a finished run in `out` whose deck and data file are the ones `case`
    writes now (written to a scratch folder and compared byte for byte), else None."""
    import tempfile

    folder = out / "case"
    record = out / "run.json" if (out / "run.json").is_file() else out / "report.json"
    if not (record.is_file() and (folder / "final.dump").is_file() and (folder / "log.lammps").is_file()):
        return None
    with tempfile.TemporaryDirectory() as scratch:
        fresh = write_cylinder_case(case, Path(scratch))
        for path in (fresh.deck, fresh.data):
            old = folder / path.name
            if not old.is_file() or _digest(old) != _digest(path):
                return None
    return json.loads(record.read_text())


def run_cylinder(case: CylinderImpact | None = None, *, ranks: int = 2,
                 out: Path = Path("results/cylinder"), progress: bool = True,
                 reuse: bool = False) -> dict:
    """Run the tube impact and write its report; returns the report dictionary.

    With `reuse`, a finished run already in `out` whose deck and data file are exactly
    what `case` writes is analysed again instead of run again (its wall time, rank count
    and plugin build are the ones recorded in ``run.json``, or in an older run's
    ``report.json``)."""
    case = case or CylinderImpact()
    out = Path(out)
    old = _reusable(out, case) if reuse else None
    files = write_cylinder_case(case, out / "case")
    if old is None:
        plugin = plugin_provenance()
        start = time.perf_counter()
        # the run ends when the wall stops, well before the duration bound: show its speed
        run_lammps_streaming(files.deck, np=ranks, cwd=files.folder, total_time=case.duration,
                             progress=progress, log=files.folder / "log.lammps",
                             status=(THERMO_COLUMNS.index("wall_velocity"), "wall {:.1f} m/s"))
        wall_time = time.perf_counter() - start
        # what the analysis cannot recompute, written before it (see reuse)
        (out / "run.json").write_text(json.dumps({"wall_time_s": wall_time, "ranks": ranks, "plugin": plugin,
                                                  "mesh": case.mesh_name}, indent=2) + "\n")
    else:
        wall_time, ranks = old["wall_time_s"], old["ranks"]
        plugin = old.get("plugin", "not recorded")
    log = (files.folder / "log.lammps").read_text()
    return cylinder_report(case, files, log, wall_time=wall_time, ranks=ranks, out=out, plugin=plugin,
                           reused=old is not None)


def _cost_text(c: dict) -> str:
    return (f"Cost (LAMMPS' timing breakdown): {c['ns_per_bond_step']:.0f} ns per bond-step, "
            f"{c['ns_per_particle_step']:.0f} ns per particle-step (core time), "
            f"{c['particle_steps_per_s']:.3g} particle-steps/s; of the loop Bond "
            f"{c['bond_share']:.0%}, Comm {c['comm_share']:.0%}, Modify {c['modify_share']:.0%}, "
            f"Output {c['output_share']:.0%}; the ranks' Bond times spread by "
            f"{c['bond_rank_spread']:.1%}.")


def cylinder_report(case: CylinderImpact, files, log: str, *, wall_time: float, ranks: int,
                    out: Path, plugin: str = "not recorded", reused: bool = False) -> dict:
    """Analyse a finished tube run (its case folder `files.folder`, log text `log`) and
    write ``report.json``, ``report.md`` and the plots into `out` (made if missing)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    thermo = _thermo_table(log)
    frames = _read_dumps(files.folder)
    final = frames[-1][1]
    z0, radial = _ring_profile(final, case)
    fold = tube_folds(case, final, frames[:-1], files.timestep)

    crush = thermo["wall_position"] - thermo["wall_position"][0]
    force = thermo["wall_force"]
    mean_force = float(thermo["wall_work"][-1] / crush[-1]) if crush[-1] > 0 else float("nan")
    ke0 = case.kinetic_energy
    stored = {k: float(thermo[k][-1]) for k in
              ("wall_kinetic", "kinetic", "rotational", "elastic", "plastic_work",
               "fracture_energy", "contact_energy", "contact_loss")}
    residual = (ke0 - sum(stored.values())) / ke0
    theory = crush_theory(mean_radius=0.5 * (case.outer_diameter - case.thickness),
                          thickness=case.thickness, flow_stress=case.sigma_y,
                          proof_stress=proof_stress(case), outer_diameter=case.outer_diameter)
    spacing = np.diff(case.ring_heights)
    report = {
        "case": "cylinder",
        "mesh": case.mesh_name,
        "elements": case.elements,
        "n_around": case.n_around,
        "n_along": case.n_along,
        "graded": case.grading is not None,
        "ring_spacing_mm": [float(spacing.min() * 1e3), float(spacing.max() * 1e3)],
        "arc_mm": float(math.pi * (case.outer_diameter - case.thickness) / case.n_around * 1e3),
        "ranks": ranks,
        "plugin": plugin,
        "reanalysed": reused,
        "timestep_s": files.timestep,
        "timestep_rule": files.timestep_rule,
        "critical_timestep_estimate_s": files.critical_timestep,
        "steps": int(thermo["step"][-1]),
        "mean_timestep_s": float(thermo["time"][-1] / thermo["step"][-1]) if thermo["step"][-1] else files.timestep,
        "simulated_time_s": float(thermo["time"][-1]),
        "wall_time_s": wall_time,
        "cost": scene_cost(log, particles=case.n_around * case.n_along),
        "folds": fold.folds,
        "fold_wavelength_mm": fold.wavelength * 1e3,
        "fold_centres_mm": [float(c * 1e3) for c in fold.centres],
        "fold_depths_mm": [float(d * 1e3) for d in fold.depths],
        "fold_amplitudes_mm": [float(a * 1e3) for a in fold.amplitudes],
        "fold_first_seen_ms": [float(t * 1e3) for t in fold.first_seen],
        "folds_progressive": fold.progressive,
        "folds_not_progressive_because": fold.why,
        "max_radial_mm": float(radial.max() * 1e3),
        "mean_force_N": mean_force,
        "peak_force_N": float(force.max()),
        "crush_mm": float(crush[-1] * 1e3),
        "wall_stopped": bool(thermo["wall_velocity"][-1] <= 0.0),
        "initial_kinetic_J": ke0,
        "energy_J": stored,
        "energy_residual": residual,
        "alexander_N": theory["alexander_N"],
        "abramowicz_jones_N": theory["abramowicz_jones_N"],
        "guillow_N": theory["guillow_N"],
        "theory": theory,
        "flow_stress_Pa": case.sigma_y,
        "paper_folds": 3,
        "case_parameters": {k: (v.__dict__ if hasattr(v, "__dict__") else v)
                            for k, v in asdict(case).items()},
    }
    report["plots"] = _plots(out, thermo, case, frames, fold, z0, radial)
    (out / "report.json").write_text(json.dumps(report, indent=2, default=float) + "\n")
    (out / "report.md").write_text(_markdown(report))
    return report


def _wavelength(mm: float, folds: int) -> str:
    """The fold wavelength, or why there is none (it needs two folds)."""
    if math.isfinite(mm):
        return f"{mm:.2f} mm"
    return f"– ({folds} fold{'' if folds == 1 else 's'}: a wavelength needs two)"


def _fold_positions(r: dict) -> str:
    """Fold crests' original distances from the impacted end (mm), top first."""
    if not r["folds"]:
        return "none"
    return ", ".join(f"{d:.1f}" for d in r["fold_depths_mm"])


def _mesh_text(r: dict) -> str:
    lo, hi = r["ring_spacing_mm"]
    rings = f"rings {lo:.3f} mm apart" if not r["graded"] else f"rings {lo:.3f} mm apart at the top to {hi:.3f} mm at the clamp"
    return f"{r['n_around']} x {r['n_along']} = {r['elements']} elements ({rings}, {r['arc_mm']:.3f} mm around)"


def _markdown(r: dict) -> str:
    e = r["energy_J"]
    t = r["theory"]
    progressive = ("progressive from the impacted end" if r["folds_progressive"]
                   else f"not progressive: {r['folds_not_progressive_because']}")
    seen = ", ".join("–" if not math.isfinite(x) else f"{x:.2f}" for x in r["fold_first_seen_ms"])
    lines = [
        "# Thin-cylinder impact (Goto, Arai, Nagata, section 4)",
        "",
        f"A6063-T6 tube, {_mesh_text(r)}, 55 g wall at 60 m/s; {r['ranks']} MPI ranks, "
        f"time step {r['timestep_s']:.3g} s ({r['timestep_rule']}; estimated critical "
        f"{r['critical_timestep_estimate_s']:.3g} s, mean step {r['mean_timestep_s']:.3g} s), "
        f"{r['steps']} steps, {r['simulated_time_s'] * 1e3:.3f} ms simulated in "
        f"{r['wall_time_s']:.1f} s.",
        "",
        _cost_text(r["cost"]),
        "",
        "| quantity | model | reference |",
        "|---|---|---|",
        f"| folds | {r['folds']} ({progressive}) | 3 (paper, experiment) |",
        (f"| fold crests from the impacted end (original length) | {_fold_positions(r)} mm; first seen at {seen} ms | |"
         if r["folds"] else "| fold crests from the impacted end | none | |"),
        f"| fold wavelength | {_wavelength(r['fold_wavelength_mm'], r['folds'])} | 2 x {t['alexander_half_length_mm']:.2f} mm (Alexander) |",
        f"| mean crushing force | {r['mean_force_N']:.0f} N | Guillow {t['guillow_N']:.0f} N (sigma_0.2 = "
        f"{t['proof_stress_Pa'] / 1e6:.0f} MPa); Alexander {t['alexander_N']:.0f} N, "
        f"Abramowicz-Jones {t['abramowicz_jones_N']:.0f} N ({t['abramowicz_jones_effective_N']:.0f} N "
        "with effective crushing distance) |",
        f"| peak force | {r['peak_force_N']:.0f} N | |",
        f"| crush | {r['crush_mm']:.2f} mm | |",
        "",
        "Folds: outward lobes of the rings' mean radial displacement standing at least one wall "
        "thickness above their bases (`demshell.impact.count_folds`). Theory: Guillow's empirical "
        "fit with M_p = sigma_0.2 t^2/4 and the outer diameter; Alexander and Abramowicz-Jones "
        f"with sigma0 = sigma_y = {r['flow_stress_Pa'] / 1e6:.0f} MPa and "
        f"M0 = (2/sqrt 3) sigma0 H^2/4 = {t['M0_N']:.2f} N.",
        "",
        "## Energy balance",
        "",
        f"Initial kinetic energy {r['initial_kinetic_J']:.3f} J; at the end:",
        "",
        "| part | J |",
        "|---|---|",
        *[f"| {k} | {v:.4f} |" for k, v in e.items()],
        f"| residual (fraction of initial) | {r['energy_residual']:+.4f} |",
        "",
        "![force](force_displacement.png) ![energy](energy.png)",
        "",
        "![shapes](shapes.png) ![folds](fold_profile.png)",
        "",
    ]
    return "\n".join(lines)


#: element budgets of the study's uniform meshes (:func:`demshell.generate.cylinder_layout`):
#: the paper's 2652 (17 x 156, the default mesh) and eight times it (105 x 203)
STUDY_BUDGETS = (2652, 21216)
#: the study's ring-spacing series: nodes around, and rings of uniform meshes at that count
#: (d_z = 0.495, 0.402 and 0.334 mm; with the 2652 budget's 17 x 156, 0.645 mm): the
#: series the mean force is extrapolated over
STUDY_SPACING = (17, (203, 250, 300))
#: mean forces within this fraction of each other on the two finest uniform meshes: converged
CONVERGED_TOLERANCE = 0.10


def study_cases(*, budgets=STUDY_BUDGETS, spacing=STUDY_SPACING, graded=(), paper: bool = True,
                **options) -> list[tuple[str, CylinderImpact]]:
    """The meshes of :func:`cylinder_mesh_study` as (role, case), role ``uniform`` (the
    layout rule's meshes for the element budgets), ``spacing`` (uniform, a fixed count
    around and more rings), ``paper`` (the paper's 39 x 68) or ``graded`` (`graded`: pairs
    of nodes around and (fine, zone, coarse, ratio), :func:`demshell.generate.graded_rings`;
    none by default); cheapest first (elements over the estimated critical step), so that
    the largest run last. `options` go to every case."""
    from .generate import cylinder, cylinder_layout
    from .scenes import PAPER_GRID
    from .section import critical_timestep

    cases = []
    for budget in budgets:
        n_around, n_along = cylinder_layout(budget)
        cases.append(("uniform", CylinderImpact(n_around=n_around, n_along=n_along, **options)))
    if spacing:
        n_around, rings = spacing
        cases += [("spacing", CylinderImpact(n_around=n_around, n_along=n, **options)) for n in rings]
    if paper:
        cases.append(("paper", CylinderImpact(n_around=PAPER_GRID[0], n_along=PAPER_GRID[1], **options)))
    for n_around, grading in graded:
        cases.append(("graded", CylinderImpact(n_around=n_around, grading=tuple(grading), **options)))

    def cost(case: CylinderImpact) -> float:
        model = cylinder(n_around=case.n_around, n_along=case.n_along, length=case.length,
                         outer_diameter=case.outer_diameter, thickness=case.thickness,
                         material=case.material,
                         rings=None if case.grading is None else case.ring_heights)
        return case.elements / critical_timestep(model)

    return sorted(cases, key=lambda rc: cost(rc[1]))


def extrapolate_mean_force(rows: list[dict]) -> dict:
    """The converged mean force from the uniform meshes that fold (ring spacing below the
    lattice's wrinkle floor), finest last.

    Richardson extrapolation in the ring spacing d_z needs three meshes whose forces
    change monotonically with d_z: F(d) = F_inf + a d^p, p from the three finest (their
    spacings need not be in a constant ratio: p solves the two differences' ratio). It
    is used when p lies in [0.5, 4]; its uncertainty is the distance from the finest
    mesh's force times 1.25 (Roache's safety factor for three meshes). When the forces
    change monotonically but p falls outside that range (the meshes are not in the
    asymptotic range: ``method`` "finest"), the estimate is the finest mesh's force, with
    Roache's two-mesh grid convergence index at an assumed first order as the uncertainty:
    3 |F_n - F_(n-1)| / (d_(n-1)/d_n - 1). Otherwise the forces scatter rather than
    converge, and the estimate is the middle of the band the folding meshes span, with
    half its width as the uncertainty."""
    folding = sorted((r for r in rows if r["folds"] >= 1), key=lambda r: -r["ring_spacing_mm"][0])
    forces = [r["mean_force_N"] for r in folding]
    band = [min(forces), max(forces)] if forces else [float("nan")] * 2
    result = {"meshes": [r["mesh"] for r in folding], "band_N": band, "method": "band",
              "order": None}
    if len(folding) >= 3:
        (d1, f1), (d2, f2), (d3, f3) = [(r["ring_spacing_mm"][0], r["mean_force_N"]) for r in folding[-3:]]
        if (f1 - f2) * (f2 - f3) > 0:
            order = _observed_order(d1, d2, d3, f1, f2, f3)
            if order is not None and 0.5 <= order <= 4.0:
                a = (f2 - f3) / (d2**order - d3**order)
                f_inf = f3 - a * d3**order
                result.update(method="richardson", order=order, value_N=f_inf,
                              uncertainty_N=1.25 * abs(f3 - f_inf),
                              used=[r["mesh"] for r in folding[-3:]])
                return result
            result.update(method="finest", order=order, value_N=f3,
                          uncertainty_N=3.0 * abs(f2 - f3) / (d2 / d3 - 1.0),
                          used=[r["mesh"] for r in folding[-2:]],
                          richardson_refused=("no observed order in [0.05, 8]" if order is None else
                                              f"observed order {order:.2f} outside [0.5, 4]"))
            return result
        result["richardson_refused"] = "the three finest forces do not change monotonically with the ring spacing"
    result.update(value_N=0.5 * (band[0] + band[1]), uncertainty_N=0.5 * (band[1] - band[0]))
    return result


def _observed_order(d1, d2, d3, f1, f2, f3) -> float | None:
    """p with (f1 - f2) / (f2 - f3) = (d1^p - d2^p) / (d2^p - d3^p), d1 > d2 > d3, by
    bisection on [0.05, 8]; None without a root there."""
    target = (f1 - f2) / (f2 - f3)

    def g(p):
        return (d1**p - d2**p) / (d2**p - d3**p) - target

    lo, hi = 0.05, 8.0
    if g(lo) * g(hi) > 0:
        return None
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(lo) * g(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _study_checks(rows: list[dict], converged: dict) -> dict:
    """The issue's requirements, measured: two finest uniform meshes, folds, Guillow band,
    paper count, energy residual, and the demo mesh (the fewest elements within 15 % of
    the converged force with at least 3 progressive folds)."""
    uniform = sorted((r for r in rows if r["role"] == "uniform"), key=lambda r: r["elements"])
    value = converged["value_N"]
    guillow = rows[0]["guillow_N"]
    checks = {}
    if len(uniform) >= 2:
        a, b = uniform[-2], uniform[-1]
        checks["two_finest"] = {
            "meshes": [a["mesh"], b["mesh"]],
            "mean_force_difference": abs(a["mean_force_N"] - b["mean_force_N"]) / b["mean_force_N"],
            "fold_difference": abs(a["folds"] - b["folds"]),
        }
        checks["two_finest"]["passes"] = bool(checks["two_finest"]["mean_force_difference"] <= CONVERGED_TOLERANCE
                                              and checks["two_finest"]["fold_difference"] <= 1)
        checks["finest_folds"] = {"mesh": b["mesh"], "folds": b["folds"], "progressive": b["folds_progressive"],
                                  "passes": bool(b["folds"] >= 3 and b["folds_progressive"])}
    checks["guillow"] = {"guillow_N": guillow, "ratio": value / guillow,
                         "passes": bool(0.8 <= value / guillow <= 1.5)}
    paper_count = [r for r in rows if r["elements"] == 2652 and r["role"] != "paper"]
    if paper_count:
        r = paper_count[0]
        checks["paper_count"] = {"mesh": r["mesh"], "folds": r["folds"], "progressive": r["folds_progressive"],
                                 "error": r["mean_force_N"] / value - 1.0,
                                 "passes": bool(r["folds"] >= 3 and r["folds_progressive"]
                                                and abs(r["mean_force_N"] / value - 1.0) <= 0.25)}
    checks["energy_residual"] = {"largest": max(abs(r["energy_residual"]) for r in rows),
                                 "passes": bool(all(abs(r["energy_residual"]) < 0.02 for r in rows))}
    demo = sorted((r for r in rows if r["folds"] >= 3 and r["folds_progressive"]
                   and abs(r["mean_force_N"] / value - 1.0) <= 0.15),
                  key=lambda r: (r["elements"], r["wall_time_s"]))
    checks["demo"] = ({"mesh": demo[0]["mesh"], "elements": demo[0]["elements"],
                       "error": demo[0]["mean_force_N"] / value - 1.0, "wall_time_s": demo[0]["wall_time_s"]}
                      if demo else None)
    return checks


STUDY_KEYS = ("mesh", "role", "elements", "n_around", "n_along", "graded", "ring_spacing_mm", "arc_mm",
              "folds", "fold_depths_mm", "fold_first_seen_ms", "folds_progressive",
              "folds_not_progressive_because", "fold_wavelength_mm", "mean_force_N", "peak_force_N",
              "crush_mm", "energy_residual", "wall_time_s", "ranks", "timestep_s", "steps", "plugin",
              "guillow_N", "alexander_N", "abramowicz_jones_N")


def _spacing_text(r: dict) -> str:
    lo, hi = r["ring_spacing_mm"]
    return f"{lo:.3f}" if not r["graded"] else f"{lo:.3f}–{hi:.2f}"


def _study_markdown(rows: list[dict], converged: dict, checks: dict) -> str:
    def line(r):
        depths = ", ".join(f"{d:.1f}" for d in r["fold_depths_mm"]) or "–"
        prog = "yes" if r["folds_progressive"] else "no"
        return (f"| {r['mesh']} ({r['role']}) | {r['elements']} | {_spacing_text(r)} | {r['arc_mm']:.2f} "
                f"| {r['folds']} ({prog}) | {depths} | "
                f"{'–' if not math.isfinite(r['fold_wavelength_mm']) else format(r['fold_wavelength_mm'], '.2f')} "
                f"| {r['mean_force_N']:.0f} | {r['peak_force_N']:.0f} | {r['crush_mm']:.2f} "
                f"| {r['energy_residual']:+.2%} | {r['wall_time_s']:.0f} | {r['ranks']} |")

    g = rows[0]
    method = (f"Richardson in the ring spacing over {', '.join(converged['used'])}: observed order "
              f"{converged['order']:.2f}" if converged["method"] == "richardson" else
              f"the finest mesh, {converged['used'][1]}, with the two-mesh grid convergence index of "
              f"{' and '.join(converged['used'])} at an assumed first order (Richardson refused: "
              f"{converged['richardson_refused']})" if converged["method"] == "finest" else
              f"the middle of the band of the folding uniform meshes ({', '.join(converged['meshes'])}; "
              f"Richardson refused: {converged.get('richardson_refused', 'fewer than three folding meshes')})")
    lines = [
        "# Tube crush: mesh convergence",
        "",
        "| mesh | elements | d_z (mm) | arc (mm) | folds (progressive) | fold crests from the top (mm) "
        "| wavelength (mm) | mean force (N) | peak force (N) | crush (mm) | energy residual | wall time (s) | ranks |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        *[line(r) for r in rows],
        "",
        f"Converged mean force: **{converged['value_N']:.0f} ± {converged['uncertainty_N']:.0f} N** "
        f"({method}); folding uniform meshes span {converged['band_N'][0]:.0f}–{converged['band_N'][1]:.0f} N.",
        "",
        f"References: Guillow {g['guillow_N']:.0f} N (sigma_0.2, outer diameter); Alexander "
        f"{g['alexander_N']:.0f} N, Abramowicz-Jones {g['abramowicz_jones_N']:.0f} N (sigma_y); paper and "
        "experiment 3 folds; Alexander's wavelength 2 x 1.35 sqrt(R h) = "
        f"{2 * 1.35 * math.sqrt(8.2e-3 * 0.6e-3) * 1e3:.2f} mm (for the paper tube).",
        "",
        "## Checks",
        "",
    ]
    c = checks
    if "two_finest" in c:
        t = c["two_finest"]
        lines.append(f"* two finest uniform meshes ({' and '.join(t['meshes'])}): mean forces "
                     f"{t['mean_force_difference']:.1%} apart, folds differ by {t['fold_difference']} "
                     f"(within 10 % and 1: {'yes' if t['passes'] else '**no**'})")
        f = c["finest_folds"]
        lines.append(f"* finest mesh {f['mesh']}: {f['folds']} folds, "
                     f"{'progressive from the impacted end' if f['progressive'] else 'not progressive'} "
                     f"(>= 3 progressive: {'yes' if f['passes'] else '**no**'})")
    t = c["guillow"]
    lines.append(f"* converged mean force / Guillow = {t['ratio']:.2f} (0.8-1.5: {'yes' if t['passes'] else '**no**'})")
    if "paper_count" in c:
        t = c["paper_count"]
        lines.append(f"* the paper's 2652 elements as {t['mesh']}: {t['folds']} folds "
                     f"({'progressive' if t['progressive'] else 'not progressive'}), mean force "
                     f"{t['error']:+.1%} of the converged (>= 3 progressive and within 25 %: "
                     f"{'yes' if t['passes'] else '**no**'})")
    t = c["energy_residual"]
    lines.append(f"* largest energy residual {t['largest']:.2%} (under 2 % everywhere: {'yes' if t['passes'] else '**no**'})")
    d = c["demo"]
    lines.append("* demo mesh (fewest elements with >= 3 progressive folds and the mean force within 15 %): "
                 + (f"{d['mesh']}, {d['elements']} elements, {d['error']:+.1%}, {d['wall_time_s']:.0f} s"
                    if d else "**none**"))
    lines.append("")
    return "\n".join(lines)


def cylinder_mesh_study(*, budgets=STUDY_BUDGETS, spacing=STUDY_SPACING, graded=(),
                        paper: bool = True, ranks: int = 2,
                        out: Path = Path("results/cylinder_mesh"), progress: bool = True,
                        reuse: bool = False, **options) -> dict:
    """The tube at the study's meshes (:func:`study_cases`): uniform meshes for element
    budgets and for growing ring counts, the paper's 39 x 68 (and graded meshes if given).
    Each run's report goes to ``out/<mesh>/``; the summary (:func:`mesh_study_summary`)
    to `out`. With `reuse`, finished runs whose deck and data file are unchanged are
    analysed again instead of run again. Returns the rows, the extrapolation and the checks."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for role, case in study_cases(budgets=budgets, spacing=spacing, graded=graded, paper=paper, **options):
        print(f"{role} {case.mesh_name}: {case.elements} elements", flush=True)
        report = run_cylinder(case, ranks=ranks, out=out / case.mesh_name, progress=progress, reuse=reuse)
        print(f"  {report['folds']} folds ({'progressive' if report['folds_progressive'] else 'not progressive'}), "
              f"{report['mean_force_N']:.0f} N, residual {report['energy_residual']:+.2%}, "
              f"{report['wall_time_s']:.0f} s{' (reanalysed)' if report['reanalysed'] else ''}", flush=True)
        rows.append(study_row(role, report))
    return mesh_study_summary(rows, out=out, series_around=spacing[0] if spacing else None)


def study_row(role: str, report: dict) -> dict:
    """One row of the mesh study from a run's report (:func:`run_cylinder`)."""
    return {"role": role, **{k: report[k] for k in STUDY_KEYS if k != "role"}}


def mesh_study_summary(rows: list[dict], *, out: Path, series_around: int | None = None) -> dict:
    """Extrapolate, check and write the mesh study of `rows` (:func:`study_row`):
    ``mesh_study.json``, ``mesh_study.md`` (table, extrapolated force, the checks) and
    ``mesh_study.png`` into `out`. The mean force is extrapolated over the uniform meshes
    with `series_around` nodes around (the ring-spacing series; all uniform meshes if None),
    so that the ring spacing is the one parameter that changes. Returns the rows, the
    extrapolation and the checks."""
    out = Path(out)
    order = ("uniform", "spacing", "paper", "graded")
    unknown = sorted({r["role"] for r in rows} - set(order))
    if unknown or not rows:
        raise ValueError(f"mesh study rows: roles {unknown} are not among {order}" if unknown
                         else "mesh study: no rows")
    rows = sorted(rows, key=lambda r: (order.index(r["role"]), r["elements"]))
    series = [r for r in rows if r["role"] in ("uniform", "spacing")
              and (series_around is None or r["n_around"] == series_around)]
    converged = extrapolate_mean_force(series)
    checks = _study_checks(rows, converged)
    study = {"rows": rows, "converged": converged, "checks": checks}
    out.mkdir(parents=True, exist_ok=True)
    (out / "mesh_study.json").write_text(json.dumps(study, indent=2, default=float) + "\n")
    (out / "mesh_study.md").write_text(_study_markdown(rows, converged, checks))
    _study_plot(out / "mesh_study.png", rows, converged)
    return study


def _study_plot(path: Path, rows: list[dict], converged: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for role, style in (("uniform", "o-"), ("spacing", "D-"), ("paper", "s"), ("graded", "^")):
        sel = sorted((r for r in rows if r["role"] == role), key=lambda r: r["elements"])
        if not sel:
            continue
        axes[0].plot([r["elements"] for r in sel], [r["mean_force_N"] for r in sel], style, label=role)
        axes[1].plot([r["ring_spacing_mm"][0] for r in sel], [r["mean_force_N"] for r in sel],
                     style if role != "uniform" else "o", label=role)
    for ax in axes:
        ax.axhspan(converged["value_N"] - converged["uncertainty_N"], converged["value_N"] + converged["uncertainty_N"],
                   color="0.85", label="converged")
        ax.axhline(rows[0]["guillow_N"], color="tab:red", lw=0.8, ls="--", label="Guillow")
        ax.set_ylabel("mean crushing force (N)")
        ax.grid(alpha=0.3)
    axes[0].set_xscale("log")
    axes[0].set_xlabel("elements")
    axes[1].set_xlabel("ring spacing at the impacted end d_z (mm)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# --- aircraft crash (paper section 3)

def read_damage_frames(path: Path) -> list[tuple[int, np.ndarray, np.ndarray]]:
    """(step, atom IDs, value) of every frame of a per-atom dump with the columns id and
    one value, such as the aircraft's ``damage.dump`` (broken bonds of the nodes that lost
    one). Its frames list only the damaged nodes, so their sizes differ, which MDAnalysis'
    reader (fixed atom count) does not allow; the text is read directly."""
    lines = Path(path).read_text().splitlines()
    frames = []
    k = 0
    while k < len(lines):
        step, count = int(lines[k + 1]), int(lines[k + 3])
        rows = np.array([line.split() for line in lines[k + 9:k + 9 + count]], dtype=float).reshape(count, 2)
        frames.append((step, rows[:, 0].astype(np.int64), rows[:, 1]))
        k += 9 + count
    return frames


def _broken_bonds(path: Path, bonds: np.ndarray) -> np.ndarray:
    """Indices into `bonds` (0-based node pairs) of the bonds absent from, or listed with
    a non-positive type in, a local dump of ``batom1 batom2 btype``."""
    table = np.loadtxt(path, skiprows=9, ndmin=2)
    intact = table[table[:, 3] > 0]
    pairs = np.sort(intact[:, 1:3].astype(np.int64) - 1, axis=1)
    alive = {(int(a), int(b)) for a, b in pairs}
    return np.array([k for k, (a, b) in enumerate(bonds) if (int(a), int(b)) not in alive], dtype=np.int64)


def _first_failure(frames, broken: np.ndarray, files, thermo) -> dict | None:
    """Where and when bonds break first: the first damage frame's nodes, their regions and
    stations, and the bonds broken at the end whose two nodes were both damaged then."""
    plane = files.model
    hit = next(((step, ids) for step, ids, _ in frames if ids.size), None)
    if hit is None:
        return None
    step, ids = hit
    nodes = ids - 1
    x0 = plane.shell.positions[nodes, 0]
    nose = float(plane.shell.positions[:, 0].max())
    damaged = np.zeros(plane.elements, dtype=bool)
    damaged[nodes] = True
    first = broken[damaged[plane.shell.bonds[broken]].all(axis=1)]
    names, counts = np.unique(plane.node_region_names()[nodes], return_counts=True)
    bond_names, bond_counts = np.unique(plane.bond_region_names()[first], return_counts=True)
    thermo_first = np.flatnonzero(thermo["broken_bonds"] > 0)
    return {
        "time_s": float(thermo["time"][thermo_first[0]]) if thermo_first.size else float(_step_times(thermo, step)),
        "damage_frame_time_s": float(_step_times(thermo, step)),
        "nodes": int(nodes.size),
        "node_regions": {str(k): int(v) for k, v in zip(names, counts)},
        "bond_regions": {str(k): int(v) for k, v in zip(bond_names, bond_counts)},
        "distance_behind_nose_m": [nose - float(x0.max()), nose - float(x0.min())],
        "height_m": [float(plane.shell.positions[nodes, 2].min()), float(plane.shell.positions[nodes, 2].max())],
    }


def _region_colours(plane) -> np.ndarray:
    palette = {"nose": "0.55", "fuselage": "0.55", "tail_cone": "0.55", "wing_upper": "tab:blue",
               "wing_lower": "tab:cyan", "horizontal_tail": "tab:green", "vertical_tail": "tab:olive"}
    return np.array([palette[name] for name in plane.node_region_names()], dtype=object)


def _aircraft_plots(out: Path, thermo: dict, files, frames, damage_frames, final_lost: np.ndarray,
                    broken: np.ndarray, first: dict | None, ke0: float, residual: np.ndarray,
                    trusted: float) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    plane = files.model
    t = thermo["time"]
    plots = {}

    def untrusted(ax) -> None:
        if trusted < t[-1]:
            ax.axvspan(trusted, t[-1], color="0.9", zorder=0, label="energy balance lost")

    fig, ax = plt.subplots(figsize=(7, 4))
    untrusted(ax)
    ax.plot(t, thermo["wall_force"] * 1e-6, lw=0.4, color="0.6", label="instantaneous")
    ax.plot(t, thermo["wall_force_mean"] * 1e-6, lw=1.0, label="mean over each thermo interval")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("wall force (MN)")
    ax.set_title("aircraft crash: force on the rigid wall")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "wall_force.png", dpi=120)
    plt.close(fig)
    plots["wall_force"] = "wall_force.png"

    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    for ax, limited in zip(axes, (False, True)):
        untrusted(ax)
        for key, label in (("kinetic", "kinetic"), ("plastic_work", "plastic (dissipated)"),
                           ("elastic", "elastic"), ("contact_loss", "contact loss"),
                           ("contact_energy", "contact spring"), ("rotational", "rotational")):
            ax.plot(t, thermo[key] * 1e-6, label=label)
        ax.plot(t, residual * ke0 * 1e-6, "k--", label="residual (not accounted)")
        if first:
            ax.axvline(first["time_s"], color="r", lw=0.6, label="first fracture")
        if limited:
            ax.set_ylim(-0.1 * ke0 * 1e-6, 1.1 * ke0 * 1e-6)
            ax.set_xlim(0.0, min(t[-1], 2.0 * trusted))
            ax.set_title("the same, within the initial kinetic energy", fontsize=9)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("energy (MJ)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "energy.png", dpi=120)
    plt.close(fig)
    plots["energy"] = "energy.png"

    # deformation at about 0, 0.2, 0.4, 0.6 and 0.8 s (paper Fig. 4): damaged nodes red
    times = _step_times(thermo, [step for step, _ in frames])
    picks = sorted({int(np.argmin(np.abs(times - w))) for w in np.linspace(0.0, times[-1], 5)})
    damage_steps = np.array([step for step, _, _ in damage_frames])
    colours = _region_colours(plane)
    fig = plt.figure(figsize=(15, 3.3 * len(picks)))
    grid = fig.add_gridspec(len(picks), 3, width_ratios=[1.3, 1.0, 1.0])
    for row, k in enumerate(picks):
        step, pos = frames[k]
        lost = np.zeros(plane.elements)
        if damage_steps.size and step >= damage_steps[0]:
            _, ids, values = damage_frames[int(np.searchsorted(damage_steps, step, side="right")) - 1]
            lost[ids - 1] = values
        colour = list(np.where(lost > 0, "red", colours))
        ax = fig.add_subplot(grid[row, 0], projection="3d")
        ax.scatter(pos[:, 0], pos[:, 1], pos[:, 2], s=1.2, c=colour, depthshade=False)
        ax.view_init(elev=22, azim=-125)
        ax.set_xlim(files.wall_x - 68.0, files.wall_x)
        ax.set_ylim(-31, 31)
        ax.set_zlim(-8, 12)
        ax.set_box_aspect((68, 62, 20), zoom=1.25)
        ax.set_axis_off()
        ax.set_title(f"t = {times[k]:.3f} s", fontsize=10)
        for col, (b, label) in enumerate(((1, "y (m)"), (2, "z (m)")), start=1):
            ax = fig.add_subplot(grid[row, col])
            ax.scatter(pos[:, 0], pos[:, b], s=1.0, c=colour)
            ax.axvline(files.wall_x, color="k", lw=2)
            ax.set_xlim(files.wall_x - 68.0, files.wall_x + 2.0)
            ax.set_ylim(*((-34.0, 34.0) if b == 1 else (-12.0, 16.0)))    # fragments may fly off
            ax.set_aspect("equal")
            ax.set_ylabel(label)
            ax.set_title("top" if b == 1 else "side", fontsize=9)
    fig.suptitle("deformation (grey fuselage, blue wings, green tail; red: nodes that lost a bond; "
                 "black line: the wall)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "deformation.png", dpi=90)
    plt.close(fig)
    plots["deformation"] = "deformation.png"

    # damage on the undeformed airframe while the energy balance holds and at the end
    p0 = plane.shell.positions
    damage_steps = np.array([step for step, _, _ in damage_frames])
    early = np.zeros(plane.elements)
    k = int(np.searchsorted(_step_times(thermo, damage_steps), trusted, side="right")) - 1
    if k >= 0:
        early[damage_frames[k][1] - 1] = damage_frames[k][2]
    fig, axes = plt.subplots(2, 2, figsize=(16, 9), gridspec_kw={"height_ratios": [3, 1]})
    vmax = max(final_lost.max(), 1.0)
    for col, (lost, title) in enumerate(((early, f"while the energy balance holds (to t = {trusted:.3f} s)"),
                                         (final_lost, f"at t = {t[-1]:.3f} s"))):
        for ax, (b, label) in zip(axes[:, col], ((1, "y (m)"), (2, "z (m)"))):
            ax.scatter(p0[:, 0], p0[:, b], s=2, c="0.85")
            hit = lost > 0
            sc = ax.scatter(p0[hit, 0], p0[hit, b], s=8, c=lost[hit], cmap="inferno_r", vmin=0, vmax=vmax)
            if col == 1:     # the broken bonds themselves
                ends = p0[plane.shell.bonds[broken]][:, :, [0, b]]
                ax.add_collection(LineCollection(ends, colors="red", linewidths=0.5))
            if first is not None and (col == 1 or first["damage_frame_time_s"] <= trusted):
                _, ids, _ = next(f for f in damage_frames if f[1].size)
                ax.scatter(p0[ids - 1, 0], p0[ids - 1, b], s=60, facecolors="none", edgecolors="blue",
                           label=f"first damage ({first['damage_frame_time_s']:.3f} s)")
                ax.legend(loc="lower left", fontsize=8)
            ax.set_aspect("equal")
            ax.set_xlabel("x (m, undeformed; nose at right)")
            ax.set_ylabel(label)
        axes[0, col].set_title(f"{int((lost > 0).sum())} nodes lost bonds, {title}"
                               + (f"; {len(broken)} broken bonds in red" if col else ""), fontsize=10)
    fig.colorbar(sc, ax=axes, label="broken bonds per node", shrink=0.6)
    fig.savefig(out / "damage_map.png", dpi=100)
    plt.close(fig)
    plots["damage_map"] = "damage_map.png"
    return plots


def run_aircraft(case: AircraftCrash | None = None, *, ranks: int = 2,
                 out: Path = Path("results/aircraft"), progress: bool = True) -> dict:
    """Run the aircraft crash and write its report; returns the report dictionary.

    Energy residual: (initial kinetic energy - kinetic - rotational - elastic - plastic
    work - fracture energy - contact spring - contact loss) / initial kinetic energy, at
    the end and before the first fracture, and the first time it leaves 1 %. The fracture
    energy (``f_DEMSHELL_HISTORY_SYNC``) is what the broken bonds took away: their work
    and stored energy, which compute bond/local no longer sees.
    """
    case = case or AircraftCrash()
    out = Path(out)
    files = write_aircraft_case(case, out / "case")
    start = time.perf_counter()
    log = run_lammps_streaming(files.deck, np=ranks, cwd=files.folder, total_time=case.duration,
                               progress=progress, log=files.folder / "log.lammps",
                               status=(AIRCRAFT_THERMO_COLUMNS.index("broken_bonds"), "{:.0f} broken"))
    return aircraft_report(case, files, log, wall_time=time.perf_counter() - start, ranks=ranks, out=out)


def aircraft_report(case: AircraftCrash, files, log: str, *, wall_time: float, ranks: int, out: Path) -> dict:
    """Analyse a finished aircraft run (its case folder `files.folder`, screen output or log
    `log`) and write ``report.json``, ``report.md`` and the pictures into `out`."""
    out = Path(out)
    thermo = _thermo_table(log, AIRCRAFT_THERMO_COLUMNS)
    plane = files.model
    # shape dumps in time order, ending with the final state at the last step
    frames = [(step if step >= 0 else int(thermo["step"][-1]), pos) for step, pos in _read_dumps(files.folder)]
    if len(frames) > 1 and frames[-2][0] == frames[-1][0]:
        frames.pop()
    damage_frames = read_damage_frames(files.folder / "damage.dump")
    final_lost = np.zeros(plane.elements)
    _, ids, values = read_damage_frames(files.folder / "final_damage.dump")[0]
    final_lost[ids - 1] = values
    broken = _broken_bonds(files.folder / "final_bonds.dump", plane.shell.bonds)

    ke0 = float(thermo["kinetic"][0] + thermo["rotational"][0])
    parts = ("kinetic", "rotational", "elastic", "plastic_work", "fracture_energy",
             "contact_energy", "contact_loss")
    accounted = sum(thermo[k] for k in parts)
    residual = (ke0 - accounted) / ke0
    first = _first_failure(damage_frames, broken, files, thermo)
    intact = thermo["broken_bonds"] == 0
    before = float(residual[intact][-1]) if intact.any() else float("nan")
    # energy created or lost beyond 1 % of the initial: the run is not to be trusted from then
    off = np.flatnonzero(np.abs(residual) > 0.01)
    trusted = float(thermo["time"][off[0] - 1]) if off.size else float(thermo["time"][-1])
    window = thermo["time"] <= trusted
    dt_thermo = np.diff(thermo["time"], prepend=0.0)
    impulse = float(np.sum(thermo["wall_force_mean"] * dt_thermo))
    momentum = plane.total_mass * case.speed
    nose = float(plane.shell.positions[:, 0].max())
    tail_end = plane.shell.positions[:, 0] < 1e-9
    final = frames[-1][1]
    broken_names, broken_counts = np.unique(plane.bond_region_names()[broken], return_counts=True)
    report = {
        "case": "aircraft",
        "elements": plane.elements,
        "bonds": int(len(plane.shell.bonds)),
        "ranks": ranks,
        "timestep_s": files.timestep,
        "timestep_rule": files.timestep_rule,
        "mean_timestep_s": float(thermo["time"][-1] / thermo["step"][-1]) if thermo["step"][-1] else files.timestep,
        "critical_timestep_estimate_s": files.critical_timestep,
        "paper_timestep_s": PAPER_AIRCRAFT_TIMESTEP,
        "paper_timestep_exceeds_estimate": PAPER_AIRCRAFT_TIMESTEP > files.critical_timestep,
        "timestep_warning": files.timestep_warning,
        "steps": int(thermo["step"][-1]),
        "simulated_time_s": float(thermo["time"][-1]),
        "wall_time_s": wall_time,
        "total_mass_kg": plane.total_mass,
        "lower_fuselage_factor": plane.lower_fuselage_factor,
        "lower_fuselage_factor_solved": plane.lower_fuselage_factor_solved,
        "paper_lower_fuselage_factor": 4.73,
        "mass_by_region_kg": plane.masses_by_region(),
        "broken_bonds": int(round(thermo["broken_bonds"][-1])),
        "broken_bonds_by_region": {str(k): int(v) for k, v in zip(broken_names, broken_counts)},
        "damaged_nodes": int((final_lost > 0).sum()),
        "first_failure": first,
        "initial_kinetic_J": ke0,
        "energy_J": {k: float(thermo[k][-1]) for k in parts},
        "energy_residual": float(residual[-1]),
        "energy_residual_before_fracture": before,
        "energy_balance_lost_at_s": float(thermo["time"][off[0]]) if off.size else None,
        "trusted_until_s": trusted,
        "trusted_window": {
            "broken_bonds": int(round(thermo["broken_bonds"][window][-1])),
            "kinetic_fraction_left": float(thermo["kinetic"][window][-1] / ke0),
            "plastic_work_J": float(thermo["plastic_work"][window][-1]),
            "peak_mean_wall_force_N": float(thermo["wall_force_mean"][window].max()),
            "mean_wall_force_N": float(np.mean(thermo["wall_force_mean"][window])),
            "centre_of_mass_speed_m_s": float(thermo["vcm_x"][window][-1]),
        },
        "peak_wall_force_N": float(thermo["wall_force"].max()),
        "peak_mean_wall_force_N": float(thermo["wall_force_mean"].max()),
        "wall_impulse_Ns": impulse,
        "initial_momentum_Ns": momentum,
        "final_centre_of_mass_speed_m_s": float(thermo["vcm_x"][-1]),
        "tail_end_travel_m": float((final[tail_end, 0] - plane.shell.positions[tail_end, 0]).mean()),
        "nose_x_m": nose,
        "wall_x_m": files.wall_x,
        "case_parameters": asdict(case),
        "geometry": plane.geometry,
    }
    report["plots"] = _aircraft_plots(out, thermo, files, frames, damage_frames, final_lost, broken,
                                      first, ke0, residual, trusted)
    (out / "report.json").write_text(json.dumps(report, indent=2, default=float) + "\n")
    (out / "report.md").write_text(_aircraft_markdown(report))
    return report


def _aircraft_markdown(r: dict) -> str:
    e = r["energy_J"]
    g = r["geometry"]
    f = r["first_failure"]
    w = r["trusted_window"]
    if f:
        where = (f"at t = {f['time_s'] * 1e3:.2f} ms (first damage dump {f['damage_frame_time_s'] * 1e3:.1f} ms): "
                 f"{f['nodes']} nodes, regions {f['node_regions']}, broken bonds there {f['bond_regions']}, "
                 f"{f['distance_behind_nose_m'][0]:.1f}-{f['distance_behind_nose_m'][1]:.1f} m behind the nose "
                 f"tip, heights {f['height_m'][0]:.2f} to {f['height_m'][1]:.2f} m")
    else:
        where = "no bond broke"
    lost = r["energy_balance_lost_at_s"]
    dt_note = ("the paper's 10 us **exceeds** the estimate" if r["paper_timestep_exceeds_estimate"]
               else "the paper's 10 us is below the estimate")
    lines = [
        "# Aircraft crash (Goto, Arai, Nagata, section 3)",
        "",
        f"Simplified Boeing 777-200, {r['elements']} elements (paper 2894), {r['bonds']} bonds, "
        f"{r['total_mass_kg']:.1f} kg, 80 m/s into a fixed rigid wall; {r['ranks']} MPI ranks, time step "
        f"{r['timestep_s']:.3g} s ({r['timestep_rule']}; estimated critical "
        f"{r['critical_timestep_estimate_s']:.3g} s, mean step {r['mean_timestep_s']:.3g} s; {dt_note}), "
        f"{r['steps']} steps, {r['simulated_time_s']:.3f} s simulated in {r['wall_time_s']:.1f} s.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| total mass | {r['total_mass_kg']:.3f} kg (paper 126 000 kg) |",
        f"| lower-fuselage base factor | {r['lower_fuselage_factor']:.4f} on top of x3 "
        f"({'solved' if r['lower_fuselage_factor_solved'] else 'given'}; paper 4.73) |",
        f"| broken bonds | {r['broken_bonds']} of {r['bonds']} ({r['damaged_nodes']} nodes lost a bond) |",
        f"| broken bonds by region | {r['broken_bonds_by_region']} |",
        f"| what fails first | {where} |",
        f"| peak wall force | {r['peak_wall_force_N'] / 1e6:.1f} MN instantaneous, "
        f"{r['peak_mean_wall_force_N'] / 1e6:.1f} MN averaged |",
        f"| wall impulse | {r['wall_impulse_Ns'] / 1e6:.2f} MN s of the initial momentum "
        f"{r['initial_momentum_Ns'] / 1e6:.2f} MN s |",
        f"| centre-of-mass speed at the end | {r['final_centre_of_mass_speed_m_s']:.2f} m/s |",
        f"| tail end travel | {r['tail_end_travel_m']:.2f} m |",
        "",
        f"While the energy balance holds (to t = {r['trusted_until_s']:.4f} s): "
        f"{w['broken_bonds']} broken bonds, {w['kinetic_fraction_left']:.1%} of the kinetic energy left, "
        f"{w['plastic_work_J'] / 1e6:.1f} MJ dissipated plastically, wall force {w['mean_wall_force_N'] / 1e6:.1f} MN "
        f"on average and {w['peak_mean_wall_force_N'] / 1e6:.1f} MN at most, centre of mass at "
        f"{w['centre_of_mass_speed_m_s']:.1f} m/s."
        + ("" if r["energy_balance_lost_at_s"] is None else
           " The figures above for the whole run, and what fails first if it comes later, are "
           "not results of the model."),
        "",
        "Geometry: fuselage 64.0 x 6.0 m (nose {nose_length} m, tail cone {tail_length} m), span "
        "{span} m, wing root chord {wing_root_chord} m, tip {wing_tip_chord} m, skins "
        "{wing_root_thickness:.2f} m apart at the root; wing {wing_skin_area:.0f} m^2 of skin (two skins), "
        "fuselage {fuselage_skin_area:.0f} m^2, tail {tail_skin_area:.0f} m^2.".format(**g),
        "",
        "## Energy balance",
        "",
        f"Initial kinetic energy {r['initial_kinetic_J'] / 1e6:.3f} MJ; at the end:",
        "",
        "| part | MJ |",
        "|---|---|",
        *[f"| {k} | {v / 1e6:.4f} |" for k, v in e.items()],
        f"| residual (fraction of initial) | {r['energy_residual']:+.4f} |",
        f"| residual before the first fracture | {r['energy_residual_before_fracture']:+.2e} |",
        "",
        "A broken bond's stored and dissipated work leave the bond style's tallies; the "
        "fracture energy (the bond style's count of what broken bonds took away) puts them back.",
        "",
        ("The residual stays within 1 % of the initial kinetic energy throughout." if lost is None else
         f"**The residual leaves 1 % of the initial kinetic energy at t = {lost:.4f} s**: from then on "
         "the run is not to be trusted (a negative residual is energy created; see "
         "examples/aircraft_crash/README.md, known issue)."),
        "",
        "![wall force](wall_force.png) ![energy](energy.png)",
        "",
        "![deformation](deformation.png)",
        "",
        "![damage](damage_map.png)",
        "",
    ]
    return "\n".join(lines)
