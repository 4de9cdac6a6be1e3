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
from .scenes import THERMO_COLUMNS, CylinderImpact, write_cylinder_case

__all__ = ["FoldCount", "count_folds", "crush_theory", "cylinder_mesh_study",
           "read_dump_positions", "run_cylinder"]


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


def _thermo_table(log_text: str) -> dict[str, np.ndarray]:
    runs = parse_thermo(log_text)
    if not runs:
        raise RuntimeError("the run printed no thermo output")
    raw = runs[-1]
    return {name: raw[key] for name, key in zip(THERMO_COLUMNS, raw)}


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
               "contact_energy", "contact_loss")}
    residual = (ke0 - sum(stored.values())) / ke0
    theory = crush_theory(mean_radius=0.5 * (case.outer_diameter - case.thickness),
                          thickness=case.thickness, flow_stress=case.sigma_y)
    report = {
        "case": "cylinder",
        "elements": case.elements,
        "ranks": ranks,
        "timestep_s": files.timestep,
        "critical_timestep_estimate_s": files.critical_timestep,
        "steps": int(thermo["step"][-1]),
        "simulated_time_s": float(thermo["time"][-1]),
        "wall_time_s": wall_time,
        "folds": fold.folds,
        "fold_wavelength_mm": fold.wavelength * 1e3,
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


def _markdown(r: dict) -> str:
    e = r["energy_J"]
    t = r["theory"]
    lines = [
        "# Thin-cylinder impact (Goto, Arai, Nagata, section 4)",
        "",
        f"A6063-T6 tube, {r['elements']} elements, 55 g wall at 60 m/s; {r['ranks']} MPI ranks, "
        f"time step {r['timestep_s']:.3g} s (estimated critical {r['critical_timestep_estimate_s']:.3g} s), "
        f"{r['steps']} steps, {r['simulated_time_s'] * 1e3:.3f} ms simulated in "
        f"{r['wall_time_s']:.1f} s.",
        "",
        "| quantity | model | reference |",
        "|---|---|---|",
        f"| folds | {r['folds']} | 3 (paper, experiment) |",
        f"| fold wavelength | {r['fold_wavelength_mm']:.2f} mm | 2 x {t['alexander_half_length_mm']:.2f} mm (Alexander) |",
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
        f"| {r['elements']} | {r['folds']} | {r['fold_wavelength_mm']:.2f} | {r['mean_force_N']:.0f} "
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
