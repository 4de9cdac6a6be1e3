"""Thermo fingerprints of the examples' decks, for before/after comparisons of a change
that must not change results (run both on the same machine and build flags; compare the
files, e.g. with diff or cmp).

    .venv/bin/python tests/reference/thermo_fingerprint.py OUT.txt [--np 1 2] [--as-printed]

Runs, in a temporary folder and unmodified except for the lines named here:

* examples/cantilever_plate/cantilever_static.in (whole run, 81720 steps of 21 atoms),
* examples/plastic_strip/tension.in (whole run, 57981 steps of 11 atoms, to fracture),
* examples/cylinder_impact/cylinder.in, `run 87845` replaced by `run 2000`,
* examples/aircraft_crash/aircraft.in, `run 140993` replaced by `run 3000`,

each on every rank count of --np (default 1 and 2). The decks print 8 to 10 significant
digits (and the cantilever deck's `thermo_modify format` comes before its
`thermo_style`, which resets it), so `thermo_modify format float %.17g` is put before the
`run` line: the thermo table then shows every bit (--as-printed leaves the decks'
formats). The data files are linked from the examples' folders. For each run the script
prints the sha256 of its thermo table lines (the header and the rows of every run, from
the screen output; warnings and other lines are left out) and writes those lines, under
a line `## <name> np=<N> sha256=<digest> lines=<count>`, into OUT.txt.
"""

from __future__ import annotations

import argparse
import hashlib
import re
import sys
import tempfile
import time
from pathlib import Path

from demshell.runner import run_lammps

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"

#: name, deck, steps of the shortened run (None: the deck's own)
DECKS = (
    ("cantilever_static", EXAMPLES / "cantilever_plate" / "cantilever_static.in", None),
    ("tension", EXAMPLES / "plastic_strip" / "tension.in", None),
    ("cylinder", EXAMPLES / "cylinder_impact" / "cylinder.in", 2000),
    ("aircraft", EXAMPLES / "aircraft_crash" / "aircraft.in", 3000),
)

_RUN = re.compile(r"^run\s+(\d+)[ \t]*$", re.MULTILINE)
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^[-+]?(nan|inf)$", re.IGNORECASE)


def shortened_deck(deck: Path, steps: int | None, full_precision: bool) -> str:
    text = deck.read_text()
    runs = _RUN.findall(text)
    if len(runs) != 1:
        raise SystemExit(f"{deck}: expected exactly one 'run N' line, found {len(runs)}")
    line = f"run {steps if steps is not None else runs[0]}"
    if full_precision:
        line = "thermo_modify format float %.17g\n" + line
    return _RUN.sub(line, text)


def thermo_lines(screen: str) -> list[str]:
    """The thermo tables' lines: each header (first word Step) and the rows of numbers
    as wide as it, up to its Loop time line."""
    out, width = [], None
    for line in screen.splitlines():
        words = line.split()
        if width is None:
            if words and words[0] == "Step":
                out.append(line)
                width = len(words)
            continue
        if line.startswith("Loop time"):
            width = None
        elif len(words) == width and all(_NUMBER.match(w) for w in words):
            out.append(line)
    return out


def fingerprint(name: str, deck: Path, steps: int | None, ranks: int, full_precision: bool,
                workdir: Path) -> tuple[str, list[str], float]:
    folder = workdir / f"{name}-np{ranks}"
    folder.mkdir(parents=True)
    for data in deck.parent.glob("*.data"):
        (folder / data.name).symlink_to(data)
    copy = folder / deck.name
    copy.write_text(shortened_deck(deck, steps, full_precision))
    start = time.perf_counter()
    screen = run_lammps(copy, np=ranks, cwd=folder, log=folder / "log.lammps").stdout
    elapsed = time.perf_counter() - start
    lines = thermo_lines(screen)
    if not lines:
        raise SystemExit(f"{name} (np={ranks}): no thermo output")
    digest = hashlib.sha256(("\n".join(lines) + "\n").encode()).hexdigest()
    return digest, lines, elapsed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="file for the digests and thermo lines")
    parser.add_argument("--np", type=int, nargs="+", default=[1, 2], metavar="N",
                        help="MPI rank counts (default 1 2)")
    parser.add_argument("--as-printed", action="store_true",
                        help="keep the decks' thermo formats (no %%.17g)")
    parser.add_argument("--only", nargs="+", choices=[d[0] for d in DECKS],
                        help="run only these decks")
    args = parser.parse_args(argv)
    sections = []
    with tempfile.TemporaryDirectory(prefix="demshell-fingerprint-") as tmp:
        for name, deck, steps in DECKS:
            if args.only and name not in args.only:
                continue
            for ranks in args.np:
                digest, lines, elapsed = fingerprint(name, deck, steps, ranks,
                                                     not args.as_printed, Path(tmp))
                print(f"{digest}  {name} np={ranks} lines={len(lines)} ({elapsed:.1f} s)",
                      flush=True)
                sections.append(f"## {name} np={ranks} sha256={digest} lines={len(lines)}\n"
                                + "\n".join(lines) + "\n")
    args.out.write_text("".join(sections))
    return 0


if __name__ == "__main__":
    sys.exit(main())
