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

    perf = commands.add_parser("perf", help="cost per bond-step beside bpm/rotational and harmonic")
    perf.add_argument("--quick", action="store_true", help="smaller lattice, fewer steps")
    perf.add_argument("--n", type=int, help="nodes per side of the square plate (default 100)")
    perf.add_argument("--np", type=int, default=1, help="MPI ranks (default 1)")
    perf.add_argument("--repeats", type=int, default=3, help="alternating repetitions (default 3)")
    perf.add_argument("--out", type=Path, default=Path("results/perf"), help="output folder")
    perf.set_defaults(func=_perf)
    return parser


def _perf(args: argparse.Namespace) -> int:
    from demshell.perf import measure_bond_cost, write_report

    n = args.n or (50 if args.quick else 100)
    steps = 200 if args.quick else 500
    records = measure_bond_cost(workdir=args.out / "runs", n=n, steps=steps,
                                repeats=args.repeats, ranks=args.np)
    write_report(records, args.out / "perf.json")
    for r in records:
        label = f"{r.style}:{r.mode}" + ("+poisson" if r.poisson else "")
        print(f"{label:28s} {r.particles:8d} particles {r.ranks} rank(s): "
              f"{r.ns_per_bond_step:8.1f} ns/bond-step (spread {r.ns_spread[0]:.1f}-"
              f"{r.ns_spread[1]:.1f}), {r.particle_steps_per_s:.3g} particle-steps/s, "
              f"x{r.ratio_to_bpm:.3f} of bpm/rotational")
    print(f"wrote {args.out / 'perf.json'}")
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
    widths = ", ".join(f"{t}:{w!r}" for t, w in info["bond_types"])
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
