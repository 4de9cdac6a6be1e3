"""Closed-form beam and plate results used as references (SI units)."""

from __future__ import annotations

import math
import numbers
import numpy as np

__all__ = [
    "bar_wave_speed",
    "cantilever_frequency",
    "cantilever_tip_deflection",
    "plate_rigidity",
    "plate_wave_speed",
    "second_moment",
    "shear_modulus",
    "twist_curvature",
]

# Roots of cos(x) cosh(x) = -1 (clamped-free Euler-Bernoulli beam).
_CANTILEVER_BETA_L = (1.87510407, 4.69409113, 7.85475744, 10.99554073)


def _positive(name: str, value: float) -> float:
    x = float(value)
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return x


def _poisson(nu: float) -> float:
    x = float(nu)
    if not -1.0 < x < 0.5:
        raise ValueError(f"nu must be in the open interval (-1, 0.5), got {nu!r}")
    return x


def second_moment(width: float, thickness: float) -> float:
    """Second moment of area of a rectangular section, ``b h^3 / 12``.

    Parameters
    ----------
    width : float
        Section width b (m).
    thickness : float
        Section thickness h (m), in the bending direction.

    Returns
    -------
    float
        I (m^4).
    """
    return _positive("width", width) * _positive("thickness", thickness) ** 3 / 12.0


def cantilever_tip_deflection(
    *, load: float, length: float, E: float, I: float, nu: float = 0.0, wide: bool = False
) -> float:
    """Tip deflection of an end-loaded cantilever, ``P L^3 / (3 E I)``.

    Parameters
    ----------
    load : float
        Tip force P (N); its sign carries to the result.
    length : float
        Span L (m).
    E : float
        Young's modulus (Pa).
    I : float
        Second moment of area (m^4).
    nu : float, optional
        Poisson ratio, used only when `wide`.
    wide : bool, optional
        Plane-strain (wide plate) bending: the beam stiffness becomes
        ``E I / (1 - nu^2)``, so the deflection is multiplied by ``1 - nu^2``.

    Returns
    -------
    float
        Tip deflection (m).
    """
    delta = float(load) * _positive("length", length) ** 3 / (3.0 * _positive("E", E) * _positive("I", I))
    return delta * (1.0 - _poisson(nu) ** 2) if wide else delta


def cantilever_frequency(*, mode: int = 1, length: float, E: float, I: float, rho: float, area: float) -> float:
    """Angular natural frequency of a clamped-free Euler-Bernoulli beam.

    ``omega_n = (beta_n L)^2 sqrt(E I / (rho A L^4))``.

    Parameters
    ----------
    mode : int, optional
        Mode number, 1 to 4.
    length : float
        Span L (m).
    E : float
        Young's modulus (Pa).
    I : float
        Second moment of area (m^4).
    rho : float
        Density (kg/m^3).
    area : float
        Cross-section area A (m^2).

    Returns
    -------
    float
        omega_n (rad/s).

    Raises
    ------
    ValueError
        If `mode` is not 1, 2, 3 or 4, or a parameter is not positive.
    """
    if isinstance(mode, bool) or not isinstance(mode, numbers.Integral) or not 1 <= mode <= len(_CANTILEVER_BETA_L):
        raise ValueError(f"mode must be an integer 1..{len(_CANTILEVER_BETA_L)}, got {mode!r}")
    beta_l = _CANTILEVER_BETA_L[mode - 1]
    stiffness = _positive("E", E) * _positive("I", I)
    line_mass = _positive("rho", rho) * _positive("area", area)
    return beta_l**2 * math.sqrt(stiffness / (line_mass * _positive("length", length) ** 4))


def bar_wave_speed(E: float, rho: float) -> float:
    """Longitudinal wave speed in a slender bar, ``sqrt(E / rho)``.

    Parameters
    ----------
    E : float
        Young's modulus (Pa).
    rho : float
        Density (kg/m^3).

    Returns
    -------
    float
        Wave speed (m/s).
    """
    return math.sqrt(_positive("E", E) / _positive("rho", rho))


def plate_wave_speed(E: float, nu: float, rho: float) -> float:
    """In-plane longitudinal wave speed in a thin plate, ``sqrt(E / (rho (1 - nu^2)))``.

    Parameters
    ----------
    E : float
        Young's modulus (Pa).
    nu : float
        Poisson ratio.
    rho : float
        Density (kg/m^3).

    Returns
    -------
    float
        Wave speed (m/s).
    """
    return math.sqrt(_positive("E", E) / (_positive("rho", rho) * (1.0 - _poisson(nu) ** 2)))


