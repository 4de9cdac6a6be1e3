"""Elastic dem/shell lattices against closed-form beam and plate theory (real LAMMPS runs)."""

import pytest

from demshell import verify


def test_narrow_cantilever_tip_deflection(tmp_path):
    c = verify.cantilever_static(workdir=tmp_path, nx=21, ny=1, length=20e-3, width=1e-3)
    print(c)
    assert c.details["last_change"] < 1e-5, "damped run did not reach the static state"
    assert abs(c.rel_error) < 0.01


def test_wide_cantilever_without_poisson_coupling(tmp_path):
    """Without fix dem/shell/poisson the lattice has D = E h^3/12: the wide plate
    deflects like the narrow beam, (1 - nu^2) stiffer than plate theory says."""
    c = verify.cantilever_static(workdir=tmp_path, nx=21, ny=11, length=20e-3, width=10e-3)
    wide = c.details["wide_theory"]
    print(c, f"| plate theory (1-nu^2) P L^3/(3EI) = {wide:.6g} m, "
             f"ratio measured/plate theory = {c.measured / wide:.4f}")
    assert c.details["last_change"] < 1e-5
    assert abs(c.rel_error) < 0.01


def test_first_bending_frequency(tmp_path):
    c = verify.cantilever_frequency(workdir=tmp_path, nx=21)
    print(c)
    assert abs(c.rel_error) < 0.02


def test_axial_wave_speed(tmp_path):
    c = verify.axial_wave_speed(workdir=tmp_path, nx=101)
    print(c)
    assert abs(c.rel_error) < 0.02


def test_plate_twist(tmp_path):
    c = verify.plate_twist(workdir=tmp_path, n=11)
    print(c)
    assert c.details["last_change"] < 1e-5
    assert abs(c.rel_error) < 0.03
