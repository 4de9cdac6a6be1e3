"""Cantilever strip and plate with dem/shell, compared with beam and plate theory.

Runs the verification cases of ``demshell.verify`` (static tip deflection of a narrow
strip and of a wide plate, first bending frequency, axial wave speed, plate twist) and
prints each measured figure beside its closed-form value. ``make demo`` runs it.

    python examples/cantilever_plate/run.py [--np 2] [--out results/cantilever_plate]
"""

import argparse
from pathlib import Path

from demshell import verify


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--np", type=int, default=1, help="MPI ranks")
    parser.add_argument("--out", type=Path, default=Path("results/cantilever_plate"))
    args = parser.parse_args()

    cases = [
        ("narrow strip, static", lambda w: verify.cantilever_static(workdir=w, ranks=args.np)),
        ("wide plate, static", lambda w: verify.cantilever_static(
            workdir=w, ny=11, width=10e-3, ranks=args.np)),
        ("narrow strip, vibration", lambda w: verify.cantilever_frequency(workdir=w, ranks=args.np)),
        ("strip, axial wave", lambda w: verify.axial_wave_speed(workdir=w, ranks=args.np)),
        ("square plate, twist", lambda w: verify.plate_twist(workdir=w, ranks=args.np)),
    ]
    for label, run in cases:
        result = run(args.out / label.replace(", ", "_").replace(" ", "_"))
        print(f"{label:26s} {result}")
        if label.startswith("wide"):
            wide = result.details["wide_theory"]
            print(f"{'':26s} plate theory with (1-nu^2): {wide:.6g} m; measured/plate theory "
                  f"= {result.measured / wide:.4f} (Poisson coupling is fix dem/shell/poisson's)")


if __name__ == "__main__":
    main()
