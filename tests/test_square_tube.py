"""The square-tube bench: its lobe finder, fold grouping, references, case checks and a
quick end-to-end run (demshell bench square-tube --quick)."""

import json
import math
import subprocess

import numpy as np
import pytest

from demshell.impact_square import (CONVERGENCE_MESHES, SquareTubeImpact, square_crush_theory, square_folds,
                                    square_tube_mesh_summary)
from demshell.lobes import find_lobes
from demshell.runner import venv_bin


def test_lobes_are_peaks_of_enough_prominence():
    z = np.linspace(0.0, 60e-3, 61)
    bump = lambda centre, height: height * np.exp(-((z - centre) / 2e-3) ** 2)
    w = bump(50e-3, 2e-3) - bump(40e-3, 1.5e-3) + bump(30e-3, 0.2e-3) + 1e-5 * np.sin(z * 3e3)
    outward = find_lobes(z, w, prominence=0.5e-3)
    assert [round(c * 1e3) for c, _ in outward] == [50]          # the 0.2 mm ripple is no lobe
    signed = find_lobes(z, w, prominence=0.5e-3, signed=True)
    assert [(round(c * 1e3), a > 0) for c, a in signed] == [(40, False), (50, True)]
    assert signed[1][1] == pytest.approx(2e-3, abs=2e-5)       # the peak with its ripple


def test_a_plateau_counts_once_at_its_middle():
    z = np.arange(10.0)
    w = np.array([0, 0, 1, 2, 2, 2, 1, 0, 0, 0.0])
    assert find_lobes(z, w, prominence=1.0) == [(4.0, 2.0)]


@pytest.mark.parametrize("z0, w, prominence, message", [
    (np.zeros(3), np.zeros(4), 1.0, "z0 and w must be 1-D of one length"),
    (np.zeros(3), np.zeros(3), 0.0, "prominence = 0.0 must be > 0"),
])
def test_lobe_finder_refuses_bad_input(z0, w, prominence, message):
    with pytest.raises(ValueError, match=message):
        find_lobes(z0, w, prominence=prominence)


def test_lobes_of_the_four_faces_at_one_height_are_one_fold():
    z = np.linspace(0.0, 60e-3, 121)
    bump = lambda centre, height: height * np.exp(-((z - centre) / 2e-3) ** 2)
    # the symmetric mode: +-x out where +-y go in, and the other way round a fold lower
    profiles = np.array([bump(55e-3, 1e-3) - bump(45e-3, 1e-3), -bump(55.5e-3, 1e-3) + bump(45e-3, 1e-3),
                         bump(54.5e-3, 1e-3) - bump(45e-3, 1e-3), -bump(55e-3, 1e-3) + bump(45.5e-3, 1e-3)])
    folds = square_folds(z, profiles, prominence=0.5e-3, merge=2.5e-3)
    assert folds.folds == 2
    assert folds.signs == ["+-+-", "-+-+"]
    assert folds.centres[0] == pytest.approx(55e-3, abs=0.3e-3)
    assert folds.half_length == pytest.approx(5e-3, abs=0.3e-3)


def test_references_are_the_closed_forms():
    """Wierzbicki-Abramowicz 9.56 sigma0 t^(5/3) b^(1/3), Abramowicz-Jones 13.06, and the
    half fold length 0.99 t^(1/3) b^(2/3)."""
    t, b, s = 0.5e-3, 19.5e-3, 236e6
    ref = square_crush_theory(width=b, thickness=t, flow_stress=s)
    assert ref["wierzbicki_abramowicz_N"] == pytest.approx(9.56 * s * t ** (5 / 3) * b ** (1 / 3))
    assert ref["abramowicz_jones_N"] == pytest.approx(13.06 / 9.56 * ref["wierzbicki_abramowicz_N"])
    assert ref["half_fold_length_mm"] == pytest.approx(0.99 * t ** (1 / 3) * b ** (2 / 3) * 1e3)
    case = SquareTubeImpact()
    assert case.proof_stress == pytest.approx(195e6 + 142e6 * 0.002**0.2)
    assert case.mean_flow_stress == pytest.approx(195e6 + 142e6 * 0.2**0.2 / 1.2)


@pytest.mark.parametrize("options, message", [
    ({"cell": 0.0}, "cell = 0.0 must be finite and > 0"),
    ({"cell_along": -1e-3}, "cell_along = -0.001 must be finite and > 0"),
    ({"trigger": -1.0}, "trigger = -1.0 must be finite and >= 0"),
    ({"law": "perfect"}, "law = 'perfect': expected 'ludwik' or 'j2'"),
    ({"poisson_weights": "3d"}, "poisson_weights = '3d': expected None, 'tangent' or 'chord'"),
    ({"poisson_transverse": "median"}, "poisson_transverse = 'median': expected None, 'mean' or 'symmetric'"),
    ({"timestep": 1e-7, "timestep_fraction": 0.85}, "give timestep or timestep_fraction, not both"),
    ({"timestep_fraction": -0.5}, "timestep_fraction = -0.5 must be finite and > 0"),
])
def test_square_tube_case_refuses_bad_input(options, message):
    with pytest.raises(ValueError, match=message):
        SquareTubeImpact(**options)


