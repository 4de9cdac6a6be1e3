"""A scene (:mod:`demshell.scenefile`) as a runnable case, and its run.

:func:`write_scene_case` writes ``NAME.data``, a complete commented deck ``NAME.in`` (time
step, integrator, Poisson fix, the laws' ``bond_coeff`` lines, supports, impactor, thermo,
dumps and an energy watchdog) and a copy of the scene; :func:`run_scene` runs it and writes
the report (:mod:`demshell.report`).

Energy watchdog: the decks stop (``fix halt ... error hard``) when the total energy --
kinetic, rotational, bond potential, plastic work, fracture energy, contact spring and
contact loss -- exceeds the work put in (the initial kinetic energy of the bodies plus
the wall's work on them) by more than ``energy_margin`` (default 5 %) of the energy
brought in (initial kinetic energy of bodies and wall): the signature of a time step
that is too large or of a contact too stiff for it.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .generate import cylinder, graded_rings, plate, square_tube
from .lammps_input import BondType, write_data, write_deck
from .model import ALUMINIUM_A2024_T4, Material, ShellModel, _fmt
from .scenefile import Part, Scene, SceneError, load_scene
from .section import critical_timestep

__all__ = ["SceneCase", "run_scene", "scene_model", "write_scene_case"]


# --- the model

@dataclass(eq=False)
class _Built:
    model: ShellModel
    part_nodes: dict[str, np.ndarray]
    velocities: np.ndarray
    aircraft: object = None


def scene_model(scene: Scene) -> ShellModel:
    """The shell model of all the scene's parts (groups ``PART`` and ``PART_GROUP``)."""
    return _build(scene).model


def _part_model(scene: Scene, part: Part):
    from . import mesh as mesh_module

    p = dict(part.parameters)
    material = scene.materials[part.material] if isinstance(part.material, str) else None
    try:
        if part.generator == "plate":
            model = plate(material=material, thickness=part.thickness, **p)
        elif part.generator == "cylinder":
            if "grading" in p:           # rings graded along the axis (see CylinderImpact)
                fine, zone, coarse, ratio = p.pop("grading")
                p["rings"] = graded_rings(length=p.get("length", 100e-3), fine=fine, zone=zone,
                                          coarse=coarse, ratio=ratio)
                if p.setdefault("n_along", len(p["rings"])) != len(p["rings"]):
                    raise SceneError(f"parts.{part.name}: n_along = {p['n_along']} does not match the "
                                     f"grading's {len(p['rings'])} rings (leave n_along out with grading)")
            model = cylinder(material=material, thickness=part.thickness, **p)
        elif part.generator == "square_tube":
            model = square_tube(material=material, thickness=part.thickness, **p)
        elif part.generator == "aircraft":
            from .aircraft import aircraft

            if material != ALUMINIUM_A2024_T4:
                raise SceneError(f"parts.{part.name}: the aircraft is calibrated for its A2024-T4 skin "
                                 f"(material = 'a2024' with the law of your choice), got {part.material!r}")
            plane = aircraft(**p)
            return plane.shell, plane
        else:
            path = Path(p.pop("file"))
            path = path if path.is_absolute() else scene.folder / path
            materials = ({k: scene.materials[v] for k, v in part.material.items()}
                         if isinstance(part.material, dict) else material)
            limit = p.pop("cell_limit", None)
            model = mesh_module.read(path, thickness=part.thickness, material=materials, **p)
            if limit is not None and len(model.cells) > limit:
                raise SceneError(f"parts.{part.name}: the mesh has {len(model.cells)} elements, more than "
                                 f"cell_limit = {limit}")
    except TypeError as exc:
        raise SceneError(f"parts.{part.name} ({part.generator}): {exc}") from exc
    if part.generator != "mesh":
        spacing = float(model.bond_lengths.min())
        if model.thickness > spacing:
            raise SceneError(f"parts.{part.name}: thickness {model.thickness!r} m exceeds the node spacing "
                             f"{spacing:.4g} m: a shell's cells must be wider than it is thick (is the "
                             "thickness in mm? the scene's lengths are in m)")
    return model, None


