"""Plastic dem/shell bonds against theory: a strip pulled to fracture, and a bond bent
into a plastic hinge. Writes tension.png and hinge.png (and the decks) into --out.

    python examples/plastic_strip/run.py [--out results/plastic_strip]

Tension: a 10-link A6063-T6 strip (Ludwik, 9 points, fracture at 12 %) clamped at one
end and pulled slowly at the other (fix move); the pull force against the closed-form
nominal Ludwik curve sigma~(ln(1+e))/(1+e) A0 while the strain is uniform. Past the
nominal force's maximum (Considere: d sigma~/d eps~ = sigma~, eps~ = 5.8 % here) the
strip necks: one link takes the strain and breaks when it reaches the fracture strain.
Hinge: one bond of the `perfect` law bent by a prescribed rotation, unloaded and bent
again; moment against the rectangular section's M/M_y = 1.5 (1 - (k_y/k)^2/3) and the
elastic unloading slope.
"""

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from demshell import theory
from demshell.generate import ALUMINIUM_A6063_T6, ShellModel, plate, write_data, write_deck
from demshell.runner import run_lammps
from demshell.section import critical_timestep

E, SY, K, N, EPS_F = 69.7e9, 195e6, 142e6, 0.2, 0.12
H, WIDTH, LINK = 0.6e-3, 1e-3, 1e-3


def with_law(deck: Path, law: str) -> None:
    lines = [line + " " + law if line.startswith("bond_coeff") else line
             for line in deck.read_text().splitlines()]
    deck.write_text("\n".join(lines) + "\n")


