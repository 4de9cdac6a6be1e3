"""Benchmark pipeline of the thin-cylinder impact: generate, run under mpirun, analyse, report;
and the thermo and dump readers the other scenes' reports share (:mod:`demshell.impact_study`:
the cylinder's mesh study; :mod:`demshell.impact_aircraft`: the aircraft crash;
:mod:`demshell.impact_square`: the square tube).

``demshell bench cylinder`` writes ``results/cylinder/``: the case folder, ``report.json``,
``report.md``, the force-displacement curve, the energy history and deformed shapes.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .cost import plugin_provenance
from .runner import parse_thermo, run_lammps_streaming, scene_cost
from .scenes import THERMO_COLUMNS, CylinderImpact, write_cylinder_case

__all__ = ["FoldCount", "count_folds", "crush_theory", "cylinder_report", "energy_balance_lines",
           "fold_wavelength_reference", "proof_stress", "read_dump_positions", "run_cylinder", "tube_folds",
           "wall_crush_balance"]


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


def tube_folds(case: CylinderImpact, final: np.ndarray, frames=(), timestep: float = 0.0, *,
               thermo: dict | None = None) -> FoldCount:
    """The folds of a finished tube run (:func:`count_folds` at a prominence of one wall
    thickness and Alexander's wavelength): final positions `final`, and the shape dumps
    `frames` as (step, positions) for when each fold appeared.

    A dump's time is its step times `timestep` (a fixed step), or with `thermo` (the run's
    thermo table) interpolated from its steps and times (:func:`_step_times`): a step that
    follows the estimate of the critical step changes during the run, and step x initial
    step would misdate the later dumps."""
    z0, radial = _ring_profile(final, case)
    shots = [(step, pos) for step, pos in frames if step >= 0]
    times = ([step * timestep for step, _ in shots] if thermo is None
             else _step_times(thermo, [step for step, _ in shots]))
    history = [(float(t), _ring_profile(pos, case)[1]) for t, (_, pos) in zip(times, shots)]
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


def clear_run_outputs(folder: Path) -> None:
    """Remove a previous run's dumps from a case folder before a new run there: the
    readers take every ``shape.*.dump`` they find, and a run of another mesh or length
    leaves snapshots this one does not overwrite."""
    folder = Path(folder)
    for pattern in ("shape.*.dump", "links.*.dump", "final.dump"):
        for old in folder.glob(pattern):
            old.unlink()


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
        clear_run_outputs(files.folder)
        plugin = plugin_provenance()
        load = [os.getloadavg()[0]]
        start = time.perf_counter()
        # the run ends when the wall stops, well before the duration bound: show its speed
        run_lammps_streaming(files.deck, np=ranks, cwd=files.folder, total_time=case.duration,
                             progress=progress, log=files.folder / "log.lammps",
                             status=(THERMO_COLUMNS.index("wall_velocity"), "wall {:.1f} m/s"))
        wall_time = time.perf_counter() - start
        load.append(os.getloadavg()[0])
        # what the analysis cannot recompute, written before it (see reuse)
        (out / "run.json").write_text(json.dumps({"wall_time_s": wall_time, "ranks": ranks, "plugin": plugin,
                                                  "mesh": case.mesh_name, "load_average": load},
                                                 indent=2) + "\n")
    else:
        wall_time, ranks = old["wall_time_s"], old["ranks"]
        plugin = old.get("plugin", "not recorded")
        load = old.get("load_average")
    log = (files.folder / "log.lammps").read_text()
    return cylinder_report(case, files, log, wall_time=wall_time, ranks=ranks, out=out, plugin=plugin,
                           reused=old is not None, load_average=load)


def _cost_text(c: dict) -> str:
    return (f"Cost (LAMMPS' timing breakdown): {c['ns_per_bond_step']:.0f} ns per bond-step, "
            f"{c['ns_per_particle_step']:.0f} ns per particle-step (core time), "
            f"{c['particle_steps_per_s']:.3g} particle-steps/s; of the loop Bond "
            f"{c['bond_share']:.0%}, Comm {c['comm_share']:.0%}, Modify {c['modify_share']:.0%}, "
            f"Output {c['output_share']:.0%}; the ranks' Bond times spread by "
            f"{c['bond_rank_spread']:.1%}.")


def cylinder_report(case: CylinderImpact, files, log: str, *, wall_time: float, ranks: int,
                    out: Path, plugin: str = "not recorded", reused: bool = False,
                    load_average: list[float] | None = None) -> dict:
    """Analyse a finished tube run (its case folder `files.folder`, log text `log`) and
    write ``report.json``, ``report.md`` and the plots into `out` (made if missing).
    `load_average`: the machine's 1-minute load average when the run started and ended
    (None: not recorded), kept beside the wall time it qualifies."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    thermo = _thermo_table(log)
    frames = _read_dumps(files.folder)
    final = frames[-1][1]
    z0, radial = _ring_profile(final, case)
    fold = tube_folds(case, final, frames[:-1], files.timestep, thermo=thermo)

    force = thermo["wall_force"]
    ke0 = case.kinetic_energy
    crush, mean_force, stored, residual = wall_crush_balance(thermo, kinetic_energy=ke0)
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
        "load_average": None if load_average is None else [float(x) for x in load_average],
        "element_steps": case.n_around * case.n_along * int(thermo["step"][-1]),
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
        "stored_elastic_fraction": stored["elastic"] / ke0,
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


