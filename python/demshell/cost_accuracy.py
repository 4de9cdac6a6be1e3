"""Run time against error (``demshell perf --accuracy``): ``dem/shell`` beside ``bpm/rotational``.

Cases, each at increasing resolution, each run timed on the wall clock:

* ``cantilever_static`` and ``cantilever_frequency``: the verification strip of
  :func:`demshell.verify.cantilever_static` and :func:`~demshell.verify.cantilever_frequency`
  (L = 20 mm, b = 1 mm, h = 0.5 mm, A6063-T6, serial) against Euler-Bernoulli: tip
  deflection P L^3 / (3 E I) and first bending frequency. Both styles.
* ``plate_static``: a wide cantilever plate (b = 4 L, the same section), tip-edge mean
  deflection against the cylindrical-bending plate value (1 - nu^2) P L^3 / (3 E I);
  ``dem/shell`` with ``fix dem/shell/poisson``, ``bpm/rotational`` as it is (it has no
  Poisson coupling). The reference itself is 0.5 % off at b = 4 L (free side edges).
* ``cylinder_mean_force``: the tube crush of :class:`demshell.scenes.CylinderImpact`
  (:func:`demshell.impact.run_cylinder`, 2 ranks), mean crushing force against
  Abramowicz-Jones; ``dem/shell`` only (``bpm/rotational`` has no plasticity).

``bpm/rotational`` runs the same lattice, data file (so the same particle masses and
rotary inertia 0.4 m r^2), time step and load, with its springs mapped from the same E,
nu, h, width and d0 as ``dem/shell``'s (:func:`demshell.cost.peer_bond_block`).
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

from . import verify
from .cost import describe_builds, peer_bond_block, plugin_provenance

__all__ = ["AccuracyRecord", "CANTILEVER_NODES", "CYLINDER_RESOLUTIONS", "PLATE_NODES",
           "QUICK_CANTILEVER_NODES", "QUICK_CYLINDER_RESOLUTIONS", "QUICK_PLATE_NODES",
           "equal_cost", "measure_accuracy", "pareto_front", "write_accuracy_report"]

#: nodes along the cantilever strip
CANTILEVER_NODES = (6, 11, 21, 41, 81)
QUICK_CANTILEVER_NODES = (6, 11, 21)
#: nodes along the wide plate (b = 4 L, so 4 (nx - 1) + 1 across)
PLATE_NODES = (6, 11)
QUICK_PLATE_NODES = (6,)
#: nodes around x rings of the tube
CYLINDER_RESOLUTIONS = ((20, 34), (39, 68), (52, 91))
QUICK_CYLINDER_RESOLUTIONS = ((20, 34), (39, 68))

#: ranks of the tube runs (as ``demshell bench cylinder``); the cantilevers run serially
CYLINDER_RANKS = 2
#: width over length of the wide plate
PLATE_ASPECT = 4
STYLES = ("dem/shell", "bpm/rotational")
CASE_TITLES = {
    "cantilever_static": "cantilever strip, tip deflection (Euler-Bernoulli)",
    "cantilever_frequency": "cantilever strip, first frequency (Euler-Bernoulli)",
    "plate_static": "wide cantilever plate b = 4L, tip deflection ((1 - nu^2) P L^3/3EI)",
    "cylinder_mean_force": "tube crush, mean force (Abramowicz-Jones)",
}


@dataclass(frozen=True)
class AccuracyRecord:
    """One run: what it measured, against which reference, and what it cost."""

    case: str
    style: str
    poisson: bool
    resolution: str
    particles: int
    ranks: int
    measured: float
    reference: float
    unit: str
    error: float                 # (measured - reference) / reference
    wall_time_s: float
    details: dict = field(default_factory=dict)
    plugin: str = ""             # the plugin build the run loaded (perf.plugin_provenance)


def pareto_front(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the points that no other point beats in both cost and error.

    Parameters
    ----------
    points : sequence of (float, float)
        (cost, error) pairs, both to be minimised (for example wall time and absolute
        relative error).

    Returns
    -------
    list of int
        The non-dominated points by increasing cost (and falling error); of equal points
        the first is kept.
    """
    order = sorted(range(len(points)), key=lambda k: (points[k][0], points[k][1], k))
    front: list[int] = []
    best = math.inf
    for k in order:
        if points[k][1] < best:
            front.append(k)
            best = points[k][1]
    return front