def _build(scene: Scene) -> _Built:
    models = []
    plane = None
    for part in scene.parts:
        try:
            model, aircraft_model = _part_model(scene, part)
        except SceneError:
            raise
        except ValueError as exc:
            raise SceneError(f"parts.{part.name} ({part.generator}): {exc}") from exc
        plane = plane or aircraft_model
        models.append(model)
    if plane is not None and len(models) > 1:
        raise SceneError("an aircraft part must be the scene's only part")
    if len(models) == 1 and not any(scene.parts[0].offset):
        merged = models[0]
        name = scene.parts[0].name
        n = len(merged.positions)
        merged.groups = {**{f"{name}_{g}": ids for g, ids in merged.groups.items() if g != "all"},
                         name: np.arange(n), "all": np.arange(n)}
    else:
        merged = _merge(models, scene.parts)
    offsets = np.cumsum([0] + [len(m.positions) for m in models])
    part_nodes = {p.name: np.arange(offsets[k], offsets[k + 1]) for k, p in enumerate(scene.parts)}
    velocities = np.zeros((len(merged.positions), 3))
    for p in scene.parts:
        velocities[part_nodes[p.name]] = p.velocity
    return _Built(model=merged, part_nodes=part_nodes, velocities=velocities, aircraft=plane)


def _merge(models: list[ShellModel], parts) -> ShellModel:
    materials: list[Material] = []
    positions, normals, areas, bonds, widths, masses = [], [], [], [], [], []
    thickness, mat_index, factors, bond_normals, cells = [], [], [], [], []
    groups = {}
    start = 0
    for model, part in zip(models, parts):
        index = []
        for m in model.material_table:
            if m not in materials:
                materials.append(m)
            index.append(materials.index(m))
        positions.append(model.positions + np.asarray(part.offset))
        normals.append(model.normals)
        areas.append(model.areas)
        bonds.append(model.bonds + start)
        widths.append(model.bond_widths)
        masses.append(model.masses)
        thickness.append(model.section_thickness)
        mat_index.append(np.asarray(index, dtype=np.int64)[model.material_index])
        factors.append(model.stiffness_factors)
        bond_normals.append(model.bond_normals)
        cells.append(None if model.cells is None else model.cells + start)
        n = len(model.positions)
        groups[part.name] = np.arange(start, start + n)
        for g, ids in model.groups.items():
            if g != "all":
                groups[f"{part.name}_{g}"] = ids + start
        start += n
    groups["all"] = np.arange(start)
    return ShellModel(
        positions=np.vstack(positions), normals=np.vstack(normals), areas=np.concatenate(areas),
        bonds=np.vstack(bonds), bond_widths=np.concatenate(widths),
        thickness=max(m.thickness for m in models), material=materials[0], groups=groups,
        diameter=min(m.diameter for m in models),
        description="scene of " + ", ".join(f"{p.name} ({m.description})" for p, m in zip(parts, models)),
        stiffness_factors=np.concatenate(factors), bond_normals=np.vstack(bond_normals),
        bond_thickness=np.concatenate(thickness), materials=tuple(materials),
        bond_material=np.concatenate(mat_index), node_masses=np.concatenate(masses),
        cells=None if any(c is None for c in cells) else np.vstack(cells))


# --- the deck

@dataclass(frozen=True)
class SceneCase:
    """What :func:`write_scene_case` wrote and what the report needs."""

    scene: Scene
    folder: Path
    deck: Path
    data: Path
    model: ShellModel
    timestep: float
    critical_timestep: float
    steps: int
    thermo_every: int
    dump_every: int
    columns: tuple[str, ...]
    initial_kinetic: float          # bodies and wall (J)
    wall_x0: float | None = None
    aircraft: object = None
    groups: dict = field(default_factory=dict)


def _select(scene: Scene, built: _Built, nodes: str | None, box, what: str) -> np.ndarray:
    model = built.model
    if box is not None:
        x = model.positions
        inside = np.all((x >= np.array(box[0::2])) & (x <= np.array(box[1::2])), axis=1)
        ids = np.flatnonzero(inside)
        if not ids.size:
            raise SceneError(f"{what}: box {list(box)} holds no node (the model spans "
                             f"{x.min(axis=0).tolist()} to {x.max(axis=0).tolist()})")
        return ids
    group = nodes.replace(".", "_")
    if group not in model.groups:
        raise SceneError(f"{what}: nodes = {nodes!r} names no group; the model has "
                         f"{sorted(g.replace('_', '.', 1) if g not in built.part_nodes else g for g in model.groups)}")
    return model.groups[group]


def _pct(margin: float) -> str:
    text = f"{100 * margin:g}"
    return text.replace(".", "p").replace("-", "m")


