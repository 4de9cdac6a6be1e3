"""Report of a scene run (:func:`demshell.scene_case.run_scene`): energy balance,
force-displacement, damage map, pictures (PNG through matplotlib) and the VTK series."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .runner import parse_thermo

__all__ = ["scene_report"]


def _thermo(log: str, columns) -> dict[str, np.ndarray]:
    runs = parse_thermo(log)
    if not runs:
        raise RuntimeError("the run printed no thermo output")
    raw = runs[-1]
    if len(raw) != len(columns):
        raise RuntimeError(f"thermo has {len(raw)} columns, the deck's scene expects {len(columns)}")
    return {name: raw[key] for name, key in zip(columns, raw)}


def _frames(folder: Path):
    from .vtk import read_dump

    shapes = sorted(folder.glob("shape.*.dump"), key=lambda p: int(p.name.split(".")[1]))
    frames = [read_dump(p)[0] for p in shapes]
    if (folder / "final.dump").exists():
        frames.append(read_dump(folder / "final.dump")[0])
    return frames


def _positions(frame, n):
    x = np.zeros((n, 3))
    ids = frame.columns["id"].astype(np.int64) - 1
    x[ids] = np.column_stack([frame.columns[c] for c in "xyz"])
    return x


def _broken(case) -> np.ndarray:
    """Indices of the model's links missing from the final links dump."""
    from .vtk import read_dump

    path = case.folder / "final_links.dump"
    if not path.exists():
        return np.zeros(0, dtype=np.int64)
    frame = read_dump(path)[0]
    names = list(frame.columns)
    intact = {tuple(sorted(p)) for p in np.column_stack([frame.columns[names[0]], frame.columns[names[1]]]).astype(int).tolist()}
    bonds = (case.model.bonds + 1).tolist()
    return np.array([k for k, b in enumerate(bonds) if tuple(sorted(b)) not in intact], dtype=np.int64)


def scene_report(case, log: str, *, wall_time: float, ranks: int, out: Path) -> dict:
    """Analyse a finished scene run and write ``report.json``, ``report.md``, the plots and
    ``vtk/NAME.pvd`` into `out`; returns the report."""
    out = Path(out)
    scene = case.scene
    thermo = _thermo(log, case.columns)
    model = case.model
    n = len(model.positions)
    wall = "wall_force" in thermo
    parts = ["kinetic", "rotational", "elastic", "plastic_work", "fracture_energy"]
    if wall:
        parts = ["wall_kinetic"] + parts + ["contact_energy", "contact_loss"]
    final = {k: float(thermo[k][-1]) for k in parts}
    brought = case.initial_kinetic
    residual = (brought - sum(final.values())) / brought if brought > 0 else float("nan")
    excess = thermo["energy_total"] - thermo["energy_input"]
    frames = _frames(case.folder)
    last = _positions(frames[-1], n) if frames else model.positions
    damage = np.zeros(n)
    if frames and "v_damage" in frames[-1].columns:
        damage[frames[-1].columns["id"].astype(int) - 1] = frames[-1].columns["v_damage"]
    broken = _broken(case)
    displacement = np.linalg.norm(last - model.positions, axis=1)
    report = {
        "scene": scene.name,
        "description": scene.description,
        "nodes": n,
        "links": int(len(model.bonds)),
        "ranks": ranks,
        "timestep_s": case.timestep,
        "critical_timestep_estimate_s": case.critical_timestep,
        "steps": int(thermo["step"][-1]),
        "simulated_time_s": float(thermo["time"][-1]),
        "wall_time_s": wall_time,
        "mass_kg": float(model.masses.sum()),
        "energy_brought_in_J": brought,
        "energy_J": final,
        "energy_residual": residual,
        "largest_energy_excess_J": float(excess.max()),
        "energy_margin": scene.energy_margin,
        "broken_bonds": int(round(thermo["broken_bonds"][-1])),
        "damaged_nodes": int((damage > 0).sum()),
        "largest_displacement_m": float(displacement.max()),
    }
    if wall:
        crush = np.abs(thermo["wall_position"] - thermo["wall_position"][0])
        report.update({
            "peak_wall_force_N": float(thermo["wall_force"].max()),
            "wall_travel_m": float(crush[-1]),
            "wall_work_J": float(thermo["wall_work"][-1]),
            "mean_wall_force_N": (float(thermo["wall_work"][-1] / crush[-1]) if crush[-1] > 0 else None),
            "wall_velocity_end_m_s": float(thermo["wall_velocity"][-1]),
        })
    if scene.pictures:
        report["plots"] = _plots(out, case, thermo, frames, damage, broken, wall)
    if scene.vtk and frames:
        from .vtk import write_vtk_series

        shapes = sorted(case.folder.glob("shape.*.dump"), key=lambda p: int(p.name.split(".")[1]))
        links = sorted(case.folder.glob("links.*.dump"), key=lambda p: int(p.name.split(".")[1]))
        cells = model.cells
        pvd = write_vtk_series(shapes, data=case.data, out=out / "vtk", name=scene.name, link_dumps=links,
                               cells=cells, timestep=case.timestep)
        report["vtk"] = str(pvd.relative_to(out))
    (out / "report.json").write_text(json.dumps(report, indent=2, default=float) + "\n")
    (out / "report.md").write_text(_markdown(report, wall))
    return report


