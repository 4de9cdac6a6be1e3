"""Material-point references for the tube-crush investigation (doc/studies/tube_crush.md).

Two models of one point of a plane-stress shell wall, driven along a strain path:

* :func:`box_point_stress` - what ``bond_style dem/shell`` does with ``plastic ludwik``
  and ``fix dem/shell/poisson``: an x-link and a y-link through the point, each a 1-D
  Ludwik fibre (true strain ln(1 + u), radial return) fed with its plane-stress
  equivalent strain u = (eps_own + nu eps_other) / (1 - nu^2) (nominal strains, as the
  kernel); true stresses are returned.
* :class:`J2PlaneStress` - J2 (von Mises) plane-stress flow theory with isotropic
  Ludwik hardening on the equivalent plastic strain, backward-Euler return mapping
  (Simo & Taylor 1986) in true (logarithmic) strain, the reference of the coupled law
  ``plastic ludwik ... coupled``.

Both are pure Python/numpy and slow; they serve the investigation and the tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Ludwik", "J2PlaneStress", "LudwikFibre", "box_point_stress", "uniaxial_path",
           "tangent", "axisymmetric_bifurcation"]


@dataclass(frozen=True)
class Ludwik:
    E: float = 69.7e9
    nu: float = 0.3
    sigma_y: float = 195e6
    K: float = 142e6
    n: float = 0.2

    def flow(self, alpha: float) -> float:
        return self.sigma_y + self.K * max(alpha, 0.0) ** self.n

    def slope(self, alpha: float) -> float:
        return self.K * self.n * alpha ** (self.n - 1.0) if alpha > 0 else math.inf


class LudwikFibre:
    """One 1-D fibre of ``plastic ludwik`` (true strain, radial return)."""

    def __init__(self, mat: Ludwik):
        self.mat = mat
        self.eps_p = 0.0
        self.alpha = 0.0

    def stress(self, eps_true: float, commit: bool = True) -> float:
        m = self.mat
        trial = m.E * (eps_true - self.eps_p)
        if abs(trial) <= m.flow(self.alpha):
            return trial
        # |trial| - E d = flow(alpha + d)
        lo, hi = 0.0, (abs(trial) - m.sigma_y) / m.E
        for _ in range(200):
            d = 0.5 * (lo + hi)
            if abs(trial) - m.E * d - m.flow(self.alpha + d) > 0:
                lo = d
            else:
                hi = d
        d = 0.5 * (lo + hi)
        s = math.copysign(1.0, trial)
        if commit:
            self.eps_p += s * d
            self.alpha += d
        return trial - s * m.E * d


def box_point_stress(fx: LudwikFibre, fy: LudwikFibre, ex: float, ey: float, commit=True):
    """Stresses (true, of the x and y links) of the current model at nominal strains ex, ey."""
    m = fx.mat
    c = 1.0 / (1.0 - m.nu**2)
    ux = c * (ex + m.nu * ey)
    uy = c * (ey + m.nu * ex)
    return (fx.stress(math.log1p(ux), commit), fy.stress(math.log1p(uy), commit))


class J2PlaneStress:
    """J2 plane-stress point, normal components only (sigma_xy = 0), true strains.

    State: plastic strains (ep_x, ep_y) and equivalent plastic strain alpha.
    sigma = C (eps - ep), C plane-stress elastic; f = sigma_bar - flow(alpha),
    sigma_bar^2 = sx^2 - sx sy + sy^2; associated flow, eps_p' = gamma' P sigma,
    alpha' = gamma' (2/3) sigma_bar. Return mapping in the eigen-coordinates of C and P:
    s_+ = (sx + sy)/sqrt2 (C: E/(1-nu), P: 1/3), s_- = (sx - sy)/sqrt2 (C: E/(1+nu), P: 1).
    """

    def __init__(self, mat: Ludwik):
        self.mat = mat
        self.ep = np.zeros(2)
        self.alpha = 0.0

    def elastic(self) -> np.ndarray:
        m = self.mat
        c = m.E / (1 - m.nu**2)
        return c * np.array([[1.0, m.nu], [m.nu, 1.0]])

    def stress(self, eps, commit: bool = True) -> np.ndarray:
        m = self.mat
        eps = np.asarray(eps, dtype=float)
        trial = self.elastic() @ (eps - self.ep)
        sp, sm = (trial[0] + trial[1]) / math.sqrt(2), (trial[0] - trial[1]) / math.sqrt(2)
        def bar(g):
            a = sp / (1 + g * m.E / (3 * (1 - m.nu)))
            b = sm / (1 + g * m.E / (1 + m.nu))
            return math.sqrt(0.5 * a * a + 1.5 * b * b), a, b
        sbar, _, _ = bar(0.0)
        if sbar <= m.flow(self.alpha):
            return trial
        lo, hi = 0.0, 1.0
        while bar(hi)[0] - m.flow(self.alpha + 2 / 3 * hi * bar(hi)[0]) > 0:
            hi *= 2
        for _ in range(300):
            g = 0.5 * (lo + hi)
            sb = bar(g)[0]
            if sb - m.flow(self.alpha + 2 / 3 * g * sb) > 0:
                lo = g
            else:
                hi = g
        g = 0.5 * (lo + hi)
        sb, a, b = bar(g)
        sigma = np.array([(a + b) / math.sqrt(2), (a - b) / math.sqrt(2)])
        if commit:
            self.ep = eps - np.linalg.solve(self.elastic(), sigma)
            self.alpha += 2 / 3 * g * sb
        return sigma


def uniaxial_path(model: str, strains, mat: Ludwik = Ludwik()):
    """Drive a point in uniaxial axial stress (hoop stress 0, as on a free tube wall):
    axial nominal strain ex from `strains` (negative: compression), hoop strain solved.

    Returns a dict of arrays: ex, ey (nominal), sx, sy (true), and for the current model
    the hoop link's equivalent strain and whether it yielded; for J2 alpha and ep."""
    import copy

    from scipy.optimize import brentq

    out = {k: [] for k in ("ex", "ey", "sx", "sy", "state")}
    if model == "box":
        fx, fy = LudwikFibre(mat), LudwikFibre(mat)
        point = (fx, fy)
    else:
        point = J2PlaneStress(mat)
    ey = 0.0
    for ex in strains:
        def hoop(e, _ex=ex):
            if model == "box":
                gx, gy = copy.deepcopy(fx), copy.deepcopy(fy)
                return box_point_stress(gx, gy, _ex, e)[1]
            p = copy.deepcopy(point)
            return p.stress([math.log1p(_ex), math.log1p(e)])[1]
        lo, hi = ey - 0.05, ey + 0.05
        ey = brentq(hoop, lo, hi, xtol=1e-15, rtol=1e-14)
        if model == "box":
            sx, sy = box_point_stress(fx, fy, ex, ey)
            state = (fx.alpha, fy.alpha)
        else:
            sx, sy = point.stress([math.log1p(ex), math.log1p(ey)])
            state = (point.alpha, *point.ep)
        for k, v in zip(("ex", "ey", "sx", "sy", "state"), (ex, ey, sx, sy, state)):
            out[k].append(v)
    out["point"] = point
    return {k: (np.array(v) if k != "point" else v) for k, v in out.items()}