def equal_cost(records: Sequence[AccuracyRecord], case: str) -> dict | None:
    """``dem/shell``'s error at the wall time where ``bpm/rotational`` is at its best.

    Parameters
    ----------
    records : sequence of AccuracyRecord
        Runs of both styles.
    case : str
        Which case.

    Returns
    -------
    dict or None
        ``bpm_best`` (bpm/rotational's run of smallest absolute error, the cheapest of
        equals), ``dem_at_that_cost`` (dem/shell's run of smallest absolute error among
        those at most as costly, or None), ``dem_reaching_bpm_best`` (dem/shell's cheapest
        run at least as accurate, or None) as ``{resolution, error, wall_time_s}``, and
        ``dem_lower`` (the issue's target: dem/shell's error at bpm's best cost is lower).
        None if the case lacks either style.
    """
    runs = {s: [r for r in records if r.case == case and r.style == s] for s in STYLES}
    if not all(runs.values()):
        return None
    brief = lambda r: None if r is None else {  # noqa: E731
        "resolution": r.resolution, "error": r.error, "wall_time_s": r.wall_time_s}
    bpm = min(runs["bpm/rotational"], key=lambda r: (abs(r.error), r.wall_time_s))
    affordable = [r for r in runs["dem/shell"] if r.wall_time_s <= bpm.wall_time_s]
    at_cost = min(affordable, key=lambda r: abs(r.error)) if affordable else None
    reaching = [r for r in runs["dem/shell"] if abs(r.error) <= abs(bpm.error)]
    reach = min(reaching, key=lambda r: r.wall_time_s) if reaching else None
    return {"case": case, "bpm_best": brief(bpm), "dem_at_that_cost": brief(at_cost),
            "dem_reaching_bpm_best": brief(reach),
            "dem_lower": bool(at_cost is not None and abs(at_cost.error) < abs(bpm.error))}


def _timed(call: Callable[[], verify.Comparison]) -> tuple[verify.Comparison, float, str]:
    """The comparison, the wall time and the plugin build of one run."""
    plugin = plugin_provenance()
    start = time.perf_counter()
    result = call()
    return result, time.perf_counter() - start, plugin


def _bpm_bonds(model) -> str:
    return peer_bond_block("bpm/rotational", model)


def _cantilever(workdir: Path, nodes: Sequence[int], report: Callable[[str], None]) -> list[AccuracyRecord]:
    records = []
    for nx in nodes:
        for style in STYLES:
            bonds = _bpm_bonds if style == "bpm/rotational" else None
            folder = workdir / "cantilever" / f"{style.replace('/', '_')}_{nx}"
            for case, run in (("cantilever_static", verify.cantilever_static),
                              ("cantilever_frequency", verify.cantilever_frequency)):
                report(f"{case} {style} {nx} nodes")
                c, wall, plugin = _timed(lambda: run(workdir=folder, nx=nx, bonds=bonds))
                records.append(AccuracyRecord(
                    case=case, style=style, poisson=False, resolution=f"{nx} nodes",
                    particles=nx, ranks=1, measured=c.measured, reference=c.theory,
                    unit=c.unit, error=c.rel_error, wall_time_s=wall,
                    details={"timestep_s": c.details["timestep"], "steps": c.details["steps"]},
                    plugin=plugin))
    return records


