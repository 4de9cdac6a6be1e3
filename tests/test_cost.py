"""The benchmark tooling of ``demshell perf``: records, normalisation, peer mapping, Pareto."""

from __future__ import annotations

import json
import math

import pytest

from demshell import cost, cost_accuracy, theory, verify
from demshell.generate import ALUMINIUM_A6063_T6, plate
from demshell.runner import scene_cost, timing_breakdown, timing_figures
from demshell.section import bond_stiffness

#: fields every perf.json record carries (the issue's list and the others)
PERF_FIELDS = {"style": str, "mode": str, "poisson": bool, "label": str, "particles": int,
               "bonds": int, "ranks": int, "steps": int, "repeats": int,
               "ns_per_bond_step": float, "ns_spread": list, "particle_steps_per_s": float,
               "particle_steps_spread": list, "plugin": str, "integrator_share": float,
               "peak_rss_bytes": int, "memory_per_particle_bytes": float}


@pytest.mark.mpi
def test_perf_records_and_report(tmp_path):
    variants = (cost.Variant("dem/shell"), cost.Variant("bpm/rotational"),
                cost.Variant("harmonic"))
    records = cost.measure(workdir=tmp_path / "runs", sizes=(16,), ranks=(1, 2), repeats=2,
                           variants=variants, particle_steps=20_000, progress=False)
    assert [(r.label, r.ranks) for r in records] == [
        (v.label, n) for n in (1, 2) for v in variants]
    cost.write_perf_report(records, tmp_path / "out")
    rows = json.loads((tmp_path / "out" / "perf.json").read_text())
    assert len(rows) == len(records)
    for row in rows:
        for key, kind in PERF_FIELDS.items():
            assert isinstance(row[key], kind), (key, row[key])
        assert row["particles"] == 256 and row["bonds"] == 2 * 16 * 15
        assert row["steps"] == cost.steps_for(256, particle_steps=20_000) == 78
        low, high = row["ns_spread"]
        assert low <= row["ns_per_bond_step"] <= high and low > 0
        assert 0 < row["integrator_share"] < 1
        assert row["peak_rss_bytes"] > 10e6 * row["ranks"]    # binary and libraries, per rank
        assert isinstance(row["ratio_to_bpm"], float)
        if row["style"] == "bpm/rotational":
            assert row["ratio_to_bpm"] == row["whole_step_ratio_to_bpm"] == 1.0
    assert (tmp_path / "out" / "perf.png").stat().st_size > 0
    table = (tmp_path / "out" / "perf.md").read_text()
    assert "| dem/shell:elastic | 256 | 2 |" in table and "speed-up" in table
    assert row["plugin"].startswith("demshellplugin.so sha256 ") and row["plugin"] in table


@pytest.mark.mpi
def test_flow_variants_yield_every_step(tmp_path):
    """The flow motion keeps every bond of the plate yielding, in every law, on 1 and 2
    ranks; the timed run is the flow deck's last but one."""
    variants = (cost.Variant("dem/shell", "perfect", keywords=cost.PERFECT, motion="flow"),
                cost.Variant("dem/shell", "ludwik5", poisson=True, keywords=cost.LUDWIK5,
                             motion="flow"),
                cost.Variant("dem/shell", "ludwik9-twist", keywords=cost.LUDWIK9_TWIST,
                             motion="twist flow"),
                cost.Variant("bpm/rotational"))
    records = cost.measure(workdir=tmp_path / "runs", sizes=(16,), ranks=(1, 2), repeats=1,
                           variants=variants, particle_steps=5_000, progress=False)
    for r in records:
        if r.motion != "elastic":
            assert r.yielding_fraction == 1.0, r
            assert r.label.endswith(" flow") and r.steps == cost.steps_for(256, particle_steps=5_000)
        else:
            assert r.yielding_fraction is None
        # every bond's twist points yield too in the twist flow (their moment's tangent
        # below its secant), and no twist is asked of the others
        assert r.twist_yielding_fraction == (1.0 if r.motion == "twist flow" else None), r
    cost.write_perf_report(records, tmp_path / "out")
    table = (tmp_path / "out" / "perf.md").read_text()
    assert "| dem/shell:perfect flow | 256 | 1 |" in table
    assert "| dem/shell:ludwik9-twist twist flow | 256 | 2 |" in table and "100.0 %, twist 100.0 % |" in table


