"""Scene files: the TOML description of a crash case, read and checked.

A scene file names the parts (a mesh file or a generator: ``plate``, ``cylinder``,
``square_tube``, ``aircraft``), their materials and laws, the Poisson coupling, supports,
an impactor, self-contact, how long to run and what to write. :func:`load_scene` reads
and checks it (every unknown key or bad value is an error naming it and what was
expected) into a :class:`Scene`; :mod:`demshell.scene_case` turns a scene into a
runnable case and runs it (``demshell run scene.toml``). The format is described in
README.md ("Your own structure") and the examples in ``examples/``.
"""

from __future__ import annotations

import math
import numbers
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from .model import ALUMINIUM_A2024_T4, ALUMINIUM_A6063_T6, Material, _fmt

if sys.version_info >= (3, 11):
    import tomllib
else:                                   # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["BUILTIN_MATERIALS", "Impactor", "Law", "Part", "Scene", "SceneError", "Support",
           "load_scene", "parse_scene"]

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
    ``layers`` points; ``twist`` "elastic", the paper's spring, or "plastic", shear
    points); fracture: strain or None; damping: ratio of critical.
    """

    kind: str = "elastic"
    yield_stress: float | None = None
    yield_strain: float | None = None
    hardening_K: float | None = None
    hardening_n: float | None = None
    layers: int | None = None
    twist: str = "elastic"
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
                     f"{_fmt(self.hardening_n)} layers {self.layers or 9}"
                     f"{' twist plastic' if self.twist == 'plastic' else ''} fracture {fracture}")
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
                      twist=t.choice("twist", ("elastic", "plastic"), "elastic"),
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
                 "thickness": "pos", "grading": "vec4"},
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
        elif kind == "vec4":
            value = t.vector(key, None, length=4)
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
