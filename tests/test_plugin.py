"""The installed package makes dem/shell available to lmp, mpirun lmp and the lammps
module with no plugin load line."""

import subprocess
import sys

import pytest

from demshell.runner import run_lammps, venv_bin


@pytest.fixture
def probe(tmp_path):
    deck = tmp_path / "probe.in"
    deck.write_text("plugin list\ninfo communication\n")
    return deck


def test_lmp_loads_the_plugin(probe, tmp_path):
    out = run_lammps(probe, cwd=tmp_path).stdout
    assert "Loaded 1 plugins from" in out
    assert "bond style plugin dem/shell" in out
    assert "compiled for LAMMPS version" not in out  # version string matches


@pytest.mark.mpi
def test_mpirun_lmp_loads_the_plugin(probe, tmp_path):
    out = run_lammps(probe, np=2, cwd=tmp_path).stdout
    assert "bond style plugin dem/shell" in out
    assert "Nprocs = 2," in out


def test_python_module_finds_the_style_without_ld_library_path():
    code = ("from lammps import lammps\n"
            "lmp = lammps(cmdargs=['-log', 'none', '-screen', 'none'])\n"
            "print(lmp.has_style('bond', 'dem/shell'))\n")
    env = {"PATH": str(venv_bin()), "HOME": "/tmp"}
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "True"
