"""The thin-cylinder mesh study (``demshell bench cylinder --mesh-study``): the meshes, their
runs (:func:`demshell.impact.run_cylinder`), the extrapolated mean force and the study's
report in ``results/cylinder_mesh/``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from .impact import run_cylinder
from .scenes import CylinderImpact

__all__ = ["CONVERGED_TOLERANCE", "STUDY_GRADED", "STUDY_GRIDS", "STUDY_KEYS", "STUDY_SETS", "STUDY_SPACING",
           "cylinder_mesh_study", "extrapolate_mean_force", "graded_comparison", "mesh_study_summary",
           "study_cases", "study_row"]


#: the study's uniform meshes of near-square cells (arc / d_z = 1.00, 0.99, 1.13) at the
#: ring counts of the 17-around series (d_z = 0.645, 0.495, 0.334 mm): 12 480, 21 315 and
#: 40 800 elements; the series the converged mean force is extrapolated over (role
#: ``uniform``)
STUDY_GRIDS = ((80, 156), (105, 203), (136, 300))
#: the ring-spacing series at 17 nodes around (cells 4.7-9 times longer around than along,
#: small stable steps): nodes around, and its ring counts (d_z = 0.645, 0.495, 0.402 and
#: 0.334 mm); 17 x 156 is the default mesh, the paper's 2652 elements (role ``spacing``)
STUDY_SPACING = (17, (156, 203, 250, 300))
#: the graded mesh: 136 around, 136 x 300's rings (100/299 mm) over the top 30 mm, where
#: the folds form, growing by 1.1 per ring to 1 mm towards the clamp: 136 x 165 = 22 440
#: elements (role ``graded``; pairs of nodes around and (fine, zone, coarse, ratio))
STUDY_GRADED = ((136, (100e-3 / 299, 30e-3, 1.0e-3, 1.1)),)
#: ``demshell bench cylinder --mesh-study [full|quick]``: ``full`` is the study the README's
#: table rests on (9 runs up to 40 800 elements); ``quick`` leaves out its two largest runs
#: (136 x 300, the graded 136 x 165) and 17 x 300, about a third of its element-steps
STUDY_SETS = {
    "full": {"grids": STUDY_GRIDS, "spacing": STUDY_SPACING, "graded": STUDY_GRADED, "paper": True},
    "quick": {"grids": STUDY_GRIDS[:2], "spacing": (17, STUDY_SPACING[1][:3]), "graded": (), "paper": True},
}
#: mean forces within this fraction of each other on the two finest uniform meshes: converged
CONVERGED_TOLERANCE = 0.10


def study_cases(*, grids=STUDY_GRIDS, spacing=STUDY_SPACING, graded=STUDY_GRADED, paper: bool = True,
                **options) -> list[tuple[str, CylinderImpact]]:
    """The meshes of :func:`cylinder_mesh_study` as (role, case), cheapest first.

    Parameters
    ----------
    grids : sequence of (int, int)
        Nodes around and rings of the near-square uniform meshes (role ``uniform``).
    spacing : (int, sequence of int) or None
        Nodes around and the ring counts of the ring-spacing series (role ``spacing``).
    graded : sequence of (int, (float, float, float, float))
        Nodes around and (fine, zone, coarse, ratio) of graded meshes
        (:func:`demshell.generate.graded_rings`; role ``graded``).
    paper : bool
        Include the paper's 39 x 68 (role ``paper``).
    **options
        Passed to every :class:`~demshell.scenes.CylinderImpact`.

    Returns
    -------
    list of (str, CylinderImpact)
        Sorted by elements over the estimated critical step, so that the largest run is last.
    """
    from .generate import cylinder
    from .scenes import PAPER_GRID
    from .section import critical_timestep

    cases = [("uniform", CylinderImpact(n_around=a, n_along=n, **options)) for a, n in grids]
    if spacing:
        n_around, rings = spacing
        cases += [("spacing", CylinderImpact(n_around=n_around, n_along=n, **options)) for n in rings]
    if paper:
        cases.append(("paper", CylinderImpact(n_around=PAPER_GRID[0], n_along=PAPER_GRID[1], **options)))
    for n_around, grading in graded:
        cases.append(("graded", CylinderImpact(n_around=n_around, grading=tuple(grading), **options)))

    def cost(case: CylinderImpact) -> float:
        model = cylinder(n_around=case.n_around, n_along=case.n_along, length=case.length,
                         outer_diameter=case.outer_diameter, thickness=case.thickness,
                         material=case.material,
                         rings=None if case.grading is None else case.ring_heights)
        return case.elements / critical_timestep(model)

    return sorted(cases, key=lambda rc: cost(rc[1]))


def extrapolate_mean_force(rows: list[dict]) -> dict:
    """The converged mean force from the uniform meshes that fold (ring spacing below the
    lattice's wrinkle floor), finest last.

    Richardson extrapolation in the ring spacing d_z needs three meshes whose forces
    change monotonically with d_z: F(d) = F_inf + a d^p, p from the three finest (their
    spacings need not be in a constant ratio: p solves the two differences' ratio). It
    is used when p lies in [0.5, 4]; its uncertainty is the distance from the finest
    mesh's force times 1.25 (Roache's safety factor for three meshes). When the forces
    change monotonically but p falls outside that range (the meshes are not in the
    asymptotic range: ``method`` "finest"), the estimate is the finest mesh's force, with
    Roache's two-mesh grid convergence index at an assumed first order as the uncertainty:
    3 |F_n - F_(n-1)| / (d_(n-1)/d_n - 1). Otherwise the forces scatter rather than
    converge, and the estimate is the middle of the band the folding meshes span, with
    half its width as the uncertainty."""
    folding = sorted((r for r in rows if r["folds"] >= 1), key=lambda r: -r["ring_spacing_mm"][0])
    forces = [r["mean_force_N"] for r in folding]
    band = [min(forces), max(forces)] if forces else [float("nan")] * 2
    result = {"meshes": [r["mesh"] for r in folding], "band_N": band, "method": "band",
              "order": None}
    if len(folding) >= 3:
        (d1, f1), (d2, f2), (d3, f3) = [(r["ring_spacing_mm"][0], r["mean_force_N"]) for r in folding[-3:]]
        if (f1 - f2) * (f2 - f3) > 0:
            order = _observed_order(d1, d2, d3, f1, f2, f3)
            if order is not None and 0.5 <= order <= 4.0:
                a = (f2 - f3) / (d2**order - d3**order)
                f_inf = f3 - a * d3**order
                result.update(method="richardson", order=order, value_N=f_inf,
                              uncertainty_N=1.25 * abs(f3 - f_inf),
                              used=[r["mesh"] for r in folding[-3:]])
                return result
            result.update(method="finest", order=order, value_N=f3,
                          uncertainty_N=3.0 * abs(f2 - f3) / (d2 / d3 - 1.0),
                          used=[r["mesh"] for r in folding[-2:]],
                          richardson_refused=("no observed order in [0.05, 8]" if order is None else
                                              f"observed order {order:.2f} outside [0.5, 4]"))
            return result
        result["richardson_refused"] = "the three finest forces do not change monotonically with the ring spacing"
    result.update(value_N=0.5 * (band[0] + band[1]), uncertainty_N=0.5 * (band[1] - band[0]))
    return result


def _observed_order(d1, d2, d3, f1, f2, f3) -> float | None:
    """p with (f1 - f2) / (f2 - f3) = (d1^p - d2^p) / (d2^p - d3^p), d1 > d2 > d3, by
    bisection on [0.05, 8]; None without a root there."""
    target = (f1 - f2) / (f2 - f3)

    def g(p):
        return (d1**p - d2**p) / (d2**p - d3**p) - target

    lo, hi = 0.05, 8.0
    if g(lo) * g(hi) > 0:
        return None
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(lo) * g(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _finest(rows: list[dict]) -> list[dict]:
    """The folding rows of a series, coarsest first (by ring spacing, then fewest elements)."""
    return sorted((r for r in rows if r["folds"] >= 1), key=lambda r: (-r["ring_spacing_mm"][0], r["elements"]))


def _study_checks(rows: list[dict], series: list[dict], converged: dict) -> dict:
    """The issue's requirements, measured: the series' two finest meshes, their folds, the
    Guillow band, the paper count, the energy residual, and the demo mesh (the fewest
    elements within 15 % of the converged force with at least 3 progressive folds)."""
    folding = _finest(series)
    value = converged["value_N"]
    guillow = rows[0]["guillow_N"]
    checks = {}
    if len(folding) >= 2:
        a, b = folding[-2], folding[-1]
        checks["two_finest"] = {
            "meshes": [a["mesh"], b["mesh"]],
            "mean_force_difference": abs(a["mean_force_N"] - b["mean_force_N"]) / b["mean_force_N"],
            "fold_difference": abs(a["folds"] - b["folds"]),
        }
        checks["two_finest"]["passes"] = bool(checks["two_finest"]["mean_force_difference"] <= CONVERGED_TOLERANCE
                                              and checks["two_finest"]["fold_difference"] <= 1)
        checks["finest_folds"] = {"mesh": b["mesh"], "elements": b["elements"], "folds": b["folds"],
                                  "progressive": b["folds_progressive"],
                                  "passes": bool(b["folds"] >= 3 and b["folds_progressive"])}
    checks["guillow"] = {"guillow_N": guillow, "ratio": value / guillow,
                         "passes": bool(0.8 <= value / guillow <= 1.5)}
    paper_count = [r for r in rows if r["elements"] == 2652 and r["role"] != "paper"]
    if paper_count:
        r = paper_count[0]
        checks["paper_count"] = {"mesh": r["mesh"], "folds": r["folds"], "progressive": r["folds_progressive"],
                                 "error": r["mean_force_N"] / value - 1.0,
                                 "passes": bool(r["folds"] >= 3 and r["folds_progressive"]
                                                and abs(r["mean_force_N"] / value - 1.0) <= 0.25)}
    checks["energy_residual"] = {"largest": max(abs(r["energy_residual"]) for r in rows),
                                 "passes": bool(all(abs(r["energy_residual"]) < 0.02 for r in rows))}
    demo = sorted((r for r in rows if r["folds"] >= 3 and r["folds_progressive"]
                   and abs(r["mean_force_N"] / value - 1.0) <= 0.15),
                  key=lambda r: (r["elements"], r["wall_time_s"]))
    checks["demo"] = ({"mesh": demo[0]["mesh"], "elements": demo[0]["elements"],
                       "error": demo[0]["mean_force_N"] / value - 1.0, "wall_time_s": demo[0]["wall_time_s"]}
                      if demo else None)
    return checks


def _element_steps(r: dict) -> int:
    return int(r.get("element_steps") or r["elements"] * r["steps"])


def graded_comparison(rows: list[dict], *, converged: dict | None = None) -> list[dict]:
    """Each graded mesh against the uniform mesh of its fine spacing and count around.

    The reference is the uniform row (role ``uniform`` or ``spacing``) with the graded
    mesh's nodes around whose ring spacing is the graded mesh's finest to 0.5 %. Returns,
    per graded mesh that has one: both meshes, their mean forces' difference (fraction of
    the reference), folds, crushes, and the ratios of elements, steps, element-steps and
    wall times (graded over uniform); with `converged`, whether the graded mean force lies
    within the converged band (value +- uncertainty)."""
    uniform = [r for r in rows if r["role"] in ("uniform", "spacing")]
    out = []
    for g in (r for r in rows if r["role"] == "graded"):
        fine = g["ring_spacing_mm"][0]
        ref = [u for u in uniform if u["n_around"] == g["n_around"]
               and abs(u["ring_spacing_mm"][0] - fine) <= 5e-3 * fine]
        if not ref:
            continue
        u = ref[0]
        c = {"mesh": g["mesh"], "reference": u["mesh"],
             "mean_force_N": [g["mean_force_N"], u["mean_force_N"]],
             "mean_force_difference": g["mean_force_N"] / u["mean_force_N"] - 1.0,
             "folds": [g["folds"], u["folds"]], "progressive": [g["folds_progressive"], u["folds_progressive"]],
             "crush_mm": [g["crush_mm"], u["crush_mm"]],
             "elements_ratio": g["elements"] / u["elements"], "steps_ratio": g["steps"] / u["steps"],
             "element_steps_ratio": _element_steps(g) / _element_steps(u),
             "wall_time_ratio": g["wall_time_s"] / u["wall_time_s"]}
        if converged is not None:
            c["within_converged"] = bool(abs(g["mean_force_N"] - converged["value_N"]) <= converged["uncertainty_N"])
        out.append(c)
    return out


STUDY_KEYS = ("mesh", "role", "elements", "n_around", "n_along", "graded", "ring_spacing_mm", "arc_mm",
              "folds", "fold_depths_mm", "fold_first_seen_ms", "folds_progressive",
              "folds_not_progressive_because", "fold_wavelength_mm", "mean_force_N", "peak_force_N",
              "crush_mm", "energy_residual", "wall_time_s", "load_average", "ranks", "timestep_s", "steps",
              "element_steps", "plugin", "guillow_N", "alexander_N", "abramowicz_jones_N")


def _spacing_text(r: dict) -> str:
    lo, hi = r["ring_spacing_mm"]
    radius = r["arc_mm"] * r["n_around"] / (2.0 * math.pi)
    return (f"{lo:.3f} ({lo / radius:.3f} R)" if not r["graded"] else
            f"{lo:.3f}–{hi:.2f} ({lo / radius:.3f}–{hi / radius:.3f} R)")


def _load(r: dict) -> str:
    load = r.get("load_average")
    return "–" if not load else f"{load[0]:.1f}–{load[-1]:.1f}"


def _method_text(c: dict) -> str:
    if c["method"] == "richardson":
        return f"Richardson in the ring spacing over {', '.join(c['used'])}: observed order {c['order']:.2f}"
    if c["method"] == "finest":
        return (f"the finest mesh, {c['used'][1]}, with the two-mesh grid convergence index of "
                f"{' and '.join(c['used'])} at an assumed first order (Richardson refused: "
                f"{c['richardson_refused']})")
    return (f"the middle of the band of the folding meshes ({', '.join(c['meshes'])}; Richardson refused: "
            f"{c.get('richardson_refused', 'fewer than three folding meshes')})")


_SERIES_TEXT = {"uniform": "near-square uniform meshes", "spacing": "17-around ring series"}


def _study_markdown(study: dict) -> str:
    rows, converged, checks = study["rows"], study["converged"], study["checks"]

    def line(r):
        depths = ", ".join(f"{d:.1f}" for d in r["fold_depths_mm"]) or "–"
        prog = "yes" if r["folds_progressive"] else "no"
        wave = "–" if not math.isfinite(r["fold_wavelength_mm"]) else format(r["fold_wavelength_mm"], ".2f")
        return (f"| {r['mesh']} ({r['role']}) | {r['elements']} | {_spacing_text(r)} | {r['arc_mm']:.2f} "
                f"| {r['folds']} ({prog}) | {depths} | {wave} "
                f"| {r['mean_force_N']:.0f} | {r['peak_force_N']:.0f} | {r['crush_mm']:.2f} "
                f"| {r['energy_residual']:+.2%} | {r['steps']} | {_element_steps(r):.3g} "
                f"| {r['wall_time_s']:.0f} | {_load(r)} | {r['ranks']} |")

    g = rows[0]
    lines = [
        "# Tube crush: mesh convergence",
        "",
        "| mesh | elements | d_z (mm) | arc (mm) | folds (progressive) | fold crests from the top (mm) "
        "| wavelength (mm) | mean force (N) | peak force (N) | crush (mm) | energy residual | steps "
        "| element-steps | wall time (s) | load average | ranks |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        *[line(r) for r in rows],
        "",
        f"Converged mean force ({_SERIES_TEXT[study['series']]}): "
        f"**{converged['value_N']:.0f} ± {converged['uncertainty_N']:.0f} N** ({_method_text(converged)}); "
        f"its folding meshes span {converged['band_N'][0]:.0f}–{converged['band_N'][1]:.0f} N.",
        "",
    ]
    for role, other in study["extrapolations"].items():
        if role != study["series"] and len(other["meshes"]) >= 2:
            lines += [f"The {_SERIES_TEXT[role]} alone: {other['value_N']:.0f} ± {other['uncertainty_N']:.0f} N "
                      f"({_method_text(other)}).", ""]
    for c in study["graded"]:
        lines += [f"Graded {c['mesh']} against uniform {c['reference']} (its fine spacing and count around): "
                  f"mean force {c['mean_force_N'][0]:.0f} against {c['mean_force_N'][1]:.0f} N "
                  f"({c['mean_force_difference']:+.1%}), folds {c['folds'][0]} against {c['folds'][1]}, crush "
                  f"{c['crush_mm'][0]:.2f} against {c['crush_mm'][1]:.2f} mm; elements x{c['elements_ratio']:.2f}, "
                  f"steps x{c['steps_ratio']:.2f}, element-steps x{c['element_steps_ratio']:.2f}, wall time "
                  f"x{c['wall_time_ratio']:.2f}"
                  + (f"; within the converged band: {'yes' if c['within_converged'] else '**no**'}."
                     if "within_converged" in c else "."), ""]
    lines += [
        f"References: Guillow {g['guillow_N']:.0f} N (sigma_0.2, outer diameter); Alexander "
        f"{g['alexander_N']:.0f} N, Abramowicz-Jones {g['abramowicz_jones_N']:.0f} N (sigma_y); paper and "
        "experiment 3 folds; Alexander's wavelength 2 x 1.35 sqrt(R h) = "
        f"{2 * 1.35 * math.sqrt(8.2e-3 * 0.6e-3) * 1e3:.2f} mm (for the paper tube).",
        "",
        "## Checks",
        "",
    ]
    c = checks
    if "two_finest" in c:
        t = c["two_finest"]
        lines.append(f"* two finest meshes of the series ({' and '.join(t['meshes'])}): mean forces "
                     f"{t['mean_force_difference']:.1%} apart, folds differ by {t['fold_difference']} "
                     f"(within 10 % and 1: {'yes' if t['passes'] else '**no**'})")
        f = c["finest_folds"]
        lines.append(f"* finest mesh {f['mesh']} ({f['elements']} elements): {f['folds']} folds, "
                     f"{'progressive from the impacted end' if f['progressive'] else 'not progressive'} "
                     f"(>= 3 progressive: {'yes' if f['passes'] else '**no**'})")
    t = c["guillow"]
    lines.append(f"* converged mean force / Guillow = {t['ratio']:.2f} (0.8-1.5: {'yes' if t['passes'] else '**no**'})")
    if "paper_count" in c:
        t = c["paper_count"]
        lines.append(f"* the paper's 2652 elements as {t['mesh']}: {t['folds']} folds "
                     f"({'progressive' if t['progressive'] else 'not progressive'}), mean force "
                     f"{t['error']:+.1%} of the converged (>= 3 progressive and within 25 %: "
                     f"{'yes' if t['passes'] else '**no**'})")
    t = c["energy_residual"]
    lines.append(f"* largest energy residual {t['largest']:.2%} (under 2 % everywhere: {'yes' if t['passes'] else '**no**'})")
    d = c["demo"]
    lines.append("* demo mesh (fewest elements with >= 3 progressive folds and the mean force within 15 %): "
                 + (f"{d['mesh']}, {d['elements']} elements, {d['error']:+.1%}, {d['wall_time_s']:.0f} s"
                    if d else "**none**"))
    lines.append("")
    return "\n".join(lines)


def cylinder_mesh_study(*, grids=STUDY_GRIDS, spacing=STUDY_SPACING, graded=STUDY_GRADED,
                        paper: bool = True, ranks: int = 2,
                        out: Path = Path("results/cylinder_mesh"), progress: bool = True,
                        reuse: bool = False, **options) -> dict:
    """The tube at the study's meshes (:func:`study_cases`), one run after another.

    Parameters
    ----------
    grids, spacing, graded, paper
        The meshes (:func:`study_cases`; :data:`STUDY_SETS` holds the full and the quick set).
    ranks : int
        MPI ranks of each run.
    out : Path
        Each run's report goes to ``out/<mesh>/``, the summary (:func:`mesh_study_summary`) to `out`.
    progress : bool
        Show each run's progress bar.
    reuse : bool
        Analyse again, instead of running again, finished runs whose deck and data file are unchanged.
    **options
        Passed to every :class:`~demshell.scenes.CylinderImpact`.

    Returns
    -------
    dict
        :func:`mesh_study_summary`'s: the rows, the extrapolations, the checks and the graded comparison.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for role, case in study_cases(grids=grids, spacing=spacing, graded=graded, paper=paper, **options):
        print(f"{role} {case.mesh_name}: {case.elements} elements", flush=True)
        report = run_cylinder(case, ranks=ranks, out=out / case.mesh_name, progress=progress, reuse=reuse)
        print(f"  {report['folds']} folds ({'progressive' if report['folds_progressive'] else 'not progressive'}), "
              f"{report['mean_force_N']:.0f} N, residual {report['energy_residual']:+.2%}, "
              f"{report['wall_time_s']:.0f} s{' (reanalysed)' if report['reanalysed'] else ''}", flush=True)
        rows.append(study_row(role, report))
    return mesh_study_summary(rows, out=out)