def test_twist_yielding_fraction_reads_the_tangent(tmp_path):
    """A bond counts as yielding in twist when its moment grew by less than its secant
    stiffness times the increment: elastic bonds (tangent = secant) do not count."""
    head = "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ENTRIES c_yieldstate[1] c_yieldstate[2] c_yieldstate[3]\n"
    frames = [head.format(0) + "0.1 0.01 5.0\n0.1 0.02 9.0\n",
              head.format(1) + "0.2 0.011 5.5\n0.2 0.021 9.2\n"]
    path = tmp_path / "check.dump"
    path.write_text("".join(frames))
    # bond 1: 0.5 / 0.001 = 500 = its secant 5 / 0.01 (elastic); bond 2: 200 < 450 (yields)
    assert cost.twist_yielding_fraction(path) == 0.5
    assert cost.yielding_fraction(path) == 1.0
    with pytest.raises(ValueError, match="no twist"):
        path.write_text(frames[0].replace("0.01 5.0", "0.0 0.0") + frames[1])
        cost.twist_yielding_fraction(path)


#: a timing table as LAMMPS prints it (2 ranks)
LOG = """\
Loop time of 0.5 on 2 procs for 200 steps with 1000 atoms

MPI task timing breakdown:
Section |  min time  |  avg time  |  max time  |%varavg| %total
---------------------------------------------------------------
Pair    | 0          | 0          | 0          |   0.0 |  0.00
Bond    | 0.15       | 0.2        | 0.25       |   0.0 | 40.00
Neigh   | 0          | 0          | 0          |   0.0 |  0.00
Comm    | 0.05       | 0.05       | 0.05       |   0.0 | 10.00
Output  | 0          | 0          | 0          |   0.0 |  0.00
Modify  | 0.1        | 0.125      | 0.15       |   0.0 | 25.00
Other   |            | 0.125      |            |       | 25.00

Nlocal:            500 ave         500 max         500 min
"""


def test_ns_normalisation_against_the_timing_breakdown():
    f = timing_figures(LOG, bonds=1980, particles=1000, steps=200, ranks=2)
    # Bond's average over ranks, times the ranks: core time per bond evaluation
    assert f["ns_per_bond_step"] == pytest.approx(0.2 * 2 / (1980 * 200) * 1e9, rel=1e-15)
    assert f["particle_steps_per_s"] == pytest.approx(1000 * 200 / 0.5, rel=1e-15)
    assert f["integrator_share"] == pytest.approx(0.125 / 0.5, rel=1e-15)
    assert timing_figures(LOG, bonds=1980, particles=1000, steps=200, ranks=2,
                               run=-1) == f
    with pytest.raises(ValueError, match="200 steps on 2 procs, expected 100 steps on 2"):
        timing_figures(LOG, bonds=1980, particles=1000, steps=100, ranks=2)
    with pytest.raises(ValueError, match="no 'Loop time'"):
        timing_figures("nothing", bonds=1, particles=1, steps=1, ranks=1)


def test_scene_cost_sums_every_run_of_the_log():
    log = "  1980 bonds\n" + LOG + "\n" + LOG
    c = scene_cost(log, particles=1000)
    # two runs of 200 steps: Bond 0.4 s averaged over ranks, loop 1 s
    assert c["steps"] == 400 and c["ranks"] == 2 and c["loop_time_s"] == pytest.approx(1.0, rel=1e-15)
    assert c["ns_per_bond_step"] == pytest.approx(0.4 * 2 / (1980 * 400) * 1e9, rel=1e-15)
    assert c["ns_per_particle_step"] == pytest.approx(1.0 * 2 / (1000 * 400) * 1e9, rel=1e-15)
    assert c["particle_steps_per_s"] == pytest.approx(1000 * 400 / 1.0, rel=1e-15)
    assert c["bond_rank_spread"] == pytest.approx((0.5 - 0.3) / 0.4, rel=1e-14)
    assert c["bond_share"] == pytest.approx(0.4, rel=1e-15)
    assert c["comm_share"] == pytest.approx(0.1, rel=1e-15)
    assert c["modify_share"] == pytest.approx(0.25, rel=1e-15)
    with pytest.raises(ValueError, match="no 'Loop time' line, timing breakdown or bond count"):
        scene_cost(LOG, particles=1000)
    with pytest.raises(ValueError, match="statistic = 'median'"):
        timing_breakdown(LOG, statistic="median")


def test_peak_rss_lines_are_summed_even_when_run_together():
    text = "\ndemshell-peak-rss-kib 11 1000demshell-peak-rss-kib 12 3000\nother\n"
    assert cost.peak_rss_bytes(text, ranks=2) == 4000 * 1024
    with pytest.raises(ValueError, match="found 2 peak-RSS lines for 1 rank"):
        cost.peak_rss_bytes(text, ranks=1)