def _plots(out: Path, case, thermo, frames, damage, broken, wall) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    files = {}
    model = case.model
    if wall:
        crush = np.abs(thermo["wall_position"] - thermo["wall_position"][0]) * 1e3
        fig, ax = plt.subplots(figsize=(6, 4))
        ax.plot(crush, thermo["wall_force"] * 1e-3, lw=1)
        ax.set_xlabel("wall displacement (mm)")
        ax.set_ylabel("wall force (kN)")
        ax.set_title(f"{case.scene.name}: force-displacement")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / "force_displacement.png", dpi=110)
        plt.close(fig)
        files["force_displacement"] = "force_displacement.png"

    t = thermo["time"] * 1e3
    fig, ax = plt.subplots(figsize=(6, 4))
    keys = [("kinetic", "kinetic"), ("elastic", "elastic"), ("plastic_work", "plastic (dissipated)"),
            ("fracture_energy", "fracture")]
    if wall:
        keys = [("wall_kinetic", "wall kinetic"), *keys, ("contact_loss", "contact loss")]
    for key, label in keys:
        ax.plot(t, thermo[key], label=label)
    ax.plot(t, thermo["energy_total"], "k--", lw=0.8, label="total")
    ax.plot(t, thermo["energy_input"], "k:", lw=0.8, label="put in")
    ax.set_xlabel("time (ms)")
    ax.set_ylabel("energy (J)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "energy.png", dpi=110)
    plt.close(fig)
    files["energy"] = "energy.png"

    p0 = model.positions
    span = np.ptp(p0, axis=0)
    flat = int(np.argmin(span))
    a, b = [k for k in range(3) if k != flat]
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.scatter(p0[:, a], p0[:, b], s=4, c="0.85")
    hit = damage > 0
    sc = ax.scatter(p0[hit, a], p0[hit, b], s=10, c=damage[hit], cmap="inferno_r", vmin=0, vmax=1)
    if len(broken):
        from matplotlib.collections import LineCollection

        ax.add_collection(LineCollection(p0[model.bonds[broken]][:, :, [a, b]], colors="red", linewidths=0.6))
    ax.set_aspect("equal")
    ax.set_xlabel("xyz"[a] + " (m, undeformed)")
    ax.set_ylabel("xyz"[b] + " (m)")
    ax.set_title(f"damage: {int(hit.sum())} nodes lost links, {len(broken)} broken links (red)", fontsize=9)
    fig.colorbar(sc, ax=ax, label="damage (1 - links / links at start)", shrink=0.8)
    fig.tight_layout()
    fig.savefig(out / "damage_map.png", dpi=110)
    plt.close(fig)
    files["damage_map"] = "damage_map.png"

    if frames:
        n = len(p0)
        picks = sorted({int(round(k)) for k in np.linspace(0, len(frames) - 1, min(4, len(frames)))})
        fig = plt.figure(figsize=(3.6 * len(picks), 3.6))
        lows, highs = p0.min(axis=0), p0.max(axis=0)
        umax = 0.0
        for col, k in enumerate(picks):
            x = _positions(frames[k], n)
            lows, highs = np.minimum(lows, x.min(axis=0)), np.maximum(highs, x.max(axis=0))
            umax = max(umax, float(np.linalg.norm(x - p0, axis=1).max()))
        for col, k in enumerate(picks):
            x = _positions(frames[k], n)
            u = np.linalg.norm(x - p0, axis=1)
            ax = fig.add_subplot(1, len(picks), col + 1, projection="3d")
            segments = x[model.bonds]
            ax.add_collection(Line3DCollection(segments, colors="0.6", linewidths=0.3))
            ax.scatter(x[:, 0], x[:, 1], x[:, 2], s=2, c=u, cmap="viridis", vmin=0.0, vmax=umax or 1.0,
                       depthshade=False)
            ax.set_xlim(lows[0], highs[0])
            ax.set_ylim(lows[1], highs[1])
            ax.set_zlim(lows[2], highs[2])
            ax.set_box_aspect(np.maximum(highs - lows, 1e-3 * (highs - lows).max()))
            ax.set_axis_off()
            ax.set_title(f"t = {frames[k].step * case.timestep * 1e3:.3f} ms", fontsize=9)
        fig.suptitle(f"{case.scene.name}: deformed shape (colour = displacement)", fontsize=10)
        fig.tight_layout()
        fig.savefig(out / "shapes.png", dpi=110)
        plt.close(fig)
        files["shapes"] = "shapes.png"
    return files


def _fmt_optional(value, scale=1.0, unit="", digits=4):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value * scale:.{digits}g}{unit}"


