"""Benchmark pipeline of the impact scenes: generate, run under mpirun, analyse, report.

``demshell bench cylinder`` writes ``results/cylinder/``: the case folder, ``report.json``,
``report.md``, the force-displacement curve, the energy history and deformed shapes.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .runner import parse_thermo, run_lammps_streaming
from .scenes import (AIRCRAFT_THERMO_COLUMNS, PAPER_AIRCRAFT_TIMESTEP, THERMO_COLUMNS, AircraftCrash,
                     CylinderImpact, write_aircraft_case, write_cylinder_case)

__all__ = ["FoldCount", "count_folds", "crush_theory", "cylinder_mesh_study",
           "aircraft_report", "read_damage_frames", "read_dump_positions", "run_aircraft",
           "run_cylinder"]


@dataclass(frozen=True)
class FoldCount:
    """Folds found on a tube's radial-displacement profile."""

    folds: int
    centres: np.ndarray          # original axial positions of the fold crests (m)
    wavelength: float            # mean crest spacing (m), nan for fewer than 2 folds


def count_folds(z0: np.ndarray, radial: np.ndarray, *, threshold: float) -> FoldCount:
    """Count folds as outward lobes of a tube's mean radial displacement.

    A fold is a maximal run of consecutive rings (ordered by their original axial
    position `z0`) whose outward radial displacement exceeds `threshold`; its crest is
    the run's largest displacement. The wavelength is the mean spacing of successive
    crests in the original coordinate, i.e. the tube length one fold consumes (twice
    Alexander's fold half-length).

    Parameters
    ----------
    z0 : numpy.ndarray
        Original axial position of each ring.
    radial : numpy.ndarray
        Mean radial displacement of each ring (outward positive).
    threshold : float
        Outward displacement that marks a lobe (for example half the wall thickness).
    """
    z0 = np.asarray(z0, dtype=float)
    radial = np.asarray(radial, dtype=float)
    if z0.shape != radial.shape or z0.ndim != 1:
        raise ValueError(f"z0 and radial must be 1-D of one length, got {z0.shape} and {radial.shape}")
    if not threshold > 0:
        raise ValueError(f"threshold = {threshold!r} must be > 0")
    order = np.argsort(z0)
    z0, radial = z0[order], radial[order]
    outside = radial > threshold
    edges = np.diff(np.concatenate([[0], outside.astype(int), [0]]))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    centres = np.array([z0[s + np.argmax(radial[s:e])] for s, e in zip(starts, ends)])
    wavelength = float(np.diff(centres).mean()) if len(centres) > 1 else float("nan")
    return FoldCount(folds=len(centres), centres=centres, wavelength=wavelength)


def crush_theory(*, mean_radius: float, thickness: float, flow_stress: float) -> dict[str, float]:
    """Mean axial crushing force of a tube folding axisymmetrically.

    M0 = (2/sqrt(3)) sigma0 H^2 / 4 (Jones, Structural Impact). Alexander (1960):
    P = 20.73 M0 (2R/H)^1/2. Abramowicz and Jones (1984): P = M0 (20.79 (2R/H)^1/2 + 11.90),
    and divided by 0.86 - 0.568 (H/2R)^1/2 with the effective crushing distance.
    Alexander's fold half-length is 1.35 (R H)^1/2.
    """
    m0 = 2.0 / math.sqrt(3.0) * flow_stress * thickness**2 / 4.0
    ratio = math.sqrt(2.0 * mean_radius / thickness)
    aj = m0 * (20.79 * ratio + 11.90)
    return {
        "M0_N": m0,
        "alexander_N": 20.73 * m0 * ratio,
        "abramowicz_jones_N": aj,
        "abramowicz_jones_effective_N": aj / (0.86 - 0.568 * math.sqrt(thickness / (2.0 * mean_radius))),
        "alexander_half_length_mm": 1.35 * math.sqrt(mean_radius * thickness) * 1e3,
    }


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
    z0 = np.linspace(0.0, case.length, case.n_along)
    return z0, np.hypot(rings[..., 0], rings[..., 1]).mean(axis=1) - radius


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
    ax.set_title(f"{fold.folds} fold(s)")
    fig.tight_layout()
    fig.savefig(out / "fold_profile.png", dpi=120)
    plt.close(fig)
    files["fold_profile"] = "fold_profile.png"
    return files


