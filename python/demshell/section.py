"""Spring constants of a ``dem/shell`` bond and the Gershgorin bound of the time step.

Mirrors ``Section`` in ``src/dem_shell_kernel.h`` (paper eqs. 2 and 4, plus the in-plane
bending spring of the link's own strip); keep the two in step.

The critical time step itself is LAMMPS' to estimate: ``bond_style dem/shell`` finds the
largest frequency of the structure as it is (its bonds' tangents, the Poisson coupling,
contacts) at every run's setup, and ``fix dem/shell/timestep`` sets the step from it
(:func:`demshell.runner.timestep_estimate` asks for it from Python). The bound here,
:func:`critical_timestep`, is the bonds' Gershgorin bound, which the bond style prints
beside its estimate (with ``poisson``, the same bound as the bond style's): it is kept
only as the rule of the decks' default step (``TIMESTEP_SAFETY`` of it in :mod:`demshell.scenes` and
:mod:`demshell.verify`), so that the shipped scenes' results stay as they are until their
default moves to a fraction of LAMMPS' estimate (``timestep_fraction``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import ShellModel


@dataclass(frozen=True)
class BondStiffness:
    """Spring constants of bonds of rest length ``d0`` (arrays broadcast)."""

    normal: np.ndarray        # E db h / d0
    shear: np.ndarray         # 2 G db h / d0
    twist: np.ndarray         # G db h^3 / (6 d0)
    bending: np.ndarray       # E db h^3 / (12 d0)
    inplane: np.ndarray       # E h db^3 / (12 d0)


def bond_stiffness(*, E, nu, thickness, width, d0) -> BondStiffness:
    """Spring constants of ``dem/shell`` bonds.

    Parameters
    ----------
    E : float or array_like
        Young's modulus (Pa), per bond if an array.
    nu : float or array_like
        Poisson ratio, per bond if an array.
    thickness : float or array_like
        Shell thickness h (m), per bond if an array.
    width, d0 : array_like
        Section width db and rest length of each bond (m).
    """
    E = np.asarray(E, dtype=float)
    nu = np.asarray(nu, dtype=float)
    width = np.asarray(width, dtype=float)
    d0 = np.asarray(d0, dtype=float)
    G = E / (2.0 * (1.0 + nu))
    h = np.asarray(thickness, dtype=float)
    return BondStiffness(
        normal=E * width * h / d0,
        shear=2.0 * G * width * h / d0,
        twist=G * width * h**3 / (6.0 * d0),
        bending=E * width * h**3 / (12.0 * d0),
        inplane=E * h * width**3 / (12.0 * d0),
    )


def critical_timestep(model: ShellModel, *, poisson: bool = False) -> float:
    """Gershgorin bound of the highest angular frequency turned into a time step 2/omega_max
    (the decks' default rule; LAMMPS' undamped estimate is 1.44-1.50 times it, see the module).

    Gershgorin's bound on each particle's row of the mass-scaled stiffness matrix
    (translation: normal and shear springs; rotation: rotational springs plus the shear
    spring's lever d0/2 and its coupling to translation), with the rotary inertia
    0.4 m r^2 of ``fix nve/dem/shell`` (and ``nve/bpm/sphere``) and r = diameter / 2. The bound is an
    over-estimate of omega_max, so the step is on the safe side. Each bond uses its own
    material, thickness and stiffness factor. With `poisson` (``fix dem/shell/poisson``
    in the deck) the normal and out-of-plane bending stiffnesses are raised by
    1/(1 - nu), as the bond style's own estimate does.
    """
    nu = model.bond_nu
    k = bond_stiffness(E=model.bond_E, nu=nu, thickness=model.section_thickness,
                       width=model.bond_widths, d0=model.bond_lengths)
    if poisson:
        coupling = 1.0 / (1.0 - nu)
        k = BondStiffness(normal=coupling * k.normal, shear=k.shear, twist=k.twist,
                          bending=coupling * k.bending, inplane=k.inplane)
    mass = model.masses
    inertia = 0.1 * mass * model.diameter**2
    d0 = model.bond_lengths
    k_trans = np.maximum(k.normal, k.shear)
    # an offset strip adds kn e^2 to the in-plane bending and couples it to the stretch by
    # kn e, counted with the shear's coupling (an upper bound, as the bond style's)
    e = np.abs(model.section_offsets)
    k_rot = (np.maximum.reduce([k.twist, k.bending, k.inplane + k.normal * e**2])
             + k.shear * d0**2 / 4.0)
    k_coupling = k.shear * d0 / 2.0 + k.normal * e
    row_t = np.zeros(len(mass))
    row_r = np.zeros(len(mass))
    for end, other in ((0, 1), (1, 0)):
        i, j = model.bonds[:, end], model.bonds[:, other]
        np.add.at(row_t, i, k_trans / mass[i] + k_trans / np.sqrt(mass[i] * mass[j])
                  + 2.0 * k_coupling / np.sqrt(mass[i] * inertia[i]))
        np.add.at(row_r, i, k_rot / inertia[i] + k_rot / np.sqrt(inertia[i] * inertia[j])
                  + 2.0 * k_coupling / np.sqrt(inertia[i] * mass[i]))
    omega_max = np.sqrt(max(row_t.max(), row_r.max()))
    return float(2.0 / omega_max)
