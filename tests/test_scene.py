"""Scene files end to end (short runs): a plate punch and a square tube from their TOML to
the report and the VTK series; MDAnalysis reads data files and dumps; the generated decks
are complete; the energy watchdog and the time-step limits stop bad runs; bad scene
files are refused with a clear message."""

import io
import re
import subprocess
import sys
import warnings
from pathlib import Path

import meshio
import numpy as np
import pytest

from demshell import scene_case
from demshell.runner import LammpsError, run_lammps, venv_bin
from demshell.scene_case import run_scene, write_scene_case
from demshell.scenefile import SceneError, load_scene, parse_scene

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def shortened(path: Path, tmp_path: Path, **changes) -> Path:
    """A copy of an example scene with `changes` (top-level key = TOML line) applied."""
    text = path.read_text()
    for key, value in changes.items():
        text, n = re.subn(rf"(?m)^{key} = .*$", f"{key} = {value}", text)
        assert n == 1, key
    out = tmp_path / path.name
    out.write_text(text)
    return out


@pytest.fixture(scope="module")
def punch(tmp_path_factory):
    """The plate punch example, coarser and 40 us long, run by `demshell run`."""
    tmp = tmp_path_factory.mktemp("punch")
    scene = shortened(EXAMPLES / "plate_punch" / "plate_punch.toml", tmp, nx="11", ny="11", dx="2e-3",
                      duration="40e-6", box="[6e-3, 14e-3, 6e-3, 14e-3, -1.0, 1.0]")
    out = tmp / "results"
    proc = subprocess.run([str(venv_bin() / "demshell"), "run", str(scene), "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_plate_punch_scene_runs_to_a_report(punch):
    out, proc = punch
    import json

    report = json.loads((out / "report.json").read_text())
    for name in ("report.md", "force_displacement.png", "energy.png", "damage_map.png", "shapes.png"):
        assert (out / name).is_file(), name
    assert report["steps"] > 0 and report["simulated_time_s"] == pytest.approx(40e-6, rel=0.02)
    # 20 g at 20 m/s: 4 J in, accounted for to 2 % (the Ludwik law's trapezoidal work and the
    # Poisson coupling's energy tally are the residual's sources)
    assert report["energy_brought_in_J"] == pytest.approx(4.0, rel=1e-12)
    assert abs(report["energy_residual"]) < 0.02
    assert report["peak_wall_force_N"] > 0 and report["wall_travel_m"] > 0
    # outside a terminal the progress is plain lines, no carriage returns
    assert "\r" not in proc.stderr and "% " in proc.stderr and len(proc.stderr.splitlines()) < 40


def test_vtk_series_opens_with_meshio_and_holds_the_fields(punch):
    out, _ = punch
    pvd = out / "vtk" / "plate_punch.pvd"
    files = re.findall(r'file="([^"]+)"', pvd.read_text())
    assert len(files) >= 3
    first, last = (meshio.read(out / "vtk" / f) for f in (files[0], files[-1]))
    assert [c.type for c in last.cells] == ["quad", "line"]
    assert len(last.cells[0].data) == 100 and len(last.cells[1].data) == 220      # 10 x 10 cells, links
    for field in ("displacement", "velocity", "damage", "plastic_strain"):
        assert field in last.point_data, field
    assert set(last.cell_data) >= {"broken", "plastic_strain"}
    assert np.all(first.point_data["displacement"] == 0.0)
    # the punch moved the centre of the plate down; the clamped edges stay
    u = last.point_data["displacement"]
    x = first.points
    centre = np.argmin(np.linalg.norm(x[:, :2] - 10e-3, axis=1))
    edge = np.argmin(np.linalg.norm(x[:, :2], axis=1))
    assert u[centre, 2] < -1e-5 and np.all(u[edge] == 0.0)
    assert np.allclose(last.points, x + u, rtol=0, atol=1e-15)


def test_mdanalysis_universe_has_the_bonds_and_positions(punch):
    out, _ = punch
    from demshell.trajectory import universe
    from demshell.vtk import read_data_file, read_dump

    case = out / "case"
    data = read_data_file(case / "plate_punch.data")
    dumps = sorted(case.glob("shape.*.dump"), key=lambda p: int(p.name.split(".")[1]))
    u = universe(case / "plate_punch.data", dumps)
    assert len(u.atoms) == 121 and len(u.bonds) == 220
    pairs = {tuple(sorted(p)) for p in (u.atoms.ids[u.bonds.indices]).tolist()}
    assert pairs == {tuple(sorted(p)) for p in data.bonds.tolist()}
    assert u.trajectory.n_frames == len(dumps)
    for ts, dump in zip(u.trajectory, dumps):
        frame = read_dump(dump)[0]
        x = np.column_stack([frame.columns[c] for c in "xyz"])
        # LAMMPS's own positions, not shifted by the box's moving lower corner (float32)
        assert np.abs(u.atoms.positions - x).max() < 1e-8
    u0 = universe(case / "plate_punch.data")
    assert np.allclose(u0.atoms.positions, data.positions, atol=1e-9)


def test_square_tube_scene_runs_end_to_end(tmp_path):
    scene = shortened(EXAMPLES / "square_tube" / "square_tube.toml", tmp_path, cell="5e-3", length="30e-3",
                      point="[0.0, 0.0, 30.5e-3]", duration="30e-6", snapshot_interval="10e-6")
    report = run_scene(scene, ranks=1, out=tmp_path / "results", progress=False)
    assert report["nodes"] == 4 * 4 * 7
    assert report["energy_brought_in_J"] == pytest.approx(25.0)
    assert abs(report["energy_residual"]) < 0.06
    assert report["largest_energy_excess_J"] < 0.05 * 25.0
    assert (tmp_path / "results" / "vtk" / "square_tube.pvd").is_file()
    deck = (tmp_path / "results" / "case" / "square_tube.in").read_text()
    assert "pair_style      dem/shell/contact" in deck and "fix             stop all halt" in deck


def test_every_example_scene_writes_its_case(tmp_path):
    for path in sorted(EXAMPLES.glob("*/*.toml")):
        case = write_scene_case(load_scene(path), tmp_path / path.stem)
        assert case.deck.is_file() and case.data.is_file(), path
    # the cylinder scene is the benchmark's case: the same model. Its step is smaller: scene
    # files take half the Gershgorin bound with the Poisson coupling's 1/(1 - nu), the bench
    # 0.85 of LAMMPS' estimate
    from demshell.scenes import CylinderImpact, write_cylinder_case

    bench = write_cylinder_case(CylinderImpact(), tmp_path / "bench")
    scene = write_scene_case(load_scene(EXAMPLES / "cylinder_impact" / "cylinder.toml"), tmp_path / "scene")
    assert len(scene.model.positions) == CylinderImpact().elements == 17 * 156
    assert scene.timestep == 0.5 * scene.critical_timestep < bench.timestep
    assert "dem/shell/timestep 0.85" in bench.deck.read_text()
    coeffs = lambda deck: [line for line in deck.read_text().splitlines() if line.startswith("bond_coeff")]
    assert coeffs(scene.deck) == coeffs(bench.deck)


@pytest.mark.parametrize("shape,options", [
    ("plate", ["--nx", "6", "--ny", "4", "--dx", "1e-3", "--thickness", "5e-4"]),
    ("cylinder", ["--n-around", "12", "--n-along", "5"]),
    ("square_tube", ["--width", "0.02", "--thickness", "0.001", "--length", "0.02", "--cell", "0.005"]),
])
def test_generate_writes_a_runnable_deck(tmp_path, shape, options):
    cli = str(venv_bin() / "demshell")
    proc = subprocess.run([cli, "generate", shape, *options, "--law", "perfect", "--yield-stress", "195e6",
                           "--duration", "2e-7", "--out", str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    deck = (tmp_path / f"{shape}.in").read_text()
    for needle in ("timestep        ", "fix             integrate all nve/dem/shell",
                   "fix             poisson all dem/shell/poisson", "plastic perfect stress 195000000.0",
                   "fix             energy_exceeds_input_by_5pct all halt", "run             "):
        assert needle in deck, needle
    assert load_scene(tmp_path / f"{shape}.toml").parts[0].generator == shape
    result = run_lammps(tmp_path / f"{shape}.in", cwd=tmp_path)
    assert "WARNING" not in result.stdout, result.stdout


def test_generate_reads_a_mesh_file(tmp_path):
    from demshell.generate import ALUMINIUM_A6063_T6, plate

    made = plate(nx=5, ny=4, dx=2.0, thickness=0.5, material=ALUMINIUM_A6063_T6)      # in mm
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        meshio.write(tmp_path / "part.inp", meshio.Mesh(made.positions, [("quad", made.cells)]))
    cli = str(venv_bin() / "demshell")
    proc = subprocess.run([cli, "generate", "mesh", str(tmp_path / "part.inp"), "--thickness", "5e-4",
                           "--out", str(tmp_path / "out"), "--duration", "1e-7"], capture_output=True, text=True)
    assert proc.returncode == 2 and "is the mesh in mm? Pass unit_scale=1e-3" in proc.stderr
    proc = subprocess.run([cli, "generate", "mesh", str(tmp_path / "part.inp"), "--thickness", "5e-4",
                           "--unit-scale", "1e-3", "--out", str(tmp_path / "out"), "--duration", "1e-7"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    run_lammps(tmp_path / "out" / "mesh.in", cwd=tmp_path / "out")


def test_vtk_command_turns_any_dump_into_a_series(punch, tmp_path):
    out, _ = punch
    case = out / "case"
    dumps = sorted(case.glob("shape.*.dump"), key=lambda p: int(p.name.split(".")[1]))
    proc = subprocess.run([str(venv_bin() / "demshell"), "vtk", *map(str, dumps), "--data",
                           str(case / "plate_punch.data"), "--out", str(tmp_path), "--name", "punch"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    mesh = meshio.read(tmp_path / "punch_0000.vtu")
    assert len(mesh.cells[0].data) == 100          # the quads found as the links' 4-cycles


def test_energy_watchdog_stops_a_run_that_makes_energy(tmp_path):
    """A wall 10^4 times stiffer than the bonds, at the bonds' time step: the contact is
    unstable and makes energy. The bond style's estimate includes the wall's stiffness and
    would refuse the step, so the run opts in with timestep_limit = 'warn'; the watchdog
    stops it and says so."""
    text = (EXAMPLES / "plate_punch" / "plate_punch.toml").read_text()
    text = text.replace("box = [7e-3", "stiffness = 1e12\nbox = [7e-3").replace("nx = 21", "nx = 11").replace(
        "ny = 21", "ny = 11").replace("duration = 0.1e-3", "duration = 20e-6\ntimestep_limit = 'warn'")
    scene = parse_scene(text, folder=tmp_path)
    with pytest.raises(LammpsError) as err:
        run_scene(scene, out=tmp_path / "results", progress=False)
    message = str(err.value)
    assert "energy watchdog: the total energy exceeded the energy put in by more than 5 %" in message
    assert "Fix halt condition for fix-id energy_exceeds_input_by_5pct" in message


def test_scene_refuses_a_time_step_above_the_estimate(tmp_path):
    scene = load_scene(EXAMPLES / "plate_punch" / "plate_punch.toml")
    dt = 1.5 * scene_case.critical_timestep(scene_case.scene_model(scene), poisson=True)
    text = scene.source.replace("timestep_safety = 0.5", f"timestep = {dt!r}")
    with pytest.raises(SceneError, match=r"exceeds the estimated critical time step .* \(1.5 of it\).*"
                                         r"timestep_limit = 'warn'"):
        write_scene_case(parse_scene(text), tmp_path)
    warn = parse_scene(text.replace("energy_margin", "timestep_limit = 'warn'\nenergy_margin"))
    case = write_scene_case(warn, tmp_path)
    assert "bond_style      dem/shell timestep_limit warn" in case.deck.read_text()


def test_time_step_above_the_estimate_stops_lammps(tmp_path):
    """1.5 x the estimated critical step in a deck: the bond style stops at setup, naming
    both values (default timestep_limit error)."""
    text = (EXAMPLES / "plate_punch" / "plate_punch.toml").read_text().replace("nx = 21", "nx = 11").replace(
        "ny = 21", "ny = 11").replace("duration = 0.1e-3", "duration = 1e-6")
    case = write_scene_case(parse_scene(text), tmp_path)
    deck = case.deck.read_text()
    dt = 1.5 * case.critical_timestep
    deck = re.sub(r"(?m)^timestep .*$", f"timestep        {dt!r}", deck)
    case.deck.write_text(deck)
    with pytest.raises(LammpsError) as err:
        run_lammps(case.deck, cwd=tmp_path)
    line = err.value.error_line
    assert "exceeds the estimated critical time step" in line
    assert f"{dt:.6g}"[:5] in line and f"{case.critical_timestep:.6g}"[:5] in line


GOOD = (EXAMPLES / "plate_punch" / "plate_punch.toml").read_text()


def edit(old, new):
    assert old in GOOD, old
    return GOOD.replace(old, new, 1)


BAD_SCENES = {
    "not TOML": ("name = ", "scene file is not valid TOML"),
    "unknown top-level key": (edit("poisson = true", "poisson = true\nposson = false"),
                              "unknown key(s) ['posson']"),
    "unknown part key": (edit('nx = 21', 'nx = 21\nnz = 3'), "unknown key(s) ['parts[0].nz']"),
    "no parts": (GOOD.split("[[parts]]")[0], "the scene needs at least one [[parts]] table"),
    "unknown generator": (edit('generator = "plate"', 'generator = "disc"'),
                          "parts[0].generator = 'disc' must be one of ['plate', 'cylinder', 'square_tube'"),
    "unknown material": (edit('material = "al"', 'material = "steel"'),
                         "parts[0].material = 'steel' is not a material: define it in [materials.NAME]"),
    "unknown law": (edit('law = "ludwik"', 'law = "johnson_cook"'),
                    "materials.al.law = 'johnson_cook' must be one of ['elastic', 'perfect', 'ludwik']"),
    "unknown twist": (edit('law = "ludwik"', 'law = "ludwik"\ntwist = "stiff"'),
                      "materials.al.twist = 'stiff' must be one of ['elastic', 'plastic']"),
    "fracture below yield": (edit("fracture = 0.15", "fracture = 0.001"),
                             "materials.al: fracture = 0.001 must exceed the yield strain"),
    "negative thickness": (edit("thickness = 0.5e-3", "thickness = -0.5e-3"),
                           "parts[0].thickness = -0.0005 must be a finite number > 0 (m)"),
    "thickness above the spacing": (edit("thickness = 0.5e-3", "thickness = 2e-3"),
                                    "parts.plate: thickness 0.002 m exceeds the node spacing 0.001 m"),
    "support naming no group": (edit('nodes = "plate.left"', 'nodes = "plate.lft"'),
                                "supports[0]: nodes = 'plate.lft' names no group; the model has"),
    "support box holding no node": (edit('nodes = "plate.left"', "box = [1, 2, 1, 2, 1, 2]"),
                                    "supports[0]: box [1.0, 2.0, 1.0, 2.0, 1.0, 2.0] holds no node"),
    "bad support fix": (edit('fix = "clamped"', 'fix = "welded"'),
                        "supports[0].fix = 'welded' must be 'clamped', 'pinned' or a list"),
    "velocity of a fixed wall": (edit("mass = 0.02", ""), "impactor.velocity needs impactor.mass"),
    "zero wall normal": (edit("normal = [0.0, 0.0, -1.0]", "normal = [0.0, 0.0, 0.0]"),
                         "impactor.normal = [0.0, 0.0, 0.0] must be a non-zero vector"),
    "wall point of two numbers": (edit("point = [0.0, 0.0, 0.25e-3]", "point = [0.0, 0.25e-3]"),
                                  "impactor.point = [0.0, 0.00025] must be a list of 3 finite numbers"),
    "safety above one": (edit("timestep_safety = 0.5", "timestep_safety = 1.5"),
                         "run.timestep_safety = 1.5 must be <= 1"),
    "wall_stops without a moving wall": (edit("mass = 0.02", "").replace("velocity = 20.0", "")
                                         .replace("[run]", "[run]\nstop = 'wall_stops'"),
                                         "run.stop = 'wall_stops' needs an [impactor] with a mass"),
    "mesh part without file": (edit('generator = "plate"', 'generator = "mesh"'),
                               "parts[0].file is missing: a mesh part names its mesh file"),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
def test_bad_scene_is_refused_with_a_clear_message(tmp_path, case):
    text, message = BAD_SCENES[case]
    with pytest.raises(SceneError) as err:
        write_scene_case(parse_scene(text, folder=tmp_path), tmp_path)
    assert message in str(err.value)


def test_scene_twist_plastic_reaches_the_deck(tmp_path):
    case = write_scene_case(parse_scene(edit('law = "ludwik"', 'law = "ludwik"\ntwist = "plastic"'),
                                        folder=tmp_path), tmp_path)
    assert re.search(r"(?m)^bond_coeff .* plastic ludwik .* twist plastic fracture 0.15$", case.deck.read_text())
    plain = write_scene_case(parse_scene(GOOD, folder=tmp_path), tmp_path / "plain")
    assert "twist" not in plain.deck.read_text()


def test_generate_refuses_a_thickness_above_the_spacing(tmp_path):
    proc = subprocess.run([str(venv_bin() / "demshell"), "generate", "plate", "--nx", "5", "--ny", "4",
                           "--dx", "1e-3", "--thickness", "2e-3", "--out", str(tmp_path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "--thickness 0.002 exceeds the node spacing 0.001" in proc.stderr


def test_data_file_says_how_to_read_its_normals(tmp_path):
    from demshell.generate import ALUMINIUM_A6063_T6, plate, write_data

    write_data(plate(nx=3, ny=2, dx=1e-3, thickness=5e-4, material=ALUMINIUM_A6063_T6), tmp_path / "p.data")
    first = (tmp_path / "p.data").read_text().splitlines()[0]
    assert "fix normals all property/atom d2_normal 3 ghost yes" in first
    assert "read_data FILE fix normals NULL Normals" in first


def test_plain_progress_prints_a_line_every_few_percent(capsys):
    from demshell.runner import _PlainProgress

    with _PlainProgress(total=10.0) as bar:
        for _ in range(1000):
            bar.update(0.01)
    err = capsys.readouterr().err
    assert "\r" not in err and 15 <= len(err.splitlines()) <= 22
