"""The README's "Your own structure" walk-through, run verbatim: its fenced shell
commands in a temporary folder (the repository's .venv/bin and examples/ given as
absolute paths, one MPI rank), then the files it promises are checked."""

import json
import re
import shlex
import subprocess
from pathlib import Path

import pytest

from demshell.runner import venv_bin

ROOT = Path(__file__).resolve().parents[1]


def walkthrough_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Your own structure", 1)[1].split("\n## ", 1)[0]
    commands, fence = [], None              # untagged fenced blocks hold shell commands
    for line in section.splitlines():
        if line.startswith("```"):
            fence = None if fence is not None else line[3:].strip()
        elif fence == "" and line.strip():
            commands.append(line.strip())
    assert commands, "no commands in the walk-through"
    return commands


def test_readme_walkthrough_runs_verbatim(tmp_path):
    commands = walkthrough_commands()
    assert any(c.startswith(".venv/bin/demshell run") for c in commands)
    for command in commands:
        command = command.split("#")[0].strip()
        args = shlex.split(command)
        args = [str(venv_bin() / a[len(".venv/bin/"):]) if a.startswith(".venv/bin/") else
                str(ROOT / a) if a.startswith("examples/") else a for a in args]
        if args[0].endswith("/demshell") and "run" in args:
            args = [a if a != "2" or args[args.index(a) - 1] != "--np" else "1" for a in args]
        proc = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, f"{command}:\n{proc.stderr}"
    out = tmp_path / "results" / "panel"
    report = json.loads((out / "report.json").read_text())
    assert report["nodes"] == 231 and report["steps"] > 0
    for name in ("report.md", "force_displacement.png", "energy.png", "damage_map.png", "shapes.png",
                 "vtk/panel.pvd", "case/panel.in", "check/mesh.in"):
        assert (out / name).exists() or (tmp_path / name).exists(), name


def test_readme_unit_message_is_what_the_reader_says(tmp_path):
    """The README quotes the refusal of the panel mesh without --unit-scale."""
    proc = subprocess.run([str(venv_bin() / "demshell"), "generate", "mesh",
                           str(ROOT / "examples/own_structure/panel.inp"), "--thickness", "0.8e-3",
                           "--out", str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 2
    readme = (ROOT / "README.md").read_text()
    quoted = re.search(r"\*(the median\s+element edge .*?Pass\s+unit_scale=1e-3)\*", readme)
    assert quoted, "README's quote changed"
    assert " ".join(quoted.group(1).split()) in proc.stderr, proc.stderr
