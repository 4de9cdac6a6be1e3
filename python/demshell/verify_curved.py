"""Curved-shell verification: the Scordelis-Lo roof, the pinched hemisphere, a ring under
diametral loads and a tube under internal pressure, against their classical values.

Each case is a linear static problem solved by damped dynamics as in
:mod:`demshell.verify`: mass-proportional damping at a rate omega, which is critical for
the mode of that frequency, so that every faster mode decays as exp(-omega t). Omega is an
estimate of the slowest mode the load excites, taken on the low side, so that no mode is
overdamped into a slow creep. The deck runs chunks of a quarter period 2 pi / omega and
stops when the measured figure changed by less than ``tol`` (relative) over two chunks in
a row; the last relative change is reported. Loads are scaled down (``load_scale``) so
that the co-rotational model stays in its linear range, and the measured displacement is
divided by the same factor; :func:`linearity` checks that halving the load halves it.

``spring_scale`` multiplies spring constants of every bond type through ``bond_coeff``
overrides appended to the deck (a diagnostic, never a model setting): ``membrane`` (k_n and
k_s), ``bending`` (k_b and k_t), ``inplane`` (k_i alone) and ``shear_twist`` (k_s and
k_t, through nu: only for nu = 0 cases without the Poisson fix). Any combination of the
stiffnesses E db h/d, 2 G db h/d, E db h^3/12d, G db h^3/6d, E h db^3/12d reachable with
the four coefficients E, nu, h and db has ln k_t - ln k_s = ln k_b - ln k_n, and these
four knobs span it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .curved import hemisphere, ring, roof
from .generate import cylinder
from .lammps_input import write_data, write_deck
from .model import Material, ShellModel
from .runner import run_lammps
from .section import critical_timestep
from .verify import TIMESTEP_SAFETY, Comparison, poisson_fix

__all__ = [
    "SCORDELIS_LO",
    "HEMISPHERE",
    "ConvergenceRow",
    "convergence",
    "linearity",
    "pinched_hemisphere",
    "report",
    "ring_diametral",
    "scordelis_lo",
    "spring_overrides",
    "tube_pressure",
]

#: Scordelis-Lo roof (MacNeal and Harder 1985), in consistent units
SCORDELIS_LO = {"radius": 25.0, "length": 50.0, "half_angle_deg": 40.0, "thickness": 0.25,
                "E": 4.32e8, "nu": 0.0, "weight": 90.0, "reference": 0.3024}
#: pinched hemisphere with an 18 degree hole (MacNeal and Harder 1985)
HEMISPHERE = {"radius": 10.0, "hole_deg": 18.0, "thickness": 0.04, "E": 6.825e7, "nu": 0.3,
              "load": 2.0, "reference": 0.094}
#: density of the benchmark materials: the problems are static, any value serves
_RHO = 1.0

_KNOBS = ("membrane", "bending", "inplane", "shear_twist")


def spring_overrides(model: ShellModel, bond_types, scale: dict[str, float]) -> tuple[str, float]:
    """``bond_coeff`` lines that multiply spring constants of every bond type.

    Parameters
    ----------
    model : ShellModel
        The model the data file was written from.
    bond_types : iterable of BondType
        As returned by ``write_data``.
    scale : dict of str to float
        Factors by knob: ``membrane`` (k_n, k_s), ``bending`` (k_b, k_t), ``inplane``
        (k_i), ``shear_twist`` (k_s, k_t; changes nu).

    Returns
    -------
    (str, float)
        The commands, and the largest factor on any spring (to shorten the time step).

    Raises
    ------
    ValueError
        For an unknown knob, a factor that is not positive, or a ``shear_twist`` factor
        that puts nu outside (-1, 0.5).
    """
    unknown = set(scale) - set(_KNOBS)
    if unknown:
        raise ValueError(f"spring_scale knobs must be among {_KNOBS}, got {sorted(unknown)}")
    for name, x in scale.items():
        if not (math.isfinite(x) and x > 0.0):
            raise ValueError(f"spring_scale[{name!r}] must be finite and > 0, got {x!r}")
    mem, ben = scale.get("membrane", 1.0), scale.get("bending", 1.0)
    inp, gs = scale.get("inplane", 1.0), scale.get("shear_twist", 1.0)
    m = model.material
    nu = (1.0 + m.nu) / gs - 1.0
    if not -1.0 < nu < 0.5:
        raise ValueError(f"shear_twist = {gs!r} needs nu = {nu!r}, outside (-1, 0.5)")
    # E' = E mem^2 ben^-1/2 inp^-1/2 (G'/E' fixed by nu'), h' = h mem^-1/2 ben^1/2,
    # db' = db mem^-1/2 inp^1/2: k_n, k_s x mem; k_b, k_t x ben; k_i x inp; k_s, k_t x gs
    e_factor = mem**2 / math.sqrt(ben * inp)
    h = model.thickness * math.sqrt(ben / mem)
    lines = []
    for t in bond_types:
        width = t.width * math.sqrt(inp / mem)
        line = (f"bond_coeff      {t.type} {m.E * t.stiffness_factor * e_factor!r} {nu!r} "
                f"{h!r} {width!r}")
        if t.normal is not None:
            line += " normal " + " ".join(repr(c) for c in t.normal)
        lines.append(line)
    return "\n".join(lines) + "\n", max(mem, ben, inp, gs, 1.0)


def _solve_block(*, dt: float, omega: float, node_mass: float, diameter: float, group: str,
                 figure: str, tol: float, max_periods: float, final=()) -> str:
    """Damped integration in chunks of a quarter period of omega until `figure` (an
    equal-style expression) changes by less than `tol` twice in a row; prints
    ``STATIC <chunk> <figure> <change>`` after each chunk and ``STATIC_DONE`` at the end."""
    gamma = 2.0 * omega * node_mass
    chunk = max(int(math.ceil(0.25 * 2.0 * math.pi / omega / dt)), 1)
    chunks = max(int(math.ceil(4.0 * max_periods)), 2)
    return "\n".join([
        f"timestep        {dt!r}",
        f"fix             integrate {group} nve/bpm/sphere",
        f"fix             damp {group} viscous {gamma!r}",
        f"fix             damp_rot {group} viscous/sphere {gamma * 0.1 * diameter**2!r}",
        f"variable        fig equal {figure}",
        "thermo_style    custom step v_fig ke",
        "thermo_modify   format float %.17g",
        f"thermo          {chunk}",
        f"run             {chunk}",
        "variable        last equal $(v_fig:%.17g)",
        "variable        ok equal 0",
        f"variable        chunk loop {chunks}",
        "label           solve",
        f"run             {chunk}",
        "variable        change equal abs(v_fig-${last})/abs(v_fig)",
        'print           "STATIC ${chunk} $(v_fig:%.17g) $(v_change:%.6e)"',
        f'if              "${{change}} < {tol!r}" then "variable ok equal $(v_ok+1)" '
        'else "variable ok equal 0"',
        'if              "${ok} >= 2" then "jump SELF solved"',
        "variable        last equal $(v_fig:%.17g)",
        "next            chunk",
        "jump            SELF solve",
        'print           "STATIC_UNCONVERGED"',
        "jump            SELF finish",
        "label           solved",
        'print           "STATIC_DONE"',
        "label           finish",
        *[f'print           "FINAL {v} $(v_{v}:%.17g)"' for v in final],
    ]) + "\n"


def _static_records(stdout: str) -> tuple[np.ndarray, np.ndarray, bool]:
    rows = [line.split()[1:] for line in stdout.splitlines() if line.startswith("STATIC ")]
    if not rows:
        raise RuntimeError("the static solve printed no STATIC rows")
    data = np.array(rows, dtype=float)
    return data[:, 1], data[:, 2], any(line.startswith("STATIC_DONE") for line in stdout.splitlines())


def _run_static(model: ShellModel, workdir: Path, *, name: str, loads: str, omega: float,
                figure: str, group: str = "all", constraints: str = "", poisson: bool,
                tol: float, max_periods: float, spring_scale: dict | None, ranks: int,
                final=(), weights: str | None = None,
                transverse: str | None = None) -> tuple[float, dict]:
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    info = write_data(model, workdir / f"{name}.data")
    stiffer = 1.0
    header = ""
    if spring_scale:
        header, stiffer = spring_overrides(model, info["bond_types"], spring_scale)
    dt = TIMESTEP_SAFETY * critical_timestep(model) / math.sqrt(stiffer)
    # constraints after the loads: setforce must see (and zero) the applied forces
    run = ((poisson_fix(weights, transverse) if poisson else "") + loads + constraints
           + _solve_block(dt=dt, omega=omega, node_mass=float(model.masses.max()),
                          diameter=model.diameter, group=group, figure=figure, tol=tol,
                          max_periods=max_periods, final=final))
    deck = workdir / f"{name}.in"
    write_deck(model, deck, data_file=f"{name}.data", bond_types=info["bond_types"],
               header=header, run_block=run)
    result = run_lammps(deck, np=ranks, cwd=workdir, log=workdir / f"{name}.log")
    values, changes, done = _static_records(result.stdout)
    finals = _final_values(result.stdout, final)
    chunk_steps = max(int(math.ceil(0.25 * 2.0 * math.pi / omega / dt)), 1)
    return float(values[-1]), {
        "last_change": float(changes[-1]), "converged": done, "chunks": int(values.size + 1),
        "steps": int((values.size + 1) * chunk_steps), "timestep": dt, "omega": omega,
        "nodes": int(model.positions.shape[0]), "bonds": int(model.bonds.shape[0]), **finals}


def _material(E: float, nu: float) -> Material:
    return Material(E=E, nu=nu, rho=_RHO)


def scordelis_lo(*, workdir: Path, n: int = 16, n_along: int | None = None,
                 poisson: bool = False, load_scale: float = 1e-3, tol: float = 1e-7,
                 max_periods: float = 60.0, spring_scale: dict | None = None,
                 ranks: int = 1, edge_strips: bool = False,
                 cell_coupling: str = "lumped", drilling: float = 1.0) -> Comparison:
    """Scordelis-Lo roof: vertical deflection at the middle of a free edge under self-weight.

    The whole roof, `n` cells around the 80 degree arc and `n_along` (default `n`) along
    the 50 long axis. Rigid diaphragms at y = +-L/2: u_x = u_z = 0 there, u_y and the
    rotations free; the straight edges free; u_y = 0 at the crown node of the middle
    section (exact by symmetry; the lattice has no other axial support). Self-weight
    90 per unit area as the nodal force -90 A_i along z. Reference 0.3024. ``nu = 0``, so
    the Poisson fix (``poisson``) changes nothing but the cost; it is off by default.
    ``edge_strips``: the free edges' strips at their centroids (ShellModel.edge_strips);
    ``cell_coupling``: the cells' strains lumped or linear across them
    (ShellModel.cell_coupling); ``drilling``: with consistent cells the share of the
    strips' own in-plane bending kept (ShellModel.drilling).
    """
    c = SCORDELIS_LO
    n_along = n if n_along is None else n_along
    if n % 2 or n_along % 2:
        raise ValueError(f"n = {n} and n_along = {n_along} must be even (nodes at the "
                         "free edges' middles and at the crown)")
    model = roof(n_around=n, n_along=n_along, radius=c["radius"], length=c["length"],
                 half_angle_deg=c["half_angle_deg"], thickness=c["thickness"],
                 material=_material(c["E"], c["nu"]))
    model = replace(model, edge_strips=edge_strips, cell_coupling=cell_coupling, drilling=drilling)
    q = c["weight"] * load_scale
    a, b = model.groups["edge_mid"] + 1
    z0 = float(model.positions[a - 1, 2])
    figure = f"-0.5*(z[{a}]+z[{b}]-{2.0 * z0!r})/{load_scale!r}"
    constraints = "\n".join([
        "fix             diaphragm diaphragms setforce 0.0 NULL 0.0",
        "fix             axial crown_mid setforce NULL 0.0 NULL",
    ]) + "\n"
    loads = ("variable        weight atom " + f"-{q!r}*mass/{_RHO * c['thickness']!r}\n"
             "fix             weight all addforce 0.0 0.0 v_weight\n")
    # Rayleigh-type estimate sqrt(load per mass / deflection), halved: the low side
    omega = 0.5 * math.sqrt(c["weight"] / (_RHO * c["thickness"]) / c["reference"])
    w, details = _run_static(model, workdir, name=f"scordelis_lo_{n}x{n_along}", loads=loads,
                             omega=omega, figure=figure, constraints=constraints,
                             poisson=poisson, tol=tol, max_periods=max_periods,
                             spring_scale=spring_scale, ranks=ranks)
    details.update(load_scale=load_scale, cells=f"{n}x{n_along}")
    return Comparison(name=f"Scordelis-Lo roof, free-edge midpoint deflection ({n}x{n_along} cells)",
                      measured=w, theory=c["reference"], unit="", details=details)


def pinched_hemisphere(*, workdir: Path, n: int = 16, poisson: bool = True,
                       load_scale: float = 1e-3, tol: float = 1e-7, max_periods: float = 60.0,
                       spring_scale: dict | None = None, ranks: int = 1,
                       weights: str | None = None, transverse: str | None = None,
                       edge_strips: bool = False, cell_coupling: str = "lumped",
                       drilling: float = 1.0) -> Comparison:
    """Pinched hemisphere with an 18 degree hole: radial displacement under a load.

    The full hemisphere (no symmetry conditions), `n` cells along the 72 degree meridian
    from the equator to the hole and 4 `n` around, so each quarter has n x n cells as the
    classical quarter model. Loads of 2: outward at (+-R, 0, 0), inward at (0, +-R, 0);
    all edges free (the loads balance; rigid motions are not excited). Measured: the mean of
    the outward displacement of the x-axis pair and the inward one of the y-axis pair,
    each half the change of the distance between the pair (free of rigid translation);
    both are in ``details``. Reference 0.094 (nu = 0.3, with the Poisson fix by default;
    ``weights``, ``transverse``: its keywords, default the fix's, tangent and symmetric). ``edge_strips``: the
    edges' strips at their centroids (ShellModel.edge_strips); ``cell_coupling``,
    ``drilling``: ShellModel.cell_coupling, ShellModel.drilling.
    """
    c = HEMISPHERE
    model = hemisphere(n_meridian=n, radius=c["radius"], hole_deg=c["hole_deg"],
                       thickness=c["thickness"], material=_material(c["E"], c["nu"]))
    model = replace(model, edge_strips=edge_strips, cell_coupling=cell_coupling, drilling=drilling)
    p = c["load"] * load_scale
    a, b = model.groups["load_out"] + 1
    d, e = model.groups["load_in"] + 1
    r2 = repr(2.0 * c["radius"])
    s = repr(load_scale)
    u_out = f"0.5*(x[{a}]-x[{b}]-{r2})/{s}"
    u_in = f"-0.5*(y[{d}]-y[{e}]-{r2})/{s}"
    loads = "\n".join([
        f"group           out_a id {a}", f"group           out_b id {b}",
        f"group           in_d id {d}", f"group           in_e id {e}",
        f"fix             fa out_a addforce {p!r} 0.0 0.0",
        f"fix             fb out_b addforce {-p!r} 0.0 0.0",
        f"fix             fd in_d addforce 0.0 {-p!r} 0.0",
        f"fix             fe in_e addforce 0.0 {p!r} 0.0",
        f"variable        uout equal {u_out}",
        f"variable        uin equal {u_in}",
    ]) + "\n"
    # Rayleigh-type estimate: k = P / w_ref on a quarter of the shell's mass, halved
    mass = float(model.masses.sum())
    omega = 0.5 * math.sqrt(4.0 * c["load"] / c["reference"] / (0.25 * mass))
    w, details = _run_static(model, workdir, name=f"hemisphere_{n}", loads=loads, omega=omega,
                             figure="0.5*(v_uout+v_uin)", poisson=poisson, tol=tol,
                             max_periods=max_periods, spring_scale=spring_scale, ranks=ranks,
                             final=("uout", "uin"), weights=weights, transverse=transverse)
    details.update(load_scale=load_scale, cells=f"{n}x{4 * n}")
    coupled = "with" if poisson else "without"
    return Comparison(name=f"pinched hemisphere, radial displacement under a load ({n} cells "
                           f"along the meridian, {coupled} Poisson fix)",
                      measured=w, theory=c["reference"], unit="", details=details)


def _final_values(log: str, names) -> dict:
    """Values of equal-style variables printed at the end of the deck (``FINAL name value``)."""
    out = {}
    for line in log.splitlines():
        if line.startswith("FINAL "):
            _, name, value = line.split()
            if name in names:
                out[name] = float(value)
    return out


def ring_diametral(*, workdir: Path, n: int = 32, radius: float = 10.0, width: float = 1.0,
                   thickness: float = 0.1, E: float = 1.0e7, load_scale: float = 1.0,
                   tol: float = 1e-7, max_periods: float = 60.0,
                   spring_scale: dict | None = None, ranks: int = 1) -> Comparison:
    """Thin ring under two diametral point loads P (pinching, inward).

    Theory (curved, inextensible, shear-rigid beam): the loaded diameter shortens by
    (pi/4 - 2/pi) P R^3 / (E I), the other lengthens by (2/pi - 1/2) P R^3 / (E I),
    I = b h^3 / 12. P gives a shortening of 1e-4 R times `load_scale`. ``nu = 0``.
    """
    material = _material(E, 0.0)
    model = ring(n=n, radius=radius, width=width, thickness=thickness, material=material)
    EI = E * width * thickness**3 / 12.0
    coef = math.pi / 4.0 - 2.0 / math.pi
    P = 1e-4 * radius * load_scale * EI / (coef * radius**3)
    a, b = model.groups["load_plus"] + 1, model.groups["load_minus"] + 1
    c_, d = model.groups["side"] + 1
    unit = radius**3 / EI
    loads = "\n".join([
        f"fix             fa load_plus addforce {-P!r} 0.0 0.0",
        f"fix             fb load_minus addforce {P!r} 0.0 0.0",
        f"variable        other equal (y[{c_}]-y[{d}]-{2.0 * radius!r})/{P * unit!r}",
    ]) + "\n"
    figure = f"-(x[{a[0]}]-x[{b[0]}]-{2.0 * radius!r})/{P!r}"
    mu = _RHO * width * thickness
    omega = 0.5 * math.sqrt(7.2 * EI / (mu * radius**4))
    flex, details = _run_static(model, workdir, name=f"ring_{n}", loads=loads, omega=omega,
                                figure=figure, poisson=False, tol=tol, max_periods=max_periods,
                                spring_scale=spring_scale, ranks=ranks, final=("other",))
    details.update(load=P, cells=f"{n}", other_theory=2.0 / math.pi - 0.5,
                   other_measured=details.pop("other", float("nan")))
    return Comparison(name=f"ring, diametral loads, change of the loaded diameter ({n} nodes)",
                      measured=flex / unit, theory=coef, unit="P R^3/EI", details=details)


def tube_pressure(*, workdir: Path, n: int = 32, n_along: int | None = None,
                  radius: float = 10.0, thickness: float = 0.1, E: float = 1.0e7,
                  nu: float = 0.3, poisson: bool = True, tol: float = 1e-8,
                  max_periods: float = 60.0, spring_scale: dict | None = None,
                  ranks: int = 1, weights: str | None = None, transverse: str | None = None,
                  edge_strips: bool = False, cell_coupling: str = "lumped") -> Comparison:
    """Open-ended tube under internal pressure: radial displacement of the middle ring.

    A `cylinder` with `n` nodes around and `n_along` rings (default: nearly square
    cells over a length 2 R), pressure p as the radial nodal force p A_i, free ends. Theory
    (membrane, open ends, either with or without the Poisson coupling): w = p R^2 / (E h).
    p gives w = 1e-5 R. ``weights``, ``transverse``: the Poisson fix's keywords (default
    the fix's, tangent and symmetric). ``edge_strips``: the end rings' strips at their centroids
    (ShellModel.edge_strips); ``cell_coupling``: ShellModel.cell_coupling.
    """
    n_around = n
    if n_along is None:
        n_along = max(int(round(2.0 * radius / (2.0 * math.pi * radius / n_around))), 2) + 1
    material = _material(E, nu)
    model = cylinder(n_around=n_around, n_along=n_along, length=2.0 * radius,
                     outer_diameter=2.0 * radius + thickness, thickness=thickness,
                     material=material)
    model.edge_strips = edge_strips
    model.cell_coupling = cell_coupling
    w_theory = 1e-5 * radius
    p = w_theory * E * thickness / radius**2
    index = np.arange(n_around * n_along).reshape(n_along, n_around)
    model.groups["middle"] = index[n_along // 2].copy()
    ends = np.concatenate([index[0], index[-1]])
    model.groups["ends"] = ends
    model.groups["inner"] = index[1:-1].ravel().copy()
    full = float(model.areas[index[1, 0]])
    loads = "\n".join([
        "variable        rxy atom sqrt(x*x+y*y)",
        f"variable        px atom {p * full!r}*x/v_rxy",
        f"variable        py atom {p * full!r}*y/v_rxy",
        f"variable        hx atom {0.5 * p * full!r}*x/v_rxy",
        f"variable        hy atom {0.5 * p * full!r}*y/v_rxy",
        "fix             pin inner addforce v_px v_py 0.0",
        "fix             pend ends addforce v_hx v_hy 0.0",
        "compute         rmid middle reduce ave v_rxy",
    ]) + "\n"
    figure = f"(c_rmid-{radius!r})"
    omega = 0.5 * math.sqrt(E / _RHO) / radius
    w, details = _run_static(model, workdir, name=f"tube_{n_around}{'_poisson' if poisson else ''}",
                             loads=loads, omega=omega, figure=figure, poisson=poisson, tol=tol,
                             max_periods=max_periods, spring_scale=spring_scale, ranks=ranks,
                             weights=weights, transverse=transverse)
    details.update(pressure=p, cells=f"{n_around}x{n_along - 1}")
    coupled = "with" if poisson else "without"
    return Comparison(name=f"tube under internal pressure, radial displacement ({n_around} "
                           f"around, {coupled} Poisson fix)",
                      measured=w, theory=w_theory, unit="", details=details)


@dataclass(frozen=True)
class ConvergenceRow:
    """One mesh of a convergence study."""

    mesh: str
    measured: float
    reference: float
    last_change: float
    extra: dict = field(default_factory=dict)

    @property
    def error(self) -> float:
        return (self.measured - self.reference) / self.reference


def convergence(case, meshes, *, workdir: Path, **options) -> list[ConvergenceRow]:
    """Run `case` (one of this module's functions, taking ``n``) on each mesh of `meshes`."""
    rows = []
    for n in meshes:
        c = case(workdir=Path(workdir) / f"n{n}", n=n, **options)
        rows.append(ConvergenceRow(mesh=c.details.get("cells", str(n)), measured=c.measured,
                                   reference=c.theory, last_change=c.details["last_change"],
                                   extra=c.details))
    return rows


def linearity(case, *, workdir: Path, **options) -> tuple[Comparison, Comparison, float]:
    """Run `case` at its load and at half of it; returns both and the relative difference
    of the load-normalised figures (0 for a linear response)."""
    scale = options.pop("load_scale", 1e-3)
    full = case(workdir=Path(workdir) / "full", load_scale=scale, **options)
    half = case(workdir=Path(workdir) / "half", load_scale=0.5 * scale, **options)
    return full, half, (half.measured - full.measured) / full.measured


#: meshes of the report: (quick, full)
REPORT_MESHES = {
    "scordelis_lo": ((4, 8, 16), (4, 8, 16, 32)),
    "pinched_hemisphere": ((4, 8), (4, 8, 16)),
    "ring_diametral": ((8, 16, 32), (8, 16, 32, 64, 128)),
    "tube_pressure": ((8, 16, 32), (8, 16, 32, 64)),
}


def _study(name: str, case, meshes, workdir: Path, **options) -> dict:
    rows = convergence(case, meshes, workdir=workdir / name, **options)
    return {"case": name, "options": options,
            "rows": [{"mesh": r.mesh, "nodes": r.extra.get("nodes"), "measured": r.measured,
                      "reference": r.reference, "error": r.error,
                      "last_change": r.last_change, "converged": r.extra.get("converged"),
                      **{k: r.extra[k] for k in ("uout", "uin", "other_measured", "other_theory")
                         if k in r.extra}} for r in rows]}


def report(out: Path, *, quick: bool = False, ranks: int = 1, progress: bool = True) -> dict:
    """Run the curved-shell convergence studies and write ``verify.json`` and ``verify.md``.

    Parameters
    ----------
    out : pathlib.Path
        Output folder (the runs go to ``out/runs``).
    quick : bool, optional
        Coarser meshes only (see `REPORT_MESHES`).
    ranks : int, optional
        MPI ranks of each run.
    progress : bool, optional
        Print each study as it finishes.

    Returns
    -------
    dict
        The content of ``verify.json``.
    """
    out = Path(out)
    runs = out / "runs"
    pick = 0 if quick else 1
    studies = []
    plan = [
        ("scordelis_lo", scordelis_lo, {}),
        ("scordelis_lo", scordelis_lo, {"cell_coupling": "consistent"}),
        ("pinched_hemisphere", pinched_hemisphere, {"poisson": True}),
        ("pinched_hemisphere", pinched_hemisphere, {"poisson": False}),
        ("ring_diametral", ring_diametral, {}),
        ("tube_pressure", tube_pressure, {"poisson": True}),
        ("tube_pressure", tube_pressure, {"poisson": False}),
    ]
    for name, case, options in plan:
        tag = name + ("" if "poisson" not in options else
                      ("_poisson" if options["poisson"] else "_no_poisson"))
        tag += "_consistent" if options.get("cell_coupling") == "consistent" else ""
        study = _study(tag, case, REPORT_MESHES[name][pick], runs, ranks=ranks, **options)
        studies.append(study)
        if progress:
            print(_study_table(study), flush=True)
    full, half, diff = linearity(scordelis_lo, workdir=runs / "linearity", n=8, ranks=ranks)
    result = {"quick": quick, "studies": studies,
              "linearity": {"case": "scordelis_lo 8x8", "load_scale": full.details["load_scale"],
                            "measured_full": full.measured, "measured_half": half.measured,
                            "relative_difference": diff}}
    out.mkdir(parents=True, exist_ok=True)
    import json
    (out / "verify.json").write_text(json.dumps(result, indent=2) + "\n")
    lines = ["# Curved-shell verification", "",
             "Linear static solutions by damped dynamics (`demshell.verify_curved`); the "
             "measured figure is divided by the load scale. Error = (measured - reference) / "
             "reference; last change = relative change of the figure over the last quarter "
             "period of the damped run.", ""]
    for study in studies:
        lines += [_study_table(study), ""]
    lin = result["linearity"]
    lines += [f"Linearity ({lin['case']}): load x{lin['load_scale']:g} gives "
              f"{lin['measured_full']:.6g}, half of it {lin['measured_half']:.6g} (load-"
              f"normalised), relative difference {lin['relative_difference']:.2e}.", ""]
    (out / "verify.md").write_text("\n".join(lines))
    return result


_TITLES = {
    "scordelis_lo": "Scordelis-Lo roof, vertical deflection at the middle of a free edge "
                    "(whole roof, cells around x along; reference 0.3024)",
    "scordelis_lo_consistent": "Scordelis-Lo roof with consistent cells (bond_coeff ... cells "
                               "consistent: each cell's strain linear across it)",
    "pinched_hemisphere_poisson": "Pinched hemisphere, radial displacement under a load, "
                                  "with fix dem/shell/poisson (full model; cells along the "
                                  "meridian x around; reference 0.094)",
    "pinched_hemisphere_no_poisson": "Pinched hemisphere, without the Poisson fix",
    "ring_diametral": "Ring under diametral loads, change of the loaded diameter / "
                      "(P R^3/EI) (nodes; reference pi/4 - 2/pi)",
    "tube_pressure_poisson": "Open tube under internal pressure, w / (p R^2/Eh) x 1e-5 R "
                             "(nodes around x cells along), with fix dem/shell/poisson",
    "tube_pressure_no_poisson": "Open tube under internal pressure, without the Poisson fix",
}


def _study_table(study: dict) -> str:
    lines = [f"**{_TITLES.get(study['case'], study['case'])}**", "",
             "| mesh | nodes | measured | reference | error | last change |",
             "|---|---|---|---|---|---|"]
    for r in study["rows"]:
        lines.append(f"| {r['mesh']} | {r['nodes']} | {r['measured']:.6g} | {r['reference']:.6g} | "
                     f"{100 * r['error']:+.2f} % | {r['last_change']:.1e} |")
    return "\n".join(lines)