def wall_crush_balance(thermo: dict, *, kinetic_energy: float):
    """A wall impact's crush and energy balance from its thermo table
    (:data:`demshell.scenes.THERMO_COLUMNS`).

    Returns
    -------
    crush : numpy.ndarray
        The wall's travel since the first row (m), positive towards the structure.
    mean_force : float
        The wall's work over its final travel (N), nan before it has moved.
    stored : dict of str to float
        The energy parts at the end (J).
    residual : float
        (initial kinetic energy - their sum) / initial kinetic energy.
    """
    crush = thermo["wall_position"] - thermo["wall_position"][0]
    crush = -crush if crush[-1] < 0 else crush
    mean_force = float(thermo["wall_work"][-1] / crush[-1]) if crush[-1] > 0 else float("nan")
    stored = {k: float(thermo[k][-1]) for k in
              ("wall_kinetic", "kinetic", "rotational", "elastic", "plastic_work",
               "fracture_energy", "contact_energy", "contact_loss")}
    return crush, mean_force, stored, (kinetic_energy - sum(stored.values())) / kinetic_energy


def energy_balance_lines(r: dict) -> list[str]:
    """The report's energy-balance section (Markdown lines) of an impact report with
    ``initial_kinetic_J``, ``energy_J``, ``energy_residual`` and ``stored_elastic_fraction``."""
    return [
        "## Energy balance",
        "",
        f"Initial kinetic energy {r['initial_kinetic_J']:.3f} J; at the end:",
        "",
        "| part | J |",
        "|---|---|",
        *[f"| {k} | {v:.4f} |" for k, v in r["energy_J"].items()],
        f"| residual (fraction of initial) | {r['energy_residual']:+.2e} |",
        "",
        f"Elastic energy left in the bonds: {r['stored_elastic_fraction']:.1%} of the "
        "initial kinetic energy. A crushed metal tube springs back by little: a large share is "
        "energy held by springs that do not yield (README, Square-tube crash box).",
        "",
    ]


def _load_text(load) -> str:
    """The machine's load average at a run's start and end, as the wall time's qualifier."""
    return "" if not load else f" (1-minute load average {load[0]:.1f} at the start, {load[-1]:.1f} at the end)"


def _markdown(r: dict) -> str:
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
        f"{r['steps']} steps ({r['element_steps']:.3g} element-steps), {r['simulated_time_s'] * 1e3:.3f} ms "
        f"simulated in {r['wall_time_s']:.1f} s{_load_text(r.get('load_average'))}.",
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
        *energy_balance_lines(r),
        "![force](force_displacement.png) ![energy](energy.png)",
        "",
        "![shapes](shapes.png) ![folds](fold_profile.png)",
        "",
    ]
    return "\n".join(lines)
