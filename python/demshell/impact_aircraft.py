"""Benchmark pipeline of the aircraft crash (paper section 3): run under mpirun, read the
damage, write the report (``demshell bench aircraft`` writes ``results/aircraft/``).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .impact import _read_dumps, _step_times, _thermo_table, clear_run_outputs
from .runner import run_lammps_streaming
from .scenes import AIRCRAFT_THERMO_COLUMNS, PAPER_AIRCRAFT_TIMESTEP, AircraftCrash, write_aircraft_case

__all__ = ["aircraft_report", "read_damage_frames", "run_aircraft"]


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
    clear_run_outputs(files.folder)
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
        f"| residual (fraction of initial) | {r['energy_residual']:+.2e} |",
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

