"""Signal helpers over sampled series (layer 3: plain numpy, no I/O, no config).

One definition each of the discrete second difference, the top-hat smoothing and the
crossings of a level, for the plate drive, the continuum output and the particle analysis.
Units are those of the inputs: ``dt`` and ``t`` in s, ``width`` in s.
"""

from __future__ import annotations

import math

import numpy as np


def _copy_ends(a: np.ndarray) -> np.ndarray:
    a[0], a[-1] = a[1], a[-2]
    return a


def second_difference(y: np.ndarray, dt: float, periodic: bool = False) -> np.ndarray:
    """Central second difference (y[k+1] - 2 y[k] + y[k-1]) / dt^2 of samples ``dt`` apart.

    ``periodic``: the samples are one period (wrap around); otherwise the two end values are
    copied from their neighbours, and fewer than 3 samples give NaN.
    """
    y = np.asarray(y, float)
    if periodic:
        return (np.roll(y, -1) - 2.0 * y + np.roll(y, 1)) / dt**2
    a = np.full_like(y, np.nan)
    if y.size >= 3:
        a[1:-1] = (y[2:] - 2.0 * y[1:-1] + y[:-2]) / dt**2
        _copy_ends(a)
    return a


def second_difference_at(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Second derivative of ``y`` sampled at the (not necessarily uniform) times ``t``.

    The three-point second difference 2 ((y2-y1)/h1 - (y1-y0)/h0) / (h0+h1), i.e. the
    triangle average of y'' over [t-h0, t+h1]; end values copied from neighbours.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    h = np.diff(t)
    a = np.full_like(y, np.nan)
    if y.size >= 3:
        a[1:-1] = 2.0 * ((y[2:] - y[1:-1]) / h[1:] - (y[1:-1] - y[:-2]) / h[:-1]) / (h[1:] + h[:-1])
        _copy_ends(a)
    return a


def tophat(y: np.ndarray, dt: float, width: float, periodic: bool = False) -> np.ndarray:
    """Convolve samples ``dt`` apart with a centred top-hat of ``width`` seconds.

    The top-hat is exact for non-integer widths (end samples weighted fractionally) and
    normalised, so the integral of the signal (the velocity jump of an impulse) is kept.
    ``periodic``: the samples wrap around; otherwise the end values are held.
    """
    y = np.asarray(y, float)
    if width <= 0.0:
        return y.copy()
    half = 0.5 * width / dt  # half width in samples
    m = int(math.floor(half + 0.5))
    offs = np.arange(-m, m + 1)
    w = np.clip(half + 0.5 - np.abs(offs), 0.0, 1.0)
    w /= w.sum()
    if periodic:
        out = np.zeros_like(y)
        for o, wi in zip(offs, w):
            out += wi * np.roll(y, -o)
        return out
    padded = np.pad(y, m, mode="edge")
    return np.convolve(padded, w[::-1], mode="valid")


def line_crossings(track: np.ndarray, t: np.ndarray, z: np.ndarray,
                   level: float) -> tuple[np.ndarray, np.ndarray]:
    """Crossings of z = ``level`` between consecutive samples of the same track.

    ``track``, ``t``, ``z`` are one sample each, ordered by track and then time. Returns
    (time, sign) per crossing: sign +1 downward, -1 upward; the time is interpolated
    linearly within the sample interval. A sample exactly at the level counts as above.
    """
    track = np.asarray(track)
    t = np.asarray(t, float)
    zr = np.asarray(z, float) - level
    same = track[1:] == track[:-1]
    za, zb = zr[:-1], zr[1:]
    down = same & (za >= 0) & (zb < 0)
    up = same & (za < 0) & (zb >= 0)
    hit = down | up
    f = za[hit] / (za[hit] - zb[hit])
    tc = t[:-1][hit] + f * (t[1:][hit] - t[:-1][hit])
    return tc, np.where(down[hit], 1.0, -1.0)