def study_row(role: str, report: dict) -> dict:
    """One row of the mesh study from a run's report (:func:`run_cylinder`); an older report
    without a load average or element-steps gets None and elements x steps."""
    row = {"role": role, **{k: report.get(k) for k in STUDY_KEYS if k != "role"}}
    if row["element_steps"] is None:
        row["element_steps"] = report["elements"] * report["steps"]
    return row


def mesh_study_summary(rows: list[dict], *, out: Path, series: str | None = None) -> dict:
    """Extrapolate, check and write the mesh study of `rows` (:func:`study_row`).

    Parameters
    ----------
    rows : list of dict
        The runs, roles ``uniform`` (near-square meshes), ``spacing`` (17-around ring
        series), ``paper`` or ``graded``.
    out : Path
        Folder for ``mesh_study.json``, ``mesh_study.md`` (table, extrapolated force, graded
        comparison, checks) and ``mesh_study.png``.
    series : {"uniform", "spacing"}, optional
        The series whose extrapolation (:func:`extrapolate_mean_force`, over one count
        around, so that the ring spacing is the one parameter that changes) is the
        converged force and whose two finest meshes are checked; default ``uniform`` when
        it has at least three folding meshes, else ``spacing``. Both series are extrapolated.

    Returns
    -------
    dict
        ``rows``, ``series``, ``converged``, ``extrapolations`` (per series), ``checks``, ``graded``.
    """
    out = Path(out)
    order = ("uniform", "spacing", "paper", "graded")
    unknown = sorted({r["role"] for r in rows} - set(order))
    if unknown or not rows:
        raise ValueError(f"mesh study rows: roles {unknown} are not among {order}" if unknown
                         else "mesh study: no rows")
    rows = sorted(rows, key=lambda r: (order.index(r["role"]), r["elements"]))
    by_role = {role: [r for r in rows if r["role"] == role] for role in ("uniform", "spacing")}
    extrapolations = {role: extrapolate_mean_force(sel) for role, sel in by_role.items() if _finest(sel)}
    if series is None:
        series = "uniform" if len(_finest(by_role["uniform"])) >= 3 else "spacing"
    if series not in extrapolations:
        raise ValueError(f"mesh study: no folding meshes in the series {series!r}")
    converged = extrapolations[series]
    checks = _study_checks(rows, by_role[series], converged)
    study = {"rows": rows, "series": series, "converged": converged, "extrapolations": extrapolations,
             "checks": checks, "graded": graded_comparison(rows, converged=converged)}
    out.mkdir(parents=True, exist_ok=True)
    (out / "mesh_study.json").write_text(json.dumps(study, indent=2, default=float) + "\n")
    (out / "mesh_study.md").write_text(_study_markdown(study))
    _study_plot(out / "mesh_study.png", rows, converged)
    return study


def _study_plot(path: Path, rows: list[dict], converged: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for role, style in (("uniform", "o-"), ("spacing", "D-"), ("paper", "s"), ("graded", "^")):
        sel = sorted((r for r in rows if r["role"] == role), key=lambda r: -r["ring_spacing_mm"][0])
        if not sel:
            continue
        axes[0].plot([_element_steps(r) for r in sel], [r["mean_force_N"] for r in sel], style, label=role)
        axes[1].plot([r["ring_spacing_mm"][0] for r in sel], [r["mean_force_N"] for r in sel], style, label=role)
    for ax in axes:
        ax.axhspan(converged["value_N"] - converged["uncertainty_N"], converged["value_N"] + converged["uncertainty_N"],
                   color="0.85", label="converged")
        ax.axhline(rows[0]["guillow_N"], color="tab:red", lw=0.8, ls="--", label="Guillow")
        ax.set_ylabel("mean crushing force (N)")
        ax.grid(alpha=0.3)
    axes[0].set_xscale("log")
    axes[0].set_xlabel("element-steps (cost)")
    axes[1].set_xlabel("ring spacing at the impacted end d_z (mm)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
