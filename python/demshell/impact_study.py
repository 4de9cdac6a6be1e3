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

__all__ = ["CONVERGED_TOLERANCE", "STUDY_BUDGETS", "STUDY_KEYS", "STUDY_SPACING", "cylinder_mesh_study",
           "extrapolate_mean_force", "mesh_study_summary", "study_cases", "study_row"]


#: element budgets of the study's uniform meshes (:func:`demshell.generate.cylinder_layout`):
#: the paper's 2652 (17 x 156, the default mesh) and eight times it (105 x 203)
STUDY_BUDGETS = (2652, 21216)
#: the study's ring-spacing series: nodes around, and rings of uniform meshes at that count
#: (d_z = 0.495, 0.402 and 0.334 mm; with the 2652 budget's 17 x 156, 0.645 mm): the
#: series the mean force is extrapolated over
STUDY_SPACING = (17, (203, 250, 300))
#: mean forces within this fraction of each other on the two finest uniform meshes: converged
CONVERGED_TOLERANCE = 0.10


def study_cases(*, budgets=STUDY_BUDGETS, spacing=STUDY_SPACING, graded=(), paper: bool = True,
                **options) -> list[tuple[str, CylinderImpact]]:
    """The meshes of :func:`cylinder_mesh_study` as (role, case), role ``uniform`` (the
    layout rule's meshes for the element budgets), ``spacing`` (uniform, a fixed count
    around and more rings), ``paper`` (the paper's 39 x 68) or ``graded`` (`graded`: pairs
    of nodes around and (fine, zone, coarse, ratio), :func:`demshell.generate.graded_rings`;
    none by default); cheapest first (elements over the estimated critical step), so that
    the largest run last. `options` go to every case."""
    from .generate import cylinder, cylinder_layout
    from .scenes import PAPER_GRID
    from .section import critical_timestep

    cases = []
    for budget in budgets:
        n_around, n_along = cylinder_layout(budget)
        cases.append(("uniform", CylinderImpact(n_around=n_around, n_along=n_along, **options)))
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