def _markdown(r: dict, wall: bool) -> str:
    lines = [
        f"# {r['scene']}",
        "",
        r["description"],
        "",
        f"{r['nodes']} nodes, {r['links']} links, {r['mass_kg']:.6g} kg; {r['ranks']} MPI rank(s), time step "
        f"{r['timestep_s']:.4g} s (estimated critical {r['critical_timestep_estimate_s']:.4g} s), "
        f"{r['steps']} steps, {r['simulated_time_s'] * 1e3:.4g} ms simulated in {r['wall_time_s']:.1f} s.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| broken links | {r['broken_bonds']} ({r['damaged_nodes']} nodes lost a link) |",
        f"| largest displacement | {r['largest_displacement_m'] * 1e3:.4g} mm |",
    ]
    if wall:
        lines += [
            f"| peak wall force | {r['peak_wall_force_N']:.5g} N |",
            f"| wall travel | {r['wall_travel_m'] * 1e3:.4g} mm |",
            f"| mean wall force (work / travel) | {_fmt_optional(r['mean_wall_force_N'], unit=' N', digits=5)} |",
            f"| wall work | {r['wall_work_J']:.5g} J |",
            f"| wall velocity at the end | {r['wall_velocity_end_m_s']:.4g} m/s |",
        ]
    lines += [
        "",
        "## Energy balance",
        "",
        f"Energy brought in (initial kinetic energy of the bodies and the wall): {r['energy_brought_in_J']:.6g} J; "
        "at the end:",
        "",
        "| part | J |",
        "|---|---|",
        *[f"| {k} | {v:.6g} |" for k, v in r["energy_J"].items()],
        f"| residual (fraction brought in) | {_fmt_optional(r['energy_residual'], digits=3)} |",
        "",
        f"Largest excess of the total over the energy put in: {r['largest_energy_excess_J']:.4g} J (the "
        f"watchdog stops the run above {100 * r['energy_margin']:g} % of the energy brought in).",
        "",
    ]
    plots = r.get("plots", {})
    if plots:
        lines += [" ".join(f"![{k}]({v})" for k, v in plots.items()), ""]
    if "vtk" in r:
        lines += [f"ParaView: open `{r['vtk']}` (deformed shell as quadrilaterals, fields displacement, "
                  "velocity, damage, plastic_strain; links as lines with `broken`).", ""]
    return "\n".join(lines)
