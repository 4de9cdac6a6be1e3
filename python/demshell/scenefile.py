"""Scene files: a TOML description of a crash case, turned into a runnable deck and run.

A scene file names the parts (a mesh file or a generator: ``plate``, ``cylinder``,
``square_tube``, ``aircraft``), their materials and laws, the Poisson coupling, supports,
an impactor, self-contact, how long to run and what to write. :func:`load_scene` reads
and checks it (every unknown key or bad value is an error naming it and what was
expected), :func:`write_scene_case` writes ``NAME.data``, a complete commented deck
``NAME.in`` (time step, integrator, Poisson fix, the laws' ``bond_coeff`` lines, supports,
impactor, thermo, dumps and an energy watchdog) and a copy of the scene, and
:func:`run_scene` runs it and writes the report (``demshell run scene.toml``). The format
is described in README.md ("Your own structure") and the examples in ``examples/``.

Energy watchdog: the decks stop (``fix halt ... error hard``) when the total energy --
kinetic, rotational, bond potential, plastic work, fracture energy, contact spring and
contact loss -- exceeds the work put in (the initial kinetic energy of the bodies plus
the wall's work on them) by more than ``energy_margin`` (default 5 %) of the energy
brought in (initial kinetic energy of bodies and wall): the signature of a time step
that is too large or of a contact too stiff for it.
"""

from __future__ import annotations

import math
import numbers
import shutil
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .generate import (ALUMINIUM_A2024_T4, ALUMINIUM_A6063_T6, BondType, Material, ShellModel, _fmt,
                       cylinder, plate, square_tube, write_data, write_deck)
from .section import critical_timestep

if sys.version_info >= (3, 11):
    import tomllib
else:                                   # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["BUILTIN_MATERIALS", "Impactor", "Law", "Part", "Scene", "SceneCase", "SceneError",
           "Support", "load_scene", "parse_scene", "run_scene", "scene_model", "write_scene_case"]

#: the materials a scene may name without defining them
BUILTIN_MATERIALS = {"a6063": ALUMINIUM_A6063_T6, "a2024": ALUMINIUM_A2024_T4}
#: default fraction of the estimated critical time step
TIMESTEP_SAFETY = 0.5
#: default energy watchdog margin, as a fraction of the energy brought in
ENERGY_MARGIN = 0.05
GENERATORS = ("plate", "cylinder", "square_tube", "aircraft", "mesh")


class SceneError(ValueError):
    """A scene file with a bad key or value (the message names it and what was expected)."""


# --- the scene's parts, as dataclasses

@dataclass(frozen=True)
class Law:
    """Material law of a scene material (``bond_coeff`` keywords).

    kind : ``"elastic"``, ``"perfect"`` (elastic-perfectly-plastic, yield_stress or
    yield_strain) or ``"ludwik"`` (yield_stress + hardening_K eps_p^hardening_n through
    ``layers`` points); fracture: strain or None; damping: ratio of critical.
    """

    kind: str = "elastic"
    yield_stress: float | None = None
    yield_strain: float | None = None
    hardening_K: float | None = None
    hardening_n: float | None = None
    layers: int | None = None
    fracture: float | None = None
    damping: float = 0.0

    def coeff(self) -> str:
        """Keywords appended to a ``bond_coeff`` line."""
        text = ""
        if self.damping:
            text += f" damping {_fmt(self.damping)}"
        fracture = "no" if self.fracture is None else _fmt(self.fracture)
        if self.kind == "perfect":
            kind, value = ("stress", self.yield_stress) if self.yield_stress is not None else ("strain", self.yield_strain)
            text += f" plastic perfect {kind} {_fmt(value)} fracture {fracture}"
        elif self.kind == "ludwik":
            text += (f" plastic ludwik {_fmt(self.yield_stress)} {_fmt(self.hardening_K)} "
                     f"{_fmt(self.hardening_n)} layers {self.layers or 9} fracture {fracture}")
        elif self.fracture is not None:
            text += f" fracture {fracture}"
        return text


@dataclass(frozen=True)
class Part:
    """One part: a generator with its parameters, or a mesh file."""

    name: str
    generator: str
    parameters: dict
    material: str | dict            # material name, or per element set (meshes)
    thickness: float | dict | None  # per element set for meshes; generators take theirs
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Support:
    """Nodes held: a group (``part.group``) or a box, ``clamped`` (not integrated: no
    motion, no rotation), ``pinned`` (no translation) or fixed directions (x, y, z)."""

    nodes: str | None
    box: tuple[float, ...] | None
    fix: str | tuple[str, ...]