def run_cylinder(case: CylinderImpact | None = None, *, ranks: int = 2,
                 out: Path = Path("results/cylinder"), progress: bool = True) -> dict:
    """Run the tube impact and write its report; returns the report dictionary."""
    case = case or CylinderImpact()
    out = Path(out)
    files = write_cylinder_case(case, out / "case")
    start = time.perf_counter()
    # the run ends when the wall stops, well before the duration bound: show its speed
    log = run_lammps_streaming(files.deck, np=ranks, cwd=files.folder, total_time=case.duration,
                               progress=progress, log=files.folder / "log.lammps",
                               status=(THERMO_COLUMNS.index("wall_velocity"), "wall {:.1f} m/s"))
    wall_time = time.perf_counter() - start
    thermo = _thermo_table(log)
    frames = _read_dumps(files.folder)
    final = frames[-1][1]
    z0, radial = _ring_profile(final, case)
    fold = count_folds(z0, radial, threshold=0.5 * case.thickness)

    crush = thermo["wall_position"] - thermo["wall_position"][0]
    force = thermo["wall_force"]
    mean_force = float(thermo["wall_work"][-1] / crush[-1]) if crush[-1] > 0 else float("nan")
    ke0 = case.kinetic_energy
    stored = {k: float(thermo[k][-1]) for k in
              ("wall_kinetic", "kinetic", "rotational", "elastic", "plastic_work",
               "fracture_energy", "contact_energy", "contact_loss")}
    residual = (ke0 - sum(stored.values())) / ke0
    theory = crush_theory(mean_radius=0.5 * (case.outer_diameter - case.thickness),
                          thickness=case.thickness, flow_stress=case.sigma_y)
    report = {
        "case": "cylinder",
        "elements": case.elements,
        "ranks": ranks,
        "timestep_s": files.timestep,
        "timestep_rule": files.timestep_rule,
        "critical_timestep_estimate_s": files.critical_timestep,
        "steps": int(thermo["step"][-1]),
        "mean_timestep_s": float(thermo["time"][-1] / thermo["step"][-1]) if thermo["step"][-1] else files.timestep,
        "simulated_time_s": float(thermo["time"][-1]),
        "wall_time_s": wall_time,
        "folds": fold.folds,
        "fold_wavelength_mm": fold.wavelength * 1e3,
        "fold_centres_mm": [float(c * 1e3) for c in fold.centres],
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


def _markdown(r: dict) -> str:
    e = r["energy_J"]
    t = r["theory"]
    lines = [
        "# Thin-cylinder impact (Goto, Arai, Nagata, section 4)",
        "",
        f"A6063-T6 tube, {r['elements']} elements, 55 g wall at 60 m/s; {r['ranks']} MPI ranks, "
        f"time step {r['timestep_s']:.3g} s ({r['timestep_rule']}; estimated critical "
        f"{r['critical_timestep_estimate_s']:.3g} s, mean step {r['mean_timestep_s']:.3g} s), "
        f"{r['steps']} steps, {r['simulated_time_s'] * 1e3:.3f} ms simulated in "
        f"{r['wall_time_s']:.1f} s.",
        "",
        "| quantity | model | reference |",
        "|---|---|---|",
        f"| folds | {r['folds']} | 3 (paper, experiment) |",
        f"| fold wavelength | {_wavelength(r['fold_wavelength_mm'], r['folds'])} | 2 x {t['alexander_half_length_mm']:.2f} mm (Alexander) |",
        f"| mean crushing force | {r['mean_force_N']:.0f} N | Alexander {t['alexander_N']:.0f} N, "
        f"Abramowicz-Jones {t['abramowicz_jones_N']:.0f} N ({t['abramowicz_jones_effective_N']:.0f} N "
        "with effective crushing distance) |",
        f"| peak force | {r['peak_force_N']:.0f} N | |",
        f"| crush | {r['crush_mm']:.2f} mm | |",
        "",
        f"Theory with flow stress sigma0 = sigma_y = {r['flow_stress_Pa'] / 1e6:.0f} MPa and "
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


def cylinder_mesh_study(*, resolutions=((39, 68), (52, 91), (78, 135)), ranks: int = 2,
                        out: Path = Path("results/cylinder_mesh"), progress: bool = True) -> list[dict]:
    """The tube at several resolutions: mean force, folds and run time, table and plot."""
    out = Path(out)
    rows = []
    for n_around, n_along in resolutions:
        report = run_cylinder(CylinderImpact(n_around=n_around, n_along=n_along), ranks=ranks,
                              out=out / f"{n_around}x{n_along}", progress=progress)
        rows.append({k: report[k] for k in ("elements", "folds", "fold_wavelength_mm",
                                            "mean_force_N", "peak_force_N", "crush_mm",
                                            "energy_residual", "wall_time_s")})
    (out / "mesh_study.json").write_text(json.dumps(rows, indent=2) + "\n")
    header = "| elements | folds | wavelength (mm) | mean force (N) | crush (mm) | residual | wall time (s) |"
    table = [header, "|---|---|---|---|---|---|---|"] + [
        f"| {r['elements']} | {r['folds']} | {_wavelength(r['fold_wavelength_mm'], r['folds'])} | {r['mean_force_N']:.0f} "
        f"| {r['crush_mm']:.2f} | {r['energy_residual']:+.4f} | {r['wall_time_s']:.1f} |" for r in rows]
    (out / "mesh_study.md").write_text("\n".join(table) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot([r["elements"] for r in rows], [r["mean_force_N"] for r in rows], "o-")
    ax.set_xscale("log")
    ax.set_xlabel("elements")
    ax.set_ylabel("mean crushing force (N)")
    fig.tight_layout()
    fig.savefig(out / "mesh_study.png", dpi=120)
    plt.close(fig)
    return rows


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
