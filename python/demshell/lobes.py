"""Lobes of a displacement profile along a tube, by topographic prominence."""

from __future__ import annotations

import numpy as np

__all__ = ["find_lobes"]


def find_lobes(z0: np.ndarray, w: np.ndarray, *, prominence: float,
               signed: bool = False) -> list[tuple[float, float]]:
    """Lobes of a displacement profile along a tube: (position, amplitude) of every peak
    of `w` with a topographic prominence of at least `prominence`, ordered by position.

    The prominence of a peak is its height above the higher of the two lowest points
    between it and the nearest higher ground on either side (the profile's ends count as
    zero, so a lobe at an end is measured from zero there), as in
    ``scipy.signal.find_peaks``. Unlike a threshold on `w`, it does not count the ripples
    of a uniform bulge as folds. With `signed`, troughs (inward lobes) count too, with
    a negative amplitude. Used by the square tube's fold count
    (:func:`demshell.impact_square.square_folds`).

    Parameters
    ----------
    z0 : numpy.ndarray
        Original position of each station along the tube.
    w : numpy.ndarray
        Displacement at each station (outward positive).
    prominence : float
        Least prominence of a lobe (for example one wall thickness).
    signed : bool
        Count inward lobes (troughs of `w`) too.
    """
    z0 = np.asarray(z0, dtype=float)
    w = np.asarray(w, dtype=float)
    if z0.shape != w.shape or z0.ndim != 1:
        raise ValueError(f"z0 and w must be 1-D of one length, got {z0.shape} and {w.shape}")
    if not prominence > 0:
        raise ValueError(f"prominence = {prominence!r} must be > 0")
    order = np.argsort(z0)
    z0, w = z0[order], w[order]
    found = []
    for sign in ((1.0, -1.0) if signed else (1.0,)):
        y = np.concatenate([[0.0], sign * w, [0.0]])
        for k in range(1, len(y) - 1):
            # a peak, or the first point of a plateau that falls on its right
            if not (y[k] > y[k - 1] and y[k] >= y[k + 1]):
                continue
            right = k + 1
            while right < len(y) - 1 and y[right] == y[k]:
                right += 1
            if y[right] > y[k]:
                continue
            bases = []
            for step in (-1, 1):
                j, low = k, y[k]
                while 0 <= j + step < len(y):
                    j += step
                    if y[j] > y[k]:
                        break
                    low = min(low, y[j])
                bases.append(low)
            if y[k] - max(bases) >= prominence:
                mid = (k + right - 1) // 2           # the middle of a plateau
                found.append((float(z0[mid - 1]), float(sign * y[k])))
    return sorted(found)
