"""Modified Voronoi cells (SPEC §8.1): numerics only, no I/O.

Cell of particle i = (Voronoi cell of i) ∩ container ∩ footprint F, where F is the union,
over all pairs with centres closer than 2D, of the stadium (pair segment buffered by D/2),
plus every particle's own disk (so an isolated particle keeps a finite cell).

Two implementations of the same definition:

* :func:`raster_frame` (fast, used by the pipeline): a numba kernel that evaluates the
  definition exactly at every pixel centre of a regular grid — pixel in F (distance to a
  pair segment or to a centre <= D/2), pixel in the container, and the nearest centre
  (which *is* the Voronoi cell; clipping a Voronoi diagram to a convex container is the
  nearest-centre partition of the container). Each cell is filled with the volume fraction
  (pi D^2/4)/area with area = (pixel count) x h^2, so the raster integrates to exactly N
  balls. Cost is O(N) pixel visits (each particle paints a box of side 2.24 D).
* :func:`modified_voronoi_cells` (exact polygons, shapely 2 vectorised; ~100 ms/frame,
  for checks and figures): the same cells as polygons.

Lengths in any consistent unit (mm in the pipeline); positions as (N, 2) arrays (x, z).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class PixelGrid:
    """Pixel grid: pixel (i, j) has centre (x0 + (j+0.5) h, z0 + (i+0.5) h); row i is z."""

    x0: float
    z0: float
    h: float
    nx: int
    nz: int

    @classmethod
    def covering(cls, width: float, height: float, h: float, x0: float = 0.0, z0: float = 0.0) -> "PixelGrid":
        """The smallest grid of pixel size ``h`` covering [x0, x0+width] x [z0, z0+height]."""
        return cls(x0, z0, h, int(math.ceil(width / h - 1e-9)), int(math.ceil(height / h - 1e-9)))

    @property
    def x(self) -> np.ndarray:
        return self.x0 + (np.arange(self.nx) + 0.5) * self.h

    @property
    def z(self) -> np.ndarray:
        return self.z0 + (np.arange(self.nz) + 0.5) * self.h


def close_pairs(points: np.ndarray, diameter: float) -> np.ndarray:
    """Index pairs (M, 2), i < j, of centres closer than 2 D (the footprint's stadiums).

    A compiled cell list (bins of 2 D) where the centres fill a compact region; a k-d tree
    otherwise (more bins than about four per centre). The same criterion either way:
    hypot(dx, dz) < 2 D, which a non-finite centre never meets (it is left out)."""
    pts = np.asarray(points, float)
    if len(pts) < 2:
        return np.zeros((0, 2), np.int64)
    finite = np.isfinite(pts).all(axis=1)
    if not finite.all():  # (cKDTree rejects non-finite data) pairs of the finite ones
        keep = np.nonzero(finite)[0]
        return keep[close_pairs(pts[keep], diameter)].reshape(-1, 2)
    dmax = 2.0 * diameter
    span = (pts.max(axis=0) - pts.min(axis=0)) / dmax
    if (span[0] + 1) * (span[1] + 1) <= 4 * len(pts) + 16:
        return _close_pairs_kernel(np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), dmax)
    pairs = cKDTree(pts).query_pairs(dmax, output_type="ndarray")
    if len(pairs):
        d = np.hypot(*(pts[pairs[:, 0]] - pts[pairs[:, 1]]).T)
        pairs = pairs[d < dmax]
    return pairs.astype(np.int64)


@numba.njit(cache=True)
def _close_pairs_kernel(px, pz, dmax):
    """Pairs (i < j) with hypot < dmax by a cell list of bins dmax wide (finite input)."""
    n = px.shape[0]
    xmin, zmin = px.min(), pz.min()
    nbx = int((px.max() - xmin) / dmax) + 1
    nbz = int((pz.max() - zmin) / dmax) + 1
    bx = np.empty(n, np.int64)
    bz = np.empty(n, np.int64)
    start = np.zeros(nbx * nbz + 1, np.int64)
    for i in range(n):
        bx[i] = min(nbx - 1, int((px[i] - xmin) / dmax))
        bz[i] = min(nbz - 1, int((pz[i] - zmin) / dmax))
        start[bz[i] * nbx + bx[i] + 1] += 1
    for b in range(nbx * nbz):
        start[b + 1] += start[b]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        b = bz[i] * nbx + bx[i]
        order[fill[b]] = i
        fill[b] += 1
    out = np.empty((16 * n, 2), np.int64)
    m = 0
    for i in range(n):
        for zb in range(max(0, bz[i] - 1), min(nbz, bz[i] + 2)):
            for xb in range(max(0, bx[i] - 1), min(nbx, bx[i] + 2)):
                b = zb * nbx + xb
                for q in range(start[b], start[b + 1]):
                    j = order[q]
                    if j > i and math.hypot(px[j] - px[i], pz[j] - pz[i]) < dmax:
                        if m == out.shape[0]:
                            grown = np.empty((2 * m, 2), np.int64)
                            grown[:m] = out
                            out = grown
                        out[m, 0] = i
                        out[m, 1] = j
                        m += 1
    return out[:m].copy()


@numba.njit(cache=True, inline="always")
def _pixel_box(xlo, xhi, zlo, zhi, x0, z0, h, nx, nz):
    """Pixel index ranges (j0, j1, i0, i1), clipped to the image, that cover [xlo, xhi] x [zlo, zhi]."""
    j0 = max(0, int(math.floor((xlo - x0) / h)))
    j1 = min(nx - 1, int(math.floor((xhi - x0) / h)))
    i0 = max(0, int(math.floor((zlo - z0) / h)))
    i1 = min(nz - 1, int(math.floor((zhi - z0) / h)))
    return j0, j1, i0, i1


@numba.njit(cache=True, inline="always")
def _affine_bounds(c, k, lo, hi):
    """The interval of u on which lo <= c u + k e <= hi, as u in [a e + b0, a e + b1]:
    (a, b0, b1). For c == 0 the interval is every u (the caller tests lo <= k e <= hi)."""
    if c > 0.0:
        return -k / c, lo / c, hi / c
    if c < 0.0:
        return -k / c, hi / c, lo / c
    return 0.0, -np.inf, np.inf


@numba.njit(cache=True, inline="always")
def _chord(cx, cz, radius, zc, margin):
    """The row z = zc's chord of the disk (centre, radius) narrowed by ``margin`` at each end
    (pixel centres inside it pass the disk test with room to spare); (inf, -inf) if none."""
    w2 = radius * radius - (zc - cz) ** 2
    if w2 <= 0.0:
        return np.inf, -np.inf
    w = math.sqrt(w2) - margin
    if w <= margin:
        return np.inf, -np.inf
    return cx - w, cx + w


@numba.njit(cache=True, inline="always")
def _stadium_scan(label, i, zc, lo, hi, ax, az, dx, dz, L2, r2, x0, z0, h, nx, nz):
    """The reference point-to-segment test on the pixels of row i whose centres may lie in [lo, hi]."""
    if lo > hi:
        return
    j0, j1, _, _ = _pixel_box(max(lo, x0 - h), min(hi, x0 + (nx + 1) * h), zc, zc, x0, z0, h, nx, nz)
    for j in range(j0, j1 + 1):
        if label[i, j] == -2:
            continue
        xc = x0 + (j + 0.5) * h
        t = ((xc - ax) * dx + (zc - az) * dz) / L2
        t = min(1.0, max(0.0, t))
        ex = xc - ax - t * dx
        ez = zc - az - t * dz
        if ex * ex + ez * ez <= r2:
            label[i, j] = -2


@numba.njit(cache=True)
def _raster_kernel(px, pz, pairs, radius, x0, z0, h, nx, nz, xmin, xmax, zmin, zmax,
                   label, best):
    """Fill ``label`` (nz, nx) with the index of the modified Voronoi cell, -1 outside.

    Returns the pixel count of each cell. ``best`` is scratch (nz, nx) float64.
    """
    n = px.shape[0]
    r2 = radius * radius
    # 1) footprint: own disks and pair stadiums; mark with -2 (in F, owner unknown)
    for i in range(nz):
        for j in range(nx):
            label[i, j] = -1
            best[i, j] = np.inf
    for k in range(n):
        j0, j1, i0, i1 = _pixel_box(px[k] - radius, px[k] + radius, pz[k] - radius, pz[k] + radius,
                                    x0, z0, h, nx, nz)
        for i in range(i0, i1 + 1):
            zc = z0 + (i + 0.5) * h
            for j in range(j0, j1 + 1):
                xc = x0 + (j + 0.5) * h
                if (xc - px[k]) ** 2 + (zc - pz[k]) ** 2 <= r2:
                    label[i, j] = -2
    margin = 1e-7 * radius
    for m in range(pairs.shape[0]):
        a = pairs[m, 0]
        b = pairs[m, 1]
        ax, az = px[a], pz[a]
        bx, bz = px[b], pz[b]
        dx, dz = bx - ax, bz - az
        L2 = dx * dx + dz * dz
        if not L2 > 0.0:  # coincident centres: the stadium is the own disk
            continue
        rL = radius * math.sqrt(L2)
        # On a row z = zc, with u = x - ax and e = zc - az: the segment parameter
        # t = (u dx + e dz)/L2 in [0, 1] and the distance from the line |u dz - e dx|/L <= r
        # each bound u to an interval (an affine function of e, coefficients per pair). Off
        # their intersection (the slab) a pixel is in the stadium only through an end disk, and
        # inside an end disk's chord it is marked already: only the rest of the slab (widened,
        # the chords narrowed, by a margin) takes the exact test.
        tk, t0, t1 = _affine_bounds(dx, dz, 0.0, L2)
        qk, q0, q1 = _affine_bounds(dz, -dx, -rL, rL)
        _, _, i0, i1 = _pixel_box(min(ax, bx) - radius, max(ax, bx) + radius,
                                  min(az, bz) - radius, max(az, bz) + radius, x0, z0, h, nx, nz)
        for i in range(i0, i1 + 1):
            zc = z0 + (i + 0.5) * h
            e = zc - az
            if dx == 0.0 and not (e * dz >= 0.0 and e * dz <= L2):
                continue
            if dz == 0.0 and not (e * dx >= -rL and e * dx <= rL):
                continue
            lo = max(tk * e + t0, qk * e + q0) + ax - margin
            hi = min(tk * e + t1, qk * e + q1) + ax + margin
            if lo > hi:
                continue
            al, ar = _chord(ax, az, radius, zc, margin)
            bl, br = _chord(bx, bz, radius, zc, margin)
            if bl < al:
                al, ar, bl, br = bl, br, al, ar
            if al > ar:  # no chord: the whole slab row
                _stadium_scan(label, i, zc, lo, hi, ax, az, dx, dz, L2, r2, x0, z0, h, nx, nz)
            elif bl > br:  # one chord
                _stadium_scan(label, i, zc, lo, min(hi, al), ax, az, dx, dz, L2, r2, x0, z0, h, nx, nz)
                _stadium_scan(label, i, zc, max(lo, ar), hi, ax, az, dx, dz, L2, r2, x0, z0, h, nx, nz)
            else:
                _stadium_scan(label, i, zc, lo, min(hi, al), ax, az, dx, dz, L2, r2, x0, z0, h, nx, nz)
                _stadium_scan(label, i, zc, max(lo, ar), min(hi, bl), ax, az, dx, dz, L2, r2, x0, z0, h, nx, nz)
                _stadium_scan(label, i, zc, max(lo, max(ar, br)), hi, ax, az, dx, dz, L2, r2, x0, z0, h,
                              nx, nz)
    # 2) container and nearest centre. Any F pixel lies within D/2 of a segment shorter
    #    than 2D, hence within sqrt(D^2 + (D/2)^2) of a centre: paint that far.
    reach = math.sqrt(4.0 * r2 + r2) * (1.0 + 1e-9)
    reach2 = reach * reach
    for k in range(n):
        _, _, i0, i1 = _pixel_box(px[k] - reach, px[k] + reach, pz[k] - reach, pz[k] + reach,
                                  x0, z0, h, nx, nz)
        for i in range(i0, i1 + 1):
            zc = z0 + (i + 0.5) * h
            if zc < zmin or zc > zmax:
                continue
            dz2 = (zc - pz[k]) ** 2
            if dz2 > reach2:
                continue
            w = math.sqrt(reach2 - dz2)  # the row's chord of the reach disk
            j0, j1, _, _ = _pixel_box(px[k] - w, px[k] + w, zc, zc, x0, z0, h, nx, nz)
            for j in range(j0, j1 + 1):
                lab = label[i, j]
                if lab == -1:
                    continue
                xc = x0 + (j + 0.5) * h
                if xc < xmin or xc > xmax:
                    continue
                d2 = (xc - px[k]) ** 2 + dz2
                if d2 < best[i, j]:
                    best[i, j] = d2
                    label[i, j] = k
    counts = np.zeros(n, np.int64)
    for i in range(nz):
        for j in range(nx):
            lab = label[i, j]
            if lab == -2:  # in F but outside the container
                label[i, j] = -1
            elif lab >= 0:
                counts[lab] += 1
    return counts


@numba.njit(cache=True)
def _fill_kernel(label, value, out):
    for i in range(label.shape[0]):
        for j in range(label.shape[1]):
            lab = label[i, j]
            out[i, j] = value[lab] if lab >= 0 else 0.0


def row_window(grid: PixelGrid, z_lo: float, z_hi: float, diameter: float) -> tuple[int, int]:
    """Rows [i0, i1) of ``grid`` that can hold a modified Voronoi cell of centres between
    ``z_lo`` and ``z_hi``: every footprint pixel lies within sqrt(5)/2 D of a centre."""
    reach = 0.5 * math.sqrt(5.0) * diameter * (1.0 + 1e-9) + grid.h
    i0 = max(0, int(math.floor((z_lo - reach - grid.z0) / grid.h)))
    i1 = min(grid.nz, int(math.floor((z_hi + reach - grid.z0) / grid.h)) + 1)
    return i0, max(i0, i1)


def sub_grid(grid: PixelGrid, i0: int, i1: int) -> PixelGrid:
    """Rows [i0, i1) of ``grid`` as a grid of their own (the same pixel centres)."""
    return PixelGrid(grid.x0, grid.z0 + i0 * grid.h, grid.h, grid.nx, i1 - i0)


def raster_frame(points: np.ndarray, diameter: float, grid: PixelGrid,
                 container: tuple[float, float, float, float],
                 pairs: np.ndarray | None = None, scratch: dict | None = None, fill: bool = True):
    """Rasterised modified Voronoi field of one frame.

    ``points`` (N, 2) centres (x, z); ``container`` = (xmin, xmax, zmin, zmax) in the
    grid's frame. Returns ``(nu, label, area)``: volume fraction image (nz, nx) [1], cell
    index per pixel (-1 outside F or the container), and each cell's area [length^2]
    (``fill=False``: nu is None, not filled).
    """
    pts = np.ascontiguousarray(points, dtype=float)
    if pairs is None:
        pairs = close_pairs(pts, diameter)
    if scratch is None:
        scratch = {}
    shape = (grid.nz, grid.nx)
    if scratch.get("shape") != shape:
        scratch.update(shape=shape, label=np.empty(shape, np.int32), best=np.empty(shape),
                       nu=np.empty(shape))
    label = scratch["label"]
    counts = _raster_kernel(pts[:, 0].copy(), pts[:, 1].copy(), np.ascontiguousarray(pairs, np.int64),
                            0.5 * diameter, grid.x0, grid.z0, grid.h, grid.nx, grid.nz,
                            *map(float, container), label, scratch["best"])
    area = counts * grid.h**2
    with np.errstate(divide="ignore"):
        value = np.where(counts > 0, 0.25 * math.pi * diameter**2 / np.maximum(area, 1e-300), 0.0)
    if not fill:  # the caller fills its own images from ``label`` and ``area``
        return None, label, area
    nu = scratch["nu"]
    _fill_kernel(label, value, nu)
    return nu, label, area


# ------------------------------------------------------------------ exact polygons (shapely)


def footprint_polygon(points: np.ndarray, diameter: float, quad_segs: int = 32):
    """The footprint F as one shapely geometry: union of pair stadiums and own disks."""
    import shapely

    pts = np.asarray(points, float)
    pairs = close_pairs(pts, diameter)
    parts = [shapely.buffer(shapely.points(pts), 0.5 * diameter, quad_segs=quad_segs)]
    if len(pairs):
        segs = shapely.linestrings(np.stack([pts[pairs[:, 0]], pts[pairs[:, 1]]], axis=1))
        parts.append(shapely.buffer(segs, 0.5 * diameter, quad_segs=quad_segs))
    return shapely.union_all(np.concatenate(parts))


def modified_voronoi_cells(points: np.ndarray, diameter: float,
                           container: tuple[float, float, float, float], quad_segs: int = 32):
    """Exact modified Voronoi cells as shapely polygons (input order) and their areas.

    Reference implementation of the definition (slow: the footprint union costs ~0.1 s
    for N = 117). Returns ``(cells, areas, footprint)`` with the footprint cut to the
    container.
    """
    import shapely

    pts = np.asarray(points, float)
    box = shapely.box(container[0], container[2], container[1], container[3])
    if len(pts) == 1:
        vor = np.array([box])
    else:
        vc = shapely.voronoi_polygons(shapely.multipoints(pts), extend_to=box, ordered=True)
        vor = shapely.get_parts(vc)
    F = shapely.intersection(footprint_polygon(pts, diameter, quad_segs), box)
    shapely.prepare(F)
    cells = shapely.intersection(shapely.intersection(vor, box), F)
    return cells, shapely.area(cells), F
