"""Mask-preserving spatial average, binning and horizontal average (SPEC §8.2-8.4).

Numerics only. Images are (nz, nx) arrays on a :class:`~granflow.fields.voronoi.PixelGrid`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage


def kernel_size(width: float, h: float) -> int:
    """Odd number of pixels of a top-hat ``width`` wide at pixel size ``h`` (>= 1)."""
    n = int(round(width / h))
    return n + 1 if n % 2 == 0 else n


def masked_average(nu: np.ndarray, mask: np.ndarray, size: int) -> np.ndarray:
    """Normalised convolution (K*(nu M))/(K*M) on the mask M, zero outside it.

    K is a separable square top-hat of ``size`` x ``size`` pixels (the 2 D x 2 D box;
    chosen over a disk because it is separable, O(pixels), and its effect on a horizontally
    averaged profile is a plain 2 D running mean in z). Pixels beyond the image count as
    outside the mask. A uniform field on M is returned unchanged on M, and nothing leaks
    outside M.
    """
    m = mask.astype(float)
    if size <= 1:
        return np.where(mask, nu, 0.0)
    num = ndimage.uniform_filter(np.where(mask, nu, 0.0), size=size, mode="constant", cval=0.0)
    den = ndimage.uniform_filter(m, size=size, mode="constant", cval=0.0)
    out = np.zeros_like(num)
    ok = mask & (den > 1e-12)
    out[ok] = num[ok] / den[ok]
    return out


def masked_averages(images: np.ndarray, mask: np.ndarray, size: int) -> np.ndarray:
    """:func:`masked_average` of each image of a stack (C, nz, nx) on one mask (K*M computed once)."""
    if size <= 1:
        return np.where(mask[None], images, 0.0)
    num = ndimage.uniform_filter(np.where(mask[None], images, 0.0), size=(1, size, size),
                                 mode="constant", cval=0.0)
    den = ndimage.uniform_filter(mask.astype(float), size=size, mode="constant", cval=0.0)
    ok = mask & (den > 1e-12)
    out = np.zeros_like(num)
    out[:, ok] = num[:, ok] / den[ok]
    return out


def horizontal_average(img: np.ndarray, h: float, width: float) -> np.ndarray:
    """nu(z) = sum_x img dx / W over the cell width W (zero pixels count) [per row]."""
    return img.sum(axis=1) * (h / width)


def phase_of(time: np.ndarray, frequency: float, phase0: float = 0.0) -> np.ndarray:
    """Drive phase phi = ((t - phase0) f) mod 1 in [0, 1); phase 0 where the plunger emerges."""
    ph = np.mod((np.asarray(time, float) - phase0) * frequency, 1.0)
    return np.where(ph >= 1.0, 0.0, ph)


def phase_bin(time: np.ndarray, frequency: float, nbins: int, phase0: float = 0.0) -> np.ndarray:
    """Phase-bin index in [0, nbins) of each time."""
    return np.minimum((phase_of(time, frequency, phase0) * nbins).astype(np.int64), nbins - 1)


def phase_bin_centres(nbins: int, frequency: float) -> tuple[np.ndarray, np.ndarray]:
    """(phase, time-within-cycle [s]) of the bin centres."""
    ph = (np.arange(nbins) + 0.5) / nbins
    return ph, ph / frequency


def time_bin(time: np.ndarray, width: float) -> np.ndarray:
    """Time-bin index k = round(t / width); bin k is centred on k * width."""
    return np.floor(np.asarray(time, float) / width + 0.5).astype(np.int64)


def bin_mean(index: np.ndarray, values: np.ndarray, nbins: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-bin sums and counts of ``values`` (first axis = samples) for indices in [0, nbins)."""
    values = np.asarray(values, float)
    sums = np.zeros((nbins,) + values.shape[1:])
    np.add.at(sums, index, values)
    counts = np.bincount(index, minlength=nbins).astype(float)
    return sums, counts


def safe_divide(s: np.ndarray, c: np.ndarray) -> np.ndarray:
    """s / c along the first axis, NaN where c == 0."""
    c = np.asarray(c, float).reshape((-1,) + (1,) * (np.ndim(s) - 1))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(c > 0, s / np.where(c > 0, c, 1.0), math.nan)
