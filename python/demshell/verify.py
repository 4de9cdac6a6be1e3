"""Verification cases: ``dem/shell`` lattices against closed-form plate and beam theory.

Each case generates a model, writes its data file and deck into ``workdir``, runs LAMMPS
(``ranks`` MPI ranks) and returns a :class:`Comparison` of the measured figure with theory. The
tests assert on these, and ``examples/cantilever_plate`` prints them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import theory
from .generate import plate
from .lammps_input import write_data, write_deck
from .model import ALUMINIUM_A6063_T6, Material, ShellModel
from .runner import parse_thermo, run_lammps
from .section import critical_timestep

__all__ = [
    "Comparison",
    "axial_wave_speed",
    "cantilever_frequency",
    "cantilever_static",
    "plate_in_plane",
    "plate_pressure",
    "plate_twist",
    "plate_wave_speed",
    "write_case",
]

#: fraction of the estimated critical step used by the verification runs
TIMESTEP_SAFETY = 0.5


@dataclass(frozen=True)
class Comparison:
    """A measured figure beside its closed-form value."""

    name: str
    measured: float
    theory: float
    unit: str
    details: dict = field(default_factory=dict)

    @property
    def rel_error(self) -> float:
        """(measured - theory) / theory."""
        return (self.measured - self.theory) / self.theory

    def __str__(self) -> str:
        return (f"{self.name}: measured {self.measured:.6g} {self.unit}, theory "
                f"{self.theory:.6g} {self.unit}, error {100.0 * self.rel_error:+.3f} %")


def write_case(model: ShellModel, workdir: Path, *, name: str, run_block: str = "",
               header: str = "", absolute_data: bool = False) -> Path:
    """Write ``name.data`` and ``name.in`` (model, `header`, run block) into `workdir`.

    The deck reads the data file by its name, to be run from `workdir`, or with
    `absolute_data` by its absolute path, to be run from anywhere. Returns the deck.
    """
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    data = workdir / f"{name}.data"
    info = write_data(model, data)
    deck = workdir / f"{name}.in"
    write_deck(model, deck, data_file=data.resolve() if absolute_data else data.name,
               bond_types=info["bond_types"], header=header, run_block=run_block)
    return deck


#: optional replacement of a case's dem/shell bonds: LAMMPS commands made from the model
BondOverride = Callable[[ShellModel], str]


def _strip_or_plate(*, nx, ny, length, width, thickness, material) -> ShellModel:
    dx = length / (nx - 1)
    dy = width if ny == 1 else width / (ny - 1)
    return plate(nx=nx, ny=ny, dx=dx, dy=dy, thickness=thickness, material=material)


def _edge_load_groups(model: ShellModel, nx: int, ny: int) -> tuple[dict, float]:
    """Loaded-edge nodes split by tributary width (edge rows carry half); returns the
    groups and the sum of the weights."""
    loaded = model.groups["loaded"]
    if ny == 1:
        return {"load_full": loaded}, 1.0
    half = loaded[[0, -1]]
    full = loaded[1:-1]
    groups = {"load_half": half}
    if full.size:
        groups["load_full"] = full
    return groups, float(ny - 1)


def _cantilever_model(*, nx, ny, length, width, thickness, material):
    model = _strip_or_plate(nx=nx, ny=ny, length=length, width=width, thickness=thickness,
                            material=material)
    groups, weight_sum = _edge_load_groups(model, nx, ny)
    model.groups.update(groups)
    inertia = theory.second_moment(width, thickness)
    omega1 = theory.cantilever_frequency(mode=1, length=length, E=material.E, I=inertia,
                                         rho=material.rho, area=width * thickness)
    return model, weight_sum, inertia, omega1


POISSON_FIX = "fix             poisson all dem/shell/poisson\n"


def poisson_fix(weights: str | None = None, transverse: str | None = None) -> str:
    """The fix dem/shell/poisson line, with ``weights tangent|chord`` and ``transverse
    mean|symmetric`` when given (default: the fix's own, tangent and symmetric)."""
    line = POISSON_FIX[:-1]
    if weights is not None:
        line += f" weights {weights}"
    if transverse is not None:
        line += f" transverse {transverse}"
    return line + "\n"


def _common_setup(dt: float, groups_integrated: str = "mobile", *, poisson: bool = False) -> str:
    return (POISSON_FIX if poisson else "") + "\n".join([
        "group           mobile subtract all clamped" if groups_integrated == "mobile" else "",
        f"timestep        {dt!r}",
        f"fix             integrate {groups_integrated} nve/bpm/sphere",
        "compute         ekin all ke",
        "compute         erot all erotate/sphere",
        "compute         epot all pe",
        "variable        etotal equal c_ekin+c_erot+c_epot",
        "thermo_modify   format float %.17g",
    ]) + "\n"


def cantilever_static(*, workdir: Path, nx: int = 21, ny: int = 1, length: float = 20e-3,
                      width: float = 1e-3, thickness: float = 0.5e-3,
                      material: Material = ALUMINIUM_A6063_T6, poisson: bool = False,
                      ranks: int = 1, bonds: BondOverride | None = None) -> Comparison:
    """Tip deflection of a cantilever under an end load, solved by damped dynamics.

    The load gives a deflection of 1e-4 L (linear range). Damping is mass-proportional
    (``fix viscous``, critical for the first mode, so every mode decays as exp(-omega1 t))
    plus the same rate on the spins, run for four first-mode periods. Theory: narrow beam
    P L^3/(3 E I); the wide-plate value (1 - nu^2) times that is in ``details``. `bonds`,
    if given, returns commands that replace the dem/shell bonds (another bond style on the
    same lattice, masses and time step; see :func:`demshell.cost.peer_bond_block`).
    """
    model, weight_sum, inertia, omega1 = _cantilever_model(
        nx=nx, ny=ny, length=length, width=width, thickness=thickness, material=material)
    load = 1e-4 * length * 3.0 * material.E * inertia / length**3
    dt, steps, every = _static_schedule(model, omega=omega1, periods=4.0)
    p_node = load / weight_sum
    run = _common_setup(dt, poisson=poisson) + "\n".join([
        f"fix             load_h load_half addforce 0 0 {0.5 * p_node!r}" if ny > 1 else "",
        f"fix             load_f load_full addforce 0 0 {p_node!r}" if "load_full" in model.groups else "",
        _damped_static_block(omega=omega1, node_mass=float(model.masses[model.groups["loaded"]].max()),
                             diameter=model.diameter, group="mobile"),
        "variable        tip equal xcm(loaded,z)",
        "thermo_style    custom step v_tip ke",
        f"thermo          {every}",
        f"run             {steps}",
    ]) + "\n"
    deck = write_case(model, workdir, name="cantilever_static", run_block=run,
                      header=bonds(model) if bonds else "")
    result = run_lammps(deck, np=ranks, cwd=workdir, log=workdir / "cantilever_static.log")
    thermo = parse_thermo(result.stdout)[-1]
    tip = thermo["v_tip"]
    narrow = theory.cantilever_tip_deflection(load=load, length=length, E=material.E, I=inertia)
    wide = theory.cantilever_tip_deflection(load=load, length=length, E=material.E, I=inertia,
                                            nu=material.nu, wide=True)
    coupled = " with Poisson coupling" if poisson else ""
    return Comparison(
        name=f"cantilever tip deflection ({nx}x{ny} nodes, L/b = {length / width:.3g}){coupled}",
        measured=float(tip[-1]), theory=narrow, unit="m",
        details={"wide_theory": wide, "load": load, "timestep": dt, "steps": steps,
                 "last_change": _last_change(tip)})


def _static_schedule(model: ShellModel, *, omega: float, periods: float) -> tuple[float, int, int]:
    """Time step, steps and thermo interval of a damped static solve: `periods` periods
    of the slowest mode omega, 40 thermo rows (the last two measure convergence)."""
    dt = TIMESTEP_SAFETY * critical_timestep(model)
    every = max(int(math.ceil(periods * 2.0 * math.pi / omega / dt)) // 40, 1)
    return dt, every * 40, every


def _last_change(values: np.ndarray) -> float:
    return float(abs(values[-1] - values[-2]) / abs(values[-1]))


def _crossing_period(t: np.ndarray, z: np.ndarray) -> float:
    """Period from a least-squares line through the upward mean crossings."""
    z = z - z.mean()
    up = np.nonzero((z[:-1] < 0.0) & (z[1:] >= 0.0))[0]
    if up.size < 3:
        raise RuntimeError(f"only {up.size} upward crossings: the record is too short")
    tc = t[up] - z[up] * (t[up + 1] - t[up]) / (z[up + 1] - z[up])
    slope, _ = np.polyfit(np.arange(tc.size), tc, 1)
    return float(slope)


def _vibration_record(workdir: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    data = np.loadtxt(workdir / f"{name}.dat", comments="#")
    return data[:, 1], data[:, 2]  # columns: step, time, value


def cantilever_frequency(*, workdir: Path, nx: int = 21, length: float = 20e-3,
                         width: float = 1e-3, thickness: float = 0.5e-3,
                         material: Material = ALUMINIUM_A6063_T6, periods: float = 8.0,
                         ranks: int = 1, bonds: BondOverride | None = None) -> Comparison:
    """First bending frequency of a cantilever strip from an undamped free vibration.

    Initial velocity in the static tip-load shape s^2 (3L - s) / (2 L^3) (mostly mode 1);
    the period comes from the upward crossings of the tip motion. Theory: Euler-Bernoulli
    omega1 = 1.87510^2 sqrt(E I / (rho A L^4)). `bonds` as in :func:`cantilever_static`.
    """
    model, _, inertia, omega1 = _cantilever_model(
        nx=nx, ny=1, length=length, width=width, thickness=thickness, material=material)
    dt = TIMESTEP_SAFETY * critical_timestep(model)
    steps = int(math.ceil(periods * 2.0 * math.pi / omega1 / dt))
    sample = max(int(2.0 * math.pi / omega1 / dt / 200), 1)
    v0 = 1e-4 * length * omega1
    run = _common_setup(dt) + "\n".join([
        f"variable        vz atom {v0!r}*x^2*(3*{length!r}-x)/(2*{length!r}^3)",
        "velocity        mobile set 0 0 v_vz",
        "variable        tip equal xcm(loaded,z)",
        "variable        time equal time",
        f"fix             record all ave/time {sample} 1 {sample} v_time v_tip file cantilever_frequency.dat format ' %.17g'",
        "thermo_style    custom step v_tip v_etotal",
        f"thermo          {max(steps // 20, 1)}",
        f"run             {steps}",
    ]) + "\n"
    deck = write_case(model, workdir, name="cantilever_frequency", run_block=run,
                      header=bonds(model) if bonds else "")
    run_lammps(deck, np=ranks, cwd=workdir, log=workdir / "cantilever_frequency.log")
    t, z = _vibration_record(workdir, "cantilever_frequency")
    omega = 2.0 * math.pi / _crossing_period(t, z)
    return Comparison(name=f"cantilever first bending frequency ({nx} nodes)",
                      measured=omega, theory=omega1, unit="rad/s",
                      details={"timestep": dt, "steps": steps})


def axial_wave_speed(*, workdir: Path, nx: int = 101, length: float = 100e-3,
                     width: float = 1e-3, thickness: float = 0.5e-3,
                     material: Material = ALUMINIUM_A6063_T6, periods: float = 6.0,
                     ranks: int = 1) -> Comparison:
    """Bar wave speed from the fundamental axial mode of a clamped-free strip.

    The initial velocity sin(pi s / 2L) excites the quarter-wave mode, whose period is
    4 L / c; c = 4 L / T is compared with sqrt(E / rho).
    """
    model = _strip_or_plate(nx=nx, ny=1, length=length, width=width, thickness=thickness,
                            material=material)
    c_theory = theory.bar_wave_speed(material.E, material.rho)
    c, details = _quarter_wave_speed(model, workdir, name="axial_wave", length=length,
                                     c_theory=c_theory, periods=periods, ranks=ranks)
    return Comparison(name=f"axial wave speed ({nx} nodes)", measured=c, theory=c_theory,
                      unit="m/s", details=details)


def _quarter_wave_speed(model: ShellModel, workdir: Path, *, name: str, length: float,
                        c_theory: float, periods: float, ranks: int, poisson: bool = False,
                        extra: str = "") -> tuple[float, dict]:
    """Wave speed 4 L / T from the quarter-wave axial mode of a clamped-free model,
    excited by the initial velocity sin(pi x / 2L); `extra` adds constraints."""
    period = 4.0 * length / c_theory
    dt = TIMESTEP_SAFETY * critical_timestep(model)
    steps = int(math.ceil(periods * period / dt))
    sample = max(int(period / dt / 200), 1)
    v0 = 1e-5 * c_theory
    run = _common_setup(dt, poisson=poisson) + extra + "\n".join([
        f"variable        vx atom {v0!r}*sin(PI*x/(2*{length!r}))",
        "velocity        mobile set v_vx 0 0",
        f"variable        tip equal xcm(loaded,x)-{length!r}",
        "variable        time equal time",
        f"fix             record all ave/time {sample} 1 {sample} v_time v_tip file {name}.dat "
        "format ' %.17g'",
        "thermo_style    custom step v_tip v_etotal",
        f"thermo          {max(steps // 20, 1)}",
        f"run             {steps}",
    ]) + "\n"
    deck = write_case(model, workdir, name=name, run_block=run)
    run_lammps(deck, np=ranks, cwd=workdir, log=workdir / f"{name}.log")
    t, u = _vibration_record(workdir, name)
    return 4.0 * length / _crossing_period(t, u), {"timestep": dt, "steps": steps}


def plate_twist(*, workdir: Path, n: int = 11, side: float = 10e-3, thickness: float = 0.5e-3,
                material: Material = ALUMINIUM_A6063_T6, ranks: int = 1) -> Comparison:
    """Anticlastic twist of a free square plate under four corner loads.

    Two opposite corners pushed up, two down, by P: plate theory gives w = kappa x y with
    kappa = P / (2 D (1 - nu)) = 3 P / (G h^3). The measured kappa is 4 <|w_c - w_0|> / a^2
    over the corners c and the centre node 0 (n odd).
    """
    if n % 2 == 0:
        raise ValueError(f"n = {n} must be odd so that a node sits at the plate centre")
    dx = side / (n - 1)
    model = plate(nx=n, ny=n, dx=dx, thickness=thickness, material=material)
    corners = model.groups["corners"]
    centre = (n // 2) * n + n // 2
    model.groups.update({"up": corners[[0, 2]], "down": corners[[1, 3]],
                         "centre": np.array([centre])})
    kappa_theory_per_load = theory.twist_curvature(load=1.0, E=material.E, nu=material.nu,
                                                   h=thickness)
    load = (4e-4 / side) / kappa_theory_per_load  # corner deflection 1e-4 a
    G = theory.shear_modulus(material.E, material.nu)
    # Rayleigh estimate of the twist mode with w = kappa x y
    omega = math.sqrt(288.0 * G * thickness**3 / 6.0 / (material.rho * thickness * side**4))
    dt, steps, every = _static_schedule(model, omega=omega, periods=8.0)
    c = model.groups["corners"] + 1
    run = "\n".join([
        f"timestep        {dt!r}",
        "fix             integrate all nve/bpm/sphere",
        "thermo_modify   format float %.17g",
        f"fix             push_up up addforce 0 0 {load!r}",
        f"fix             push_down down addforce 0 0 {-load!r}",
        _damped_static_block(omega=omega, node_mass=float(model.masses.max()),
                             diameter=model.diameter, group="all"),
        f"variable        w0 equal z[{centre + 1}]",
        *[f"variable        w{k + 1} equal z[{c[k]}]-v_w0" for k in range(4)],
        "variable        kappa equal 4*(v_w1-v_w2+v_w3-v_w4)/4/" + f"{side!r}^2",
        "thermo_style    custom step v_kappa v_w1 v_w2 v_w3 v_w4 ke",
        f"thermo          {every}",
        f"run             {steps}",
    ]) + "\n"
    deck = write_case(model, workdir, name="plate_twist", run_block=run)
    result = run_lammps(deck, np=ranks, cwd=workdir, log=workdir / "plate_twist.log")
    thermo = parse_thermo(result.stdout)[-1]
    kappa = thermo["v_kappa"]
    return Comparison(name=f"plate twist curvature ({n}x{n} nodes)", measured=float(kappa[-1]),
                      theory=kappa_theory_per_load * load, unit="1/m",
                      details={"load": load, "timestep": dt, "steps": steps,
                               "last_change": _last_change(kappa)})


def _damped_static_block(*, omega: float, node_mass: float, diameter: float, group: str) -> str:
    """Mass-proportional damping at the rate omega (critical for that mode) on
    translation and spin, so every mode decays as exp(-omega t)."""
    gamma = 2.0 * omega * node_mass
    return "\n".join([
        f"fix             damp {group} viscous {gamma!r}",
        f"fix             damp_rot {group} viscous/sphere {gamma * 0.1 * diameter**2!r}",
    ]) + "\n"


def _static_run_block(model: ShellModel, *, omega: float, periods: float, group: str,
                      loads: list[str], variables: dict[str, str]) -> tuple[str, float, int]:
    """The run of a damped static solve of `model` (:func:`_static_schedule`): `group`
    integrated and damped, the `loads` commands, thermo columns of the equal-style
    `variables` (name: expression); returns it, the time step and the step count."""
    dt, steps, every = _static_schedule(model, omega=omega, periods=periods)
    return "\n".join([
        f"timestep        {dt!r}",
        f"fix             integrate {group} nve/bpm/sphere",
        "thermo_modify   format float %.17g",
        *loads,
        _damped_static_block(omega=omega, node_mass=float(model.masses.max()),
                             diameter=model.diameter, group=group),
        *(f"variable        {name} equal {expression}" for name, expression in variables.items()),
        "thermo_style    custom step " + " ".join(f"v_{name}" for name in variables),
        f"thermo          {every}",
        f"run             {steps}",
    ]) + "\n", dt, steps


def plate_in_plane(*, workdir: Path, n: int = 11, side: float = 10e-3, thickness: float = 0.5e-3,
                   material: Material = ALUMINIUM_A6063_T6, biaxial: bool = False,
                   ny: int | None = None, edge_strips: bool = False,
                   cell_coupling: str = "lumped", ranks: int = 1) -> dict[str, Comparison]:
    """Free square plate stretched in its plane by edge loads, with Poisson coupling.

    Uniaxial: stress sigma on the x edges; compares eps_y/eps_x with -nu and
    sigma/eps_x with E. Biaxial: sigma on all edges; compares sigma/eps with E/(1-nu).
    Strains from the mean positions of opposite edges (static, damped). `ny` nodes
    across (default n) give rectangular cells of aspect (n - 1)/(ny - 1). The loads are
    nodal forces (half on the corners); with ``edge_strips`` the free edges' half strips
    act at their centroids, a quarter cell inside the corner nodes that take the loads,
    and the corners turn (README, Curved shells, Edge strips); without, the lattice is exact.
    ``cell_coupling``: ShellModel.cell_coupling (a uniform state is the same with both).
    """
    ny = ny or n
    dx = side / (n - 1)
    dy = side / (ny - 1)
    model = plate(nx=n, ny=ny, dx=dx, dy=dy, thickness=thickness, material=material)
    model.edge_strips = edge_strips
    model.cell_coupling = cell_coupling
    index = np.arange(n * ny).reshape(ny, n)
    edge_end = lambda ids: np.array([ids[0], ids[-1]])
    model.groups.update({
        "left_half": edge_end(index[:, 0]), "left_full": index[1:-1, 0],
        "right_half": edge_end(index[:, -1]), "right_full": index[1:-1, -1],
        "bottom_half": edge_end(index[0, :]), "bottom_full": index[0, 1:-1],
        "top_half": edge_end(index[-1, :]), "top_full": index[-1, 1:-1]})
    sigma = 1e-4 * material.E
    # a node on an x edge carries a tributary length dy of it, on a y edge dx
    edge_length = {0: dy, 1: dx}
    loads = [("left", -1, 0), ("right", 1, 0)] + ([("bottom", -1, 1), ("top", 1, 1)] if biaxial else [])
    lines = []
    for edge, sign, axis in loads:
        for part, scale in (("half", 0.5), ("full", 1.0)):
            f = [0.0, 0.0, 0.0]
            f[axis] = sign * scale * sigma * thickness * edge_length[axis]
            lines.append(f"fix             load_{edge}_{part} {edge}_{part} addforce {f[0]!r} {f[1]!r} {f[2]!r}")
    c = theory.plate_wave_speed(material.E, material.nu, material.rho)
    omega = math.pi * c / side
    run, dt, steps = _static_run_block(
        model, omega=omega, periods=8.0, group="all", loads=lines,
        variables={"ex": f"(xcm(right,x)-xcm(left,x))/{side!r}-1",
                   "ey": f"(xcm(top,y)-xcm(bottom,y))/{side!r}-1"})
    run = POISSON_FIX + run
    name = "plate_biaxial" if biaxial else "plate_uniaxial"
    deck = write_case(model, workdir, name=name, run_block=run)
    thermo = parse_thermo(run_lammps(deck, np=ranks, cwd=workdir, log=workdir / f"{name}.log").stdout)[-1]
    ex, ey = float(thermo["v_ex"][-1]), float(thermo["v_ey"][-1])
    change = _last_change(thermo["v_ex"])
    details = {"timestep": dt, "steps": steps, "last_change": change, "eps_x": ex, "eps_y": ey}
    if biaxial:
        return {"stiffness": Comparison(name=f"equal-biaxial stiffness sigma/eps ({n}x{ny})",
                                        measured=sigma / (0.5 * (ex + ey)),
                                        theory=material.E / (1.0 - material.nu), unit="Pa",
                                        details=details)}
    return {"contraction": Comparison(name=f"lateral contraction eps_y/eps_x ({n}x{ny})",
                                      measured=ey / ex, theory=-material.nu, unit="",
                                      details=details),
            "stiffness": Comparison(name=f"uniaxial stiffness sigma/eps_x ({n}x{ny})",
                                    measured=sigma / ex, theory=material.E, unit="Pa",
                                    details=details)}



def lumped_lattice_second_moment(ny: int, depth: float, thickness: float) -> float:
    """Second moment about its middle of a plate strip's section as a lattice of `ny` rows
    lumps it (every strip on its link): sum_k h w_k y_k^2 + h w_k^3 / 12 over the rows,
    w_k the row spacing, halved on the two edge rows (the trapezoidal rule over the nodes
    with each strip's own in-plane bending)."""
    y = np.linspace(-0.5 * depth, 0.5 * depth, ny)
    w = np.full(ny, depth / (ny - 1))
    w[[0, -1]] *= 0.5
    return float(thickness * np.sum(w * y**2 + w**3 / 12.0))


def consistent_lattice_second_moment(ny: int, depth: float, thickness: float, *,
                                     drilling: float = 1.0) -> float:
    """Second moment about its middle of a plate strip's section as a lattice of `ny` rows
    with consistent cells (``bond_coeff ... cells consistent``) integrates it: the cells'
    strains linear across them give h D^3 / 12 exactly, and each strip's own in-plane
    bending h w_k^3 / 12 (w_k the row spacing, halved on the edge rows), times the share
    `drilling` kept of it (``bond_coeff ... drilling``), adds drilling (n - 3/4) / n^3 of
    it for n = ny - 1 cells."""
    w = np.full(ny, depth / (ny - 1))
    w[[0, -1]] *= 0.5
    return float(thickness * depth**3 / 12.0 + drilling * thickness * np.sum(w**3) / 12.0)


def plate_in_plane_bending(*, workdir: Path, ny: int = 5, cells_along_per_across: int = 4,
                           length: float = 40e-3, depth: float = 10e-3, thickness: float = 0.5e-3,
                           load: str = "moment", edge_strips: bool = False,
                           cell_coupling: str = "lumped", drilling: float = 1.0,
                           ranks: int = 1) -> Comparison:
    """A plate strip in the x-y plane clamped at x = 0 (every node of that edge) and bent
    in its plane by a moment M at x = L: tip deflection of the middle row against
    M L^2 / (2 E I), I = h D^3 / 12; with ``load="shear"`` by a tip force P = M / L along
    y, the parabolic shear stress of beam theory as consistent nodal forces, against
    P L^3 / (3 E I) (Timoshenko's shear term adds 3 E I / (kappa G A L^2) to it).

    ``ny`` rows across the depth D, ``cells_along_per_across (ny - 1)`` cells along.
    nu = 0, so that pure bending is the exact plane-stress solution with that clamp
    (u_x = -kappa x y, u_y = kappa x^2 / 2 vanish at x = 0). The moment is the linear
    stress -M y / I at the end as the consistent nodal forces of linear elements (an
    interior node h dy sigma_k, an edge node h dy (2 sigma_edge + sigma_next) / 6), whose
    moment is M exactly. With ``edge_strips`` the edge rows' half strips act at their
    centroids (``bond_coeff ... offset``); with ``cell_coupling="consistent"`` each cell's
    strain is linear across it (``bond_coeff ... cells consistent``, with ``drilling`` the
    share of the strips' own in-plane bending kept, ShellModel.drilling) and the lattice's
    section is :func:`consistent_lattice_second_moment` (details: ``consistent_theory``);
    with neither, :func:`lumped_lattice_second_moment` (details: ``lumped_theory``).
    """
    if ny < 3:
        raise ValueError(f"ny must be >= 3 (a depth of at least two cells), got {ny}")
    if load not in ("moment", "shear"):
        raise ValueError(f"load must be 'moment' or 'shear', got {load!r}")
    material = Material(E=ALUMINIUM_A6063_T6.E, nu=0.0, rho=ALUMINIUM_A6063_T6.rho)
    nx = cells_along_per_across * (ny - 1) + 1
    dx, dy = length / (nx - 1), depth / (ny - 1)
    model = plate(nx=nx, ny=ny, dx=dx, dy=dy, thickness=thickness, material=material,
                  origin=(0.0, -0.5 * depth, 0.0))
    model = replace(model, edge_strips=edge_strips, cell_coupling=cell_coupling, drilling=drilling)
    index = np.arange(nx * ny).reshape(ny, nx)
    inertia = theory.second_moment(thickness, depth)
    moment = 1e-4 * material.E * inertia / (0.5 * depth)    # strain 1e-4 at the edges
    y = model.positions[index[:, -1], 1]
    if load == "moment":
        stress = -moment * y / inertia
    else:
        stress = 1.5 * moment / length / (depth * thickness) * (1.0 - (2.0 * y / depth) ** 2)
    # consistent nodal forces of linear elements: interior h dy s_k, edge h dy (2 s_e + s_n)/6
    forces = thickness * dy * stress
    forces[0] = thickness * dy * (2.0 * stress[0] + stress[1]) / 6.0
    forces[-1] = thickness * dy * (2.0 * stress[-1] + stress[-2]) / 6.0
    if load == "shear":
        forces *= moment / length / forces.sum()    # P exactly (the parabola's rule error)
    lines = []
    for k, node in enumerate(index[:, -1]):
        model.groups[f"end{k}"] = np.array([node])
        f = (float(forces[k]), 0.0) if load == "moment" else (0.0, float(forces[k]))
        lines.append(f"fix             {load}{k} end{k} addforce {f[0]!r} {f[1]!r} 0.0")
    omega = theory.cantilever_frequency(mode=1, length=length, E=material.E, I=inertia,
                                        rho=material.rho, area=depth * thickness)
    middle = int(index[(ny - 1) // 2, -1]) + 1
    run, dt, steps = _static_run_block(model, omega=omega, periods=12.0, group="mobile", loads=lines,
                                       variables={"w": f"y[{middle}]"})
    strips = "edge strips" if edge_strips else (
        "consistent cells" if cell_coupling == "consistent" else "strips lumped on the links")
    name = f"in_plane_{load}_{ny}_{strips.split()[0]}"
    deck = write_case(model, workdir, name=name, header="group           mobile subtract all clamped\n",
                      run_block=run)
    thermo = parse_thermo(run_lammps(deck, np=ranks, cwd=workdir, log=workdir / f"{name}.log").stdout)[-1]
    w = float(thermo["v_w"][-1])
    factor = 0.5 if load == "moment" else 1.0 / 3.0
    theory_w = factor * moment * length**2 / (material.E * inertia)
    lumped = factor * moment * length**2 / (material.E * lumped_lattice_second_moment(ny, depth, thickness))
    consistent = factor * moment * length**2 / (
        material.E * consistent_lattice_second_moment(ny, depth, thickness, drilling=drilling))
    return Comparison(name=f"in-plane {load} of a plate strip, tip deflection ({ny} rows, {strips})",
                      measured=w, theory=theory_w, unit="m",
                      details={"timestep": dt, "steps": steps, "last_change": _last_change(thermo["v_w"]),
                               "lumped_theory": lumped, "consistent_theory": consistent,
                               "nx": nx, "ny": ny})

#: centre deflection coefficients w q a^4 / D of a square plate under uniform pressure,
#: nu = 0.3 (Timoshenko and Woinowsky-Krieger)
PRESSURE_COEFFICIENT = {"simple": 0.00406, "clamped": 0.00126}


def plate_pressure(*, workdir: Path, n: int = 21, side: float = 20e-3, thickness: float = 0.5e-3,
                   material: Material = ALUMINIUM_A6063_T6, support: str = "simple",
                   poisson: bool = True, ranks: int = 1) -> Comparison:
    """Centre deflection of a square plate under uniform pressure.

    ``simple``: edge nodes held at w = 0, free to rotate; ``clamped``: edge nodes fixed.
    Pressure as nodal forces q A_i on the free nodes; damped static solution. Theory
    coefficient times q a^4 / D.
    """
    if support not in PRESSURE_COEFFICIENT:
        raise ValueError(f"support = {support!r}: expected one of {sorted(PRESSURE_COEFFICIENT)}")
    if n % 2 == 0:
        raise ValueError(f"n = {n} must be odd so that a node sits at the plate centre")
    dx = side / (n - 1)
    model = plate(nx=n, ny=n, dx=dx, thickness=thickness, material=material)
    index = np.arange(n * n).reshape(n, n)
    interior = index[1:-1, 1:-1].ravel()
    edge = np.setdiff1d(index.ravel(), interior)
    centre = index[n // 2, n // 2]
    model.groups.update({"edge": edge, "interior": interior})
    q = 1e-6 * material.E * (thickness / side) ** 3 * 1e3   # deflection of order 1e-3 a... small
    D = theory.plate_rigidity(material.E, material.nu, thickness)
    w_theory = PRESSURE_COEFFICIENT[support] * q * side**4 / D
    omega = 2.0 * math.pi**2 * math.sqrt(D / (material.rho * thickness)) / side**2
    dt, steps, every = _static_schedule(model, omega=omega, periods=6.0)
    integrated = "all" if support == "simple" else "interior"
    run = (POISSON_FIX if poisson else "") + "\n".join([
        f"timestep        {dt!r}",
        f"fix             integrate {integrated} nve/bpm/sphere",
        "fix             hold edge setforce NULL NULL 0.0" if support == "simple" else "",
        "thermo_modify   format float %.17g",
        f"fix             pressure interior addforce 0 0 {-q * dx * dx!r}",
        _damped_static_block(omega=omega, node_mass=float(model.masses.max()),
                             diameter=model.diameter, group=integrated),
        f"variable        w equal -z[{centre + 1}]",
        "thermo_style    custom step v_w ke",
        f"thermo          {every}",
        f"run             {steps}",
    ]) + "\n"
    name = f"plate_pressure_{support}"
    deck = write_case(model, workdir, name=name, run_block=run)
    thermo = parse_thermo(run_lammps(deck, np=ranks, cwd=workdir, log=workdir / f"{name}.log").stdout)[-1]
    w = thermo["v_w"]
    return Comparison(name=f"{support} square plate, centre deflection ({n}x{n})",
                      measured=float(w[-1]), theory=w_theory, unit="m",
                      details={"pressure": q, "timestep": dt, "steps": steps,
                               "last_change": _last_change(w)})


def plate_wave_speed(*, workdir: Path, nx: int = 101, ny: int = 5, length: float = 100e-3,
                     thickness: float = 0.5e-3, material: Material = ALUMINIUM_A6063_T6,
                     periods: float = 6.0, ranks: int = 1) -> Comparison:
    """In-plane plate wave speed sqrt(E / (rho (1 - nu^2))), with Poisson coupling.

    A plate strip clamped at x = 0 with every node held in y (eps_y = 0, the plane-strain
    state of a plate wave); the quarter-wave axial mode gives c = 4 L / T.
    """
    dx = length / (nx - 1)
    model = plate(nx=nx, ny=ny, dx=dx, thickness=thickness, material=material)
    c_theory = theory.plate_wave_speed(material.E, material.nu, material.rho)
    c, details = _quarter_wave_speed(model, workdir, name="plate_wave", length=length,
                                     c_theory=c_theory, periods=periods, ranks=ranks,
                                     poisson=True,
                                     extra="fix             plane mobile setforce NULL 0.0 NULL\n")
    return Comparison(name=f"plate in-plane wave speed ({nx}x{ny} nodes)", measured=c,
                      theory=c_theory, unit="m/s", details=details)
