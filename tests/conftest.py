"""Shared helpers: LAMMPS runs as subprocesses (``lmp``, ``mpirun -np N lmp``) and
in-process through the ``lammps`` Python module."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from demshell.generate import ALUMINIUM_A6063_T6, ShellModel, plate
from demshell.section import critical_timestep
from demshell.verify import write_case


def make_case(workdir: Path, model: ShellModel, *, name: str = "case", run_block: str = "") -> Path:
    """Data file and deck for `model` in `workdir` (runnable from any folder); returns the deck."""
    return write_case(model, workdir, name=name, run_block=run_block, absolute_data=True)


def small_plate(nx: int = 6, ny: int = 5, dx: float = 1e-3, thickness: float = 0.5e-3) -> ShellModel:
    return plate(nx=nx, ny=ny, dx=dx, thickness=thickness, material=ALUMINIUM_A6063_T6)


def stable_dt(model: ShellModel) -> float:
    return 0.5 * critical_timestep(model)


def wavy_velocity_block(model: ShellModel, *, amplitude: float = 0.1) -> str:
    """Deterministic, rank-independent initial motion: out-of-plane and in-plane waves."""
    lx = float(np.ptp(model.positions[:, 0])) or 1.0
    ly = float(np.ptp(model.positions[:, 1])) or 1.0
    return "\n".join([
        f"variable vx atom {amplitude * 0.3!r}*sin(2*PI*y/{ly!r})",
        f"variable vy atom {amplitude * 0.2!r}*cos(3*PI*x/{lx!r})",
        f"variable vz atom {amplitude!r}*sin(PI*x/{lx!r})*cos(2*PI*y/{ly!r})",
        "velocity all set v_vx v_vy v_vz",
    ]) + "\n"


#: translational, rotational and potential energy, and their sum as v_<name>
def energy_block(name: str = "energy") -> str:
    return ("compute ekin all ke\ncompute erot all erotate/sphere\ncompute epot all pe\n"
            f"variable {name} equal c_ekin+c_erot+c_epot\n")


@pytest.fixture
def lammps_instance():
    """Factory of in-process LAMMPS instances (closed after the test)."""
    from lammps import lammps

    made = []

    def factory():
        lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        made.append(lmp)
        return lmp

    yield factory
    for lmp in made:
        lmp.close()


def rotation_matrix(axis, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def axis_angle_quat(axis, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * axis])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (..., 4) arrays."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


# --- robustness report: tests that call `figure` are tabulated when DEMSHELL_STRESS_REPORT
# names a folder (make test-all, demshell stress): stress.json and stress.md there

_FIGURES = {}


@pytest.fixture
def figure(request):
    """Record this test's headline figure: figure(value, unit, what)."""
    def record(value, unit, what):
        _FIGURES[request.node.nodeid] = {"figure": float(value), "unit": unit, "what": what}
    return record


def pytest_runtest_logreport(report):
    if report.when == "call" and report.nodeid in _FIGURES:
        _FIGURES[report.nodeid]["passed"] = report.passed


def pytest_sessionfinish(session, exitstatus):
    import json
    import os

    folder = os.environ.get("DEMSHELL_STRESS_REPORT")
    if not folder or not _FIGURES:
        return
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    records = [{"test": test, **values} for test, values in sorted(_FIGURES.items())]
    (out / "stress.json").write_text(json.dumps(records, indent=2) + "\n")
    lines = ["| test | figure | unit | what | passed |", "|---|---|---|---|---|"]
    lines += [f"| {r['test']} | {r['figure']:.4g} | {r['unit']} | {r['what']} | "
              f"{'yes' if r.get('passed') else 'no'} |" for r in records]
    (out / "stress.md").write_text("\n".join(lines) + "\n")
