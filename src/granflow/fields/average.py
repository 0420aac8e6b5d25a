"""Mask-preserving spatial average, binning and horizontal average (SPEC §8.2-8.4).

Numerics only. Images are (nz, nx) arrays on a :class:`~granflow.fields.voronoi.PixelGrid`.
"""

from __future__ import annotations

import math

import numba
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


@numba.njit(cache=True)
def _box_sums(img, half, out, tmp):
    """Sums over the (2 half + 1)^2 box around each pixel of each image of ``img`` (C, nz, nx),
    pixels beyond the image counting as 0 (running sums: O(pixels), independent of the box)."""
    nc, nz, nx = img.shape
    for c in range(nc):
        for i in range(nz):  # along x
            acc = 0.0
            for j in range(min(half, nx)):
                acc += img[c, i, j]
            for j in range(nx):
                if j + half < nx:
                    acc += img[c, i, j + half]
                if j - half - 1 >= 0:
                    acc -= img[c, i, j - half - 1]
                tmp[i, j] = acc
        for j in range(nx):  # along z, row by row
            out[c, 0, j] = 0.0
        for i in range(min(half + 1, nz)):
            for j in range(nx):
                out[c, 0, j] += tmp[i, j]
        for i in range(1, nz):
            for j in range(nx):
                v = out[c, i - 1, j]
                if i + half < nz:
                    v += tmp[i + half, j]
                if i - half - 1 >= 0:
                    v -= tmp[i - half - 1, j]
                out[c, i, j] = v


@numba.njit(cache=True)
def _cell_average_kernel(label, values, half, out, tmp, img, sums):
    nc = values.shape[0]
    nz, nx = label.shape
    for i in range(nz):
        for j in range(nx):
            lab = label[i, j]
            for c in range(nc):
                img[c, i, j] = values[c, lab] if lab >= 0 else 0.0
            img[nc, i, j] = 1.0 if lab >= 0 else 0.0
    _box_sums(img, half, sums, tmp)
    for i in range(nz):
        for j in range(nx):
            den = sums[nc, i, j]
            ok = label[i, j] >= 0 and den > 0.5
            inv = 1.0 / den if ok else 0.0
            for c in range(nc):
                out[c, i, j] = sums[c, i, j] * inv


def _buffer(scratch: dict, key: str, shape: tuple) -> np.ndarray:
    """A contiguous float array of ``shape`` from a growing buffer kept in ``scratch``
    (no fresh allocation, hence no page faults, per frame)."""
    n = int(np.prod(shape))
    buf = scratch.get(key)
    if buf is None or buf.size < n:
        buf = scratch[key] = np.empty(max(n, 1))
    return buf[:n].reshape(shape)


def cell_averages(label: np.ndarray, values: np.ndarray, size: int, scratch: dict | None = None) -> np.ndarray:
    """:func:`masked_average` of each of the images that hold cell k's ``values[c, k]`` on the pixels
    labelled k (mask: label >= 0), filled, box-summed and divided in one compiled pass.

    ``scratch``: a dict kept between calls to reuse the work arrays (the result is one of them,
    valid until the next call with the same ``scratch``)."""
    values = np.ascontiguousarray(values, float)
    sc = {} if scratch is None else scratch
    nc = values.shape[0]
    shape = label.shape
    out = _buffer(sc, "avg_out", (nc,) + shape)
    _cell_average_kernel(np.ascontiguousarray(label), values, max(size, 1) // 2, out,
                         _buffer(sc, "avg_tmp", shape), _buffer(sc, "avg_img", (nc + 1,) + shape),
                         _buffer(sc, "avg_sums", (nc + 1,) + shape))
    return out