def test_bpm_constants_are_dem_shell_springs_per_bond_type():
    model = plate(nx=4, ny=3, dx=2e-3, thickness=0.5e-3, material=ALUMINIUM_A6063_T6)
    block = cost.peer_bond_block("bpm/rotational", model)
    coeffs = [line.split()[1:] for line in block.splitlines() if line.startswith("bond_coeff")]
    assert [c[0] for c in coeffs] == ["1", "2"]          # edge (half width) and interior
    m = ALUMINIUM_A6063_T6
    for (_, kr, ks, kt, kb, *rest), width in zip(coeffs, (1e-3, 2e-3)):
        k = bond_stiffness(E=m.E, nu=m.nu, thickness=0.5e-3, width=width, d0=2e-3)
        assert [float(kr), float(ks), float(kt), float(kb)] == pytest.approx(
            [float(k.normal), float(k.shear), float(k.twist), float(k.bending)], rel=1e-14)
        assert rest == ["1", "1", "1", "1", "0", "0", "0", "0"]
    harmonic = cost.peer_bond_block("harmonic", model)
    assert "bond_coeff      2 " in harmonic and repr(2e-3) in harmonic
    with pytest.raises(ValueError, match="style = 'bpm/spring'"):
        cost.peer_bond_block("bpm/spring", model)
    rectangular = plate(nx=3, ny=3, dx=2e-3, dy=1e-3, thickness=0.5e-3, material=ALUMINIUM_A6063_T6)
    with pytest.raises(ValueError, match="rest lengths from"):
        cost.peer_bond_block("bpm/rotational", rectangular)   # widths 1 mm: d0 2 mm and 1 mm


def test_bpm_cantilever_with_mapped_constants_matches_beam_theory(tmp_path):
    """The mapping is meant to reproduce the beam: bpm/rotational's bending spring is E I / d0
    and its shear spring acts on the same transverse displacement as dem/shell's, so the
    21-node strip must bend like dem/shell's (-0.04 %) and within 0.2 % of P L^3 / 3EI."""
    c = verify.cantilever_static(workdir=tmp_path, nx=21,
                                 bonds=lambda model: cost.peer_bond_block("bpm/rotational", model))
    assert "bpm/rotational" in (tmp_path / "cantilever_static.in").read_text()
    assert abs(c.rel_error) < 2e-3, c
    m = ALUMINIUM_A6063_T6
    inertia = theory.second_moment(1e-3, 0.5e-3)
    assert c.theory == pytest.approx(
        theory.cantilever_tip_deflection(load=c.details["load"], length=20e-3, E=m.E, I=inertia))


def test_pareto_front():
    points = [(1.0, 0.5), (2.0, 0.6), (2.0, 0.1), (0.5, 0.9), (3.0, 0.1), (4.0, 0.01), (1.0, 0.5)]
    assert cost_accuracy.pareto_front(points) == [3, 0, 2, 5]
    assert cost_accuracy.pareto_front([]) == []


def _record(style, error, wall, resolution="r"):
    return cost_accuracy.AccuracyRecord(case="cantilever_static", style=style, poisson=False,
                                   resolution=resolution, particles=10, ranks=1,
                                   measured=1.0 + error, reference=1.0, unit="m", error=error,
                                   wall_time_s=wall)


def test_plugin_builds_are_named_and_a_rebuild_is_flagged():
    assert cost.describe_builds(["a", "a"]) == "a"
    assert cost.describe_builds(["", ""]) == "plugin build not recorded"
    assert cost.describe_builds(["a; b", "a"]).endswith(": a; b")
    assert "several plugin builds" in cost.describe_builds(["a", "b"])


def test_equal_cost_and_the_accuracy_report(tmp_path):
    records = [_record("dem/shell", -0.02, 0.5, "6"), _record("dem/shell", -0.004, 1.0, "11"),
               _record("dem/shell", -0.0004, 3.0, "21"), _record("bpm/rotational", -0.02, 0.8, "6"),
               _record("bpm/rotational", -0.004, 2.0, "11")]
    s = cost_accuracy.equal_cost(records, "cantilever_static")
    assert s["bpm_best"] == {"resolution": "11", "error": -0.004, "wall_time_s": 2.0}
    assert s["dem_at_that_cost"]["resolution"] == "11"
    assert s["dem_reaching_bpm_best"]["wall_time_s"] == 1.0
    assert s["dem_lower"] is False                      # equal error is not lower
    assert cost_accuracy.equal_cost(records, "plate_static") is None
    summaries = cost_accuracy.write_accuracy_report(records, tmp_path)
    data = json.loads((tmp_path / "accuracy.json").read_text())
    assert data["equal_cost"] == summaries == [s]
    assert {k for k in data["records"][0]} >= {"case", "style", "resolution", "particles",
                                               "error", "wall_time_s", "reference"}
    assert (tmp_path / "accuracy.png").stat().st_size > 0
    text = (tmp_path / "accuracy.md").read_text()
    assert "costs 2.00 s" in text and "not met" in text
    assert math.isclose(data["records"][2]["error"], -0.0004)
