"""Command-line interface: ``demshell <command> ...``."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from collections.abc import Sequence
from pathlib import Path

from demshell.generate import ALUMINIUM_A2024_T4, ALUMINIUM_A6063_T6, plate, write_data, write_deck

MATERIALS = {"a6063": ALUMINIUM_A6063_T6, "a2024": ALUMINIUM_A2024_T4}


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="demshell", description="Bonded-DEM thin-shell models for LAMMPS.")
    # Top-level commands (generate now; bench, perf, stress to follow) are
    # subparsers that set ``func``.
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    generate = commands.add_parser("generate", help="write a LAMMPS data file and input deck")
    shapes = generate.add_subparsers(dest="shape", required=True, metavar="SHAPE")

    p = shapes.add_parser("plate", help="rectangular flat plate in the x-y plane")
    p.add_argument("--nx", type=int, required=True, help="nodes along x (>= 2)")
    p.add_argument("--ny", type=int, required=True, help="nodes along y (>= 1; 1 gives a strip)")
    p.add_argument("--dx", type=float, required=True, help="node spacing along x (m)")
    p.add_argument("--dy", type=float, help="node spacing along y, or strip width when ny=1 (m); default dx")
    p.add_argument("--thickness", type=float, required=True, help="shell thickness (m)")
    p.add_argument("--material", choices=sorted(MATERIALS), default="a6063", help="base material (default a6063)")
    p.add_argument("--E", type=float, help="override Young's modulus (Pa)")
    p.add_argument("--nu", type=float, help="override Poisson ratio")
    p.add_argument("--rho", type=float, help="override density (kg/m^3)")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--name", default="plate", help="base name of NAME.data and NAME.in (default plate)")
    p.set_defaults(func=_generate_plate)

    perf = commands.add_parser("perf", help="cost per bond-step beside bpm/rotational and harmonic; "
                               "--accuracy: run time against error")
    perf.add_argument("--quick", action="store_true",
                      help="10^4 and 10^5 particles only (with --accuracy: fewer resolutions)")
    perf.add_argument("--sizes", type=int, nargs="+", metavar="N",
                      help="nodes per side of the square plates (default 100 316 1000; quick 100 316)")
    perf.add_argument("--ranks", type=int, nargs="+", default=[1, 2], metavar="NP",
                      help="MPI rank counts (default 1 2)")
    perf.add_argument("--repeats", type=int, default=3, help="alternating repetitions (default 3)")
    perf.add_argument("--accuracy", action="store_true",
                      help="instead: cantilever and tube cases at increasing resolution, error "
                           "against wall time (accuracy.json, accuracy.md, accuracy.png)")
    perf.add_argument("--out", type=Path, default=Path("results/perf"), help="output folder")
    perf.add_argument("--no-progress", action="store_true", help="no progress output")
    perf.set_defaults(func=_perf)

    bench = commands.add_parser("bench", help="run an impact benchmark and write its report")
    bench.add_argument("case", choices=["cylinder", "aircraft"], help="which scene")
    bench.add_argument("--np", type=int, default=2, help="MPI ranks (default 2)")
    bench.add_argument("--elements", type=int, help="about this many elements (square cells)")
    bench.add_argument("--quick", action="store_true", help="a coarse, short run to check the set-up")
    bench.add_argument("--timestep", type=float,
                       help="time step (s); default half the estimated critical step (aircraft: the "
                            "paper's is 1e-5)")
    bench.add_argument("--mesh-study", action="store_true", help="cylinder: paper resolution and two finer ones")
    bench.add_argument("--self-contact", action="store_true",
                       help="cylinder: folds repel each other (pair_style bpm/spring); off as in the paper")
    bench.add_argument("--out", type=Path, help="output folder (default results/<case>)")
    bench.add_argument("--no-progress", action="store_true", help="no progress bar")
    bench.set_defaults(func=_bench)

    verify = commands.add_parser("verify", help="curved-shell convergence studies (verify.md, verify.json)")
    verify.add_argument("--quick", action="store_true", help="the coarser meshes only")
    verify.add_argument("--np", type=int, default=1, help="MPI ranks of each run (default 1)")
    verify.add_argument("--out", type=Path, default=Path("results/verify"), help="output folder")
    verify.set_defaults(func=_verify)

    stress = commands.add_parser("stress", help="run the robustness tests and tabulate their figures")
    stress.add_argument("--tests", type=Path, default=Path("tests"),
                        help="the project's tests folder (default tests, from the repository root)")
    stress.add_argument("--out", type=Path, default=Path("results/stress"), help="report folder")
    stress.set_defaults(func=_stress)
    return parser


def _verify(args: argparse.Namespace) -> int:
    from demshell.verify_curved import report

    report(args.out, quick=args.quick, ranks=args.np)
    print(f"report: {args.out / 'verify.md'}")
    return 0


def _stress(args: argparse.Namespace) -> int:
    """pytest on every test, the `stress` ones too; the tests that report a figure are
    tabulated into OUT/stress.json and OUT/stress.md (see tests/conftest.py)."""
    import os
    import subprocess

    if not (args.tests / "conftest.py").exists():
        raise ValueError(f"--tests {args.tests}: no conftest.py there; run from the repository root")
    env = dict(os.environ, DEMSHELL_STRESS_REPORT=str(args.out.resolve()))
    status = subprocess.call([sys.executable, "-m", "pytest", "-q", "-m", "", str(args.tests)],
                             env=env)
    print(f"report: {args.out / 'stress.md'}")
    return status


def _cylinder_resolution(elements: int) -> tuple[int, int]:
    """Rings and nodes per ring for about `elements` nearly square cells on the tube."""
    import math

    if elements < 24:
        raise ValueError(f"--elements {elements} is too few for a tube (at least 24)")
    aspect = 100.0 / (math.pi * 16.4)          # length over mid-surface circumference
    n_around = max(int(round(math.sqrt(elements / aspect))), 8)
    return n_around, max(int(round(elements / n_around)), 3)


def _bench_aircraft(args: argparse.Namespace, out: Path) -> int:
    from demshell.aircraft import spacing_for_elements
    from demshell.bench import run_aircraft
    from demshell.scenes import AircraftCrash

    if args.mesh_study or args.self_contact:
        raise ValueError("--mesh-study and --self-contact are options of the cylinder scene")
    options = {}
    if args.elements:
        options["spacing"] = spacing_for_elements(args.elements)
    if args.quick:
        options.update(spacing=2.0, duration=0.02, snapshot_interval=0.005)
    if args.timestep:
        options["timestep"] = args.timestep
    report = run_aircraft(AircraftCrash(**options), ranks=args.np, out=out, progress=not args.no_progress)
    first = report["first_failure"]
    for key in ("elements", "ranks", "timestep_s", "critical_timestep_estimate_s", "wall_time_s",
                "total_mass_kg", "lower_fuselage_factor", "broken_bonds", "energy_residual"):
        print(f"{key:30s} {report[key]}")
    if first:
        print(f"{'first failure':30s} t = {first['time_s']!r} s, {first['node_regions']}, "
              f"{first['distance_behind_nose_m'][0]:.2f}-{first['distance_behind_nose_m'][1]:.2f} m behind the nose")
    print(f"report: {out / 'report.md'}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    from demshell.bench import cylinder_mesh_study, run_cylinder
    from demshell.scenes import CylinderImpact

    out = args.out or Path("results") / args.case
    if args.case == "aircraft":
        return _bench_aircraft(args, out)
    if args.mesh_study:
        rows = cylinder_mesh_study(ranks=args.np, out=out.with_name(out.name + "_mesh"),
                                   progress=not args.no_progress)
        for r in rows:
            print(r)
        return 0
    options = {}
    if args.elements:
        options["n_around"], options["n_along"] = _cylinder_resolution(args.elements)
    if args.quick:
        options.update(n_around=20, n_along=34, duration=0.2e-3)
    if args.timestep:
        options["timestep"] = args.timestep
    if args.self_contact:
        options["self_contact"] = True
    report = run_cylinder(CylinderImpact(**options), ranks=args.np, out=out,
                          progress=not args.no_progress)
    keys = ("elements", "ranks", "timestep_s", "wall_time_s", "folds", "fold_wavelength_mm",
            "mean_force_N", "peak_force_N", "crush_mm", "energy_residual", "alexander_N",
            "abramowicz_jones_N")
    for key in keys:
        print(f"{key:20s} {report[key]}")
    print(f"report: {out / 'report.md'}")
    return 0


def _perf(args: argparse.Namespace) -> int:
    if args.accuracy:
        return _perf_accuracy(args)
    from demshell.perf import QUICK_SIZES, SIZES, measure, write_perf_report

    sizes = tuple(args.sizes or (QUICK_SIZES if args.quick else SIZES))
    records = measure(workdir=args.out / "runs", sizes=sizes, ranks=tuple(args.ranks),
                      repeats=args.repeats, progress=not args.no_progress)
    write_perf_report(records, args.out)
    for r in records:
        ratio = "" if r.ratio_to_bpm is None else f", x{r.ratio_to_bpm:.3f} of bpm/rotational"
        print(f"{r.label:28s} {r.particles:8d} particles {r.ranks} rank(s): "
              f"{r.ns_per_bond_step:8.1f} ns/bond-step ({r.ns_spread[0]:.1f}-"
              f"{r.ns_spread[1]:.1f}), {r.particle_steps_per_s:.3g} particle-steps/s, "
              f"integrator {100 * r.integrator_share:.0f} %, "
              f"{r.memory_per_particle_bytes:.0f} B/particle{ratio}")
    print(f"wrote {args.out / 'perf.json'}, {args.out / 'perf.md'}, {args.out / 'perf.png'}")
    return 0


def _perf_accuracy(args: argparse.Namespace) -> int:
    from demshell.accuracy import measure_accuracy, write_accuracy_report

    records = measure_accuracy(workdir=args.out / "accuracy_runs", quick=args.quick,
                               progress=not args.no_progress)
    summaries = write_accuracy_report(records, args.out)
    for r in records:
        print(f"{r.case:22s} {r.style:15s} {r.resolution:10s} error {100 * r.error:+9.4f} % "
              f"in {r.wall_time_s:7.2f} s")
    for s in summaries:
        bpm, dem = s["bpm_best"], s["dem_at_that_cost"]
        at_cost = "none as cheap" if dem is None else f"{100 * dem['error']:+.4f} %"
        print(f"{s['case']}: bpm/rotational best {100 * bpm['error']:+.4f} % at "
              f"{bpm['wall_time_s']:.2f} s; dem/shell at that cost {at_cost}")
    print(f"wrote {args.out / 'accuracy.json'}, {args.out / 'accuracy.md'}, "
          f"{args.out / 'accuracy.png'}")
    return 0


def _generate_plate(args: argparse.Namespace) -> int:
    overrides = {k: getattr(args, k) for k in ("E", "nu", "rho") if getattr(args, k) is not None}
    material = dataclasses.replace(MATERIALS[args.material], **overrides)
    model = plate(nx=args.nx, ny=args.ny, dx=args.dx, dy=args.dy, thickness=args.thickness, material=material)
    args.out.mkdir(parents=True, exist_ok=True)
    data_path = args.out / f"{args.name}.data"
    deck_path = args.out / f"{args.name}.in"
    info = write_data(model, data_path)
    # The deck names the data file relative to itself: run LAMMPS in --out.
    write_deck(model, deck_path, data_file=data_path.name, bond_types=info["bond_types"])
    widths = ", ".join(f"{t.type}:{t.width!r}" for t in info["bond_types"])
    print(f"wrote {data_path} and {deck_path}")
    print(f"atoms {info['natoms']}, bonds {info['nbonds']}, bond types {len(info['bond_types'])} (type:width {widths})")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``demshell`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; ``sys.argv[1:]`` if None.

    Returns
    -------
    int
        Exit status: 0 on success, 2 on invalid input.
    """
    args = _build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError) as exc:
        print(f"demshell: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
