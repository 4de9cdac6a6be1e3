"""Command-line interface: ``demshell <command> ...``."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from demshell.generate import ALUMINIUM_A2024_T4, ALUMINIUM_A6063_T6

MATERIALS = {"a6063": ALUMINIUM_A6063_T6, "a2024": ALUMINIUM_A2024_T4}


def _build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="demshell", description="Bonded-DEM thin-shell models for LAMMPS.")
    # every command is a subparser that sets ``func``
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    generate = commands.add_parser(
        "generate", help="write a scene file and its runnable case (LAMMPS data file and deck)",
        description="Write OUT/NAME.toml (a scene file to edit and run with 'demshell run') and the "
                    "runnable case beside it: OUT/NAME.data and OUT/NAME.in (time step, integrator, "
                    "Poisson coupling, material law, thermo, dumps, energy watchdog). Lengths in m.")
    shapes = generate.add_subparsers(dest="shape", required=True, metavar="SHAPE")

    def common(p: argparse.ArgumentParser, name: str) -> None:
        p.add_argument("--material", choices=sorted(MATERIALS), default="a6063", help="base material (default a6063)")
        p.add_argument("--E", type=float, help="override Young's modulus (Pa)")
        p.add_argument("--nu", type=float, help="override Poisson ratio")
        p.add_argument("--rho", type=float, help="override density (kg/m^3)")
        p.add_argument("--law", choices=["elastic", "perfect", "ludwik"], default="elastic",
                       help="material law (default elastic); perfect needs --yield-stress, ludwik also "
                            "--hardening-K and --hardening-n")
        p.add_argument("--yield-stress", type=float, help="yield stress (Pa)")
        p.add_argument("--hardening-K", type=float, help="Ludwik hardening coefficient K (Pa)")
        p.add_argument("--hardening-n", type=float, help="Ludwik hardening exponent n")
        p.add_argument("--fracture", type=float, help="fracture strain (default none)")
        p.add_argument("--no-poisson", action="store_true", help="no Poisson coupling (fix dem/shell/poisson)")
        p.add_argument("--duration", type=float, default=1e-4, help="simulated time of the run (s, default 1e-4)")
        p.add_argument("--timestep-safety", type=float, default=0.5,
                       help="fraction of the estimated critical time step (default 0.5)")
        p.add_argument("--out", type=Path, required=True, help="output directory")
        p.add_argument("--name", default=name, help=f"base name of the files (default {name})")

    p = shapes.add_parser("plate", help="rectangular flat plate in the x-y plane")
    p.add_argument("--nx", type=int, required=True, help="nodes along x (>= 2)")
    p.add_argument("--ny", type=int, required=True, help="nodes along y (>= 1; 1 gives a strip)")
    p.add_argument("--dx", type=float, required=True, help="node spacing along x (m)")
    p.add_argument("--dy", type=float, help="node spacing along y, or strip width when ny=1 (m); default dx")
    p.add_argument("--thickness", type=float, required=True, help="shell thickness (m), below the spacing")
    common(p, "plate")
    p = shapes.add_parser("cylinder", help="thin-walled circular tube along z")
    p.add_argument("--n-around", type=int, default=39, help="nodes around (default 39)")
    p.add_argument("--n-along", type=int, default=68, help="rings (default 68)")
    p.add_argument("--length", type=float, default=100e-3, help="length (m, default 0.1)")
    p.add_argument("--outer-diameter", type=float, default=17e-3, help="outer diameter (m, default 0.017)")
    p.add_argument("--thickness", type=float, default=0.6e-3, help="wall thickness (m, default 6e-4)")
    common(p, "cylinder")
    p = shapes.add_parser("square_tube", help="thin-walled square tube along z, sharp corners")
    p.add_argument("--width", type=float, required=True, help="outer width b of the b x b section (m)")
    p.add_argument("--thickness", type=float, required=True, help="wall thickness (m)")
    p.add_argument("--length", type=float, required=True, help="length (m)")
    p.add_argument("--cell", type=float, required=True, help="target cell size (m)")
    common(p, "square_tube")
    p = shapes.add_parser("aircraft", help="the paper's simplified Boeing 777-200 (A2024-T4 skin)")
    p.add_argument("--spacing", type=float, help="node spacing (m; default that of the paper's 2895 nodes)")
    common(p, "aircraft")
    p.set_defaults(material="a2024")
    p = shapes.add_parser("mesh", help="a quadrilateral surface mesh (Gmsh .msh, Abaqus .inp, Nastran .bdf, "
                                       "VTK .vtk/.vtu, ... anything meshio reads)")
    p.add_argument("file", type=Path, help="mesh file")
    p.add_argument("--thickness", type=float, required=True, help="shell thickness (m); per part: use a scene file")
    p.add_argument("--unit-scale", type=float, default=1.0,
                   help="factor from the mesh's length unit to m (1e-3 for a mesh in mm)")
    common(p, "mesh")
    generate.set_defaults(func=_generate)

    run = commands.add_parser("run", help="run a scene file and write its report",
                              description="Write the scene's case (OUT/case: data file, deck), run it "
                                          "under mpirun with a progress bar and write OUT/report.md, "
                                          "report.json, plots and OUT/vtk/NAME.pvd (ParaView).")
    run.add_argument("scene", type=Path, help="scene file (TOML)")
    run.add_argument("--np", type=int, default=1, help="MPI ranks (default 1)")
    run.add_argument("--out", type=Path, help="output folder (default results/<scene name>)")
    run.add_argument("--no-progress", action="store_true", help="no progress output")
    run.set_defaults(func=_run)

    vtk = commands.add_parser("vtk", help="VTK series (.vtu + .pvd) of dumps, for ParaView",
                              description="Turn LAMMPS text dumps (id x y z, more columns become fields) "
                                          "of a run into OUT/NAME_*.vtu and OUT/NAME.pvd: the deformed "
                                          "shell as quadrilaterals (4-cycles of the links) and its links "
                                          "as lines.")
    vtk.add_argument("dumps", type=Path, nargs="+", help="atom dumps, in time order")
    vtk.add_argument("--data", type=Path, required=True, help="the run's data file (reference positions, links)")
    vtk.add_argument("--links", type=Path, nargs="*", default=[],
                     help="links dumps (dump local c_pairs[1] c_pairs[2] [b13]): broken links, plastic strain")
    vtk.add_argument("--timestep", type=float, help="time step (s), for the series' times")
    vtk.add_argument("--out", type=Path, required=True, help="output folder")
    vtk.add_argument("--name", default="shell", help="base name (default shell)")
    vtk.set_defaults(func=_vtk)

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
    bench.add_argument("case", choices=["cylinder", "aircraft", "square-tube"], help="which scene")
    bench.add_argument("--np", type=int, default=2, help="MPI ranks (default 2)")
    bench.add_argument("--elements", type=int,
                       help="about this many elements; cylinder: rings first (at most 0.08 R apart), "
                            "the rest of the budget around, at least 16 (demshell.generate.cylinder_layout)")
    bench.add_argument("--quick", action="store_true", help="a coarse, short run to check the set-up")
    bench.add_argument("--timestep", type=float,
                       help="a fixed time step (s); default: cylinder 0.85 x LAMMPS' estimate of the "
                            "critical step, aircraft half the Gershgorin bound (the paper's is 1e-5)")
    bench.add_argument("--timestep-fraction", type=float, metavar="F",
                       help="F times LAMMPS' estimate of the critical step (fix dem/shell/timestep); "
                            "default 0.85 (cylinder, square-tube)")
    bench.add_argument("--gershgorin-step", action="store_true",
                       help="cylinder: the fixed step of half the Gershgorin bound (the default before "
                            "the mesh study)")
    bench.add_argument("--reestimate-every", type=int, metavar="N",
                       help="with a step that follows the estimate: estimate again every N steps "
                            "(default 1000; 0: at the start only)")
    bench.add_argument("--mesh-study", nargs="?", const="full", choices=("full", "quick"),
                       help="cylinder: the convergence study, table in OUT_mesh/mesh_study.md: full "
                            "(the default; near-square 80 x 156, 105 x 203, 136 x 300, 17 around x 156, "
                            "203, 250, 300 rings, the graded 136 x 165, the paper's 39 x 68; 4.4e9 "
                            "element-steps) or quick (without 136 x 300, the graded mesh and 17 x 300: a "
                            "third of that); square-tube: uniform cells of 2, 1, 0.7 and 0.5 mm with the other "
                            "options given (the defaults are the README's series), extrapolated, table in "
                            "OUT_mesh/mesh_study.md")
    bench.add_argument("--reuse", action="store_true",
                       help="with --mesh-study: analyse again, instead of running again, finished runs whose "
                            "deck and data file are unchanged")
    bench.add_argument("--self-contact", action="store_true",
                       help="cylinder: folds repel each other (pair_style dem/shell/contact); off as in the "
                            "paper (square-tube: on by default)")
    bench.add_argument("--no-self-contact", action="store_true",
                       help="square-tube: without the self-contact")
    bench.add_argument("--law", choices=["ludwik", "j2"], default="ludwik",
                       help="cylinder: plastic law of the links (j2: prototype plane-stress J2 fibres)")
    bench.add_argument("--imperfection", type=float, default=0.0,
                       help="cylinder: radial imperfection amplitude in wall thicknesses")
    bench.add_argument("--imperfection-mode", choices=["random", "axisymmetric"], default="random")
    bench.add_argument("--imperfection-wavelength", type=float, help="axisymmetric mode wavelength (m)")
    bench.add_argument("--imperfection-seed", type=int, default=1)
    bench.add_argument("--edge-strips", action="store_true",
                       help="cylinder: the end rings' strips at their centroids (ShellModel.edge_strips)")
    bench.add_argument("--grid", type=int, nargs=2, metavar=("N_AROUND", "N_ALONG"),
                       help="cylinder: nodes around and rings along (instead of --elements)")
    bench.add_argument("--graded", type=float, nargs=3, metavar=("FINE", "ZONE", "COARSE"),
                       help="cylinder: rings FINE apart over the ZONE next to the impacted end, growing by "
                            "--grading-ratio per ring to COARSE towards the clamp (m); with --grid's or "
                            "--elements' nodes around")
    bench.add_argument("--grading-ratio", type=float, default=1.1, help="with --graded (default 1.1)")
    bench.add_argument("--top-sticks", action="store_true",
                       help="cylinder: the impacted ring does not slide on the wall (rough wall)")
    bench.add_argument("--tube", type=float, nargs=2, metavar=("OUTER_DIAMETER", "THICKNESS"),
                       help="cylinder: another tube section (m); length stays 100 mm")
    bench.add_argument("--no-poisson", action="store_true", help="cylinder: without fix dem/shell/poisson")
    bench.add_argument("--poisson-weights", choices=["tangent", "chord"],
                       help="cylinder: fix dem/shell/poisson's weights (default tangent; chord: "
                            "the former weighting)")
    bench.add_argument("--poisson-transverse", choices=["mean", "symmetric"],
                       help="cylinder: fix dem/shell/poisson's transverse strains (default symmetric; "
                            "mean: the former rule, not the gradient of an energy on curved meshes)")
    bench.add_argument("--cells", type=float, nargs=2, metavar=("ACROSS", "ALONG"),
                       help="square-tube: cell sizes across the faces and along the tube (m; default 1e-3 1e-3)")
    bench.add_argument("--width-layers", type=int, metavar="M",
                       help="square-tube, cylinder: Ludwik points across the section width (3..16; "
                            "in-plane bending plastic too); default 1, in-plane bending elastic")
    bench.add_argument("--twist", choices=["elastic", "plastic"],
                       help="square-tube, cylinder: the twist moment, elastic (the paper's spring; the "
                            "cylinder's default) or plastic (Ludwik shear points through the thickness; the "
                            "square tube's default)")
    bench.add_argument("--trigger", type=float,
                       help="square-tube: dent of the symmetric folding mode at the impacted end, in wall "
                            "thicknesses (default 1; 0: none)")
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
    """Nodes per ring and rings for about `elements` elements on the tube: the rule of
    :func:`demshell.generate.cylinder_layout` (rings at most 0.08 R apart first)."""
    from demshell.generate import cylinder_layout

    if elements < 24:
        raise ValueError(f"--elements {elements} is too few for a tube (at least 24)")
    return cylinder_layout(elements)


def _timestep_options(args: argparse.Namespace, *, follows_by_default: bool) -> dict:
    """The scene's time-step options from --timestep, --timestep-fraction, --reestimate-every
    and --gershgorin-step; `follows_by_default`: the scene's default step is a fraction of
    LAMMPS' estimate (the cylinder's), so that a fixed step must switch it off."""
    fixed = bool(args.timestep) or args.gershgorin_step
    if args.timestep and args.gershgorin_step:
        raise ValueError("give --timestep or --gershgorin-step, not both")
    if fixed and args.timestep_fraction is not None:
        raise ValueError("give a fixed step (--timestep, --gershgorin-step) or --timestep-fraction, not both")
    options = {}
    if args.timestep:
        options["timestep"] = args.timestep
    if fixed and follows_by_default:
        options["timestep_fraction"] = None
    if args.timestep_fraction is not None:
        options["timestep_fraction"] = args.timestep_fraction
    if args.reestimate_every is not None:
        if fixed or (args.timestep_fraction is None and not follows_by_default):
            raise ValueError("--reestimate-every applies with a step that follows the estimate "
                             "(--timestep-fraction, or the cylinder's default)")
        options["reestimate_every"] = args.reestimate_every
    return options


def _bench_aircraft(args: argparse.Namespace, out: Path) -> int:
    from demshell.aircraft import spacing_for_elements
    from demshell.impact_aircraft import run_aircraft
    from demshell.scenes import AircraftCrash

    if args.mesh_study or args.self_contact or args.gershgorin_step:
        raise ValueError("--mesh-study, --self-contact and --gershgorin-step are options of the cylinder scene")
    options = {}
    if args.elements:
        options["spacing"] = spacing_for_elements(args.elements)
    if args.quick:
        options.update(spacing=2.0, duration=0.02, snapshot_interval=0.005)
    options.update(_timestep_options(args, follows_by_default=False))
    report = run_aircraft(AircraftCrash(**options), ranks=args.np, out=out, progress=not args.no_progress)
    first = report["first_failure"]
    for key in ("elements", "ranks", "timestep_s", "timestep_rule", "mean_timestep_s",
                "critical_timestep_estimate_s", "wall_time_s",
                "total_mass_kg", "lower_fuselage_factor", "broken_bonds", "energy_residual"):
        print(f"{key:30s} {report[key]}")
    if first:
        print(f"{'first failure':30s} t = {first['time_s']!r} s, {first['node_regions']}, "
              f"{first['distance_behind_nose_m'][0]:.2f}-{first['distance_behind_nose_m'][1]:.2f} m behind the nose")
    print(f"report: {out / 'report.md'}")
    return 0


def _bench_square_tube(args: argparse.Namespace, out: Path) -> int:
    from demshell.impact_square import (CONVERGENCE_MESHES, SquareTubeImpact, run_square_tube,
                                        square_tube_mesh_study)

    options = {}
    if args.quick:
        options.update(cell=4e-3, cell_along=4e-3, length=24e-3, wall_mass=0.2, duration=0.3e-3,
                       snapshot_interval=0.1e-3)
    if args.cells:
        options["cell"], options["cell_along"] = args.cells
    if args.self_contact and args.no_self_contact:
        raise ValueError("give --self-contact or --no-self-contact, not both")
    self_contact = False if args.no_self_contact else (args.self_contact or None)
    for name, value in (("self_contact", self_contact), ("trigger", args.trigger),
                        ("poisson", False if args.no_poisson else None),
                        ("top_sticks", args.top_sticks or None), ("width_layers", args.width_layers),
                        ("twist", args.twist)):
        if value is not None:
            options[name] = value
    if args.imperfection:
        options.update(imperfection=args.imperfection, imperfection_seed=args.imperfection_seed)
    options["law"] = args.law
    options.update(_timestep_options(args, follows_by_default=True))
    if args.mesh_study:
        folder = out.with_name(out.name + "_mesh")
        square_tube_mesh_study(CONVERGENCE_MESHES, case=SquareTubeImpact(**options), ranks=args.np,
                               out=folder, progress=not args.no_progress)
        print((folder / "mesh_study.md").read_text())
        print(f"report: {folder / 'mesh_study.md'}")
        return 0
    report = run_square_tube(SquareTubeImpact(**options), ranks=args.np, out=out,
                             progress=not args.no_progress)
    for key in ("nodes", "ranks", "timestep_s", "timestep_rule", "mean_timestep_s", "wall_time_s", "folds", "fold_centres_mm", "fold_modes",
                "fold_onsets_ms", "progressive", "half_fold_length_mm", "mean_force_N", "peak_force_N",
                "crush_mm", "energy_residual"):
        print(f"{key:22s} {report[key]}")
    t = report["theory"]
    print(f"{'references':22s} Wierzbicki-Abramowicz {t['wierzbicki_abramowicz_N']:.0f} N, Abramowicz-Jones "
          f"{t['abramowicz_jones_N']:.0f} N, half fold length {t['half_fold_length_mm']:.2f} mm")
    print(f"report: {out / 'report.md'}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    from demshell.impact import run_cylinder
    from demshell.impact_study import STUDY_SETS, cylinder_mesh_study
    from demshell.scenes import CylinderImpact

    out = args.out or Path("results") / args.case.replace("-", "_")
    if args.no_self_contact and args.case != "square-tube":
        raise ValueError("--no-self-contact is an option of the square-tube scene (the others have "
                         "no self-contact unless --self-contact is given)")
    if args.case == "aircraft":
        return _bench_aircraft(args, out)
    if args.case == "square-tube":
        return _bench_square_tube(args, out)
    if args.mesh_study:
        folder = out.with_name(out.name + "_mesh")
        extra = {k: v for k, v in (("width_layers", args.width_layers), ("twist", args.twist)) if v}
        study = cylinder_mesh_study(**STUDY_SETS[args.mesh_study], ranks=args.np, out=folder,
                                    progress=not args.no_progress, reuse=args.reuse,
                                    **_timestep_options(args, follows_by_default=True), **extra)
        print((folder / "mesh_study.md").read_text())
        print(f"report: {folder / 'mesh_study.md'}")
        return 0 if study["rows"] else 1
    options = {}
    if args.elements:
        options["n_around"], options["n_along"] = _cylinder_resolution(args.elements)
    if args.quick:
        options.update(n_around=20, n_along=34, duration=0.2e-3)
    options.update(_timestep_options(args, follows_by_default=True))
    if args.self_contact:
        options["self_contact"] = True
    if args.grid:
        options["n_around"], options["n_along"] = args.grid
    if args.graded:
        options.pop("n_along", None)
        options["grading"] = (*args.graded, args.grading_ratio)
    if args.tube:
        options["outer_diameter"], options["thickness"] = args.tube
    if args.top_sticks:
        options["top_sticks"] = True
    if args.no_poisson:
        options["poisson"] = False
    if args.poisson_weights:
        options["poisson_weights"] = args.poisson_weights
    if args.poisson_transverse:
        options["poisson_transverse"] = args.poisson_transverse
    if args.width_layers:
        options["width_layers"] = args.width_layers
    if args.twist:
        options["twist"] = args.twist
    options.update(law=args.law, imperfection=args.imperfection,
                   imperfection_mode=args.imperfection_mode,
                   imperfection_wavelength=args.imperfection_wavelength,
                   imperfection_seed=args.imperfection_seed, edge_strips=args.edge_strips)
    report = run_cylinder(CylinderImpact(**options), ranks=args.np, out=out,
                          progress=not args.no_progress)
    keys = ("mesh", "elements", "ranks", "timestep_s", "timestep_rule", "mean_timestep_s", "steps",
            "wall_time_s", "folds", "folds_progressive",
            "fold_wavelength_mm", "fold_depths_mm", "fold_first_seen_ms", "max_radial_mm",
            "mean_force_N", "peak_force_N", "crush_mm", "energy_residual", "alexander_N",
            "abramowicz_jones_N", "guillow_N")
    for key in keys:
        print(f"{key:20s} {report[key]}")
    print(f"report: {out / 'report.md'}")
    return 0


def _perf(args: argparse.Namespace) -> int:
    if args.accuracy:
        return _perf_accuracy(args)
    from demshell.cost import QUICK_SIZES, SIZES, measure, write_perf_report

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
    from demshell.cost_accuracy import measure_accuracy, write_accuracy_report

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


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise TypeError(value)


def _generate(args: argparse.Namespace) -> int:
    """Scene file and runnable case of one generator (or mesh file), no supports or load."""
    from demshell.scene_case import write_scene_case
    from demshell.scenefile import load_scene

    material = {"base": args.material, "law": args.law}
    for key in ("E", "nu", "rho"):
        if getattr(args, key) is not None:
            material[key] = getattr(args, key)
    law_options = {"yield_stress": args.yield_stress, "hardening_K": args.hardening_K,
                   "hardening_n": args.hardening_n}
    for key, value in law_options.items():
        if value is not None:
            if args.law == "elastic" or (args.law == "perfect" and key != "yield_stress"):
                raise ValueError(f"--{key.replace('_', '-')} is not an option of --law {args.law}")
            material[key] = value
    if args.fracture is not None:
        material["fracture"] = args.fracture
    part = {"name": "shell", "generator": args.shape.replace("-", "_"), "material": "shell"}
    # the generator checks its own arguments first, in its own words
    import dataclasses

    from demshell.generate import cylinder, plate, square_tube

    checked = dataclasses.replace(MATERIALS[args.material],
                                  **{k: getattr(args, k) for k in ("E", "nu", "rho") if getattr(args, k) is not None})
    if args.shape == "plate":
        plate(nx=args.nx, ny=args.ny, dx=args.dx, dy=args.dy, thickness=args.thickness, material=checked)
    elif args.shape == "cylinder":
        cylinder(n_around=args.n_around, n_along=args.n_along, length=args.length,
                 outer_diameter=args.outer_diameter, thickness=args.thickness, material=checked)
    elif args.shape == "square_tube":
        square_tube(width=args.width, thickness=args.thickness, length=args.length, cell=args.cell,
                    material=checked)
    if args.shape == "plate":
        spacing = args.dx if args.ny == 1 or args.dy is None else min(args.dx, args.dy)
        if 0.0 < spacing < args.thickness:       # (a bad spacing is the generator's to refuse)
            raise ValueError(f"--thickness {args.thickness!r} exceeds the node spacing {spacing!r}: a "
                             "shell's cells must be wider than it is thick (lengths are in m)")
        part.update(nx=args.nx, ny=args.ny, dx=args.dx, thickness=args.thickness)
        if args.dy is not None:
            part["dy"] = args.dy
    elif args.shape == "cylinder":
        part.update(n_around=args.n_around, n_along=args.n_along, length=args.length,
                    outer_diameter=args.outer_diameter, thickness=args.thickness)
    elif args.shape == "square_tube":
        part.update(width=args.width, thickness=args.thickness, length=args.length, cell=args.cell)
    elif args.shape == "aircraft":
        if args.spacing is not None:
            part["spacing"] = args.spacing
    else:
        part.update(file=str(args.file.resolve()), thickness=args.thickness, unit_scale=args.unit_scale)
    text = "\n".join([
        f"# scene written by: demshell {' '.join(sys.argv[1:]) if sys.argv[1:] else 'generate'}",
        "# add [[supports]] and an [impactor] (see README, 'Your own structure'), then: demshell run FILE",
        f"name = {_toml(args.name)}",
        f"description = {_toml(args.shape + ' from demshell generate')}",
        f"poisson = {_toml(not args.no_poisson)}",
        "",
        "[materials.shell]",
        *[f"{k} = {_toml(v)}" for k, v in material.items()],
        "",
        "[[parts]]",
        *[f"{k} = {_toml(v)}" for k, v in part.items()],
        "",
        "[run]",
        f"duration = {_toml(args.duration)}",
        f"timestep_safety = {_toml(args.timestep_safety)}",
        "",
    ])
    args.out.mkdir(parents=True, exist_ok=True)
    scene_path = args.out / f"{args.name}.toml"
    scene_path.write_text(text)
    case = write_scene_case(load_scene(scene_path), args.out)
    types = len({line.split()[1] for line in case.deck.read_text().splitlines() if line.startswith("bond_coeff")})
    print(f"wrote {scene_path}, {case.data} and {case.deck} (run it from {args.out}: lmp -in {case.deck.name})")
    print(f"atoms {len(case.model.positions)}, bonds {len(case.model.bonds)}, bond types {types}, "
          f"time step {case.timestep!r} s ({args.timestep_safety!r} of the estimated critical "
          f"{case.critical_timestep!r} s), {case.steps} steps")
    return 0


def _run(args: argparse.Namespace) -> int:
    from demshell.scene_case import run_scene

    report = run_scene(args.scene, ranks=args.np, out=args.out, progress=not args.no_progress)
    for key in ("nodes", "links", "ranks", "timestep_s", "steps", "wall_time_s", "broken_bonds",
                "energy_residual", "peak_wall_force_N", "wall_travel_m"):
        if key in report:
            print(f"{key:24s} {report[key]}")
    out = args.out or Path("results") / report["scene"]
    print(f"report: {out / 'report.md'}" + (f"; ParaView: {out / report['vtk']}" if "vtk" in report else ""))
    return 0


def _vtk(args: argparse.Namespace) -> int:
    from demshell.vtk import write_vtk_series

    for path in [*args.dumps, args.data, *args.links]:
        if not path.is_file():
            raise ValueError(f"{path}: no such file")
    pvd = write_vtk_series(args.dumps, data=args.data, out=args.out, name=args.name,
                           link_dumps=args.links, timestep=args.timestep)
    print(f"wrote {pvd} ({len(list(args.out.glob(args.name + '_*.vtu')))} frames): open it in ParaView")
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
    except RuntimeError as exc:            # a failed LAMMPS run (LammpsError), the watchdog's stop
        print(f"demshell: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