def tangent(model: str, point, ex: float, ey: float, dx: float = -1e-7, dy: float = 1e-7):
    """Incremental (loading-branch) stiffness d(sx, sy)/d(ex, ey) of a point at the strain
    (ex, ey), by one-sided differences with a compressive axial and a tensile hoop
    increment (both plastic loading at the axial-flow state). True stress per nominal strain."""
    import copy

    def s(a, b):
        p = copy.deepcopy(point)
        if model == "box":
            return np.array(box_point_stress(p[0], p[1], a, b))
        return p.stress([math.log1p(a), math.log1p(b)])

    s0 = s(ex, ey)
    col_x = (s(ex + dx, ey) - s0) / dx
    col_y = (s(ex, ey + dy) - s0) / dy
    L = np.column_stack([col_x, col_y])
    if model == "box":
        # a tensile hoop increment unloads the x-link (its equivalent strain ex + nu ey
        # shrinks); on the loading branch it depends on ex + nu ey only: Lxy = nu Lxx
        L[0, 1] = point[0].mat.nu * L[0, 0]
    return L


def axisymmetric_bifurcation(L: np.ndarray, *, radius: float, thickness: float):
    """Axisymmetric wrinkle of a cylinder in axial compression with tangent moduli L
    (x axial, y hoop): sigma(k) = h^2 Lxx k^2 / 12 + Lhat / (R^2 k^2), Lhat = Lyy - Lyx Lxy / Lxx
    the hoop stiffness at constant axial force (the mode's axial equilibrium), Lxx the
    bending stiffness (no hoop bending strain). Returns (sigma_min, wavelength at it, Lxx,
    Lhat, function sigma(wavelength))."""
    lxx = L[0, 0]
    lhat = L[1, 1] - L[1, 0] * L[0, 1] / lxx
    h, R = thickness, radius
    k4 = 12.0 * lhat / (lxx * h * h * R * R)
    k = k4 ** 0.25
    sig = h * h * lxx * k * k / 12 + lhat / (R * R * k * k)
    def at(wavelength):
        kk = 2 * math.pi / wavelength
        return h * h * lxx * kk * kk / 12 + lhat / (R * R * kk * kk)
    return sig, 2 * math.pi / k, lxx, lhat, at
