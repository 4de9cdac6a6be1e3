"""Rewrite the frozen references tests/reference/<case>.json from the current build.

    .venv/bin/python tests/reference/regenerate.py [CASE ...] [--variants]

Runs each case's reference deck (serial, newton_bond off) and writes its JSON. With
--variants it also runs every variant that tests/test_reference.py checks (2 ranks,
newton_bond on, restart continuation, write_data round trip) and prints their largest
deviations from the new reference, in units of each quantity's largest magnitude, next
to the epsilon the test allows: the figures the epsilons were chosen from.

Regenerate only for an intended change of the results, and review the diff.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import cases

VARIANTS = ("2 ranks", "newton on", "restart", "write_data")


def run_variant(case, variant, folder: Path) -> list[dict]:
    """The results of one variant's runs (the restart variant has two: the first part,
    written before the continuation, and the continuation)."""
    if variant == "2 ranks":
        return [cases.run(case, folder, ranks=2)]
    if variant == "newton on":
        return [cases.run(case, folder, ranks=2, newton="on on")]
    first = cases.run(case, folder, mode="first")
    if variant == "restart":
        return [first, cases.run(case, folder, mode="continue")]
    return [cases.run(case, folder, mode="roundtrip")]


def variants_of(case) -> tuple[str, ...]:
    return tuple(v for v in VARIANTS if not (v == "newton on" and case.newton_bond_off_only))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", help=f"cases (default all: {', '.join(cases.CASES)})")
    parser.add_argument("--variants", action="store_true",
                        help="also run the tested variants and print their deviations")
    args = parser.parse_args(argv)
    names = args.cases or list(cases.CASES)
    unknown = [n for n in names if n not in cases.CASES]
    if unknown:
        parser.error(f"unknown case(s) {unknown}; known: {list(cases.CASES)}")
    with tempfile.TemporaryDirectory(prefix="demshell-reference-") as tmp:
        tmp = Path(tmp)
        for name in names:
            case = cases.CASES[name]
            folder = tmp / name
            result = cases.run(case, folder / "reference")
            reference = cases.make_reference(case, result, folder / "reference")
            cases.write_reference(reference, cases.reference_path(case))
            bonds = {k: v["bonds"] for k, v in result["checkpoints"].items()}
            print(f"{name}: wrote {cases.reference_path(case).relative_to(cases.REPO)} "
                  f"(bonds per checkpoint {bonds})")
            if not args.variants:
                continue
            for variant in variants_of(case):
                for result in run_variant(case, variant, folder / variant.replace(" ", "_")):
                    for checkpoint, row in cases.deviations(result, reference).items():
                        epsilon = reference["tolerance"]["epsilon"][checkpoint]
                        figures = "  ".join(f"{key} {row[key]:.2e}/{epsilon[key]:.0e}"
                                            for key in ("energy", "virial", "forces", "torques"))
                        flag = "" if not cases.failures(
                            {"checkpoints": {checkpoint: result["checkpoints"][checkpoint]}},
                            reference) else "  FAIL"
                        print(f"  {variant:10s} {checkpoint:8s} {figures}{flag}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