def _study_checks(rows: list[dict], converged: dict) -> dict:
    """The issue's requirements, measured: two finest uniform meshes, folds, Guillow band,
    paper count, energy residual, and the demo mesh (the fewest elements within 15 % of
    the converged force with at least 3 progressive folds)."""
    uniform = sorted((r for r in rows if r["role"] == "uniform"), key=lambda r: r["elements"])
    value = converged["value_N"]
    guillow = rows[0]["guillow_N"]
    checks = {}
    if len(uniform) >= 2:
        a, b = uniform[-2], uniform[-1]
        checks["two_finest"] = {
            "meshes": [a["mesh"], b["mesh"]],
            "mean_force_difference": abs(a["mean_force_N"] - b["mean_force_N"]) / b["mean_force_N"],
            "fold_difference": abs(a["folds"] - b["folds"]),
        }
        checks["two_finest"]["passes"] = bool(checks["two_finest"]["mean_force_difference"] <= CONVERGED_TOLERANCE
                                              and checks["two_finest"]["fold_difference"] <= 1)
        checks["finest_folds"] = {"mesh": b["mesh"], "folds": b["folds"], "progressive": b["folds_progressive"],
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


STUDY_KEYS = ("mesh", "role", "elements", "n_around", "n_along", "graded", "ring_spacing_mm", "arc_mm",
              "folds", "fold_depths_mm", "fold_first_seen_ms", "folds_progressive",
              "folds_not_progressive_because", "fold_wavelength_mm", "mean_force_N", "peak_force_N",
              "crush_mm", "energy_residual", "wall_time_s", "ranks", "timestep_s", "steps", "plugin",
              "guillow_N", "alexander_N", "abramowicz_jones_N")


def _spacing_text(r: dict) -> str:
    lo, hi = r["ring_spacing_mm"]
    return f"{lo:.3f}" if not r["graded"] else f"{lo:.3f}–{hi:.2f}"


def _study_markdown(rows: list[dict], converged: dict, checks: dict) -> str:
    def line(r):
        depths = ", ".join(f"{d:.1f}" for d in r["fold_depths_mm"]) or "–"
        prog = "yes" if r["folds_progressive"] else "no"
        return (f"| {r['mesh']} ({r['role']}) | {r['elements']} | {_spacing_text(r)} | {r['arc_mm']:.2f} "
                f"| {r['folds']} ({prog}) | {depths} | "
                f"{'–' if not math.isfinite(r['fold_wavelength_mm']) else format(r['fold_wavelength_mm'], '.2f')} "
                f"| {r['mean_force_N']:.0f} | {r['peak_force_N']:.0f} | {r['crush_mm']:.2f} "
                f"| {r['energy_residual']:+.2%} | {r['wall_time_s']:.0f} | {r['ranks']} |")

    g = rows[0]
    method = (f"Richardson in the ring spacing over {', '.join(converged['used'])}: observed order "
              f"{converged['order']:.2f}" if converged["method"] == "richardson" else
              f"the finest mesh, {converged['used'][1]}, with the two-mesh grid convergence index of "
              f"{' and '.join(converged['used'])} at an assumed first order (Richardson refused: "
              f"{converged['richardson_refused']})" if converged["method"] == "finest" else
              f"the middle of the band of the folding uniform meshes ({', '.join(converged['meshes'])}; "
              f"Richardson refused: {converged.get('richardson_refused', 'fewer than three folding meshes')})")
    lines = [
        "# Tube crush: mesh convergence",
        "",
        "| mesh | elements | d_z (mm) | arc (mm) | folds (progressive) | fold crests from the top (mm) "
        "| wavelength (mm) | mean force (N) | peak force (N) | crush (mm) | energy residual | wall time (s) | ranks |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        *[line(r) for r in rows],
        "",
        f"Converged mean force: **{converged['value_N']:.0f} ± {converged['uncertainty_N']:.0f} N** "
        f"({method}); folding uniform meshes span {converged['band_N'][0]:.0f}–{converged['band_N'][1]:.0f} N.",
        "",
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
        lines.append(f"* two finest uniform meshes ({' and '.join(t['meshes'])}): mean forces "
                     f"{t['mean_force_difference']:.1%} apart, folds differ by {t['fold_difference']} "
                     f"(within 10 % and 1: {'yes' if t['passes'] else '**no**'})")
        f = c["finest_folds"]
        lines.append(f"* finest mesh {f['mesh']}: {f['folds']} folds, "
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


def cylinder_mesh_study(*, budgets=STUDY_BUDGETS, spacing=STUDY_SPACING, graded=(),
                        paper: bool = True, ranks: int = 2,
                        out: Path = Path("results/cylinder_mesh"), progress: bool = True,
                        reuse: bool = False, **options) -> dict:
    """The tube at the study's meshes (:func:`study_cases`): uniform meshes for element
    budgets and for growing ring counts, the paper's 39 x 68 (and graded meshes if given).
    Each run's report goes to ``out/<mesh>/``; the summary (:func:`mesh_study_summary`)
    to `out`. With `reuse`, finished runs whose deck and data file are unchanged are
    analysed again instead of run again. Returns the rows, the extrapolation and the checks."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for role, case in study_cases(budgets=budgets, spacing=spacing, graded=graded, paper=paper, **options):
        print(f"{role} {case.mesh_name}: {case.elements} elements", flush=True)
        report = run_cylinder(case, ranks=ranks, out=out / case.mesh_name, progress=progress, reuse=reuse)
        print(f"  {report['folds']} folds ({'progressive' if report['folds_progressive'] else 'not progressive'}), "
              f"{report['mean_force_N']:.0f} N, residual {report['energy_residual']:+.2%}, "
              f"{report['wall_time_s']:.0f} s{' (reanalysed)' if report['reanalysed'] else ''}", flush=True)
        rows.append(study_row(role, report))
    return mesh_study_summary(rows, out=out, series_around=spacing[0] if spacing else None)


def study_row(role: str, report: dict) -> dict:
    """One row of the mesh study from a run's report (:func:`run_cylinder`)."""
    return {"role": role, **{k: report[k] for k in STUDY_KEYS if k != "role"}}


def mesh_study_summary(rows: list[dict], *, out: Path, series_around: int | None = None) -> dict:
    """Extrapolate, check and write the mesh study of `rows` (:func:`study_row`):
    ``mesh_study.json``, ``mesh_study.md`` (table, extrapolated force, the checks) and
    ``mesh_study.png`` into `out`. The mean force is extrapolated over the uniform meshes
    with `series_around` nodes around (the ring-spacing series; all uniform meshes if None),
    so that the ring spacing is the one parameter that changes. Returns the rows, the
    extrapolation and the checks."""
    out = Path(out)
    order = ("uniform", "spacing", "paper", "graded")
    unknown = sorted({r["role"] for r in rows} - set(order))
    if unknown or not rows:
        raise ValueError(f"mesh study rows: roles {unknown} are not among {order}" if unknown
                         else "mesh study: no rows")
    rows = sorted(rows, key=lambda r: (order.index(r["role"]), r["elements"]))
    series = [r for r in rows if r["role"] in ("uniform", "spacing")
              and (series_around is None or r["n_around"] == series_around)]
    converged = extrapolate_mean_force(series)
    checks = _study_checks(rows, converged)
    study = {"rows": rows, "converged": converged, "checks": checks}
    out.mkdir(parents=True, exist_ok=True)
    (out / "mesh_study.json").write_text(json.dumps(study, indent=2, default=float) + "\n")
    (out / "mesh_study.md").write_text(_study_markdown(rows, converged, checks))
    _study_plot(out / "mesh_study.png", rows, converged)
    return study


def _study_plot(path: Path, rows: list[dict], converged: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for role, style in (("uniform", "o-"), ("spacing", "D-"), ("paper", "s"), ("graded", "^")):
        sel = sorted((r for r in rows if r["role"] == role), key=lambda r: r["elements"])
        if not sel:
            continue
        axes[0].plot([r["elements"] for r in sel], [r["mean_force_N"] for r in sel], style, label=role)
        axes[1].plot([r["ring_spacing_mm"][0] for r in sel], [r["mean_force_N"] for r in sel],
                     style if role != "uniform" else "o", label=role)
    for ax in axes:
        ax.axhspan(converged["value_N"] - converged["uncertainty_N"], converged["value_N"] + converged["uncertainty_N"],
                   color="0.85", label="converged")
        ax.axhline(rows[0]["guillow_N"], color="tab:red", lw=0.8, ls="--", label="Guillow")
        ax.set_ylabel("mean crushing force (N)")
        ax.grid(alpha=0.3)
    axes[0].set_xscale("log")
    axes[0].set_xlabel("elements")
    axes[1].set_xlabel("ring spacing at the impacted end d_z (mm)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
