"""The free surface h(x) of a layer, its spatial spectrum, and the pattern measures of
wide cells (subharmonic waves, period doubling, density inversion, convection rolls).

Definitions (docs/analysis.md, "Wide cells"):

* **surface height** h(x): in each column of a nu(z, x) map, the bulk value is the
  column's largest nu; h is the height where nu, coming down from the top, first rises
  to ``fraction`` (default 1/2) of that bulk value, linearly interpolated between bins.
  An empty column (all nu below ``empty``) has h = 0.
* **spectrum**: |FFT|^2 of h - mean(h) over x (no window: a periodic cell is exact; in a
  walled cell the lowest modes leak a little); wavenumber k = 2 pi m / L.
* **f/2 standing wave**: h sampled once per drive cycle at a fixed phase, h_n(x); its
  alternating part a(x) = mean_n (-1)^n (h_n - mean_x h_n) is the subharmonic pattern
  (a harmonic, period-1 pattern cancels); amplitude = rms_x a, wavelength from the
  spectrum peak of a.
* **period doubling** of a force series F(t) sampled ``n`` times a cycle: the rms of
  F(t + T) - F(t) over the rms of F - mean (0: period 1; of order 1: period 2 or
  chaotic).
* **density inversion** of a profile nu(z): the ratio of the densest bin to the least
  dense bin below it; > 1 only when a dense layer floats on a dilute one.
* **rolls**: sign changes along x of the time-averaged vertical mass flux at mid-layer
  (periodic x: the wrap-around counts too), where |flux| exceeds ``threshold`` of its
  peak.

Pure numpy; lengths in any unit (bins of ``dx``).
"""

from __future__ import annotations

import numpy as np


def surface_height(nu: np.ndarray, z: np.ndarray, fraction: float = 0.5, empty: float = 1e-3) -> np.ndarray:
    """h(..., x) of maps ``nu`` (..., nz, nx) on bin centres ``z`` (see the module doc)."""
    nu = np.nan_to_num(np.asarray(nu, float))
    z = np.asarray(z, float)
    bulk = nu.max(axis=-2, keepdims=True)
    thr = fraction * bulk
    above = nu >= thr  # (..., nz, nx)
    nz = nu.shape[-2]
    # highest bin index at or above the threshold
    idx = np.where(above, np.arange(nz)[:, None], -1).max(axis=-2)
    i = np.clip(idx, 0, nz - 1)
    j = np.clip(i + 1, 0, nz - 1)
    take = lambda a, k: np.take_along_axis(a, k[..., None, :], axis=-2)[..., 0, :]  # noqa: E731
    n0, n1, t = take(nu, i), take(nu, j), take(thr, np.zeros_like(i))
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where((j > i) & (n0 > n1), (n0 - t) / (n0 - n1), 0.0)
    f = np.clip(f, 0.0, 1.0)
    h = z[i] + f * (z[j] - z[i])
    return np.where(bulk[..., 0, :] > empty, h, 0.0)


def height_spectrum(h: np.ndarray, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """(k [rad / length], power) of h(..., x) - mean over x; k = 2 pi m / (nx dx), m >= 0."""
    h = np.asarray(h, float)
    dh = h - h.mean(axis=-1, keepdims=True)
    p = np.abs(np.fft.rfft(dh, axis=-1)) ** 2 / h.shape[-1] ** 2
    k = 2.0 * np.pi * np.fft.rfftfreq(h.shape[-1], dx)
    return k, p


def dominant_wavelength(h: np.ndarray, dx: float) -> float:
    """Wavelength 2 pi / k of the strongest non-zero mode of h(x) (NaN for a flat h)."""
    k, p = height_spectrum(h, dx)
    if p.ndim > 1:
        p = p.mean(axis=tuple(range(p.ndim - 1)))
    if p.size < 2 or not np.any(p[1:] > 0):
        return float("nan")
    m = 1 + int(np.argmax(p[1:]))
    return float(2.0 * np.pi / k[m])


def subharmonic_pattern(h_strobe: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(alternating part a(x), steady part s(x)) of h sampled once a cycle, (n_cycles, nx)."""
    hs = np.asarray(h_strobe, float)
    d = hs - hs.mean(axis=-1, keepdims=True)
    n = d.shape[0] - d.shape[0] % 2  # an even number of cycles: a steady part cancels exactly
    if n < 2:
        raise ValueError("subharmonic_pattern needs at least two cycles")
    sign = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)[:, None]
    return (sign * d[:n]).mean(axis=0), d[:n].mean(axis=0)


def subharmonic_amplitude(h_strobe: np.ndarray) -> float:
    """rms over x of the alternating (f/2) part of h sampled once a cycle."""
    a, _ = subharmonic_pattern(h_strobe)
    return float(np.sqrt(np.mean(a * a)))


def period_doubling(force: np.ndarray, samples_per_cycle: int) -> float:
    """rms(F(t+T) - F(t)) / rms(F - mean) over whole cycles (see the module doc)."""
    f = np.asarray(force, float)
    n = samples_per_cycle
    m = (f.size // n) * n
    if m < 2 * n:
        raise ValueError("period_doubling needs at least two cycles")
    f = f[:m]
    d = f[n:] - f[:-n]
    ref = np.sqrt(np.mean((f - f.mean()) ** 2))
    return float(np.sqrt(np.mean(d * d)) / ref) if ref > 0 else 0.0


def density_inversion(nu_z: np.ndarray) -> float:
    """max nu over the least dense bin below the densest one (1: no inversion)."""
    nu = np.asarray(nu_z, float)
    i = int(np.argmax(nu))
    if i == 0:
        return 1.0
    lo = float(nu[: i + 1].min())
    return float(nu[i] / lo) if lo > 0 else float("inf")


def roll_count(flux_x: np.ndarray, periodic: bool, threshold: float = 0.2) -> int:
    """Number of convection rolls along x from the vertical mass flux at one height: sign
    changes between bins where |flux| > threshold x its peak (weak bins are skipped)."""
    q = np.asarray(flux_x, float)
    peak = float(np.max(np.abs(q))) if q.size else 0.0
    if peak <= 0:
        return 0
    s = np.sign(q[np.abs(q) > threshold * peak])
    if s.size < 2:
        return 0
    n = int(np.count_nonzero(s[1:] != s[:-1]))
    if periodic and s[0] != s[-1]:
        n += 1
    return n