def _plate(workdir: Path, nodes: Sequence[int], report: Callable[[str], None]) -> list[AccuracyRecord]:
    length = 20e-3
    records = []
    for nx in nodes:
        ny = PLATE_ASPECT * (nx - 1) + 1
        for style in STYLES:
            peer = style == "bpm/rotational"
            folder = workdir / "plate" / f"{style.replace('/', '_')}_{nx}x{ny}"
            report(f"plate_static {style} {nx}x{ny}")
            c, wall, plugin = _timed(lambda: verify.cantilever_static(
                workdir=folder, nx=nx, ny=ny, length=length, width=PLATE_ASPECT * length,
                poisson=not peer, bonds=_bpm_bonds if peer else None))
            wide = c.details["wide_theory"]
            records.append(AccuracyRecord(
                case="plate_static", style=style, poisson=not peer, resolution=f"{nx}x{ny}",
                particles=nx * ny, ranks=1, measured=c.measured, reference=wide, unit=c.unit,
                error=(c.measured - wide) / wide, wall_time_s=wall,
                details={"narrow_beam_theory": c.theory, "timestep_s": c.details["timestep"],
                         "steps": c.details["steps"]}, plugin=plugin))
    return records


def _cylinder(workdir: Path, resolutions: Sequence[tuple[int, int]],
              report: Callable[[str], None]) -> list[AccuracyRecord]:
    from .impact import run_cylinder
    from .scenes import CylinderImpact

    records = []
    for n_around, n_along in resolutions:
        report(f"cylinder {n_around}x{n_along}")
        plugin = plugin_provenance()
        r = run_cylinder(CylinderImpact(n_around=n_around, n_along=n_along), ranks=CYLINDER_RANKS,
                         out=workdir / "cylinder" / f"{n_around}x{n_along}", progress=False)
        reference = r["abramowicz_jones_N"]
        fold_reference = 2.0 * r["theory"]["alexander_half_length_mm"]
        wavelength = r["fold_wavelength_mm"]          # nan below two folds: JSON null
        records.append(AccuracyRecord(
            case="cylinder_mean_force", style="dem/shell", poisson=True,
            resolution=f"{n_around}x{n_along}", particles=r["elements"], ranks=CYLINDER_RANKS,
            measured=r["mean_force_N"], reference=reference, unit="N",
            error=(r["mean_force_N"] - reference) / reference, wall_time_s=r["wall_time_s"],
            details={"folds": r["folds"],
                     "fold_wavelength_mm": wavelength if math.isfinite(wavelength) else None,
                     "fold_wavelength_reference_mm": fold_reference,
                     "abramowicz_jones_effective_N": r["theory"]["abramowicz_jones_effective_N"],
                     "crush_mm": r["crush_mm"], "steps": r["steps"],
                     "timestep_s": r["timestep_s"]}, plugin=plugin))
    return records


def measure_accuracy(*, workdir: Path, quick: bool = False,
                     progress: bool = True) -> list[AccuracyRecord]:
    """Run every case at its resolutions (see the module docstring).

    Parameters
    ----------
    workdir : pathlib.Path
        Folder for the cases' decks, logs and reports.
    quick : bool
        Fewer, coarser resolutions (`QUICK_CANTILEVER_NODES`, `QUICK_PLATE_NODES`,
        `QUICK_CYLINDER_RESOLUTIONS`).
    progress : bool
        Print each run as it starts.

    Returns
    -------
    list of AccuracyRecord
        Cantilever strip (static, frequency), wide plate, then the tube.
    """
    workdir = Path(workdir)
    report = (lambda text: print(f"accuracy: {text}", flush=True)) if progress else (lambda text: None)
    return (_cantilever(workdir, QUICK_CANTILEVER_NODES if quick else CANTILEVER_NODES, report)
            + _plate(workdir, QUICK_PLATE_NODES if quick else PLATE_NODES, report)
            + _cylinder(workdir, QUICK_CYLINDER_RESOLUTIONS if quick else CYLINDER_RESOLUTIONS,
                        report))


def _cases(records: Sequence[AccuracyRecord]) -> list[str]:
    return list(dict.fromkeys(r.case for r in records))