def plate_rigidity(E: float, nu: float, h: float) -> float:
    """Flexural rigidity of a plate, ``D = E h^3 / (12 (1 - nu^2))``.

    Parameters
    ----------
    E : float
        Young's modulus (Pa).
    nu : float
        Poisson ratio.
    h : float
        Plate thickness (m).

    Returns
    -------
    float
        D (N m).
    """
    return _positive("E", E) * _positive("h", h) ** 3 / (12.0 * (1.0 - _poisson(nu) ** 2))


def shear_modulus(E: float, nu: float) -> float:
    """Shear modulus of an isotropic material, ``G = E / (2 (1 + nu))``.

    Parameters
    ----------
    E : float
        Young's modulus (Pa).
    nu : float
        Poisson ratio.

    Returns
    -------
    float
        G (Pa).
    """
    return _positive("E", E) / (2.0 * (1.0 + _poisson(nu)))


def twist_curvature(*, load: float, E: float, nu: float, h: float) -> float:
    """Uniform twist curvature of a plate under corner loads (1/m).

    A rectangular plate loaded only by corner forces of magnitude P with
    alternating sign (equivalently: supported at three corners, loaded at
    the fourth) is in pure twist with
    ``kappa = w_xy = P / (2 D (1 - nu))``, where ``D (1 - nu) = G h^3 / 6``.

    Parameters
    ----------
    load : float
        Corner force P (N); its sign carries to the result.
    E : float
        Young's modulus (Pa).
    nu : float
        Poisson ratio.
    h : float
        Plate thickness (m).

    Returns
    -------
    float
        Twist curvature (1/m).
    """
    return float(load) / (2.0 * plate_rigidity(E, nu, h) * (1.0 - _poisson(nu)))


def ludwik_true_stress(eps_true, *, E: float, sigma_y: float, K: float, n: float):
    """True stress of monotonic uniaxial loading with Ludwik hardening.

    Solves ``eps~ = sigma~/E + eps~_p`` with ``sigma~ = sigma_y + K eps~_p^n`` beyond
    yield (eqs. 16-19) by bisection, to round-off, independently of the C++ code.

    Parameters
    ----------
    eps_true : float or array_like
        True (logarithmic) strain, of either sign.
    E, sigma_y, K, n : float
        Young's modulus, yield stress, hardening coefficient and exponent.

    Returns
    -------
    numpy.ndarray
        True stress, with the sign of the strain.
    """
    eps = np.atleast_1d(np.asarray(eps_true, dtype=float))
    mag = np.abs(eps)
    out = E * mag
    plastic = out > sigma_y
    lo = np.zeros(plastic.sum())
    hi = mag[plastic].copy()
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        # residual of the elastic law at plastic strain mid: E (eps - mid) - flow stress
        g = E * (mag[plastic] - mid) - (sigma_y + K * mid**n)
        lo = np.where(g > 0.0, mid, lo)
        hi = np.where(g > 0.0, hi, mid)
    out[plastic] = sigma_y + K * (0.5 * (lo + hi)) ** n
    return np.sign(eps) * out


def ludwik_nominal_stress(eps, *, E: float, sigma_y: float, K: float, n: float):
    """Nominal stress sigma~/(1+eps) at nominal strain eps (monotonic loading)."""
    eps = np.asarray(eps, dtype=float)
    return ludwik_true_stress(np.log1p(eps), E=E, sigma_y=sigma_y, K=K, n=n) / (1.0 + eps)


def perfect_plastic_moment_ratio(curvature_ratio):
    """M / M_y of an elastic-perfectly-plastic rectangular section at kappa / kappa_y.

    ``M/M_y = kappa/kappa_y`` up to yield, ``1.5 (1 - (kappa_y/kappa)^2 / 3)`` beyond
    (eq. 10; tends to the shape factor 1.5).
    """
    k = np.abs(np.asarray(curvature_ratio, dtype=float))
    safe = np.maximum(k, 1.0)
    return np.sign(curvature_ratio) * np.where(k <= 1.0, k, 1.5 * (1.0 - 1.0 / (3.0 * safe**2)))


def ludwik_section_resultants(*, stretch: float, rotation: float, d0: float, thickness: float,
                              width: float, E: float, sigma_y: float, K: float, n: float,
                              points: int = 200) -> tuple[float, float]:
    """Normal force and bending moment of a link section under monotonic loading.

    Fibre strain (stretch + z rotation)/d0 through the thickness, nominal Ludwik stress,
    integrated with `points` Gauss-Legendre points over the initial section (the
    reference for the layered model's convergence).
    """
    x, w = np.polynomial.legendre.leggauss(points)
    z = 0.5 * thickness * x
    sigma = ludwik_nominal_stress((stretch + z * rotation) / d0, E=E, sigma_y=sigma_y, K=K, n=n)
    scale = 0.5 * thickness * width
    return float(scale * (w * sigma).sum()), float(scale * (w * sigma * z).sum())