def tension(out: Path) -> None:
    nx, speed = 11, 0.5
    model = plate(nx=nx, ny=1, dx=LINK, dy=WIDTH, thickness=H, material=ALUMINIUM_A6063_T6)
    length = (nx - 1) * LINK
    dt = 0.5 * critical_timestep(model)
    steps = int(1.15 * EPS_F * length / speed / dt)
    sample = max(steps // 2000, 1)
    run = "\n".join([
        "group mobile subtract all clamped loaded",
        f"timestep {dt!r}",
        "fix integrate mobile nve/bpm/sphere",
        f"fix pull loaded move linear {speed!r} 0 0",
        "compute pull loaded reduce sum fx",
        "compute links all bond/local b1",
        "compute most all reduce max c_links inputs local",
        f"variable strain equal (xcm(loaded,x)-{length!r})/{length!r}",
        "variable force equal -c_pull",
        f"fix record all ave/time {sample} 1 {sample} v_strain v_force c_most file tension.dat "
        "format ' %.12g'",
        "thermo_style custom step v_strain v_force",
        f"thermo {steps // 10}",
        f"run {steps}",
    ]) + "\n"
    info = write_data(model, out / "tension.data")
    deck = out / "tension.in"
    write_deck(model, deck, data_file="tension.data", bond_types=info["bond_types"], run_block=run)
    with_law(deck, f"plastic ludwik {SY!r} {K!r} {N!r} layers 9 fracture {EPS_F!r} damping 0.3")
    run_lammps(deck, cwd=out, log=out / "tension.log")
    strain, force, most = np.loadtxt(out / "tension.dat", comments="#", usecols=(1, 2, 3)).T
    intact = force > 0.0
    peak = int(np.argmax(force))
    curve = np.linspace(0.0, EPS_F, 400)
    closed = theory.ludwik_nominal_stress(curve, E=E, sigma_y=SY, K=K, n=N) * WIDTH * H
    uniform = intact & (strain > 2 * SY / E) & (np.arange(len(strain)) < peak)
    ref = theory.ludwik_nominal_stress(strain[uniform], E=E, sigma_y=SY, K=K, n=N) * WIDTH * H
    worst = np.abs(force[uniform] / ref - 1).max()
    last = np.nonzero(intact)[0][-1]
    print(f"tension: largest force error from yield to the force maximum (strain "
          f"{strain[peak]:.4f}) {100 * worst:.3f} %; broke at mean strain {strain[last + 1]:.4f}, "
          f"its most stretched link at {most[last]:.4f} just before (fracture strain {EPS_F})")
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(curve * 100, closed, "k-", lw=1, label="Ludwik, closed form")
    ax.plot(strain[intact] * 100, force[intact], "r.", ms=2, label="dem/shell strip (mean strain)")
    ax.plot(most[intact] * 100, force[intact], "b.", ms=1, label="against its most stretched link")
    ax.axvline(EPS_F * 100, color="grey", ls=":", label="fracture strain")
    ax.set_xlabel("nominal strain (%)")
    ax.set_ylabel("pull force (N)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "tension.png", dpi=120)
    plt.close(fig)


def hinge(out: Path) -> None:
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY, lammps

    model = ShellModel(positions=np.array([[0.0, 0.0, 0.0], [LINK, 0.0, 0.0]]),
                       normals=np.array([[0.0, 0.0, 1.0]] * 2), areas=np.full(2, LINK * WIDTH),
                       bonds=np.array([[0, 1]]), bond_widths=np.array([WIDTH]), thickness=H,
                       material=ALUMINIUM_A6063_T6, diameter=LINK)
    info = write_data(model, out / "hinge.data")
    deck = out / "hinge.in"
    write_deck(model, deck, data_file=(out / "hinge.data").resolve(), bond_types=info["bond_types"])
    with_law(deck, f"plastic perfect stress {SY!r} fracture no")
    kb = E * WIDTH * H**3 / (12 * LINK)
    theta_y = 2 * SY * LINK / (E * H)
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    lmp.file(str(deck))
    lmp.command("compute bl all bond/local b5 b9")
    path = np.concatenate([np.linspace(0, 8, 160), np.linspace(8, 5, 30), np.linspace(5, 12, 70)])
    points = []
    for k, ratio in enumerate(path):
        j = int(np.nonzero(lmp.numpy.extract_atom("id") == 2)[0][0])
        half = 0.5 * ratio * theta_y
        lmp.numpy.extract_atom("quat")[j] = [math.cos(half), 0.0, math.sin(half), 0.0]
        lmp.command(f"reset_timestep {k}")
        lmp.command("run 0 post no")
        row = np.array(lmp.numpy.extract_compute("bl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)).ravel()
        points.append((row[0] / theta_y, row[1] / (kb * theta_y)))
    lmp.close()
    points = np.array(points)
    loading = np.r_[np.ones(160, bool), np.zeros(30, bool), np.ones(70, bool)]
    first = points[:160]
    expected = theory.perfect_plastic_moment_ratio(first[:, 0])
    worst = np.abs(first[1:, 1] - expected[1:]).max() / 1.5
    print(f"hinge: largest moment error on the first loading {100 * worst:.2e} % of M_p; "
          f"M/M_y at 8 k_y {first[-1, 1]:.4f} (theory {theory.perfect_plastic_moment_ratio(8.0):.4f})")
    ratio = np.linspace(0, 12, 300)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(ratio, theory.perfect_plastic_moment_ratio(ratio), "k-", lw=1,
            label="1.5 (1 - (k_y/k)^2 / 3)")
    ax.plot(points[loading, 0], points[loading, 1], "r.", ms=3, label="dem/shell, loading")
    ax.plot(points[~loading, 0], points[~loading, 1], "b.", ms=3, label="unloading (slope k_b)")
    ax.axhline(1.5, color="grey", ls=":", label="M_p = 1.5 M_y")
    ax.set_xlabel("curvature / yield curvature")
    ax.set_ylabel("M / M_y")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "hinge.png", dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/plastic_strip"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    tension(args.out)
    hinge(args.out)
    print(f"plots: {args.out / 'tension.png'}, {args.out / 'hinge.png'}")


if __name__ == "__main__":
    main()