def _markdown(records: Sequence[AccuracyRecord], summaries: list[dict]) -> str:
    lines = [
        "# Run time against error: dem/shell beside bpm/rotational",
        "",
        f"`demshell perf --accuracy`, {time.strftime('%Y-%m-%d %H:%M')}, {platform.node()} "
        f"({os.cpu_count()} cores), {describe_builds(r.plugin for r in records)}. Wall time of each "
        "LAMMPS run "
        "(one run each, noisy).",
        "",
        "| case | style | resolution | particles | ranks | measured | reference | error "
        "| wall time | Pareto |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for case in _cases(records):
        rows = [r for r in records if r.case == case]
        front = set(pareto_front([(r.wall_time_s, abs(r.error)) for r in rows]))
        for k, r in enumerate(rows):
            style = r.style + (" + poisson" if r.poisson and r.case == "plate_static" else "")
            lines.append(f"| {case} | {style} | {r.resolution} | {r.particles} | {r.ranks} "
                         f"| {r.measured:.6g} {r.unit} | {r.reference:.6g} {r.unit} "
                         f"| {100 * r.error:+.3f} % | {r.wall_time_s:.2f} s "
                         f"| {'yes' if k in front else ''} |")
    lines += ["", "## Accuracy at equal cost", ""]
    for s in summaries:
        bpm, dem, reach = s["bpm_best"], s["dem_at_that_cost"], s["dem_reaching_bpm_best"]
        text = (f"* {s['case']}: bpm/rotational's best error {100 * bpm['error']:+.3f} % "
                f"({bpm['resolution']}) costs {bpm['wall_time_s']:.2f} s; ")
        text += ("no dem/shell run was that cheap" if dem is None else
                 f"dem/shell's best within that time: {100 * dem['error']:+.3f} % "
                 f"({dem['resolution']}, {dem['wall_time_s']:.2f} s)")
        text += ("; dem/shell never reached that error" if reach is None else
                 f"; dem/shell reaches it in {reach['wall_time_s']:.2f} s ({reach['resolution']})")
        text += f". Target (dem/shell lower at that cost): {'met' if s['dem_lower'] else 'not met'}."
        lines.append(text)
    lines += ["", "![error against wall time](accuracy.png)", ""]
    return "\n".join(lines)


def _plot(records: Sequence[AccuracyRecord], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = _cases(records)
    columns = min(len(cases), 2)
    rows_n = math.ceil(len(cases) / columns)
    fig, axes = plt.subplots(rows_n, columns, figsize=(6 * columns, 4.2 * rows_n), squeeze=False)
    styles = {"dem/shell": ("C0", "o"), "bpm/rotational": ("k", "s")}
    for ax, case in zip(axes.ravel(), cases):
        rows = [r for r in records if r.case == case]
        for style, (colour, marker) in styles.items():
            mine = sorted((r for r in rows if r.style == style), key=lambda r: r.wall_time_s)
            if not mine:
                continue
            t = [r.wall_time_s for r in mine]
            e = [max(abs(r.error), 1e-12) * 100 for r in mine]
            ax.plot(t, e, marker=marker, color=colour, label=style,
                    ls="--" if style == "bpm/rotational" else "-")
            for r, x, y in zip(mine, t, e):
                ax.annotate(r.resolution, (x, y), fontsize=7, xytext=(3, 3),
                            textcoords="offset points", color=colour)
        front = [rows[k] for k in pareto_front([(r.wall_time_s, abs(r.error)) for r in rows])]
        ax.step([r.wall_time_s for r in front], [max(abs(r.error), 1e-12) * 100 for r in front],
                where="post", color="0.6", lw=4, alpha=0.4, label="Pareto front")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("|error| (%)")
        ax.set_title(CASE_TITLES.get(case, case), fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    for ax in axes.ravel()[len(cases):]:
        ax.set_visible(False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_accuracy_report(records: Sequence[AccuracyRecord], out: Path) -> list[dict]:
    """Write ``accuracy.json`` (records and equal-cost summaries), ``accuracy.md`` (table)
    and ``accuracy.png`` (log-log |error| against wall time, a panel per case, with its
    Pareto front); returns the equal-cost summaries (see :func:`equal_cost`)."""
    if not records:
        raise ValueError("no records to report")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    summaries = [s for s in (equal_cost(records, case) for case in _cases(records)) if s]
    (out / "accuracy.json").write_text(json.dumps(
        {"records": [asdict(r) for r in records], "equal_cost": summaries}, indent=2,
        allow_nan=False) + "\n")
    (out / "accuracy.md").write_text(_markdown(records, summaries))
    _plot(records, out / "accuracy.png")
    return summaries