@numba.njit(cache=True)
def _row_box_sums(label, vt, r, half, gather, dst):
    """x-direction box sums (window 2 half + 1, zero beyond the image) of row ``r`` of the images
    that hold ``vt[label, c]`` on labelled pixels (``vt`` (N, C + 1) with a last column of
    ones: the mask) into ``dst`` (nx, C + 1); per channel, the additions of :func:`_box_sums`
    in the same order. Pixel-major: the channels' running sums are independent chains."""
    nx = label.shape[1]
    m = vt.shape[1]
    for j in range(nx):
        lab = label[r, j]
        if lab >= 0:
            for c in range(m):
                gather[j, c] = vt[lab, c]
        else:
            for c in range(m):
                gather[j, c] = 0.0
    acc = np.zeros(m)
    for j in range(min(half, nx)):
        for c in range(m):
            acc[c] += gather[j, c]
    for j in range(nx):
        if j + half < nx:
            for c in range(m):
                acc[c] += gather[j + half, c]
        if j - half - 1 >= 0:
            for c in range(m):
                acc[c] -= gather[j - half - 1, c]
        for c in range(m):
            dst[j, c] = acc[c]


@numba.njit(cache=True)
def _cell_profile_kernel(label, vt, half, prof, ring, col, gather):
    """Row sums of :func:`_cell_average_kernel`'s output without the images: the z-direction
    box sums run over a ring of the last 2 half + 2 rows' x-sums (same additions in the same
    order as :func:`_box_sums`), and each finished row is divided and summed at once."""
    m = vt.shape[1]
    nc = m - 1
    nz, nx = label.shape
    nring = ring.shape[0]
    for j in range(nx):
        for c in range(m):
            col[j, c] = 0.0
    for i in range(nz):
        for c in range(nc):
            prof[c, i] = 0.0
    for r in range(min(half, nz)):
        _row_box_sums(label, vt, r, half, gather, ring[r % nring])
        for j in range(nx):
            for c in range(m):
                col[j, c] += ring[r % nring, j, c]
    for i in range(nz):
        r_in = i + half
        if r_in < nz:
            _row_box_sums(label, vt, r_in, half, gather, ring[r_in % nring])
            for j in range(nx):
                for c in range(m):
                    col[j, c] += ring[r_in % nring, j, c]
        r_out = i - half - 1
        if r_out >= 0:
            for j in range(nx):
                for c in range(m):
                    col[j, c] -= ring[r_out % nring, j, c]
        for j in range(nx):
            den = col[j, nc]
            if label[i, j] >= 0 and den > 0.5:
                inv = 1.0 / den
                for c in range(nc):
                    prof[c, i] += col[j, c] * inv


def cell_average_profiles(label: np.ndarray, values: np.ndarray, size: int,
                          scratch: dict | None = None) -> np.ndarray:
    """``cell_averages(label, values, size).sum(axis=2)``: the row sums (C, nz) of the averaged
    images, for the horizontal average, without building the images (the z box sums run over a
    ring buffer of rows). Equal to the images' row sums up to rounding of the final sum
    (relative 1e-12); ``scratch`` as in :func:`cell_averages` (the result is not kept in it)."""
    values = np.ascontiguousarray(values, float)
    sc = {} if scratch is None else scratch
    nc = values.shape[0]
    nz, nx = label.shape
    half = max(size, 1) // 2
    prof = np.empty((nc, nz))
    vt = np.ones((values.shape[1], nc + 1))  # cell-major values, last column the mask
    vt[:, :nc] = values.T
    _cell_profile_kernel(np.ascontiguousarray(label), vt, half, prof,
                         _buffer(sc, "prof_ring", (2 * half + 2, nx, nc + 1)),
                         _buffer(sc, "prof_col", (nx, nc + 1)), _buffer(sc, "prof_gather", (nx, nc + 1)))
    return prof


def horizontal_average(img: np.ndarray, h: float, width: float) -> np.ndarray:
    """nu(z) = sum_x img dx / W over the cell width W (zero pixels count) [per row]."""
    return img.sum(axis=1) * (h / width)


def phase_of(time: np.ndarray, frequency: float, phase0: float = 0.0) -> np.ndarray:
    """Drive phase phi = ((t - phase0) f) mod 1 in [0, 1); phase 0 where the plunger emerges.

    A time a whole number of periods after ``phase0`` often comes out one rounding error
    short of the cycle boundary (0.12 s at 10 Hz from 0.02 s: 0.9999999999999999); within
    1e-12 x (cycles, at least 1) of the boundary the phase is 0 of the next cycle."""
    x = (np.asarray(time, float) - phase0) * frequency
    ph = np.mod(x, 1.0)
    return np.where(ph >= 1.0 - 1e-12 * np.maximum(1.0, np.abs(x)), 0.0, ph)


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
