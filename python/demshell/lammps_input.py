"""A :class:`~demshell.model.ShellModel` as LAMMPS input: the data file (``atom_style
bpm/sphere``, one bond type per distinct section, a ``Normals`` section) and the deck that
reads it and defines its bonds and groups.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .model import ShellModel, _fmt

__all__ = ["BondType", "write_data", "write_deck"]

# Group lines are split with ``&`` continuations after this many IDs/ranges to
# keep large decks readable.
_GROUP_ITEMS_PER_LINE = 20


class BondType(NamedTuple):
    """One bond type of a written model: the section and stiffness its bonds share."""

    type: int
    width: float                                  # section width (m)
    stiffness_factor: float = 1.0                 # factor on Young's modulus
    normal: tuple[float, float, float] | None = None  # own section normal, or from the nodes
    thickness: float | None = None                # shell thickness (m); None: the model's
    material: int = 0                             # index into the model's materials
    offset: float = 0.0                           # strip centroid along e2 (m)


def _bond_type_table(model: ShellModel, tolerance: float) -> tuple[np.ndarray, list[BondType]]:
    """Assign one bond type per distinct (width, stiffness factor, own normal, thickness,
    material, strip offset).

    Bonds are grouped by exact stiffness factor, normal, thickness and material first
    (a model of one thickness and material gets the types it had before these existed);
    within a group,
    widths within `tolerance` (relative) of the smallest width of a type join that
    type. Comparing against the type's first width, not the previous one, stops
    slowly drifting widths from chaining into one type. Types are numbered by
    group, then by increasing width.
    """
    widths = model.bond_widths
    keys = np.column_stack([model.stiffness_factors, model.bond_normals, model.section_thickness,
                            model.material_index.astype(float), model.section_offsets])
    groups, group_of = np.unique(keys, axis=0, return_inverse=True)
    types = np.empty(widths.size, dtype=np.int64)
    table: list[BondType] = []
    for g, key in enumerate(groups):
        normal = tuple(float(c) for c in key[1:4]) if np.any(key[1:4]) else None
        members = np.flatnonzero(group_of.ravel() == g)
        first = len(table)
        for k in members[np.argsort(widths[members], kind="stable")]:
            w = float(widths[k])
            if len(table) == first or w - table[-1].width > tolerance * w:
                table.append(BondType(len(table) + 1, w, float(key[0]), normal, float(key[4]), int(key[5]),
                                      float(key[6])))
            types[k] = table[-1].type
    return types, table


def write_data(model: ShellModel, path: str | Path, *, bond_type_tolerance: float = 1e-9) -> dict:
    """Write `model` as a LAMMPS data file for ``atom_style bpm/sphere``.

    Besides the Atoms and Bonds sections the file has a ``Normals`` section
    for ``fix ID all property/atom d2_normal 3 ghost yes`` read with
    ``read_data FILE fix ID NULL Normals``.

    Parameters
    ----------
    model : ShellModel
        Model to write.
    path : str or pathlib.Path
        Output file.
    bond_type_tolerance : float, optional
        Relative tolerance under which bond widths share a bond type.

    Returns
    -------
    dict
        ``bond_types``: list of :class:`BondType`, ``natoms`` and ``nbonds``.

    Raises
    ------
    ValueError
        If `bond_type_tolerance` is negative or not finite.
    """
    if not (math.isfinite(bond_type_tolerance) and bond_type_tolerance >= 0.0):
        raise ValueError(f"bond_type_tolerance must be finite and >= 0, got {bond_type_tolerance!r}")
    types, table = _bond_type_table(model, bond_type_tolerance)
    natoms, nbonds = model.positions.shape[0], model.bonds.shape[0]
    sections = [
        _data_header(model, natoms, nbonds, len(table)),
        _atoms_section(model),
        _bonds_section(model, types),
        _normals_section(model),
    ]
    Path(path).write_text("\n".join(sections))
    return {"bond_types": table, "natoms": natoms, "nbonds": nbonds}


#: end of a data file's first line: how to read its Normals section (without it LAMMPS
#: says only "Unknown identifier in data file: Normals")
_DATA_FILE_NOTE = ("; read with 'fix normals all property/atom d2_normal 3 ghost yes' then "
                   "'read_data FILE fix normals NULL Normals'")


def _data_header(model: ShellModel, natoms: int, nbonds: int, nbond_types: int) -> str:
    # Padding leaves room for the shell to deflect and gives a non-zero z
    # extent to a flat plate.
    pad = 2.0 * model.diameter + model.thickness
    lo = model.positions.min(axis=0) - pad
    hi = model.positions.max(axis=0) + pad
    lines = [
        f"LAMMPS data file: demshell {model.description}".rstrip() + _DATA_FILE_NOTE,
        "",
        f"{natoms} atoms",
        f"{nbonds} bonds",
        "1 atom types",
        f"{nbond_types} bond types",
        "",
    ]
    lines += [f"{_fmt(lo[k])} {_fmt(hi[k])} {a}lo {a}hi" for k, a in enumerate("xyz")]
    return "\n".join(lines) + "\n"


def _atoms_section(model: ShellModel) -> str:
    # LAMMPS sets the mass to density*(pi/6)*d^3, so the density column is
    # chosen to give each particle the mass of its shell tile.
    d = model.diameter
    densities = model.masses / (math.pi / 6.0 * d**3)
    lines = ["Atoms # bpm/sphere", ""]
    lines += [
        f"{k + 1} 1 1 {_fmt(d)} {_fmt(rho)} {_fmt(x)} {_fmt(y)} {_fmt(z)}"
        for k, (rho, (x, y, z)) in enumerate(zip(densities, model.positions))
    ]
    return "\n".join(lines) + "\n"


def _bonds_section(model: ShellModel, types: np.ndarray) -> str:
    lines = ["Bonds", ""]
    lines += [f"{k + 1} {t} {a + 1} {b + 1}" for k, (t, (a, b)) in enumerate(zip(types, model.bonds))]
    return "\n".join(lines) + "\n"


def _normals_section(model: ShellModel) -> str:
    lines = ["Normals", ""]
    lines += [f"{k + 1} {_fmt(a)} {_fmt(b)} {_fmt(c)}" for k, (a, b, c) in enumerate(model.normals)]
    return "\n".join(lines) + "\n"


def write_deck(
    model: ShellModel,
    path: str | Path,
    *,
    data_file: str | Path,
    bond_types: Iterable[BondType],
    run_block: str = "",
    header: str = "",
    style_options: str = "",
    coeff_suffix: Callable[[BondType], str] | None = None,
    setup_comment: str = "",
) -> None:
    """Write a LAMMPS input deck that reads `model` and defines its bonds.

    The deck ends after the group definitions, `header` and `run_block`, so
    a run section can be appended.

    Parameters
    ----------
    model : ShellModel
        Model the data file was written from.
    path : str or pathlib.Path
        Output file.
    data_file : str or pathlib.Path
        Data file path as LAMMPS should open it (relative to its working
        directory).
    bond_types : iterable of BondType
        As returned in ``write_data(...)["bond_types"]``.
    run_block : str, optional
        Commands appended at the end of the deck.
    header : str, optional
        Commands inserted after the group definitions, before `run_block`.
    style_options : str, optional
        Keywords appended to ``bond_style dem/shell`` (e.g. ``" timestep_limit warn"``).
    coeff_suffix : callable, optional
        Called with each :class:`BondType`; its text is appended to that type's
        ``bond_coeff`` line (a plastic law, fracture, damping).
    setup_comment : str, optional
        Comment lines (each starting with ``#``) written after the deck's first line.

    Raises
    ------
    ValueError
        If a group name is not a valid LAMMPS group ID or a group is empty.
    """
    parts = [
        _setup_block(model, data_file, setup_comment),
        _bond_block(model, bond_types, style_options, coeff_suffix),
        _group_block(model),
    ]
    parts += [_ensure_newline(text) for text in (header, run_block) if text]
    Path(path).write_text("\n".join(parts))


def _ensure_newline(text: str) -> str:
    return text if text.endswith("\n") else text + "\n"


def _setup_block(model: ShellModel, data_file: str | Path, comment: str = "") -> str:
    # Ghost atoms must reach the far end of every bond, with margin for
    # stretching; LAMMPS has no pair cutoff here to size the ghost shell.
    cutoff = 3.0 * float(model.bond_lengths.max(initial=model.diameter))
    data = str(data_file)
    if any(c.isspace() for c in data):
        data = f'"{data}"'
    return "\n".join([
        f"# demshell deck: {model.description}".rstrip(),
        *([comment.rstrip("\n")] if comment else []),
        "units           si",
        "dimension       3",
        "boundary        s s s",
        "atom_style      bpm/sphere",
        "newton          on off",
        f"comm_modify     vel yes cutoff {_fmt(cutoff)}",
        f"neighbor        {_fmt(0.5 * model.diameter)} bin",
        "neigh_modify    every 1 delay 0 check yes",
        "fix             normals all property/atom d2_normal 3 ghost yes",
        f"read_data       {data} fix normals NULL Normals",
    ]) + "\n"


def _bond_block(model: ShellModel, bond_types: Iterable[BondType], style_options: str = "",
                coeff_suffix: Callable[[BondType], str] | None = None) -> str:
    lines = [f"bond_style      dem/shell{style_options}".rstrip()]
    for bond_type in bond_types:
        t = BondType(*bond_type)
        m = model.material_table[t.material]
        thickness = model.thickness if t.thickness is None else t.thickness
        line = (f"bond_coeff      {t.type} {_fmt(m.E * t.stiffness_factor)} {_fmt(m.nu)} "
                f"{_fmt(thickness)} {_fmt(t.width)}")
        if t.normal is not None:
            line += " normal " + " ".join(_fmt(c) for c in t.normal)
        if t.offset != 0.0:
            line += f" offset {_fmt(t.offset)}"
        if model.cell_coupling == "consistent":
            line += " cells consistent"
            if model.drilling != 1.0:
                line += f" drilling {_fmt(model.drilling)}"
        if coeff_suffix is not None:
            line += coeff_suffix(t)
        lines.append(line)
    return "\n".join(lines) + "\n"


def _group_block(model: ShellModel) -> str:
    lines = []
    for name, ids in model.groups.items():
        if name == "all":
            continue  # LAMMPS predefines group all
        if not name or not all(c.isalnum() or c == "_" for c in name):
            raise ValueError(f"group name {name!r} must be non-empty letters, digits or underscores")
        if ids.size == 0:
            raise ValueError(f"group {name!r} is empty; LAMMPS cannot define an empty id group")
        tokens = _id_ranges(ids + 1)
        chunks = [" ".join(tokens[k:k + _GROUP_ITEMS_PER_LINE])
                  for k in range(0, len(tokens), _GROUP_ITEMS_PER_LINE)]
        lines.append(f"group           {name} id " + " &\n    ".join(chunks))
    return "\n".join(lines) + "\n" if lines else ""


def _id_ranges(ids: np.ndarray) -> list[str]:
    """Compress atom IDs into LAMMPS ``A:B`` / ``A:B:C`` range tokens.

    Runs of three or more equally spaced IDs become one token (strided runs
    cover the plate's columns); other IDs stay single.
    """
    ids = np.unique(ids)
    tokens = []
    k = 0
    while k < ids.size:
        end = k  # index of the last ID of the run starting at k
        if k + 1 < ids.size:
            step = ids[k + 1] - ids[k]
            end = k + 1
            while end + 1 < ids.size and ids[end + 1] - ids[end] == step:
                end += 1
        if end - k >= 2:
            tokens.append(f"{ids[k]}:{ids[end]}" if step == 1 else f"{ids[k]}:{ids[end]}:{step}")
            k = end + 1
        else:
            tokens.append(str(ids[k]))
            k += 1
    return tokens