def test_mesh_summary_extrapolates_the_folding_meshes(tmp_path):
    """The study's summary: Richardson over the three finest folding meshes of the uniform
    series (F = 4300 N + 300 N (d / mm)^2 gives back 4300 N and order 2), ratios to the
    references of the report, a mesh without folds left out, both files written."""
    def row(along, force, folds=4):
        return {"mesh": f"{along * 1e3:g}mm", "ring_spacing_mm": [along * 1e3], "nodes": 1, "cells_across": 1,
                "cells_along": 1, "cells_per_half_fold": 1.0, "folds": folds, "fold_centres_mm": [50.0],
                "progressive": True, "half_fold_length_mm": 5.0, "mean_force_N": force, "peak_force_N": force,
                "crush_mm": 15.0, "energy_residual": 1e-6, "wall_time_s": 1.0}

    stopped = {"mesh": "3mm", "ring_spacing_mm": [3.0], "folds": 0,
               "failed": "ERROR on proc 0: bond_style dem/shell: the bond between atoms 1 and 2 has turned"}
    rows = [stopped, row(4e-3, 9000.0, folds=0)] + [row(along, 4300.0 + 300.0 * (along * 1e3) ** 2)
                                                    for along, _ in CONVERGENCE_MESHES]
    case = SquareTubeImpact()
    summary = square_tube_mesh_summary(rows, case=case, out=tmp_path)
    ex = summary["extrapolation"]
    assert ex["method"] == "richardson" and ex["order"] == pytest.approx(2.0, abs=1e-6)
    assert ex["value_N"] == pytest.approx(4300.0, abs=1e-6) and not {"3mm", "4mm"} & set(ex["meshes"])
    assert ex["used"] == ["1mm", "0.7mm", "0.5mm"]    # uncertainty 1.25 x (4375 - 4300) N
    reference = case.theory(case.mean_flow_stress)["abramowicz_jones_N"]
    assert summary["over_abramowicz_jones_mean_flow_stress"] == pytest.approx(4300.0 / reference)
    assert summary["within_30_percent_of_range"] is False    # 1.3 x 2613 N at the proof stress
    assert json.loads((tmp_path / "mesh_study.json").read_text())["extrapolation"]["value_N"] == pytest.approx(4300.0)
    text = (tmp_path / "mesh_study.md").read_text()
    assert "Converged mean force 4300 +- 94 N (Richardson, observed order 2.00" in text
    assert "| 3mm | stopped: ERROR on proc 0: bond_style dem/shell: the bond between atoms 1 and 2" in text


def test_mesh_study_records_a_mesh_that_stops(tmp_path, monkeypatch):
    """A mesh whose run stops with a LAMMPS error is a row that says so, not the end of
    the study."""
    from demshell import impact_square
    from demshell.runner import LammpsError

    def stops(case, **_):
        raise LammpsError("LAMMPS run failed", returncode=1, stdout="", stderr="",
                          error_line="ERROR on proc 0: bond_style dem/shell: turned by more than 4 pi/3")

    monkeypatch.setattr(impact_square, "run_square_tube", stops)
    summary = impact_square.square_tube_mesh_study(((2e-3, 2e-3),), out=tmp_path, progress=False)
    assert summary["rows"] == [{"mesh": "2x2mm", "ring_spacing_mm": [2.0], "folds": 0,
                                "failed": "ERROR on proc 0: bond_style dem/shell: turned by more than 4 pi/3"}]
    assert "stopped: ERROR on proc 0" in (tmp_path / "mesh_study.md").read_text()


def test_quick_bench_writes_its_report(tmp_path):
    out = tmp_path / "square"
    proc = subprocess.run([str(venv_bin() / "demshell"), "bench", "square-tube", "--quick", "--np", "1",
                           "--width-layers", "3", "--timestep-fraction", "0.85", "--out", str(out),
                           "--no-progress"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / "report.json").read_text())
    assert report["nodes"] == 140 and report["case_parameters"]["width_layers"] == 3
    assert "width_layers 3" in (out / "case" / "square_tube.in").read_text()
    assert report["mean_force_N"] > 0 and abs(report["energy_residual"]) < 0.05
    # the share of the impact the bonds still hold elastically, in the report and its text
    fraction = report["energy_J"]["elastic"] / report["initial_kinetic_J"]
    assert 0 < report["stored_elastic_fraction"] == pytest.approx(fraction, rel=1e-12)
    assert f"Elastic energy left in the bonds: {fraction:.1%}" in (out / "report.md").read_text()
    assert set(report["lobes_per_face"]) == {"+x", "+y", "-x", "-y"}
    assert math.isfinite(report["theory"]["abramowicz_jones_N"])
    # the crush's own cost, from LAMMPS' timing breakdown: its steps, and shares of a loop
    cost = report["cost"]
    assert cost["steps"] == report["steps"] and cost["ranks"] == 1 and cost["ns_per_bond_step"] > 0
    assert 0 < cost["bond_share"] < 1 and cost["bond_share"] + cost["comm_share"] + cost["modify_share"] <= 1
    assert f"Cost (LAMMPS' timing breakdown): {cost['ns_per_bond_step']:.0f} ns per bond-step" in (
        out / "report.md").read_text()
    for name in ("report.md", "force_displacement.png", "energy.png", "shapes.png", "fold_profile.png"):
        assert (out / name).exists(), name


@pytest.mark.parametrize("argv, message", [
    (["bench", "square-tube", "--self-contact", "--no-self-contact"],
     "give --self-contact or --no-self-contact, not both"),
    (["bench", "cylinder", "--no-self-contact"], "--no-self-contact is an option of the square-tube scene"),
])
def test_bench_refuses_contradictory_contact_options(argv, message, capsys):
    from demshell.cli import main

    assert main(argv) == 2
    assert message in capsys.readouterr().err