def write_scene_case(scene: Scene, folder: str | Path) -> SceneCase:
    """Write the scene's data file, deck and a copy of the scene into `folder`.

    Raises
    ------
    SceneError
        For a selection that holds no node, or a time step above the estimated critical
        one without ``run.timestep_limit = 'warn'``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    built = _build(scene)
    model = built.model
    groups = dict(model.groups)
    for k, s in enumerate(scene.supports):
        groups[f"support{k + 1}"] = _select(scene, built, s.nodes, s.box, f"supports[{k}]")
    imp = scene.impactor
    if imp is not None and (imp.nodes or imp.box):
        groups["impacted"] = _select(scene, built, imp.nodes, imp.box, "impactor")
    held = [groups[f"support{k + 1}"] for k, s in enumerate(scene.supports) if s.fix == "clamped"]
    clamped = np.unique(np.concatenate(held)) if held else np.zeros(0, dtype=np.int64)
    mobile = np.setdiff1d(np.arange(len(model.positions)), clamped)
    if not mobile.size:
        raise SceneError("supports clamp every node: nothing can move")
    if clamped.size:
        groups["clamped"] = clamped
        groups["mobile"] = mobile
    model.groups = groups

    dt_crit = critical_timestep(model, poisson=scene.poisson)
    dt = scene.timestep or scene.timestep_safety * dt_crit
    if dt > dt_crit and scene.timestep_limit != "warn":
        raise SceneError(f"run.timestep = {dt!r} s exceeds the estimated critical time step {dt_crit!r} s "
                         f"({dt / dt_crit:.3g} of it): the run would be unstable. Lower it, or set "
                         "run.timestep_limit = 'warn' to run it anyway")
    steps = int(math.ceil(scene.duration / dt - 1e-9))
    thermo_every = max(int(round((scene.thermo_interval or scene.duration / 200) / dt)), 1)
    dump_every = max(int(round((scene.snapshot_interval or scene.duration / 10) / dt)), 1)

    data = folder / f"{scene.name}.data"
    info = write_data(model, data)
    masses = model.masses
    ke_bodies = 0.5 * float(np.sum(masses * np.sum(built.velocities**2, axis=1)))
    ke_wall = 0.5 * imp.mass * imp.velocity**2 if imp is not None and imp.velocity else 0.0
    brought = ke_bodies + ke_wall
    # with nothing brought in, the watchdog's scale is the strain energy at a strain of 1e-4
    strain_scale = 0.5 * 1e-8 * float(np.sum(model.material_table[0].E * model.areas * model.thickness))
    reference = brought if brought > 0 else strain_scale
    used = set()
    for p in scene.parts:
        used |= set(p.material.values()) if isinstance(p.material, dict) else {p.material}
    law_of = {}
    for name in used:
        law_of.setdefault(scene.materials[name], scene.laws[name])
        if law_of[scene.materials[name]] != scene.laws[name]:
            raise SceneError(f"materials {name!r} and another have the same E, nu, rho but different "
                             "laws: give them different constants")

    def coeff(t: BondType) -> str:
        return law_of[model.material_table[t.material]].coeff()

    lines = []
    add = lines.append
    radius = imp.radius if imp is not None and imp.radius is not None else 0.5 * float(model.section_thickness.max())
    if scene.self_contact:
        h = float(model.section_thickness.max())
        E = float(model.bond_E.max())
        add("# self-contact: non-bonded particles repel within one wall thickness (bonded pairs excluded)")
        add("special_bonds   lj 0 1 1 coul 1 1 1")
        add("pair_style      dem/shell/contact")
        add(f"pair_coeff      * * {_fmt(E * h)} {_fmt(h)} 0.0")
    else:
        add("# no pair style, so no bins to sort atoms by (LAMMPS would warn that sorting is off)")
        add("atom_modify     sort 0 0.0")
    add("")
    add(f"# time step: {scene.timestep_safety!r} of the estimated critical step {dt_crit!r} s"
        if scene.timestep is None else f"# time step given: {dt / dt_crit:.3g} of the estimated critical step {dt_crit!r} s")
    add(f"timestep        {_fmt(dt)}")
    integrated = "mobile" if clamped.size else "all"
    add(f"fix             integrate {integrated} nve/dem/shell")
    if scene.poisson:
        add("# plane-stress (Poisson) coupling of the links")
        add("fix             poisson all dem/shell/poisson")
    for k, s in enumerate(scene.supports):
        if s.fix == "clamped":
            add(f"# support {k + 1} ({s.nodes or 'box'}): clamped, not integrated")
        else:
            comps = ("x", "y", "z") if s.fix == "pinned" else s.fix
            values = " ".join("0.0" if c in comps else "NULL" for c in "xyz")
            add(f"# support {k + 1} ({s.nodes or 'box'}): no force along {', '.join(comps)} (free rotation)")
            add(f"fix             support{k + 1} support{k + 1} setforce {values}")
    for p in scene.parts:
        if any(p.velocity):
            group = p.name
            add(f"# part {p.name} moves at {list(p.velocity)} m/s")
            add(f"velocity        {group} set {' '.join(_fmt(v) for v in p.velocity)} units box")
    wall_terms = ""
    work = ""
    columns = ["step", "time"]
    thermo = ["step", "time"]
    wall_x0 = None
    if imp is not None:
        normal = np.asarray(imp.normal) / np.linalg.norm(imp.normal)
        wall_x0 = float(np.dot(imp.point, normal))
        options = ""
        if imp.mass is not None:
            options += f" mass {_fmt(imp.mass)}"
        if imp.velocity is not None:
            options += f" velocity {_fmt(imp.velocity)}"
        if imp.stiffness is not None:
            options += f" stiffness {_fmt(imp.stiffness)}"
        options += f" damping {_fmt(imp.damping)} radius {_fmt(radius)}"
        group = "impacted" if (imp.nodes or imp.box) else "all"
        add(f"# impactor: rigid plane through {list(imp.point)}, normal {list(imp.normal)} "
            + (f"({imp.mass!r} kg at {imp.velocity or 0.0!r} m/s)" if imp.mass else "(fixed)"))
        add(f"fix             wall {group} dem/shell/wall {' '.join(_fmt(c) for c in imp.point)} "
            f"{' '.join(_fmt(c) for c in imp.normal)}{options}")
        columns += ["wall_position", "wall_velocity", "wall_force", "contacts", "wall_kinetic",
                    "contact_energy", "contact_loss", "wall_work"]
        thermo += [f"f_wall[{k}]" for k in range(1, 9)]
        wall_terms = "+f_wall[6]+f_wall[7]"
        work = "+f_wall[8]"
    add("compute         ekin all ke")
    add("compute         erot all erotate/sphere")
    add("compute         epot all pe")
    add("compute         bondstate all bond/local b13")
    add("compute         nb all nbond/atom")
    add("fix             nb0 all store/state 0 c_nb")
    add("variable        damage atom (f_nb0>0)*(1.0-c_nb/(f_nb0+(f_nb0==0)))")
    add("compute         nb_now all reduce sum c_nb")
    add("compute         nb_start all reduce sum f_nb0")
    add("variable        broken equal (c_nb_start-c_nb_now)/2")
    add("compute         pairs all property/local batom1 batom2")
    add("# energy watchdog: the total energy may not exceed the energy put in (initial kinetic")
    add(f"# energy of the bodies, {ke_bodies!r} J, plus the wall's work) by more than "
        f"{100 * scene.energy_margin:g} % of the energy brought in ({brought!r} J)"
        + ("" if brought > 0 else " or, with none, of the strain energy at a strain of 1e-4"))
    add(f"variable        e_total equal c_ekin+c_erot+c_epot+f_DEMSHELL_HISTORY_SYNC[2]+f_DEMSHELL_HISTORY_SYNC{wall_terms}")
    add(f"variable        e_input equal {_fmt(ke_bodies)}{work}")
    add(f"variable        e_excess equal v_e_total-v_e_input-{_fmt(scene.energy_margin * reference)}")
    watchdog = f"energy_exceeds_input_by_{_pct(scene.energy_margin)}pct"
    add(f"fix             {watchdog} all halt {thermo_every} v_e_excess > 0.0 error hard message yes")
    columns += ["kinetic", "rotational", "elastic", "plastic_work", "fracture_energy", "broken_bonds",
                "energy_total", "energy_input"]
    thermo += ["c_ekin", "c_erot", "c_epot", "f_DEMSHELL_HISTORY_SYNC[2]", "f_DEMSHELL_HISTORY_SYNC", "v_broken",
               "v_e_total", "v_e_input"]
    add(f"thermo_style    custom {' '.join(thermo)}")
    add("thermo_modify   format float %.10g norm no")
    add(f"thermo          {thermo_every}")
    add(f"dump            shape all custom {dump_every} shape.*.dump id x y z vx vy vz v_damage")
    add("dump_modify     shape sort id format float %.17g")
    add(f"dump            links all local {dump_every} links.*.dump c_pairs[1] c_pairs[2] c_bondstate")
    add("dump_modify     links format float %.17g")
    if scene.stop == "wall_stops":
        add("# the wall stops, then rebounds: the impact is over")
        add("variable        wall_speed equal f_wall[2]")
        add(f"fix             stop all halt {thermo_every} v_wall_speed <= 0.0 error continue")
    add(f"run             {steps}")
    add("write_dump      all custom final.dump id x y z vx vy vz v_damage modify sort id format float %.17g")
    add("write_dump      all local final_links.dump c_pairs[1] c_pairs[2] c_bondstate modify format float %.17g")
    deck = folder / f"{scene.name}.in"
    comment = "\n".join([
        f"# scene {scene.name}: {scene.description}".rstrip(),
        f"# written by demshell from {scene.name}.toml; run from this folder:",
        f"#   lmp -in {scene.name}.in     or     mpirun -np 2 lmp -in {scene.name}.in",
        f"# {len(model.positions)} nodes, {len(model.bonds)} links, {steps} steps of {_fmt(dt)} s "
        f"({scene.duration!r} s)",
        "# a flat model has 'boundary ... m' and 'processors ... 1' across its thickness: with 's' the",
        "# box would shrink to zero thickness and LAMMPS warn 'Proc sub-domain size < neighbor skin'",
    ])
    flat = [float(np.ptp(model.positions[:, k])) == 0.0 for k in range(3)]
    write_deck(model, deck, data_file=data.name, bond_types=info["bond_types"], run_block="\n".join(lines) + "\n",
               style_options=" timestep_limit warn" if scene.timestep_limit == "warn" else "",
               coeff_suffix=coeff, setup_comment=comment)
    if any(flat):
        # a flat model: 'boundary s' would shrink the box to zero thickness (LAMMPS warns "Proc
        # sub-domain size < neighbor skin"); 'm' keeps the data file's padding as a minimum,
        # and the ranks do not split the thickness
        text = deck.read_text()
        text = text.replace("boundary        s s s", "boundary        " + " ".join("m" if f else "s" for f in flat), 1)
        text = text.replace("units           si\n", "units           si\nprocessors      "
                            + " ".join("1" if f else "*" for f in flat) + "\n", 1)
        deck.write_text(text)
    (folder / f"{scene.name}.toml").write_text(scene.source)
    return SceneCase(scene=scene, folder=folder, deck=deck, data=data, model=model, timestep=dt,
                     critical_timestep=dt_crit, steps=steps, thermo_every=thermo_every,
                     dump_every=dump_every, columns=tuple(columns), initial_kinetic=brought,
                     wall_x0=wall_x0, aircraft=built.aircraft, groups=groups)


def run_scene(scene: Scene | str | Path, *, ranks: int = 1, out: str | Path | None = None,
              progress: bool = True) -> dict:
    """Write, run and report a scene: ``OUT/case/`` (deck, data, dumps, log),
    ``OUT/report.json``, ``OUT/report.md``, plots, pictures and ``OUT/vtk/`` (ParaView).

    Returns the report dictionary. Raises :class:`~demshell.runner.LammpsError` when the
    run fails; when the energy watchdog stopped it, the message says so.
    """
    from .impact import clear_run_outputs
    from .report import scene_report
    from .runner import LammpsError, run_lammps_streaming

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    out = Path(out) if out is not None else Path("results") / scene.name
    case = write_scene_case(scene, out / "case")
    clear_run_outputs(case.folder)
    import time

    start = time.perf_counter()
    try:
        log = run_lammps_streaming(case.deck, np=ranks, cwd=case.folder, total_time=scene.duration,
                                   progress=progress, log=case.folder / "log.lammps")
    except LammpsError as exc:
        if "energy_exceeds_input" in exc.error_line:
            raise LammpsError(
                f"energy watchdog: the total energy exceeded the energy put in by more than "
                f"{100 * scene.energy_margin:g} % of the {case.initial_kinetic:.6g} J brought in "
                f"({exc.error_line.strip()}); the run is not to be trusted. Usual causes: a time step "
                f"too large for a contact (time step {case.timestep!r} s, estimated critical "
                f"{case.critical_timestep!r} s for the bonds alone), or a wall stiffness too high; "
                f"see {case.folder / 'log.lammps'}",
                returncode=exc.returncode, stdout=exc.stdout, stderr=exc.stderr,
                error_line=exc.error_line) from None
        raise
    wall_time = time.perf_counter() - start
    return scene_report(case, log, wall_time=wall_time, ranks=ranks, out=out)


def copy_scene(path: str | Path, folder: str | Path) -> Path:
    """Copy a scene file into `folder` (for examples)."""
    return Path(shutil.copy(path, folder))