@dataclass(frozen=True)
class Impactor:
    """A rigid planar wall (``fix dem/shell/wall``): moving with a mass and speed, or fixed."""

    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    mass: float | None = None
    velocity: float | None = None
    stiffness: float | None = None
    damping: float = 0.2
    radius: float | None = None
    nodes: str | None = None        # the group that touches it (default all)
    box: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Scene:
    """A parsed scene file (see :func:`load_scene`)."""

    name: str
    description: str
    folder: Path                    # the scene file's folder: mesh paths are relative to it
    materials: dict[str, Material]
    laws: dict[str, Law]
    parts: tuple[Part, ...]
    poisson: bool = True
    supports: tuple[Support, ...] = ()
    impactor: Impactor | None = None
    self_contact: bool = False
    duration: float = 1e-3
    stop: str = "duration"
    timestep: float | None = None
    timestep_safety: float = TIMESTEP_SAFETY
    timestep_limit: str = "error"
    energy_margin: float = ENERGY_MARGIN
    thermo_interval: float | None = None
    snapshot_interval: float | None = None
    vtk: bool = True
    pictures: bool = True
    source: str = ""                # the TOML text


# --- parsing and checking

def load_scene(path: str | Path) -> Scene:
    """Read and check a scene file.

    Parameters
    ----------
    path : str or pathlib.Path
        TOML file.

    Returns
    -------
    Scene

    Raises
    ------
    SceneError
        For a TOML syntax error, an unknown key, a missing key or a bad value; the message
        names the key (as ``table.key``) and what was expected.
    FileNotFoundError
        If `path` does not exist.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"scene file {path} not found")
    return parse_scene(path.read_text(), folder=path.resolve().parent, default_name=path.stem)


def parse_scene(text: str, *, folder: str | Path = ".", default_name: str = "scene") -> Scene:
    """Parse scene-file text (as :func:`load_scene`); `folder` resolves mesh paths."""
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"scene file is not valid TOML: {exc}") from exc
    top = _Table(raw, "")
    name = top.string("name", default_name)
    if not name or not all(c.isalnum() or c in "_-" for c in name):
        raise SceneError(f"name = {name!r} must be letters, digits, '_' or '-' (it names the files)")
    description = top.string("description", "")
    materials, laws = _materials(top.table("materials", {}))
    parts_raw = top.array_of_tables("parts")
    if not parts_raw:
        raise SceneError("the scene needs at least one [[parts]] table")
    parts = tuple(_part(t, k, materials) for k, t in enumerate(parts_raw))
    names = [p.name for p in parts]
    if len(set(names)) != len(names):
        raise SceneError(f"parts.name must be unique, got {names}")
    poisson = top.boolean("poisson", True)
    supports = tuple(_support(t, k) for k, t in enumerate(top.array_of_tables("supports")))
    impactor = _impactor(top.table("impactor")) if "impactor" in raw else None
    contact = top.table("contact", {})
    self_contact = contact.boolean("self", False)
    contact.done()
    run = top.table("run", {})
    duration = run.positive("duration", 1e-3)
    stop = run.choice("stop", ("duration", "wall_stops"), "duration")
    if stop == "wall_stops" and (impactor is None or impactor.mass is None):
        raise SceneError("run.stop = 'wall_stops' needs an [impactor] with a mass (a moving wall)")
    timestep = run.positive("timestep", None)
    safety = run.positive("timestep_safety", TIMESTEP_SAFETY)
    if safety > 1.0:
        raise SceneError(f"run.timestep_safety = {safety!r} must be <= 1 (a fraction of the estimated "
                         "critical step); to run above the estimate give run.timestep and "
                         "run.timestep_limit = 'warn'")
    limit = run.choice("timestep_limit", ("error", "warn"), "error")
    margin = run.positive("energy_margin", ENERGY_MARGIN)
    thermo_interval = run.positive("thermo_interval", None)
    snapshot_interval = run.positive("snapshot_interval", None)
    run.done()
    output = top.table("output", {})
    vtk = output.boolean("vtk", True)
    pictures = output.boolean("pictures", True)
    output.done()
    top.done()
    return Scene(name=name, description=description, folder=Path(folder), materials=materials, laws=laws,
                 parts=parts, poisson=poisson, supports=supports, impactor=impactor,
                 self_contact=self_contact, duration=duration, stop=stop, timestep=timestep,
                 timestep_safety=safety, timestep_limit=limit, energy_margin=margin,
                 thermo_interval=thermo_interval, snapshot_interval=snapshot_interval, vtk=vtk,
                 pictures=pictures, source=text)


class _Table:
    """A TOML table whose keys are taken one by one; ``done`` refuses what is left."""

    def __init__(self, raw, where: str):
        if not isinstance(raw, Mapping):
            raise SceneError(f"{where or 'the scene'} must be a table, got {raw!r}")
        self.raw = dict(raw)
        self.where = where
        self.taken: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.where}.{name}" if self.where else name

    def get(self, name, default=...):
        self.taken.add(name)
        if name not in self.raw:
            if default is ...:
                raise SceneError(f"{self.key(name)} is missing")
            return default
        return self.raw[name]

    def string(self, name, default=...):
        value = self.get(name, default)
        if value is not None and not isinstance(value, str):
            raise SceneError(f"{self.key(name)} = {value!r} must be a string")
        return value

    def boolean(self, name, default=...):
        value = self.get(name, default)
        if not isinstance(value, bool):
            raise SceneError(f"{self.key(name)} = {value!r} must be true or false")
        return value

    def number(self, name, default=...):
        value = self.get(name, default)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
            raise SceneError(f"{self.key(name)} = {value!r} must be a finite number")
        return float(value)

    def positive(self, name, default=...):
        value = self.number(name, default)
        if value is not None and not value > 0:
            raise SceneError(f"{self.key(name)} = {value!r} must be > 0")
        return value

    def integer(self, name, default=..., minimum=1):
        value = self.get(name, default)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise SceneError(f"{self.key(name)} = {value!r} must be an integer >= {minimum}")
        return value

    def vector(self, name, default=..., length=3):
        value = self.get(name, default)
        if value is None:
            return None
        if (not isinstance(value, (list, tuple)) or len(value) != length
                or not all(isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)
                           for v in value)):
            raise SceneError(f"{self.key(name)} = {value!r} must be a list of {length} finite numbers")
        return tuple(float(v) for v in value)

    def choice(self, name, choices, default=...):
        value = self.get(name, default)
        if value not in choices:
            raise SceneError(f"{self.key(name)} = {value!r} must be one of {list(choices)}")
        return value

    def table(self, name, default=...):
        value = self.get(name, default)
        return _Table(value, self.key(name))

    def array_of_tables(self, name):
        value = self.get(name, [])
        if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
            raise SceneError(f"{self.key(name)} must be an array of tables ([[{self.key(name)}]])")
        return [_Table(v, f"{self.key(name)}[{k}]") for k, v in enumerate(value)]

    def rest(self) -> dict:
        return {k: v for k, v in self.raw.items() if k not in self.taken}

    def done(self) -> None:
        left = sorted(set(self.raw) - self.taken)
        if left:
            raise SceneError(f"unknown key(s) {[self.key(k) for k in left]}; expected "
                             f"{sorted(self.taken)}")


def _materials(table: _Table):
    materials = dict(BUILTIN_MATERIALS)
    laws = {name: Law() for name in BUILTIN_MATERIALS}
    for name in list(table.raw):
        t = table.table(name)
        base = t.string("base", None)
        if base is not None and base not in BUILTIN_MATERIALS:
            raise SceneError(f"{t.key('base')} = {base!r} must be one of {sorted(BUILTIN_MATERIALS)}")
        b = BUILTIN_MATERIALS.get(base)
        try:
            materials[name] = Material(E=t.positive("E", b.E if b else ...),
                                       nu=t.number("nu", b.nu if b else ...),
                                       rho=t.positive("rho", b.rho if b else ...))
        except SceneError:
            raise
        except ValueError as exc:
            raise SceneError(f"materials.{name}: {exc}") from exc
        kind = t.choice("law", ("elastic", "perfect", "ludwik"), "elastic")
        fracture = t.get("fracture", False)
        if fracture is False:
            fracture = None
        elif isinstance(fracture, bool) or not isinstance(fracture, numbers.Real) or not fracture > 0:
            raise SceneError(f"{t.key('fracture')} = {fracture!r} must be a fracture strain > 0 or false")
        law = Law(kind=kind, fracture=None if fracture is None else float(fracture),
                  damping=t.number("damping", 0.0))
        if law.damping < 0:
            raise SceneError(f"{t.key('damping')} = {law.damping!r} must be >= 0")
        E = materials[name].E
        if kind == "perfect":
            stress, strain = t.positive("yield_stress", None), t.positive("yield_strain", None)
            if (stress is None) == (strain is None):
                raise SceneError(f"materials.{name}: law 'perfect' needs exactly one of yield_stress "
                                 "and yield_strain")
            law = Law(kind=kind, yield_stress=stress, yield_strain=strain, fracture=law.fracture,
                      damping=law.damping)
            yield_strain = strain if strain is not None else stress / E
        elif kind == "ludwik":
            law = Law(kind=kind, yield_stress=t.positive("yield_stress"), hardening_K=t.number("hardening_K"),
                      hardening_n=t.positive("hardening_n"), layers=t.integer("layers", 9, minimum=3),
                      fracture=law.fracture, damping=law.damping)
            if law.hardening_K < 0 or law.hardening_n > 1 or law.layers > 64:
                raise SceneError(f"materials.{name}: hardening_K must be >= 0, hardening_n in (0, 1] and "
                                 f"layers in 3..64, got {law.hardening_K!r}, {law.hardening_n!r}, {law.layers!r}")
            yield_strain = law.yield_stress / E
        else:
            yield_strain = 0.0
        if law.fracture is not None and law.fracture <= yield_strain:
            raise SceneError(f"materials.{name}: fracture = {law.fracture!r} must exceed the yield strain "
                             f"{yield_strain!r}")
        t.done()
        laws[name] = law
    table.done()
    return materials, laws


_GENERATOR_KEYS = {
    "plate": {"nx": "int", "ny": "int", "dx": "pos", "dy": "pos", "thickness": "pos"},
    "cylinder": {"n_around": "int", "n_along": "int", "length": "pos", "outer_diameter": "pos",
                 "thickness": "pos"},
    "square_tube": {"width": "pos", "thickness": "pos", "length": "pos", "cell": "pos"},
    "aircraft": {"spacing": "pos", "lower_fuselage_density": "pos"},
    "mesh": {"file": "str", "unit_scale": "pos", "feature_angle": "pos", "check_units": "bool",
             "cell_limit": "int"},
}


def _part(t: _Table, k: int, materials) -> Part:
    name = t.string("name", f"part{k + 1}")
    if not name or not all(c.isalnum() or c == "_" for c in name):
        raise SceneError(f"{t.key('name')} = {name!r} must be letters, digits or underscores "
                         "(it prefixes LAMMPS group names)")
    generator = t.choice("generator", GENERATORS)
    parameters = {}
    for key, kind in _GENERATOR_KEYS[generator].items():
        if key == "thickness" and generator != "mesh":
            continue
        if kind == "int":
            value = t.integer(key, None)
        elif kind == "pos":
            value = t.positive(key, None)
        elif kind == "bool":
            value = t.boolean(key, True)
        else:
            value = t.string(key, None)
        if value is not None:
            parameters[key] = value
    if generator == "mesh" and "file" not in parameters:
        raise SceneError(f"{t.key('file')} is missing: a mesh part names its mesh file")
    material = t.get("material", "a2024" if generator == "aircraft" else ...)
    thickness = t.get("thickness", None if generator == "aircraft" else ...)
    for value, what in ((material, "material"), (thickness, "thickness")):
        if isinstance(value, Mapping) and generator != "mesh":
            raise SceneError(f"{t.key(what)}: a table of element sets is for mesh parts only")
    for mname in (material.values() if isinstance(material, Mapping) else [material]):
        if not isinstance(mname, str) or mname not in materials:
            raise SceneError(f"{t.key('material')} = {mname!r} is not a material: define it in "
                             f"[materials.NAME] or use one of {sorted(BUILTIN_MATERIALS)}")
    if thickness is not None:
        values = thickness.values() if isinstance(thickness, Mapping) else [thickness]
        for v in values:
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not (math.isfinite(v) and v > 0):
                raise SceneError(f"{t.key('thickness')} = {v!r} must be a finite number > 0 (m)")
        thickness = dict(thickness) if isinstance(thickness, Mapping) else float(thickness)
    if generator == "aircraft" and thickness is not None:
        raise SceneError(f"{t.key('thickness')}: the aircraft has its own skin thickness (2 mm)")
    part = Part(name=name, generator=generator, parameters=parameters,
                material=dict(material) if isinstance(material, Mapping) else material,
                thickness=thickness, offset=t.vector("offset", (0.0, 0.0, 0.0)),
                velocity=t.vector("velocity", (0.0, 0.0, 0.0)))
    t.done()
    return part


def _selection(t: _Table):
    nodes = t.string("nodes", None)
    box = t.vector("box", None, length=6)
    if box is not None and not all(box[2 * k] <= box[2 * k + 1] for k in range(3)):
        raise SceneError(f"{t.key('box')} = {list(box)} must be [xlo, xhi, ylo, yhi, zlo, zhi] with lo <= hi")
    return nodes, box


def _support(t: _Table, k: int) -> Support:
    nodes, box = _selection(t)
    if (nodes is None) == (box is None):
        raise SceneError(f"{t.where}: give exactly one of nodes = 'part.group' and box = [...]")
    fix = t.get("fix", "clamped")
    if isinstance(fix, str):
        if fix not in ("clamped", "pinned"):
            raise SceneError(f"{t.key('fix')} = {fix!r} must be 'clamped', 'pinned' or a list of "
                             "directions such as ['x', 'z']")
    elif (isinstance(fix, list) and fix and all(d in ("x", "y", "z") for d in fix)
          and len(set(fix)) == len(fix)):
        fix = tuple(fix)
    else:
        raise SceneError(f"{t.key('fix')} = {fix!r} must be 'clamped', 'pinned' or a list of distinct "
                         "directions from 'x', 'y', 'z'")
    t.done()
    return Support(nodes=nodes, box=box, fix=fix)


def _impactor(t: _Table) -> Impactor:
    point = t.vector("point")
    normal = t.vector("normal")
    if not any(normal):
        raise SceneError(f"{t.key('normal')} = {list(normal)} must be a non-zero vector")
    mass = t.positive("mass", None)
    velocity = t.positive("velocity", None)
    if velocity is not None and mass is None:
        raise SceneError(f"{t.key('velocity')} needs {t.key('mass')}: a fixed wall does not move")
    nodes, box = _selection(t)
    if nodes is not None and box is not None:
        raise SceneError(f"{t.where}: give at most one of nodes and box (the nodes that touch the wall)")
    damping = t.number("damping", 0.2)
    if damping < 0:
        raise SceneError(f"{t.key('damping')} = {damping!r} must be >= 0")
    imp = Impactor(point=point, normal=normal, mass=mass, velocity=velocity,
                   stiffness=t.positive("stiffness", None), damping=damping,
                   radius=t.number("radius", None), nodes=nodes, box=box)
    if imp.radius is not None and imp.radius < 0:
        raise SceneError(f"{t.key('radius')} = {imp.radius!r} must be >= 0")
    t.done()
    return imp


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
        add("pair_style      bpm/spring")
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
    add("compute         bondstate all bond/local b11 b13")
    add("compute         plastic all reduce sum c_bondstate[1] inputs local")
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
    add(f"variable        e_total equal c_ekin+c_erot+c_epot+c_plastic+f_DEMSHELL_HISTORY_SYNC{wall_terms}")
    add(f"variable        e_input equal {_fmt(ke_bodies)}{work}")
    add(f"variable        e_excess equal v_e_total-v_e_input-{_fmt(scene.energy_margin * reference)}")
    watchdog = f"energy_exceeds_input_by_{_pct(scene.energy_margin)}pct"
    add(f"fix             {watchdog} all halt {thermo_every} v_e_excess > 0.0 error hard message yes")
    columns += ["kinetic", "rotational", "elastic", "plastic_work", "fracture_energy", "broken_bonds",
                "energy_total", "energy_input"]
    thermo += ["c_ekin", "c_erot", "c_epot", "c_plastic", "f_DEMSHELL_HISTORY_SYNC", "v_broken",
               "v_e_total", "v_e_input"]
    add(f"thermo_style    custom {' '.join(thermo)}")
    add("thermo_modify   format float %.10g norm no")
    add(f"thermo          {thermo_every}")
    add(f"dump            shape all custom {dump_every} shape.*.dump id x y z vx vy vz v_damage")
    add("dump_modify     shape sort id format float %.17g")
    add(f"dump            links all local {dump_every} links.*.dump c_pairs[1] c_pairs[2] c_bondstate[2]")
    add("dump_modify     links format float %.17g")
    if scene.stop == "wall_stops":
        add("# the wall stops, then rebounds: the impact is over")
        add("variable        wall_speed equal f_wall[2]")
        add(f"fix             stop all halt {thermo_every} v_wall_speed <= 0.0 error continue")
    add(f"run             {steps}")
    add("write_dump      all custom final.dump id x y z vx vy vz v_damage modify sort id format float %.17g")
    add("write_dump      all local final_links.dump c_pairs[1] c_pairs[2] c_bondstate[2] modify format float %.17g")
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
    from .report import scene_report
    from .runner import LammpsError, run_lammps_streaming

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    out = Path(out) if out is not None else Path("results") / scene.name
    case = write_scene_case(scene, out / "case")
    for old in list(case.folder.glob("shape.*.dump")) + list(case.folder.glob("links.*.dump")):
        old.unlink()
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
